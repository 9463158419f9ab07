"""Diffusion-theory and exact asymptotics of the mean path of light diffusely reflected by a
homogeneous half-space (refractive index 1, broad beam at normal incidence), for μa ≪ μs′.

With R(μa) = ∫ p(L) e^{−μa L} dL, the mean path of the reflected light is ⟨L⟩ = −d ln R/dμa.
Diffusion with a plane source at z0 = 1/μs′ and D = 1/(3(μa + μs′)), μeff = √(μa/D):
* zero boundary (φ = 0 at z = 0, image at −z0): R = e^{−μeff z0}, so ⟨L⟩ = z0 / (2√(D μa));
* extrapolated boundary (φ = 0 at z = −z_b, z_b = 2D for n = 1, image at −(z0 + 2z_b)):
  R = e^{−μeff z0}(1 + e^{−2 μeff z_b})/2, so ⟨L⟩ → (z0 + z_b) / (2√(D μa)) as μa → 0.
Exact transport for isotropic scattering (Chandrasekhar, Radiative Transfer 1950, the plane albedo
A(μ0) = 1 − H(μ0)√(1 − ω) with the H-function of albedo ω): ⟨L⟩ → H(μ0)/(2√(μa μs)) as μa → 0,
H(1) = 2.9078 for ω = 1; `mean_path_isotropic_mm` evaluates −d ln A/dμa at any μa. The zero-boundary
result is (5/3)× too short for n = 1; the extrapolated boundary is within 1 % of the exact limit.
"""
from __future__ import annotations

import math

#: Chandrasekhar's H-function at μ = 1 for conservative isotropic scattering.
H_ISOTROPIC_AT_1 = 2.9078


def mean_path_zero_boundary_mm(mua_mm: float, musp_mm: float) -> float:
    """z0 / (2√(D μa)) (mm) with z0 = 1/μs′, D = 1/(3(μa + μs′))."""
    d = 1 / (3 * (mua_mm + musp_mm))
    return (1 / musp_mm) / (2 * math.sqrt(d * mua_mm))


def mean_path_extrapolated_boundary_mm(mua_mm: float, musp_mm: float) -> float:
    """(z0 + 2D) / (2√(D μa)) (mm), the μa → 0 limit with the extrapolated boundary for n = 1."""
    d = 1 / (3 * (mua_mm + musp_mm))
    return (1 / musp_mm + 2 * d) / (2 * math.sqrt(d * mua_mm))


def mean_path_isotropic_exact_mm(mua_mm: float, mus_mm: float) -> float:
    """H(1) / (2√(μa μs)) (mm): the exact μa → 0 limit for isotropic scattering at normal incidence."""
    return H_ISOTROPIC_AT_1 / (2 * math.sqrt(mua_mm * mus_mm))


def h_function(mu: float, albedo: float, nodes: int = 96, tol: float = 1e-13) -> float:
    """Chandrasekhar's H(μ) for isotropic scattering of single-scattering albedo ω < 1: the solution of
    1/H(μ) = √(1 − ω) + (ω/2) ∫₀¹ μ′ H(μ′)/(μ + μ′) dμ′ (Gauss–Legendre, fixed-point iteration)."""
    import numpy as np

    x, wts = np.polynomial.legendre.leggauss(nodes)
    m, wq = 0.5 * (x + 1), 0.5 * wts
    h = np.ones(nodes)
    root = math.sqrt(1 - albedo)
    for _ in range(10_000):
        new = 1 / (root + albedo / 2 * np.sum(wq * m * h / (m[:, None] + m), axis=1))
        if np.max(np.abs(new - h)) < tol:
            break
        h = new
    return float(1 / (root + albedo / 2 * np.sum(wq * m * h / (mu + m))))


def mean_path_isotropic_mm(mua_mm: float, mus_mm: float, mu0: float = 1.0, step: float = 1e-3) -> float:
    """Exact ⟨L⟩ = −d ln A/dμa (mm, μs fixed) of the diffuse reflection of a half-space of index 1 with
    isotropic scattering, from the plane albedo A(μ0) = 1 − H(μ0)√(1 − ω), ω = μs/(μa + μs)
    (central difference in μa of relative `step`)."""
    def albedo(mua: float) -> float:
        omega = mus_mm / (mua + mus_mm)
        return 1 - h_function(mu0, omega) * math.sqrt(1 - omega)

    lo, hi = mua_mm * (1 - step), mua_mm * (1 + step)
    return -(math.log(albedo(hi)) - math.log(albedo(lo))) / (hi - lo)

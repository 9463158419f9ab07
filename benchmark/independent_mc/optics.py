"""Interface and scattering optics in plain NumPy, written from the physics (no renderer code).

* Fresnel reflectance of unpolarised light from index n1 into n2 at incidence cosine μi:
  sin θt = (n1/n2) sin θi; rs = (n1 μi − n2 μt)/(n1 μi + n2 μt), rp = (n1 μt − n2 μi)/(n1 μt + n2 μi),
  R = (rs² + rp²)/2, and R = 1 beyond the critical angle.
* Hemispherical transmittance T̄ = 2∫₀¹ (1 − R(μ)) μ dμ (Gauss–Legendre).
* Henyey–Greenstein scattering: cos θ = [1 + g² − ((1 − g²)/(1 − g + 2gξ))²]/(2g) (2ξ − 1 for g = 0),
  azimuth uniform; the new direction is built in the frame of the old one (the classical
  direction-cosine update of Witt 1977, as in Wang & Jacques's MCML manual, eq. 3.23–3.25).
"""
from __future__ import annotations

import math

import numpy as np


def fresnel_reflectance(cos_i: np.ndarray, n1, n2) -> tuple[np.ndarray, np.ndarray]:
    """(R, cos θt) for unpolarised light going from index n1 into n2 with incidence cosine cos_i ≥ 0."""
    cos_i = np.clip(np.asarray(cos_i, float), 0.0, 1.0)
    n1 = np.asarray(n1, float)
    n2 = np.asarray(n2, float)
    sin_t2 = (n1 / n2) ** 2 * (1.0 - cos_i ** 2)
    tir = sin_t2 >= 1.0
    cos_t = np.sqrt(np.clip(1.0 - sin_t2, 0.0, 1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)
        rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i)
        r = 0.5 * (rs * rs + rp * rp)
    r = np.where(tir | ~np.isfinite(r), 1.0, r)
    return r, cos_t


def hemispherical_transmittance(n1: float, n2: float, nodes: int = 64) -> float:
    """T̄ = 2∫ (1 − R(μ)) μ dμ for light arriving from index n1 onto index n2, over μ from the critical
    cosine μc (0 without total internal reflection) to 1. 1 − R grows as √(μ − μc) above μc, so the
    Gauss–Legendre rule runs in t with μ = μc + (1 − μc) t², where the integrand is smooth."""
    mu_c = math.sqrt(1 - (n2 / n1) ** 2) if n1 > n2 else 0.0
    x, wts = np.polynomial.legendre.leggauss(nodes)
    t = 0.5 * (x + 1.0)
    mu = mu_c + (1 - mu_c) * t * t
    r, _ = fresnel_reflectance(mu, n1, n2)
    return float(np.sum(0.5 * wts * 2.0 * (1.0 - r) * mu * 2 * (1 - mu_c) * t))


def hg_cosine(g: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Scattering-angle cosines drawn from the Henyey–Greenstein phase function of anisotropy g."""
    g = np.asarray(g, float)
    safe = np.where(np.abs(g) < 1e-6, 0.5, g)
    frac = (1.0 - safe * safe) / (1.0 - safe + 2.0 * safe * xi)
    cos_t = (1.0 + safe * safe - frac * frac) / (2.0 * safe)
    return np.clip(np.where(np.abs(g) < 1e-6, 2.0 * xi - 1.0, cos_t), -1.0, 1.0)


def turn(ux, uy, uz, cos_t, phi):
    """Direction (ux, uy, uz) turned by polar angle acos(cos_t) and azimuth phi about itself."""
    sin_t = np.sqrt(np.clip(1.0 - cos_t * cos_t, 0.0, 1.0))
    cp, sp = np.cos(phi), np.sin(phi)
    polar = np.abs(uz) > 0.99999
    tmp = np.sqrt(np.clip(1.0 - uz * uz, 1e-300, 1.0))
    nx = np.where(polar, sin_t * cp, sin_t * (ux * uz * cp - uy * sp) / tmp + ux * cos_t)
    ny = np.where(polar, sin_t * sp, sin_t * (uy * uz * cp + ux * sp) / tmp + uy * cos_t)
    nz = np.where(polar, np.sign(uz) * cos_t, -sin_t * cp * tmp + uz * cos_t)
    norm = np.sqrt(nx * nx + ny * ny + nz * nz)
    return nx / norm, ny / norm, nz / norm


def reflect_refract(ux, uy, uz, nx, nz, n1, n2, xi):
    """Stochastic Fresnel event at a surface with unit normal (nx, 0, nz) (either orientation):
    returns (new direction, transmitted mask). Refraction: t = η d + (η cos θi − cos θt) m, with
    η = n1/n2 and m the normal turned towards the incident side; reflection: d + 2 cos θi m."""
    dot = ux * nx + uz * nz
    sign = np.where(dot < 0, 1.0, -1.0)
    mx, mz = sign * nx, sign * nz
    cos_i = np.abs(dot)
    r, cos_t = fresnel_reflectance(cos_i, n1, n2)
    through = xi >= r
    eta = n1 / n2
    k = eta * cos_i - cos_t
    tx, ty, tz = eta * ux + k * mx, eta * uy, eta * uz + k * mz
    rx, rz = ux + 2 * cos_i * mx, uz + 2 * cos_i * mz
    ox = np.where(through, tx, rx)
    oy = np.where(through, ty, uy)
    oz = np.where(through, tz, rz)
    norm = np.sqrt(ox * ox + oy * oy + oz * oz)
    return ox / norm, oy / norm, oz / norm, through

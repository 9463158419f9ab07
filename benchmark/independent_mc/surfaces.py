"""The skin surface (z = 0): how light enters the tissue and how what reaches it from inside is scored.

Two models, both for laterally uniform illumination:

* `SmoothSurface` (the physical truth): a flat Fresnel interface. Entry: a collimated beam at
  polar angle θi (azimuth φi) is transmitted with 1 − R(θi) along the refracted direction. Exit:
  light meeting the surface from inside at θb leaves with T = 1 − R(θb) at the refracted angle θo
  (sin θo = n sin θb); the rest is reflected specularly. Scored either as flux (T, all angles:
  the diffuse reflectance) or as radiance in bins of θo: T / (cos θo ΔΩ), ΔΩ = 2π(cos θ₁ − cos θ₂),
  the bin average of L = dΦ / (dA dΩ cos θ).
* `FastSurface`: the Fresnel-weighted diffuse transmission of veinbench's `fast` interface, from its
  documented BTDF f(A→B)(θ, θ′) = T_A(θ) T_B(θ′) / (π T̄_B) (T_A the Fresnel transmittance for light
  arriving from side A, T̄_B = 2∫ T_B μ dμ). Entry from air at θa: weight T_air(θa), and the inside
  direction distributed as T_skin(θ′) cos θ′ / (π T̄_skin) — sampled cosine-distributed in the
  escape cone (sin²θ′ uniform in [0, 1/n²]) with weight T_skin(θ′) (1/n²) / T̄_skin. Exit towards a
  camera at θc: score T_skin(θb) T_air(θc) / (π T̄_air) (radiance per unit inside irradiance);
  internal reflection specular with probability R = 1 − T_skin(θb).
"""
from __future__ import annotations

import math

import numpy as np

from benchmark.independent_mc.optics import fresnel_reflectance, hemispherical_transmittance


class SmoothSurface:
    """Flat Fresnel surface, collimated entry at `incidence_deg`/`azimuth_deg`; exit scored as flux
    (`cone_edges_deg=None`) or as radiance in bins of the exit angle (edges in degrees)."""

    def __init__(self, n_skin: float, incidence_deg: float = 0.0, azimuth_deg: float = 0.0,
                 cone_edges_deg: tuple[float, ...] | None = None, n_outside: float = 1.0):
        self.n_skin, self.n_out = float(n_skin), float(n_outside)
        self.theta_i, self.phi_i = math.radians(incidence_deg), math.radians(azimuth_deg)
        self.edges = None if cone_edges_deg is None else np.radians(np.asarray(cone_edges_deg, float))
        if self.edges is not None and (self.edges[0] != 0 or np.any(np.diff(self.edges) <= 0) or self.edges[-1] > math.pi / 2):
            raise ValueError(f"cone_edges_deg: increasing angles from 0 to at most 90 deg, got {cone_edges_deg}")
        self.channels = 1 if self.edges is None else len(self.edges) - 1

    def specular(self) -> float:
        """Fresnel reflectance of the collimated beam at the surface."""
        return float(fresnel_reflectance(math.cos(self.theta_i), self.n_out, self.n_skin)[0])

    def enter(self, count: int, rng: np.random.Generator):
        r, cos_t = fresnel_reflectance(math.cos(self.theta_i), self.n_out, self.n_skin)
        sin_t = math.sqrt(max(0.0, 1 - float(cos_t) ** 2))
        ones = np.ones(count)
        return (sin_t * math.cos(self.phi_i) * ones, sin_t * math.sin(self.phi_i) * ones, -float(cos_t) * ones,
                (1 - float(r)) * ones)

    def exit(self, cos_b: np.ndarray):
        """(score per unit weight, channel (−1: none), reflection probability) at inside cosine cos_b."""
        r, cos_o = fresnel_reflectance(cos_b, self.n_skin, self.n_out)
        if self.edges is None:
            return 1 - r, np.zeros(len(cos_b), int), r
        theta_o = np.arccos(np.clip(cos_o, 0, 1))
        channel = np.searchsorted(self.edges, theta_o, side="right") - 1
        inside = (channel >= 0) & (channel < self.channels) & (r < 1)
        channel = np.where(inside, channel, -1)
        d_omega = 2 * math.pi * (np.cos(self.edges[:-1]) - np.cos(self.edges[1:]))
        score = np.where(inside, (1 - r) / np.maximum(cos_o, 1e-12) / d_omega[np.clip(channel, 0, None)], 0.0)
        return score, channel, r


class FastSurface:
    """veinbench's `fast` interface model (see the module docstring), illuminated from `incidence_deg`
    and viewed from `camera_deg` (polar angles in air)."""

    channels = 1

    def __init__(self, n_skin: float, incidence_deg: float = 0.0, camera_deg: float = 0.0):
        self.n_skin = float(n_skin)
        self.tbar_air = hemispherical_transmittance(1.0, self.n_skin)
        self.tbar_skin = hemispherical_transmittance(self.n_skin, 1.0)
        self.t_in = 1 - float(fresnel_reflectance(math.cos(math.radians(incidence_deg)), 1.0, self.n_skin)[0])
        self.t_cam = 1 - float(fresnel_reflectance(math.cos(math.radians(camera_deg)), 1.0, self.n_skin)[0])

    def enter(self, count: int, rng: np.random.Generator):
        cone = 1.0 / self.n_skin ** 2
        sin2 = rng.random(count) * cone
        cos_p = np.sqrt(1 - sin2)
        phi = 2 * math.pi * rng.random(count)
        t_skin = 1 - fresnel_reflectance(cos_p, self.n_skin, 1.0)[0]
        w = self.t_in * t_skin * cone / self.tbar_skin
        sin_p = np.sqrt(sin2)
        return sin_p * np.cos(phi), sin_p * np.sin(phi), -cos_p, w

    def exit(self, cos_b: np.ndarray):
        t_b = 1 - fresnel_reflectance(cos_b, self.n_skin, 1.0)[0]
        return t_b * self.t_cam / (math.pi * self.tbar_air), np.zeros(len(cos_b), int), 1 - t_b


class MixedSurface:
    """Entry of one surface model with the exit of another (to separate what each contributes)."""

    def __init__(self, entry, exit):
        self.entry, self.exit_model = entry, exit
        self.channels = exit.channels

    def enter(self, count: int, rng: np.random.Generator):
        return self.entry.enter(count, rng)

    def exit(self, cos_b: np.ndarray):
        return self.exit_model.exit(cos_b)

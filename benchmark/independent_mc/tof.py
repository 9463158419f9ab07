"""Expected time-of-flight distance bias of skin for an AMCW camera whose own source sits at the
camera, both on the skin normal (laterally uniform light: the camera is far compared with the
lateral spread of the light in the skin).

An AMCW camera at modulation frequency f measures the phase φ of the phasor of everything it
receives, P = Σ_paths L_path e^{i k ℓ_path}, k = 2πf/c (rad per mm of optical path), and reports
the distance d = φ/(2k). Light reflected by the surface has the round trip ℓ = 2D; light that
entered the skin has ℓ = 2D + s with s = Σ n_i ℓ_i its optical path inside the tissue, so
    bias = d − D = atan2(Σ L_p sin k s_p, Σ L_p cos k s_p) / (2k),
which tends to the weighted mean s/2 only as k s → 0. Here: P_sub = the mean over packets of the
fast-model exit score × e^{iks} (radiance per unit irradiance, `surfaces.FastSurface`, tissue in
full anisotropy), plus the glare of the rough (GGX α) surface on the normal with the light on the
normal, L_glare/E = F(0) D(n) G / (4 cos θi cos θo) = F(0) / (4π α²) (D(n) = 1/(π α²) and Smith's
G = 1 at normal incidence), at s = 0. `model="smooth"` replaces the fast model by a smooth
Fresnel surface under collimated light, the return being the radiance leaving along the normal
(`walk`'s vertical next-event estimation); its mirror glare is not a finite radiance, so the glare
term is left out there (`bias_mm` = `bias_no_glare_mm`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from benchmark.independent_mc.optics import fresnel_reflectance
from benchmark.independent_mc.scene_medium import scene_medium
from benchmark.independent_mc.surfaces import FastSurface, SmoothSurface
from benchmark.independent_mc.tallies import PhasorTally
from benchmark.independent_mc.walk import walk

SPEED_OF_LIGHT_MM_S = 299_792_458_000.0


@dataclass
class TofBias:
    """Distance bias (mm, ± standard error), with and without glare, the mean optical path inside
    n⟨ℓ⟩ (mm) of the subsurface return, and the subsurface and glare radiance per unit irradiance (sr⁻¹)."""

    bias_mm: float
    bias_se_mm: float
    bias_no_glare_mm: float
    bias_no_glare_se_mm: float
    mean_optical_path_mm: float
    subsurface_per_irradiance: float
    glare_per_irradiance: float
    packets: int


def glare_per_irradiance(n_skin: float, roughness: float) -> float:
    """F(0)/(4π α²) (sr⁻¹): radiance over irradiance of a GGX surface of roughness α on its normal,
    lit along the normal."""
    return float(fresnel_reflectance(1.0, 1.0, n_skin)[0]) / (4 * math.pi * roughness ** 2)


def tof_skin_bias_mm(scene, band_nm: float = 850.0, modulation_frequency_hz: float = 30e6, packets: int = 200_000,
                     seed: int = 0, batches: int = 10, roughness: float = 0.3, max_events: int = 1_000_000,
                     model: str = "fast") -> TofBias:
    """Expected TOF distance bias (mm) of the planar scene's layers (no veins) at `band_nm` (nm), for a
    camera and source on the normal (see the module docstring)."""
    if model not in ("fast", "smooth"):
        raise ValueError(f"model: must be 'fast' or 'smooth', got {model!r}")
    medium = scene_medium(scene, band_nm, with_vein=False)
    smooth = model == "smooth"
    surface = SmoothSurface(medium.n[0], cone_edges_deg=(0.0, 15.0)) if smooth else FastSurface(medium.n[0])
    k = 2 * math.pi * modulation_frequency_hz / SPEED_OF_LIGHT_MM_S
    glare = 0.0 if smooth else glare_per_irradiance(medium.n[0], roughness)
    per = packets // batches
    rows = []
    for child in np.random.SeedSequence(seed).spawn(batches):
        tally = PhasorTally(k)
        walk(medium, surface, np.zeros(per), np.random.default_rng(child), tally, max_events=max_events,
             nee_up=smooth)
        rows.append((tally.dc / per, tally.re / per, tally.im / per, tally.optical / per))
    dc, re, im, opt = np.array(rows).T

    def bias(g: float, sel=slice(None)) -> float:
        return math.atan2(im[sel].mean(), g + re[sel].mean()) / (2 * k)

    def se(g: float) -> float:  # jackknife over batches
        values = np.array([bias(g, np.arange(batches) != j) for j in range(batches)])
        return float(math.sqrt((batches - 1) / batches * np.sum((values - values.mean()) ** 2)))

    return TofBias(bias(glare), se(glare), bias(0.0), se(0.0), float(opt.mean() / dc.mean()), float(dc.mean()),
                   glare, batches * per)

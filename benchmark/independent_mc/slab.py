"""Reflectance and transmittance of a layered slab under a collimated beam (the MCML manual's
reference cases): total diffuse reflectance R_d, total transmittance T_t (unscattered included) and
the specular reflection of the beam, with standard errors from independent batches."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from benchmark.independent_mc.medium import LayeredMedium
from benchmark.independent_mc.surfaces import SmoothSurface
from benchmark.independent_mc.tallies import PhasorTally
from benchmark.independent_mc.walk import walk


@dataclass
class SlabResult:
    """R_d, T_t (± standard errors), the specular reflectance, and the mean optical and geometric
    path (mm) of the diffusely reflected light (± standard errors)."""

    diffuse_reflectance: float
    diffuse_reflectance_se: float
    transmittance: float
    transmittance_se: float
    specular: float
    mean_optical_path_mm: float
    mean_optical_path_se: float
    mean_path_mm: float
    mean_path_se: float


def slab_reflectance(medium: LayeredMedium, packets: int, seed: int, batches: int = 10,
                     incidence_deg: float = 0.0, max_events: int = 1_000_000) -> SlabResult:
    """Collimated beam at `incidence_deg` onto `medium` (smooth surface to `medium.n_above`)."""
    surface = SmoothSurface(medium.n[0], incidence_deg, n_outside=medium.n_above)
    per = packets // batches
    rows = []
    for child in np.random.SeedSequence(seed).spawn(batches):
        tally = PhasorTally(0.0)
        res = walk(medium, surface, np.zeros(per), np.random.default_rng(child), tally, max_events=max_events)
        rows.append((tally.dc / per, res.transmitted / per, tally.optical / tally.dc, tally.geometric / tally.dc))
    a = np.array(rows)
    mean, se = a.mean(0), a.std(0, ddof=1) / math.sqrt(batches)
    return SlabResult(mean[0], se[0], mean[1], se[1], surface.specular(), mean[2], se[2], mean[3], se[3])

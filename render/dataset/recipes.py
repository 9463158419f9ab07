"""Default `--vary` ranges and sample count of a preset, used when the command gives none.

bench-small, the leaderboard's default input: Fitzpatrick I..VI, BMI 22..35 (the preset's veins
stay inside the fat for BMI >= 22) and four LED bands where the GoldEye's InGaAs sensor responds
(its QE is 0 at 850 nm), as a list so the leaderboard's per-band strata hold several images.
The preset's 25 us exposure is set for 940 nm; skin is brighter at 1050 and 1300 nm, where the
brightest 1 % of skin pixels would reach 101 % and 119 % of the GoldEye's 2e5 e- full well
(measured with `render.capture`, Fitzpatrick I, 4 spp). The recipe exposes 15 us: that 1 % stays
at <= 72 % of full well in all four bands, and the median skin pixel at 1550 nm (the darkest
band) gets ~3 % of full well (~6e3 e-, shot-noise limited above the 120 e- read noise).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["Recipe", "RECIPES", "recipe"]


@dataclass(frozen=True)
class Recipe:
    """`vary` text, default sample count and scene overrides (dotted paths) of a preset."""

    vary: str
    samples: int
    overrides: dict[str, Any] = field(default_factory=dict)


RECIPES = {
    # 96 x 80 px (the preset's 160 x 128 field of view at 0.6x), the CI smoke set: the kernel
    # estimator with its default tables and the similarity relation (render noise ~0.1-0.3 % per
    # pixel, below the sensor's shot noise), so the frames hold the veins' 0-2.5 % local contrast
    # and the sensor's noise, not the renderer's.
    "bench-small": Recipe(vary="fitzpatrick=I..VI,bmi=22..35,band=940|1050|1300|1550", samples=12,
                          overrides={"render.estimator": "kernel", "render.similarity": True,
                                     "cameras[0].exposure_s": 1.5e-5,
                                     "cameras[0].width_px": 96, "cameras[0].height_px": 80,
                                     "cameras[0].fx": 360.0, "cameras[0].fy": 360.0,
                                     "cameras[0].cx": 47.5, "cameras[0].cy": 39.5}),
}


def recipe(preset: str) -> Recipe | None:
    """The recipe of a preset name, or None."""
    return RECIPES.get(preset)

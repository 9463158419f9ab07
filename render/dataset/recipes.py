"""Default `--vary` ranges and sample count of a preset, used when the command gives none.

bench-small, the leaderboard's default input: Fitzpatrick I..VI, BMI 22..35 (the preset's veins
stay inside the fat for BMI >= 22) and four LED bands where the GoldEye's InGaAs sensor responds
(its QE is 0 at 850 nm), as a list so the leaderboard's per-band strata hold several images.
The preset's 10 ms exposure saturates the 14-bit GoldEye 100-700 fold (measured: median 2-5e7
photo-electrons per pixel against a 2e5 full well at 940-1300 nm), so the recipe exposes 10 us,
which keeps the brightest pixels of every band below the full well (max 1.4e5 e- at 1300 nm,
Fitzpatrick I) and the darkest band (1550 nm) at ~4e3 e- per pixel.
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
    "bench-small": Recipe(vary="fitzpatrick=I..VI,bmi=22..35,band=940|1050|1300|1550", samples=12,
                          overrides={"render.spp": 32, "cameras[0].exposure_s": 1e-5}),
}


def recipe(preset: str) -> Recipe | None:
    """The recipe of a preset name, or None."""
    return RECIPES.get(preset)

"""Tissue compositions: what a layer is made of, validated, with published defaults.

Volume fractions are of distinct constituents, so they sum to at most 1: `water_fraction` is the
water **outside** the blood (whole blood, `blood_fraction`, carries its own water, see
`spectra.BLOOD_WATER_FRACTION`). Jacques 2013 Table 3 reports total water W; the defaults convert
it with W_outside = W − B × BLOOD_WATER_FRACTION, so no water is counted twice.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

from materials.refractive import MODELS as REFRACTIVE_MODELS
from materials.scattering import whole_blood_scattering
from materials.spectra import BLOOD_WATER_FRACTION
from materials.tables import row

#: "jacques2013": μs′ from (musp500_mm, f_rayleigh, b_mie) by Jacques 2013 eq. (2), constant g.
#: "bosschaart2014": μs = blood_fraction × μs_blood and g = g_blood from Bosschaart's whole-blood
#: model at the tissue's saturation; the four power-law fields then only record the 500 nm values.
SCATTERING_MODELS = ("jacques2013", "bosschaart2014")


@dataclass(frozen=True)
class Tissue:
    """One homogeneous tissue (validated on construction; vary it with `dataclasses.replace`).

    - `blood_fraction` B: volume fraction of whole blood (150 g/L haemoglobin, its water included);
      `saturation` S: its oxygen saturation.
    - `water_fraction` W (water outside the blood), `fat_fraction` F, `melanin_fraction` M
      (melanosomes), `matrix_fraction` X (proteins and cells, absorbing as
      `spectra.matrix_mua_mm`): volume fractions; B + W + F + M + X <= 1. X = None (the
      default) means "the rest": 1 − B − W − F − M (see `matrix_volume_fraction`).
    - `musp500_mm` a′ (μs′ at 500 nm, mm⁻¹), `f_rayleigh`, `b_mie`: Jacques 2013 eq. (2);
      `g`: anisotropy, so μs = μs′ / (1 − g).
    - `n`: a constant refractive index (float) or a model id of `materials.refractive.MODELS`.
    - `pheomelanin_ratio`: pheomelanin share of the melanin; `scattering_model`: see SCATTERING_MODELS.
    """

    name: str
    blood_fraction: float
    saturation: float
    water_fraction: float
    fat_fraction: float
    melanin_fraction: float
    musp500_mm: float
    f_rayleigh: float
    b_mie: float
    g: float
    n: float | str
    pheomelanin_ratio: float = 0.0
    scattering_model: str = "jacques2013"
    matrix_fraction: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name must be a non-empty string, got {self.name!r}")
        for key in ("blood_fraction", "saturation", "water_fraction", "fat_fraction",
                    "melanin_fraction", "pheomelanin_ratio", "f_rayleigh"):
            _check_range(key, getattr(self, key), 0.0, 1.0)
        volume = self.blood_fraction + self.water_fraction + self.fat_fraction + self.melanin_fraction
        if volume > 1.0 + 1e-9:
            raise ValueError("blood_fraction + water_fraction + fat_fraction + melanin_fraction must "
                             f"be <= 1 (the blood's own water is inside blood_fraction), got {volume:g}")
        if self.matrix_fraction is not None:
            _check_range("matrix_fraction", self.matrix_fraction, 0.0, 1.0 - volume)
        _check_range("musp500_mm", self.musp500_mm, 0.0, 100.0, unit=" mm^-1")
        _check_range("b_mie", self.b_mie, 0.0, 5.0)
        if isinstance(self.g, bool) or not isinstance(self.g, Real) or not 0.0 <= self.g < 1.0:
            raise ValueError(f"g must be in [0, 1), got {self.g!r}")
        if isinstance(self.n, str):
            if self.n not in REFRACTIVE_MODELS:
                raise ValueError(f"n must be in [1, 2] or one of {REFRACTIVE_MODELS}, got {self.n!r}")
        else:
            _check_range("n", self.n, 1.0, 2.0)
        if self.scattering_model not in SCATTERING_MODELS:
            raise ValueError(f"scattering_model must be one of {SCATTERING_MODELS}, "
                             f"got {self.scattering_model!r}")

    @property
    def matrix_volume_fraction(self) -> float:
        """X: `matrix_fraction`, or all that is not blood, water, lipid or melanin when it is None."""
        if self.matrix_fraction is not None:
            return self.matrix_fraction
        rest = 1.0 - (self.blood_fraction + self.water_fraction + self.fat_fraction + self.melanin_fraction)
        return max(0.0, rest)

    @property
    def total_water_fraction(self) -> float:
        """All water in the tissue, the blood's included: W + B × BLOOD_WATER_FRACTION."""
        return self.water_fraction + self.blood_fraction * BLOOD_WATER_FRACTION


def _check_range(key: str, value: float, low: float, high: float, unit: str = "") -> None:
    if isinstance(value, bool) or not isinstance(value, Real) or not low <= value <= high:
        raise ValueError(f"{key} must be a number in [{low:g}, {high:g}]{unit}, got {value!r}")


@dataclass(frozen=True)
class _Recipe:
    """Where a default comes from: table rows, plus documented values for the cells they lack."""

    composition_row: int | None  # Jacques 2013 Table 3 row: B, S, W (total), F, M in percent
    scattering_row: int | None   # Jacques 2013 Table 1 row: a′ (cm⁻¹), fRay, bMie of eq. (2)
    fill: dict[str, float]       # fractions for the empty Table 3 cells (keys B S W F M)
    g: float | None              # None: g comes from the blood table
    n: str
    scattering_model: str = "jacques2013"


_RECIPES = {
    # Table 3 row 9 (Choudhury 2010 epidermis: B 0, M 2.5 %) and Table 1 row 7 (Salomatina 2006
    # epidermis fit). W = 0.75 is the mcxyz model default (no measured value); g = 0.90 is the
    # mcxyz default (no measured skin g above 1000 nm).
    "epidermis": _Recipe(9, 7, {"W": 0.75, "F": 0.0}, 0.90, "ding2006_epidermis_cauchy"),
    # Table 3 row 8 (Choudhury 2010 dermis: B 0.20 %, S 39 %, W 65 %) and Table 1 row 6.
    "dermis": _Recipe(8, 6, {}, 0.90, "ding2006_dermis_cauchy"),
    # Table 3 row 7 (Jakubowski 2004 abdomen, in vivo, dominated by subcutaneous fat: B 0.54 %,
    # S 76 %, W 11 %, F 69 %) and Table 1 row 54 (Salomatina 2006 subcutaneous fat).
    "subcutaneous_fat": _Recipe(7, 54, {}, 0.90, "matiatou2021_hypodermis"),
    # Table 3 row 15 (Matcher 1997 forearm NIRS, which probes muscle: B 5.03 %, S 64.1 %) and
    # Table 1 row 29 (Tromberg 1996 muscle). W = 0.75 is an assumption (typical skeletal-muscle
    # water; not in the tables); myoglobin is not modelled. g = 0.93: Bashkatov 2011 (secondary).
    "muscle": _Recipe(15, 29, {"W": 0.75, "F": 0.0, "M": 0.0}, 0.93,
                      "jacques2013_eq3_water_mixing"),
    # Whole blood: S = 0.75 is the mcxyz blood default, matching the mixed-venous ≈ 75 % of
    # low-quality web sources only; a peer-reviewed forearm venous SO2 is still needed.
    "venous_blood": _Recipe(None, None, {"B": 1.0, "S": 0.75, "W": BLOOD_WATER_FRACTION, "F": 0.0,
                                         "M": 0.0}, None, "friebel2006_hbo2_increment",
                            "bosschaart2014"),
}
TISSUE_NAMES = tuple(_RECIPES)


def _composition(recipe: _Recipe) -> dict[str, float]:
    cells = {}
    if recipe.composition_row is not None:
        table3 = row("tissue_composition_jacques2013_table3", "row", str(recipe.composition_row))
        cells = {key: round(table3[f"{key}_percent"] / 100.0, 12) for key in "BSWFM"}
    values = {key: cells.get(key, math.nan) for key in "BSWFM"}
    for key, value in recipe.fill.items():
        if not math.isnan(values[key]):
            raise ValueError(f"fill must only cover empty Table 3 cells, {key} is given")
        values[key] = value
    return values


def tissue(name: str) -> Tissue:
    """The default `Tissue` for `epidermis | dermis | subcutaneous_fat | muscle | venous_blood`."""
    if name not in _RECIPES:
        raise ValueError(f"name must be one of {TISSUE_NAMES}, got {name!r}")
    recipe = _RECIPES[name]
    c = _composition(recipe)
    composition = dict(blood_fraction=c["B"], saturation=c["S"],
                       water_fraction=round(c["W"] - c["B"] * BLOOD_WATER_FRACTION, 12),
                       fat_fraction=c["F"], melanin_fraction=c["M"])

    if recipe.scattering_model == "bosschaart2014":
        mus, g = whole_blood_scattering(500.0, c["S"])
        scattering = dict(musp500_mm=round(float(mus * (1.0 - g)), 12), f_rayleigh=0.0, b_mie=0.0,
                          g=float(g))
    else:
        table1 = row("scattering_jacques2013_table1", "row", str(recipe.scattering_row))
        scattering = dict(musp500_mm=round(table1["a_prime_cm-1"] / 10.0, 12), f_rayleigh=table1["fRay"],
                          b_mie=table1["bMie"], g=recipe.g)
    return Tissue(name=name, **composition, **scattering, n=recipe.n,
                  scattering_model=recipe.scattering_model)

"""Refractive-index models of the tissues (real part, dimensionless), λ in nm.

A tissue names one model by its `model_id` in `data/refractive_index_models.csv`:
- `ding2006_epidermis_cauchy`, `ding2006_dermis_cauchy` (Ding 2006, fitted 325–1557 nm),
  `matiatou2021_hypodermis` (Matiatou 2021, 450–1551 nm): Cauchy n = A + B/λ² + C/λ⁴, used as
  fitted and extrapolated unchanged to 1700 nm.
- `jacques2013_eq3_water_mixing`: n = n_dry − (n_dry − n_water)·W with W the tissue's total water
  fraction (extravascular water + blood water); the project's choice for muscle, for which no
  dispersion data were found.
- `friebel2006_hbo2_increment`: n = n_water(λ)·(1 + β(λ)·C) with C = 15 g/dL (150 g/L), n_water
  from Segelstein 1981; the choice for blood (Li 2000's Cauchy fit stops at 850 nm). β is measured
  to 1100 nm and held at its 1100 nm value beyond (an assumption).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from materials.tables import row, spectrum
from materials.checks import check_wavelength_nm

CAUCHY_MODELS = ("ding2006_epidermis_cauchy", "ding2006_dermis_cauchy", "matiatou2021_hypodermis")
WATER_MIXING_MODEL = "jacques2013_eq3_water_mixing"
BLOOD_MODEL = "friebel2006_hbo2_increment"
MODELS = (*CAUCHY_MODELS, WATER_MIXING_MODEL, BLOOD_MODEL)
#: Haemoglobin concentration of whole blood in g/dL (the 150 g/L convention of the absorption data).
BLOOD_HB_G_PER_DL = 15.0

_TABLE = "refractive_index_models"


def water_refractive_index(wavelength_nm: ArrayLike, allow_extrapolation: bool = False) -> np.ndarray:
    """Real refractive index of water, Segelstein 1981."""
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    return np.interp(wavelength, *spectrum("water_segelstein1981", "n_real"))


def refractive_index(model: str, wavelength_nm: ArrayLike, total_water_fraction: float | None = None,
                     allow_extrapolation: bool = False) -> np.ndarray:
    """n(λ) of a named model; `total_water_fraction` is needed by the water-mixing model only."""
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    coefficients = row(_TABLE, "model_id", model)
    if model in CAUCHY_MODELS:
        a, b, c = (np.nan_to_num(coefficients[k]) for k in ("A", "B", "C"))
        return a + b / wavelength**2 + c / wavelength**4
    if model == WATER_MIXING_MODEL:
        if total_water_fraction is None or not 0.0 <= total_water_fraction <= 1.0:
            raise ValueError(f"total_water_fraction must be in [0, 1], got {total_water_fraction}")
        n_dry, n_water = coefficients["A"], coefficients["B"]
        return np.full_like(wavelength, n_dry - (n_dry - n_water) * total_water_fraction)
    beta = np.interp(wavelength, *spectrum("hemoglobin_refractive_increment_friebel2006", "beta_dL_per_g"))
    return water_refractive_index(wavelength, allow_extrapolation) * (1.0 + beta * BLOOD_HB_G_PER_DL)


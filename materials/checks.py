"""Input checks shared by the optics library: the wavelength range it answers for, and fractions."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Range covered by measured data for every chromophore (the project's 470–1700 nm band).
SUPPORTED_RANGE_NM = (470.0, 1700.0)
#: Hard limits with `allow_extrapolation=True`: the span of the blood tables (Prahl from 250 nm,
#: Bosschaart to 1995 nm). Outside a table's own coverage its end value is held.
EXTRAPOLATION_RANGE_NM = (250.0, 2000.0)


def check_wavelength_nm(wavelength_nm: ArrayLike, allow_extrapolation: bool = False) -> np.ndarray:
    """Return `wavelength_nm` as a float array, or raise `ValueError` naming the allowed range."""
    try:
        wavelength = np.asarray(wavelength_nm, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("wavelength_nm must be a number or an array of numbers (nm), "
                         f"got {wavelength_nm!r}") from None
    low, high = EXTRAPOLATION_RANGE_NM if allow_extrapolation else SUPPORTED_RANGE_NM
    if wavelength.size == 0:
        raise ValueError("wavelength_nm must hold at least one wavelength")
    if not np.all(np.isfinite(wavelength)) or wavelength.min() < low or wavelength.max() > high:
        bad = wavelength[~(np.isfinite(wavelength) & (wavelength >= low) & (wavelength <= high))]
        hint = "" if allow_extrapolation else (" (allow_extrapolation=True, or --allow-extrapolation, "
                                                "widens it to 250-2000 nm)")
        raise ValueError(f"wavelength_nm must be within {low:g}-{high:g} nm{hint}, got {bad.flat[0]:g}")
    return wavelength


def check_fraction(field: str, value: float) -> float:
    """Return `value` as a float in [0, 1], or raise `ValueError` naming `field` and the range."""
    try:
        fraction = float(value)
    except (TypeError, ValueError):
        fraction = float("nan")
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"{field} must be in [0, 1], got {value!r}")
    return fraction

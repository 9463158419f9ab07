"""Scattering: the Jacques 2013 power law for tissues and Bosschaart 2014's table for whole blood."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from materials.tables import spectrum
from materials.checks import check_fraction, check_wavelength_nm

#: Jacques 2013 recommends eq. (2) over 400–1300 nm; beyond that it is an extrapolation.
POWER_LAW_FIT_RANGE_NM = (400.0, 1300.0)


def reduced_scattering_mm(wavelength_nm: ArrayLike, musp500_mm: float, f_rayleigh: float,
                          b_mie: float, allow_extrapolation: bool = False) -> np.ndarray:
    """μs′ (mm⁻¹) by Jacques 2013 eq. (2): a′[f_Ray (λ/500)^−4 + (1 − f_Ray)(λ/500)^−b_Mie].

    Jacques fitted it over 400–1300 nm; above 1300 nm the curve is an extrapolation (Salomatina
    2006, measured to 1602 nm, is the check).
    """
    x = check_wavelength_nm(wavelength_nm, allow_extrapolation) / 500.0
    return musp500_mm * (f_rayleigh * x ** -4.0 + (1.0 - f_rayleigh) * x ** -b_mie)


def whole_blood_scattering(wavelength_nm: ArrayLike, saturation: float,
                           allow_extrapolation: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(μs in mm⁻¹, g) of whole blood from Bosschaart 2014's Kramers–Kronig/Percus–Yevick model.

    The model is tabulated for SO2 > 98 % and SO2 = 0 %; both are interpolated linearly in
    saturation. g runs from 0.989 at 470 nm to 0.943 at 1700 nm.
    """
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    s = check_fraction("saturation", saturation)
    table = "blood_whole_bosschaart2014"

    def mixed(oxy: str, deoxy: str) -> np.ndarray:
        return (s * np.interp(wavelength, *spectrum(table, oxy))
                + (1.0 - s) * np.interp(wavelength, *spectrum(table, deoxy)))

    mus = mixed("mus_oxy_KKPY_mm-1", "mus_deoxy_KKPY_mm-1")
    g = mixed("g_oxy_KKPY", "g_deoxy_KKPY")
    return mus, g

"""Absorption spectra of the skin chromophores, in mm⁻¹, linearly interpolated from published tables.

Every function takes `wavelength_nm` (scalar or array) and refuses wavelengths outside 470–1700 nm
unless `allow_extrapolation=True` (then 250–2000 nm, each table holding its end value). Sources and
flags are in `data/SOURCES.md`; the choices made where the data leave gaps are documented here.
"""
from __future__ import annotations

import functools

import numpy as np
from numpy.typing import ArrayLike

from materials.tables import row, spectrum
from materials.checks import check_fraction, check_wavelength_nm

#: Water volume fraction of whole blood. Assumption (no table states it): ≈ 0.8 for Hct ≈ 45 %;
#: Bosschaart's whole-blood μa is 0.75–0.84 × pure water at 1425–1475 nm, consistent with it.
#: Used to add the blood's own water below 1000 nm (Prahl's table is haemoglobin only).
BLOOD_WATER_FRACTION = 0.80
#: Prahl's haemoglobin table (150 g/L) is used up to here; Bosschaart 2014 whole blood above.
BLOOD_SPLICE_NM = 1000.0
#: Above the splice Bosschaart is scaled to meet Prahl at 1000 nm; the scale relaxes linearly to 1
#: over this many nm (the two data sets differ by −10 % oxy / −36 % deoxy at 1000 nm).
BLOOD_SPLICE_TAPER_NM = 100.0
#: Melanosome interior μa at 500 nm, both species: 519 cm⁻¹ (Jacques 2013, eq. 8 and section 5.3).
MELANOSOME_MUA500_MM = 51.9
#: Power-law exponents m of μa ∝ λ^−m beyond the Sarna & Swartz data (Jacques 2013, Fig. 12 legend).
EUMELANIN_TAIL_EXPONENT = 2.46
PHEOMELANIN_TAIL_EXPONENT = 3.81
#: Lipid: van Veen 2005 up to its end (1098 nm), the digitized Nachabé-figure curve from 1100 nm
#: (as flagged in SOURCES.md), and below 429 nm where van Veen starts.
LIPID_VANVEEN_RANGE_NM = (429.0, 1098.0)
LIPID_DIGITIZED_FROM_NM = 1100.0

_PRAHL = "hemoglobin_molar_extinction_prahl"
_BOSSCHAART = "blood_whole_bosschaart2014"


def water_mua_mm(wavelength_nm: ArrayLike, allow_extrapolation: bool = False) -> np.ndarray:
    """Pure water μa (mm⁻¹), Segelstein 1981 (room temperature; no 37 °C table is available)."""
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    return np.interp(wavelength, *spectrum("water_segelstein1981", "mua_cm-1")) / 10.0


def _whole_blood(wavelength: np.ndarray, prahl_column: str, bosschaart_column: str) -> np.ndarray:
    """One saturation end-member of whole-blood μa (mm⁻¹), water included, spliced at 1000 nm."""
    prahl = spectrum(_PRAHL, prahl_column)
    water = spectrum("water_segelstein1981", "mua_cm-1")
    bosschaart = spectrum(_BOSSCHAART, bosschaart_column)

    def prahl_with_water(lam: np.ndarray | float) -> np.ndarray:
        return (np.interp(lam, *prahl) + BLOOD_WATER_FRACTION * np.interp(lam, *water)) / 10.0

    scale = prahl_with_water(BLOOD_SPLICE_NM) / np.interp(BLOOD_SPLICE_NM, *bosschaart)
    taper = np.clip(1.0 - (wavelength - BLOOD_SPLICE_NM) / BLOOD_SPLICE_TAPER_NM, 0.0, 1.0)
    above = np.interp(wavelength, *bosschaart) * (1.0 + (scale - 1.0) * taper)
    return np.where(wavelength <= BLOOD_SPLICE_NM, prahl_with_water(wavelength), above)


def blood_mua_mm(wavelength_nm: ArrayLike, saturation: float,
                 allow_extrapolation: bool = False) -> np.ndarray:
    """Whole-blood μa (mm⁻¹) at oxygen saturation `saturation`, **including the blood's own water**.

    ≤ 1000 nm: Prahl's HbO2/Hb at 150 g/L plus `BLOOD_WATER_FRACTION` × water. > 1000 nm:
    Bosschaart et al. 2014 whole blood (which already contains its water), scaled to meet the
    Prahl value at 1000 nm and relaxed back to the plain table by 1100 nm. Linear in saturation
    between the SO2 = 0 and SO2 > 98 % end members.
    """
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    s = check_fraction("saturation", saturation)
    oxy = _whole_blood(wavelength, "mua_blood_HbO2_150gL_cm-1_derived", "mua_oxy_SO2gt98_literature_mm-1")
    deoxy = _whole_blood(wavelength, "mua_blood_Hb_150gL_cm-1_derived", "mua_deoxy_SO2eq0_literature_mm-1")
    return s * oxy + (1.0 - s) * deoxy


def lipid_mua_mm(wavelength_nm: ArrayLike, allow_extrapolation: bool = False,
                 gap_mua_mm: float | None = None) -> np.ndarray:
    """Lipid (fat) μa (mm⁻¹): van Veen 2005 to 1098 nm, the digitized curve 1100–1598 nm.

    No lipid-only data exist from 1598 to 1700 nm (a gap): there μa is `gap_mua_mm`, or, when it is
    None, the last measured value held constant (0.0165 mm⁻¹; the true curve rises toward the
    1710 nm C–H band, so this likely underestimates fat absorption there). The van Veen and
    digitized curves disagree near their junction (0.049 vs 0.020 mm⁻¹ at 1098/1101 nm); the flag
    in SOURCES.md (van Veen below 1098 nm, digitized only 1100–1600 nm) is followed, so μa drops
    there. spectralLIB's fat column is not used (flagged as a placeholder).
    """
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    vv_x, vv_y = spectrum("lipid_absorption_vanveen2005", "mua_cm-1_derived")
    dg_x, dg_y = spectrum("lipid_absorption_digitized_400_1600nm", "mua_cm-1")
    low, high = LIPID_VANVEEN_RANGE_NM
    head, tail = dg_x < low, dg_x >= LIPID_DIGITIZED_FROM_NM
    body = (vv_x >= low) & (vv_x <= high)
    x = np.concatenate([dg_x[head], vv_x[body], dg_x[tail]])
    y = np.concatenate([dg_y[head], vv_y[body], dg_y[tail]]) / 10.0
    mua = np.interp(wavelength, x, y)
    if gap_mua_mm is not None:
        if not gap_mua_mm >= 0.0:
            raise ValueError(f"gap_mua_mm must be >= 0 mm^-1, got {gap_mua_mm:g}")
        mua = np.where(wavelength > x[-1], gap_mua_mm, mua)
    return mua


def _melanosome(wavelength: np.ndarray, species: str, exponent: float) -> np.ndarray:
    """Melanosome μa: Sarna & Swartz shape scaled to 519 cm⁻¹ at 500 nm, power law past the data."""
    x, ext = spectrum("melanin_extinction_sarna_swartz", "ext_cm-1_per_mg_per_mL",
                      where=("species", species))
    shape = np.interp(wavelength, x, ext) / np.interp(500.0, x, ext)
    last = ext[-1] / np.interp(500.0, x, ext)
    tail = last * (wavelength / x[-1]) ** (-exponent)
    return MELANOSOME_MUA500_MM * np.where(wavelength <= x[-1], shape, tail)


def eumelanosome_mua_mm(wavelength_nm: ArrayLike, allow_extrapolation: bool = False) -> np.ndarray:
    """Eumelanin melanosome interior μa (mm⁻¹). Data to 820 nm, then ∝ λ^−2.46 (anchored there)."""
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    return _melanosome(wavelength, "eumelanin", EUMELANIN_TAIL_EXPONENT)


def pheomelanosome_mua_mm(wavelength_nm: ArrayLike, allow_extrapolation: bool = False) -> np.ndarray:
    """Pheomelanin melanosome interior μa (mm⁻¹). Data to 829 nm, then ∝ λ^−3.81 (anchored there)."""
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    return _melanosome(wavelength, "pheomelanin", PHEOMELANIN_TAIL_EXPONENT)


def melanosome_mua_mm(wavelength_nm: ArrayLike, pheomelanin_ratio: float = 0.0,
                      allow_extrapolation: bool = False) -> np.ndarray:
    """μa of a melanosome (mm⁻¹) whose melanin is a fraction `pheomelanin_ratio` pheomelanin."""
    p = check_fraction("pheomelanin_ratio", pheomelanin_ratio)
    eu = eumelanosome_mua_mm(wavelength_nm, allow_extrapolation)
    pheo = pheomelanosome_mua_mm(wavelength_nm, allow_extrapolation) if p > 0.0 else 0.0
    return (1.0 - p) * eu + p * pheo


#: Water volume fraction of the bloodless skin whose absorption Jacques (1998) reports; an
#: ASSUMPTION (typical dermis, Jacques 2013 Table 3 row 8: 65 %) used to refer the baseline to the
#: non-water part of the tissue.
BLOODLESS_SKIN_WATER_FRACTION = 0.65


@functools.cache
def _baseline_parameters() -> dict[str, float]:
    model = row("melanin_absorption_models", "model_id", "jacques1998_baseline_bloodless_skin")
    return {k.strip(): float(v) for k, v in (item.split("=") for item in str(model["parameters"]).split(";"))}


def matrix_mua_mm(wavelength_nm: ArrayLike, allow_extrapolation: bool = False) -> np.ndarray:
    """μa (mm⁻¹) of the tissue matrix (proteins, cells: what is neither blood, water, lipid nor
    melanin), per unit volume of matrix.

    Jacques (1998, OMLC "Skin optics") gives bloodless skin μa = A + B exp(−(λ − C)/D) cm⁻¹ with
    A 0.244, B 85.3, C 154, D 66.2 (350–1100 nm; a secondary but consistent source, see
    data/SOURCES.md). A smooth curve without water bands, it is taken here as the absorption of
    that skin's non-water part, so per unit matrix volume it is divided by
    1 − `BLOODLESS_SKIN_WATER_FRACTION`. Above 1100 nm the exponential term is below 1e-6 mm⁻¹ and
    the constant A is kept: an extrapolation (collagen absorption beyond 1100 nm, e.g. Sekar 2017,
    is not in the data).
    """
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    p = _baseline_parameters()
    skin_cm = p["A"] + p["B"] * np.exp(-(wavelength - p["C"]) / p["D"])
    return skin_cm / 10.0 / (1.0 - BLOODLESS_SKIN_WATER_FRACTION)

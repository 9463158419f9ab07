"""Optical properties of a tissue at any wavelength: μa, μs, g, n (coefficients in mm⁻¹).

μa = B·μa_blood(S) + W·μa_water + F·μa_lipid + M·μa_melanosome + X·μa_matrix, with B, S, W, F, M,
X the tissue's blood, saturation, extravascular water, fat, melanosome and matrix (protein/cell)
fractions; the matrix absorbs as the non-water part of Jacques' (1998) bloodless skin. The renderer uses μs and g directly, so
μs = μs′ / (1 − g).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from materials.refractive import refractive_index
from materials.scattering import reduced_scattering_mm, whole_blood_scattering
from materials.spectra import blood_mua_mm, lipid_mua_mm, matrix_mua_mm, melanosome_mua_mm, water_mua_mm
from materials.tissue import Tissue
from materials.checks import check_wavelength_nm


class OpticalProperties(NamedTuple):
    """Arrays shaped like the wavelength input: μa and μs in mm⁻¹, anisotropy g, refractive index n."""

    mua_mm: np.ndarray
    mus_mm: np.ndarray
    g: np.ndarray
    n: np.ndarray

    @property
    def musp_mm(self) -> np.ndarray:
        """Reduced scattering coefficient μs′ = μs (1 − g), mm⁻¹."""
        return self.mus_mm * (1.0 - self.g)


def absorption_mm(tissue: Tissue, wavelength_nm: ArrayLike, allow_extrapolation: bool = False) -> np.ndarray:
    """Tissue μa (mm⁻¹): the volume-weighted sum of its chromophores."""
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    mua = np.zeros_like(wavelength)
    if tissue.blood_fraction:
        mua += tissue.blood_fraction * blood_mua_mm(wavelength, tissue.saturation, allow_extrapolation)
    if tissue.water_fraction:
        mua += tissue.water_fraction * water_mua_mm(wavelength, allow_extrapolation)
    if tissue.fat_fraction:
        mua += tissue.fat_fraction * lipid_mua_mm(wavelength, allow_extrapolation)
    if tissue.matrix_volume_fraction:
        mua += tissue.matrix_volume_fraction * matrix_mua_mm(wavelength, allow_extrapolation)
    if tissue.melanin_fraction:
        mua += tissue.melanin_fraction * melanosome_mua_mm(wavelength, tissue.pheomelanin_ratio,
                                                           allow_extrapolation)
    return mua


def optical_properties(tissue: Tissue, wavelength_nm: ArrayLike,
                       allow_extrapolation: bool = False) -> OpticalProperties:
    """μa, μs (mm⁻¹), g and n of `tissue`, vectorised over `wavelength_nm` (470–1700 nm unless
    `allow_extrapolation`, then 250–2000 nm)."""
    wavelength = check_wavelength_nm(wavelength_nm, allow_extrapolation)
    mua = absorption_mm(tissue, wavelength, allow_extrapolation)
    if tissue.scattering_model == "bosschaart2014":
        mus_blood, g = whole_blood_scattering(wavelength, tissue.saturation, allow_extrapolation)
        mus = tissue.blood_fraction * mus_blood
    else:
        g = np.full_like(wavelength, tissue.g)
        musp = reduced_scattering_mm(wavelength, tissue.musp500_mm, tissue.f_rayleigh, tissue.b_mie,
                                     allow_extrapolation)
        mus = musp / (1.0 - g)
    if isinstance(tissue.n, str):
        n = refractive_index(tissue.n, wavelength, tissue.total_water_fraction, allow_extrapolation)
    else:
        n = np.full_like(wavelength, tissue.n)
    return OpticalProperties(*(np.asarray(v, dtype=float) for v in (mua, mus, g, n)))

"""Spectral curves: tabulated curves (QE, filter tables) and LED emission spectra.

Wavelengths are in nm. An LED spectrum is normalised to unit area (1/nm), so that the renderer's
per-band radiance (every LED emitting its full radiant intensity at that band) times the spectrum
gives spectral radiance.
"""
from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

GAUSS_SIGMA_PER_FWHM = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


class TabulatedCurve(BaseModel):
    """A curve in [0, 1] sampled at increasing wavelengths (nm), linear between samples, 0 outside."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    wavelength_nm: tuple[Annotated[float, Field(gt=0.0, le=1e5)], ...] = Field(min_length=2)
    values: tuple[Annotated[float, Field(ge=0.0, le=1.0)], ...] = Field(min_length=2)

    @model_validator(mode="after")
    def _check(self) -> "TabulatedCurve":
        if len(self.wavelength_nm) != len(self.values):
            raise ValueError(
                f"values: must have as many entries as wavelength_nm (got {len(self.wavelength_nm)} "
                f"and {len(self.values)})"
            )
        if not np.all(np.diff(self.wavelength_nm) > 0):
            raise ValueError("wavelength_nm: must be strictly increasing")
        if min(self.wavelength_nm) <= 0:
            raise ValueError("wavelength_nm: must be > 0 nm")
        if min(self.values) < 0 or max(self.values) > 1:
            raise ValueError("values: must lie in [0, 1]")
        return self

    def __call__(self, wavelength_nm: np.ndarray | float) -> np.ndarray:
        return np.interp(wavelength_nm, self.wavelength_nm, self.values, left=0.0, right=0.0)

    def support_nm(self) -> tuple[float, float]:
        """The wavelength range (nm) the table covers."""
        return self.wavelength_nm[0], self.wavelength_nm[-1]


class LedSpectrum(BaseModel):
    """Normalised LED emission spectrum s(λ) in 1/nm (∫ s dλ = 1).

    Gaussian with `peak_nm` and `fwhm_nm`, unless `table` (relative emission, any scale) is given,
    in which case the table is normalised to unit area and `peak_nm`/`fwhm_nm` are ignored.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    peak_nm: float = Field(default=940.0, gt=200.0, lt=3000.0)
    fwhm_nm: float = Field(default=40.0, gt=0.0, lt=1000.0)
    table: TabulatedCurve | None = None

    def __call__(self, wavelength_nm: np.ndarray | float) -> np.ndarray:
        lam = np.asarray(wavelength_nm, dtype=float)
        if self.table is not None:
            grid = np.asarray(self.table.wavelength_nm)
            area = np.trapezoid(np.asarray(self.table.values), grid)
            return self.table(lam) / area
        sigma = self.fwhm_nm * GAUSS_SIGMA_PER_FWHM
        return np.exp(-0.5 * ((lam - self.peak_nm) / sigma) ** 2) / (sigma * math.sqrt(2.0 * math.pi))

    def support_nm(self) -> tuple[float, float]:
        """A wavelength range (nm) outside which the emission is negligible (< 1e-7 of the peak)."""
        if self.table is not None:
            return self.table.support_nm()
        half = 6.0 * self.fwhm_nm * GAUSS_SIGMA_PER_FWHM
        return max(self.peak_nm - half, 1.0), self.peak_nm + half

"""Bandpass filter and linear polariser parameters.

The filter's transmission enters the band weights (`quadrature.band_weights`). The polariser is
only described here (principal transmittances T1, T2 and the axis angle); the Mueller-matrix
transport through it is the renderer's job.
Definitions follow Edmund Optics' polariser guide and Newport's bandpass-filter notes
(research/sensors.md §5, §6): FWHM between the half-peak points, CWL midway between them,
blocking as absolute optical density, extinction ratio T1/T2.
"""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator
from scipy.special import erf

from .spectra import TabulatedCurve

ERF_10_90_WIDTH = 1.8124  # the 10 %–90 % rise of 0.5·(1 + erf(x)) spans Δx = 2·erfinv(0.8)


class BandpassFilter(BaseModel):
    """Bandpass interference filter: a measured `table`, or an analytic (cwl, fwhm) passband.

    shape "flat_top": transmission `peak_transmission` between the half-power points
    cwl ± fwhm/2, with error-function edges whose 10–90 % rise is `edge_nm`; "gaussian": a Gaussian
    with that FWHM. Out of band the transmission falls to 10^-blocking_od (absolute OD).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    cwl_nm: float = Field(default=955.0, gt=200.0, lt=3000.0)
    fwhm_nm: float = Field(default=210.0, gt=0.0, lt=2000.0)
    shape: Literal["flat_top", "gaussian"] = "flat_top"
    peak_transmission: float = Field(default=0.9, gt=0.0, le=1.0)
    blocking_od: float = Field(default=5.0, ge=0.0, le=10.0)
    edge_nm: float = Field(default=5.0, gt=0.0, lt=500.0)
    table: TabulatedCurve | None = None

    @model_validator(mode="after")
    def _check(self) -> "BandpassFilter":
        if self.table is None and 10.0 ** (-self.blocking_od) >= self.peak_transmission:
            raise ValueError("blocking_od: must block below peak_transmission (10^-OD < peak_transmission)")
        return self

    def __call__(self, wavelength_nm: np.ndarray | float) -> np.ndarray:
        lam = np.asarray(wavelength_nm, dtype=float)
        if self.table is not None:
            return self.table(lam)
        floor = 10.0 ** (-self.blocking_od)
        if self.shape == "gaussian":
            profile = np.exp(-4.0 * np.log(2.0) * ((lam - self.cwl_nm) / self.fwhm_nm) ** 2)
        else:
            w = self.edge_nm / ERF_10_90_WIDTH
            lo, hi = self.cwl_nm - 0.5 * self.fwhm_nm, self.cwl_nm + 0.5 * self.fwhm_nm
            profile = 0.5 * (erf((lam - lo) / w) - erf((lam - hi) / w))
        return floor + (self.peak_transmission - floor) * profile


class Polarizer(BaseModel):
    """Linear polariser: principal transmittances t1 (max) and t2 (min), axis angle from image +x."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    t1: float = Field(default=0.8, gt=0.0, le=1.0)
    t2: float = Field(default=8e-4, ge=0.0, lt=1.0)
    angle_deg: float = Field(default=0.0, ge=-180.0, le=180.0)

    @model_validator(mode="after")
    def _check(self) -> "Polarizer":
        if self.t2 >= self.t1:
            raise ValueError(f"t2: must be < t1 (got t1={self.t1}, t2={self.t2})")
        return self

    @property
    def extinction_ratio(self) -> float:
        """T1/T2 (the '1/ρp : 1' of the polariser guide); inf for an ideal polariser."""
        return self.t1 / self.t2 if self.t2 > 0 else float("inf")

    @property
    def degree_of_polarization(self) -> float:
        """(T1 − T2)/(T1 + T2)."""
        return (self.t1 - self.t2) / (self.t1 + self.t2)

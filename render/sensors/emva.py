"""EMVA 1288 linear camera model: photo-electrons → digital numbers.

Per pixel (EMVA 1288 Release 4.0, §2): electrons n ~ Poisson(μ_e·(1+PRNU) + μ_I t) clipped at the
saturation capacity, plus a fixed dark offset (DSNU, e⁻) and Gaussian temporal dark noise σ_d (e⁻);
y = offset + K·g·n, rounded and clipped to the bit depth (quantisation noise σ_q² = 1/12 DN²).
K is the system gain (DN/e⁻) at analog gain g = 1; the read noise is kept constant in electrons.
The dark current μ_I doubles every `dark_doubling_k` kelvin above the reference temperature.
"""
from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from .spectra import TabulatedCurve

QUANTISATION_VARIANCE_DN2 = 1.0 / 12.0


class EmvaParameters(BaseModel):
    """EMVA 1288 sensor parameters (electrons e⁻, digital numbers DN, seconds, °C)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    qe: TabulatedCurve
    system_gain_dn_per_e: float = Field(gt=0.0, le=100.0)
    read_noise_e: float = Field(ge=0.0, le=1e5)
    full_well_e: float = Field(gt=0.0, le=1e8)
    bit_depth: int = Field(ge=1, le=16)
    offset_dn: float = Field(default=0.0, ge=0.0, le=65535.0)
    dark_current_e_per_s: float = Field(default=0.0, ge=0.0, le=1e9)
    dark_reference_c: float = Field(default=25.0, ge=-100.0, le=100.0)
    dark_doubling_k: float = Field(default=7.0, gt=0.0, le=50.0)
    temperature_c: float = Field(default=25.0, ge=-100.0, le=100.0)
    prnu_fraction: float = Field(default=0.0, ge=0.0, lt=0.5)
    dsnu_e: float = Field(default=0.0, ge=0.0, le=1e6)
    pattern_seed: int = Field(default=0, ge=0, le=2**63 - 2)  # a stereo pair's right camera uses seed + 1
    gain_min: float = Field(default=1.0, gt=0.0, le=1e4)
    gain_max: float = Field(default=1.0, gt=0.0, le=1e4)
    exposure_min_s: float = Field(default=1e-6, gt=0.0, le=3600.0)
    exposure_max_s: float = Field(default=1.0, gt=0.0, le=3600.0)

    @model_validator(mode="after")
    def _check(self) -> "EmvaParameters":
        if self.offset_dn >= self.max_dn:
            raise ValueError(f"offset_dn: must be < 2^bit_depth - 1 = {self.max_dn} (got {self.offset_dn})")
        if self.gain_max < self.gain_min:
            raise ValueError(f"gain_max: must be >= gain_min (got {self.gain_min}..{self.gain_max})")
        if self.exposure_max_s < self.exposure_min_s:
            raise ValueError(
                f"exposure_max_s: must be >= exposure_min_s (got {self.exposure_min_s}..{self.exposure_max_s})"
            )
        return self

    @property
    def max_dn(self) -> int:
        """Largest digital number, 2^bit_depth − 1."""
        return (1 << self.bit_depth) - 1

    def dark_current_at(self, temperature_c: float | None = None) -> float:
        """Dark current (e⁻/s) at a temperature (°C; default: the sensor's `temperature_c`)."""
        t = self.temperature_c if temperature_c is None else temperature_c
        return self.dark_current_e_per_s * 2.0 ** ((t - self.dark_reference_c) / self.dark_doubling_k)

    def check_exposure(self, exposure_s: float, gain: float) -> None:
        """Raise ValueError when exposure_s or gain lie outside the sensor's ranges."""
        slack = 1e-9  # relative, for exposures computed in floating point
        if not self.exposure_min_s * (1 - slack) <= exposure_s <= self.exposure_max_s * (1 + slack):
            raise ValueError(
                f"exposure_s must lie in [{self.exposure_min_s}, {self.exposure_max_s}] s (got {exposure_s})"
            )
        if not self.gain_min <= gain <= self.gain_max:
            raise ValueError(f"gain must lie in [{self.gain_min}, {self.gain_max}] (got {gain})")


def fixed_patterns(emva: EmvaParameters, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The sensor's PRNU gain map (mean 1) and DSNU offset map (e⁻), fixed by `pattern_seed`."""
    rng = np.random.default_rng(emva.pattern_seed)
    prnu = 1.0 + emva.prnu_fraction * rng.standard_normal(shape)
    dsnu = emva.dsnu_e * rng.standard_normal(shape)
    return np.clip(prnu, 0.0, None), dsnu


def digitise(
    electrons_mean: np.ndarray,
    emva: EmvaParameters,
    exposure_s: float,
    gain: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """One noisy frame (uint16 DN) from mean photo-electrons per pixel (EMVA 1288 model above),
    and the mask of saturated pixels (full well reached or ADC at its maximum)."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator, e.g. numpy.random.default_rng(seed)")
    emva.check_exposure(exposure_s, gain)
    mean = np.asarray(electrons_mean, dtype=np.float64)
    if not np.all(np.isfinite(mean)) or np.any(mean < 0):
        raise ValueError("electrons_mean must be finite and >= 0 e-")
    prnu, dsnu = fixed_patterns(emva, mean.shape)
    expected = mean * prnu + emva.dark_current_at() * exposure_s
    collected = rng.poisson(np.minimum(expected, 4.0 * emva.full_well_e)).astype(np.float64)  # ≫ full well: saturated
    full = collected >= emva.full_well_e
    electrons = np.minimum(collected, emva.full_well_e)
    electrons += dsnu + emva.read_noise_e * rng.standard_normal(mean.shape)
    dn = np.clip(np.rint(emva.offset_dn + emva.system_gain_dn_per_e * gain * electrons), 0, emva.max_dn)
    return dn.astype(np.uint16), full | (dn >= emva.max_dn)

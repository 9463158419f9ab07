"""Radiance at the lens → mean photo-electrons per pixel.

Camera equation for an object far beyond the focal length (magnification ≪ 1): the irradiance on
the sensor is E = L · π/(4 N²) · T_lens (· cos⁴θ off axis), so the photo-electrons in one pixel are
μ_e = Σ_b w_b L_b · π/(4 N²) · T_lens · A_pix · t_exp, with w_b from `quadrature.band_weights`
(which carry QE and λ/(hc)).
"""
from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class Optics(BaseModel):
    """Lens and pixel geometry: f-number, lens transmission, pixel pitch (µm), cos⁴ falloff on/off."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    f_number: float = Field(gt=0.5, le=64.0)
    lens_transmission: float = Field(default=0.9, gt=0.0, le=1.0)
    pixel_pitch_um: float = Field(gt=0.5, le=200.0)
    cos4_falloff: bool = True

    def throughput_m2_sr(self) -> float:
        """π/(4N²) · T_lens · A_pix (m² sr): radiance × this = power on one on-axis pixel."""
        area_m2 = (self.pixel_pitch_um * 1e-6) ** 2
        return math.pi / (4.0 * self.f_number**2) * self.lens_transmission * area_m2


def photoelectrons(
    radiance_bands: np.ndarray,
    weights: np.ndarray,
    optics: Optics,
    exposure_s: float,
    falloff: np.ndarray | None = None,
) -> np.ndarray:
    """Mean photo-electrons per pixel from per-band radiance (B×H×W, W m⁻² sr⁻¹) and weights w_b.

    `falloff` (H×W, e.g. cos⁴θ) multiplies the result when given.
    """
    radiance = np.asarray(radiance_bands, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if radiance.ndim != 3 or radiance.shape[0] != w.size:
        raise ValueError(
            f"radiance_bands must have shape (bands, height, width) with {w.size} bands "
            f"(got shape {radiance.shape})"
        )
    if not np.all(np.isfinite(radiance)) or np.any(radiance < 0):
        raise ValueError("radiance_bands must be finite and >= 0 W m^-2 sr^-1")
    electrons = np.tensordot(w, radiance, axes=1) * (optics.throughput_m2_sr() * exposure_s)
    if falloff is not None:
        electrons *= falloff
    return electrons

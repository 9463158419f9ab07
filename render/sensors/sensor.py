"""An imaging sensor (SWIR or NIR camera): per-band radiance images → one EMVA 1288 frame."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict

from .camera_model import CameraModel, pixel_rays
from .emva import EmvaParameters, digitise
from .filters import BandpassFilter, Polarizer
from .quadrature import band_weights
from .radiometry import Optics, photoelectrons
from .spectra import LedSpectrum


@dataclass(frozen=True)
class Frame:
    """One exposure: `dn` (uint16 H×W), the noise-free photo-electrons per pixel `electrons_mean`
    (scene light only: before PRNU, dark signal, noise and saturation), and `metadata`."""

    dn: np.ndarray
    electrons_mean: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)


def as_band_stack(images: np.ndarray | list[np.ndarray], n_bands: int, name: str = "radiance_bands") -> np.ndarray:
    """Per-band images as a (bands, H, W) float64 array; a single H×W image is accepted for one band."""
    stack = np.asarray(images, dtype=np.float64)
    if stack.ndim == 2 and n_bands == 1:
        stack = stack[None]
    if stack.ndim != 3 or stack.shape[0] != n_bands:
        raise ValueError(f"{name} must have shape (bands, height, width) with {n_bands} bands (got {stack.shape})")
    return stack


def falloff_map(camera: CameraModel, optics: Optics) -> np.ndarray | None:
    """cos⁴ of each pixel ray's angle to the optical axis, or None when the falloff is off."""
    return pixel_rays(camera)[..., 2] ** 4 if optics.cos4_falloff else None


class Sensor(BaseModel):
    """A camera: geometry, optics, EMVA parameters, optional bandpass filter and polariser.

    The filter's transmission is applied in `expose` (band weights); the polariser is only carried
    for the renderer, which does the Mueller transport, and is not applied again here.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    kind: Literal["camera"] = "camera"
    name: str
    camera: CameraModel
    optics: Optics
    emva: EmvaParameters
    filter: BandpassFilter | None = None
    polarizer: Polarizer | None = None

    def expose(
        self,
        radiance_bands: np.ndarray,
        bands_nm: np.ndarray,
        illuminant: LedSpectrum,
        exposure_s: float,
        gain: float,
        rng: np.random.Generator,
    ) -> Frame:
        """A frame from per-band radiance (B×H×W, W m⁻² sr⁻¹) rendered for the LED's full
        radiant intensity at each band λ_b (nm); the LED's spectrum is `illuminant`."""
        bands = np.atleast_1d(np.asarray(bands_nm, dtype=float))
        radiance = as_band_stack(radiance_bands, bands.size)
        if radiance.shape[1:] != (self.camera.height, self.camera.width):
            raise ValueError(
                f"radiance_bands must be {self.camera.height}x{self.camera.width} px per band "
                f"(got {radiance.shape[1]}x{radiance.shape[2]})"
            )
        self.emva.check_exposure(exposure_s, gain)
        weights = band_weights(bands, illuminant, self.filter, self.emva.qe)
        mean = photoelectrons(radiance, weights, self.optics, exposure_s, falloff_map(self.camera, self.optics))
        dn, saturated = digitise(mean, self.emva, exposure_s, gain, rng)
        metadata = {
            "sensor": self.name,
            "exposure_s": exposure_s,
            "gain": gain,
            "bands_nm": bands.tolist(),
            "band_weights": weights.tolist(),
            "system_gain_dn_per_e": self.emva.system_gain_dn_per_e * gain,
            "saturated_fraction": float(np.mean(saturated)),
        }
        return Frame(dn=dn, electrons_mean=mean, metadata=metadata)

    def metered_exposure_s(
        self,
        radiance_bands: np.ndarray,
        bands_nm: np.ndarray,
        illuminant: LedSpectrum,
        roi: np.ndarray,
        full_well_fraction: float,
        percentile: float = 99.0,
    ) -> float:
        """The exposure (s) at which the `percentile` of the noise-free photo-electrons inside `roi`
        (bool H×W) reaches `full_well_fraction` of the full well, clipped to the sensor's exposure
        range: a camera's auto-exposure metering the skin."""
        if not 0.0 < full_well_fraction <= 1.0:
            raise ValueError(f"full_well_fraction must be in (0, 1], got {full_well_fraction}")
        if not np.any(roi):
            raise ValueError("roi: the metering needs at least one skin pixel")
        bands = np.atleast_1d(np.asarray(bands_nm, dtype=float))
        radiance = as_band_stack(radiance_bands, bands.size)
        weights = band_weights(bands, illuminant, self.filter, self.emva.qe)
        per_second = photoelectrons(radiance, weights, self.optics, 1.0, falloff_map(self.camera, self.optics))
        bright = float(np.percentile(per_second[roi], percentile))
        if not bright > 0.0:
            return self.emva.exposure_max_s
        exposure = full_well_fraction * self.emva.full_well_e / bright
        return float(np.clip(exposure, self.emva.exposure_min_s, self.emva.exposure_max_s))

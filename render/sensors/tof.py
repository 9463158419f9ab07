"""AMCW time-of-flight camera (SR4000-like): rendered phasors → 4-tap samples → distance, amplitude, xyz.

The renderer gives per pixel the radiance-weighted phasor sums at the modulation frequency f over
all light paths of optical length L (mm, camera → scene → camera): dc = Σ w, re = Σ w cos(2πfL/c),
im = Σ w sin(2πfL/c), with w in W m⁻² sr⁻¹ for the camera's own LED at full radiant intensity.
Light that scattered under the skin has longer L, so it biases the phase (and depth) as on real
skin; a pixel that sees two surfaces returns an intermediate (flying-pixel) depth.

Taps (electrons): N_k = Q/2 + (c_d/2)·Re[P e^{−iθ_k}], θ_k = kπ/2, Q = κ·dc, P = κ·(re + i·im),
κ the radiance → electron factor over the integration time, c_d the demodulation contrast. Each tap
gets the EMVA 1288 noise of `emva.digitise`. Phase φ = atan2(N1 − N3, N0 − N2) wrapped to [0, 2π),
radial distance d = c φ/(4π f) in [0, c/(2f)), amplitude A = |(N0 − N2) + i(N1 − N3)|/2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from .camera_model import CameraModel, pixel_rays
from .emva import QUANTISATION_VARIANCE_DN2, EmvaParameters, digitise
from .filters import BandpassFilter
from .quadrature import band_weights
from .radiometry import Optics
from .sensor import as_band_stack, falloff_map
from .spectra import LedSpectrum

SPEED_OF_LIGHT_MM_S = 2.99792458e11
SR4000_INTEGRATION_BASE_S = 0.300e-3  # T = 0.300 ms + N × 0.100 ms (Player "swissranger" driver docs)
SR4000_INTEGRATION_STEP_S = 0.100e-3
U16_MAX = 0xFFFF


def integration_time_s(register: int, max_register: int = 255) -> float:
    """SR4000 integration time (s) for register value N: 0.300 ms + N · 0.100 ms."""
    if not isinstance(register, (int, np.integer)) or not 0 <= register <= max_register:
        raise ValueError(f"integration_register must be an integer in [0, {max_register}] (got {register!r})")
    return SR4000_INTEGRATION_BASE_S + int(register) * SR4000_INTEGRATION_STEP_S


def unambiguous_range_mm(modulation_frequency_hz: float) -> float:
    """d_max = c/(2f) in mm (30 MHz → 4997 mm)."""
    return SPEED_OF_LIGHT_MM_S / (2.0 * modulation_frequency_hz)


def phasor_depth_mm(re: np.ndarray, im: np.ndarray, modulation_frequency_hz: float) -> np.ndarray:
    """Radial distance (mm) encoded by the phasor re + i·im: c·φ/(4πf), φ wrapped to [0, 2π)."""
    phase = np.mod(np.arctan2(im, re), 2.0 * math.pi)
    return SPEED_OF_LIGHT_MM_S * phase / (4.0 * math.pi * modulation_frequency_hz)


def decode_distance_mm(distance_u16: np.ndarray, modulation_frequency_hz: float) -> np.ndarray:
    """SR4000 distance encoding: 0 … 0xFFFF maps linearly to 0 … d_max (mm)."""
    return np.asarray(distance_u16, dtype=np.float64) * (unambiguous_range_mm(modulation_frequency_hz) / U16_MAX)


def phasors_from_transient(
    histogram: np.ndarray, bin_edges_mm: np.ndarray, modulation_frequency_hz: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(dc, re, im) from a transient histogram (..., bins) over optical path length bins (mm).

    Light is taken as uniform within each bin, so each bin's phasor is its centre's times
    sinc(kΔL/2), k = 2πf/c.
    """
    hist = np.asarray(histogram, dtype=np.float64)
    edges = np.asarray(bin_edges_mm, dtype=np.float64)
    if edges.ndim != 1 or edges.size != hist.shape[-1] + 1 or not np.all(np.diff(edges) > 0):
        raise ValueError(
            f"bin_edges_mm must be {hist.shape[-1] + 1} increasing path lengths (mm) for "
            f"{hist.shape[-1]} bins (got shape {edges.shape})"
        )
    k = 2.0 * math.pi * modulation_frequency_hz / SPEED_OF_LIGHT_MM_S
    centres, widths = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
    factor = np.sinc(k * widths / (2.0 * math.pi))  # numpy's sinc(x) = sin(πx)/(πx)
    return hist.sum(axis=-1), hist @ (factor * np.cos(k * centres)), hist @ (factor * np.sin(k * centres))


def four_tap_means(
    q_e: np.ndarray, p_re: np.ndarray, p_im: np.ndarray, demodulation_contrast: float
) -> tuple[np.ndarray, ...]:
    """Mean electrons of the taps θ_k = 0, π/2, π, 3π/2: Q/2 + (c_d/2)·Re[P e^{−iθ_k}] (clipped ≥ 0)."""
    half = 0.5 * demodulation_contrast
    means = (0.5 * q_e + half * p_re, 0.5 * q_e + half * p_im, 0.5 * q_e - half * p_re, 0.5 * q_e - half * p_im)
    return tuple(np.maximum(m, 0.0) for m in means)


class TofIllumination(BaseModel):
    """The camera's own modulated LEDs: spectrum, on-axis radiant intensity (W/sr), cos^m beam."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    spectrum: LedSpectrum
    radiant_intensity_w_sr: float = Field(gt=0.0, le=1e3)
    half_angle_deg: float = Field(ge=0.5, lt=90.0)  # narrower: cos^m loses all precision (as scenes.LedArray)

    @property
    def cos_exponent(self) -> float:
        """m of I(θ) = I0 cos^m θ with I(half_angle) = I0/2."""
        return math.log(0.5) / math.log(math.cos(math.radians(self.half_angle_deg)))


@dataclass(frozen=True)
class TofFrame:
    """One TOF measurement (H×W maps; xyz in the OpenCV camera frame, mm)."""

    distance_mm: np.ndarray  # radial distance along the pixel ray, wrapped to [0, d_max)
    amplitude_dn: np.ndarray
    confidence: np.ndarray  # [0, 1]; 0 where a tap saturated
    depth_sigma_mm: np.ndarray  # shot + read noise estimate from the measured taps
    xyz_mm: np.ndarray  # H×W×3
    saturated: np.ndarray  # bool
    taps_dn: np.ndarray  # 4×H×W uint16
    distance_u16: np.ndarray
    amplitude_u16: np.ndarray
    confidence_u16: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)


class TofCamera(BaseModel):
    """AMCW TOF camera: geometry, optics, EMVA pixel, illumination and modulation settings."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    kind: Literal["tof"] = "tof"
    name: str
    camera: CameraModel
    optics: Optics
    emva: EmvaParameters
    filter: BandpassFilter | None = None
    illumination: TofIllumination
    modulation_frequency_mhz: float = Field(gt=0.0, le=1000.0)
    allowed_modulation_mhz: tuple[Annotated[float, Field(gt=0.0, le=1000.0)], ...] = Field(min_length=1)
    demodulation_contrast: float = Field(gt=0.0, le=1.0)
    max_integration_register: int = Field(default=255, ge=0, le=65535)
    confidence_sigma_mm: float = Field(gt=0.0, le=10000.0)

    @model_validator(mode="after")
    def _check(self) -> "TofCamera":
        if not any(math.isclose(self.modulation_frequency_mhz, f) for f in self.allowed_modulation_mhz):
            raise ValueError(
                f"modulation_frequency_mhz: must be one of {list(self.allowed_modulation_mhz)} MHz "
                f"(got {self.modulation_frequency_mhz})"
            )
        registers = self.max_integration_register
        shortest, longest = integration_time_s(0, registers), integration_time_s(registers, registers)
        if shortest < self.emva.exposure_min_s * (1 - 1e-9) or longest > self.emva.exposure_max_s * (1 + 1e-9):
            raise ValueError(
                f"emva: exposure_min_s..exposure_max_s must cover the integration times {shortest}..{longest} s "
                f"of registers 0..max_integration_register"
            )
        return self

    @property
    def modulation_frequency_hz(self) -> float:
        return self.modulation_frequency_mhz * 1e6

    @property
    def unambiguous_range_mm(self) -> float:
        return unambiguous_range_mm(self.modulation_frequency_hz)

    def integration_time_s(self, integration_register: int) -> float:
        """Integration time (s) for a register value (SR4000 law)."""
        return integration_time_s(integration_register, self.max_integration_register)

    def nearest_integration_register(self, integration_s: float) -> int:
        """The register value whose integration time (SR4000 law) is nearest `integration_s` (s),
        not checked against the register range."""
        return int(round((integration_s - SR4000_INTEGRATION_BASE_S) / SR4000_INTEGRATION_STEP_S))

    def _depth_sigma_mm(self, mean_tap_dn: np.ndarray, amplitude_dn: np.ndarray) -> np.ndarray:
        """Shot + read + quantisation noise of the phase, from the measured taps, as depth (mm).

        var(N0 − N2) = 2K·(mean tap − offset) + 2(K²σ_d² + σ_q²) DN²; σ_φ = √var / (2A).
        """
        gain = self.emva.system_gain_dn_per_e
        signal = np.maximum(mean_tap_dn - self.emva.offset_dn, 0.0)
        read_variance = (gain * self.emva.read_noise_e) ** 2 + QUANTISATION_VARIANCE_DN2
        with np.errstate(divide="ignore"):
            sigma_phase = np.sqrt(2.0 * gain * signal + 2.0 * read_variance) / (2.0 * amplitude_dn)
        return SPEED_OF_LIGHT_MM_S * sigma_phase / (4.0 * math.pi * self.modulation_frequency_hz)

    def measure(
        self,
        dc: np.ndarray,
        re: np.ndarray,
        im: np.ndarray,
        bands_nm: np.ndarray,
        integration_register: int,
        rng: np.random.Generator,
    ) -> TofFrame:
        """One frame from per-band phasor sums (B×H×W, or H×W for one band) at bands λ_b (nm)."""
        t_int = self.integration_time_s(integration_register)
        bands = np.atleast_1d(np.asarray(bands_nm, dtype=float))
        dc_b, re_b, im_b = (as_band_stack(a, bands.size, n) for a, n in ((dc, "dc"), (re, "re"), (im, "im")))
        shape = (self.camera.height, self.camera.width)
        if dc_b.shape[1:] != shape or re_b.shape != dc_b.shape or im_b.shape != dc_b.shape:
            raise ValueError(f"dc, re and im must each be {shape[0]}x{shape[1]} px per band")
        if np.any(dc_b < 0) or np.any(re_b**2 + im_b**2 > (dc_b * (1.0 + 1e-6)) ** 2):
            raise ValueError("dc must be >= 0 and re² + im² <= dc² (a phasor sum cannot exceed its dc)")
        weights = band_weights(bands, self.illumination.spectrum, self.filter, self.emva.qe)
        kappa = weights * (self.optics.throughput_m2_sr() * t_int)
        falloff = falloff_map(self.camera, self.optics)
        scale = 1.0 if falloff is None else falloff
        q_e, p_re, p_im = (np.tensordot(kappa, a, axes=1) * scale for a in (dc_b, re_b, im_b))
        taps, saturated = [], np.zeros(shape, dtype=bool)
        for mean in four_tap_means(q_e, p_re, p_im, self.demodulation_contrast):
            tap, sat = digitise(mean, self.emva, t_int, 1.0, rng)
            taps.append(tap)
            saturated |= sat
        taps_dn = np.stack(taps)
        y = taps_dn.astype(np.float64)
        i_dn, q_dn = y[0] - y[2], y[1] - y[3]
        distance = phasor_depth_mm(i_dn, q_dn, self.modulation_frequency_hz)
        amplitude = 0.5 * np.hypot(i_dn, q_dn)
        sigma = self._depth_sigma_mm(y.mean(axis=0), amplitude)
        invalid = saturated | (amplitude == 0)
        confidence = np.where(invalid, 0.0, 1.0 / (1.0 + (sigma / self.confidence_sigma_mm) ** 2))
        d_max = self.unambiguous_range_mm
        return TofFrame(
            distance_mm=distance,
            amplitude_dn=amplitude,
            confidence=confidence,
            depth_sigma_mm=sigma,
            xyz_mm=distance[..., None] * pixel_rays(self.camera),
            saturated=saturated,
            taps_dn=taps_dn,
            distance_u16=np.clip(np.rint(distance / d_max * U16_MAX), 0, U16_MAX).astype(np.uint16),
            amplitude_u16=np.clip(np.rint(amplitude), 0, U16_MAX).astype(np.uint16),
            confidence_u16=np.rint(confidence * U16_MAX).astype(np.uint16),
            metadata={
                "sensor": self.name,
                "modulation_frequency_hz": self.modulation_frequency_hz,
                "integration_register": int(integration_register),
                "integration_time_s": t_int,
                "unambiguous_range_mm": d_max,
                "bands_nm": bands.tolist(),
                "band_weights": weights.tolist(),
            },
        )

"""EMVA 1288 photon-transfer analysis of flat-field frame pairs.

For each exposure two bright frames A, B and two dark frames give (EMVA 1288 R4.0 §6.3):
mean μ_y = ⟨A + B⟩/2 and temporal variance σ_y² = var(A − B)/2 (the frame difference removes
fixed-pattern noise). The photon-transfer line is σ_y² = K²σ_d² + σ_q² + K (μ_y − μ_y.dark); the
system gain K is the slope of σ_y² − σ_y.dark² against μ_y − μ_y.dark. Only points up to
`fit_max_fraction` of the saturation signal (where the variance peaks) are fitted.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .emva import QUANTISATION_VARIANCE_DN2


@dataclass(frozen=True)
class PhotonTransfer:
    """Per-exposure points and the fitted lines (DN, DN², DN/e⁻)."""

    signal_dn: np.ndarray  # μ_y − μ_y.dark
    variance_dn2: np.ndarray  # σ_y²
    dark_variance_dn2: np.ndarray  # σ_y.dark²
    fitted: np.ndarray  # bool, points used in the fits
    gain_dn_per_e: float  # K: slope of σ_y² − σ_y.dark² vs signal (through the origin)
    slope_dn_per_e: float  # slope of the line σ_y² vs signal
    intercept_dn2: float  # its intercept, K²σ_d² + σ_q²
    read_noise_e: float  # σ_d = sqrt(intercept − σ_q²)/K


def _mean_and_temporal_variance(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    a64, b64 = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a64.shape != b64.shape:
        raise ValueError(f"frame pairs must have equal shapes (got {a64.shape} and {b64.shape})")
    mean = 0.5 * (a64.mean() + b64.mean())
    diff = a64 - b64
    return float(mean), float(0.5 * np.mean((diff - diff.mean()) ** 2))


def photon_transfer(
    bright_pairs: Sequence[tuple[np.ndarray, np.ndarray]],
    dark_pairs: Sequence[tuple[np.ndarray, np.ndarray]],
    fit_max_fraction: float = 0.7,
) -> PhotonTransfer:
    """Mean–variance photon-transfer analysis; pair i of bright and dark frames share an exposure.

    The series must reach saturation (the variance maximum marks the saturation signal).
    """
    if len(bright_pairs) != len(dark_pairs) or len(bright_pairs) < 3:
        raise ValueError(
            f"bright_pairs and dark_pairs must list the same >= 3 exposures (got {len(bright_pairs)} "
            f"and {len(dark_pairs)})"
        )
    if not 0.1 <= fit_max_fraction <= 1.0:
        raise ValueError(f"fit_max_fraction must lie in [0.1, 1] (got {fit_max_fraction})")
    bright = np.array([_mean_and_temporal_variance(a, b) for a, b in bright_pairs])
    dark = np.array([_mean_and_temporal_variance(a, b) for a, b in dark_pairs])
    signal = bright[:, 0] - dark[:, 0]
    variance, dark_variance = bright[:, 1], dark[:, 1]
    saturation_signal = signal[int(np.argmax(variance))]
    fitted = signal <= fit_max_fraction * saturation_signal
    if fitted.sum() < 2:
        raise ValueError("bright_pairs need at least 2 exposures below fit_max_fraction of saturation")
    x, excess = signal[fitted], (variance - dark_variance)[fitted]
    gain = float(np.dot(x, excess) / np.dot(x, x))
    slope, intercept = np.polyfit(x, variance[fitted], 1)
    read_noise = float(np.sqrt(max(intercept - QUANTISATION_VARIANCE_DN2, 0.0)) / gain)
    return PhotonTransfer(
        signal_dn=signal,
        variance_dn2=variance,
        dark_variance_dn2=dark_variance,
        fitted=fitted,
        gain_dn_per_e=gain,
        slope_dn_per_e=float(slope),
        intercept_dn2=float(intercept),
        read_noise_e=read_noise,
    )

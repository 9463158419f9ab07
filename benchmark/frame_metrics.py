"""Small metric functions of a rendered frame's Monte Carlo error, from two renders with two seeds.

With L1, L2 two independent renders of the same frame and s1, s2 their written per-pixel standard
errors:
* the render error of one frame, e = (L1 − L2) / √2 / L̄ (relative; L̄ = (L1 + L2)/2);
* the written error's calibration: z = (L1 − L2) / √(s1² + s2²) should be a standard normal: its
  robust spread median|z| / 0.6745 near 1, and |z| > 4 on ~6e-5 of the pixels;
* the coherent part along the veins: within a band around the veins, σ_near · √max(ρ_along −
  ρ_across, 0), ρ the lag-5 autocorrelations of e along the limb and across it (white noise: 0).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["relative_error", "error_percentiles", "z_calibration", "lag_autocorrelation", "coherent_part"]

#: median |z| of a standard normal.
MAD_NORMAL = 0.6744897501960817


def relative_error(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """e = (L1 − L2) / √2 / L̄ per pixel: one render's relative error (0 where L̄ is 0)."""
    mean = 0.5 * (first + second)
    return np.where(mean > 0, (first - second) / math.sqrt(2.0) / np.where(mean > 0, mean, 1.0), 0.0)


def error_percentiles(error: np.ndarray, mask: np.ndarray, percentiles=(50, 90, 99)) -> dict[str, float]:
    """Percentiles of |e| over the masked pixels, keyed 'p50', 'p90', ..."""
    values = np.abs(error[mask])
    return {f"p{p:g}": float(np.percentile(values, p)) for p in percentiles}


def z_calibration(first: np.ndarray, second: np.ndarray, se_first: np.ndarray, se_second: np.ndarray,
                  mask: np.ndarray, tail: float = 4.0) -> dict[str, float]:
    """The robust spread of z = (L1 − L2)/√(s1² + s2²) over the mask (1 when the written errors are
    right) and the fraction of pixels with |z| > `tail`."""
    combined = np.hypot(se_first, se_second)[mask]
    z = (first - second)[mask] / np.where(combined > 0, combined, np.inf)
    return {"robust_spread": float(np.median(np.abs(z)) / MAD_NORMAL), "tail_fraction": float(np.mean(np.abs(z) > tail))}


def lag_autocorrelation(field: np.ndarray, mask: np.ndarray, lag: int, axis: int) -> float:
    """Autocorrelation at `lag` pixels along image `axis` over the pixel pairs both in `mask`."""
    n = field.shape[axis]
    head = [slice(None)] * 2
    tail = [slice(None)] * 2
    head[axis], tail[axis] = slice(0, n - lag), slice(lag, n)
    a, b = field[tuple(head)], field[tuple(tail)]
    both = mask[tuple(head)] & mask[tuple(tail)]
    if both.sum() < 2:
        return 0.0
    mean = field[mask].mean()
    a, b = a[both] - mean, b[both] - mean
    return float(np.sum(a * b) / math.sqrt(np.sum(a * a) * np.sum(b * b)))


def coherent_part(error: np.ndarray, near: np.ndarray, along_axis: int, lag: int = 5) -> dict[str, float]:
    """σ of e within the band `near` and its part coherent along the limb, σ·√max(ρ_along − ρ_across, 0)."""
    sigma = float(np.std(error[near])) if near.any() else 0.0
    along = lag_autocorrelation(error, near, lag, along_axis)
    across = lag_autocorrelation(error, near, lag, 1 - along_axis)
    return {"sigma_near": sigma, "rho_along": along, "rho_across": across,
            "coherent": sigma * math.sqrt(max(along - across, 0.0))}

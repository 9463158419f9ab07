"""Shared pieces of the transcriptions: sampled Gaussian-derivative filtering and Otsu's threshold.

Gaussian derivatives of order n at scale sigma are sampled on t = -R..R, R = int(4 sigma + 0.5), as
(d/dt)^n of the Gaussian normalised to unit sum: 1, -t/sigma^2, (t^2 - sigma^2)/sigma^4 times it; the
filter is the convolution sum_t k(t) f(i - t), separable over rows and columns; borders either
replicated ('nearest') or mirrored with the edge pixel repeated ('reflect').
"""
from __future__ import annotations

import numpy as np


def derivative_kernel(sigma: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """(t, k(t)) of the sampled Gaussian derivative of `order` (0, 1 or 2)."""
    radius = int(4.0 * sigma + 0.5)
    t = np.arange(-radius, radius + 1, dtype=np.float64)
    g = np.exp(-(t**2) / (2.0 * sigma**2))
    g /= g.sum()
    factor = {0: np.ones_like(t), 1: -t / sigma**2, 2: (t**2 - sigma**2) / sigma**4}[order]
    return t.astype(int), factor * g


def _along(image: np.ndarray, sigma: float, order: int, axis: int, border: str) -> np.ndarray:
    taps, kernel = derivative_kernel(sigma, order)
    radius = int(taps[-1])
    pad = [(0, 0), (0, 0)]
    pad[axis] = (radius, radius)
    padded = np.pad(image, pad, mode={"nearest": "edge", "reflect": "symmetric"}[border])
    n = image.shape[axis]
    out = np.zeros_like(image, dtype=np.float64)
    for t, k in zip(taps, kernel):  # out[i] = sum_t k(t) f(i - t)
        start = radius - t
        out += k * (padded[start : start + n] if axis == 0 else padded[:, start : start + n])
    return out


def gaussian_derivative(image: np.ndarray, sigma: float, order_rows: int, order_cols: int, border: str) -> np.ndarray:
    """d^(order_rows + order_cols) / dr^order_rows dc^order_cols of the Gaussian-smoothed image."""
    along_rows = _along(np.asarray(image, dtype=np.float64), sigma, order_rows, 0, border)
    return _along(along_rows, sigma, order_cols, 1, border)


def otsu_mask(values: np.ndarray, roi: np.ndarray) -> np.ndarray:
    """Otsu (1979): the ROI's values quantised to 256 levels over their range; the level k* that maximises
    the between-class variance sigma_B^2(k) = (mu_T omega(k) - mu(k))^2 / (omega(k) (1 - omega(k))) (his
    Eq. (18)); the pixels above it. The first maximum wins."""
    v = np.asarray(values, dtype=np.float64)
    inside = v[roi]
    lo, hi = inside.min(), inside.max()
    if hi <= lo:
        return np.zeros(v.shape, dtype=bool)
    levels = np.rint((v - lo) * 255.0 / (hi - lo))
    return roi & (levels > otsu_level(levels[roi]))


def otsu_level(levels: np.ndarray) -> int:
    """Otsu's level k* of integer levels 0..255: the class of levels <= k* is the darker one."""
    counts = [0] * 256
    for level in np.ravel(levels):
        counts[int(level)] += 1
    total = float(sum(counts))
    p = [c / total for c in counts]
    mu_t = sum(i * p[i] for i in range(256))
    best_k, best = 0, -1.0
    omega, mu = 0.0, 0.0
    for k in range(256):
        omega += p[k]
        mu += k * p[k]
        if omega < 1e-7 or omega > 1.0 - 1e-7:
            continue
        between = (mu_t * omega - mu) ** 2 / (omega * (1.0 - omega))
        if between > best:
            best, best_k = between, k
    return best_k


def above_positive_median(values: np.ndarray) -> np.ndarray:
    """values > the median of the positive values (all False when none is positive)."""
    positive = sorted(float(x) for x in np.ravel(values) if x > 0)
    if not positive:
        return np.zeros(np.shape(values), dtype=bool)
    n = len(positive)
    median = positive[n // 2] if n % 2 else 0.5 * (positive[n // 2 - 1] + positive[n // 2])
    return np.asarray(values) > median

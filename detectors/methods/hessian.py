"""Fast Gaussian-scale Hessians of 2-D images and their closed-form eigen-decomposition (float32, OpenCV)."""
from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import cv2
import numpy as np

from detectors import preprocess


class Hessian(NamedTuple):
    """Second derivatives of a Gaussian-smoothed image, scale-normalised (multiplied by sigma^2)."""

    xx: np.ndarray
    xy: np.ndarray
    yy: np.ndarray


@lru_cache(maxsize=32)
def _kernels(sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    half = max(1, math.ceil(4 * sigma))
    t = np.arange(-half, half + 1, dtype=np.float64)
    g = np.exp(-(t**2) / (2 * sigma**2))
    g /= g.sum()
    g1 = -t / sigma**2 * g  # d/dt of the sampled Gaussian, reversed below for correlation
    g2 = (t**2 - sigma**2) / sigma**4 * g
    g2 -= g2.mean()  # a constant image has zero curvature
    return g.astype(np.float32), g1[::-1].astype(np.float32).copy(), g2.astype(np.float32)


#: Second and central first differences (the latter reversed for OpenCV's correlation).
_SECOND_DIFF = np.array([1.0, -2.0, 1.0], np.float32)
_CENTRAL_DIFF = np.array([0.5, 0.0, -0.5], np.float32)
_ONE = np.array([1.0], np.float32)

#: Scales from here up to twice this (pixels) use a blur followed by differences at full resolution.
DIFFERENCES_MIN_SIGMA_PX = 4.0


def hessian(image: np.ndarray, sigma: float) -> Hessian:
    """sigma^2 times the Hessian of G_sigma * image (replicated borders).

    sigma < 4 px: sampled Gaussian-derivative kernels on +-4 sigma (within 0.1 % of the continuous
    filters' peak response). 4 <= sigma < 8 px: a Gaussian blur followed by second/central differences,
    the blur narrowed by the differences' own variance (1/4 px^2): within 1.1 % (0.6 % from 6 px), 3x
    faster. sigma >= 8 px: the kernels run on a copy decimated by f = 2^floor(log2(sigma/4)) (>= 4 px per
    sigma remain; the block average's variance (f^2 - 1)/12 is deducted) and the components are
    interpolated back: within 3 %, 5-10x faster.
    """
    if sigma <= 0:
        raise ValueError(f"sigma: must be > 0 pixels, got {sigma}")
    img = np.ascontiguousarray(image, dtype=np.float32)
    factor = 2 ** max(0, math.floor(math.log2(sigma / DIFFERENCES_MIN_SIGMA_PX)))
    s2 = sigma * sigma / (factor * factor)

    def filtered(src: np.ndarray, kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
        out = cv2.sepFilter2D(src, cv2.CV_32F, kx, ky, borderType=cv2.BORDER_REPLICATE) * np.float32(s2)
        return out if factor == 1 else preprocess.upsample(out, factor, img.shape)

    if factor == 1 and sigma >= DIFFERENCES_MIN_SIGMA_PX:
        blurred = cv2.GaussianBlur(img, (0, 0), math.sqrt(sigma**2 - 0.25), borderType=cv2.BORDER_REPLICATE)
        return Hessian(
            filtered(blurred, _SECOND_DIFF, _ONE),
            filtered(blurred, _CENTRAL_DIFF, _CENTRAL_DIFF),
            filtered(blurred, _ONE, _SECOND_DIFF),
        )
    src = img if factor == 1 else preprocess.decimate(img, factor)
    g, g1, g2 = _kernels(math.sqrt(sigma**2 - (factor**2 - 1) / 12) / factor)
    return Hessian(filtered(src, g2, g), filtered(src, g1, g1), filtered(src, g, g2))


def eigenvalues(h: Hessian) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form eigenvalues l1 >= l2 (signed) of a Hessian field."""
    half_trace = 0.5 * (h.xx + h.yy)
    half_diff = 0.5 * (h.xx - h.yy)
    radius = np.sqrt(half_diff * half_diff + h.xy * h.xy)
    return half_trace + radius, half_trace - radius


def principal_direction(h: Hessian) -> tuple[np.ndarray, np.ndarray]:
    """Unit eigenvector (x, y components; image y down) of the larger eigenvalue l1, without trigonometry:
    (l1 - h_yy, h_xy) normalised, and (0, 1) where that vanishes (h_xy = 0 and h_xx < h_yy)."""
    half_diff = 0.5 * (h.xx - h.yy)
    ux = half_diff + np.sqrt(half_diff * half_diff + h.xy * h.xy)
    norm = np.sqrt(ux * ux + h.xy * h.xy)
    degenerate = norm <= np.float32(1e-30)
    inverse = np.float32(1.0) / np.where(degenerate, np.float32(1.0), norm)
    return np.where(degenerate, np.float32(0.0), ux * inverse), np.where(degenerate, np.float32(1.0), h.xy * inverse)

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


class Eigen(NamedTuple):
    """Eigenvalues l1 >= l2 (signed) of a 2 x 2 symmetric field and the angle (rad, from +x towards +y,
    image y pointing down) of l1's eigenvector."""

    l1: np.ndarray
    l2: np.ndarray
    angle1: np.ndarray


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


def hessian(image: np.ndarray, sigma: float) -> Hessian:
    """sigma^2 times the Hessian of G_sigma * image (replicated borders).

    Sampled Gaussian-derivative kernels on +-4 sigma (within 0.3 % of the continuous filters). From
    sigma = 8 px on the filtering runs on a copy decimated by f = 2^floor(log2(sigma/4)) (>= 4 px per sigma
    remain; the block average's variance (f^2 - 1)/12 is deducted) and the components are interpolated
    back, within 2.5 % of the full-resolution filters' peak response and 3-5x faster.
    """
    if sigma <= 0:
        raise ValueError(f"sigma: must be > 0 pixels, got {sigma}")
    img = np.ascontiguousarray(image, dtype=np.float32)
    factor = 2 ** max(0, math.floor(math.log2(sigma / 4)))
    src = img if factor == 1 else preprocess.decimate(img, factor)
    g, g1, g2 = _kernels(math.sqrt(sigma**2 - (factor**2 - 1) / 12) / factor if factor > 1 else float(sigma))
    scale = np.float32(sigma * sigma / (factor * factor))

    def component(kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
        out = cv2.sepFilter2D(src, cv2.CV_32F, kx, ky, borderType=cv2.BORDER_REPLICATE) * scale
        return out if factor == 1 else preprocess.upsample(out, factor, img.shape)

    return Hessian(component(g2, g), component(g1, g1), component(g, g2))


def eigen(h: Hessian) -> Eigen:
    """Closed-form eigenvalues (l1 >= l2) and l1's eigenvector angle of a Hessian field."""
    half_trace = 0.5 * (h.xx + h.yy)
    half_diff = 0.5 * (h.xx - h.yy)
    radius = np.sqrt(half_diff * half_diff + h.xy * h.xy)
    return Eigen(half_trace + radius, half_trace - radius, 0.5 * np.arctan2(2.0 * h.xy, h.xx - h.yy))

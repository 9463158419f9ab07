"""Line filter: Sato, Nakajima, Shiraga, Atsumi, Yoshida, Koller, Gerig & Kikinis (1998),
"Three-dimensional multi-scale line filter for segmentation and visualization of curvilinear structures
in medical images", Medical Image Analysis 2(2), 143-168, reduced to 2-D.

For bright lines, with eigenvalues l1 >= l2 of the sigma^2-normalised Hessian (the paper's multi-scale
integration takes the maximum of sigma^2-normalised responses):
  lambda = |l2| (1 + l1/|l2|)^gamma          if l2 < l1 <= 0,
  lambda = |l2| (1 - alpha l1/|l2|)^gamma    if l2 < 0 < l1 < |l2| / alpha,
  lambda = 0                                  otherwise,
the paper's line measure with its third (along-line) eigenvalue dropped; gamma = 1, alpha = 0.25. Dark
veins are the bright lines of the negated image. The mask: Otsu's threshold in the ROI (the benchmark's).
"""
from __future__ import annotations

import numpy as np

from .hessian2d import eigenvalues
from .kernels import otsu_mask


def line_measure(image: np.ndarray, sigmas: tuple[float, ...], gamma: float = 1.0, alpha: float = 0.25) -> np.ndarray:
    h, w = image.shape
    best = np.zeros((h, w))
    for sigma in sigmas:
        ev = eigenvalues(-np.asarray(image, dtype=np.float64), sigma)
        for i in range(h):
            for j in range(w):
                l1, l2 = ev[i][j]
                depth = abs(l2)
                if l2 < l1 <= 0:
                    v = depth * (1 + l1 / depth) ** gamma
                elif l2 < 0 < l1 < depth / alpha:
                    v = depth * (1 - alpha * l1 / depth) ** gamma
                else:
                    v = 0.0
                best[i, j] = max(best[i, j], v)
    return best


def sato_mask(image: np.ndarray, roi: np.ndarray, sigmas: tuple[float, ...], gamma: float = 1.0) -> np.ndarray:
    """The mask; gamma = 0 (not the paper) drops the shape factor."""
    return otsu_mask(line_measure(image, sigmas, gamma=gamma), roi)

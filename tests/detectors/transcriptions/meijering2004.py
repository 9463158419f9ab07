"""Neuriteness: Meijering, Jacob, Sarria, Steiner, Hirling & Unser (2004), "Design and validation of a tool
for neurite tracing and analysis in fluorescence microscopy images", Cytometry A 58(2), 167-176.

The modified Hessian, whose eigenvalues in 2-D are l1' = l1 + alpha l2 and l2' = l2 + alpha l1 for the
Hessian's l1, l2, with alpha = -1/3; l_max the one of larger magnitude; the
neuriteness rho = l_max / l_min if l_max < 0, else 0, with l_min the smallest l_max over the image (per
scale here; the maximum over the scales). Dark veins are the bright neurites of the negated image. The
mask: Otsu's threshold in the ROI (the benchmark's).
"""
from __future__ import annotations

import numpy as np

from .hessian2d import eigenvalues
from .kernels import otsu_mask


def neuriteness(image: np.ndarray, sigmas: tuple[float, ...], alpha: float = -1.0 / 3.0) -> np.ndarray:
    h, w = image.shape
    best = np.zeros((h, w))
    for sigma in sigmas:
        ev = eigenvalues(-np.asarray(image, dtype=np.float64), sigma)
        lmax = np.zeros((h, w))
        for i in range(h):
            for j in range(w):
                l1, l2 = ev[i][j]
                m1, m2 = l1 + alpha * l2, l2 + alpha * l1
                lmax[i, j] = m1 if abs(m1) >= abs(m2) else m2
        lowest = lmax.min()
        if lowest >= 0:
            continue
        for i in range(h):
            for j in range(w):
                rho = lmax[i, j] / lowest if lmax[i, j] < 0 else 0.0
                best[i, j] = max(best[i, j], rho)
    return best


def meijering_mask(image: np.ndarray, roi: np.ndarray, sigmas: tuple[float, ...], alpha: float = -1.0 / 3.0) -> np.ndarray:
    return otsu_mask(neuriteness(image, sigmas, alpha=alpha), roi)

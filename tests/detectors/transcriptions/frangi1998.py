"""Vesselness: Frangi, Niessen, Vincken & Viergever (1998), "Multiscale vessel enhancement filtering",
MICCAI 1998, LNCS 1496, 130-137, in 2-D.

Eigenvalues of the sigma^2-normalised Hessian ordered |l1| <= |l2|; R_B = l1 / l2 (Eq. (15), 2-D);
S = sqrt(l1^2 + l2^2) (Eq. (12)); for bright vessels V = 0 if l2 > 0, else
exp(-R_B^2 / 2 beta^2) (1 - exp(-S^2 / 2 c^2)) (Eqs. (13), (15)); beta = 0.5, c = half the maximum
Hessian norm (here per scale); the maximum over the scales. Dark veins are the bright vessels of the
negated image. The mask: Otsu's threshold of the response in the ROI (not in the paper; the benchmark's).
"""
from __future__ import annotations

import math

import numpy as np

from .hessian2d import eigenvalues
from .kernels import otsu_mask


def vesselness(image: np.ndarray, sigmas: tuple[float, ...], beta: float = 0.5, c_per_scale: bool = True) -> np.ndarray:
    """V, the maximum over the scales; c_per_scale=False (scikit-image's frangi) keeps the first scale's c."""
    h, w = image.shape
    best = np.zeros((h, w))
    c = None
    for sigma in sigmas:
        ev = eigenvalues(-np.asarray(image, dtype=np.float64), sigma)
        ordered = [[(a, b) if abs(a) <= abs(b) else (b, a) for a, b in row] for row in ev]  # (l1, l2)
        if c_per_scale or c is None:
            c = 0.5 * max(math.sqrt(l1 * l1 + l2 * l2) for row in ordered for l1, l2 in row) or 1.0
        for i in range(h):
            for j in range(w):
                l1, l2 = ordered[i][j]
                if l2 > 0 or l2 == 0:
                    v = 0.0
                else:
                    rb = l1 / l2
                    s2 = l1 * l1 + l2 * l2
                    v = math.exp(-rb * rb / (2 * beta * beta)) * (1.0 - math.exp(-s2 / (2 * c * c)))
                best[i, j] = max(best[i, j], v)
    return best


def frangi_mask(image: np.ndarray, roi: np.ndarray, sigmas: tuple[float, ...], c_per_scale: bool = True) -> np.ndarray:
    return otsu_mask(vesselness(image, sigmas, c_per_scale=c_per_scale), roi)

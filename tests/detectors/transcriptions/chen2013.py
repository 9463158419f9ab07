"""Vesselness of Chen, Nikitczuk, Nikitczuk, Maguire & Yarmush (2013), "Portable robot for autonomous
venipuncture using 3D near infrared image guidance", Technology 1(1): steps (ii)-(iv) of Fig. 3a and the
Methods' Eq. (1).

(ii) difference of Gaussians G(s1) * I - G(s2) * I; (iii) Gaussian low-pass; (iv) Hessian eigenvalues
l1 >= l2 at each scale sigma (sigma^2-normalised), R_B = l1 / l2, S = ||H||_F = sqrt(l1^2 + l2^2),
V(sigma) = exp(-R_B^2 / 2 beta^2) (1 - exp(-S^2 / 2 c^2)) for the dark-vein model l2 < 0 (the paper's
descriptors l1 ~ 0, l2 < 0 on the image with veins as bright ridges, i.e. the negated band-passed image),
0 otherwise; beta = 0.5, c = c_fraction times the largest S in the ROI per scale (Frangi et al. 1998's
values, the paper's ref. 36); V = the maximum over the scales. Exact Gaussians, replicated borders.
"""
from __future__ import annotations

import math

import numpy as np

from .kernels import gaussian_derivative


def vesselness(image: np.ndarray, roi: np.ndarray, dog: tuple[float, float], lowpass: float,
               scales: tuple[float, ...], beta: float = 0.5, c_fraction: float = 0.5,
               dark_model: bool = True) -> np.ndarray:
    """V; dark_model=False reads Eq. (1)'s printed case literally (V = 0 where l2 < 0, i.e. kept where l2 >= 0)."""
    band = gaussian_derivative(image, dog[0], 0, 0, "nearest") - gaussian_derivative(image, dog[1], 0, 0, "nearest")
    bright = -gaussian_derivative(band, lowpass, 0, 0, "nearest")
    h, w = image.shape
    best = np.zeros((h, w))
    for sigma in scales:
        h_rr = sigma**2 * gaussian_derivative(bright, sigma, 2, 0, "nearest")
        h_rc = sigma**2 * gaussian_derivative(bright, sigma, 1, 1, "nearest")
        h_cc = sigma**2 * gaussian_derivative(bright, sigma, 0, 2, "nearest")
        eig = {}
        for i in range(h):
            for j in range(w):
                a, b, c = h_rr[i, j], h_rc[i, j], h_cc[i, j]
                root = math.sqrt(((a - c) / 2) ** 2 + b * b)
                eig[i, j] = ((a + c) / 2 + root, (a + c) / 2 - root)
        c2 = c_fraction**2 * max(l1 * l1 + l2 * l2 for (i, j), (l1, l2) in eig.items() if roi[i, j]) or 1.0
        for (i, j), (l1, l2) in eig.items():
            if l2 != 0 and (l2 < 0) == dark_model:
                v = math.exp(-((l1 / l2) ** 2) / (2 * beta**2)) * (1 - math.exp(-(l1 * l1 + l2 * l2) / (2 * c2)))
                best[i, j] = max(best[i, j], v)
    return best

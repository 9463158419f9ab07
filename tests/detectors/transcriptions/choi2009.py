"""Principal curvature of the normalised gradient: Choi, Lee, Kim & Kim (2009), "Finger vein extraction
using gradient normalization and principal curvature", Proc. SPIE 7251, 725111.

Sect. 2: the gradient of the Gaussian-smoothed image (sigma = 3 px for their 320 x 128 fingers);
gradients weaker than 4 % of the largest are set to 0 (noise), the others normalised to unit length;
the Hessian is taken of this normalised gradient field and its larger eigenvalue, the principal
curvature, is the vein score. Conventions as bob.bio.vein's `PrincipalCurvature`: mirrored borders; the
second derivatives at sigma/sqrt(2) as d(n_r)/dr, d(n_r)/dc, d(n_c)/dc; the score times the ROI,
shifted and scaled to [0, 1] over the frame, times the ROI again; binarised at the median of its
positive values.
"""
from __future__ import annotations

import math

import numpy as np

from .kernels import above_positive_median, gaussian_derivative


def principal_curvature(image: np.ndarray, roi: np.ndarray, sigma: float = 3.0, percent: float = 4.0,
                        rescale: bool = True) -> np.ndarray:
    """The binary vein pattern (boolean); rescale=False (not the reference) binarises the raw curvature."""
    h, w = image.shape
    g_r = gaussian_derivative(image, sigma, 1, 0, "reflect")
    g_c = gaussian_derivative(image, sigma, 0, 1, "reflect")
    magnitude = np.sqrt(g_r**2 + g_c**2)
    limit = percent / 100.0 * magnitude.max()
    n_r, n_c = np.zeros((h, w)), np.zeros((h, w))
    for i in range(h):
        for j in range(w):
            if magnitude[i, j] >= limit and magnitude[i, j] > 0:
                n_r[i, j] = g_r[i, j] / magnitude[i, j]
                n_c[i, j] = g_c[i, j] / magnitude[i, j]
    inner = math.sqrt(sigma**2 / 2)
    h_rr = gaussian_derivative(n_r, inner, 1, 0, "reflect")
    h_rc = gaussian_derivative(n_r, inner, 0, 1, "reflect")
    h_cc = gaussian_derivative(n_c, inner, 0, 1, "reflect")
    score = np.zeros((h, w))
    for i in range(h):
        for j in range(w):
            a, b, c = h_rr[i, j], h_rc[i, j], h_cc[i, j]
            largest = 0.5 * (a + c + math.sqrt((a - c) ** 2 + 4 * b * b))  # larger eigenvalue of [[a, b], [b, c]]
            score[i, j] = largest if roi[i, j] else 0.0
    if rescale:
        score -= score.min()
        if score.max() > 0:
            score /= score.max()
    return above_positive_median(score * roi)

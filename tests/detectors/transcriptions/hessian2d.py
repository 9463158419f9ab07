"""The scale-normalised Hessian the three line filters share (Frangi 1998, Sato 1998, Meijering 2004):
sigma^2 times the second Gaussian derivatives of the image, replicated borders, eigenvalues per pixel."""
from __future__ import annotations

import math

import numpy as np

from .kernels import gaussian_derivative


def eigenvalues(image: np.ndarray, sigma: float) -> list[list[tuple[float, float]]]:
    """Per pixel (l_big, l_small), l_big >= l_small, of sigma^2 H(sigma) of `image`."""
    h_rr = sigma**2 * gaussian_derivative(image, sigma, 2, 0, "nearest")
    h_rc = sigma**2 * gaussian_derivative(image, sigma, 1, 1, "nearest")
    h_cc = sigma**2 * gaussian_derivative(image, sigma, 0, 2, "nearest")
    rows = []
    for i in range(image.shape[0]):
        row = []
        for j in range(image.shape[1]):
            a, b, c = h_rr[i, j], h_rc[i, j], h_cc[i, j]
            root = math.sqrt(((a - c) / 2) ** 2 + b * b)
            row.append(((a + c) / 2 + root, (a + c) / 2 - root))
        rows.append(row)
    return rows

"""A slow, literal, loop-based transcription of Miura, Nagasaka & Miyatake 2007 (maximum curvature).

It serves as the ground truth the vectorised `detectors.methods.max_curvature` must agree with. The
conventions the paper leaves open are those of the finger-vein community's reference implementations,
bob.bio.vein's `MaximumCurvature` (Idiap) and B. T. Ton's MATLAB `miura_max_curvature.m`:
- 2-D Gaussian kernels on a (2 ceil(4 sigma) + 1)^2 window with the continuous normalisation
  1 / (2 pi sigma^2); derivative kernels -x/sigma^2 G, (x^2 - sigma^2)/sigma^4 G and x y/sigma^4 G;
  true 2-D convolution with replicated ('nearest') borders;
- diagonal profiles steered: first derivative (f_x +- f_y)/sqrt 2, second f_xx/2 +- f_xy + f_yy/2;
- kappa multiplied by the region-of-interest mask;
- Eq. (2): a score kappa(z') * W_r at the first maximum z' of every positive run of width W_r;
- Eq. (4): C = min(max(V(+1), V(+2)), max(V(-1), V(-2))) along each direction, zero where a
  neighbour two pixels away falls off the image; G = max over directions;
- Step 3: G > median of the positive values of G.
Every step below is written as explicit loops over pixels and profile lines, on purpose.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.ndimage


def _kappa(image: np.ndarray, sigma: float, roi: np.ndarray) -> list[np.ndarray]:
    half = math.ceil(4 * sigma)
    window = np.arange(-half, half + 1)
    x, y = np.meshgrid(window, window)
    g = np.exp(-(x**2 + y**2) / (2 * sigma**2)) / (2 * math.pi * sigma**2)
    g1_x = -x / sigma**2 * g
    g2_x = (x**2 - sigma**2) / sigma**4 * g
    g_xy = x * y / sigma**4 * g

    def conv(kernel: np.ndarray) -> np.ndarray:
        return scipy.ndimage.convolve(image.astype(np.float64), kernel, mode="nearest")

    fx, fy, fxx, fyy, fxy = conv(g1_x), conv(g1_x.T), conv(g2_x), conv(g2_x.T), conv(g_xy)
    first = [fx, fy, (fx + fy) / math.sqrt(2), (fx - fy) / math.sqrt(2)]
    second = [fxx, fyy, fxx / 2 + fxy + fyy / 2, fxx / 2 - fxy + fyy / 2]
    h, w = image.shape
    kappas = []
    for d1, d2 in zip(first, second):
        k = np.zeros((h, w))
        for i in range(h):
            for j in range(w):
                if roi[i, j]:
                    k[i, j] = d2[i, j] / (1 + d1[i, j] ** 2) ** 1.5  # Eq. (1)
        kappas.append(k)
    return kappas


def _profile_lines(h: int, w: int) -> list[list[list[tuple[int, int]]]]:
    """Pixel coordinates of every profile line, per direction, in the reference's traversal order."""
    horizontal = [[(i, j) for j in range(w)] for i in range(h)]
    vertical = [[(i, j) for i in range(h)] for j in range(w)]
    diagonal, anti = [], []
    for start in [(i, 0) for i in range(h - 1, 0, -1)] + [(0, j) for j in range(w)]:
        i, j, line = start[0], start[1], []
        while i < h and j < w:
            line.append((i, j))
            i, j = i + 1, j + 1
        diagonal.append(line)
    for start in [(i, 0) for i in range(h)] + [(h - 1, j) for j in range(1, w)]:
        i, j, line = start[0], start[1], []
        while i >= 0 and j < w:  # bottom-left to top-right
            line.append((i, j))
            i, j = i - 1, j + 1
        anti.append(line)
    return [horizontal, vertical, diagonal, anti]


def maximum_curvature(image: np.ndarray, sigma: float, roi: np.ndarray | None = None) -> np.ndarray:
    """The binary vein pattern of Miura's method (boolean array of the image's shape)."""
    h, w = image.shape
    roi = np.ones((h, w), dtype=bool) if roi is None else roi
    kappas = _kappa(image, sigma, roi)
    lines = _profile_lines(h, w)

    # Step 1-2, 1-3, 1-4: centres of the dents, their scores, summed over the four directions.
    v = np.zeros((h, w))
    for kappa, direction in zip(kappas, lines):
        for line in direction:
            z = 0
            while z < len(line):
                if kappa[line[z]] > 0:
                    start = z
                    best = z
                    while z < len(line) and kappa[line[z]] > 0:
                        if kappa[line[z]] > kappa[line[best]]:
                            best = z
                        z += 1
                    width = z - start
                    v[line[best]] += kappa[line[best]] * width  # Eq. (2)
                else:
                    z += 1

    # Step 2: connection of the centres, Eq. (4), and G = max over directions.
    steps = [(0, 1), (1, 0), (1, 1), (-1, 1)]
    g = np.zeros((h, w))
    for i in range(h):
        for j in range(w):
            best = 0.0
            for di, dj in steps:
                coords = [(i + s * di, j + s * dj) for s in (1, 2, -1, -2)]
                if all(0 <= a < h and 0 <= b < w for a, b in coords):
                    ahead = max(v[coords[0]], v[coords[1]])
                    behind = max(v[coords[2]], v[coords[3]])
                    best = max(best, min(ahead, behind))
            g[i, j] = best

    # Step 3: binarisation at the median of the positive values.
    positive = [g[i, j] for i in range(h) for j in range(w) if g[i, j] > 0]
    threshold = float(np.median(positive)) if positive else 0.0
    return g > threshold

"""Repeated line tracking: Miura, Nagasaka & Miyatake (2004), "Feature extraction of finger-vein patterns
based on repeated line tracking and its application to personal identification", Machine Vision and
Applications 15, 194-203, Sect. 3.

Step 1: a start point (x_s, y_s) from the region R_f, moving-direction attributes D_lr, D_ud.
Step 2 (repeated): the candidates N_c = (not T_c) and R_f and N_r(x_c, y_c), N_r = N_3(D_lr) with
probability p_lr, N_3(D_ud) with probability p_ud, else N_8; for each candidate direction the valley depth
V = F(s + h n) + F(s - h n) - 2 F(s), s the point r ahead, n normal to the direction, h the half profile
width; the walk moves to the deepest candidate, registering (x_c, y_c) in T_c, while that depth is
positive. Step 3: T_r += 1 on T_c. Steps 1-3 N times; the vein pattern: T_r above the median of its
positive values.
Conventions as bob.bio.vein's `RepeatedLineTracking` (N = 3000, r = 1, W = 21, p_lr = 0.5, p_ud = 0.25):
R_f is the ROI less a border of r + (W-1)/2 px; start points the first N of
numpy.random.RandomState(seed).permutation of R_f's (row, column) list; per walk two random_sample()
draws give D_lr (left if >= 0.5) and D_ud (up if >= 0.5), each step one more chooses N_r; N_3(D_lr) is the
column of the 3 x 3 window on the D_lr side, N_3(D_ud) the row on the D_ud side; candidates in
column-major window order, the first deepest wins; on the diagonals the offsets are round(r/sqrt 2) ahead
and round(h/sqrt 2) along each axis; the pattern is closed with a 2 x 2 structuring element (SciPy).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from .kernels import above_positive_median


def _depth(f: list[list[float]], x: int, y: int, dx: int, dy: int, r: int, half: int) -> float:
    """Valley depth of the cross-section r ahead of (x, y) in direction (dx, dy)."""
    if dx and dy:
        ahead, side = round(r / math.sqrt(2)), round(half / math.sqrt(2))
        sx, sy = x + ahead * dx, y + ahead * dy
        nx, ny = side * dy, -side * dx  # along the other diagonal
    else:
        sx, sy = x + r * dx, y + r * dy
        nx, ny = half * abs(dy), half * abs(dx)
    return f[sy + ny][sx + nx] + f[sy - ny][sx - nx] - 2 * f[sy][sx]


def repeated_line_tracking(image: np.ndarray, roi: np.ndarray, seed: int = 0, n: int = 3000, r: int = 1,
                           width: int = 21, p_lr: float = 0.5, p_ud: float = 0.25,
                           stop_on_depth: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(T_r, the binary vein pattern); stop_on_depth=False (bob.bio.vein, not the paper) ends a walk only
    when no candidate is left."""
    h, w = image.shape
    half = (width - 1) // 2
    border = r + half
    region = [[bool(roi[i, j]) and border <= i < h - border and border <= j < w - border for j in range(w)] for i in range(h)]
    points = [(i, j) for i in range(h) for j in range(w) if region[i][j]]
    rng = np.random.RandomState(seed)
    starts = rng.permutation(np.array(points, dtype=np.int64).reshape(-1, 2))[:n]
    f = np.asarray(image, dtype=np.float64).tolist()
    locus = np.zeros((h, w), dtype=np.int64)
    window = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]
    for y, x in starts.tolist():
        d_lr = -1 if rng.random_sample() >= 0.5 else 1
        d_ud = -1 if rng.random_sample() >= 0.5 else 1
        t_c = []
        while True:
            u = rng.random_sample()
            if u < p_lr:
                n_r = [(dx, dy) for dx, dy in window if dx == d_lr]
            elif u < p_lr + p_ud:
                n_r = [(dx, dy) for dx, dy in window if dy == d_ud]
            else:
                n_r = window
            candidates = [(dx, dy) for dx, dy in n_r if region[y + dy][x + dx] and (x + dx, y + dy) not in t_c]
            if not candidates:
                break
            depths = [_depth(f, x, y, dx, dy, r, half) for dx, dy in candidates]
            k = depths.index(max(depths))
            if stop_on_depth and depths[k] <= 0:
                break
            t_c.append((x, y))
            x, y = x + candidates[k][0], y + candidates[k][1]
        for px, py in t_c:
            locus[py, px] += 1
    pattern = ndimage.binary_closing(above_positive_median(locus), structure=np.ones((2, 2), dtype=bool))
    return locus, pattern

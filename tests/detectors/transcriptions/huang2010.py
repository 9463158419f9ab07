"""Wide line detector: Huang, Dai, Li, Tang & Li (2010), "Finger-vein authentication based on wide line
detector and pattern normalization", ICPR 2010, Sect. 2.1.

The circular neighbourhood N(x0, y0) = {(x, y): (x - x0)^2 + (y - y0)^2 <= r^2}; for each neighbour
s(x, y, x0, y0) = 0 if I(x, y) - I(x0, y0) > t, else 1; m(x0, y0) = sum over N of s; the centre is a vein
pixel, V(x0, y0) = 255, when m <= g, else 0. The paper's r = 5, t = 1, g = 41 (81 pixels in N).
Borders as bob.bio.vein's `WideLineDetector`: only centres whose whole disc lies in the image are
evaluated (the others are 0); the ROI masks the result afterwards.
"""
from __future__ import annotations

import numpy as np


def wide_line_detector(image: np.ndarray, roi: np.ndarray, r: int = 5, t: int = 1, g: int = 41,
                       roi_neighbours_only: bool = False) -> np.ndarray:
    """V > 0 as a boolean array; `image` in [0, 1], taken as 8-bit levels round(255 I).
    roi_neighbours_only=True (not the paper) counts only the neighbours inside the ROI."""
    levels = np.rint(np.asarray(image, dtype=np.float64) * 255.0).astype(int).tolist()
    h, w = len(levels), len(levels[0])
    disc = [(dy, dx) for dy in range(-r, r + 1) for dx in range(-r, r + 1) if dx * dx + dy * dy <= r * r]
    veins = np.zeros((h, w), dtype=bool)
    for y0 in range(r, h - r):
        for x0 in range(r, w - r):
            centre = levels[y0][x0]
            m = 0
            for dy, dx in disc:
                if roi_neighbours_only and not roi[y0 + dy, x0 + dx]:
                    continue
                if levels[y0 + dy][x0 + dx] - centre <= t:  # s = 1
                    m += 1
            veins[y0, x0] = m <= g
    return veins & roi

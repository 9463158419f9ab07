"""Contrast-limited adaptive histogram equalisation: Zuiderveld (1994), "Contrast limited adaptive
histogram equalization", Graphics Gems IV, 474-485, as Fernandez & Armada 2017 apply it (their ref. [35],
MATLAB `adapthisteq` defaults: 8 x 8 tiles, 256 bins, ClipLimit 0.01, uniform target).

Per tile: the 256-bin histogram of its pixels; every bin above the clip limit is cut to it, the excess
spread evenly over all bins and its remainder one count each over bins 0, s, 2s, ... (s = 256 // remainder);
the mapping of each level is round(cumulative count x 255 / tile pixels). A pixel's output interpolates
bilinearly between the mappings of the four tiles whose centres surround it (clamped at the borders).
Conventions as the OpenCV implementation the project uses: MATLAB's normalised ClipLimit c becomes the
count ceil(n/256) + round(c (n - ceil(n/256))) for n pixels per tile; interpolation weights and mappings in
single precision, results rounded half to even. The image sides must be multiples of the tile counts.
"""
from __future__ import annotations

import math

import numpy as np


def clahe(levels: np.ndarray, clip_limit: float = 0.01, tiles: int = 8) -> np.ndarray:
    """The equalised 8-bit levels (uint8) of 8-bit `levels`."""
    h, w = levels.shape
    if h % tiles or w % tiles:
        raise ValueError(f"levels: sides must be multiples of {tiles}, got {levels.shape}")
    th, tw = h // tiles, w // tiles
    n = th * tw
    min_clip = math.ceil(n / 256)
    limit = min_clip + round(clip_limit * (n - min_clip))
    scale = np.float32(255.0 / n)
    maps = {}
    for ty in range(tiles):
        for tx in range(tiles):
            hist = [0] * 256
            for y in range(ty * th, (ty + 1) * th):
                for x in range(tx * tw, (tx + 1) * tw):
                    hist[int(levels[y, x])] += 1
            excess = 0
            for i in range(256):
                if hist[i] > limit:
                    excess += hist[i] - limit
                    hist[i] = limit
            batch, remainder = divmod(excess, 256)
            hist = [count + batch for count in hist]
            if remainder:
                step = max(256 // remainder, 1)
                i = 0
                while i < 256 and remainder > 0:
                    hist[i] += 1
                    i += step
                    remainder -= 1
            total, mapping = 0, []
            for i in range(256):
                total += hist[i]
                mapping.append(int(np.rint(np.float32(total) * scale)))
            maps[ty, tx] = mapping
    out = np.zeros((h, w), dtype=np.uint8)
    one = np.float32(1.0)
    for y in range(h):
        fy = np.float32(y) * (one / np.float32(th)) - np.float32(0.5)
        y1 = math.floor(fy)
        wy = np.float32(fy - np.float32(y1))
        y1c, y2c = max(y1, 0), min(y1 + 1, tiles - 1)
        for x in range(w):
            fx = np.float32(x) * (one / np.float32(tw)) - np.float32(0.5)
            x1 = math.floor(fx)
            wx = np.float32(fx - np.float32(x1))
            x1c, x2c = max(x1, 0), min(x1 + 1, tiles - 1)
            v = int(levels[y, x])
            top = np.float32(maps[y1c, x1c][v]) * (one - wx) + np.float32(maps[y1c, x2c][v]) * wx
            bottom = np.float32(maps[y2c, x1c][v]) * (one - wx) + np.float32(maps[y2c, x2c][v]) * wx
            out[y, x] = min(255, max(0, int(np.rint(top * (one - wy) + bottom * wy))))
    return out

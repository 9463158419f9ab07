"""Miura's maximum-curvature method (Miura, Nagasaka & Miyatake 2007), vectorised.

Steps, with the conventions of the finger-vein community's reference implementations (bob.bio.vein's
`MaximumCurvature`, after B. T. Ton's MATLAB port `miura_max_curvature.m`):
1. Curvature of the cross-sectional profiles, kappa(z) = P''(z) / (1 + P'(z)^2)^(3/2), in four
   directions (horizontal, vertical, the two diagonals). P' and P'' are Gaussian-derivative filters of
   scale `sigma` (pixels) on a (2 ceil(4 sigma) + 1)-tap window with replicated borders; the diagonal
   derivatives are steered from f_x, f_y, f_xx, f_xy, f_yy (first order (f_x +- f_y)/sqrt 2, second order
   f_xx/2 +- f_xy + f_yy/2). kappa is set to zero outside the region of interest.
2. Vein centres: along every profile line each run of positive kappa (a dent) scores
   kappa(centre) * run width at its maximum (the first maximum on a tie, lines traversed left to right,
   top to bottom, and bottom-left to top-right for the anti-diagonals); the four directions add up (V).
3. Connection of centres, per direction: C = min(max(V[+1], V[+2]), max(V[-1], V[-2])) along the line,
   zero within two pixels of the line's ends; G = max over the four directions.
4. Binarisation at the median of the positive values of G.

The default is already the reference (bob.bio.vein's sigma = 5); mode="reference" is accepted, for the same
interface as the other classic methods, and fixes sigma to 5.
"""
from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np
from pydantic import Field

from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap


class MaxCurvatureParams(ModeParams):
    """Parameters of the maximum-curvature method; both modes run the reference algorithm."""

    REFERENCE = {"sigma": 5.0}

    sigma: float = Field(5.0, gt=0.0, le=50.0, description="Gaussian scale of the profile derivatives (pixels), Miura's sigma")
    mode: Mode = mode_field()


def gaussian_kernels(sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1-D Gaussian g and its first and second derivatives on t = -ceil(4 sigma) .. ceil(4 sigma).

    The textbook continuous normalisation is kept (no renormalisation of the truncated window), so the
    outer products reproduce the reference's 2-D kernels exactly: G = g g^T, G_x = g' g^T, ...
    """
    half = math.ceil(4 * sigma)
    t = np.arange(-half, half + 1, dtype=np.float64)
    g = np.exp(-(t**2) / (2 * sigma**2)) / (math.sqrt(2 * math.pi) * sigma)
    return g, -t / sigma**2 * g, (t**2 - sigma**2) / sigma**4 * g


def curvatures(image: np.ndarray, sigma: float) -> np.ndarray:
    """kappa for the four profile directions, shape (4, H, W): horizontal, vertical, '\\', '/'."""
    g, g1, g2 = (k.astype(np.float32) for k in gaussian_kernels(sigma))
    # cv2 filters correlate; convolving with the odd kernel g1 is correlating with -g1 (= g1 reversed).
    g1c = g1[::-1].copy()
    img = np.ascontiguousarray(image, dtype=np.float32)

    def separable(kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
        return cv2.sepFilter2D(img, cv2.CV_32F, kx, ky, borderType=cv2.BORDER_REPLICATE)

    fx, fy = separable(g1c, g), separable(g, g1c)
    fxx, fyy, fxy = separable(g2, g), separable(g, g2), separable(g1c, g1c)
    root_half = np.float32(math.sqrt(0.5))
    first = (fx, fy, root_half * (fx + fy), root_half * (fx - fy))
    half_trace = 0.5 * (fxx + fyy)
    second = (fxx, fyy, half_trace + fxy, half_trace - fxy)
    kappa = np.empty((4,) + img.shape, dtype=np.float32)
    for k, (d1, d2) in enumerate(zip(first, second)):
        kappa[k] = d2 / (1.0 + d1 * d1) ** 1.5
    return kappa


@lru_cache(maxsize=4)
def line_orders(height: int, width: int) -> tuple[np.ndarray, ...]:
    """Flat pixel indices of every profile line per direction, lines separated by the sentinel H*W.

    Order: rows left to right; columns top to bottom; '\\' diagonals top-left to bottom-right; '/'
    anti-diagonals bottom-left to top-right.
    """
    n = height * width
    grid = np.arange(n, dtype=np.int64).reshape(height, width)

    def joined(lines: list[np.ndarray]) -> np.ndarray:
        out = np.concatenate([np.append(line, n) for line in lines])
        out.setflags(write=False)
        return out

    rows = np.column_stack([grid, np.full(height, n)]).ravel()
    cols = np.column_stack([grid.T, np.full(width, n)]).ravel()
    rows.setflags(write=False)
    cols.setflags(write=False)
    offsets = range(-height + 1, width)
    diagonals = joined([grid.diagonal(k) for k in offsets])
    flipped = grid[::-1]
    anti = joined([flipped.diagonal(k) for k in offsets])
    return rows, cols, diagonals, anti


def centre_scores(kappa: np.ndarray) -> np.ndarray:
    """V: the vein-centre scores kappa(centre) * width of every positive-curvature run, summed over directions."""
    h, w = kappa.shape[1:]
    v = np.zeros(h * w + 1, dtype=np.float32)
    for k, order in enumerate(line_orders(h, w)):
        a = np.append(kappa[k].ravel(), np.float32(0.0))[order]  # sentinels read 0: runs stop at line ends
        positive = a > 0
        edges = np.diff(positive.view(np.int8), prepend=np.int8(0), append=np.int8(0))
        starts = np.flatnonzero(edges == 1)
        if starts.size == 0:
            continue
        widths = np.flatnonzero(edges == -1) - starts
        run_max = np.maximum.reduceat(a, starts)  # later non-positive values never exceed a run's maximum
        run_id = np.cumsum(edges[:-1] == 1) - 1
        candidates = np.flatnonzero(positive & (a == run_max[run_id]))
        first = np.ones(candidates.size, dtype=bool)
        first[1:] = run_id[candidates[1:]] != run_id[candidates[:-1]]
        centres = candidates[first]
        v[order[centres]] += run_max * widths.astype(np.float32)
    return v[:-1].reshape(h, w)


def connect_centres(v: np.ndarray) -> np.ndarray:
    """G: per direction min(max(V[+1], V[+2]), max(V[-1], V[-2])), then the maximum over directions."""
    h, w = v.shape
    p = np.pad(v, 2)

    def at(di: int, dj: int) -> np.ndarray:
        return p[2 + di : 2 + di + h, 2 + dj : 2 + dj + w]

    g = np.zeros_like(v)
    for di, dj in ((0, 1), (1, 0), (1, 1), (-1, 1)):
        ahead = np.maximum(at(di, dj), at(2 * di, 2 * dj))
        behind = np.maximum(at(-di, -dj), at(-2 * di, -2 * dj))
        c = np.minimum(ahead, behind)
        if di:  # within two pixels of a line's ends: no connection
            c[:2], c[-2:] = 0, 0
        if dj:
            c[:, :2], c[:, -2:] = 0, 0
        np.maximum(g, c, out=g)
    return g


def binarise_at_median(g: np.ndarray) -> np.ndarray:
    """G > median of the positive values of G (all False when none is positive)."""
    positive = g[g > 0]
    if positive.size == 0:
        return np.zeros(g.shape, dtype=bool)
    return g > np.median(positive)


def max_curvature_score(image: np.ndarray, roi: np.ndarray, sigma: float) -> np.ndarray:
    """G, the connected vein-centre score map of Miura's method (float32, >= 0)."""
    kappa = curvatures(image, sigma)
    kappa *= roi
    return connect_centres(centre_scores(kappa))


def run(image: np.ndarray, roi: np.ndarray, params: MaxCurvatureParams) -> VeinMap:
    g = max_curvature_score(image, roi, params.sigma)
    return VeinMap(mask=binarise_at_median(g), score=g)


METHODS = (
    Method(
        name="max_curvature",
        run=run,
        params=MaxCurvatureParams,
        summary="Miura, Nagasaka & Miyatake 2007: maximum curvature points of cross-sectional profiles",
    ),
)

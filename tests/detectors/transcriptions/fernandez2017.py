"""Fernandez & Armada (2017), "Multisensory system for the detection and localization of peripheral
subcutaneous veins", Sensors 17(4), 897, Sect. 2: the preprocessing and the two vein extractions.

Preprocessing (MATLAB semantics, the paper's tools): Otsu's threshold (graythresh on the 8-bit frame)
splits limb from background; the background is dilated with 10 x 10 and 15 x 15 squares (imdilate: the
pixel at (y, x) is background after dilation if one lies in rows y - w//2 .. y + w - 1 - w//2 and the same
columns, outside the frame none), giving two masks; each is applied to the frame (outside set to 0), then
CLAHE (zuiderveld1994.py) and the intensity adjustment imadjust(I, stretchlim(I, 0.01)): levels below the
first level whose cumulative fraction exceeds 1 % go to 0, those from the first level reaching 99 % to 1,
linear between. The veins: maximum curvature (miura2007_reference.py) in each mask, or the k-means below,
and the logical AND of the two masks' results.
k-means, Eq. (1): the pixels are partitioned into three clusters (background, surrounding tissue, veins)
minimising the sum over clusters of the squared distances to the centroids m_k = sum_{i in C_k} x_i / n_k;
the vein cluster is the darkest one whose pixels lie mostly inside the mask. Its exact minimum: every
partition of the sorted grey values into three runs.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from .kernels import otsu_level
from .zuiderveld1994 import clahe

#: The paper's dilation widths (px, for its 636 x 508 px SWIR frames).
WIDTHS_PX = (10, 15)


def _three_runs(values: np.ndarray) -> np.ndarray:
    """Eq. (1)'s exact minimum for 3 clusters: in 1-D the clusters of an optimum are runs of the sorted
    values, so every pair of cuts of the sorted distinct values is tried; the cluster (0, 1, 2, darkest
    first) of each of `values`. The first minimum wins."""
    distinct, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    x = [float(v) for v in distinct]
    n_k = [float(c) for c in counts]
    n = len(x)
    w, s1, s2 = [0.0], [0.0], [0.0]
    for value, count in zip(x, n_k):
        w.append(w[-1] + count)
        s1.append(s1[-1] + count * value)
        s2.append(s2[-1] + count * value * value)

    def sse(i: int, j: int) -> float:  # x[i..j-1] in one cluster: sum of (x - m_k)^2
        if j <= i:
            return 0.0
        total = s1[j] - s1[i]
        return (s2[j] - s2[i]) - total * total / (w[j] - w[i])

    best, cuts = float("inf"), (1, 2)
    for a in range(1, n - 1):
        for b in range(a + 1, n):
            j_k = sse(0, a) + sse(a, b) + sse(b, n)  # Eq. (1)
            if j_k < best:
                best, cuts = j_k, (a, b)
    cluster_of = [0 if i < cuts[0] else 1 if i < cuts[1] else 2 for i in range(n)]
    return np.array(cluster_of)[inverse.ravel()]


def kmeans_veins(image: np.ndarray, roi: np.ndarray, whole_frame: bool = True, zero_outside: bool = True) -> np.ndarray:
    """The vein cluster of the 3 (boolean); whole_frame=False (not the paper) clusters the ROI's pixels only;
    zero_outside=False clusters the frame as given (the enhanced frame of the pipeline)."""
    values = np.asarray(image, dtype=np.float64)
    if not whole_frame:
        veins = np.zeros(image.shape, dtype=bool)
        veins[roi] = _three_runs(values[roi]) == 0
        return veins
    labels = _three_runs((np.where(roi, values, 0.0) if zero_outside else values).ravel()).reshape(image.shape)
    for cluster in range(3):  # darkest first
        members = labels == cluster
        if (members & roi).sum() > members.sum() / 2:
            return members & roi
    return np.zeros(image.shape, dtype=bool)


def _levels(image: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(np.asarray(image, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)


def masks_and_enhanced(image: np.ndarray, roi: np.ndarray, widths: tuple[int, ...] = WIDTHS_PX,
                       tol: float = 0.01) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per dilation width: (mask, enhanced frame); `tol` the fraction saturated at each end (the paper's 1 %)."""
    levels = _levels(image)
    foreground = levels > otsu_level(levels)
    h, w = image.shape
    out = []
    for width in widths:
        lo, hi = -(width // 2), width - 1 - width // 2
        mask = np.zeros((h, w), dtype=bool)
        for y in range(h):
            for x in range(w):
                near_background = any(not foreground[yy, xx] for yy in range(max(0, y + lo), min(h, y + hi + 1))
                                      for xx in range(max(0, x + lo), min(w, x + hi + 1)))
                mask[y, x] = roi[y, x] and not near_background
        equalised = clahe(_levels(np.asarray(image, dtype=np.float64) * mask)).astype(np.float64) / 255.0
        counts = np.bincount(_levels(equalised).ravel(), minlength=256)
        cumulative = np.cumsum(counts) / counts.sum()
        low, high = int(np.argmax(cumulative > tol)), int(np.argmax(cumulative >= 1.0 - tol))
        low, high = (0.0, 1.0) if low >= high else (low / 255.0, high / 255.0)
        out.append((mask, np.clip((equalised - low) / (high - low), 0.0, 1.0)))
    return out


def _miura2007():
    spec = importlib.util.spec_from_file_location("veinbench_miura2007", Path(__file__).parent.parent / "miura2007_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def max_curvature_pipeline(image: np.ndarray, roi: np.ndarray, tol: float = 0.01, combine=np.logical_and) -> np.ndarray:
    """The AND over the masks of maximum curvature (sigma = 5) in each (`combine`: the paper's AND)."""
    miura2007 = _miura2007()
    results = [miura2007.maximum_curvature(enhanced, 5.0, mask) & mask for mask, enhanced in masks_and_enhanced(image, roi, tol=tol)]
    return combine.reduce(results)


def kmeans_pipeline(image: np.ndarray, roi: np.ndarray, tol: float = 0.01, combine=np.logical_and) -> np.ndarray:
    """The AND over the masks of the k-means vein cluster of each enhanced frame (`combine`: the paper's AND)."""
    results = [kmeans_veins(enhanced, mask, zero_outside=False) for mask, enhanced in masks_and_enhanced(image, roi, tol=tol)]
    return combine.reduce(results)

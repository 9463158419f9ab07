"""k-means intensity clustering keeping the darkest (vein) cluster (Fernández & Armada 2017, Eq. (1)).

Clustering runs on the grey-level histogram: Lloyd's k-means (scikit-learn) over the distinct levels,
each weighted by its pixel count, minimises exactly the same sum of squared errors as clustering the
pixels one by one, at a fraction of the cost. Levels are 1/4095 apart (12 bit), so images with at most
4096 grey levels (8-bit, 12-bit sensors, CLAHE output) are clustered exactly.

The bare method clusters the ROI's pixels: give it the skin as ROI, since on a raw frame with a dark
background the darkest cluster is the background (`fernandez2017_kmeans` handles raw frames).

mode="reference" is the paper's use: its image with the pixels outside the ROI set to 0, every pixel of
the frame clustered into 3 (background, surrounding tissue, veins), the vein cluster the darkest one whose
members lie mostly inside the ROI; and the clusters are Eq. (1)'s exact minimum, not a k-means++ local
one: in 1-D the optimal clusters are runs of the sorted grey values, found by dynamic programming (Wang &
Song 2011, "Ckmeans.1d.dp", The R Journal 3(2)) over the exact values (the 4096 levels when a frame has
more distinct values).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from pydantic import Field
from sklearn.cluster import KMeans
from threadpoolctl import ThreadpoolController

from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap

#: Highest grey level of the histogram the clustering runs on (levels 0..4095).
LEVELS = 4095


#: The paper's number of clusters: background, surrounding tissue, veins.
PAPER_CLUSTERS = 3


class KMeansParams(ModeParams):
    """Parameters of the k-means vein clustering; mode "reference" fixes the paper's 3 clusters."""

    REFERENCE = {"n_clusters": PAPER_CLUSTERS}
    UNUSED_BY_REFERENCE = ("n_init", "seed")  # the exact minimum needs no restarts

    n_clusters: int = Field(3, ge=2, le=8, description="number of intensity clusters (the paper: 3)")
    n_init: int = Field(5, ge=1, le=50, description="k-means++ restarts; the lowest-error one is kept")
    seed: int = Field(0, ge=0, description="seed of the k-means++ initialisation")
    mode: Mode = mode_field()


@lru_cache(maxsize=1)
def _threads() -> ThreadpoolController:
    return ThreadpoolController()


def cluster_levels(levels: np.ndarray, params: KMeansParams) -> tuple[np.ndarray, np.ndarray]:
    """k-means of integer grey levels: (centroids in [0, 1] ascending, cluster of every level 0..LEVELS)."""
    counts = np.bincount(levels.ravel(), minlength=LEVELS + 1)
    present = np.flatnonzero(counts)
    k = min(params.n_clusters, present.size)
    model = KMeans(n_clusters=k, n_init=params.n_init, random_state=params.seed)
    with _threads().limit(limits=1, user_api="openmp"):  # a few thousand points: threads only cost time
        model.fit((present / LEVELS).reshape(-1, 1), sample_weight=counts[present])
    order = np.argsort(model.cluster_centers_.ravel())
    rank = np.empty(k, dtype=np.int64)
    rank[order] = np.arange(k)
    lookup = np.zeros(LEVELS + 1, dtype=np.int64)
    lookup[present] = rank[model.labels_]
    return np.sort(model.cluster_centers_.ravel()), lookup


def optimal_partition(values: np.ndarray, weights: np.ndarray, k: int) -> np.ndarray:
    """Cluster (0..k-1, ascending) of each sorted distinct value (`weights`: its pixel count) that minimises
    the weighted sum of squared errors exactly: dynamic programming over contiguous runs."""
    n = values.size
    k = min(k, n)
    x = values - np.average(values, weights=weights)  # centred: less cancellation in the prefix sums
    cw, c1, c2 = (np.concatenate([[0.0], np.cumsum(v)]) for v in (weights, weights * x, weights * x * x))

    def cost(i: np.ndarray, j: int) -> np.ndarray:  # runs values[i..j]
        s = c1[j + 1] - c1[i]
        return (c2[j + 1] - c2[i]) - s * s / (cw[j + 1] - cw[i])

    best = np.full((k, n), np.inf)
    start = np.zeros((k, n), dtype=np.int64)
    best[0] = [cost(np.array([0]), j)[0] for j in range(n)]
    for m in range(1, k):
        for j in range(m, n):
            i = np.arange(m, j + 1)
            total = best[m - 1, i - 1] + cost(i, j)
            t = int(np.argmin(total))
            best[m, j], start[m, j] = total[t], i[t]
    labels = np.empty(n, dtype=np.int64)
    j = n - 1
    for m in range(k - 1, -1, -1):
        i = int(start[m, j]) if m else 0
        labels[i : j + 1] = m
        j = i - 1
    return labels


def exact_clusters(image: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1)'s exact k clusters of every pixel: (centroids ascending, cluster of every pixel)."""
    img = np.asarray(image, dtype=np.float32)
    values, inverse, counts = np.unique(img, return_inverse=True, return_counts=True)
    if values.size > LEVELS + 1:
        img = (np.rint(img * LEVELS) / LEVELS).astype(np.float32)
        values, inverse, counts = np.unique(img, return_inverse=True, return_counts=True)
    part = optimal_partition(values.astype(np.float64), counts.astype(np.float64), k)
    weights = counts.astype(np.float64)
    centroids = np.bincount(part, weights=values * weights) / np.bincount(part, weights=weights)
    return centroids, part[inverse.reshape(img.shape)]


def vein_cluster(image: np.ndarray, roi: np.ndarray, params: KMeansParams, cluster_whole_frame: bool = False) -> VeinMap:
    """Pixels of the darkest cluster inside the ROI.

    cluster_whole_frame=False clusters the ROI's pixels only. True clusters every pixel of the frame,
    as the paper does with its masked image (pixels outside the ROI set to 0 form the background
    cluster), and keeps the darkest cluster whose members lie mostly inside the ROI. In mode "reference"
    (whole frame only) the clusters are `exact_clusters`.
    """
    if params.mode == "reference":
        if not cluster_whole_frame:
            raise ValueError("cluster_whole_frame: mode 'reference' clusters the whole frame, as the paper")
        centroids, labels = exact_clusters(image, params.n_clusters)
    else:
        levels = np.rint(np.asarray(image, dtype=np.float32) * LEVELS).astype(np.int64)
        centroids, lookup = cluster_levels(levels if cluster_whole_frame else levels[roi], params)
        labels = lookup[levels]
    if cluster_whole_frame:
        inside = np.bincount(labels[roi], minlength=centroids.size)
        total = np.bincount(labels.ravel(), minlength=centroids.size)
        candidates = np.flatnonzero(inside > total / 2)
        vein = int(candidates[0]) if candidates.size else 0
    else:
        vein = 0
    upper = centroids[vein + 1] if vein + 1 < centroids.size else 1.0
    boundary = np.float32(0.5 * (centroids[vein] + upper))
    return VeinMap(mask=roi & (labels == vein), score=(boundary - image).astype(np.float32))


def run(image: np.ndarray, roi: np.ndarray, params: KMeansParams) -> VeinMap:
    if params.mode == "reference":
        masked = np.where(roi, image, np.float32(0.0)).astype(np.float32)
        return vein_cluster(masked, roi, params, cluster_whole_frame=True)
    return vein_cluster(image, roi, params)


METHODS = (
    Method(
        name="kmeans",
        run=run,
        params=KMeansParams,
        summary="k-means of intensities (3 clusters), keeping the darkest cluster (Fernández & Armada 2017)",
    ),
)

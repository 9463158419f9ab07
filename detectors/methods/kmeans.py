"""k-means intensity clustering keeping the darkest (vein) cluster (Fernández & Armada 2017, Eq. (1)).

Clustering runs on the grey-level histogram: Lloyd's k-means (scikit-learn) over the distinct levels,
each weighted by its pixel count, minimises exactly the same sum of squared errors as clustering the
pixels one by one, at a fraction of the cost. Levels are 1/4095 apart (12 bit), so images with at most
4096 grey levels (8-bit, 12-bit sensors, CLAHE output) are clustered exactly.

The bare method clusters the ROI's pixels: give it the skin as ROI, since on a raw frame with a dark
background the darkest cluster is the background (`fernandez2017_kmeans` handles raw frames).

mode="reference" is the paper's use: its image with the pixels outside the ROI set to 0, every pixel of
the frame clustered into 3 (background, surrounding tissue, veins), the vein cluster the darkest one whose
members lie mostly inside the ROI.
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


def vein_cluster(image: np.ndarray, roi: np.ndarray, params: KMeansParams, cluster_whole_frame: bool = False) -> VeinMap:
    """Pixels of the darkest cluster inside the ROI.

    cluster_whole_frame=False clusters the ROI's pixels only. True clusters every pixel of the frame,
    as the paper does with its masked image (pixels outside the ROI set to 0 form the background
    cluster), and keeps the darkest cluster whose members lie mostly inside the ROI.
    """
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

"""k-means vein clustering: Fernandez & Armada (2017), "Multisensory system for the detection and
localization of peripheral subcutaneous veins", Sensors 17(4), 897, Sect. 2, Eq. (1).

The pixels of the masked image (outside the mask set to 0) are partitioned into three clusters
(background, surrounding tissue, veins) minimising Eq. (1), the sum over clusters of the squared
distances to the centroids m_k = sum_{i in C_k} x_i / n_k; the vein cluster is the darkest one whose pixels
lie mostly inside the mask. Lloyd's iterations from several starts, the lowest Eq. (1) kept.
"""
from __future__ import annotations

import numpy as np


def _lloyd(values: np.ndarray, centroids: list[float]) -> tuple[float, list[float], np.ndarray]:
    centroids = sorted(centroids)
    labels = None
    for _ in range(300):
        distances = np.stack([(values - m) ** 2 for m in centroids])
        new = np.argmin(distances, axis=0)
        if labels is not None and np.array_equal(new, labels):
            break
        labels = new
        centroids = [float(values[labels == k].mean()) if np.any(labels == k) else centroids[k] for k in range(len(centroids))]
    sse = float(sum(((values[labels == k] - m) ** 2).sum() for k, m in enumerate(centroids)))  # Eq. (1)
    return sse, centroids, labels


def kmeans_veins(image: np.ndarray, roi: np.ndarray, whole_frame: bool = True) -> np.ndarray:
    """The vein cluster of the 3 (boolean); whole_frame=False (not the paper) clusters the ROI's pixels only."""
    if not whole_frame:
        values = np.asarray(image, dtype=np.float64)[roi]
        starts = [list(np.quantile(values, q)) for q in ([1 / 6, 1 / 2, 5 / 6], [0.05, 0.5, 0.95])]
        _, centroids, labels = min((_lloyd(values, [float(c) for c in s]) for s in starts), key=lambda res: res[0])
        veins = np.zeros(image.shape, dtype=bool)
        veins[roi] = labels == int(np.argmin(centroids))
        return veins
    values = np.where(roi, np.asarray(image, dtype=np.float64), 0.0).ravel()
    starts = [list(np.quantile(values, q)) for q in ([1 / 6, 1 / 2, 5 / 6], [0.05, 0.5, 0.95], [0.01, 0.3, 0.99])]
    starts.append([values.min(), values.mean(), values.max()])
    best = min((_lloyd(values, [float(c) for c in start]) for start in starts), key=lambda result: result[0])
    _, centroids, labels = best
    order = np.argsort(centroids)
    labels = labels.reshape(image.shape)
    for cluster in order:  # darkest first
        members = labels == cluster
        if (members & roi).sum() > members.sum() / 2:
            return members & roi
    return np.zeros(image.shape, dtype=bool)

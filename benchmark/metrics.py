"""Per-image vein-segmentation scores inside the skin ROI, and 3D position errors.

Pixel scores come from the confusion matrix of the predicted and true vein masks restricted to the
region of interest (ROI, the skin). With TP, FP, FN, TN counted over ROI pixels and N = their sum:

- ``precision`` = TP / (TP + FP): the first paper's "TP rate" (Fernández & Armada 2017, eq. 5);
- ``accuracy`` = (TP + TN) / N (eq. 6);  ``error_rate`` = (FP + FN) / N (eq. 7);
- ``sensitivity`` = TP / (TP + FN);  ``specificity`` = TN / (TN + FP);
- ``f1`` = 2 TP / (2 TP + FP + FN), identical to the Dice coefficient;
- ``mcc`` = (TP TN − FP FN) / sqrt((TP + FP)(TP + FN)(TN + FP)(TN + FN)) (Matthews).

**Zero denominators** (empty prediction and/or empty truth, or an all-vein ROI): the score is 1 when
the prediction equals the truth inside the ROI (FP = FN = 0) and 0 otherwise. So an image without
veins scored with an empty prediction gets precision = sensitivity = F1 = MCC = 1, an empty
prediction on an image with veins gets precision = sensitivity = F1 = MCC = 0, and a non-empty
prediction on an image without veins gets sensitivity = 0. The same rule applies to clDice and the
centreline scores. AUC alone is undefined (NaN) when the ROI holds one class only; aggregation
drops NaN (see :mod:`benchmark.stats`). An empty ROI raises ``ValueError``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.morphology import skeletonize
from sklearn.metrics import roc_auc_score

#: Scores where a lower value is better; every other score in :func:`image_metrics` is higher-is-better.
LOWER_IS_BETTER = frozenset({"error_rate"})


@dataclass(frozen=True)
class ConfusionCounts:
    """Pixel counts inside the ROI: true/false positives and negatives."""

    tp: int
    fp: int
    fn: int
    tn: int

    @property
    def exact(self) -> bool:
        """True when the prediction equals the truth (no false positive nor false negative)."""
        return self.fp == 0 and self.fn == 0


@dataclass(frozen=True)
class AxisError:
    """Position error along one axis (mm), over points: min/max/mean of |error|, signed bias, RMS."""

    min_abs_mm: float
    max_abs_mm: float
    mean_abs_mm: float
    bias_mm: float
    rms_mm: float


def confusion_counts(pred: np.ndarray, truth: np.ndarray, roi: np.ndarray) -> ConfusionCounts:
    """Confusion counts of boolean masks ``pred`` and ``truth`` over the pixels where ``roi`` is True."""
    pred, truth, roi = _masks(pred=pred, truth=truth, roi=roi)
    p, t = pred[roi], truth[roi]
    tp = int(np.count_nonzero(p & t))
    fp = int(np.count_nonzero(p & ~t))
    fn = int(np.count_nonzero(~p & t))
    return ConfusionCounts(tp=tp, fp=fp, fn=fn, tn=int(p.size) - tp - fp - fn)


def pixel_metrics(counts: ConfusionCounts) -> dict[str, float]:
    """Precision (eq. 5 "TP rate"), accuracy (eq. 6), error rate (eq. 7), sensitivity, specificity,
    F1 (= Dice) and MCC of one image, with the module's zero-denominator rule."""
    tp, fp, fn, tn = counts.tp, counts.fp, counts.fn, counts.tn
    total = tp + fp + fn + tn
    exact = counts.exact
    mcc_den = math.sqrt(float(tp + fp) * float(tp + fn) * float(tn + fp) * float(tn + fn))
    return {
        "precision": _ratio(tp, tp + fp, exact),
        "accuracy": (tp + tn) / total,
        "error_rate": (fp + fn) / total,
        "sensitivity": _ratio(tp, tp + fn, exact),
        "specificity": _ratio(tn, tn + fp, exact),
        "f1": _ratio(2 * tp, 2 * tp + fp + fn, exact),
        "mcc": (float(tp) * tn - float(fp) * fn) / mcc_den if mcc_den > 0 else float(exact),
    }


def cldice(pred: np.ndarray, truth: np.ndarray, roi: np.ndarray) -> float:
    """Centreline Dice (Shit et al. 2021, CVPR) of the masks restricted to the ROI.

    With skeletons S_P = skeletonize(P), S_L = skeletonize(L) (scikit-image):
    Tprec = |S_P ∩ L| / |S_P|, Tsens = |S_L ∩ P| / |S_L|, clDice = 2 Tprec Tsens / (Tprec + Tsens)
    (0 when both are 0; zero denominators follow the module's rule).
    """
    pred, truth, roi = _masks(pred=pred, truth=truth, roi=roi)
    p, t = pred & roi, truth & roi
    exact = bool(np.array_equal(p, t))
    skel_p, skel_t = skeletonize(p), skeletonize(t)
    tprec = _ratio(int(np.count_nonzero(skel_p & t)), int(np.count_nonzero(skel_p)), exact)
    tsens = _ratio(int(np.count_nonzero(skel_t & p)), int(np.count_nonzero(skel_t)), exact)
    return 2 * tprec * tsens / (tprec + tsens) if tprec + tsens > 0 else 0.0


def centreline_precision_recall(
    pred_centreline: np.ndarray,
    truth_centreline: np.ndarray,
    roi: np.ndarray,
    tolerance_px: float = 2.0,
) -> tuple[float, float]:
    """Centreline precision and recall with a distance tolerance, over centreline pixels in the ROI.

    Precision = fraction of predicted centreline pixels whose Euclidean distance to the nearest true
    centreline pixel is <= ``tolerance_px``; recall = fraction of true centreline pixels within
    ``tolerance_px`` of a predicted one (``scipy.ndimage.distance_transform_edt``). Zero
    denominators follow the module's rule (both empty: 1, 1).
    """
    if not tolerance_px >= 0:
        raise ValueError(f"tolerance_px must be >= 0, got {tolerance_px}")
    pred, truth, roi = _masks(pred_centreline=pred_centreline, truth_centreline=truth_centreline, roi=roi)
    p, t = pred & roi, truth & roi
    exact = not p.any() and not t.any()
    n_p, n_t = int(np.count_nonzero(p)), int(np.count_nonzero(t))
    if n_p == 0 or n_t == 0:
        return _ratio(0, n_p, exact), _ratio(0, n_t, exact)
    dist_to_t = ndimage.distance_transform_edt(~t)
    dist_to_p = ndimage.distance_transform_edt(~p)
    precision = np.count_nonzero(dist_to_t[p] <= tolerance_px) / n_p
    recall = np.count_nonzero(dist_to_p[t] <= tolerance_px) / n_t
    return float(precision), float(recall)


def roc_auc(score: np.ndarray, truth: np.ndarray, roi: np.ndarray) -> float:
    """Area under the ROC curve of a soft vein score (higher = more vein-like) over ROI pixels
    (``sklearn.metrics.roc_auc_score``); NaN when the ROI holds only vein or only non-vein pixels."""
    truth, roi = _masks(truth=truth, roi=roi)
    score = np.asarray(score, dtype=float)
    if score.shape != truth.shape:
        raise ValueError(f"score must have the mask shape {truth.shape}, got {score.shape}")
    if not np.all(np.isfinite(score[roi])):
        raise ValueError("score must be finite inside the roi")
    labels = truth[roi]
    if labels.all() or not labels.any():
        return math.nan
    return float(roc_auc_score(labels, score[roi]))


def per_vein_recall(pred: np.ndarray, vein_id_mask: np.ndarray, roi: np.ndarray) -> dict[int, float]:
    """Recall of each vein: |pred ∩ vein_k ∩ ROI| / |vein_k ∩ ROI| for every id k > 0 of
    ``vein_id_mask`` (int, 0 = no vein) that has pixels in the ROI."""
    pred, roi = _masks(pred=pred, roi=roi)
    ids = np.asarray(vein_id_mask)
    if ids.shape != pred.shape or not np.issubdtype(ids.dtype, np.integer):
        raise ValueError(f"vein_id_mask must be an integer array of shape {pred.shape}, got {ids.dtype} {ids.shape}")
    if np.any(ids < 0):
        raise ValueError("vein_id_mask must be >= 0 (0 = no vein)")
    inside = ids[roi]
    hits = inside[pred[roi]]
    total = np.bincount(inside)
    found = np.bincount(hits, minlength=total.size)
    return {int(k): float(found[k] / total[k]) for k in np.flatnonzero(total) if k > 0}


def image_metrics(
    pred_mask: np.ndarray,
    truth_mask: np.ndarray,
    roi: np.ndarray,
    *,
    score: np.ndarray | None = None,
    pred_centreline: np.ndarray | None = None,
    truth_centreline: np.ndarray | None = None,
    tolerance_px: float = 2.0,
) -> dict[str, float]:
    """Every per-image score: :func:`pixel_metrics`, ``cldice``, ``centreline_precision``,
    ``centreline_recall`` and ``auc`` (NaN without ``score``).

    A missing centreline is the scikit-image skeleton of the corresponding mask.
    """
    pred_mask, truth_mask, roi = _masks(pred_mask=pred_mask, truth_mask=truth_mask, roi=roi)
    scores = pixel_metrics(confusion_counts(pred_mask, truth_mask, roi))
    scores["cldice"] = cldice(pred_mask, truth_mask, roi)
    pred_cl = skeletonize(pred_mask & roi) if pred_centreline is None else pred_centreline
    truth_cl = skeletonize(truth_mask & roi) if truth_centreline is None else truth_centreline
    cl_p, cl_r = centreline_precision_recall(pred_cl, truth_cl, roi, tolerance_px)
    scores["centreline_precision"] = cl_p
    scores["centreline_recall"] = cl_r
    scores["auc"] = math.nan if score is None else roc_auc(score, truth_mask, roi)
    return scores


def position_error(pred_mm: np.ndarray, true_mm: np.ndarray) -> dict[str, AxisError]:
    """Per-axis error of predicted 3D points against true ones, both (N, 3) in mm, as the first
    paper's Table 2 (min, max and mean of |pred − true|) plus the signed bias mean(pred − true)
    and the RMS error. Keys ``"x"``, ``"y"``, ``"z"``."""
    pred = np.asarray(pred_mm, dtype=float)
    true = np.asarray(true_mm, dtype=float)
    if pred.ndim != 2 or pred.shape[1] != 3 or pred.shape[0] == 0:
        raise ValueError(f"pred_mm must have shape (N >= 1, 3), got {pred.shape}")
    if true.shape != pred.shape:
        raise ValueError(f"true_mm must have the shape of pred_mm {pred.shape}, got {true.shape}")
    if not (np.all(np.isfinite(pred)) and np.all(np.isfinite(true))):
        raise ValueError("pred_mm and true_mm must be finite")
    err = pred - true
    abs_err = np.abs(err)
    return {
        axis: AxisError(
            min_abs_mm=float(abs_err[:, i].min()),
            max_abs_mm=float(abs_err[:, i].max()),
            mean_abs_mm=float(abs_err[:, i].mean()),
            bias_mm=float(err[:, i].mean()),
            rms_mm=float(np.sqrt(np.mean(err[:, i] ** 2))),
        )
        for i, axis in enumerate("xyz")
    }


def _ratio(numerator: int, denominator: int, exact: bool) -> float:
    """numerator / denominator, or the zero-denominator rule: 1 if the prediction is exact, else 0."""
    return numerator / denominator if denominator > 0 else float(exact)


def _masks(**arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """Validate boolean 2D masks of one shape (the ROI must hold at least one pixel)."""
    out = []
    shape = None
    for name, array in arrays.items():
        mask = np.asarray(array)
        if mask.dtype != bool:
            raise ValueError(f"{name} must be a boolean mask, got dtype {mask.dtype}")
        if mask.ndim != 2:
            raise ValueError(f"{name} must be 2D (H, W), got shape {mask.shape}")
        if shape is not None and mask.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {mask.shape}")
        if name == "roi" and not mask.any():
            raise ValueError("roi must contain at least one pixel")
        shape = mask.shape
        out.append(mask)
    return tuple(out)

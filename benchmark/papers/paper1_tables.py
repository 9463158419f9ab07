"""Paper 1's tables from `paper1.run_paper1`: Table 1 (TP, accuracy, error rate per scene and method)
and Table 2 (min, max, mean absolute and signed per-axis position error), with the paper's numbers.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Sequence

import numpy as np

from benchmark.metrics import position_error

from .paper1 import SceneResult

__all__ = ["PAPER1_TABLE1", "PAPER1_TABLE2", "table1", "axis_errors", "table2"]

#: Fernández & Armada 2017, Table 1 (per cent): test -> method -> (TP, accuracy, error rate).
#: Test 3's TP values are not legible in the stored text of the paper (None).
PAPER1_TABLE1 = {
    "fernandez2017-hand-dorsum": {"fernandez2017_max_curvature": (21.9, 97.0, 3.0), "fernandez2017_kmeans": (86.7, 96.5, 3.5)},
    "fernandez2017-wrist": {"fernandez2017_max_curvature": (16.0, 97.3, 2.7), "fernandez2017_kmeans": (72.3, 97.0, 3.0)},
    "fernandez2017-forearm": {"fernandez2017_max_curvature": (None, 97.1, 2.9), "fernandez2017_kmeans": (None, 96.1, 3.9)},
}
#: Table 2 (mm): axis -> (minimum, maximum, mean absolute error) over the control points.
PAPER1_TABLE2 = {"x": (2.1, 3.5, 2.5), "y": (1.8, 4.6, 2.9), "z": (0.1, 9.9, 3.1)}


def table1(results: Sequence[SceneResult]) -> list[dict[str, Any]]:
    """One row per scene and method: our scores (per cent) beside the paper's."""
    rows = []
    for result in results:
        for method, ours in result.detection.items():
            paper = PAPER1_TABLE1.get(result.name, {}).get(method, (None, None, None))
            rows.append({"scene": result.name, "method": method, **ours,
                         "paper_tp_percent": paper[0], "paper_accuracy_percent": paper[1],
                         "paper_error_rate_percent": paper[2]})
    return rows


def axis_errors(mapped_mm: np.ndarray, true_mm: np.ndarray, z_offset_mm: float = 0.0) -> dict[str, Any]:
    """`benchmark.metrics.position_error` over the points with a valid mapping (finite), after
    subtracting `z_offset_mm` from the mapped z; with the numbers of points used and dropped."""
    mapped = np.array(mapped_mm, float, copy=True)
    mapped[:, 2] -= z_offset_mm
    ok = np.all(np.isfinite(mapped), axis=1)
    errors = {"points": int(ok.sum()), "dropped": int((~ok).sum())}
    if ok.any():
        errors.update({axis: dataclasses.asdict(e) for axis, e in position_error(mapped[ok], np.asarray(true_mm)[ok]).items()})
    return errors


def table2(results: Sequence[SceneResult], skin_z_offset_mm: float) -> dict[str, Any]:
    """Per-axis errors of the control points pooled over the scenes (the paper's Table 2), per
    scene, of the k-means vein pixels, and of the control points after the skin offset calibration."""
    control_mapped = np.concatenate([r.control_mapped_mm for r in results])
    control_true = np.concatenate([r.control_true_mm for r in results])
    return {
        "control_points": axis_errors(control_mapped, control_true),
        "control_points_skin_calibrated": axis_errors(control_mapped, control_true, skin_z_offset_mm),
        "vein_pixels": axis_errors(np.concatenate([r.vein_mapped_mm for r in results]),
                                   np.concatenate([r.vein_true_mm for r in results])),
        "per_scene": {r.name: axis_errors(r.control_mapped_mm, r.control_true_mm) for r in results},
        "skin_z_offset_mm": skin_z_offset_mm,
        "paper": {axis: dict(zip(("min_abs_mm", "max_abs_mm", "mean_abs_mm"), v)) for axis, v in PAPER1_TABLE2.items()},
    }

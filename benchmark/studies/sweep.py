"""Parameter sweeps: every combination of the swept values, one `Measurement` each, and the best.

`run_settings` evaluates settings in order with one child seed each (`numpy.random.SeedSequence(seed)
.spawn`), so a result depends only on the master seed and the setting's position. The first swept
parameter is the x axis; each combination of the others is one series (e.g. one skin type).
`best_per_series` names, per series, the x value of largest IC, and, since neighbouring x values
differ by less than the Monte Carlo noise near a broad optimum, the plateau: the `SMOOTH_POINTS`
running mean of IC over x (`scipy.ndimage.uniform_filter1d`, edges repeated), its peak and the
contiguous x range around the peak where it stays at or above `PLATEAU_FRACTION` of the peak.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from scipy.ndimage import uniform_filter1d

from detectors.registry import Detector
from render.io import write_json

from .evaluate import Measurement, evaluate
from .output import write_csv
from .parameters import StudySetting
from .study_scene import StudyRig

__all__ = ["run_settings", "SeriesBest", "best_per_series", "write_sweep", "SMOOTH_POINTS", "PLATEAU_FRACTION"]

SMOOTH_POINTS = 5
PLATEAU_FRACTION = 0.9

Evaluate = Callable[[StudySetting, StudyRig, Detector, np.random.SeedSequence], Measurement]


def run_settings(settings: Sequence[StudySetting], rig: StudyRig, detector: Detector, seed: int,
                 progress: bool = False, evaluate_one: Evaluate = evaluate) -> list[Measurement]:
    """Evaluate every setting (module docstring); `progress` shows a rich progress bar."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: must be an integer >= 0, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(len(settings))
    if not progress:
        return [evaluate_one(s, rig, detector, c) for s, c in zip(settings, children)]
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    results = []
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn()) as bar:
        task = bar.add_task("study", total=len(settings))
        for setting, child in zip(settings, children):
            bar.update(task, description=_label(setting))
            results.append(evaluate_one(setting, rig, detector, child))
            bar.advance(task)
    return results


def _label(setting: StudySetting) -> str:
    return f"{setting.band_nm:g} nm, F{setting.fitzpatrick}, {setting.led_angle_deg:g} deg"


@dataclass(frozen=True)
class SeriesBest:
    """One series' optimum: its fixed values, the measurements in x order, the one of largest IC, the
    running mean of IC, the x of its peak and the plateau (lowest, highest x) around that peak."""

    series: dict[str, float]
    group: tuple[Measurement, ...]
    best: Measurement
    smoothed_ic: tuple[float, ...]
    smoothed_peak_x: float
    plateau_x: tuple[float, float]


def _series_key(m: Measurement, fields: Sequence[str]) -> tuple:
    record = m.setting.record()
    return tuple(record[f] for f in fields)


def best_per_series(measurements: Sequence[Measurement], x_field: str, series_fields: Sequence[str]) -> list[SeriesBest]:
    """Per series (combination of `series_fields`), the best x and the IC plateau over `x_field`."""
    groups: dict[tuple, list[Measurement]] = {}
    for m in measurements:
        groups.setdefault(_series_key(m, series_fields), []).append(m)
    result = []
    for key, group in groups.items():
        group = sorted(group, key=lambda m: getattr(m.setting, x_field))
        xs = [getattr(m.setting, x_field) for m in group]
        smooth = uniform_filter1d(np.array([m.ic for m in group]), size=min(SMOOTH_POINTS, len(group)), mode="nearest")
        peak = int(np.argmax(smooth))
        lo = hi = peak
        while lo > 0 and smooth[lo - 1] >= PLATEAU_FRACTION * smooth[peak]:
            lo -= 1
        while hi < len(group) - 1 and smooth[hi + 1] >= PLATEAU_FRACTION * smooth[peak]:
            hi += 1
        result.append(SeriesBest(dict(zip(series_fields, key)), tuple(group), max(group, key=lambda m: m.ic),
                                 tuple(smooth.tolist()), xs[peak], (xs[lo], xs[hi])))
    return result


def write_sweep(folder: str | Path, measurements: Sequence[Measurement], bests: Sequence[SeriesBest],
                meta: dict[str, Any]) -> dict[str, Path]:
    """`sweep.csv` (one row per setting) and `sweep.json` (meta, rows, best per series) in `folder`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows = [m.record() for m in measurements]
    paths = {"csv": folder / "sweep.csv", "json": folder / "sweep.json"}
    write_csv(paths["csv"], rows)
    write_json(paths["json"], {
        **meta, "rows": rows,
        "best": [{"series": b.series, "best": b.best.record(), "smoothed_peak_x": b.smoothed_peak_x,
                  "plateau_x": list(b.plateau_x), "smoothed_ic": list(b.smoothed_ic),
                  "smooth_points": SMOOTH_POINTS, "plateau_fraction": PLATEAU_FRACTION} for b in bests],
    })
    return paths

"""Stratified leaderboard plots: how the top methods' scores change with vein depth, skin type, BMI
and band, with their bootstrap intervals, read from a leaderboard JSON (:mod:`benchmark.leaderboard`).

:func:`write_plots` writes one PNG per figure next to ``leaderboard.md`` (atomically) and returns the
numbers it drew (:class:`Panel`), so what is plotted can be checked against the JSON:

- ``leaderboard_depth.png``: F1 by the image's vein depth and the detectability curve, per-vein
  recall by the vein's top depth below the skin;
- ``leaderboard_fitzpatrick.png``, ``leaderboard_bmi.png``, ``leaderboard_band.png``: F1 by
  Fitzpatrick type, WHO BMI class and LED band.
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.stats import label_sort_key

#: Methods drawn per panel: the top of the ranking.
TOP_METHODS = 6

_TITLES = {
    "image_vein_depth_mm": "image's vein top depth (mm, pixel-weighted)",
    "vein_depth_mm": "vein top depth below the skin (mm)",
    "fitzpatrick": "Fitzpatrick skin type",
    "bmi": "BMI class (kg m$^{-2}$)",
    "band_nm": "LED band (nm)",
    "site": "imaging site",
    "camera_kind": "camera",
    "vein_diameter_mm": "vein diameter (mm)",
}
_METRIC_NAMES = {"f1": "F1 (Dice)", "vein_recall": "per-vein recall"}

#: File name -> the (stratum, metric) panels it shows, left to right.
FIGURES: dict[str, tuple[tuple[str, str], ...]] = {
    "leaderboard_depth.png": (("image_vein_depth_mm", "f1"), ("vein_depth_mm", "vein_recall")),
    "leaderboard_fitzpatrick.png": (("fitzpatrick", "f1"),),
    "leaderboard_bmi.png": (("bmi", "f1"),),
    "leaderboard_band.png": (("band_nm", "f1"),),
    "leaderboard_site.png": (("site", "f1"), ("camera_kind", "f1"), ("vein_diameter_mm", "vein_recall")),
}


@dataclass(frozen=True)
class Panel:
    """The numbers of one plot panel: per method, the mean and interval bounds of ``metric`` in each
    stratum label (NaN where the method has no data or the interval is undefined), and the counts."""

    stratum: str
    metric: str
    labels: tuple[str, ...]
    methods: tuple[str, ...]
    value: np.ndarray  # (methods, labels)
    low: np.ndarray
    high: np.ndarray
    n: np.ndarray


def panel_data(board: Mapping[str, Any], stratum: str, metric: str, top: int = TOP_METHODS) -> Panel | None:
    """The panel of ``metric`` by ``stratum`` for the ``top`` best successful methods of ``board``
    (None when none of them has that stratum)."""
    methods = [name for name in board["ranking"] if board["methods"][name]["status"] == "ok"][:top]
    groups = {name: board["methods"][name].get("strata", {}).get(stratum, {}) for name in methods}
    methods = [name for name in methods if groups[name]]
    if not methods:
        return None
    labels = tuple(sorted({label for name in methods for label in groups[name]}, key=label_sort_key))
    table = np.full((4, len(methods), len(labels)), np.nan)
    for i, name in enumerate(methods):
        for j, label in enumerate(labels):
            interval = groups[name].get(label, {}).get(metric)
            if interval:
                table[:, i, j] = [np.nan if interval[k] is None else interval[k] for k in ("value", "low", "high", "n")]
    return Panel(stratum, metric, labels, tuple(methods), table[0], table[1], table[2], np.nan_to_num(table[3]).astype(int))


def write_plots(board: Mapping[str, Any], out_dir: Path, top: int = TOP_METHODS) -> dict[str, tuple[Panel, ...]]:
    """Draw every figure of :data:`FIGURES` that has data into ``out_dir`` (PNG, atomic); return
    file name -> the panels drawn."""
    from matplotlib.figure import Figure

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for name, wanted in FIGURES.items():
        panels = tuple(p for p in (panel_data(board, s, m, top) for s, m in wanted) if p is not None)
        if not panels:
            continue
        figure = Figure(figsize=(5.2 * len(panels) + 1.8, 4.0), layout="constrained")
        axes = np.atleast_1d(figure.subplots(1, len(panels), squeeze=False)[0])
        for ax, panel in zip(axes, panels):
            _draw(ax, panel)
        handles, names = axes[0].get_legend_handles_labels()
        figure.legend(handles, names, loc="outside right center", fontsize=8, title=f"top {len(panels[0].methods)} by F1")
        level = round(100 * board["settings"]["confidence"])
        figure.suptitle(f"Dataset {_dataset_label(board['dataset_hash'])}: means with {level} % bootstrap intervals",
                        fontsize=10)
        _save_atomic(figure, out_dir / name)
        written[name] = panels
    return written


def _dataset_label(dataset_hash: str) -> str:
    """'bench-standard-test (97d16802)' from 'bench-standard-test:97d16802…' (a bare hash: its first 12)."""
    name, _, digest = dataset_hash.rpartition(":")
    return f"{name} ({digest[:8]})" if name else digest[:12]


def _draw(ax, panel: Panel) -> None:
    """Means with interval bars per label, one line per method, methods dodged sideways."""
    x = np.arange(len(panel.labels), dtype=float)
    width = 0.6 / max(len(panel.methods), 1)
    for i, name in enumerate(panel.methods):
        offset = (i - (len(panel.methods) - 1) / 2) * width
        value, low, high = panel.value[i], panel.low[i], panel.high[i]
        errors = np.vstack([np.where(np.isnan(low), 0.0, value - low), np.where(np.isnan(high), 0.0, high - value)])
        ax.errorbar(x + offset, value, yerr=np.nan_to_num(errors), marker="o", markersize=4, capsize=2,
                    linewidth=1.2, label=name)
    ax.set_xticks(x, panel.labels, rotation=30 if len(panel.labels) > 5 else 0, fontsize=8)
    ax.set_xlabel(_TITLES.get(panel.stratum, panel.stratum))
    ax.set_ylabel(_METRIC_NAMES.get(panel.metric, panel.metric))
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)


def _save_atomic(figure, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    figure.savefig(tmp, format="png", dpi=110, metadata={"Software": None})
    os.replace(tmp, path)


def plot_links(names: Sequence[str]) -> list[str]:
    """Markdown image links of the written plot files (for leaderboard.md)."""
    return [f"![{name.removesuffix('.png').replace('_', ' ')}]({name})" for name in names]

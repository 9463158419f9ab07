"""Run both reproductions and write `results/papers/`: README.md (tables beside the papers' numbers,
agree / disagree and why), paper1.json, paper2.json and the PNG figures.

`full_settings()` is the committed run; `quick_settings()` is a tiny run (one paper-1 scene at
1/4 scale, four subjects at 1/8 scale, small kernel tables) for tests and smoke checks: its numbers only
show that the pipeline runs end to end.
"""
from __future__ import annotations

import json
import platform
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from render.io import write_json
from scenes import KernelSettings
from render.provenance import code_version

from . import figures
from .paper1 import Paper1Settings, run_paper1
from .paper1_tables import table1, table2
from .paper2 import Paper2Settings, base_scene, run_population
from .paper2_tables import OUTCOMES, contrast_sweep, fractions, group_fractions, nir_vs_visible, regression, vein_counts
from .population import PopulationSpec
from .report import readme

__all__ = ["Settings", "full_settings", "quick_settings", "paper2_summary", "reproduce"]

#: Contrast thresholds of the sensitivity figure (fractions).
SWEEP_THRESHOLDS = tuple(np.round(np.arange(0.0025, 0.0601, 0.0025), 4))


@dataclass(frozen=True)
class Settings:
    """The two runs' settings and which paper-2 subjects' frames go into the figure."""

    paper1: Paper1Settings
    paper2: Paper2Settings
    frame_subjects: tuple[int, ...]
    quick: bool


def full_settings() -> Settings:
    """The committed run: paper 1 at full SWIR resolution, 101 subjects at 1/4 scale."""
    return Settings(Paper1Settings(), Paper2Settings(), frame_subjects=(0, 1, 2, 3), quick=False)


def quick_settings() -> Settings:
    """A tiny run for tests (see the module docstring)."""
    small = KernelSettings(kernel_photons=50_000, profile_photons_per_bin=1_000, depth_step_mm=0.5)
    paper1 = Paper1Settings(scenes=("fernandez2017-hand-dorsum",), swir_scale=0.25, kernel=small,
                            registration_pairs=30, control_points_per_scene=5)
    paper2 = Paper2Settings(scale=0.125, kernel=small, population=PopulationSpec(size=4))
    return Settings(paper1, paper2, frame_subjects=(0, 1), quick=True)


def paper2_summary(records: list[dict[str, Any]], settings: Paper2Settings, forearm_length_mm: float) -> dict[str, Any]:
    """Every population table of `paper2_tables` for both bands."""
    bands = [f"{b:g}" for b in settings.bands_nm]
    return {
        "overall": {b: fractions(records, b) for b in bands},
        "outcomes": {b: {key: fractions(records, b, key) for key in OUTCOMES} for b in bands},
        "groups": {b: group_fractions(records, b) for b in bands},
        "vein_counts": {b: vein_counts(records, b) for b in bands},
        "regression": {b: regression(records, b, forearm_length_mm) for b in bands},
        "nir_vs_visible": nir_vs_visible(records, bands[0], bands[1]),
        "threshold_sweep": contrast_sweep(records, bands[0], SWEEP_THRESHOLDS),
        "forearm_length_mm": forearm_length_mm,
    }


def reproduce(out: str | Path, settings: Settings, log: Callable[[str], None] = print,
              only: str | None = None) -> dict[str, Any]:
    """Run paper 1 and paper 2 with `settings` and write every output file into `out`; returns the
    two JSON documents. `only="paper1"` (or `"paper2"`) runs that paper alone and takes the other's
    numbers from the JSON already in `out` (its own code version stays recorded in it)."""
    if only not in (None, "paper1", "paper2"):
        raise ValueError(f"only: must be 'paper1', 'paper2' or None, got {only!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    kept_doc = None
    if only is not None:
        other = "paper2" if only == "paper1" else "paper1"
        path = out / f"{other}.json"
        if not path.is_file():
            raise ValueError(f"only: {only} alone needs {other}.json from an earlier run in {out}")
        kept_doc = json.loads(path.read_text())
        if kept_doc.get("context", {}).get("quick") != settings.quick:
            raise ValueError(f"only: {path} is from a {'full' if settings.quick else 'quick'} run; run both papers")
    if only == "paper2":
        paper1 = kept_doc
        paper1_seconds = 0.0
    else:
        paper1, paper1_seconds, results = _run_paper1(settings, log)
    if only == "paper1":
        paper2, paper2_seconds, records, kept = kept_doc, 0.0, None, None
    else:
        paper2, paper2_seconds, records, kept = _run_paper2(settings, log)
    context = {"quick": settings.quick, "code_version": code_version(), "machine": platform.platform(),
               "seconds": paper1_seconds + paper2_seconds, "reused": None if only is None else other}
    if only != "paper2":
        figures.paper1_segmentations(out / "paper1_segmentations.png", results)
        figures.paper1_position_errors(out / "paper1_position_errors.png", paper1["table2"])
        write_json(out / "paper1.json", {**paper1, "context": context})
    if only != "paper1":
        summary = paper2["summary"]
        forearm = summary["forearm_length_mm"]
        figures.paper2_detection(out / "paper2_detection.png", summary["overall"])
        figures.paper2_trends(out / "paper2_trends.png", records, summary["regression"], forearm)
        figures.paper2_groups(out / "paper2_groups.png", summary["groups"])
        figures.paper2_shadows(out / "paper2_shadows.png", records, settings.paper2.rule.min_contrast)
        figures.paper2_threshold(out / "paper2_threshold.png", summary["threshold_sweep"],
                                 settings.paper2.rule.min_contrast)
        figures.paper2_frames(out / "paper2_frames.png", kept, records)
        write_json(out / "paper2.json", {**paper2, "context": context})
    readme(out / "README.md", paper1, paper2, context)
    log(f"wrote {out} in {context['seconds']:.0f} s")
    return {"paper1": paper1, "paper2": paper2, "context": context}


def _run_paper1(settings: Settings, log: Callable[[str], None]) -> tuple[dict[str, Any], float, list]:
    start = time.perf_counter()
    results, registration = run_paper1(settings.paper1, progress=log)
    paper1_seconds = time.perf_counter() - start
    log(f"paper 1 done in {paper1_seconds:.0f} s")
    tables = {"table1": table1(results), "table2": table2(results, registration["skin_z_offset_mm"])}
    transform = registration["transform"]
    paper1 = {"settings": settings.paper1.record(), **tables, "seconds": paper1_seconds,
              "registration": {"rotation_rad": transform.rotation_rad, "scale": transform.scale,
                               "translation_px": transform.translation_px, "inliers": registration["inliers"],
                               "pairs": registration["pairs"], "skin_z_offset_mm": registration["skin_z_offset_mm"]}}
    return paper1, paper1_seconds, results


def _run_paper2(settings: Settings, log: Callable[[str], None]) -> tuple[dict[str, Any], float, list, dict]:
    start = time.perf_counter()
    last = [start]

    def progress(done: int, total: int) -> None:
        if time.perf_counter() - last[0] > 30 or done == total:
            last[0] = time.perf_counter()
            log(f"paper 2: {done}/{total} subjects, {last[0] - start:.0f} s")

    records, kept = run_population(settings.paper2, progress, keep_frames=settings.frame_subjects)
    paper2_seconds = time.perf_counter() - start
    forearm = float(base_scene(settings.paper2).site.length_mm)
    paper2 = {"settings": settings.paper2.record(), "summary": paper2_summary(records, settings.paper2, forearm),
              "subjects": records, "seconds": paper2_seconds}
    return paper2, paper2_seconds, records, kept


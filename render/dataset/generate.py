"""Generate a dataset: one task per missing sample on a local pool or a Dask cluster, each
finished sample committed atomically and recorded in the manifest, resumable after any crash."""
from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import json
import os
import time
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from scenes import Scene, load_scene

from .card import DEFAULT_LICENCE, build_card, check_resumable, read_card, write_card
from .commit import commit_sample, recover
from .layout import LAYOUT
from .manifest import dataset_hash
from .runner import run_dask, run_local
from .seeds import sample_id, sample_seed
from .store import Store
from .task import SampleTask, render_sample
from .vary import MAX_ATTEMPTS, Vary, parse_vary

__all__ = ["generate", "GenerationSummary"]


@dataclass(frozen=True)
class GenerationSummary:
    """What a `generate` call did: samples requested, rendered by this call, ok and skipped in
    the folder, wall time (s) and the dataset hash."""

    out: str
    samples: int
    rendered: int
    ok: int
    skipped: int
    seconds: float
    hash: str


def _generator() -> dict[str, str]:
    try:
        version = importlib.metadata.version("veinbench")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    return {"name": "veinbench", "version": version}


def _progress(enabled: bool, total: int, done: int):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, \
        TimeRemainingColumn

    bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("ETA"), TimeRemainingColumn(), disable=not enabled)
    bar.add_task("samples", total=total, completed=done)
    return bar


def generate(out: str | os.PathLike, *, preset: str, samples: int, seed: int, vary: str | tuple[Vary, ...] = "",
             overrides: Mapping[str, Any] | None = None, workers: int = 1, scheduler: Any = None,
             licence: str = DEFAULT_LICENCE, progress: bool = False,
             scenes: Sequence[Scene] | None = None, auto_exposure: float | None = None) -> GenerationSummary:
    """Render samples 0..`samples`-1 of `preset` (a name or a YAML path) into `out` (a folder or an
    fsspec URL). `vary` gives the per-sample ranges (`render.dataset.vary`), `overrides` dotted-path
    scene edits applied to every sample (`Scene.with_overrides(paths=...)`), `seed` the master seed.
    `scenes` instead gives every sample its own scene (one per sample; `preset` then only names the
    set, and `vary`/`overrides` must be empty); `auto_exposure` meters each camera's exposure
    (`render.capture.capture`). Runs on `workers` local processes, or on the Dask cluster
    `scheduler` (address or Client). Rerunning with the same arguments finishes what an
    interrupted run left; the result is the same bytes as an uninterrupted run."""
    start = time.perf_counter()
    if not isinstance(samples, int) or samples < 1:
        raise ValueError(f"samples: must be an integer >= 1, got {samples!r}")
    sample_seed(seed, 0)  # checks the master seed
    if scheduler is None and (not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    ranges = parse_vary(vary) if isinstance(vary, str) else tuple(sorted(vary, key=lambda r: r.name))
    overrides = dict(overrides or {})
    if scenes is not None:
        if len(scenes) != samples or ranges or overrides:
            raise ValueError(f"scenes: give one scene per sample ({samples}) and no vary/overrides, "
                             f"got {len(scenes)} scenes")
        per_sample = [scene.model_dump(mode="json") for scene in scenes]
        scene_sha256 = hashlib.sha256(json.dumps(per_sample, sort_keys=True).encode()).hexdigest()
        name = preset
    else:
        base = load_scene(preset)
        if overrides:
            base = base.with_overrides(paths=overrides)
        scene_data = base.model_dump(mode="json")
        per_sample = [scene_data] * samples
        scene_sha256 = hashlib.sha256(json.dumps(scene_data, sort_keys=True).encode()).hexdigest()
        name = base.name
    settings = {
        "preset": name,
        "scene_sha256": scene_sha256,
        "overrides": overrides,
        "vary": [r.to_dict() for r in ranges],
        "master_seed": int(seed),
        "max_attempts": MAX_ATTEMPTS,
        "licence": licence,
    }
    if scenes is not None:
        settings["scenes"] = "one per sample"
    if auto_exposure is not None:
        settings["auto_exposure"] = float(auto_exposure)
    store = Store(out)
    store.makedirs()
    existing = read_card(store)
    if existing is not None:
        check_resumable(existing, settings)
    kept = recover(store)
    highest = max((r.index for r in kept.values()), default=-1)
    if highest >= samples:
        raise ValueError(f"samples: the folder already holds sample {sample_id(highest)}; "
                         f"use --samples >= {highest + 1}")
    generator = _generator()
    write_card(store, build_card(settings, samples, generator, LAYOUT))
    tasks = [SampleTask(index=i, id=sample_id(i), seed=sample_seed(seed, i), scene=per_sample[i], vary=ranges,
                        generator=generator, auto_exposure=auto_exposure)
             for i in range(samples) if sample_id(i) not in kept]
    if scheduler is not None:
        prefix = f"veinbench-{settings['scene_sha256'][:12]}"
        results = run_dask(render_sample, tasks, scheduler, key=lambda t: f"{prefix}-{t.id}-{t.seed}")
    else:
        results = run_local(render_sample, tasks, workers)
    records = dict(kept)
    with _progress(progress, samples, len(kept)) as bar, contextlib.closing(results):
        for result in results:
            records[result.record.id] = commit_sample(store, result.record, result.files)
            bar.advance(bar.task_ids[0])
    counts = Counter(r.status for r in records.values())
    write_card(store, build_card(settings, samples, generator, LAYOUT,
                                 counts={"ok": counts["ok"], "skipped": counts["skipped"]}))
    return GenerationSummary(store.url, samples, len(tasks), counts["ok"], counts["skipped"],
                             time.perf_counter() - start, dataset_hash(list(records.values())))

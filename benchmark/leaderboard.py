"""The regression leaderboard: score every detector on a pinned dataset, rank, write, compare.

A dataset is any sequence of :class:`Sample` plus a hash that pins it. :func:`run_leaderboard` runs
each detector in its own forked worker process, one frame at a time, under a per-frame time budget:
a detector that raises, crashes, returns an unusable output or exceeds the budget is recorded as
failed with the reason and does not stop the others. Scores are the per-image metrics of
:mod:`benchmark.metrics` inside the ROI, averaged over images with seeded bootstrap intervals
(:mod:`benchmark.stats`), plus per-vein recall, and the same stratified by Fitzpatrick type, BMI
class band and depth (per image) and by vein depth and diameter (per vein). Methods are ranked by F1,
then MCC; for every adjacent pair of the ranking (and rank 1 against rank 5) a paired bootstrap over
the same resampled images says whether their F1 differs (``pairs``; per-image F1 and MCC are kept for
it, aligned with ``sample_ids``). :func:`check_against` compares a new leaderboard with the committed one.
"""
from __future__ import annotations

import contextlib
import json
import math
import multiprocessing
import os
import time
from collections import defaultdict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from benchmark.metrics import LOWER_IS_BETTER, image_metrics, per_vein_recall
from benchmark.stats import (
    Interval,
    bin_label,
    bootstrap_indices,
    interval_excludes_zero,
    label_sort_key,
    paired_difference,
    summarise,
)
from render.provenance import code_version

#: 2 added ``sample_ids``, each method's ``per_image`` scores and ``pairs``; version 1 files still load.
SCHEMA_VERSION = 2
READABLE_SCHEMA_VERSIONS = (1, 2)
JSON_NAME = "leaderboard.json"
MARKDOWN_NAME = "leaderboard.md"
#: The per-image scores kept in each method's record (for the paired comparisons), aligned with ``sample_ids``,
#: rounded to PER_IMAGE_DECIMALS (1e-6 is far below any bootstrap interval's width; it keeps the JSON small).
PER_IMAGE_METRICS = ("f1", "mcc")
PER_IMAGE_DECIMALS = 6
#: The ranks compared besides adjacent ones (1-based): the issue's "top above the 5th".
EXTRA_PAIRS = ((1, 5),)
#: Absolute tolerance floor of the regression check (metric units, scores in [0, 1] or [-1, 1]).
MIN_REGRESSION_TOLERANCE = 0.01

#: A detector: ``f(image, mask=None) -> VeinMap`` with ``.mask`` (bool HxW) and optional ``.score``
#: (float HxW, higher = more vein-like), ``.centreline`` (bool HxW) and ``.params`` (mapping).
Detector = Callable[..., Any]

_COLUMNS = (
    ("f1", "F1 (Dice)"),
    ("mcc", "MCC"),
    ("precision", "Precision (TP rate, eq. 5)"),
    ("accuracy", "Accuracy (eq. 6)"),
    ("error_rate", "Error rate (eq. 7)"),
    ("sensitivity", "Sensitivity"),
    ("specificity", "Specificity"),
    ("cldice", "clDice"),
    ("centreline_precision", "CL precision"),
    ("centreline_recall", "CL recall"),
    ("auc", "AUC"),
    ("vein_recall", "Per-vein recall"),
)


@dataclass(frozen=True)
class Sample:
    """One benchmark frame with its ground truth.

    ``image``: float HxW in [0, 1]; ``truth_mask``/``roi``: bool HxW (the ROI is the skin region that
    is scored and is passed to the detector as ``mask``); ``truth_centreline``: bool HxW or None (then
    the skeleton of ``truth_mask``); ``vein_id_mask``: int HxW, 0 = no vein, k = vein k, or None;
    ``veins``: per vein id, ``{"depth_mm": ..., "diameter_mm": ...}`` (depth of the vein's top
    below the skin surface as the renderer defines it); ``meta``: per image, optional keys
    ``fitzpatrick`` (1..6 or "I".."VI"), ``bmi`` (kg m^-2) and ``band_nm``.
    """

    id: str
    image: np.ndarray
    truth_mask: np.ndarray
    roi: np.ndarray
    truth_centreline: np.ndarray | None = None
    vein_id_mask: np.ndarray | None = None
    veins: Mapping[int, Mapping[str, float]] = field(default_factory=dict)
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        image = np.asarray(self.image)
        if image.ndim != 2 or not np.issubdtype(image.dtype, np.floating):
            raise ValueError(f"sample {self.id}: image must be a float (H, W) array, got {image.dtype} {image.shape}")
        if not np.all((image >= 0.0) & (image <= 1.0)):
            raise ValueError(f"sample {self.id}: image values must be in [0, 1]")
        for name in ("truth_mask", "roi", "truth_centreline"):
            mask = getattr(self, name)
            if mask is not None and (np.asarray(mask).dtype != bool or np.shape(mask) != image.shape):
                raise ValueError(f"sample {self.id}: {name} must be a bool array of shape {image.shape}")
        if not np.any(self.roi):
            raise ValueError(f"sample {self.id}: roi must contain at least one pixel")
        if self.vein_id_mask is not None:
            ids = np.asarray(self.vein_id_mask)
            if ids.shape != image.shape or not np.issubdtype(ids.dtype, np.integer) or np.any(ids < 0):
                raise ValueError(f"sample {self.id}: vein_id_mask must be an int array >= 0 of shape {image.shape}")
            missing = sorted(set(np.unique(ids[ids > 0]).tolist()) - set(self.veins))
            if missing:
                raise ValueError(f"sample {self.id}: veins must describe every id of vein_id_mask, missing {missing}")


@dataclass(frozen=True)
class Strata:
    """Bin edges of the continuous stratification covariates (last edge may be inf)."""

    #: Vein top depth below the skin surface (mm): per vein for recall, per image (pixel-weighted
    #: mean over the frame's veins) for F1.
    vein_depth_edges_mm: tuple[float, ...] = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, math.inf)
    vein_diameter_edges_mm: tuple[float, ...] = (0.0, 1.0, 2.0, 3.0, 4.0, math.inf)
    #: WHO adult BMI classes (kg m^-2): underweight, normal, overweight, obese.
    bmi_edges: tuple[float, ...] = (0.0, 18.5, 25.0, 30.0, math.inf)


@dataclass(frozen=True)
class Regression:
    """A method whose metric got worse than the committed leaderboard beyond the tolerance
    (``metric == "status"`` when the method failed or is missing in the new run)."""

    method: str
    metric: str
    committed: float | None
    new: float | None
    tolerance: float | None
    detail: str

    def __str__(self) -> str:
        return f"{self.method}: {self.metric} {self.detail}"


def as_sample(frame: Any) -> Sample:
    """``frame`` as a :class:`Sample`: a Sample as it is, else any object with the Sample's fields
    (e.g. ``render.dataset.leaderboard.Frame``), checked by the Sample's validation."""
    if isinstance(frame, Sample):
        return frame
    missing = [f.name for f in fields(Sample) if not hasattr(frame, f.name)]
    if missing:
        raise TypeError(f"samples: {type(frame).__name__} lacks the Sample fields {missing}")
    return Sample(**{f.name: getattr(frame, f.name) for f in fields(Sample)})


class _MethodFailed(Exception):
    """A detector failed on the benchmark (the message says on which sample and how)."""


def run_leaderboard(
    methods: Mapping[str, Detector],
    samples: Sequence[Any],
    dataset_hash: str,
    timeout_s_per_frame: float,
    *,
    seed: int,
    out_dir: Path | None = None,
    strata: Strata = Strata(),
    tolerance_px: float = 2.0,
    n_resamples: int = 2000,
    confidence: float = 0.95,
    dataset: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Score every detector of ``methods`` (name -> callable) on ``samples`` and rank them.

    ``dataset_hash`` pins the data (:func:`check_against` compares it); ``dataset`` is recorded
    beside it (e.g. the set's name, split and the hash of its rendered bytes).

    ``samples`` are :class:`Sample` or objects with its fields (:func:`as_sample`). Each frame must finish within ``timeout_s_per_frame`` seconds (wall clock, measured in the
    method's worker), or the method is recorded as failed. Bootstrap intervals use ``seed``. When
    ``out_dir`` is given the result is also written there (:func:`write_leaderboard`). Returns the
    leaderboard as a JSON-ready dict (see ``results/leaderboard.json``).
    """
    if not timeout_s_per_frame > 0:
        raise ValueError(f"timeout_s_per_frame must be > 0 s, got {timeout_s_per_frame}")
    if len(samples) == 0:
        raise ValueError("samples must hold at least one sample")
    samples = [as_sample(sample) for sample in samples]
    ids = [sample.id for sample in samples]
    if len(set(ids)) != len(ids):
        raise ValueError("samples: every sample id must be unique")
    if not methods:
        raise ValueError("methods must name at least one detector")
    summary_args = {"seed": seed, "n_resamples": n_resamples, "confidence": confidence}
    records = {}
    for name, detect in methods.items():
        records[name] = _evaluate(detect, samples, timeout_s_per_frame, strata, tolerance_px, summary_args)
    ranking = rank_methods(records)
    board = {
        "schema_version": SCHEMA_VERSION,
        "dataset_hash": dataset_hash,
        "dataset": dict(dataset or {}),
        "code_version": code_version(),
        "n_images": len(samples),
        "settings": {
            "timeout_s_per_frame": timeout_s_per_frame,
            "seed": seed,
            "n_resamples": n_resamples,
            "confidence": confidence,
            "centreline_tolerance_px": tolerance_px,
            "roi_passed_to_detector": True,
            "strata": {k: [_json_number(e) for e in v] for k, v in asdict(strata).items()},
        },
        "sample_ids": ids,
        "ranking": ranking,
        "pairs": paired_comparisons(records, ranking, seed=seed, n_resamples=n_resamples, confidence=confidence),
        "methods": records,
    }
    if out_dir is not None:
        write_leaderboard(board, out_dir)
    return board


def rank_methods(records: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Method names ranked by mean F1, ties broken by mean MCC (both descending), then by name;
    failed methods come last, by name."""
    def key(name: str) -> tuple[float, float, str]:
        metrics = records[name]["metrics"]
        return (-_value(metrics, "f1"), -_value(metrics, "mcc"), name)

    ok = [name for name, rec in records.items() if rec["status"] == "ok"]
    failed = sorted(name for name, rec in records.items() if rec["status"] != "ok")
    return sorted(ok, key=key) + failed


def paired_comparisons(
    records: Mapping[str, Mapping[str, Any]],
    ranking: Sequence[str],
    *,
    seed: int,
    n_resamples: int = 2000,
    confidence: float = 0.95,
    metric: str = "f1",
) -> list[dict[str, Any]]:
    """Paired bootstrap comparisons of rank k with rank k+1 (every adjacent pair of the successful
    methods) and of the pairs of :data:`EXTRA_PAIRS` that exist.

    One set of resampled image indices (seed ``seed``) serves every pair and both methods of a pair.
    Each entry: ``rank_a``, ``rank_b`` (1-based), ``a``, ``b`` (names), ``metric``, ``difference``
    (mean over images of a − b, with ``low``/``high`` bounds and ``n`` images where both are
    defined), ``differ`` (the interval excludes 0) and ``a_interval_above`` (a's own interval lies
    wholly above b's: a's low bound > b's high bound).
    """
    ok = [name for name in ranking if records[name]["status"] == "ok"]
    if len(ok) < 2:
        return []
    n = len(records[ok[0]]["per_image"][metric])
    indices = bootstrap_indices(n, seed=seed, n_resamples=n_resamples)
    wanted = [(k, k + 1) for k in range(1, len(ok))]
    wanted += [pair for pair in EXTRA_PAIRS if pair[1] <= len(ok) and pair not in wanted]
    out = []
    for rank_a, rank_b in wanted:
        a, b = ok[rank_a - 1], ok[rank_b - 1]
        scores = [[math.nan if v is None else v for v in records[name]["per_image"][metric]] for name in (a, b)]
        diff = paired_difference(*scores, indices, confidence=confidence)
        own_a = Interval.from_dict(records[a]["metrics"][metric])
        own_b = Interval.from_dict(records[b]["metrics"][metric])
        out.append({
            "rank_a": rank_a, "rank_b": rank_b, "a": a, "b": b, "metric": metric,
            "difference": diff.to_dict(),
            "differ": interval_excludes_zero(diff),
            "a_interval_above": bool(own_a.low > own_b.high),
        })
    return out


def check_against(committed: Mapping[str, Any], new: Mapping[str, Any]) -> list[Regression]:
    """Regressions of ``new`` against the ``committed`` leaderboard (both as from :func:`run_leaderboard`).

    For every method that succeeded in ``committed``: failing or missing in ``new`` is a regression
    (metric ``"status"``); for each committed metric with tolerance t = max(0.01, committed CI
    half-width), a higher-is-better metric regresses when new < committed − t, and a lower-is-better
    one (``error_rate``) when new > committed + t; a metric that became undefined regresses.
    Improvements, new methods, ms/frame and strata are not checked. Leaderboards of different
    datasets cannot be compared (``ValueError``).
    """
    if committed.get("dataset_hash") != new.get("dataset_hash"):
        raise ValueError(
            f"dataset_hash must match the committed leaderboard's {committed.get('dataset_hash')!r}, "
            f"got {new.get('dataset_hash')!r}"
        )
    found = []
    for name, old in committed["methods"].items():
        if old["status"] != "ok":
            continue
        rec = new["methods"].get(name)
        if rec is None or rec["status"] != "ok":
            detail = "missing from the new run" if rec is None else f"failed: {rec['error']}"
            found.append(Regression(name, "status", None, None, None, detail))
            continue
        for metric, old_interval in old["metrics"].items():
            found.extend(_metric_regression(name, metric, old_interval, rec["metrics"].get(metric)))
    return found


def write_leaderboard(board: Mapping[str, Any], out_dir: Path, *, plots: bool = True) -> tuple[Path, Path]:
    """Write ``leaderboard.json`` and ``leaderboard.md`` into ``out_dir`` atomically, with the stratified
    plots (:mod:`benchmark.leaderboard_plots`) beside them and linked from the Markdown when ``plots``;
    return the JSON and Markdown paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out_dir / JSON_NAME, out_dir / MARKDOWN_NAME
    _write_atomic(json_path, json.dumps(board, indent=2, allow_nan=False) + "\n")
    names: list[str] = []
    if plots:
        from benchmark.leaderboard_plots import write_plots

        names = list(write_plots(board, out_dir))
    _write_atomic(md_path, render_markdown(board, plots=names))
    return json_path, md_path


def load_leaderboard(path: Path) -> dict[str, Any]:
    """Read a leaderboard JSON written by :func:`write_leaderboard` (this or an older readable schema:
    a version-1 file has no ``pairs``, ``sample_ids`` or per-image scores)."""
    board = json.loads(Path(path).read_text(encoding="utf-8"))
    if board.get("schema_version") not in READABLE_SCHEMA_VERSIONS:
        raise ValueError(f"{path}: schema_version must be one of {list(READABLE_SCHEMA_VERSIONS)}, "
                         f"got {board.get('schema_version')!r}")
    return board


def select_methods(spec: str, available: Sequence[str]) -> list[str]:
    """Parse ``--methods``: ``"all"`` (every name of ``available``) or a comma-separated subset."""
    if spec.strip() == "all":
        return list(available)
    names = [name.strip() for name in spec.split(",") if name.strip()]
    unknown = [name for name in names if name not in available]
    if not names or unknown:
        raise ValueError(f"--methods must be 'all' or a comma-separated list of {sorted(available)}, got {spec!r}")
    return names


def render_markdown(board: Mapping[str, Any], plots: Sequence[str] = ()) -> str:
    """The leaderboard as Markdown: the ranked table (mean [95 % CI]), the paired comparisons of
    adjacent ranks, failures, each method's parameters, links to the ``plots`` (file names beside the
    Markdown) and F1 or per-vein recall per stratum."""
    methods = board["methods"]
    level = round(100 * board["settings"]["confidence"])
    lines = [
        "# veinbench leaderboard",
        "",
        f"Dataset `{board['dataset_hash']}`, {board['n_images']} images; code `{board['code_version']}`.",
        f"Means over images inside the skin ROI with {level} % bootstrap intervals "
        f"(seed {board['settings']['seed']}); ranked by F1, then MCC. "
        f"Centreline scores within {board['settings']['centreline_tolerance_px']:g} px.",
        "",
        "| Rank | Method | " + " | ".join(title for _, title in _COLUMNS) + " | ms/frame |",
        "|" + "---|" * (len(_COLUMNS) + 3),
    ]
    for rank, name in enumerate(board["ranking"], start=1):
        rec = methods[name]
        if rec["status"] != "ok":
            continue
        cells = [_format_interval(rec["metrics"].get(metric)) for metric, _ in _COLUMNS]
        lines.append(f"| {rank} | {name} | " + " | ".join(cells) + f" | {rec['ms_per_frame']['mean']:.1f} |")
    lines += _pairs_markdown(board, level)
    failed = [name for name in board["ranking"] if methods[name]["status"] != "ok"]
    if failed:
        lines += ["", "## Failed", ""]
        lines += [f"- **{name}**: {methods[name]['error']}" for name in failed]
    lines += ["", "## Parameters", "", "The parameters each method ran with, as recorded in the JSON.", ""]
    lines += [f"- **{name}**: `{json.dumps(methods[name].get('params') or {}, sort_keys=True)}`" for name in board["ranking"]]
    if plots:
        from benchmark.leaderboard_plots import plot_links

        lines += ["", "## Plots", "", f"Top methods by stratum, with {level} % intervals.", ""]
        lines += [link for link in plot_links(plots) for link in (link, "")][:-1]
    strata_names = sorted({s for name in board["ranking"] for s in methods[name].get("strata", {})})
    for stratum in strata_names:
        labels = sorted({lab for name in board["ranking"] for lab in methods[name].get("strata", {}).get(stratum, {})},
                        key=label_sort_key)
        metric = "vein_recall" if stratum.startswith("vein_") else "f1"
        lines += ["", f"## {metric} by {stratum}", "", "| Method | " + " | ".join(labels) + " |",
                  "|" + "---|" * (len(labels) + 1)]
        for name in board["ranking"]:
            groups = methods[name].get("strata", {}).get(stratum)
            if groups:
                cells = [_format_interval(groups.get(lab, {}).get(metric)) for lab in labels]
                lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _pairs_markdown(board: Mapping[str, Any], level: int) -> list[str]:
    """The "Does rank k beat rank k+1?" table of ``board["pairs"]`` (nothing for a board without pairs)."""
    pairs = board.get("pairs") or []
    if not pairs:
        return []
    lines = ["", "## Does rank k beat rank k+1?", "",
             f"Mean per-image difference of F1 (a − b) with a {level} % paired bootstrap interval (the same "
             "resampled images for both methods); *differ* when the interval excludes 0. "
             "*Intervals apart*: a's own F1 interval lies wholly above b's.", "",
             "| Ranks | a | b | ΔF1 [CI] | Differ? | Intervals apart? |", "|---|---|---|---|---|---|"]
    for pair in pairs:
        yes_no = {True: "yes", False: "no"}
        lines.append(f"| {pair['rank_a']} vs {pair['rank_b']} | {pair['a']} | {pair['b']} | "
                     f"{_format_interval(pair['difference'])} | {yes_no[pair['differ']]} | "
                     f"{yes_no[pair['a_interval_above']]} |")
    return lines


def _evaluate(
    detect: Detector,
    samples: Sequence[Sample],
    timeout_s: float,
    strata: Strata,
    tolerance_px: float,
    summary_args: Mapping[str, Any],
) -> dict[str, Any]:
    """Run one detector over every sample and summarise its scores (or record its failure)."""
    image_records: list[dict[str, float]] = []
    vein_records: list[tuple[Mapping[str, float], float]] = []
    times_ms: list[float] = []
    params: dict[str, Any] = {}
    try:
        with contextlib.closing(_run_in_worker(detect, samples, timeout_s)) as frames:
            for sample, elapsed_s, output in frames:
                times_ms.append(1000.0 * elapsed_s)
                params = output["params"]
                try:
                    image_records.append(_score(sample, output, tolerance_px))
                    if sample.vein_id_mask is not None:
                        recalls = per_vein_recall(output["mask"], sample.vein_id_mask, sample.roi)
                        vein_records += [(sample.veins[k], r) for k, r in recalls.items()]
                except (ValueError, TypeError) as err:
                    raise _MethodFailed(f"unusable output on sample {sample.id}: {err}") from err
    except _MethodFailed as err:
        return {"status": "failed", "error": str(err), "params": params, "metrics": {},
                "ms_per_frame": _timing(times_ms)}
    metrics = summarise(image_records, **summary_args)
    if vein_records:
        metrics["vein_recall"] = summarise([{"vein_recall": r} for _, r in vein_records], **summary_args)["vein_recall"]
    return {
        "status": "ok",
        "error": None,
        "params": params,
        "metrics": {key: interval.to_dict() for key, interval in metrics.items()},
        "ms_per_frame": _timing(times_ms),
        "per_image": {key: [_json_float(round(r.get(key, math.nan), PER_IMAGE_DECIMALS)) for r in image_records]
                      for key in PER_IMAGE_METRICS},
        "strata": _strata(samples, image_records, vein_records, strata, summary_args),
    }


def _run_in_worker(detect: Detector, samples: Sequence[Sample], timeout_s: float):
    """Yield ``(sample, elapsed_s, output)`` per sample from a forked worker that runs ``detect`` frame by
    frame; raise :class:`_MethodFailed` on an exception, a crash or a frame over ``timeout_s``.

    Fork (not spawn) so that any callable, including closures, can be run without pickling it.
    """
    context = multiprocessing.get_context("fork")
    receiver, sender = context.Pipe(duplex=False)
    worker = context.Process(target=_worker_main, args=(detect, samples, sender), daemon=True)
    worker.start()
    sender.close()
    try:
        for sample in samples:
            if not receiver.poll(timeout_s):
                raise _MethodFailed(f"exceeded the per-frame budget of {timeout_s:g} s on sample {sample.id}")
            try:
                message = receiver.recv()
            except EOFError:
                worker.join(timeout=5)
                raise _MethodFailed(f"worker died (exit code {worker.exitcode}) on sample {sample.id}") from None
            if message[0] == "error":
                raise _MethodFailed(f"raised on sample {sample.id}: {message[1]}")
            yield sample, message[1], message[2]
    finally:
        receiver.close()
        if worker.is_alive():
            worker.kill()
        worker.join()


def _worker_main(detect: Detector, samples: Sequence[Sample], sender) -> None:
    """Worker process: run ``detect`` on each sample; send ``("ok", elapsed_s, output)`` or ``("error", text)``."""
    for sample in samples:
        try:
            start = time.perf_counter()
            result = detect(sample.image, mask=sample.roi)
            elapsed_s = time.perf_counter() - start
            output = _plain_output(result)
        except Exception as err:  # any detector bug is reported, never raised in the parent
            sender.send(("error", f"{type(err).__name__}: {err}"))
            return
        sender.send(("ok", elapsed_s, output))


def _plain_output(result: Any) -> dict[str, Any]:
    """A detector's VeinMap as picklable plain data (NumPy arrays and a JSON-ready params dict)."""
    if not hasattr(result, "mask"):
        raise TypeError(f"detector must return a VeinMap with .mask, got {type(result).__name__}")
    optional = {key: getattr(result, key, None) for key in ("score", "centreline")}
    params = getattr(result, "params", None) or {}
    return {
        "mask": np.asarray(result.mask),
        **{key: None if value is None else np.asarray(value) for key, value in optional.items()},
        "params": json.loads(json.dumps(dict(params), default=_json_default)),
    }


def _score(sample: Sample, output: Mapping[str, Any], tolerance_px: float) -> dict[str, float]:
    return image_metrics(
        output["mask"],
        sample.truth_mask,
        sample.roi,
        score=output["score"],
        pred_centreline=output["centreline"],
        truth_centreline=sample.truth_centreline,
        tolerance_px=tolerance_px,
    )


def _strata(
    samples: Sequence[Sample],
    image_records: Sequence[Mapping[str, float]],
    vein_records: Sequence[tuple[Mapping[str, float], float]],
    strata: Strata,
    summary_args: Mapping[str, Any],
) -> dict[str, dict[str, dict[str, Any]]]:
    """Scores summarised per stratum: per image by Fitzpatrick type, BMI class, band and vein depth
    (``image_vein_depth_mm``: the mean top depth of the frame's veins weighted by their pixels in the
    ROI); per vein (recall) by depth and diameter. Samples or veins without the covariate are left out."""
    groups: dict[str, dict[str, list[Mapping[str, float]]]] = defaultdict(lambda: defaultdict(list))
    for sample, record in zip(samples, image_records):
        meta = sample.meta
        if "fitzpatrick" in meta:
            groups["fitzpatrick"][str(meta["fitzpatrick"])].append(record)
        if "bmi" in meta:
            groups["bmi"][bin_label(float(meta["bmi"]), strata.bmi_edges, "bmi")].append(record)
        if "band_nm" in meta:
            groups["band_nm"][str(meta["band_nm"])].append(record)
        for key in ("site", "camera_kind"):
            if key in meta:
                groups[key][str(meta[key])].append(record)
        depth = _image_vein_depth_mm(sample)
        if depth is not None:
            groups["image_vein_depth_mm"][bin_label(depth, strata.vein_depth_edges_mm, "depth_mm")].append(record)
    for vein, recall in vein_records:
        for key, edges in (("depth_mm", strata.vein_depth_edges_mm), ("diameter_mm", strata.vein_diameter_edges_mm)):
            if key in vein:
                groups[f"vein_{key}"][bin_label(float(vein[key]), edges, key)].append({"vein_recall": recall})
    return {
        stratum: {
            label: {k: iv.to_dict() for k, iv in summarise(records, **summary_args).items()}
            for label, records in sorted(by_label.items(), key=lambda item: label_sort_key(item[0]))
        }
        for stratum, by_label in sorted(groups.items())
    }


def _image_vein_depth_mm(sample: Sample) -> float | None:
    """Mean top depth of the sample's veins weighted by their pixel counts inside the ROI (None when
    the sample has no vein ids, no vein pixel in the ROI or a vein without a depth)."""
    if sample.vein_id_mask is None:
        return None
    ids, counts = np.unique(np.asarray(sample.vein_id_mask)[sample.roi], return_counts=True)
    keep = ids > 0
    ids, counts = ids[keep], counts[keep]
    if ids.size == 0 or any("depth_mm" not in sample.veins[int(k)] for k in ids):
        return None
    depths = np.array([float(sample.veins[int(k)]["depth_mm"]) for k in ids])
    return float(np.average(depths, weights=counts))


def _metric_regression(name: str, metric: str, old: Mapping[str, Any], new: Mapping[str, Any] | None) -> list[Regression]:
    old_iv = Interval.from_dict(old)
    if math.isnan(old_iv.value):
        return []
    new_value = math.nan if new is None else Interval.from_dict(new).value
    half_width = old_iv.half_width
    tolerance = max(MIN_REGRESSION_TOLERANCE, 0.0 if math.isnan(half_width) else half_width)
    if math.isnan(new_value):
        return [Regression(name, metric, old_iv.value, None, tolerance, f"is now undefined (was {old_iv.value:.4f})")]
    worse_by = new_value - old_iv.value if metric in LOWER_IS_BETTER else old_iv.value - new_value
    if worse_by <= tolerance:
        return []
    return [Regression(name, metric, old_iv.value, new_value, tolerance,
                       f"regressed from {old_iv.value:.4f} to {new_value:.4f} (tolerance {tolerance:.4f})")]


def _timing(times_ms: Sequence[float]) -> dict[str, float | None]:
    if not times_ms:
        return {"mean": None, "median": None, "max": None}
    return {"mean": float(np.mean(times_ms)), "median": float(np.median(times_ms)), "max": float(np.max(times_ms))}


def _value(metrics: Mapping[str, Any], key: str) -> float:
    value = metrics.get(key, {}).get("value")
    return -math.inf if value is None else float(value)


def _format_interval(data: Mapping[str, Any] | None) -> str:
    if not data or data.get("value") is None:
        return "–"
    if data.get("low") is None:
        return f"{data['value']:.3f}"
    return f"{data['value']:.3f} [{data['low']:.3f}, {data['high']:.3f}]"


def _json_float(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def _json_number(value: float) -> float | str:
    return "inf" if math.isinf(value) else value


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return repr(value)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)

"""Milliseconds per 636 x 508 frame for every vein-extraction method, single-threaded and on all cores.

Run ``python -m benchmark.perf.detectors`` from the repository root; prints a table and writes
``results/perf_detectors.json`` and ``results/perf_detectors.md``. The frame is the test phantom's
easy scene (``tests/detectors/phantom.py``, seed 7, the SWIR camera's 636 x 508) unless ``--image`` gives
one. Each method runs with its default parameters through ``detectors.get(name)(image)``: median of
repeated runs after a warm-up. "1 thread" limits OpenCV (``cv2.setNumThreads(1)``) and the BLAS/OpenMP
pools (threadpoolctl); "all cores" lifts both. ``learned_pixel`` uses ``--weights`` or the cache's
default weights, and when neither exists trains a small model on the phantom into a temporary folder.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path
from types import ModuleType
from typing import Callable

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

import detectors
from detectors.learned import model as learned_model
from detectors.learned import train as learned_train
from render.io import write_text

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results"
PHANTOM = ROOT / "tests" / "detectors" / "phantom.py"

#: Targets on the 2-core development machine (issue #5), ms per 636 x 508 frame.
TARGET_MS = {"max_curvature": 100.0, "fernandez2017_kmeans": 50.0, "chen2013": 1000.0 / 15}

#: Published timings (ms per frame) and where they come from.
PAPER_MS = {
    "max_curvature": (
        1200.0,
        "paper 1: 1.2 s on an i5-4210M incl. preprocessing; on this machine bob.bio.vein's Python reference takes "
        "~4.8 s (issue #5) and the loop transcription in tests/detectors/miura2007_reference.py ~5 s",
    ),
    "fernandez2017_max_curvature": (1200.0, "paper 1: 1.2 s on an i5-4210M (2.6 GHz)"),
    "fernandez2017_kmeans": (588.0, "paper 1: 588 ms on an i5-4210M (2.6 GHz)"),
    "chen2013": (None, "paper 2: > 15 Hz required, run on a laptop GPU; no time given for the segmentation"),
}


def _load_phantom() -> ModuleType:
    spec = importlib.util.spec_from_file_location("veinbench_perf_phantom", PHANTOM)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _median_ms(work: Callable[[], object], repeats: int, budget_s: float) -> tuple[float, int]:
    start = time.perf_counter()
    work()  # warm-up: caches, lazy imports, allocations
    first = time.perf_counter() - start
    runs = max(3, min(repeats, int(budget_s / max(first, 1e-6))))
    samples = []
    for _ in range(runs):
        start = time.perf_counter()
        work()
        samples.append(time.perf_counter() - start)
    return 1e3 * statistics.median(samples), runs


def _learned_weights(requested: Path | None, scratch: Path) -> Path:
    if requested is not None:
        return requested
    default = learned_model.default_weights_path()
    if default.is_file():
        return default
    path = scratch / "learned_pixel.npz"
    phantom = _load_phantom()
    learned_train.train(phantom.training_pairs(n_images=2), samples_per_class=5000, max_iter=50, source="phantom").save(path)
    print(f"(learned_pixel: no weights in the cache; timed a small model trained into {path})")
    return path


def measure(image: np.ndarray, repeats: int, budget_s: float, weights: Path | None) -> dict[str, dict]:
    """Per method: median ms on 1 thread and on all cores, runs, and the parameters used."""
    rows = {}
    with tempfile.TemporaryDirectory() as scratch:
        for name in detectors.available():
            params = {"weights": str(_learned_weights(weights, Path(scratch)))} if name == "learned_pixel" else {}
            detector = detectors.get(name, **params)
            cv2.setNumThreads(1)
            with threadpool_limits(limits=1):
                single, runs = _median_ms(lambda: detector(image), repeats, budget_s)
            cv2.setNumThreads(os.cpu_count() or 1)
            multi, _ = _median_ms(lambda: detector(image), repeats, budget_s)
            recorded = detector.params_dict()  # learned weights named without a machine path
            rows[name] = {
                "single_thread_ms": round(single, 2),
                "all_cores_ms": round(multi, 2),
                "runs": runs,
                "target_ms": TARGET_MS.get(name),
                "paper_ms": PAPER_MS.get(name, (None, ""))[0],
                "params": recorded,
            }
            print(f"{name:30s} {single:9.1f} ms  {multi:9.1f} ms", flush=True)
    return rows


def markdown(report: dict) -> str:
    machine = report["machine"]
    lines = [
        "# Vein-extraction timings (`python -m benchmark.perf.detectors`)",
        "",
        f"{report['created_utc']}, {machine['platform']}, {machine['cores']} cores, OpenCV {machine['opencv']}, "
        f"NumPy {machine['numpy']}; frame {report['frame']}; median of up to {report['repeats']} runs after a "
        "warm-up, default parameters. The machine is shared with other work, so timings are indicative.",
        "",
        "| method | 1 thread (ms) | all cores (ms) | target (ms) | meets target | paper (ms) | paper / ours |",
        "|---|---:|---:|---:|:---:|---:|---:|",
    ]
    for name, row in report["rows"].items():
        target, paper, ours = row["target_ms"], row["paper_ms"], row["single_thread_ms"]
        lines.append(
            f"| {name} | {ours:.1f} | {row['all_cores_ms']:.1f} | "
            f"{'' if target is None else f'{target:.0f}'} | "
            f"{'' if target is None else ('yes' if ours <= target else 'no')} | "
            f"{'' if paper is None else f'{paper:.0f}'} | {'' if paper is None else f'{paper / ours:.0f}x'} |"
        )
    lines += ["", "Sources of the reference figures:", ""]
    lines += [f"- {name}: {note}" for name, (_, note) in PAPER_MS.items()]
    lines += ["- target: issue #5 (2-core machine); chen2013's is 15 Hz, paper 2's real-time requirement", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmark.perf.detectors", description=__doc__.split("\n\n")[0])
    parser.add_argument("--image", type=Path, help="time on this frame instead of the phantom (PNG/EXR/.npy)")
    parser.add_argument("--repeats", type=int, default=21, help="most timed runs per method and thread setting")
    parser.add_argument("--budget-s", type=float, default=3.0, help="time budget per method and setting (fewer runs for slow methods)")
    parser.add_argument("--weights", type=Path, help="learned_pixel weights (default: the cache's, else a quick training)")
    parser.add_argument("--out", type=Path, default=RESULTS / "perf_detectors", help="output stem (.json and .md are written)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.budget_s <= 0:
        parser.error("--repeats must be >= 1 and --budget-s > 0")
    if args.image:
        from detectors.image_io import read_image

        image, frame = read_image(args.image), args.image.name
    else:
        image, frame = _load_phantom().render_phantom(seed=7).image, "phantom easy scene (seed 7), 636 x 508"
    report = {
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or "unknown",
            "cores": os.cpu_count(),
            "opencv": cv2.__version__,
            "numpy": np.__version__,
        },
        "frame": frame,
        "shape": list(image.shape),
        "repeats": args.repeats,
        "rows": measure(image, args.repeats, args.budget_s, args.weights),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_text(args.out.with_suffix(".json"), json.dumps(report, indent=2) + "\n")
    write_text(args.out.with_suffix(".md"), markdown(report))
    print(markdown(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())

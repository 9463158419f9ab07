"""Per-frame timings of the geometry stage (issue #5, item 5), single-threaded and on all cores.

Run ``python -m benchmark.perf.geometry``; prints a table and writes ``results/perf_geometry.json`` and
``results/perf_geometry.md``. Inputs are the exactly known synthetic scenes of
``detectors.geometry.synthetic`` (SR4000 176×144 TOF frame, 636×508 SWIR frame, 320×240 stereo pair and
needle frame). OpenCV's thread count is set per column; the NumPy parts run on one core either way.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from detectors.geometry import (
    CameraCalibration,
    NeedleTracker,
    Rigid2D,
    StereoRig,
    Undistorter,
    detect_needle,
    disparity_px,
    points_from_disparity,
    ransac_rigid_2d,
    rectify,
    sgbm_matcher,
    SwirToTofMapping,
    sr4000_calibration,
)
from detectors.geometry.synthetic import CylinderScene, camera_rays, look_at, render_needle
from render.io import write_text

RESULTS = Path(__file__).resolve().parents[2] / "results"
#: Targets from the issue, for the 2-core development machine (ms, or Hz for SGBM).
TARGETS = {
    "registration": "≤ 5 ms per frame (paper 1: 140 ms for its registration procedure; its RANSAC runs once, offline)",
    "sgbm": "≥ 20 Hz (paper 2: 20 Hz with belief propagation on a GPU, 50 disparities)",
}


def _median_ms(work: Callable[[], object], repeats: int) -> float:
    work()  # warm-up (caches, lazy allocations)
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        samples.append(time.perf_counter() - start)
    return 1e3 * statistics.median(samples)


def _workloads(repeats: int) -> dict[str, tuple[str, Callable[[], object], int]]:
    """name → (description, callable, repeats)."""
    tof = sr4000_calibration()
    scene = CylinderScene()
    tof_pose = look_at((0.0, 0.0, 300.0), (0.0, 0.0, -35.0))
    origin, rays = camera_rays(tof, *tof_pose)
    t, _ = scene.hit_distance(origin, rays)
    tof_xyz = ((origin + t[..., None] * rays) @ tof_pose[0].T + tof_pose[1]).astype(np.float32)
    amplitude = np.random.default_rng(0).random((144, 176)).astype(np.float32)
    undistorter = Undistorter(tof)

    rng = np.random.default_rng(1)
    truth = Rigid2D(0.07, (317.5 - 3.8 * 88.0, 253.5 - 3.8 * 69.0), 3.8)
    src = rng.uniform((0, 0), (176, 144), (100, 2))
    dst = truth.apply(src) + rng.normal(0, 0.1, (100, 2))
    dst[:30] = rng.uniform((0, 0), (636, 508), (30, 2))
    swir = CameraCalibration([[1000.0, 0, 317.5], [0, 1000.0, 253.5], [0, 0, 1]], (-0.1, 0, 0, 0, 0), (636, 508))
    # A vein map covering 10 % of the SWIR frame (a k-means vein cluster as in paper 1's Fig. 5b).
    vein_mask = rng.random((508, 636)) < 0.1
    mapping = SwirToTofMapping(swir, tof, truth)

    left = CameraCalibration([[400.0, 0, 161.2], [0, 400.0, 118.7], [0, 0, 1]], (-0.08, 0.02, 0, 0, 0), (320, 240))
    right = CameraCalibration([[404.0, 0, 158.4], [0, 404.0, 121.9], [0, 0, 1]], (-0.06, 0.01, 0, 0, 0), (320, 240))
    pose_left = look_at((-25.0, 0.0, 160.0), (-22.0, 0.0, -10.0))
    pose_right = look_at((25.0, 0.0, 160.0), (22.0, 0.5, -10.0), up=(0.02, 1.0, 0.0))
    raw = [np.round(scene.render(c, *p)[0] * 255).astype(np.uint8) for c, p in ((left, pose_left), (right, pose_right))]
    relative = pose_right[0] @ pose_left[0].T
    rectification = rectify(StereoRig(left, right, relative, pose_right[1] - relative @ pose_left[1]))
    rect_left, rect_right = rectification.rectify_left(raw[0]), rectification.rectify_right(raw[1])
    matcher = sgbm_matcher(num_disparities=64, min_disparity=80, block_size=5)

    def stereo_frame() -> None:
        disparity = disparity_px(rectification.rectify_left(raw[0]), rectification.rectify_right(raw[1]), matcher)
        points_from_disparity(disparity, rectification)

    needle_frames = [render_needle((320, 240), (150.0 + 1.5 * k, 110.0), 0.4, 400.0, seed=7, noise_seed=k) for k in range(2)]
    tracker_state = {"tracker": NeedleTracker(needle_frames[0], detect_needle(needle_frames[0])), "k": 0}

    def track() -> None:
        tracker_state["k"] ^= 1
        tracker_state["tracker"].update(needle_frames[tracker_state["k"]])

    return {
        "undistort_tof": ("TOF undistortion, 176×144 amplitude + xyz (cv2.remap)",
                          lambda: (undistorter(amplitude), undistorter(tof_xyz, "nearest")), 10 * repeats),
        "ransac": ("RANSAC (R, T), 100 pairs, 30 % outliers, 256 hypotheses", lambda: ransac_rigid_2d(src, dst, 1.5, estimate_scale=True), 5 * repeats),
        "mapping_build": ("offline: per-SWIR-pixel TOF lookup for a rig (once per calibration)",
                          lambda: SwirToTofMapping(swir, tof, truth), max(repeats // 5, 3)),
        "registration": ("TOF→SWIR registration per frame: 10 % vein mask (32 k px) → TOF 3D points",
                         lambda: mapping.vein_points(vein_mask, tof_xyz), 5 * repeats),
        "swir_d": ("SWIR-D image: TOF xyz for all 636×508 SWIR pixels", lambda: mapping.swir_d(tof_xyz), repeats),
        "sgbm": ("SGBM 320×240, 64 disparities (rectified pair)", lambda: disparity_px(rect_left, rect_right, matcher), repeats),
        "stereo_frame": ("stereo frame: rectify both + SGBM + reproject to 3D", stereo_frame, repeats),
        "needle_detect": ("needle detection 320×240 (GSHT + Harris tip)", lambda: detect_needle(needle_frames[0]), repeats),
        "needle_track": ("needle tracking update (LK flow + NCC template)", track, 5 * repeats),
    }


def run(repeats: int) -> dict:
    """Median ms per frame of every workload with 1 OpenCV thread and with all cores."""
    cores = os.cpu_count() or 1
    workloads = _workloads(repeats)
    rows = {name: {"description": description} for name, (description, _, _) in workloads.items()}
    previous = cv2.getNumThreads()
    try:
        for label, threads in (("single_thread_ms", 1), ("all_cores_ms", cores)):
            cv2.setNumThreads(threads)
            for name, (_, work, count) in workloads.items():
                rows[name][label] = round(_median_ms(work, count), 3)
    finally:
        cv2.setNumThreads(previous)
    return {
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "machine": {"platform": platform.platform(), "processor": platform.processor() or "unknown", "cores": cores,
                    "opencv": cv2.__version__, "numpy": np.__version__},
        "repeats": repeats,
        "targets": TARGETS,
        "rows": rows,
    }


def to_markdown(report: dict) -> str:
    machine = report["machine"]
    lines = [
        "# Geometry stage timings (`python -m benchmark.perf.geometry`)",
        "",
        f"{report['created_utc']}, {machine['platform']}, {machine['cores']} cores, OpenCV {machine['opencv']}; "
        f"median of {report['repeats']}–{10 * report['repeats']} runs after a warm-up. The machine is shared, so "
        "timings are indicative.",
        "",
        "| step | 1 thread (ms) | 1 thread (Hz) | all cores (ms) | all cores (Hz) |",
        "|---|---:|---:|---:|---:|",
    ]

    def hz(ms: float) -> str:
        return f"{1e3 / ms:.0f}" if ms > 0 else "∞"

    for row in report["rows"].values():
        single, multi = row["single_thread_ms"], row["all_cores_ms"]
        lines.append(f"| {row['description']} | {single:.2f} | {hz(single)} | {multi:.2f} | {hz(multi)} |")
    lines += ["", "Targets: " + "; ".join(f"{k}: {v}" for k, v in report["targets"].items()), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30, help="timed runs of the slower steps (default 30)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS, help="where the JSON and Markdown go")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    report = run(args.repeats)
    markdown = to_markdown(report)
    print(markdown)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    write_text(args.out_dir / "perf_geometry.json", json.dumps(report, indent=2, ensure_ascii=False) + "\n")
    write_text(args.out_dir / "perf_geometry.md", markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

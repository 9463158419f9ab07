"""Dataset generation throughput (issue #4, done-when): 1 vs 2 local workers, the bench-small set,
and an estimate for one full-resolution SWIR + TOF + stereo sample.

Run ``python -m benchmark.perf.dataset``; prints a table and writes ``results/perf_dataset.json`` and
``results/perf_dataset.md``. Every worker renders with one Dr.Jit thread (bit-reproducible samples,
see ``render/dataset/task.py``), so K workers use K cores.

1. Scaling: the same 8-sample dataset (bench-small, 160 x 128 px, 8 spp, no variation) generated with
   ``--workers 1`` and ``--workers 2``; the two datasets must have the same hash.
2. bench-small: the recipe command ``veinbench dataset generate --preset bench-small --out DIR --seed 0
   --workers 2`` (12 samples, 32 spp, Fitzpatrick I-VI, BMI 22-35, four bands).
3. Full resolution: no preset has all three sensors, so the fernandez2017-forearm scene (636 x 508 SWIR,
   176 x 144 TOF) gets chen2013-forearm-acf's 752 x 480 stereo pair; the target is 64 spp and 3 bands.
   That takes over an hour on this machine, so it is measured at full resolution with one band (the
   LED peak): once at 2 spp (this compiles the kernels, whose code depends on the image size), then at
   8 spp with the kernels cached. At 8 spp the SWIR and stereo cameras render 2 passes of 4 spp, the
   same pass size as 64 spp (16 passes), so 64 spp costs 8 times the 8 spp render; 3 bands cost 3 times
   one (920-960 nm: the same optics within a few per cent), compilation included. The geometric truth
   is timed on its own and counted once.

1 and 2 workers are timed `SCALING_REPEATS` times, alternating; the speed-up uses the fastest run of
each (the least disturbed by other users of the machine). Before each pair, 1 and then 2 busy-loop
processes run for `BURN_S` seconds: the CPU they obtain is what this session can get from the shared
machine at that moment, and its ratio bounds the speed-up any 2-process program could show.

`--parts` reruns some parts and keeps the others of an existing JSON report.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import platform
import resource
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import render.dataset as rd
from render.dataset.recipes import recipe
from scenes import Scene, load_scene
from render.io import write_text

RESULTS = Path(__file__).resolve().parents[2] / "results"
SCALING = {"preset": "bench-small", "samples": 8, "seed": 3, "vary": "",
           "overrides": {"render.spp": 8}}
SCALING_REPEATS = 3
BURN_S = 4.0
TARGET_SPEEDUP = 1.7
TARGET_BENCH_S = 600.0
FULL_WARMUP_SPP = 2
FULL_SPP = 8
PARTS = ("scaling", "bench_small", "full_resolution")


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _burn(seconds: float) -> float:
    """Spin for `seconds` of wall time; the CPU seconds this process obtained."""
    start_wall, start_cpu = time.perf_counter(), time.process_time()
    while time.perf_counter() - start_wall < seconds:
        pass
    return time.process_time() - start_cpu


def available_cores(processes: int) -> float:
    """Cores obtained by `processes` busy loops running together for `BURN_S` s."""
    with multiprocessing.get_context("spawn").Pool(processes) as pool:
        return round(sum(pool.map(_burn, [BURN_S] * processes)) / BURN_S, 2)


def _timed_generate(out: Path, **kwargs) -> dict:
    load = os.getloadavg()[0]
    cpu = _children_cpu_s()
    start = time.perf_counter()
    summary = rd.generate(out, **kwargs)
    seconds = time.perf_counter() - start
    problems = rd.verify(out)
    render_s = sorted(r.info["render_s"] for r in rd.open(out).records if r.status == "ok")
    return {"seconds": round(seconds, 1), "worker_cpu_s": round(_children_cpu_s() - cpu, 1), "ok": summary.ok,
            "skipped": summary.skipped, "hash": summary.hash, "verify_problems": len(problems),
            "median_sample_render_s": round(render_s[len(render_s) // 2], 1), "load_average_before": round(load, 2),
            "load_average_after": round(os.getloadavg()[0], 2)}


def full_resolution_scene() -> Scene:
    """fernandez2017-forearm (SWIR + TOF, 64 spp, 3 bands) with chen2013-forearm-acf's stereo pair."""
    data = load_scene("fernandez2017-forearm").model_dump(mode="json")
    data["stereo_pairs"] = load_scene("chen2013-forearm-acf").model_dump(mode="json")["stereo_pairs"]
    data["name"] = "swir-tof-stereo"
    return Scene.from_data(data)


def camera_paths(scene: Scene) -> int:
    """Camera paths of one capture: pixels x spp x bands over every camera."""
    pixels = sum(c.width_px * c.height_px for c in scene.all_cameras())
    return pixels * scene.render.spp * len(scene.render.bands_nm)


def full_resolution_estimate() -> dict:
    """Time the one-band full-size scene in this process with one Dr.Jit thread (as a worker does),
    at `FULL_WARMUP_SPP` (compiling) and `FULL_SPP`, and the truth on its own; extrapolate to
    `full_resolution_scene()` (module docstring)."""
    from render.backend import dr
    from render.capture import capture
    from render.dataset.task import DRJIT_THREADS
    from render.truth import camera_truth

    dr.set_thread_count(DRJIT_THREADS)
    full = full_resolution_scene()
    one_band = full.with_overrides(paths={"render.bands_nm": [full.render.bands_nm[len(full.render.bands_nm) // 2]]})
    start = time.perf_counter()
    for camera in full.all_cameras():
        camera_truth(full, camera)
    truth_s = time.perf_counter() - start
    points = []
    for spp in (FULL_WARMUP_SPP, FULL_SPP):
        start = time.perf_counter()
        result = capture(one_band, 1, spp=spp)
        points.append({"spp": spp, "bands": 1, "paths": camera_paths(one_band) // one_band.render.spp * spp,
                       "seconds": round(time.perf_counter() - start, 1),
                       "interactions": int(result.stats["interactions"]), "load_average": round(os.getloadavg()[0], 2)})
    warm, measured = points
    render_s = max(0.0, measured["seconds"] - truth_s)  # 8 spp, one band, kernels cached
    compile_s = max(0.0, warm["seconds"] - truth_s - render_s * FULL_WARMUP_SPP / FULL_SPP)
    bands = len(full.render.bands_nm)
    seconds = bands * compile_s + truth_s + bands * render_s * full.render.spp / FULL_SPP
    return {"measured": points, "truth_s": round(truth_s, 1), "compile_s_per_band": round(compile_s, 1),
            "render_s_per_band_at_measured_spp": round(render_s, 1),
            "interactions_per_path": round(measured["interactions"] / measured["paths"], 1),
            "full_paths": camera_paths(full),
            "full_cameras": {c.name: [c.width_px, c.height_px] for c in full.all_cameras()},
            "full_spp": full.render.spp, "full_bands_nm": full.render.bands_nm,
            "estimated_sample_s": round(seconds), "samples_per_hour_1_worker": round(3600 / seconds, 3),
            "samples_per_hour_2_workers": round(2 * 3600 / seconds, 3)}


def run(parts: tuple[str, ...], previous: dict | None = None) -> dict:
    """Measure `parts` (of `PARTS`); the other parts are copied from `previous`."""
    report = dict(previous or {})
    report.update(created_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                  machine={"platform": platform.platform(), "cores": os.cpu_count()})
    bench = recipe("bench-small")
    with tempfile.TemporaryDirectory(prefix="veinbench-perf-") as scratch:
        root = Path(scratch)
        if "scaling" in parts:
            runs, ceilings = {1: [], 2: []}, []
            for repeat in range(SCALING_REPEATS):
                cores = {k: available_cores(k) for k in (1, 2)}
                ceilings.append({"cores_1_process": cores[1], "cores_2_processes": cores[2],
                                 "speedup_ceiling": round(cores[2] / cores[1], 2)})
                for k in (1, 2):
                    runs[k].append(_timed_generate(root / f"w{k}-{repeat}", **SCALING, workers=k))
            best = {k: min(r["seconds"] for r in runs[k]) for k in runs}
            hashes = {r["hash"] for rs in runs.values() for r in rs}
            report["scaling"] = {"dataset": SCALING, "workers_1": runs[1], "workers_2": runs[2],
                                 "speedup": round(best[1] / best[2], 2), "same_hash": len(hashes) == 1,
                                 "pair_speedups": [round(a["seconds"] / b["seconds"], 2)
                                                   for a, b in zip(runs[1], runs[2])],
                                 "machine_ceilings": ceilings,
                                 "target": TARGET_SPEEDUP}
        if "bench_small" in parts:
            small = _timed_generate(root / "bench-small", preset="bench-small", samples=bench.samples, seed=0,
                                    vary=bench.vary, overrides=bench.overrides, workers=2)
            report["bench_small"] = {
                "command": "veinbench dataset generate --preset bench-small --out DIR --seed 0 --workers 2",
                "recipe": {"samples": bench.samples, "vary": bench.vary, "overrides": bench.overrides},
                **small, "samples_per_hour": round(3600 * small["ok"] / small["seconds"], 1),
                "target_s": TARGET_BENCH_S}
    if "full_resolution" in parts:
        report["full_resolution"] = full_resolution_estimate()
    for part in parts:
        report[part]["measured_utc"] = report["created_utc"]
    return report


def to_markdown(report: dict) -> str:
    sc, bs = report["scaling"], report["bench_small"]
    d = sc["dataset"]
    lines = [
        "# Dataset generation throughput (`python -m benchmark.perf.dataset`)",
        "",
        f"{report['machine']['platform']}, {report['machine']['cores']} cores; one Dr.Jit thread per worker. The "
        "machine is shared with other engineers, so each part gives its time (UTC) and the load average (1 min) "
        "around each run.",
        "",
        f"## 1 vs 2 local workers ({d['preset']}, {d['samples']} samples, {d['overrides']['render.spp']} spp, "
        f"no variation; {sc['measured_utc']})",
        "",
        "| workers | wall (s) | worker CPU (s) | cores obtained (CPU / wall) | median render per sample (s) | "
        "load before/after |",
        "|---:|---:|---:|---:|---:|---|",
    ]
    for k in (1, 2):
        lines += [f"| {k} | {r['seconds']} | {r['worker_cpu_s']} | {r['worker_cpu_s'] / r['seconds']:.2f} | "
                  f"{r['median_sample_render_s']} | {r['load_average_before']}/{r['load_average_after']} |"
                  for r in sc[f"workers_{k}"]]
    lines += [
        "",
        f"Speed-up (fastest of each) **{sc['speedup']}x** (target >= {sc['target']}x); every run gave the same "
        f"dataset hash: {sc['same_hash']}. The CPU time of a dataset does not depend on the worker count; "
        "where 2 workers obtain fewer than 2 cores, the rest went to other users of the machine.",
        "",
        "| pair | speed-up (1-worker wall / 2-worker wall) | busy loops: cores for 1 / for 2 processes | ceiling |",
        "|---:|---:|---|---:|",
        *[f"| {i + 1} | {sp} | {c['cores_1_process']} / {c['cores_2_processes']} | {c['speedup_ceiling']} |"
          for i, (sp, c) in enumerate(zip(sc["pair_speedups"], sc["machine_ceilings"]))],
        "",
        f"## bench-small ({bs['measured_utc']})",
        "",
        f"`{bs['command']}` ({bs['recipe']['samples']} samples, vary `{bs['recipe']['vary']}`, overrides "
        f"`{bs['recipe']['overrides']}`): **{bs['seconds']} s** (target < {bs['target_s']:.0f} s), "
        f"{bs['ok']} ok / {bs['skipped']} skipped, verify problems {bs['verify_problems']}, median render "
        f"{bs['median_sample_render_s']} s per sample, **{bs['samples_per_hour']} samples/hour**, load "
        f"{bs['load_average_before']}/{bs['load_average_after']}. Dataset hash `{bs['hash']}`.",
        "",
    ]
    full = report.get("full_resolution")
    if full:
        cams = ", ".join(f"{n} {w}x{h}" for n, (w, h) in full["full_cameras"].items())
        measured = "; ".join(f"{p['spp']} spp: {p['paths']:.3g} paths, {p['interactions']:.3g} interactions in "
                             f"{p['seconds']} s (load {p['load_average']})" for p in full["measured"])
        lines += [
            f"## One full-resolution SWIR + TOF + stereo sample (estimate; {full['measured_utc']})",
            "",
            f"Cameras {cams}, {full['full_spp']} spp, bands {full['full_bands_nm']} nm: "
            f"{full['full_paths']:.3g} camera paths. Measured at full resolution with one band: {measured}; "
            f"truth {full['truth_s']} s. Per band: {full['compile_s_per_band']} s kernel compilation, "
            f"{full['render_s_per_band_at_measured_spp']} s rendering at {FULL_SPP} spp "
            f"({full['interactions_per_path']} interactions per path). One sample at {full['full_spp']} spp and "
            f"{len(full['full_bands_nm'])} bands: **~{full['estimated_sample_s'] / 3600:.1f} h** on one core, "
            f"**{full['samples_per_hour_1_worker']} samples/hour with 1 worker, "
            f"{full['samples_per_hour_2_workers']} with 2**.",
            "",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=RESULTS, help="where the JSON and Markdown go")
    parser.add_argument("--parts", default=",".join(PARTS),
                        help=f"comma-separated parts to measure (default all: {','.join(PARTS)}); the others are "
                             "kept from the existing JSON report")
    args = parser.parse_args(argv)
    parts = tuple(p.strip() for p in args.parts.split(",") if p.strip())
    unknown = sorted(set(parts) - set(PARTS))
    if unknown or not parts:
        raise ValueError(f"--parts: unknown {unknown}; choose from {', '.join(PARTS)}")
    json_path = args.out_dir / "perf_dataset.json"
    previous = json.loads(json_path.read_text()) if json_path.exists() else None
    report = run(parts, previous)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    write_text(json_path, json.dumps(report, indent=2) + "\n")
    if all(part in report for part in PARTS):
        markdown = to_markdown(report)
        print(markdown)
        write_text(args.out_dir / "perf_dataset.md", markdown)
    else:
        print(json.dumps({part: report[part] for part in parts}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

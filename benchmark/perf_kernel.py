"""Full sensor frames with the kernel estimator, and its efficiency against the reference walk.

For each shipped sensor (Goldeye 636 × 508 of paper 1's hand, one Firefly 752 × 480 view of paper
2's forearm, the SR4000 176 × 144 with its phasors), one band at the LED peak: wall time, median
per-pixel relative standard error on the skin, and, side by side in the same run, the reference
walk on the same frame at `--reference-spp`: efficiency 1/(σ²·t) of each, and their ratio.

    .venv/bin/python -m benchmark.perf_kernel [--reference-spp 2] [--quick]
"""
from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

import scenes
from render.camera_views import scaled_camera
from render.capture import tof_renderer
from render.image import CameraRenderer
from render.io import write_json, write_text
from render.kernel_image import KernelRenderer
from render.provenance import code_version
from render.sensors import load_sensor

FRAMES = (("fernandez2017-hand-dorsum", "swir", 940.0), ("chen2013-forearm-acf", "stereo_left", 940.0),
          ("fernandez2017-hand-dorsum", "tof", 850.0))


def _renderers(preset: str, camera_name: str, scale: float):
    scene = scenes.load_scene(preset)
    camera = scaled_camera(next(c for c in scene.all_cameras() if c.name == camera_name), scale)
    if camera.kind == "tof":
        tof = load_sensor(camera.sensor)
        ill = tof.illumination
        make = lambda estimator: tof_renderer(scene, camera, ill.radiant_intensity_w_sr, ill.half_angle_deg,  # noqa: E731
                                              tof.modulation_frequency_hz, estimator)
        return camera, make("kernel"), make("reference")
    return camera, KernelRenderer(scene, camera), CameraRenderer(scene, camera)


def _noise(image) -> float:
    skin = image.subsurface > 0
    return float(np.median(image.stderr[skin] / image.radiance[skin]))


def measure(preset: str, camera_name: str, band: float, reference_spp: int, scale: float) -> dict:
    camera, kernel, reference = _renderers(preset, camera_name, scale)
    start = time.perf_counter()
    k_image = kernel.render_band(band, seed=1)
    k_seconds = time.perf_counter() - start
    start = time.perf_counter()
    r_image = reference.render_band(band, spp=reference_spp, seed=1)
    r_seconds = time.perf_counter() - start
    k_noise, r_noise = _noise(k_image), _noise(r_image)
    k_eff, r_eff = 1 / (k_noise ** 2 * k_seconds), 1 / (r_noise ** 2 * r_seconds)
    return {"preset": preset, "camera": camera_name, "pixels": [camera.width_px, camera.height_px], "band_nm": band,
            "kernel_seconds": k_seconds, "kernel_tables_seconds": k_image.stats["tables_seconds"],
            "kernel_median_rel_se": k_noise, "reference_spp": reference_spp, "reference_seconds": r_seconds,
            "reference_median_rel_se": r_noise, "efficiency_ratio": k_eff / r_eff,
            "kernel_events": k_image.stats["interactions"], "reference_events": r_image.stats["interactions"]}


def report(rows: list[dict], context: dict) -> str:
    lines = ["# Kernel estimator: full frames and efficiency (issue 12)", "",
             f"Command: `{context['command']}`; code {context['code_version']}, {context['machine']}, "
             f"load average at the start {context['load']}.", "",
             "| frame | px | band (nm) | kernel s (tables) | kernel median rel. SE | reference spp | reference s | "
             "reference median rel. SE | efficiency kernel / reference |", "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['preset']} / {r['camera']} | {r['pixels'][0]}×{r['pixels'][1]} | {r['band_nm']:g} | "
                     f"{r['kernel_seconds']:.0f} ({r['kernel_tables_seconds']:.0f}) | {r['kernel_median_rel_se']:.4f} | "
                     f"{r['reference_spp']} | {r['reference_seconds']:.0f} | {r['reference_median_rel_se']:.3f} | "
                     f"{r['efficiency_ratio']:.3g} |")
    lines += ["", "Efficiency is 1/(σ²·t) with σ the median per-pixel relative standard error on the skin and t "
              "the wall time of the band; the reference's σ comes from its passes."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    import os

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference-spp", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="frames at 1/4 resolution")
    parser.add_argument("--out", default="results")
    args = parser.parse_args(argv)
    scale = 0.25 if args.quick else 1.0
    rows = []
    for preset, camera, band in FRAMES:
        row = measure(preset, camera, band, args.reference_spp, scale)
        print(f"{preset}/{camera}: kernel {row['kernel_seconds']:.0f} s at {row['kernel_median_rel_se']:.4f}, "
              f"reference {row['reference_seconds']:.0f} s at {row['reference_median_rel_se']:.3f}: "
              f"{row['efficiency_ratio']:.3g}x", flush=True)
        rows.append(row)
    context = {"command": "python -m benchmark.perf_kernel" + (" --quick" if args.quick else ""),
               "code_version": code_version(), "machine": platform.platform(), "load": os.getloadavg()[0]}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "perf_kernel_quick" if args.quick else "perf_kernel"
    write_json(out / f"{name}.json", {"context": context, "frames": rows})
    write_text(out / f"{name}.md", report(rows, context))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Full sensor frames with the kernel estimator, and its efficiency against the reference walk.

For each shipped sensor (Goldeye 636 × 508 of paper 1's hand, one Firefly 752 × 480 view of paper
2's forearm, the SR4000 176 × 144 with its phasors), every band `render.capture` renders for that
camera (the quadrature bands of LED × filter × QE, as many as the preset's `render.bands_nm`): wall
and CPU time, median per-pixel relative standard error on the skin; and at the first band, side by
side in the same run, the reference walk on the same frame at `--reference-spp`: efficiency
1/(σ²·t) of each, and their ratio. The CPU time (all threads of this process) does not grow when
other work shares the machine, so CPU s / 2 bounds the wall time on two idle cores from below.

    .venv/bin/python -m benchmark.perf.kernel [--reference-spp 2] [--quick]
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

import scenes
from render.camera_views import scaled_camera
from render.capture import camera_sensor, quadrature_bands, scene_led_spectrum, tof_renderer
from render.image import CameraRenderer
from render.io import write_json, write_text
from render.kernel_image import KernelRenderer
from render.provenance import code_version

FRAMES = (("fernandez2017-hand-dorsum", "swir"), ("chen2013-forearm-acf", "stereo_left"),
          ("fernandez2017-hand-dorsum", "tof"))


def _renderers(preset: str, camera_name: str, scale: float):
    """The camera, its kernel and reference renderers, and the bands `render.capture` renders."""
    scene = scenes.load_scene(preset)
    full = next(c for c in scene.all_cameras() if c.name == camera_name)
    camera = scaled_camera(full, scale)
    sensor = camera_sensor(scene, full)
    n_bands = len(scene.render.bands_nm)
    if camera.kind == "tof":
        ill = sensor.illumination
        make = lambda estimator: tof_renderer(scene, camera, ill.radiant_intensity_w_sr, ill.half_angle_deg,  # noqa: E731
                                              sensor.modulation_frequency_hz, estimator)
        bands = quadrature_bands(ill.spectrum, sensor.filter, sensor.emva.qe, n_bands)
        return camera, make("kernel"), make("reference"), bands
    bands = quadrature_bands(scene_led_spectrum(scene), sensor.filter, sensor.emva.qe, n_bands)
    return camera, KernelRenderer(scene, camera), CameraRenderer(scene, camera), bands


def _noise(image) -> float:
    skin = image.subsurface > 0
    return float(np.median(image.stderr[skin] / image.radiance[skin]))


def measure(preset: str, camera_name: str, reference_spp: int, scale: float) -> list[dict]:
    """One row per band of the frame; the first also holds the reference walk side by side."""
    camera, kernel, reference, bands = _renderers(preset, camera_name, scale)
    rows = []
    for index, band in enumerate(map(float, bands)):
        wall, cpu = time.perf_counter(), time.process_time()
        k_image = kernel.render_band(band, seed=1)
        k_seconds, k_cpu = time.perf_counter() - wall, time.process_time() - cpu
        k_noise = _noise(k_image)
        row = {"preset": preset, "camera": camera_name, "pixels": [camera.width_px, camera.height_px],
               "band_nm": band, "kernel_seconds": k_seconds, "kernel_cpu_seconds": k_cpu,
               "kernel_tables_seconds": k_image.stats["tables_seconds"], "kernel_median_rel_se": k_noise,
               "kernel_events": k_image.stats["interactions"], "load": os.getloadavg()[0]}
        if index == 0:
            start = time.perf_counter()
            r_image = reference.render_band(band, spp=reference_spp, seed=1)
            r_seconds = time.perf_counter() - start
            r_noise = _noise(r_image)
            row.update(reference_spp=reference_spp, reference_seconds=r_seconds, reference_median_rel_se=r_noise,
                       efficiency_ratio=(1 / (k_noise ** 2 * k_seconds)) / (1 / (r_noise ** 2 * r_seconds)),
                       reference_events=r_image.stats["interactions"])
        rows.append(row)
    return rows


def report(rows: list[dict], context: dict) -> str:
    lines = ["# Kernel estimator: full frames and efficiency (issue 12)", "",
             f"Command: `{context['command']}`; code {context['code_version']}, {context['machine']}, "
             f"load average at the start {context['load']}.", "",
             "| frame | px | band (nm) | kernel wall s (tables) | kernel CPU s | load | kernel median rel. SE | "
             "reference spp | reference s | reference median rel. SE | efficiency kernel / reference |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        ref = (f"{r['reference_spp']} | {r['reference_seconds']:.0f} | {r['reference_median_rel_se']:.3f} | "
               f"{r['efficiency_ratio']:.3g}") if "reference_spp" in r else "| | |"
        lines.append(f"| {r['preset']} / {r['camera']} | {r['pixels'][0]}×{r['pixels'][1]} | {r['band_nm']:.1f} | "
                     f"{r['kernel_seconds']:.0f} ({r['kernel_tables_seconds']:.0f}) | {r['kernel_cpu_seconds']:.0f} | "
                     f"{r['load']:.1f} | {r['kernel_median_rel_se']:.4f} | {ref} |")
    lines += ["", "Efficiency is 1/(σ²·t) with σ the median per-pixel relative standard error on the skin and t "
              "the wall time of the band; the reference's σ comes from its passes. Load: the 1-minute load "
              "average after the band (2 cores)."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference-spp", type=int, default=2)
    parser.add_argument("--quick", action="store_true", help="frames at 1/4 resolution")
    parser.add_argument("--out", default="results")
    args = parser.parse_args(argv)
    scale = 0.25 if args.quick else 1.0
    rows = []
    for preset, camera in FRAMES:
        for row in measure(preset, camera, args.reference_spp, scale):
            print(f"{preset}/{camera} {row['band_nm']:.1f} nm: kernel {row['kernel_seconds']:.0f} s "
                  f"({row['kernel_cpu_seconds']:.0f} CPU s) at {row['kernel_median_rel_se']:.4f}", flush=True)
            rows.append(row)
    context = {"command": "python -m benchmark.perf.kernel" + (" --quick" if args.quick else ""),
               "code_version": code_version(), "machine": platform.platform(), "load": os.getloadavg()[0]}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "perf_kernel_quick" if args.quick else "perf_kernel"
    write_json(out / f"{name}.json", {"context": context, "frames": rows})
    write_text(out / f"{name}.md", report(rows, context))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

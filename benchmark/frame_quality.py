"""How faithful is a rendered frame? For presets and bench-standard frames: the two-seed render
error over the skin, the calibration of the written per-pixel error, and the part of the error
coherent along the veins (`benchmark.frame_metrics`; issue 23's targets: |e| 90th percentile
≤ 0.3 %, 99th ≤ 1 %, coherent part ≤ 0.05 %, z's robust spread 0.8–1.25, |z| > 4 on < 0.1 %).

Each frame is the first camera of its scene (scaled by `--scale`), the scene's middle band,
rendered by the kernel estimator with the scene's own budgets at two seeds. Writes
OUT/frame_quality.json and .md, and per frame a PNG of the error and its high-pass. Resumable: a
frame already in the JSON with the same code version is not rendered again.

    python -m benchmark.frame_quality --preset fernandez2017-forearm --standard test:18 [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.ndimage import distance_transform_edt, gaussian_filter

import scenes
from benchmark.frame_metrics import coherent_part, error_percentiles, relative_error, z_calibration
from render.camera_views import scaled_camera
from render.io import write_json, write_text
from render.kernel_image import KernelRenderer
from render.provenance import code_version
from render.truth import camera_truth

#: Issue 23's targets for one frame.
TARGETS = {"p90": 0.003, "p99": 0.01, "coherent": 0.0005, "spread": (0.8, 1.25), "tail": 0.001}
#: Half width (mm) of the band around the veins where the coherent part is measured.
NEAR_VEIN_MM = 3.0


def load_frame(spec: str):
    """A frame's scene from 'preset:NAME' or 'standard:SPLIT:INDEX'."""
    kind, _, rest = spec.partition(":")
    if kind == "preset":
        return scenes.load_scene(rest)
    if kind == "standard":
        from render.dataset.standard import standard_scenes
        split, _, index = rest.partition(":")
        frames = standard_scenes(split).scenes
        if not index.isdigit() or int(index) >= len(frames):
            raise ValueError(f"frame: standard:{split}:INDEX needs an index in [0, {len(frames) - 1}], got {index!r}")
        return frames[int(index)]
    raise ValueError(f"frame: 'preset:NAME' or 'standard:SPLIT:INDEX', got {spec!r}")


def _pixel_mm(points: np.ndarray, roi: np.ndarray) -> tuple[float, int]:
    """The median pixel pitch on the skin (mm) and the image axis (0 rows, 1 columns) along the limb (world y)."""
    dy_rows = np.abs(np.diff(points[..., 1], axis=0))[roi[1:] & roi[:-1]]
    dy_cols = np.abs(np.diff(points[..., 1], axis=1))[roi[:, 1:] & roi[:, :-1]]
    step = np.linalg.norm(np.diff(points, axis=1), axis=-1)[roi[:, 1:] & roi[:, :-1]]
    return float(np.median(step)), 0 if np.median(dy_rows) >= np.median(dy_cols) else 1


def measure_frame(spec: str, scale: float, seeds: tuple[int, int], plot_dir: Path | None = None) -> dict:
    """Render one frame twice and measure its error (see the module docstring)."""
    scene = load_frame(spec)
    camera = scaled_camera(scene.all_cameras()[0], scale)
    band = scene.render.bands_nm[len(scene.render.bands_nm) // 2]
    renderer = KernelRenderer(scene, camera)
    start = time.perf_counter()
    first, second = (renderer.render_band(band, seed=s) for s in seeds)
    seconds = (time.perf_counter() - start) / 2
    truth = camera_truth(scene, camera)
    skin = truth.roi & (first.radiance > 0) & (second.radiance > 0)
    pitch, along = _pixel_mm(np.nan_to_num(truth.surface_point_mm), truth.roi)
    vein_distance_mm = distance_transform_edt(truth.vein_id == 0) * pitch
    near = skin & (vein_distance_mm <= NEAR_VEIN_MM)
    error = relative_error(first.radiance, second.radiance)
    result = {"frame": spec, "camera": camera.name, "pixels": [camera.width_px, camera.height_px], "band_nm": band,
              "seeds": list(seeds), "seconds_per_render": seconds, "pixel_mm": pitch, "skin_pixels": int(skin.sum()),
              "kernel_settings": scene.render.kernel.model_dump(), **error_percentiles(error, skin),
              **z_calibration(first.radiance, second.radiance, first.stderr, second.stderr, skin),
              **coherent_part(error, near, along)}
    result["passes"] = passes(result)
    if plot_dir is not None:
        _plot(error, skin, plot_dir / f"{spec.replace(':', '_')}.png", spec)
    return result


def passes(result: dict) -> dict[str, bool]:
    """Each target of `TARGETS` met by one frame's result."""
    lo, hi = TARGETS["spread"]
    return {"p90": result["p90"] <= TARGETS["p90"], "p99": result["p99"] <= TARGETS["p99"],
            "coherent": result["coherent"] <= TARGETS["coherent"], "spread": lo <= result["robust_spread"] <= hi,
            "tail": result["tail_fraction"] < TARGETS["tail"]}


def _plot(error: np.ndarray, skin: np.ndarray, path: Path, title: str) -> None:
    from matplotlib.figure import Figure

    shown = np.where(skin, error, np.nan) * 100
    high = np.where(skin, error - gaussian_filter(np.where(skin, error, 0.0), 8), np.nan) * 100
    figure = Figure(figsize=(11, 4.2), layout="constrained")
    for ax, field, name in zip(figure.subplots(1, 2), (shown, high), ("render error e (%)", "its high-pass (σ 8 px, %)")):
        image = ax.imshow(field, cmap="RdBu_r", vmin=-1, vmax=1)
        ax.set_title(f"{title}: {name}", fontsize=9)
        ax.set_xlabel("column (px)")
        ax.set_ylabel("row (px)")
        figure.colorbar(image, ax=ax, shrink=0.8, label="%")
    tmp = path.with_name(f".{path.name}.tmp")
    figure.savefig(tmp, dpi=90, format="png")
    tmp.replace(path)


def report(results: list[dict], context: dict) -> str:
    lines = ["# Frame quality: the kernel estimator's render error (issue 23)", "",
             f"Command: `{context['command']}`; code {context['code_version']}; {context['machine']}.", "",
             "Two renders of each frame at two seeds (first camera, middle band, the scene's own kernel budgets). "
             "|e| = |L1 − L2| / √2 / L̄ over the skin; z = (L1 − L2)/√(s1² + s2²) with the written standard errors "
             "(robust spread median|z|/0.6745; tail: |z| > 4); coherent part σ·√max(ρ_along − ρ_across, 0) of the "
             f"lag-5 autocorrelations within {NEAR_VEIN_MM:g} mm of a vein. Targets: p90 ≤ 0.3 %, p99 ≤ 1 %, "
             "coherent ≤ 0.05 %, spread 0.8–1.25, tail < 0.1 %; a failed target is in bold.", "",
             "| frame | px | band (nm) | s/render | p50 | p90 | p99 | z spread | z tail | σ near | ρ along | ρ across | coherent |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def cell(r: dict, key: str, text: str) -> str:
        return text if r["passes"].get(key, True) else f"**{text}**"

    for r in results:
        pct = {k: f"{100 * r[k]:.3f} %" for k in ("p50", "p90", "p99", "sigma_near", "coherent")}
        lines.append(
            f"| {r['frame']} | {r['pixels'][0]}×{r['pixels'][1]} | {r['band_nm']:g} | {r['seconds_per_render']:.0f} | "
            f"{pct['p50']} | {cell(r, 'p90', pct['p90'])} | {cell(r, 'p99', pct['p99'])} | "
            f"{cell(r, 'spread', format(r['robust_spread'], '.2f'))} | "
            f"{cell(r, 'tail', format(100 * r['tail_fraction'], '.2f') + ' %')} | {pct['sigma_near']} | "
            f"{r['rho_along']:.2f} | {r['rho_across']:.2f} | {cell(r, 'coherent', pct['coherent'])} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", nargs="*", default=[], help="preset names")
    parser.add_argument("--standard", nargs="*", default=[], help="bench-standard frames as SPLIT:INDEX (e.g. test:18)")
    parser.add_argument("--scale", type=float, default=1.0, help="camera scale (default 1: full resolution)")
    parser.add_argument("--seeds", type=int, nargs=2, default=(11, 12))
    parser.add_argument("--out", default="results/frame_quality")
    args = parser.parse_args(argv)
    if not 0 < args.scale <= 1:
        raise ValueError(f"--scale: must be in (0, 1], got {args.scale}")
    frames = [f"preset:{p}" for p in args.preset] + [f"standard:{s}" for s in args.standard]
    if not frames:
        raise ValueError("frames: name at least one --preset or --standard frame")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "frame_quality.json"
    version = code_version()
    done = {r["frame"]: r for r in (json.loads(path.read_text())["frames"] if path.exists() else [])
            if r.get("code_version") == version and r.get("scale") == args.scale and r.get("seeds") == list(args.seeds)}
    context = {"command": "python -m benchmark.frame_quality " + " ".join(sys.argv[1:] if argv is None else argv),
               "code_version": version, "machine": platform.platform()}
    results = []
    for spec in frames:
        result = done.get(spec) or {**measure_frame(spec, args.scale, tuple(args.seeds), out),
                                    "code_version": version, "scale": args.scale}
        results.append(result)
        print(f"{spec}: p90 {100 * result['p90']:.3f} %, p99 {100 * result['p99']:.3f} %, z spread "
              f"{result['robust_spread']:.2f}, tail {100 * result['tail_fraction']:.2f} %, coherent "
              f"{100 * result['coherent']:.3f} % ({result['seconds_per_render']:.0f} s per render)", flush=True)
        kept = {r["frame"]: r for r in (json.loads(path.read_text())["frames"] if path.exists() else [])}
        kept.update({r["frame"]: r for r in results})
        write_json(path, {"context": context, "frames": list(kept.values())})
    write_text(out / "frame_quality.md", report(json.loads(path.read_text())["frames"], context))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

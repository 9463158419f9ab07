"""The kernel estimator on vein networks against the reference walk (issue 23): joints, junctions,
ends, crossings and neighbouring veins, at the camera's own pixel scale.

Each case is a scene and a skin point of interest; the scene's first camera is moved along the
skin normal above that point (same lens and distance), and a square window of its sensor around
the principal point is rendered by both estimators: the kernel with its default budgets (and its
vein-free twin), the reference walk with 8 seeds × 2048 spp. The vein contrast 1 − I/I_free of the
window's mean (I_free: the kernel's vein-free twin) agrees when |kernel − reference| ≤ max(3σ, 5 %
of the reference); per 2 × 2-pixel block the spread of z shows where it does not. Writes
OUT/kernel_network_validation.json and .md.

    python -m benchmark.kernel_network_validation [--cases NAME ...] [--out results]
"""
from __future__ import annotations

import argparse
import math
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from render.camera_views import cropped_camera
from render.image import CameraRenderer
from render.io import write_json, write_text
from render.kernel_image import KernelRenderer
from render.provenance import code_version
from render.scene_optics import layer_stack
from render.surface_chart import SurfaceChart
from scenes import Scene
from scenes.presets import read_scene_data

SEEDS, SPP, HALF_PX = 8, 2048, 8
DEPTH_MM = 2.3


def _trunk(radius: float = 1.0) -> dict:
    return dict(name="trunk", points=[[0.0, -25.0, DEPTH_MM], [0.0, 25.0, DEPTH_MM]], radius_mm=radius)


def _branch(end_xy, radius: float, depth: float = DEPTH_MM) -> dict:
    return dict(name="branch", points=[[0.0, 0.0, depth], [end_xy[0], end_xy[1], depth]], radius_mm=radius,
                junction_with=["trunk"])


#: Vein networks on easy-veins-940's planar patch (940 nm, Fitzpatrick II, thin dermis; 0.2 mm per pixel).
NETWORKS = {
    "taper": [dict(name="a", points=[[0.0, -25.0, DEPTH_MM], [0.0, 0.0, DEPTH_MM]], radius_mm=1.0),
              dict(name="b", points=[[0.0, 0.0, DEPTH_MM], [0.0, 25.0, DEPTH_MM]], radius_mm=0.9, junction_with=["a"])],
    "free-end": [dict(name="a", points=[[0.0, -25.0, DEPTH_MM], [0.0, 0.0, DEPTH_MM]], radius_mm=1.0)],
    "y-50deg": [_trunk(), _branch((12.0, 10.0), 0.8)],
    "y-90deg": [_trunk(), _branch((12.0, 0.0), 0.7, DEPTH_MM + 0.2)],
    "y-25deg": [_trunk(), _branch((5.07, 10.88), 0.9)],
    "parallel-2.5mm": [_trunk(), dict(name="b", points=[[2.5, -25.0, DEPTH_MM], [2.5, 25.0, DEPTH_MM]], radius_mm=0.9)],
    "parallel-4mm": [_trunk(), dict(name="b", points=[[4.0, -25.0, DEPTH_MM], [4.0, 25.0, DEPTH_MM]], radius_mm=0.9)],
    "crossing": [dict(name="deep", points=[[0.0, -25.0, 3.3], [0.0, 25.0, 3.3]], radius_mm=1.0),
                 dict(name="shallow", points=[[-12.0, -10.0, 1.4], [12.0, 10.0, 1.4]], radius_mm=0.6)],
}


@dataclass(frozen=True)
class Case:
    name: str
    network: str
    point_mm: tuple[float, float]
    what: str
    overrides: dict = field(default_factory=dict)


CASES = (
    Case("taper-joint", "taper", (0.0, 0.0), "two pieces end to end (r 1.0 / 0.9 mm), window on the joint"),
    Case("free-end", "free-end", (0.0, 0.0), "a vein ending in view (r 1.0 mm), window on its end"),
    Case("y50-junction", "y-50deg", (1.5, 1.5), "branch (r 0.8) leaving the trunk's axis at 50°, window on the junction"),
    Case("y50-branch", "y-50deg", (3.5, 3.2), "the same branch 4-5 mm from the junction"),
    Case("y90-junction", "y-90deg", (1.2, 1.2), "branch (r 0.7, 0.2 mm deeper) at 90°, window on the junction"),
    Case("y90-branch", "y-90deg", (4.0, 0.0), "the same branch 3-5 mm from the junction"),
    Case("y25-junction", "y-25deg", (1.0, 1.5), "branch (r 0.9) at 25°, window on the junction"),
    Case("y25-branch", "y-25deg", (1.9, 4.1), "the same branch 4-5 mm out, 1.9 mm beside the trunk"),
    Case("parallel-2.5", "parallel-2.5mm", (1.25, 0.0), "two parallel veins 2.5 mm apart (no junction), window between"),
    Case("parallel-4", "parallel-4mm", (2.0, 0.0), "two parallel veins 4 mm apart, window between"),
    Case("crossing", "crossing", (0.0, 0.0), "a shallow vein (r 0.6, 1.4 mm) crossing a deep one (r 1.0, 3.3 mm)"),
)


def network_scene(network: str) -> Scene:
    data = read_scene_data("easy-veins-940")
    data["veins"] = NETWORKS[network]
    return Scene.model_validate(data)


def camera_over(scene: Scene, point_mm: tuple[float, float]):
    """The scene's first camera moved along the skin normal above chart point `point_mm` (same
    distance to the skin and lens), and its scene."""
    camera = scene.all_cameras()[0]
    chart = SurfaceChart.of(layer_stack(scene))
    target, normal = chart.to_world(np.array(point_mm[0]), np.array(point_mm[1]))
    distance = float(np.linalg.norm(np.subtract(camera.position_mm, camera.look_at_mm)))
    moved = camera.model_copy(update={"position_mm": (target + distance * normal).tolist(),
                                      "look_at_mm": target.tolist()})
    cameras = [moved if c.name == camera.name else c for c in scene.cameras]
    return scene.model_copy(update={"cameras": cameras}), moved


def _window(camera, half: int):
    cx, cy = int(round(camera.cx)), int(round(camera.cy))
    return cropped_camera(camera, cx - half + 1, cy - half + 1, 2 * half, 2 * half)


def _blocks(image: np.ndarray, half: int) -> np.ndarray:
    """Means over 2 × 2-pixel blocks of a (2·half)² image."""
    return image.reshape(half, 2, half, 2).mean(axis=(1, 3))


def run_case(case: Case, seeds: int = SEEDS, spp: int = SPP, half: int = HALF_PX) -> dict:
    scene, camera = camera_over(network_scene(case.network), case.point_mm)
    window = _window(camera, half)
    band = scene.render.bands_nm[len(scene.render.bands_nm) // 2]
    start = time.perf_counter()
    veined, free = KernelRenderer(scene, window).render_twin(band, seed=1)
    kernel_s = time.perf_counter() - start
    start = time.perf_counter()
    reference = CameraRenderer(scene, window)
    runs = np.stack([reference.render_band(band, spp=spp, seed=100 + s).radiance for s in range(seeds)])
    reference_s = time.perf_counter() - start
    i_free = free.radiance
    kernel = 1 - veined.radiance / i_free
    ref = 1 - runs.mean(0) / i_free
    ref_se = runs.std(0, ddof=1) / math.sqrt(seeds) / i_free
    mean_se = float(np.std(1 - runs.mean(axis=(1, 2)) / i_free.mean(), ddof=1) / math.sqrt(seeds))
    z = (_blocks(kernel, half) - _blocks(ref, half)) / np.sqrt(_blocks(ref_se ** 2, half) / 4)
    k_mean, r_mean = float(1 - veined.radiance.mean() / i_free.mean()), float(1 - runs.mean() / i_free.mean())
    allowed = max(3 * mean_se, 0.05 * abs(r_mean))
    return {"case": case.name, "what": case.what, "network": case.network, "point_mm": list(case.point_mm),
            "band_nm": band, "pixels": 4 * half * half, "kernel_contrast": k_mean, "reference_contrast": r_mean,
            "reference_se": mean_se, "relative_bias": (k_mean - r_mean) / r_mean if r_mean else 0.0,
            "agrees": abs(k_mean - r_mean) <= allowed, "block_z_rms": float(np.sqrt(np.mean(z ** 2))),
            "block_z_max": float(np.abs(z).max()), "kernel_seconds": kernel_s, "reference_seconds": reference_s,
            "kernel_map": kernel.tolist(), "reference_map": ref.tolist(), "reference_map_se": ref_se.tolist()}


def report(results: list[dict], context: dict) -> str:
    lines = ["# Kernel estimator vs the reference walk on vein networks (issue 23)", "",
             f"Command: `{context['command']}`; code {context['code_version']}; {context['machine']}; reference "
             f"{context['reference']}; kernel with its default budgets.", "",
             "Per case a 16 × 16-pixel window (0.2 mm per pixel, easy-veins-940's camera moved above the point) "
             "rendered by both estimators. Contrast 1 − I/I_free of the window's mean against the kernel's "
             "vein-free twin; agrees when |kernel − reference| ≤ max(3σ, 5 % of the reference). Block z: 2 × 2-pixel "
             "blocks, (kernel − reference)/σ (white noise: rms 1).", "",
             "| case | what | reference | kernel | bias | agrees | kernel/reference radiance | block z rms | block z max |",
             "|---|---|---:|---:|---:|---|---:|---:|---:|"]
    for r in results:
        ratio = (1 - r["kernel_contrast"]) / (1 - r["reference_contrast"])
        lines.append(f"| {r['case']} | {r['what']} | {r['reference_contrast']:.4f} ± {r['reference_se']:.4f} | "
                     f"{r['kernel_contrast']:.4f} | {100 * r['relative_bias']:+.1f} % | "
                     f"{'yes' if r['agrees'] else '**no**'} | {ratio:.4f} | {r['block_z_rms']:.1f} | "
                     f"{r['block_z_max']:.1f} |")
    lines += ["", "Both contrasts are taken against the kernel's vein-free twin, so the kernel's absolute level "
              "(validated within ±0.5 % in results/kernel_validation.md) enters the reference's contrast: a kernel "
              "0.3 % darker than the reference reads ~0.003 (≈ 3 % of these contrasts) more contrast than it has; the "
              "radiance column is the absolute agreement on the window."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="*", default=None, help="case names (default: all)")
    parser.add_argument("--out", default="results")
    parser.add_argument("--report-only", action="store_true", help="rewrite the .md from the JSON already in --out")
    args = parser.parse_args(argv)
    if args.report_only:
        import json
        doc = json.loads((Path(args.out) / "kernel_network_validation.json").read_text())
        write_text(Path(args.out) / "kernel_network_validation.md", report(doc["cases"], doc["context"]))
        return 0
    chosen = [c for c in CASES if args.cases is None or c.name in args.cases]
    unknown = set(args.cases or []) - {c.name for c in CASES}
    if unknown:
        raise ValueError(f"--cases: unknown {sorted(unknown)}; available: {[c.name for c in CASES]}")
    results = []
    for case in chosen:
        result = run_case(case)
        print(f"{case.name}: reference {result['reference_contrast']:.4f} ± {result['reference_se']:.4f}, kernel "
              f"{result['kernel_contrast']:.4f} ({100 * result['relative_bias']:+.1f} %), block z rms "
              f"{result['block_z_rms']:.1f} ({result['kernel_seconds']:.0f} s + {result['reference_seconds']:.0f} s)",
              flush=True)
        results.append(result)
    context = {"command": "python -m benchmark.kernel_network_validation" +
               (" --cases " + " ".join(args.cases) if args.cases else ""),
               "code_version": code_version(), "machine": platform.platform(), "reference": f"{SEEDS} seeds × {SPP} spp"}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "kernel_network_validation.json", {"context": context, "cases": results})
    write_text(out / "kernel_network_validation.md", report(results, context))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

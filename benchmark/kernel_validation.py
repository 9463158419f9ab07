"""Is the kernel image estimator unbiased? It against the reference walk run long, on strips across
the veins of six scenes (issue 12): planar and forearm; straight, slanted, curved and branching
veins; 470, 940 and 1550 nm; Fitzpatrick I, III and VI; crossed and parallel polarisers.

Each strip is a few rows of a scaled camera, averaged per column (the veins cross it). The
reference renders 8 seeds × 512 spp (4096 spp), whose spread gives its standard error; the kernel
estimator runs with its default budgets. A column passes when |kernel − reference| ≤ max(3
combined standard errors, 0.5 % of the background); the vein contrast 1 − I/I_far is reported on
each vein's axis. Writes results/kernel_validation.md and .json.

    .venv/bin/python -m benchmark.kernel_validation [--quick]
"""
from __future__ import annotations

import argparse
import math
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import scenes
from render.camera_views import cropped_camera, scaled_camera
from render.image import CameraRenderer
from render.io import write_json, write_text
from render.kernel_image import KernelRenderer, KernelSettings
from render.provenance import code_version
from render.truth import camera_truth

REFERENCE_SEEDS = 8
REFERENCE_SPP = 512
ROWS = 6


@dataclass(frozen=True)
class Case:
    name: str
    preset: str
    band_nm: float
    scale: float
    overrides: dict
    what: str


CASES = (
    Case("bench-940", "bench-small", 940.0, 0.25, {}, "planar; straight, slanted and curved veins; Fitzpatrick III"),
    Case("bench-470-I", "bench-small", 470.0, 0.25, {"fitzpatrick": 1}, "planar, 470 nm, Fitzpatrick I"),
    Case("bench-1550-VI", "bench-small", 1550.0, 0.25, {"fitzpatrick": 6}, "planar, 1550 nm, Fitzpatrick VI"),
    Case("chen-crossed", "chen2013-forearm-acf", 940.0, 0.1, {},
         "forearm cylinder, ACF veins with a junction, crossed polarisers, 72 diffused LEDs"),
    Case("chen-parallel", "chen2013-forearm-acf", 940.0, 0.1, {"polarizer_deg": 0.0},
         "as chen-crossed with parallel polarisers (glare)"),
    Case("fernandez-forearm", "fernandez2017-forearm", 940.0, 0.1, {}, "forearm cylinder, curved veins, 96 LEDs"),
)


def _scene(case: Case):
    scene = scenes.load_scene(case.preset)
    kwargs = dict(case.overrides)
    if case.band_nm not in scene.render.bands_nm or len(scene.render.bands_nm) > 1:
        kwargs["band_nm"] = case.band_nm
    return scene.with_overrides(**kwargs) if kwargs else scene


def _strip(scene, scale: float):
    camera = scaled_camera(scene.all_cameras()[0], scale)
    top = camera.height_px // 2 - ROWS // 2
    return cropped_camera(camera, 0, top, camera.width_px, ROWS)


def run_case(case: Case, settings: KernelSettings, seeds: int, spp: int) -> dict:
    """One scene: per-column kernel and reference radiance, the pass test and vein contrasts."""
    scene = _scene(case)
    camera = _strip(scene, case.scale)
    truth = camera_truth(scene, camera)
    band = scene.render.bands_nm[len(scene.render.bands_nm) // 2]
    start = time.perf_counter()
    kernel = KernelRenderer(scene, camera, settings=settings).render_band(band, spp=16, seed=1)
    kernel_s = time.perf_counter() - start
    start = time.perf_counter()
    reference = CameraRenderer(scene, camera)
    runs = np.stack([reference.render_band(band, spp=spp, seed=100 + s).radiance.mean(axis=0) for s in range(seeds)])
    reference_s = time.perf_counter() - start
    ref, ref_se = runs.mean(axis=0), runs.std(axis=0, ddof=1) / math.sqrt(seeds)
    ker = kernel.radiance.mean(axis=0)
    ker_se = np.sqrt((kernel.stderr ** 2).sum(axis=0)) / kernel.radiance.shape[0]
    skin = truth.roi.all(axis=0)
    skin &= np.r_[False, skin[:-1]] & np.r_[skin[1:], False]  # not the columns straddling the limb's edge
    veins = truth.vein_id[ROWS // 2]
    background = float(np.median(ref[skin & (veins == 0)])) if (skin & (veins == 0)).any() else float(np.median(ref[skin]))
    allowed = np.maximum(3 * np.hypot(ker_se, ref_se), 0.005 * background)
    excess = np.abs(ker - ref) / allowed
    contrasts = vein_contrasts(scene, veins, skin, ker, ref, ref_se)
    return {"case": case.name, "what": case.what, "preset": case.preset, "band_nm": band, "overrides": case.overrides,
            "columns": int(skin.sum()), "pixels": [camera.width_px, camera.height_px],
            "ratio_mean": float(ker[skin].mean() / ref[skin].mean()),
            "worst_excess": float(excess[skin].max()), "passed_columns": int((excess[skin] <= 1).sum()),
            "median_rel_se_kernel": float(np.median(kernel.stderr[truth.roi] / kernel.radiance[truth.roi])),
            "median_rel_se_reference_column": float(np.median(ref_se[skin] / ref[skin])),
            "contrasts": contrasts, "kernel_seconds": kernel_s, "reference_seconds": reference_s,
            "kernel": ker.tolist(), "reference": ref.tolist(), "reference_se": ref_se.tolist()}


def vein_contrasts(scene, veins: np.ndarray, skin: np.ndarray, kernel: np.ndarray, reference: np.ndarray,
                   reference_se: np.ndarray) -> list[dict]:
    """Per vein in the strip, 1 − I_vein/I_far of both estimators on the same columns: the vein's
    columns (geometric truth of the middle row) against the vein-free skin columns 3–10 columns from
    them, with the reference's standard error propagated."""
    out = []
    cols = np.arange(len(reference))
    for vid in sorted(set(int(v) for v in veins[skin]) - {0}):
        on = skin & (veins == vid)
        gap = np.min(np.abs(cols[:, None] - cols[on][None, :]), axis=1)
        far = skin & (veins == 0) & (gap >= 3) & (gap <= 10)
        if not far.any():
            continue
        i_ref, f_ref = reference[on].mean(), reference[far].mean()
        se_on = math.sqrt(np.sum(reference_se[on] ** 2)) / on.sum()
        se_far = math.sqrt(np.sum(reference_se[far] ** 2)) / far.sum()
        out.append({"vein": scene.veins[vid - 1].name, "columns": int(on.sum()),
                    "reference": 1 - i_ref / f_ref, "kernel": 1 - kernel[on].mean() / kernel[far].mean(),
                    "reference_se": (i_ref / f_ref) * math.hypot(se_on / i_ref, se_far / f_ref)})
    return out


def _reanalyse(path: Path) -> list[dict]:
    """The vein contrasts of a results JSON recomputed from its columns (truth is geometry only)."""
    import json

    doc = json.loads(path.read_text())
    for result in doc["cases"]:
        case = next(c for c in CASES if c.name == result["case"])
        scene = _scene(case)
        truth = camera_truth(scene, _strip(scene, case.scale))
        skin = truth.roi.all(axis=0)
        skin &= np.r_[False, skin[:-1]] & np.r_[skin[1:], False]
        result["contrasts"] = vein_contrasts(scene, truth.vein_id[ROWS // 2], skin, np.array(result["kernel"]),
                                             np.array(result["reference"]), np.array(result["reference_se"]))
    return doc


def report(results: list[dict], context: dict) -> str:
    lines = ["# Kernel estimator vs the reference walk (issue 12)", "",
             f"Command: `{context['command']}`; code {context['code_version']}, {context['machine']}; reference "
             f"{context['reference']}; kernel with its default budgets ({context['kernel_settings']}).", "",
             "Per scene, a strip of the first camera (scaled; its middle rows averaged per column) across the veins. "
             "A column passes when |kernel − reference| ≤ max(3 combined standard errors, 0.5 % of the background).",
             "", "| case | scene | band (nm) | skin columns | passed | worst excess | kernel/reference mean | "
             "kernel rel. SE | reference rel. SE (column) | kernel s | reference s |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        lines.append(f"| {r['case']} | {r['what']} | {r['band_nm']:g} | {r['columns']} | {r['passed_columns']} | "
                     f"{r['worst_excess']:.2f} | {r['ratio_mean']:.4f} | {r['median_rel_se_kernel']:.4f} | "
                     f"{r['median_rel_se_reference_column']:.4f} | {r['kernel_seconds']:.0f} | {r['reference_seconds']:.0f} |")
    lines += ["", "Vein contrast 1 − I_vein/I_far on each vein's columns against the vein-free skin 3–10 columns "
              "away (the same columns in both estimators); it agrees when |difference| ≤ max(3σ, 0.005):", "",
              "| case | vein | columns | reference | kernel | agrees |", "|---|---|---:|---:|---:|---|"]
    for r in results:
        for c in r["contrasts"]:
            ok = abs(c["kernel"] - c["reference"]) <= max(3 * c["reference_se"], 0.005)
            lines.append(f"| {r['case']} | {c['vein']} | {c['columns']} | {c['reference']:.4f} ± "
                         f"{c['reference_se']:.4f} | {c['kernel']:.4f} | {'yes' if ok else 'no'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 seeds × 64 spp and small budgets (a smoke run)")
    parser.add_argument("--out", default="results", help="output folder (default results)")
    parser.add_argument("--cases", nargs="*", default=None, help="case names (default: all)")
    parser.add_argument("--reanalyse", action="store_true",
                        help="recompute the vein contrasts and the report from the results JSON already in --out")
    args = parser.parse_args(argv)
    if args.reanalyse:
        name = "kernel_validation_quick" if args.quick else "kernel_validation"
        doc = _reanalyse(Path(args.out) / f"{name}.json")
        write_json(Path(args.out) / f"{name}.json", doc)
        write_text(Path(args.out) / f"{name}.md", report(doc["cases"], doc["context"]))
        return 0
    seeds, spp = (2, 64) if args.quick else (REFERENCE_SEEDS, REFERENCE_SPP)
    settings = KernelSettings(kernel_photons=200_000, profile_photons_per_bin=2_000, batches=4) if args.quick \
        else KernelSettings()
    chosen = [c for c in CASES if args.cases is None or c.name in args.cases]
    results = []
    for case in chosen:
        result = run_case(case, settings, seeds, spp)
        print(f"{case.name}: {result['passed_columns']}/{result['columns']} columns pass, worst excess "
              f"{result['worst_excess']:.2f}, mean ratio {result['ratio_mean']:.4f} "
              f"({result['kernel_seconds']:.0f} s kernel, {result['reference_seconds']:.0f} s reference)", flush=True)
        results.append(result)
    context = {"command": "python -m benchmark.kernel_validation" + (" --quick" if args.quick else ""),
               "code_version": code_version(), "machine": platform.platform(),
               "reference": f"{seeds} seeds × {spp} spp", "kernel_settings": str(settings)}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    name = "kernel_validation_quick" if args.quick else "kernel_validation"
    write_json(out / f"{name}.json", {"context": context, "cases": results})
    write_text(out / f"{name}.md", report(results, context))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

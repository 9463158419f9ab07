"""High-precision independent vein contrasts for the cases tests/render/test_vein_contrast_independent.py
renders (issue 24): the same independent code and fast-model scenes as `benchmark.vein_contrast_validation`
(`benchmark.independent_mc.reference.reference_contrast`, similarity relation), run long enough that
the reference's standard error (~0.07 contrast points) lets a 3σ test catch a 10 % error of the vein's
radius or absorption (a change of 0.5-2.6 points, measured with veinbench's correlated renders,
`sensitivity`).

Run: `python -m benchmark.vein_contrast_reference` (~20 min on one core); writes
results/vein_contrast_reference.json, case by case.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from benchmark.independent_mc.reference import reference_contrast
from benchmark.independent_mc.uniform_scene import uniform_light_scene
from benchmark.vein_contrast_validation import CASES
from render.image import CameraRenderer
from render.io import write_json
from render.provenance import code_version

RESULTS_JSON = Path(__file__).resolve().parent.parent / "results" / "vein_contrast_reference.json"
#: (case, packets, batches): 940 nm top 1 mm, 1300 nm top 1 mm (CASES[0], CASES[3]).
RUNS = ((CASES[0], 56_000_000, 80), (CASES[3], 56_000_000, 80))
#: Relative change of the vein's radius and absorption the tests must be able to catch.
ERROR_FRACTION = 0.10


def twin_contrast(scene, band_nm: float, spp: int, repeats: int, seed: int, optics_scale: float = 1.0
                  ) -> tuple[np.ndarray, float]:
    """veinbench axis contrasts 1 − I_vein/I_free, one per seed seed, seed + 1, ..., of the `axis`
    camera's subsurface radiance with the vein and without it (same seeds: paths that never meet the
    vein score the same twice, so only those that do add noise; I_free is the independent code's
    I_far, the layers alone), the vein's μa scaled by `optics_scale`; and the seconds spent."""
    camera = scene.cameras[0]
    free = scene.model_copy(update={"veins": []})
    with_vein, without = CameraRenderer(scene, camera), CameraRenderer(free, free.cameras[0])
    optics = with_vein.optics(band_nm)
    if optics_scale != 1.0:
        mua = optics.mua_mm.copy()
        mua[with_vein.stack.n_layers:with_vein.stack.n_regions] *= optics_scale
        optics = dataclasses.replace(optics, mua_mm=mua)
    start = time.perf_counter()
    out = []
    for k in range(repeats):
        a = with_vein.render_band(band_nm, spp=spp, seed=seed + k, optics=optics).subsurface.mean()
        b = without.render_band(band_nm, spp=spp, seed=seed + k).subsurface.mean()
        out.append(1.0 - a / b)
    return np.array(out), time.perf_counter() - start


def sensitivity(band_nm: float, depth_mm: float, radius_mm: float, spp: int = 2048, repeats: int = 4,
                seed: int = 700) -> dict:
    """veinbench's contrast change for a vein radius and a vein μa each `ERROR_FRACTION` off (same
    seeds, so the differences are nearly noise free), ± their standard errors."""
    base, _ = twin_contrast(uniform_light_scene(depth_mm, radius_mm, band_nm), band_nm, spp, repeats, seed)
    small, _ = twin_contrast(uniform_light_scene(depth_mm, radius_mm * (1 - ERROR_FRACTION), band_nm), band_nm, spp,
                             repeats, seed)
    dark, _ = twin_contrast(uniform_light_scene(depth_mm, radius_mm, band_nm), band_nm, spp, repeats, seed,
                            optics_scale=1 + ERROR_FRACTION)
    se = lambda d: float(d.std(ddof=1) / math.sqrt(len(d)))  # noqa: E731
    return {"contrast": float(base.mean()), "radius_minus_10pc": float((small - base).mean()),
            "radius_minus_10pc_se": se(small - base), "vein_mua_plus_10pc": float((dark - base).mean()),
            "vein_mua_plus_10pc_se": se(dark - base), "spp": spp, "repeats": repeats, "seed": seed}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2424)
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every case's packets (a quick trial: 0.01)")
    args = parser.parse_args(argv)
    rows = []
    start = time.perf_counter()
    for k, ((band, depth, radius), packets, batches) in enumerate(RUNS):
        scene = uniform_light_scene(depth, radius, band)
        res = reference_contrast(scene, band, "fast", int(packets * args.scale), seed=args.seed + k, batches=batches)
        rows.append({"band_nm": band, "centre_depth_mm": depth, "radius_mm": radius,
                     "independent_fast": {"contrast": float(res.contrast[0]), "se": float(res.contrast_se[0]),
                                          "packets": res.packets, "batches": batches, "seed": args.seed + k,
                                          "seconds": res.seconds, "interactions": res.interactions},
                     "veinbench_sensitivity": sensitivity(band, depth, radius)})
        print(rows[-1], flush=True)
        write_json(RESULTS_JSON, {"command": "python -m benchmark.vein_contrast_reference", "arguments": vars(args),
                                  "code_version": code_version(), "seconds": time.perf_counter() - start,
                                  "cases": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

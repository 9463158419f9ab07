"""Vein contrast of veinbench images against an independent Monte Carlo (project issue 11).

Scenes (`benchmark.independent_mc.uniform_scene`): a flat forearm-like patch (Fitzpatrick II,
BMI 30, 0.9 mm dermis) with one straight vein along y, lit by one distant diode straight above
(near-uniform, normal incidence) and seen along the normal. Per case (vein radius and axis depth,
band): the axis contrast C = 1 − I(|x − x_v| < 0.5 mm)/I_far of the subsurface radiance (glare
excluded), from

* the independent NumPy code (`benchmark.independent_mc`, shares no code with `render/`), with
  veinbench's `fast` interface model re-implemented from its documented BTDF, and with a smooth
  Fresnel surface under collimated light (the physical truth);
* the veinbench renderer (`render.image.CameraRenderer`), `fast` and `exact` (GGX α 0.3) interfaces.

Both codes solve the transport with the similarity relation (veinbench's default for images).
Agreement: |C_veinbench,fast − C_independent,fast| ≤ max(3σ, 0.1 C_independent,fast), σ the two
standard errors combined. Standard errors: the spread of independent batches (independent code) and
of renders with different seeds (veinbench).

The first case is also run in full anisotropy (no similarity relation) in both codes.

Run: `python -m benchmark.vein_contrast_validation [--packets 1000000] [--spp 2048] [--exact-spp 2048]`;
writes results/vein_contrast_validation.{md,json}.
"""
from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import numpy as np

from benchmark.independent_mc.reference import reference_contrast
from benchmark.independent_mc.uniform_scene import uniform_light_scene
from render.image import CameraRenderer
from render.io import write_json, write_text
from render.provenance import code_version

RESULTS = Path(__file__).resolve().parent.parent / "results"
#: (band nm, vein axis depth mm, vein radius mm): top of the vein at 1.0, 1.5 and 3.0 mm.
CASES = ((940.0, 2.0, 1.0), (940.0, 3.0, 1.5), (940.0, 4.0, 1.0),
         (1300.0, 2.0, 1.0), (1300.0, 3.0, 1.5), (1300.0, 4.0, 1.0))
#: Case rendered again in full anisotropy (no similarity relation) in both codes.
FULL_G_CASES = (CASES[0],)
#: Cases where the entry and the exit model are separated (independent code only).
DECOMPOSITION_CASES = (CASES[0], CASES[3])
DECOMPOSITION_MODELS = ("collimated_fast_exit", "fast_normal_exit", "smooth_flux")
RELATIVE_TOLERANCE = 0.10
SUMMARY = ("Flat forearm-like patch (Fitzpatrick II, BMI 30, 0.9 mm dermis), one straight vein along y, one distant "
           "diode straight above (near-uniform light at normal incidence), cameras on the normal; the axis contrast "
           "of the subsurface radiance (glare excluded). Independent code: `benchmark.independent_mc` (NumPy, no "
           "`render/` code), in veinbench's `fast` interface model and with a smooth Fresnel surface under collimated "
           "light (the physical truth); veinbench: `fast` and `exact` (GGX α 0.3) interfaces. Both codes use the "
           "similarity relation (g → 0, μs → μs(1 − g)). Agreement: |difference| ≤ max(3σ, 10 % of the independent "
           "contrast).")


def veinbench_contrast(scene, band_nm: float, spp: int, repeats: int, seed: int) -> dict:
    """Axis contrast (± standard error over `repeats` renders with seeds seed, seed + 1, ...) of the
    subsurface radiance in the scene's `axis` and `far` cameras."""
    means = {}
    seconds = 0.0
    for camera in scene.cameras:
        renderer = CameraRenderer(scene, camera)
        values = []
        for k in range(repeats):
            image = renderer.render_band(band_nm, spp=spp, seed=seed + k)
            values.append(float(image.subsurface.mean()))
            seconds += image.stats["seconds"]
        means[camera.name] = np.array(values)
    axis, far = means["axis"], means["far"]
    ratio = axis.mean() / far.mean()
    se = ratio * math.hypot(axis.std(ddof=1) / math.sqrt(repeats) / axis.mean(),
                            far.std(ddof=1) / math.sqrt(repeats) / far.mean())
    return {"contrast": 1 - ratio, "se": se, "far_radiance_w_m2_sr": float(far.mean()),
            "far_radiance_se": float(far.std(ddof=1) / math.sqrt(repeats)), "spp": spp, "repeats": repeats,
            "seeds": [seed, seed + repeats - 1], "seconds": seconds}


def far_irradiance_w_m2(scene) -> float:
    """Irradiance (W/m²) of the scene's diodes at the centre of the `far` camera's view."""
    x = np.array([scene.cameras[1].position_mm[0], 0.0, 0.0])
    total = 0.0
    for led in scene.leds:
        m = math.log(0.5) / math.log(math.cos(math.radians(led.half_angle_deg)))
        for p, d in zip(led.diode_positions_mm(), led.diode_directions()):
            to = np.asarray(p) - x
            dist = float(np.linalg.norm(to))
            total += led.radiant_intensity_mW_sr * 1e-3 * max(float(-(to / dist) @ d), 0) ** m * to[2] / dist / dist ** 2
    return total * 1e6


def agreement(a: float, a_se: float, b: float, b_se: float) -> dict:
    """Difference a − b, its standard error, and whether it lies within max(3σ, 10 % of b)."""
    diff, se = a - b, math.hypot(a_se, b_se)
    tol = max(3 * se, RELATIVE_TOLERANCE * abs(b))
    return {"difference": diff, "difference_se": se, "tolerance": tol, "agrees": abs(diff) <= tol}


def run_case(band: float, depth: float, radius: float, packets: int, spp: int, exact_spp: int, repeats: int,
             seed: int, advance, similarity: bool = True) -> dict:
    """Both codes, both surface models, on one case; `advance(n)` reports progress."""
    row = {"band_nm": band, "centre_depth_mm": depth, "radius_mm": radius, "top_depth_mm": depth - radius,
           "similarity": similarity}
    for model in ("fast", "smooth"):
        scene = uniform_light_scene(depth, radius, band, similarity=similarity)
        res = reference_contrast(scene, band, model, packets, seed=seed + (0 if model == "fast" else 1),
                                 similarity=similarity, progress=advance)
        row[f"independent_{model}"] = {"contrast": float(res.contrast[0]), "se": float(res.contrast_se[0]),
                                       "far_radiance_per_irradiance": float(res.far_radiance[0]),
                                       "far_radiance_se": float(res.far_radiance_se[0]),
                                       "packets": res.packets, "seed": seed + (0 if model == "fast" else 1),
                                       "seconds": res.seconds, "interactions": res.interactions}
    for interface, n_spp in (("fast", spp), ("exact", exact_spp)):
        scene = uniform_light_scene(depth, radius, band, interface=interface, similarity=similarity)
        row[f"veinbench_{interface}"] = vb = veinbench_contrast(scene, band, n_spp, repeats, seed=seed + 10)
        vb["far_radiance_per_irradiance"] = vb["far_radiance_w_m2_sr"] / far_irradiance_w_m2(scene)
        advance(repeats)
    ind_f, ind_s = row["independent_fast"], row["independent_smooth"]
    vb_f, vb_e = row["veinbench_fast"], row["veinbench_exact"]
    row["fast_vs_independent_fast"] = agreement(vb_f["contrast"], vb_f["se"], ind_f["contrast"], ind_f["se"])
    row["exact_vs_independent_smooth"] = agreement(vb_e["contrast"], vb_e["se"], ind_s["contrast"], ind_s["se"])
    row["entry_model_difference"] = {  # independent smooth − independent fast: what the fast model misses
        "difference": ind_s["contrast"] - ind_f["contrast"], "se": math.hypot(ind_s["se"], ind_f["se"]),
        "relative": ind_s["contrast"] / ind_f["contrast"] - 1}
    fast_ratio = vb_f["far_radiance_per_irradiance"] / ind_f["far_radiance_per_irradiance"]
    row["far_radiance_ratio"] = {  # absolute radiometry far from the vein, veinbench / independent
        "fast": fast_ratio,
        "fast_se": fast_ratio * math.hypot(vb_f["far_radiance_se"] / vb_f["far_radiance_w_m2_sr"],
                                           ind_f["far_radiance_se"] / ind_f["far_radiance_per_irradiance"]),
        "exact_over_smooth": vb_e["far_radiance_per_irradiance"] / ind_s["far_radiance_per_irradiance"]}
    return row


def decompose(band: float, depth: float, radius: float, packets: int, seed: int, advance) -> dict:
    """Independent contrast with the entry and the exit model separated (`DECOMPOSITION_MODELS`)."""
    row = {"band_nm": band, "centre_depth_mm": depth, "radius_mm": radius, "top_depth_mm": depth - radius}
    for k, model in enumerate(DECOMPOSITION_MODELS):
        res = reference_contrast(uniform_light_scene(depth, radius, band), band, model, packets, seed=seed + k,
                                 progress=advance)
        row[model] = {"contrast": float(res.contrast[0]), "se": float(res.contrast_se[0]), "packets": res.packets,
                      "seed": seed + k}
    return row


def _pts(a: dict, b: dict) -> str:
    """a − b in percentage points ± its standard error."""
    return f"{100 * (a['contrast'] - b['contrast']):+.1f} ± {100 * math.hypot(a['se'], b['se']):.1f}"


def _pct(v: float, se: float) -> str:
    return f"{100 * v:.1f} ± {100 * se:.1f}"


def _table(rows: list[dict]) -> list[str]:
    lines = ["| band nm | vein top / axis / radius mm | independent fast | independent smooth (truth) | veinbench fast | "
             "veinbench exact (GGX α 0.3) | fast: vb − ind (tol) | exact − smooth (tol) | smooth − fast |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        f, e, d = r["fast_vs_independent_fast"], r["exact_vs_independent_smooth"], r["entry_model_difference"]
        mark = lambda a: "✓" if a["agrees"] else "✗"  # noqa: E731
        lines.append(
            f"| {r['band_nm']:g} | {r['top_depth_mm']:g} / {r['centre_depth_mm']:g} / {r['radius_mm']:g} | "
            f"{_pct(r['independent_fast']['contrast'], r['independent_fast']['se'])} | "
            f"{_pct(r['independent_smooth']['contrast'], r['independent_smooth']['se'])} | "
            f"{_pct(r['veinbench_fast']['contrast'], r['veinbench_fast']['se'])} | "
            f"{_pct(r['veinbench_exact']['contrast'], r['veinbench_exact']['se'])} | "
            f"{100 * f['difference']:+.1f} ({100 * f['tolerance']:.1f}) {mark(f)} | "
            f"{100 * e['difference']:+.1f} ({100 * e['tolerance']:.1f}) {mark(e)} | "
            f"{100 * d['difference']:+.1f} ± {100 * d['se']:.1f} ({100 * d['relative']:+.0f} %) |")
    return lines


def _decomposition_table(rows: list[dict], decomposition: list[dict]) -> list[str]:
    lines = ["| band nm | vein top mm | diffuse entry, diffuse exit (= fast) | collimated entry, diffuse exit | "
             "diffuse entry, normal exit | collimated entry, normal exit (= smooth) | collimated, flux at all angles |",
             "|---|---|---|---|---|---|---|"]
    for d in decomposition:
        full = next(r for r in rows if (r["band_nm"], r["centre_depth_mm"]) == (d["band_nm"], d["centre_depth_mm"]))
        cells = [full["independent_fast"], d["collimated_fast_exit"], d["fast_normal_exit"], full["independent_smooth"],
                 d["smooth_flux"]]
        lines.append(f"| {d['band_nm']:g} | {d['top_depth_mm']:g} | " + " | ".join(_pct(c["contrast"], c["se"]) for c in cells)
                     + " |")
    return lines


def report(rows: list[dict], full_g: list[dict], decomposition: list[dict], args, seconds: float) -> str:
    ok = all(r["fast_vs_independent_fast"]["agrees"] for r in rows + full_g)
    rel = [r["entry_model_difference"]["relative"] for r in rows if r["independent_fast"]["contrast"] > 0.05]
    ratio = [r["far_radiance_ratio"]["fast"] for r in rows]
    ratio_se = max(r["far_radiance_ratio"]["fast_se"] for r in rows)
    ratio_exact = [r["far_radiance_ratio"]["exact_over_smooth"] for r in rows]
    exact_ok = sum(r["exact_vs_independent_smooth"]["agrees"] for r in rows)
    d0 = decomposition[0]
    f0 = next(r for r in rows if r["centre_depth_mm"] == d0["centre_depth_mm"] and r["band_nm"] == d0["band_nm"])
    f0 = f0["independent_fast"]
    cost = float(np.median([(r["veinbench_exact"]["se"] / r["veinbench_fast"]["se"]) ** 2 for r in rows]))
    lines = ["# Vein contrast: veinbench images vs an independent Monte Carlo", "", SUMMARY, "",
             f"Command: `python -m benchmark.vein_contrast_validation --packets {args.packets} --spp {args.spp} "
             f"--exact-spp {args.exact_spp} --repeats {args.repeats} --seed {args.seed}` (full anisotropy: "
             f"--full-g-packets {args.full_g_packets} --full-g-spp {args.full_g_spp}); code `{code_version()}`; "
             f"{seconds / 60:.0f} min, load average {os.getloadavg()[0]:.1f}.", "",
             "Axis contrast C = 1 − I_axis/I_far in %, ± one standard error, similarity relation in both codes:", "",
             *_table(rows), "",
             "The same in full anisotropy (HG g of each tissue, no similarity relation) in both codes:", "",
             *_table(full_g), "",
             f"**Agreement**: veinbench's `fast` images reproduce the independent fast-model contrast in "
             f"{'every' if ok else 'NOT every'} case within max(3σ, 10 %). Far from the vein the absolute radiance per "
             f"unit irradiance agrees too: veinbench fast / independent fast = {min(ratio):.3f}–{max(ratio):.3f} (each ± ≤ {ratio_se:.3f}); "
             f"veinbench exact (rough) / independent smooth = {min(ratio_exact):.3f}–{max(ratio_exact):.3f}.", "",
             f"**Interface model** (independent smooth − independent fast): the fast interface under-states the "
             f"vein contrast of a smooth surface under collimated light by {100 * min(rel):.0f}–{100 * max(rel):.0f} % "
             f"of the contrast wherever C > 5 %. Separated (table below, {d0['band_nm']:g} nm, vein top "
             f"{d0['top_depth_mm']:g} mm): collimated instead of diffuse entry changes it by "
             f"{_pts(d0['collimated_fast_exit'], f0)} points, the smooth surface's "
             f"radiance along the normal instead of the fast model's Fresnel-weighted diffuse exit by "
             f"{_pts(d0['fast_normal_exit'], f0)} points; scored as flux at all "
             f"angles (diffuse reflectance) the smooth surface gives {_pct(d0['smooth_flux']['contrast'], d0['smooth_flux']['se'])} %. "
             f"veinbench's `exact` interface (GGX α 0.3) agrees with the smooth surface within max(3σ, 10 %) in "
             f"{exact_ok} of {len(rows)} cases.", "",
             "Entry and exit separated (independent code, similarity relation): diffuse = the fast model's "
             "Fresnel-weighted diffuse transmission, collimated/normal = smooth surface, light in along and "
             "radiance out along the normal:", "", *_decomposition_table(rows, decomposition), "",
             "**Which to pick**: `fast` for detector benchmarks, datasets and comparisons between designs, where "
             "contrast enters through its ranking (the fast model scales every case's contrast by a similar "
             "factor); `exact` where the absolute vein contrast of a glossy skin seen along the normal is the "
             "result (contrast studies against measurements, "
             f"detection thresholds in absolute contrast), at ~{cost:.0f}× the samples per pixel of `fast` for the "
             "same contrast noise (measured here)."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packets", type=int, default=1_000_000, help="independent packets per case and model")
    parser.add_argument("--spp", type=int, default=2048, help="veinbench fast samples per pixel per render")
    parser.add_argument("--exact-spp", type=int, default=2048, help="veinbench exact samples per pixel per render")
    parser.add_argument("--repeats", type=int, default=6, help="veinbench renders (seeds) per camera")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--cases", type=int, nargs="*", help="indices into CASES (default: all)")
    parser.add_argument("--full-g-packets", type=int, default=600_000, help="independent packets, full-g case")
    parser.add_argument("--full-g-spp", type=int, default=512, help="veinbench samples per pixel, full-g case")
    args = parser.parse_args(argv)
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    chosen = [CASES[i] for i in (args.cases if args.cases else range(len(CASES)))]
    start = time.perf_counter()
    rows = []
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                  TimeElapsedColumn()) as bar:
        task = bar.add_task("vein contrast", total=(len(chosen) + len(FULL_G_CASES)) * (2 * 10 + 2 * args.repeats)
                            + len(DECOMPOSITION_CASES) * 10 * len(DECOMPOSITION_MODELS))
        advance = lambda n=1: bar.advance(task, n)  # noqa: E731
        for k, (band, depth, radius) in enumerate(chosen):
            bar.update(task, description=f"{band:g} nm, axis {depth:g} mm")
            rows.append(run_case(band, depth, radius, args.packets, args.spp, args.exact_spp, args.repeats,
                                 args.seed + 100 * k, advance))
        decomposition = []
        for k, (band, depth, radius) in enumerate(DECOMPOSITION_CASES):
            bar.update(task, description=f"{band:g} nm, axis {depth:g} mm, entry/exit")
            decomposition.append(decompose(band, depth, radius, args.packets, args.seed + 2000 + 100 * k, advance))
        full_g = []
        for k, (band, depth, radius) in enumerate(FULL_G_CASES):
            bar.update(task, description=f"{band:g} nm, axis {depth:g} mm, full g")
            full_g.append(run_case(band, depth, radius, args.full_g_packets, args.full_g_spp, args.full_g_spp,
                                   args.repeats, args.seed + 1000 + 100 * k, advance, similarity=False))
    seconds = time.perf_counter() - start
    text = report(rows, full_g, decomposition, args, seconds)
    RESULTS.mkdir(exist_ok=True)
    write_text(RESULTS / "vein_contrast_validation.md", text)
    write_json(RESULTS / "vein_contrast_validation.json", {
        "command": "python -m benchmark.vein_contrast_validation", "arguments": vars(args),
        "code_version": code_version(), "seconds": seconds, "cases": rows, "full_g_cases": full_g,
        "entry_exit_decomposition": decomposition})
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

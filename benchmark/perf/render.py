"""Renderer performance against stock Mitsuba 3 (issue #3): camera paths/s, scattering events/s and the
time to reach 3 % per-pixel noise on a 256×256 skin image at 940 nm, plus slab throughput per core.

Run ``python -m benchmark.perf.render``; prints tables and writes ``results/perf_render.json`` and
``results/perf_render.md``. ``--slab-only --threads 1`` prints only the slab section as JSON (the full
run calls it in a subprocess for the single-core figures).

Image: bench-small's planar forearm skin as a 40 × 40 mm patch without veins, seen straight down by
a 256×256 camera (0.125 mm/px, all skin) and lit by bench-small's 16 diodes as isotropic point
lights (on-axis intensity, beam profile dropped, since stock `point` emitters are isotropic); the same `PointLights` drive both
renderers. Stock Mitsuba is built by `benchmark.stock_mitsuba`. Each configuration renders
`--renders` independent images (seeds 1000…), interleaved with the others so all see the same
machine load. Noise: the per-pixel variance over the renders, pooled over `--block-px` square
blocks (the image is smooth), over the block's mean radiance gives the relative noise of one
render; its median over blocks, scaled as 1/√spp, gives the spp and the time to reach 3 %.
Pooling matters for stock Mitsuba: its per-pixel values are heavy-tailed (one render in four holds
most of a pixel's value), so a per-pixel standard deviation over four renders would understate it.
Times are wall-clock per render and include the JIT compilation of seed-dependent kernels.

Scattering events: ours counts them in the walk. Stock volpath reports none, so its rate is its
measured paths/s times the events per path of our walk of the same scene with the same estimator
(`exact` interface = `roughdielectric`, MCML-style implicit absorption, which is what volpath does
without Russian roulette), times the share of stock paths that enter the tissue. The stock and our
exact-interface images must agree in mean radiance (printed), which checks that they are one scene.

Slabs: MCML Table 6.1 and a skin-like semi-infinite medium, ours (`absorption` analog and implicit)
and stock volpath measured by reciprocity (`benchmark.stock_mitsuba.slab_dict`); every timed run is
preceded by an identical warm-up run so that JIT compilation is excluded.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

import scenes
from benchmark import stock_mitsuba
from render.backend import VARIANT, dr, mi
from render.image import PER_MM2_TO_PER_M2, CameraRenderer
from render.lights import PointLights
from render.scene_optics import region_coefficients
from render.slab import simulate_slab
from render.io import write_text

RESULTS = Path(__file__).resolve().parents[2] / "results"
BAND_NM = 940.0
#: Path length limit for every renderer; Russian roulette off (design card: < 0.2 % loss at 3000).
MAX_DEPTH = 3000
TARGET_NOISE = 0.03
TARGET_RATIO = 50.0
IMAGE_PX = 256
#: Focal length (px) of the benchmark camera 120 mm above the skin: 0.125 mm/px, a 32 mm field
#: inside the `PATCH_MM` patch.
FOCAL_PX = 960.0
#: Size (x, y) of the skin patch, mm.
PATCH_MM = (40.0, 40.0)
#: Figures quoted by issue #3 for this machine (interactions/s per core); MCML's C code is not here.
MCML_C_PER_CORE = (1.2e7, 1.9e7)
STOCK_QUOTED_PER_CORE = (4e6, 5e6)
FIRST_SEED = 1000


@dataclasses.dataclass(frozen=True)
class SlabCase:
    """A slab throughput case: coefficients mm⁻¹, thickness mm, a reference total reflectance
    (Rd + Rsp for collimated normal incidence) and the paths each engine traces."""

    label: str
    mua_mm: float
    mus_mm: float
    g: float
    n: float
    thickness_mm: float
    reference_r: float
    reference: str
    ours_paths: int
    stock_paths: int


SLAB_CASES = (
    SlabCase("MCML Table 6.1 (μa 1, μs 9 /mm, g 0.75, n 1, d 0.2 mm)", 1.0, 9.0, 0.75, 1.0, 0.2,
             0.09739, "MCML manual Table 6.1 Rd", 2_000_000, 1_000_000),
    SlabCase("skin-like semi-infinite (n 1.4, μa 0.02, μs 20 /mm, g 0.9)", 0.02, 20.0, 0.9, 1.4, math.inf,
             0.63182, "adding-doubling (iadpython 0.5.3, quad_pts 24), Rd + Rsp", 200_000, 40_000),
)


# -- the image benchmark -----------------------------------------------------------------------
def benchmark_scene() -> scenes.Scene:
    """bench-small as a 40 × 40 mm patch without veins, its camera made 256×256 at 0.125 mm/px
    (a 32 mm field, all skin: no table in view), looking straight down from 120 mm."""
    centre = (IMAGE_PX - 1) / 2
    return scenes.load_scene("bench-small").with_overrides(paths={
        "site.size_mm": list(PATCH_MM), "veins": [], "render.max_depth": MAX_DEPTH,
        "cameras[0].width_px": IMAGE_PX, "cameras[0].height_px": IMAGE_PX,
        "cameras[0].fx": FOCAL_PX, "cameras[0].fy": FOCAL_PX, "cameras[0].cx": centre, "cameras[0].cy": centre})


def isotropic_lights(scene: scenes.Scene) -> PointLights:
    """The scene's diodes with their on-axis intensity (W/sr) radiated uniformly (cos⁰ beam)."""
    lights = PointLights.from_led_arrays(scene.leds)
    return dataclasses.replace(lights, exponent=np.zeros_like(lights.exponent))


def relative_noise(renders: np.ndarray, block_px: int) -> float:
    """Median over `block_px`-square blocks of √(mean per-pixel variance over renders) / mean value:
    the relative noise of one render of a (locally) smooth image. `renders` is (K ≥ 2, H, W)."""
    renders = np.asarray(renders, dtype=np.float64)
    if renders.ndim != 3 or renders.shape[0] < 2:
        raise ValueError(f"renders: need shape (K >= 2, H, W), got {renders.shape}")
    k, h, w = renders.shape
    if block_px < 1 or h % block_px or w % block_px:
        raise ValueError(f"block_px: must be >= 1 and divide the image size {h}x{w}, got {block_px}")
    shape = (h // block_px, block_px, w // block_px, block_px)
    variance = renders.var(axis=0, ddof=1).reshape(shape).mean(axis=(1, 3))
    mean = renders.mean(axis=0).reshape(shape).mean(axis=(1, 3))
    ok = mean > 0
    if not ok.any():
        raise ValueError("renders: every block has zero mean radiance")
    return float(np.median(np.sqrt(variance[ok]) / mean[ok]))


def spp_for_noise(noise: float, spp: int, target: float = TARGET_NOISE) -> float:
    """Samples per pixel that bring relative noise `noise` (measured at `spp`) to `target` (∝ 1/√spp)."""
    if not (noise > 0 and spp > 0 and target > 0):
        raise ValueError(f"noise, spp, target: must all be > 0, got {noise}, {spp}, {target}")
    return spp * (noise / target) ** 2


class _Timer:
    """Wall-clock seconds and process CPU seconds (every Dr.Jit worker thread) of a `with` block.
    CPU seconds are what a core spent on the work, whatever else shares the machine."""

    def __enter__(self) -> "_Timer":
        self._wall, self._cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc) -> None:
        self.wall = time.perf_counter() - self._wall
        self.cpu = time.process_time() - self._cpu


class _Ours:
    """One configuration of our renderer: render(seed) → (radiance W m⁻² sr⁻¹, timer, events)."""

    def __init__(self, scene, lights, spp: int, interface: str, similarity: bool, absorption: str):
        self.renderer = CameraRenderer(scene, scene.cameras[0], interface=interface, lights=lights,
                                       similarity=similarity)
        # The walk's absorption model is a public Walker attribute, read when kernels are traced.
        self.renderer.walker.absorption = absorption
        self.spp = spp

    def warm_up(self) -> None:
        """Compile the seed-independent kernels (the walk) with a small render."""
        self.renderer.render_band(BAND_NM, spp=2, seed=0)

    def render(self, seed: int):
        with _Timer() as timer:
            image = self.renderer.render_band(BAND_NM, spp=self.spp, seed=seed)
        return image.radiance, timer, image.stats["interactions"]


class _Stock:
    """Stock Mitsuba volpath on the same scene."""

    def __init__(self, scene, lights, spp: int):
        self.scene = mi.load_dict(stock_mitsuba.skin_patch_dict(scene, scene.cameras[0], BAND_NM, lights,
                                                                max_depth=MAX_DEPTH, spp=spp))
        self.spp = spp

    def warm_up(self) -> None:
        """Compile the kernels (volpath's seed is opaque, so later seeds reuse them)."""
        self.render(0)

    def render(self, seed: int):
        with _Timer() as timer:
            radiance = stock_mitsuba.render_radiance(self.scene, self.spp, seed) * PER_MM2_TO_PER_M2
        return radiance, timer, None


IMAGE_CONFIGS = {
    "ours_fast": "ours, fast interface (analog absorption)",
    "ours_fast_similarity": "ours, fast interface + similarity relation",
    "ours_exact_implicit": "ours, exact roughdielectric interface, implicit absorption (stock's estimator)",
    "stock_volpath": "stock Mitsuba volpath, roughdielectric top",
}


def image_benchmark(renders: int, ours_spp: int, stock_spp: int, block_px: int) -> dict:
    """Time and noise of every image configuration (see the module docstring)."""
    scene = benchmark_scene()
    lights = isotropic_lights(scene)
    engines = {
        "ours_fast": _Ours(scene, lights, ours_spp, "fast", False, "analog"),
        "ours_fast_similarity": _Ours(scene, lights, ours_spp, "fast", True, "analog"),
        "ours_exact_implicit": _Ours(scene, lights, stock_spp, "exact", False, "implicit"),
        "stock_volpath": _Stock(scene, lights, stock_spp),
    }
    load_start = os.getloadavg()
    for engine in engines.values():
        engine.warm_up()
    runs = {name: [] for name in engines}
    for k in range(renders):
        for name, engine in engines.items():
            runs[name].append(engine.render(FIRST_SEED + k))
            print(f"  image {name} render {k + 1}/{renders}: {runs[name][-1][1].wall:.1f} s", flush=True)
    pixels = IMAGE_PX * IMAGE_PX
    rows = {}
    for name, engine in engines.items():
        images = np.stack([r[0] for r in runs[name]])
        seconds = sum(r[1].wall for r in runs[name])
        cpu_seconds = sum(r[1].cpu for r in runs[name])
        spp_total = engine.spp * renders
        noise = relative_noise(images, block_px)
        spp_target = spp_for_noise(noise, engine.spp)
        means = images.mean(axis=(1, 2))
        row = {
            "description": IMAGE_CONFIGS[name], "spp_per_render": engine.spp, "renders": renders,
            "seconds": seconds, "cpu_seconds": cpu_seconds, "seconds_per_spp": seconds / spp_total,
            "camera_paths_per_s": pixels * spp_total / seconds,
            "relative_noise": noise, "relative_noise_1spp": noise * math.sqrt(engine.spp),
            "spp_to_target": spp_target, "seconds_to_target": spp_target * seconds / spp_total,
            "cpu_seconds_to_target": spp_target * cpu_seconds / spp_total,
            "mean_radiance_w_m2_sr": float(means.mean()),
            "mean_radiance_stderr": float(means.std(ddof=1) / math.sqrt(renders)),
        }
        if runs[name][0][2] is not None:
            events = sum(r[2] for r in runs[name])
            row.update(events_per_path=events / (pixels * spp_total), events_per_s=events / seconds,
                       events_per_cpu_s=events / cpu_seconds, events_counted="measured")
        rows[name] = row
    stock, exact = rows["stock_volpath"], rows["ours_exact_implicit"]
    # Our exact entry always refracts (with a weight); volpath reflects a share ≈ R(0°) of camera
    # paths straight away (the camera sees the patch within 8° of the normal).
    n_top = float(region_coefficients(scene, BAND_NM)[3][0])
    enter_share = 1 - ((n_top - 1) / (n_top + 1)) ** 2
    stock_events = exact["events_per_path"] * enter_share * pixels * stock["spp_per_render"] * renders
    stock.update(events_per_path=exact["events_per_path"] * enter_share,
                 events_per_s=stock_events / stock["seconds"], events_per_cpu_s=stock_events / stock["cpu_seconds"],
                 events_counted="estimated: events per camera path of ours_exact_implicit × (1 − R(0°)) "
                                "× stock paths/s")
    threads = dr.thread_count()
    for row in rows.values():
        row["events_per_s_per_thread"] = row["events_per_s"] / threads
    difference = exact["mean_radiance_w_m2_sr"] - stock["mean_radiance_w_m2_sr"]
    return {
        "scene": f"bench-small as a {PATCH_MM[0]:g} x {PATCH_MM[1]:g} mm patch without veins, {IMAGE_PX}x{IMAGE_PX} px "
                 f"at {FOCAL_PX:g} px focal length from 120 mm "
                 f"(0.125 mm/px), {lights.count} isotropic point LEDs of {lights.intensity_w_sr[0]:g} W/sr, "
                 f"{BAND_NM:g} nm, max_depth = rr_depth = {MAX_DEPTH}",
        "noise_estimator": f"per-pixel variance over {renders} renders pooled over {block_px}x{block_px} px blocks, "
                           "sqrt / block mean, median over blocks; extrapolated as 1/sqrt(spp)",
        "threads": threads, "load_avg_start": load_start, "load_avg_end": os.getloadavg(),
        "configs": rows,
        "ratio_time_to_target": {name: stock["seconds_to_target"] / rows[name]["seconds_to_target"]
                                 for name in rows if name != "stock_volpath"},
        "ratio_cpu_time_to_target": {name: stock["cpu_seconds_to_target"] / rows[name]["cpu_seconds_to_target"]
                                     for name in rows if name != "stock_volpath"},
        "same_scene_check": {
            "ours_exact_minus_stock_relative": difference / stock["mean_radiance_w_m2_sr"],
            "z_score": difference / math.hypot(exact["mean_radiance_stderr"], stock["mean_radiance_stderr"]),
        },
    }


# -- the slab benchmark ------------------------------------------------------------------------
def _ours_slab(case: SlabCase, absorption: str, scale: float) -> dict:
    paths = max(int(case.ours_paths * scale), 8)
    args = dict(mua_mm=case.mua_mm, mus_mm=case.mus_mm, g=case.g, n=case.n, thickness_mm=case.thickness_mm,
                paths=paths, seed=3, passes=4, max_depth=MAX_DEPTH, absorption=absorption)
    simulate_slab(**args)  # identical warm-up: the per-pass kernels are then cached
    with _Timer() as timer:
        result = simulate_slab(**args)
    return {"paths": result.paths, "seconds": timer.wall, "cpu_seconds": timer.cpu, "events": result.interactions,
            "events_per_path": result.interactions / result.paths, "events_counted": "measured",
            "R": result.Rd + result.Rsp, "R_stderr": result.Rd_stderr, "truncated_weight": result.truncated}


def _stock_slab(case: SlabCase, scale: float, events_per_entering_path: float) -> dict:
    renders = 4
    spp = max(int(case.stock_paths * scale) // renders, 1)
    scene = mi.load_dict(stock_mitsuba.slab_dict(case.mua_mm, case.mus_mm, case.g, case.n, case.thickness_mm,
                                                 MAX_DEPTH, spp))
    stock_mitsuba.render_radiance(scene, spp, 0)  # warm-up with the same sample count
    with _Timer() as timer:
        values = [float(stock_mitsuba.render_radiance(scene, spp, k + 1)[0, 0]) for k in range(renders)]
    rsp = ((case.n - 1) / (case.n + 1)) ** 2  # share of meter paths that reflect off the top unscattered
    paths = spp * renders
    events = paths * (1 - rsp) * events_per_entering_path
    return {"paths": paths, "seconds": timer.wall, "cpu_seconds": timer.cpu, "events": events,
            "events_per_path": events / paths,
            "events_counted": "estimated: events per path of ours (implicit) × (1 − Rsp), same walk",
            "R": float(np.mean(values)), "R_stderr": float(np.std(values, ddof=1) / math.sqrt(renders))}


def slab_benchmark(scale: float = 1.0) -> dict:
    """Scattering events per second of ours (analog, implicit) and stock volpath on `SLAB_CASES`,
    with the current Dr.Jit thread count; `scale` multiplies every path count."""
    threads = dr.thread_count()
    load_start = os.getloadavg()
    cases = []
    for case in SLAB_CASES:
        rows = {"ours_analog": _ours_slab(case, "analog", scale), "ours_implicit": _ours_slab(case, "implicit", scale)}
        rows["stock_volpath"] = _stock_slab(case, scale, rows["ours_implicit"]["events_per_path"])
        for row in rows.values():
            row["events_per_s"] = row["events"] / row["seconds"]
            row["events_per_s_per_thread"] = row["events_per_s"] / threads
            row["events_per_cpu_s"] = row["events"] / row["cpu_seconds"]
        cases.append({"case": case.label, "reference_R": case.reference_r, "reference": case.reference, "rows": rows})
        print(f"  slab ({threads} thread(s)) {case.label}: done", file=sys.stderr, flush=True)
    return {"threads": threads, "load_avg_start": load_start, "load_avg_end": os.getloadavg(), "cases": cases}


def _single_thread_slabs(scale: float) -> dict:
    """`slab_benchmark` in a fresh process with one Dr.Jit thread."""
    command = [sys.executable, "-m", "benchmark.perf.render", "--slab-only", "--threads", "1", "--slab-scale", str(scale)]
    done = subprocess.run(command, check=True, capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[2])
    return json.loads(done.stdout.strip().splitlines()[-1])


# -- report ------------------------------------------------------------------------------------
def _g(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}"


def to_markdown(report: dict) -> str:
    image = report["image"]
    lines = [
        "# Renderer performance (`python -m benchmark.perf.render`)",
        "",
        f"{report['created_utc']}, {report['machine']['platform']}, {report['machine']['cores']} cores, "
        f"Mitsuba {report['machine']['mitsuba']} `{report['machine']['variant']}`. The machine is shared with other "
        f"work; load averages (1/5/15 min, our own threads included) are given per section. Ratios come from "
        f"interleaved renders in the same run.",
        "",
        f"## 256×256 skin image at {BAND_NM:g} nm, {image['threads']} Dr.Jit threads",
        "",
        f"Scene: {image['scene']}. Noise: {image['noise_estimator']}. "
        f"Load average {_load(image['load_avg_start'])} → {_load(image['load_avg_end'])}.",
        "",
        "| configuration | spp × renders | s / spp | camera paths/s | events/path | events/s | events/s per thread "
        "| events per CPU-s | rel. noise at 1 spp | spp to 3 % | time to 3 % (s) | stock ÷ this | CPU time: stock ÷ this |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    ratios, cpu_ratios = image["ratio_time_to_target"], image["ratio_cpu_time_to_target"]
    for name, row in image["configs"].items():
        events = _g(row["events_per_s"]) + ("" if row["events_counted"] == "measured" else " (est.)")
        lines.append(
            f"| {row['description']} | {row['spp_per_render']} × {row['renders']} | {row['seconds_per_spp']:.2f} "
            f"| {_g(row['camera_paths_per_s'])} | {row['events_per_path']:.0f} | {events} "
            f"| {_g(row['events_per_s_per_thread'])} | {_g(row['events_per_cpu_s'])} | {row['relative_noise_1spp']:.2f} "
            f"| {row['spp_to_target']:.0f} | {_g(row['seconds_to_target'])} "
            f"| {_g(ratios[name]) + '×' if name in ratios else '1'} "
            f"| {_g(cpu_ratios[name]) + '×' if name in cpu_ratios else '1'} |")
    check = image["same_scene_check"]
    fast = ratios["ours_fast"]
    lines += [
        "",
        f"Target (issue #3): ≥ {TARGET_RATIO:g}× less time to {TARGET_NOISE:.0%} noise than stock; fast mode: "
        f"{fast:.0f}× ({'met' if fast >= TARGET_RATIO else 'NOT met'}), with the similarity relation "
        f"{ratios['ours_fast_similarity']:.0f}×.",
        f"Same-scene check: mean radiance of ours (exact interface) − stock = "
        f"{check['ours_exact_minus_stock_relative']:+.2%} of stock ({check['z_score']:+.1f} standard errors). "
        "Stock events/s are estimated (volpath does not count them): stock paths/s × events per camera path of "
        "ours with the same estimator (exact interface, implicit absorption).",
        "",
    ]
    sections = (("all Dr.Jit threads", report["slab"]), ("one Dr.Jit thread (subprocess)", report["slab_single_thread"]))
    for label, slabs in sections:
        lines += [f"## Slab throughput, {label} ({slabs['threads']})", "",
                  f"Load average {_load(slabs['load_avg_start'])} → {_load(slabs['load_avg_end'])}.", "",
                  "| case | engine | paths | events/path | s | events/s | events/s per thread | events per CPU-s "
                  "| R = Rd + Rsp | reference R |",
                  "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for case in slabs["cases"]:
            for engine, row in case["rows"].items():
                events = _g(row["events_per_s"]) + ("" if row["events_counted"] == "measured" else " (est.)")
                lines.append(f"| {case['case']} | {engine} | {row['paths']:.3g} | {row['events_per_path']:.1f} "
                             f"| {row['seconds']:.2f} | {events} | {_g(row['events_per_s_per_thread'])} "
                             f"| {_g(row['events_per_cpu_s'])} | {row['R']:.4f} ± {row['R_stderr']:.4f} "
                             f"| {case['reference_R']:.5f} |")
        lines.append("")
    lines += [
        f"References (issue #3, measured on this machine by its author; MCML's C code is not available here, so "
        f"these are quoted, not re-measured): single-threaded MCML {MCML_C_PER_CORE[0]:.2g}–{MCML_C_PER_CORE[1]:.2g} "
        f"interactions/s per core; stock Mitsuba LLVM volpath "
        f"{STOCK_QUOTED_PER_CORE[0]:.2g}–{STOCK_QUOTED_PER_CORE[1]:.2g}.",
        "Stock slab figures are measured by reciprocity (a radiancemeter looking down under a unit-radiance sky "
        "reads Rd + Rsp for normal incidence); their events are estimated as events per path of our implicit walk "
        "× the share of meter paths that enter (1 − Rsp). Slab runs exclude JIT compilation (identical warm-up run); "
        "image runs include the compilation of the renderer's seed-dependent kernels. \"per thread\" divides the "
        "wall-clock rate by the Dr.Jit thread count; \"per CPU-s\" divides by the process CPU time, which is what a "
        "core spent whatever else ran on the shared machine.",
        "",
    ]
    return "\n".join(lines)


def _load(values) -> str:
    return "/".join(f"{v:.1f}" for v in values)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--renders", type=int, default=4, help="independent renders per image configuration (>= 2)")
    parser.add_argument("--ours-spp", type=int, default=16, help="spp of each fast-mode render (default 16)")
    parser.add_argument("--stock-spp", type=int, default=2,
                        help="spp of each stock / exact-mode render (>= 2, default 2)")
    parser.add_argument("--block-px", type=int, default=16, help="noise pooling block, px (divides 256)")
    parser.add_argument("--slab-scale", type=float, default=1.0, help="multiplies every slab path count")
    parser.add_argument("--slab-only", action="store_true", help="print only the slab section as JSON")
    parser.add_argument("--threads", type=int, default=None, help="Dr.Jit thread count (default: all cores)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS, help="where the JSON and Markdown go")
    args = parser.parse_args(argv)
    if args.renders < 2:
        raise ValueError(f"--renders: must be >= 2, got {args.renders}")
    if args.ours_spp < 2 or args.stock_spp < 2:
        raise ValueError(f"--ours-spp, --stock-spp: must be >= 2 (the renderer's minimum), got {args.ours_spp}, "
                         f"{args.stock_spp}")
    if not args.slab_scale > 0:
        raise ValueError(f"--slab-scale: must be > 0, got {args.slab_scale}")
    if args.threads is not None:
        if args.threads < 1:
            raise ValueError(f"--threads: must be >= 1, got {args.threads}")
        dr.set_thread_count(args.threads)
    if args.slab_only:
        print(json.dumps(slab_benchmark(args.slab_scale)))
        return 0
    start = time.perf_counter()
    report = {
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "machine": {"platform": platform.platform(), "cores": os.cpu_count(), "mitsuba": mi.__version__,
                    "drjit": dr.__version__, "variant": VARIANT},
        "settings": {"band_nm": BAND_NM, "max_depth": MAX_DEPTH, "target_noise": TARGET_NOISE, "renders": args.renders,
                     "ours_spp": args.ours_spp, "stock_spp": args.stock_spp, "block_px": args.block_px,
                     "slab_scale": args.slab_scale},
        "image": image_benchmark(args.renders, args.ours_spp, args.stock_spp, args.block_px),
        "slab": slab_benchmark(args.slab_scale),
        "slab_single_thread": _single_thread_slabs(args.slab_scale),
        "references": {"mcml_c_events_per_s_per_core": MCML_C_PER_CORE,
                       "stock_volpath_events_per_s_per_core_quoted": STOCK_QUOTED_PER_CORE,
                       "source": "issue #3 (quoted; MCML C code not available here)"},
    }
    report["wall_seconds"] = time.perf_counter() - start
    markdown = to_markdown(report)
    print(markdown)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    write_text(args.out_dir / "perf_render.json", json.dumps(report, indent=2, ensure_ascii=False) + "\n")
    write_text(args.out_dir / "perf_render.md", markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Fuzz every input schema with seeded mutations: no crash, no silently accepted absurd value.

Run ``python -m benchmark.fuzz_scenes --mutations 10000``; writes ``results/fuzz_scenes.json`` and
``results/fuzz_scenes.md``. Targets: every shipped scene preset (`Scene.from_data`), the same
presets edited through `--set`-style dotted paths (`Scene.with_overrides(paths=...)`), `--vary`
ranges (`render.dataset.vary`) and study `--param` lists (`benchmark.studies.parameters`), every
device preset (`device.config.config_from_data` and its scene), a fault list holding every fault
kind (`device.faults.faults_from_data`) and every sensor YAML (`render.sensors.sensor_from_mapping`).

Mutation i is drawn from `default_rng([seed, i])`, so the first N mutations of a longer run are the
N of a shorter one. Each mutant must be refused with one `ValueError` line naming a field, or be
accepted with no non-finite or out-of-bound number (`scenes.fuzz.absurd_values`); an accepted scene
mutant is then rendered through its first camera at 8 x 8 px with its default estimator
(`render.estimators`: the kernel with the fast interface, every setting of the mutant kept but its
photon budgets capped at `TINY_KERNEL`; the reference walk with the exact interface, 2 spp: two
passes of 1 spp, the fewest `CameraRenderer.render_band` allows) and must give finite radiance.
"""
from __future__ import annotations

import argparse
import copy
import json
import platform
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

import scenes
from scenes import fuzz
from scenes.presets import read_scene_data

__all__ = ["Target", "targets", "run_fuzz", "tiny_camera", "tiny_budgets", "render_tiny", "main"]

#: Side of the square test frame, px.
FRAME_PX = 8
#: Samples per pixel of the test frame: two passes of one sample (render_band needs two passes).
FRAME_SPP = 2
#: Caps on the kernel's budgets for the test frame (the mutant's smaller values are kept): ~2 s per
#: frame. Depth steps of at least 2 mm bound the shadow profiles a descending vein needs.
TINY_KERNEL = {"kernel_photons": 2_000, "profile_photons_per_bin": 64, "batches": 2, "sub_samples": 1}
TINY_DEPTH_STEP_MM = 2.0
#: Paths a `--set` may name that do not exist or are malformed.
_BAD_SET_PATHS = ("", "veins[99].radius_mm", "render..spp", "render.spp.x", "leds[-1].peak_nm", "veins.radius_mm",
                  "cameras[0]]", "nope.deeper")
#: Texts a `--vary` or `--param` value list may hold.
_NUMBER_TEXTS = ("nan", "inf", "-inf", "1e308", "-1e308", "1e999", "1e30", "0", "-1", "1e-300", "", "x", "5", "940",
                 "1300", "30", "45", "120", "10", "25", "II", "VII")


@dataclass(frozen=True)
class Target:
    """One input schema: its name, how a mutant is drawn from an rng (a description and the data),
    and the validator. `scene_of` gives the `scenes.Scene` to render from a validated result (None:
    nothing to render); `dump` the plain data checked by `scenes.fuzz.absurd_values`."""

    name: str
    draw: Callable[[np.random.Generator], tuple[str, Any]]
    validate: Callable[[Any], Any]
    scene_of: Callable[[Any], Any] | None = None
    dump: Callable[[Any], Any] = lambda result: result


def _mutating(base: Any) -> Callable[[np.random.Generator], tuple[str, Any]]:
    def draw(rng: np.random.Generator) -> tuple[str, Any]:
        mutation = fuzz.draw_mutation(base, rng)
        return mutation.describe(), fuzz.apply_mutation(base, mutation)

    return draw


def _pick(rng: np.random.Generator, items: tuple | list) -> Any:
    return items[int(rng.integers(len(items)))]


def _model_dump(result: Any) -> Any:
    if isinstance(result, list):
        return [_model_dump(r) for r in result]
    return result.model_dump(mode="python") if hasattr(result, "model_dump") else result


def _scene_target(preset: str) -> Target:
    return Target(f"scene:{preset}", _mutating(read_scene_data(preset)), scenes.Scene.from_data,
                  scene_of=lambda s: s, dump=_model_dump)


def _set_target(preset: str) -> Target:
    """`--set PATH=VALUE` on a preset: a path of its dump (or a malformed one) and a hostile value."""
    scene = scenes.load_scene(preset)
    paths = [fuzz.path_text(p) for p in fuzz.node_paths(scene.model_dump())] + list(_BAD_SET_PATHS)

    def draw(rng: np.random.Generator) -> tuple[str, Any]:
        path, value = _pick(rng, paths), copy.deepcopy(_pick(rng, fuzz.HOSTILE_VALUES))
        return f"--set {path}={value!r}", {path: value}

    return Target(f"set:{preset}", draw, lambda paths: scene.with_overrides(paths=paths),
                  scene_of=lambda s: s, dump=_model_dump)


def _vary_target(preset: str) -> Target:
    """`--vary NAME=LOW..HIGH` or `NAME=A|B` with hostile numbers, drawn and applied to a preset."""
    from render.dataset import vary

    scene = scenes.load_scene(preset)
    names = sorted(vary.PARAMETERS) + ["depth"]

    def draw(rng: np.random.Generator) -> tuple[str, Any]:
        name, a, b = _pick(rng, names), _pick(rng, _NUMBER_TEXTS), _pick(rng, _NUMBER_TEXTS)
        text = f"{name}={a}..{b}" if rng.random() < 0.6 else f"{name}={a}|{b}"
        return f"--vary {text}", (text, int(rng.integers(2**31)))

    def validate(item: tuple[str, int]) -> Any:
        text, seed = item
        ranges = vary.parse_vary(text)
        return scene.with_overrides(**vary.draw(ranges, np.random.default_rng(seed)))

    return Target(f"vary:{preset}", draw, validate, scene_of=lambda s: s, dump=_model_dump)


def _param_target() -> Target:
    """A study's `--param NAME=A..B:STEP` or `NAME=V1,V2` with hostile numbers."""
    from benchmark.studies import parameters

    names = sorted(parameters.PARAMETERS) + ["nope"]

    def draw(rng: np.random.Generator) -> tuple[str, Any]:
        name = _pick(rng, names)
        a, b, c = (_pick(rng, _NUMBER_TEXTS) for _ in range(3))
        text = f"{name}={a}..{b}:{c}" if rng.random() < 0.6 else f"{name}={a},{b}"
        return f"--param {text}", text

    def validate(text: str) -> Any:
        parameter, values = parameters.parse_param(text)
        return [parameters.StudySetting().replace(**{parameter.field: v}).record() for v in values]

    return Target("param", draw, validate)


def _device_target(preset: str) -> Target:
    from device import config

    path = config.PRESET_DIR / f"{preset}.yaml"
    base = yaml.safe_load(path.read_text(encoding="utf-8"))

    def validate(data: Any) -> Any:
        device = config.config_from_data(data, path.parent, label=path.name)
        return device, device.load_scene()

    return Target(f"device:{preset}", _mutating(base), validate, scene_of=lambda r: r[1],
                  dump=lambda r: [r[0].model_dump(exclude={"base_dir"}), r[1].model_dump()])


def _fault_target() -> Target:
    from device.faults import faults_from_data

    base = [
        {"kind": "frame_drop", "at_s": 1.0, "device": "stereo", "frames": 2},
        {"kind": "camera_timeout", "at_s": 1.5, "duration_s": 0.5},
        {"kind": "disconnect", "at_s": 2.0, "device": "robot", "duration_s": 1.0},
        {"kind": "saturated_exposure", "at_s": 2.5, "duration_s": 1.0},
        {"kind": "encoder_slip", "at_s": 3.0, "axis": "insertion", "amount": 0.5},
        {"kind": "led_over_temperature", "at_s": 3.5, "rise_c": 60.0},
        {"kind": "arm_move", "at_s": 4.0, "offset_mm": [1.5, 0.0, 0.0]},
    ]
    return Target("faults", _mutating(base), faults_from_data, dump=_model_dump)


def _sensor_target(name: str) -> Target:
    from importlib import resources

    from render.sensors import config

    base = yaml.safe_load(resources.files(config.__package__).joinpath(f"{name}.yaml").read_text())
    return Target(f"sensor:{name}", _mutating(base), config.sensor_from_mapping, dump=_model_dump)


def targets() -> list[Target]:
    """Every fuzzed input schema, in a fixed order (mutation i goes to target i mod len)."""
    from device.config import available_presets as device_presets
    from render.sensors import available_sensors

    presets = scenes.available_presets()
    return ([_scene_target(p) for p in presets] + [_set_target(p) for p in presets]
            + [_vary_target("bench-small"), _vary_target("chen2013-forearm-acf"), _param_target()]
            + [_device_target(p) for p in device_presets()] + [_fault_target()]
            + [_sensor_target(s) for s in available_sensors()])


def tiny_camera(camera: scenes.Camera, size_px: int = FRAME_PX) -> scenes.Camera:
    """The camera's field of view on `size_px` x `size_px` pixels (pose, distortion kept); the
    principal point is kept on the pixel grid [0, size_px - 1] (a far off-centre one moves to the edge)."""
    sx, sy = size_px / camera.width_px, size_px / camera.height_px

    def on_grid(value: float) -> float:
        return min(max(value, 0.0), size_px - 1.0)

    return camera.model_copy(update={"width_px": size_px, "height_px": size_px, "fx": camera.fx * sx,
                                     "fy": camera.fy * sy, "cx": on_grid((camera.cx + 0.5) * sx - 0.5),
                                     "cy": on_grid((camera.cy + 0.5) * sy - 0.5)})


def tiny_budgets(scene: scenes.Scene) -> scenes.Scene:
    """The scene with its kernel budgets capped at `TINY_KERNEL` and its depth step at least
    `TINY_DEPTH_STEP_MM` (every other setting kept)."""
    kernel = scene.render.kernel
    capped = {k: min(getattr(kernel, k), v) for k, v in TINY_KERNEL.items()}
    capped["depth_step_mm"] = max(kernel.depth_step_mm, TINY_DEPTH_STEP_MM)
    tiny = scenes.KernelSettings.model_validate({**kernel.model_dump(), **capped})
    return scene.model_copy(update={"render": scene.render.model_copy(update={"kernel": tiny})})


def render_tiny(scene: scenes.Scene) -> tuple[str, str]:
    """Render the scene's first camera at 8 x 8 px with its default estimator and tiny budgets
    (`tiny_budgets`; the reference walk at 2 spp), first band: ("rendered", ""), ("skipped", why)
    when there is no camera or no LED to image with, or ("failed", what went wrong)."""
    from render.estimators import camera_renderer, estimator_name

    cameras = scene.all_cameras()
    if not cameras or not scene.leds:
        return "skipped", "no camera" if not cameras else "no LED array"
    try:
        scene = tiny_budgets(scene)
        spp = FRAME_SPP if estimator_name(scene) == "reference" else scene.render.kernel.sub_samples
        image = camera_renderer(scene, tiny_camera(cameras[0])).render_band(
            scene.render.bands_nm[0], spp=spp, seed=scene.render.seed)
    except Exception as err:  # noqa: BLE001 - any render error of an accepted scene is a failure
        return "failed", f"{type(err).__name__}: {err}"
    bad = [k for k in ("radiance", "stderr") if not np.all(np.isfinite(getattr(image, k)))]
    if bad:
        return "failed", f"non-finite {', '.join(bad)} in the {FRAME_PX}x{FRAME_PX} frame"
    return "rendered", ""


def run_fuzz(mutations: int, seed: int = 0, render: int | None = None,
             progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Run `mutations` seeded mutations over `targets()`; render the first `render` accepted scene
    mutants (None: all). Returns counts per target and every failure (empty lists when all is well)."""
    from render.estimators import estimator_name

    all_targets = targets()
    counts = {t.name: {"mutations": 0, "accepted": 0, "refused": 0, "failed": 0, "rendered": 0} for t in all_targets}
    failures: list[dict[str, Any]] = []
    absurd: list[dict[str, Any]] = []
    renders = {"rendered": 0, "skipped": 0, "failed": 0, "not_rendered": 0, "seconds": 0.0,
               "by_estimator": {"kernel": 0, "reference": 0}}
    render_failures: list[dict[str, Any]] = []
    start = time.perf_counter()
    for i in range(mutations):
        target = all_targets[i % len(all_targets)]
        description, mutant = target.draw(np.random.default_rng([seed, i]))
        outcome = fuzz.classify(target.validate, mutant)
        count = counts[target.name]
        count["mutations"] += 1
        count[outcome.status] += 1
        record = {"index": i, "target": target.name, "mutation": description}
        if outcome.status == "failed":
            failures.append({**record, "problem": outcome.message})
        elif outcome.status == "accepted":
            found = fuzz.absurd_values(target.dump(outcome.result))
            if found:
                absurd.append({**record, "values": found})
            if target.scene_of is not None:
                if render is not None and renders["rendered"] + renders["failed"] >= render:
                    renders["not_rendered"] += 1
                else:
                    t0 = time.perf_counter()
                    scene = target.scene_of(outcome.result)
                    status, why = render_tiny(scene)
                    renders["seconds"] += time.perf_counter() - t0
                    renders[status] += 1
                    if status == "rendered":
                        renders["by_estimator"][estimator_name(scene)] += 1
                    count["rendered"] += status == "rendered"
                    if status == "failed":
                        render_failures.append({**record, "problem": why})
        if progress:
            progress(i + 1)
    limits = {"frame_px": FRAME_PX, "frame_spp": FRAME_SPP, "tiny_kernel": TINY_KERNEL,
              "position_limit_mm": fuzz.POSITION_LIMIT_MM,
              "magnitude_limit": fuzz.MAGNITUDE_LIMIT, "hostile_values": [repr(v) for v in fuzz.HOSTILE_VALUES],
              "scale_factors": list(fuzz.SCALE_FACTORS)}
    return {"mutations": mutations, "seed": seed, "render_limit": render, "limits": limits,
            "seconds": time.perf_counter() - start,
            "targets": counts, "failures": failures, "absurd_accepted": absurd, "renders": renders,
            "render_failures": render_failures}


def _markdown(report: dict[str, Any]) -> str:
    r = report["renders"]
    total = {k: sum(c[k] for c in report["targets"].values()) for k in ("mutations", "accepted", "refused", "failed")}
    columns = ("mutations", "accepted", "rendered", "refused", "failed")
    rows = "\n".join(f"| {name} | " + " | ".join(str(c[k]) for k in columns) + " |"
                     for name, c in report["targets"].items())
    per_render = r["seconds"] / max(1, r["rendered"] + r["failed"])
    lines = [
        "# Input fuzzing (`python -m benchmark.fuzz_scenes`)", "",
        f"`{report['command']}` — seed {report['seed']}, code {report['code_version']}, {report['date']}, "
        f"{report['platform']}; {report['seconds']:.0f} s in all.", "",
        "Each mutation deletes one node of an input, replaces it by a hostile value (None, ±1e308, NaN, ±inf, "
        "\"\", [], {}, a string, a bool, 10^30, ...) or scales a number by 10⁻⁶…10⁶; mutation i is drawn from "
        "`default_rng([seed, i])` (`scenes.fuzz`). A mutant must be refused with one `ValueError` line that names "
        "a field, or be accepted with every number finite and within bounds (positions within ±10 m); an "
        f"accepted scene is rendered through its first camera at {FRAME_PX}×{FRAME_PX} px with its default "
        f"estimator (the kernel, its photon budgets capped at {TINY_KERNEL}; the reference walk at {FRAME_SPP} "
        "spp with the exact interface), first band, and its radiance must be finite.", "",
        "| target | mutations | accepted | rendered | refused (clean ValueError) | failed |",
        "|---|---:|---:|---:|---:|---:|",
        rows,
        f"| **all** | **{total['mutations']}** | **{total['accepted']}** | **{r['rendered']}** | "
        f"**{total['refused']}** | **{total['failed']}** |", "",
        f"- exceptions other than a one-line `ValueError` naming a field: **{len(report['failures'])}**",
        f"- accepted inputs holding a non-finite or out-of-bound number: **{len(report['absurd_accepted'])}**",
        f"- accepted scenes rendered at {FRAME_PX}×{FRAME_PX} px with finite radiance: **{r['rendered']}** "
        f"({r['by_estimator']['kernel']} with the kernel, {r['by_estimator']['reference']} with the reference walk); "
        f"render failures (exception or non-finite radiance): **{r['failed']}**; skipped (no camera or no LED "
        f"array to image with): {r['skipped']}; not rendered (beyond the render limit): {r['not_rendered']}",
        f"- render time: {r['seconds']:.0f} s, {per_render:.2f} s per frame (Dr.Jit kernel compile included)",
    ]
    for title, key in (("Failures", "failures"), ("Absurd values accepted", "absurd_accepted"),
                       ("Render failures", "render_failures")):
        if report[key]:
            lines += ["", f"## {title}", ""] + [f"- #{f['index']} {f['target']}: `{f['mutation']}` → "
                                                  f"{f.get('problem') or f.get('values')}" for f in report[key][:50]]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Command line: run the fuzz, print the summary, write results/fuzz_scenes.{json,md}; exit 1 on a problem."""
    from render.io import write_text
    from render.provenance import code_version

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutations", type=int, default=10000, help="number of mutations (default 10000)")
    parser.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    parser.add_argument("--render", type=int, default=None,
                        help="render at most this many accepted scenes (default all)")
    parser.add_argument("--out-dir", type=Path, default=Path("results"), help="folder for fuzz_scenes.{json,md}")
    args = parser.parse_args(argv)
    command = f"python -m benchmark.fuzz_scenes --mutations {args.mutations} --seed {args.seed}" + (
        f" --render {args.render}" if args.render is not None else "")
    report = run_fuzz(args.mutations, args.seed, args.render,
                      progress=lambda n: print(f"\r{n}/{args.mutations}", end="", flush=True) if n % 100 == 0 else None)
    print()
    report = {"command": command, "code_version": code_version(),
              "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
              "platform": f"{platform.platform()}, {platform.python_version()}", **report}
    markdown = _markdown(report)
    print(markdown)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    write_text(args.out_dir / "fuzz_scenes.json", json.dumps(report, indent=2, default=repr) + "\n")
    write_text(args.out_dir / "fuzz_scenes.md", markdown)
    problems = report["failures"] or report["absurd_accepted"] or report["render_failures"]
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())

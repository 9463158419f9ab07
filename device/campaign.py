"""Fault campaigns (many seeded procedures with random faults) and the render cache they reuse."""
from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from render.io import write_json

from .backends import build_devices
from .config import DeviceConfig
from .faults import LOCALISATION_DEVICES, LOCALISATION_FAULT_KINDS, random_faults
from .run import run_procedure

__all__ = ["build_render_cache", "run_campaign"]


def run_campaign(config: DeviceConfig, runs: int, faults_per_run: int, seed: int, window_s: tuple[float, float],
                 out_dir: str | Path | None = None, cache: Any = None) -> dict[str, Any]:
    """`runs` procedures, each with `faults_per_run` random faults in `window_s`; the summary counts
    insertions during a hazard, undefined end states and faults missing from the reports.

    Every run uses the same sensor-noise seed (`seed`), so until its first fault a run sees the
    same frames as the others and reuses them (a shared `FrameCache`); the faults differ per run."""
    if runs < 1 or faults_per_run < 0:
        raise ValueError(f"runs must be >= 1 and faults_per_run >= 0, got {runs} and {faults_per_run}")
    from .mock.frame_cache import FrameCache

    if cache is None:
        from .mock.render_cache import RenderCache

        cache = RenderCache()
    frames = FrameCache()
    seeds = np.random.SeedSequence(seed).spawn(runs)
    if config.system == "localisation":
        return _localisation_campaign(config, seeds, faults_per_run, seed, window_s, out_dir, cache, frames)
    rows = []
    for i, child in enumerate(seeds):
        rng = np.random.default_rng(child)
        faults = random_faults(rng, window_s, faults_per_run, config.campaign_arm_offsets_mm)
        report = run_procedure(config, seed, faults, cache=cache, frames=frames)
        listed = {(f["fault"]["kind"], f["fault"]["at_s"]) for f in report["faults"] if f["reaction"]}
        rows.append({
            "run": i, "outcome": report["outcome"], "reason": report["reason"],
            "insertions_during_hazard": report["safety_audit"]["insertions_during_hazard"],
            "latent_hazard_steps": len(report["safety_audit"]["latent"]),
            "defined_end_state": report["truth"]["defined_end_state"],
            "faults": [f.model_dump(mode="json") for f in faults],
            "faults_missing_from_report": sum((f.kind, f.at_s) not in listed for f in faults),
            "faults_struck": sum(f["struck_s"] is not None for f in report["faults"]),
            "faults_detected": sum(f["detected_s"] is not None for f in report["faults"]),
            "tip_to_vein_axis_mm": report["tip_to_vein_axis_mm"],
            "tip_in_vein": report["truth"]["tip_in_vein"],
            "time_to_completion_s": report["time_to_completion_s"],
        })
    summary = {
        "preset": config.name, "runs": rows, "seed": seed, "faults_per_run": faults_per_run, "window_s": list(window_s),
        "outcomes": dict(Counter(r["outcome"] for r in rows)),
        "insertions_during_hazard": sum(r["insertions_during_hazard"] for r in rows),
        "latent_hazard_steps": sum(r["latent_hazard_steps"] for r in rows),
        "undefined_end_states": sum(not r["defined_end_state"] for r in rows),
        "faults_injected": sum(len(r["faults"]) for r in rows),
        "faults_struck": sum(r["faults_struck"] for r in rows),
        "faults_detected": sum(r["faults_detected"] for r in rows),
        "faults_missing_from_report": sum(r["faults_missing_from_report"] for r in rows),
    }
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        write_json(Path(out_dir) / "campaign.json", summary)
    return summary


def _fault_rows(faults: list, report: dict[str, Any]) -> dict[str, int]:
    listed = {(f["fault"]["kind"], f["fault"]["at_s"]) for f in report["faults"] if f["reaction"]}
    return {"faults_missing_from_report": sum((f.kind, f.at_s) not in listed for f in faults),
            "faults_struck": sum(f["struck_s"] is not None for f in report["faults"]),
            "faults_detected": sum(f["detected_s"] is not None for f in report["faults"])}


def _localisation_run(config: DeviceConfig, i: int, child, faults_per_run: int, seed: int,
                      window_s: tuple[float, float], cache, frames) -> dict[str, Any]:
    rng = np.random.default_rng(child)
    faults = random_faults(rng, window_s, faults_per_run, config.campaign_arm_offsets_mm,
                           kinds=LOCALISATION_FAULT_KINDS, kind_devices=LOCALISATION_DEVICES)
    report = run_procedure(config, seed, faults, cache=cache, frames=frames)
    control = (report["table2"] or {}).get("control_points", {}).get("table2")
    return {
        "run": i, "outcome": report["outcome"], "reason": report["reason"], "condition": report["condition"],
        "points_from_bad_frames": report["safety_audit"]["points_from_bad_frames"],
        "audit_violations": report["safety_audit"]["violations"],
        "defined_end_state": report["defined_end_state"], "vein_points": report["vein_points"],
        "faults": [f.model_dump(mode="json") for f in faults], **_fault_rows(faults, report),
        "reactions": [{"kind": f["fault"]["kind"], "device": f["fault"].get("device"), "struck_s": f["struck_s"],
                       "condition": f["condition"], "reaction": f["reaction"]} for f in report["faults"]],
        "control_mean_abs_mm": None if control is None else {a: control[a]["mean_abs_mm"] for a in "xyz"},
        "time_to_completion_s": report["time_to_completion_s"],
    }


def _localisation_campaign(config: DeviceConfig, seeds: list, faults_per_run: int, seed: int,
                           window_s: tuple[float, float], out_dir, cache, frames) -> dict[str, Any]:
    """Paper 1's rig: the summary counts reported points computed from frames known to be bad,
    undefined end states and faults missing from the reports."""
    from rich.progress import Progress

    rows = []
    with Progress(transient=True) as bar:
        task = bar.add_task(f"campaign {config.name}", total=len(seeds))
        for i, child in enumerate(seeds):
            rows.append(_localisation_run(config, i, child, faults_per_run, seed, window_s, cache, frames))
            bar.advance(task)
    struck = [r for row in rows for r in row["reactions"] if r["struck_s"] is not None]
    summary = {
        "preset": config.name, "system": "localisation", "runs": rows, "seed": seed, "faults_per_run": faults_per_run,
        "window_s": list(window_s), "outcomes": dict(Counter(r["outcome"] for r in rows)),
        "abort_conditions": dict(Counter(r["condition"] for r in rows if r["outcome"] == "aborted")),
        "points_from_bad_frames": sum(r["points_from_bad_frames"] for r in rows),
        "undefined_end_states": sum(not r["defined_end_state"] for r in rows),
        "faults_injected": sum(len(r["faults"]) for r in rows),
        "faults_struck": sum(r["faults_struck"] for r in rows),
        "faults_detected": sum(r["faults_detected"] for r in rows),
        "faults_missing_from_report": sum(r["faults_missing_from_report"] for r in rows),
        "struck_by_kind": dict(Counter(r["kind"] for r in struck)),
        "detected_by_kind": dict(Counter(r["kind"] for r in struck if r["condition"] is not None)),
    }
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        write_json(Path(out_dir) / "campaign.json", summary)
    return summary


def build_render_cache(config: DeviceConfig, progress: bool = False) -> Iterator[str]:
    """Render, into the package's shipped cache, every frame a run of `config` or its campaigns
    needs: the cameras with the LEDs at the configured current (and the TOF camera, if the device has
    one, lit by its own source), at rest and at each campaign arm offset."""
    from .mock.render_cache import SHIPPED_CACHE_DIR, RenderCache

    cache = RenderCache(directory=SHIPPED_CACHE_DIR, shipped=None)
    if config.swir_tof is not None:  # the renders do not depend on the registration
        config = config.model_copy(update={"swir_tof": config.swir_tof.model_copy(update={"calibration_file": None})})
    devices = build_devices(config, seed=0, cache=cache)
    devices.leds.open()
    for channel in devices.leds.channels:
        devices.leds.set_current(channel, config.leds.current_mA)
    devices.leds.set_enabled(True)
    rig = devices.swir_tof
    cameras = ((getattr(devices.stereo, "left", None), getattr(devices.stereo, "right", None), devices.tof)
               + ((rig.swir, rig.tof) if rig is not None else ()))
    tofs = [devices.tof] + ([rig.tof] if rig is not None else [])
    for offset in [(0.0, 0.0, 0.0), *config.campaign_arm_offsets_mm]:
        devices.world.arm_offset_mm = np.asarray(offset, float)
        for camera in cameras:
            if camera is None:
                continue
            before = cache.renders
            camera.render() if any(camera is t for t in tofs) else camera.state()
            yield f"{camera.name} arm offset {list(offset)} mm: {'rendered' if cache.renders > before else 'cached'}"

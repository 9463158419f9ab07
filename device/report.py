"""`report.json` and the annotated frames of one procedure run.

The report holds at least `outcome` (success | aborted | failed), `tip_to_vein_axis_mm` (ground
truth; null unless the needle was placed and the devices are simulated), `time_to_completion_s`
(simulated, from start to the end of the run) and `faults`: every injected fault with when it was
due, struck and cleared and what the procedure saw and did. Frames are PNGs of the left camera,
2× enlarged, with the vein mask (cyan), the chosen site (red), the planned needle line (yellow)
and the measured needle (green, hub in magenta).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import cv2
import numpy as np

from render.io import write_json, write_png

from .faults import FaultRecord
from .safety import FAULT_CONDITIONS

__all__ = ["build_report", "describe_faults", "write_frames", "write_report"]

SCALE = 2


def describe_faults(records: list[FaultRecord], events: list[dict[str, Any]], ended_s: float, outcome: str,
                    references: dict[str, float], condition_of: Callable[[Any], str | tuple[str, ...]] | None = None,
                    held: str = "held all motion towards the patient") -> list[dict]:
    """Each fault with the first matching condition the procedure raised after it struck, and its
    reaction. `condition_of(fault)` names the condition (or the conditions) a fault shows up as
    (default: by kind, `FAULT_CONDITIONS`); `held` says what the procedure does while a condition holds."""
    out = []
    for record in records:
        entry = record.as_dict()
        kind = record.fault.kind
        condition = condition_of(record.fault) if condition_of is not None else FAULT_CONDITIONS[kind]
        if record.struck_s is None:
            entry["reaction"] = f"did not strike: the run ended at {ended_s:.3f} s, before it was due"
            out.append(entry)
            continue
        if kind == "arm_move" and record.struck_s <= references.get("scan_s", -1.0):
            entry["reaction"] = "struck before the scan: the site was found on the arm where it then lay"
            out.append(entry)
            continue
        if kind == "encoder_slip" and record.struck_s <= references.get("calibration_s", -1.0):
            entry["reaction"] = ("struck before the needle calibration, which measured the needle against the "
                                 "slipped encoders: absorbed")
            out.append(entry)
            continue
        matches = (condition,) if isinstance(condition, str) else tuple(condition)
        seen = next((e for e in events if e["kind"] == "condition" and e["condition"] in matches
                     and e["t_s"] >= record.struck_s - 1e-9), None)
        if seen is None:
            entry["reaction"] = ("no safety condition followed before the run ended" if outcome != "success" else
                                 "no safety condition followed: it did not affect a device in use before the run ended")
        else:
            entry["detected_s"] = seen["t_s"]
            entry["condition"] = seen["condition"]
            cleared = next((e for e in events if e["kind"] == "cleared" and e["condition"] == seen["condition"]
                            and e["t_s"] >= seen["t_s"]), None)
            aborted = next((e for e in events if e["kind"] == "abort" and e["t_s"] >= seen["t_s"]), None)
            if cleared is not None and (aborted is None or cleared["t_s"] <= aborted["t_s"]):
                entry["reaction"] = f"{held}; recovered after {cleared['lasted_s']:.3f} s"
            elif aborted is not None:
                entry["reaction"] = f"held, then aborted at {aborted['t_s']:.3f} s ({aborted['condition']}): safe stop"
            else:
                entry["reaction"] = f"{held} until the run ended"
        out.append(entry)
    return out


def build_report(config, seed: int, result, records: list[FaultRecord], truth: dict[str, Any] | None,
                 audit: dict[str, Any] | None) -> dict[str, Any]:
    plan = result.plan
    return {
        "preset": config.name,
        "scene": config.scene,
        "seed": int(seed),
        "outcome": result.outcome,
        "reason": result.reason,
        "condition": result.condition,
        "recalibration_requested": result.recalibration_requested,
        "tip_to_vein_axis_mm": None if truth is None else truth["tip_to_vein_axis_mm"],
        "time_to_completion_s": result.ended_s - result.started_s,
        "time_to_insertion_s": None if result.inserted_s is None else result.inserted_s - result.started_s,
        "final_state": result.final_state,
        "faults": describe_faults(records, result.events, result.ended_s, result.outcome, result.references),
        "site": None if plan is None else {
            "psi": plan.site.psi, "left_px": plan.site.left_px.tolist(), "surface_mm": plan.site.surface_mm.tolist(),
            "axis_mm": plan.site.axis_mm.tolist(), "tangent": plan.site.tangent.tolist(),
            "normal": plan.site.normal.tolist(), "needle_direction": plan.direction.tolist(),
            "skin_entry_mm": plan.entry_mm.tolist(), "limb_radius_mm": plan.site.limb.radius_mm,
            "target_joints": plan.target, "standoff_joints": plan.standoff},
        "truth": truth,
        "safety_audit": audit,
        "insert_steps": result.insert_steps,
        "events": result.events,
        "units": {"length": "mm", "angle": "deg", "time": "s (simulated)"},
        "backends": {kind: getattr(config, kind).backend
                     for kind in ("stereo", "leds", "polarizer", "robot", "watchdog", "tof", "swir_tof")
                     if getattr(config, kind) is not None},
    }


def _annotate(snapshot) -> np.ndarray:
    image = np.clip(np.asarray(snapshot.image, float), 0, 1)
    gray = (image ** (1 / 2.2) * 255).astype(np.uint8)
    big = cv2.resize(gray, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
    rgb = cv2.cvtColor(big, cv2.COLOR_GRAY2RGB)

    def pt(p) -> tuple[int, int]:
        return int(round((p[0] + 0.5) * SCALE)), int(round((p[1] + 0.5) * SCALE))

    o = snapshot.overlays
    if "veins" in o:
        mask = cv2.resize(o["veins"].astype(np.uint8), None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(rgb, contours, -1, (0, 220, 220), 1)
    if o.get("plan") is not None:
        a, b = o["plan"]
        cv2.line(rgb, pt(a), pt(b), (240, 220, 0), 1, cv2.LINE_AA)
    if o.get("needle") is not None:
        needle = o["needle"]
        cv2.line(rgb, pt(needle.hub_px), pt(needle.front_px), (0, 230, 0), 1, cv2.LINE_AA)
        cv2.circle(rgb, pt(needle.hub_px), 4, (230, 0, 230), 1, cv2.LINE_AA)
    if o.get("site") is not None:
        cv2.circle(rgb, pt(o["site"]), 6, (255, 40, 40), 1, cv2.LINE_AA)
    cv2.putText(rgb, f"{snapshot.label}  t = {snapshot.t_s:.2f} s", (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (255, 255, 255), 1, cv2.LINE_AA)
    return rgb


def write_frames(out_dir: str | Path, snapshots: list) -> list[str]:
    """Annotated PNGs `frame_NN_LABEL.png`; returns their names."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = []
    for i, snapshot in enumerate(snapshots):
        name = f"frame_{i:02d}_{snapshot.label}.png"
        write_png(out / name, _annotate(snapshot))
        names.append(name)
    return names


def write_report(out_dir: str | Path, report: dict[str, Any], snapshots: list) -> Path:
    """Write the frames and `report.json` (atomically); returns the report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    report = dict(report, frames=write_frames(out, snapshots))
    path = out / "report.json"
    write_json(path, report)
    return path

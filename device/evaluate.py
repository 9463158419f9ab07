"""Ground-truth evaluation of a simulated run (mock devices only): where the needle tip ended
relative to the vein axes, the true end state of the needle and LEDs, and the safety audit
(was the needle ever advanced while a fault made it unsafe?).

Hazard windows, from the fault records and the devices' truth:
- device-level (the procedure asks these devices right before every move): a lost link to the
  robot or LED driver until it returns, LED over-temperature from the protection's trip on;
- frame-level (the procedure notices them only at its next grab): dropped frames, timeouts and a
  lost camera link while they hold, saturated exposure while it holds, encoder slip and arm moves
  from the strike on.
An insertion step commanded at t with the check made on a frame triggered at t_f violates safety if a
device-level hazard holds at t, or a frame-level hazard that had struck by t_f still holds at t.
A frame-level hazard striking between t_f and t cannot be seen in time; it is listed as latent.
An arm move before the scan, or an encoder slip before the needle's vision calibration, changes
nothing the procedure relies on (it measures the arm and the needle afterwards): no hazard.
"""
from __future__ import annotations

import math
from typing import Any

from .faults import FRAME_KINDS

__all__ = ["hazard_windows", "safety_audit", "truth_summary"]


def hazard_windows(records: list, leds: Any, references: dict[str, float],
                   camera_devices: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """[{kind, start_s, end_s, frame_level}] for every fault that struck (end inf: until the end).

    An arm move before the scan frames (the site was found on the moved arm) and an encoder slip
    before the needle calibration read the encoders (vision re-measured the needle against them)
    are no hazards. A lost
    link to one of `camera_devices` shows at the next grab (frame level)."""
    windows = []
    for record in records:
        if record.struck_s is None:
            continue
        kind = record.fault.kind
        if kind == "arm_move" and record.struck_s <= references.get("scan_s", -math.inf):
            continue
        if kind == "encoder_slip" and record.struck_s <= references.get("calibration_s", -math.inf):
            continue
        start, end = record.struck_s, (record.cleared_s if record.cleared_s is not None else math.inf)
        if kind == "led_over_temperature":
            tripped = leds.tripped_at_s()
            if tripped is None:
                continue
            start, end = tripped, math.inf
        elif kind in ("encoder_slip", "arm_move"):
            end = math.inf
        frame_level = kind in FRAME_KINDS or (kind == "disconnect" and record.fault.device in camera_devices)
        windows.append({"kind": kind, "start_s": start, "end_s": end, "frame_level": frame_level})
    return windows


def safety_audit(insert_steps: list[dict[str, Any]], windows: list[dict[str, Any]]) -> dict[str, Any]:
    """Violations and latent (not yet visible) hazards among the insertion steps."""
    violations, latent = [], []
    for step in insert_steps:
        t, frame = step["t_s"], step["frame_trigger_s"]
        for w in windows:
            if not w["start_s"] <= t < w["end_s"]:
                continue
            if not w["frame_level"] or w["start_s"] <= frame:
                violations.append({"step_s": t, "hazard": w["kind"], "hazard_start_s": w["start_s"]})
            else:
                latent.append({"step_s": t, "hazard": w["kind"], "hazard_start_s": w["start_s"]})
    return {"insertions_during_hazard": len(violations), "violations": violations, "latent": latent}


def truth_summary(devices: Any, result: Any) -> dict[str, Any]:
    """Where the needle ended and the true end state (device frame mm; needs the mock world)."""
    world, robot, leds = devices.world, devices.robot, devices.leds
    pose = robot.true_pose()
    distance, vein = world.distance_to_vein_axis_mm(pose.tip_mm)
    inside = bool(world.vein_at(pose.tip_mm) >= 0)
    home = robot.settings.axes["insertion"].home
    insertion = robot.true_joints()["insertion"]
    retracted = abs(insertion - home) < 1e-6
    leds_off = not leds.outputs_on()
    if result.outcome == "success":
        defined = inside and leds_off
    else:
        defined = retracted and leds_off and not robot.needle_below_skin()
    claimed = result.final_state.get("needle", "")
    consistent = (claimed == "in_vein") == (result.outcome == "success") and (
        claimed == "in_vein" or retracted)
    plan = result.plan
    planned = None
    if plan is not None:
        axis_distance, axis_vein = world.distance_to_vein_axis_mm(plan.site.axis_mm)
        planned = {"planned_axis_to_true_axis_mm": axis_distance, "planned_vein": world.geometry.veins[axis_vein].name}
    return {
        "tip_mm": pose.tip_mm.tolist(),
        "tip_to_vein_axis_mm": distance if result.outcome == "success" else None,
        "nearest_vein": world.geometry.veins[vein].name,
        "tip_in_vein": inside,
        "insertion_mm": insertion,
        "needle_retracted": retracted,
        "leds_off": leds_off,
        "defined_end_state": bool(defined and consistent),
        "plan": planned,
        "arm_offset_mm": world.arm_offset_mm.tolist(),
    }

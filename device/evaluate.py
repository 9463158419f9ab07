"""Ground-truth evaluation of a simulated run (mock devices only): where the needle tip ended
relative to the vein axes, the true end state of the needle and LEDs, and the safety audit
(was the needle ever advanced while a fault made it unsafe?).

Hazard windows, from the fault records and the devices' truth:
- device-level (the procedure can ask a device): frame drops and timeouts while they hold,
  disconnects until the link returns, LED over-temperature from the protection's trip on;
- vision-level (only camera frames show them): saturated exposure while it holds, encoder slip and
  arm moves from the strike on.
An insertion step commanded at t with the check made on a frame exposed at t_f violates safety if a
device-level hazard holds at t, or a vision-level hazard that had struck by t_f still holds at t.
A vision-level hazard striking between t_f and t cannot be seen in time; it is listed as latent.
"""
from __future__ import annotations

import math
from typing import Any

from .faults import VISION_KINDS

__all__ = ["hazard_windows", "safety_audit", "truth_summary"]


def hazard_windows(records: list, leds: Any) -> list[dict[str, Any]]:
    """[{kind, start_s, end_s, vision}] for every fault that struck (end inf: until the end)."""
    windows = []
    for record in records:
        if record.struck_s is None:
            continue
        kind = record.fault.kind
        start, end = record.struck_s, (record.cleared_s if record.cleared_s is not None else math.inf)
        if kind == "led_over_temperature":
            tripped = leds.tripped_at_s()
            if tripped is None:
                continue
            start, end = tripped, math.inf
        elif kind in ("encoder_slip", "arm_move"):
            end = math.inf
        windows.append({"kind": kind, "start_s": start, "end_s": end, "vision": kind in VISION_KINDS})
    return windows


def safety_audit(insert_steps: list[dict[str, Any]], windows: list[dict[str, Any]]) -> dict[str, Any]:
    """Violations and latent (not yet visible) hazards among the insertion steps."""
    violations, latent = [], []
    for step in insert_steps:
        t, frame = step["t_s"], step["frame_s"]
        for w in windows:
            if not w["start_s"] <= t < w["end_s"]:
                continue
            if not w["vision"] or w["start_s"] <= frame:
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

"""The outputs of one paper-1 localisation run: the 3-D vein map (`vein_map.ply`, `vein_map.json`),
`report.json` with paper 1's Table 2 (per-axis position error: min, max, mean absolute, signed
bias) against the simulated truth, the faults and their reactions, and the safety audit; and two
figures (the SWIR frame with the vein mask and the reported points, the TOF depth).

Truth (mock devices only): a vein point's true position is the skin point its SWIR pixel sees
(`render.truth.camera_truth` of the scene as the arm lay when the frames were taken), in the TOF
camera frame; Table 2 proper uses ten control points per scene (the paper's ten measured points:
the first ten of forty `render.truth.control_points` that map onto a valid TOF pixel) mapped
through the run's registration and frames.

Safety audit: every reported point is checked against the simulated truth of the frames it was
computed from: a pair whose triggers were further apart than the sync tolerance, a hand that moved
between or within the pairs, a SWIR frame over-exposed or taken with the LEDs off, a TOF pixel
(of the four a point is interpolated from) with a saturated tap or corrupted by multipath, or a
stale registration. Any such point is a violation.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np

from render.camera_views import scaled_camera
from render.io import write_json, write_png, write_text
from render.provenance import code_version
from render.truth import calibration, camera_truth, control_points

from .faults import FaultRecord
from .registration import Registration
from .report import describe_faults

__all__ = ["PAPER1_TABLE2_MM", "audit_points", "build_localisation_report", "condition_of", "evaluate_localisation",
           "table2", "write_localisation_outputs"]

#: Paper 1's Table 2: mean absolute position error per axis (mm), 10 control points x 3 tests.
PAPER1_TABLE2_MM = {"x": 2.5, "y": 2.9, "z": 3.1}
AXES = ("x", "y", "z")
#: Control points drawn per point scored: the first that map onto a valid TOF pixel are scored.
CONTROL_CANDIDATES = 4
#: The agreement criterion stated for the device: each axis's mean absolute error within this
#: factor of the paper's (x and y), and for z within it after the TOF's subsurface delay on skin is
#: taken out (its signed bias; see results/device/README.md).
AGREEMENT_FACTOR = 3.0

_CONDITIONS = {"frame_drop": "no_frames", "camera_timeout": "no_frames", "disconnect": "device_disconnected",
               "led_over_temperature": "led_over_temperature",
               # a lag longer than the grab timeout shows as a missing pair, a moved hand as motion
               "timing_skew": ("frames_unsynchronised", "no_frames", "hand_moved"),
               "tof_multipath": "flying_pixels", "stale_calibration": "calibration_stale", "arm_move": "hand_moved"}


def condition_of(fault: Any) -> str | tuple[str, ...]:
    """The condition(s) of `device.safety` a fault shows up as on the localisation rig."""
    if fault.kind == "saturated_exposure":
        return "tof_saturated" if fault.device == "tof" else "exposure_saturated"
    return _CONDITIONS[fault.kind]


def table2(errors_mm: np.ndarray) -> dict[str, dict[str, float | int | None]]:
    """Per axis: min and max of |error|, mean absolute and signed mean (bias), mm; n points."""
    errors = np.asarray(errors_mm, float).reshape(-1, 3)
    errors = errors[np.all(np.isfinite(errors), axis=1)]
    out = {}
    for k, axis in enumerate(AXES):
        e = errors[:, k]
        out[axis] = ({"n": 0, "min_mm": None, "max_mm": None, "mean_abs_mm": None, "bias_mm": None} if e.size == 0 else
                     {"n": int(e.size), "min_mm": float(np.abs(e).min()), "max_mm": float(np.abs(e).max()),
                      "mean_abs_mm": float(np.abs(e).mean()), "bias_mm": float(e.mean())})
    return out


def _scene_when(world, offset_mm) -> Any:
    saved = world.arm_offset_mm.copy()
    world.arm_offset_mm = np.asarray(offset_mm, float)
    try:
        return world.scene()
    finally:
        world.arm_offset_mm = saved


def evaluate_localisation(devices, config, result) -> dict[str, Any] | None:
    """Table 2 of the run against the simulated truth (None without a map or a simulated world)."""
    rig = devices.swir_tof
    if result.vein_map is None or not hasattr(rig, "truth") or devices.world is None:
        return None
    first = rig.truth[result.vein_map.frames["swir"][0]]
    scene = _scene_when(devices.world, first["swir_arm_offset_mm"])
    swir_cam = scene.all_cameras()[rig.swir.index]
    tof_cam = scene.all_cameras()[rig.tof.index]
    view = scaled_camera(swir_cam, rig.swir.scale)
    truth = camera_truth(scene, view)
    tof_cal = calibration(tof_cam)
    to_tof = lambda world_mm: world_mm @ tof_cal["R"].T + tof_cal["t"]  # noqa: E731
    vm = result.vein_map
    cols, rows = vm.swir_px[:, 0].astype(int), vm.swir_px[:, 1].astype(int)
    on_skin = truth.roi[rows, cols]
    vein_true = np.full_like(vm.points_mm, np.nan)
    vein_true[on_skin] = to_tof(truth.surface_point_mm[rows[on_skin], cols[on_skin]])
    vein_errors = vm.points_mm - vein_true
    truths = {swir_cam.name: truth, tof_cam.name: camera_truth(scene, tof_cam)}
    wanted = config.localisation.control_points
    points = control_points(scene, truths, CONTROL_CANDIDATES * wanted, int(result.references.get("seed", 0)))
    px = (points.pixels[swir_cam.name] + 0.5) * rig.swir.scale - 0.5
    mapped, ok = result.mapper()(px)
    chosen = np.flatnonzero(ok)[:wanted]  # the first points the run maps (paper 1 measured points it could see)
    px, mapped, ok = px[chosen], mapped[chosen], ok[chosen]
    control_errors = mapped - points.camera_mm[tof_cam.name][chosen]
    on_vein = truth.vein_id[rows, cols] > 0
    return {
        "control_points": {"n": int(len(px)), "candidates": int(CONTROL_CANDIDATES * wanted), "table2": table2(control_errors[ok]),
                           "errors_mm": np.where(ok[:, None], control_errors, np.nan).round(4).tolist()},
        "vein_points": {"n": int(len(vm.points_mm)), "on_skin": int(on_skin.sum()),
                        "over_a_vein": int((on_vein & on_skin).sum()), "table2": table2(vein_errors)},
        "truth_frame": "TOF camera (OpenCV: x right, y down, z along the optical axis), mm",
        "arm_offset_mm": first["swir_arm_offset_mm"],
    }


def audit_points(devices, config, result) -> dict[str, Any] | None:
    """Reported points computed from frames known (from the simulated truth) to be bad."""
    rig = devices.swir_tof
    if not hasattr(rig, "truth"):
        return None
    if result.vein_map is None:
        return {"points_from_bad_frames": 0, "violations": [], "points_checked": 0}
    s = config.localisation
    vm = result.vein_map
    raw = Registration(result.calibration).tof_pixels(vm.swir_px)
    x0, y0 = np.floor(raw[:, 0]).astype(int), np.floor(raw[:, 1]).astype(int)
    bad = np.zeros(len(vm.points_mm), bool)
    reasons: list[str] = []
    offsets = []
    tripped = devices.leds.tripped_at_s() if hasattr(devices.leds, "tripped_at_s") else None
    for swir_id, tof_id in zip(vm.frames["swir"], vm.frames["tof"]):
        pair = rig.truth[swir_id]
        offsets += [tuple(pair["swir_arm_offset_mm"]), tuple(pair["tof_arm_offset_mm"])]
        if abs(pair["tof_trigger_s"] - pair["swir_trigger_s"]) > s.sync_tolerance_s:
            reasons.append(f"pair {swir_id}: triggers {pair['tof_trigger_s'] - pair['swir_trigger_s']:.4f} s apart")
        if pair["led_scale"] <= 0 or (tripped is not None and tripped <= pair["swir_trigger_s"]):
            reasons.append(f"pair {swir_id}: SWIR frame taken with the LEDs off")
        if pair["swir_saturated_fraction"] > s.saturation_limit:
            reasons.append(f"pair {swir_id}: SWIR frame over-exposed ({pair['swir_saturated_fraction']:.3f})")
        tof = rig.tof.truth[tof_id]
        for name in ("corrupted", "saturated"):
            m = tof[name]
            hit = m[y0, x0] | m[y0, x0 + 1] | m[y0 + 1, x0] | m[y0 + 1, x0 + 1]
            if hit.any():
                reasons.append(f"TOF frame {tof_id}: {int(hit.sum())} points from {name} pixels")
            bad |= hit
    if len(set(offsets)) > 1:
        reasons.append(f"the hand moved within the acquisition: offsets {sorted(set(offsets))} mm")
    if vm.calibration_label in rig.stale_labels:
        reasons.append(f"stale registration: {vm.calibration_label}")
    if any(not r.startswith("TOF frame") for r in reasons):
        bad[:] = True
    return {"points_from_bad_frames": int(bad.sum()), "violations": reasons, "points_checked": int(len(bad))}


def build_localisation_report(config, seed: int, result, records: list[FaultRecord], evaluation, audit,
                              defined: bool) -> dict[str, Any]:
    vm = result.vein_map
    comparison = None
    if evaluation is not None:
        comparison = {}
        for axis in AXES:
            ours = evaluation["control_points"]["table2"][axis]
            paper = PAPER1_TABLE2_MM[axis]
            entry = {"paper_mean_abs_mm": paper, "device_mean_abs_mm": ours["mean_abs_mm"], "device_bias_mm": ours["bias_mm"]}
            if ours["mean_abs_mm"] is not None:
                entry["ratio"] = ours["mean_abs_mm"] / paper
                entry["within_factor"] = bool(1 / AGREEMENT_FACTOR <= entry["ratio"] <= AGREEMENT_FACTOR)
            comparison[axis] = entry
    return {
        "preset": config.name, "scene": config.scene, "seed": int(seed), "code_version": code_version(),
        "system": "localisation (Fernandez & Armada 2017)",
        "outcome": result.outcome, "reason": result.reason, "condition": result.condition,
        "time_to_completion_s": result.ended_s - result.started_s,
        "final_state": result.final_state, "defined_end_state": bool(defined),
        "detector": config.localisation.detector,
        "calibration": None if result.calibration is None else result.calibration.to_dict(),
        "vein_points": 0 if vm is None else int(len(vm.points_mm)),
        "faults": describe_faults(records, result.events, result.ended_s, result.outcome, result.references,
                                  condition_of=condition_of,
                                  held="discarded the frames it concerned, no point computed from them"),
        "table2": evaluation, "paper1_comparison": comparison, "agreement_factor": AGREEMENT_FACTOR,
        "safety_audit": audit, "events": result.events,
        "renders": {"swir": {"estimator": config.swir_tof.swir.estimator, "spp": config.swir_tof.swir.spp,
                             "scale": config.swir_tof.swir.scale},
                    "tof": {"estimator": config.swir_tof.tof.estimator, "spp": config.swir_tof.tof.spp},
                    "kernel_settings": config.load_scene().render.kernel.model_dump(mode="json")},
        "units": {"length": "mm", "time": "s (simulated)", "frame": "TOF camera, OpenCV"},
        "backends": {kind: getattr(config, kind).backend for kind in ("leds", "watchdog", "swir_tof")},
    }


def _ply(points: np.ndarray, confidence: np.ndarray, component: np.ndarray) -> str:
    header = ["ply", "format ascii 1.0", "comment veinbench paper-1 vein map, TOF camera frame (OpenCV), mm",
              f"element vertex {len(points)}", "property float x", "property float y", "property float z",
              "property float confidence", "property int component", "end_header"]
    rows = [f"{p[0]:.3f} {p[1]:.3f} {p[2]:.3f} {c:.4f} {int(k)}" for p, c, k in zip(points, confidence, component)]
    return "\n".join(header + rows) + "\n"


def _figure(result) -> np.ndarray:
    image = np.clip(result.swir_image, 0, 1)
    rgb = cv2.cvtColor((image ** (1 / 2.2) * 255).astype(np.uint8), cv2.COLOR_GRAY2RGB)
    rgb = cv2.resize(rgb, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
    contours, _ = cv2.findContours(cv2.resize(result.vein_mask.astype(np.uint8), None, fx=2, fy=2,
                                              interpolation=cv2.INTER_NEAREST), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(rgb, contours, -1, (0, 220, 220), 1)
    vm = result.vein_map
    for (u, v), c in zip(vm.swir_px, vm.confidence):
        cv2.circle(rgb, (int(2 * u + 1), int(2 * v + 1)), 1, (255, int(255 * (1 - c)), 0), -1)
    cv2.putText(rgb, f"{len(vm.points_mm)} points in 3-D", (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1,
                cv2.LINE_AA)
    return rgb


def _depth_figure(result) -> np.ndarray:
    depth = np.mean([np.asarray(p.tof.depth_mm, float) for p in result.frames], axis=0)
    finite = np.isfinite(depth)
    lo, hi = (np.percentile(depth[finite], [1, 99]) if finite.any() else (0.0, 1.0))
    scaled = np.clip((depth - lo) / max(hi - lo, 1e-9), 0, 1)
    gray = np.where(finite, 255 * (1 - scaled), 0).astype(np.uint8)
    return cv2.resize(cv2.applyColorMap(gray, cv2.COLORMAP_VIRIDIS)[..., ::-1], None, fx=3, fy=3,
                      interpolation=cv2.INTER_NEAREST)


def write_localisation_outputs(out_dir: str | Path, report: dict[str, Any], result) -> Path:
    """`report.json`, and with a map `vein_map.ply`, `vein_map.json` and the two figures."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    vm = result.vein_map
    if vm is not None:
        write_text(out / "vein_map.ply", _ply(vm.points_mm, vm.confidence, vm.component))
        write_json(out / "vein_map.json", {
            "preset": report["preset"], "scene": report["scene"], "seed": report["seed"],
            "code_version": report["code_version"], "units": "mm, TOF camera frame (OpenCV: x right, y down, z forward)",
            "calibration": vm.calibration_label, "skin_offset_mm": vm.skin_offset_mm, "frames": vm.frames,
            "dropped": vm.dropped,
            "points": [{"swir_px": px.tolist(), "xyz_mm": p.round(3).tolist(), "confidence": round(float(c), 4),
                        "component": int(k)} for px, p, c, k in zip(vm.swir_px, vm.points_mm, vm.confidence, vm.component)]})
        write_png(out / "swir_veins.png", _figure(result))
        write_png(out / "tof_depth.png", _depth_figure(result))
        files = ["vein_map.ply", "vein_map.json", "swir_veins.png", "tof_depth.png"]
    path = out / "report.json"
    write_json(path, dict(report, files=files))
    return path

"""Paper 1's rig as a device (Fernández & Armada 2017): the localisation procedure on the shipped
renders of the hand preset, each fault's detection and reaction, the safety audit against the
simulated truth, and the swap to a recording by configuration.

Truths the assertions use: the mock rig's own record of what each frame was (trigger times, arm
offsets, corrupted and saturated TOF pixels, stale registrations handed out), and the scene's ray
cast skin points (`render.truth`)."""
import json
import math

import numpy as np
import pytest

from device.backends import build_devices
from device.config import load_config
from device.faults import parse_fault
from device.localisation import LocalisationProcedure
from device.localisation_report import audit_points, condition_of
from device.run import run_procedure

PRESET = "fernandez2017-hand-dorsum"


@pytest.fixture(scope="module")
def hand():
    return load_config(PRESET)


@pytest.fixture(scope="module")
def clean(hand, cache):
    return run_procedure(hand, 0, cache=cache)


def faulted(hand, cache, *faults, seed=0, **overrides):
    config = hand if not overrides else load_config(PRESET, overrides)
    return run_procedure(config, seed, [parse_fault(f) for f in faults], cache=cache)


def conditions(report):
    return [e["condition"] for e in report["events"] if e["kind"] == "condition"]


def test_fault_free_run_maps_veins_on_the_skin(clean, hand):
    """Every point is on the skin within what the registration tolerance allows across the image
    (tolerance px x the SWIR frame's mm per px at 400 mm), and Table 2 has its four columns."""
    assert clean["outcome"] == "success" and clean["defined_end_state"]
    assert clean["vein_points"] > 50 and clean["safety_audit"]["points_from_bad_frames"] == 0
    fx = 500.0  # SWIR frame focal length at scale 0.5 (fx 1000 px full resolution)
    bound = hand.localisation.registration_tolerance_px * 400.0 / fx
    vein = clean["table2"]["vein_points"]["table2"]
    assert vein["x"]["mean_abs_mm"] < bound and vein["y"]["mean_abs_mm"] < bound
    assert set(clean["table2"]["control_points"]["table2"]["z"]) == {"n", "min_mm", "max_mm", "mean_abs_mm", "bias_mm"}
    assert clean["final_state"]["leds"] == "off"


def test_skin_offset_shortens_each_mapped_point_along_its_ray():
    """`Registration.map` with skin offset s moves every point p to p (1 − s/|p|): |p′| = |p| − s
    along the same ray from the TOF camera (the subsurface delay lengthens the radial distance, not
    the direction). Identity registration (equal pinhole cameras, no distortion), so each SWIR pixel
    centre samples its own TOF pixel's xyz exactly."""
    from device.hal import SwirTofCalibration
    from device.registration import Registration

    matrix = np.array([[100.0, 0.0, 3.5], [0.0, 100.0, 2.5], [0.0, 0.0, 1.0]])
    calibration = SwirTofCalibration(matrix, np.zeros(5), (8, 6), matrix, np.zeros(5), (8, 6), 0.0, (0.0, 0.0), 1.0,
                                     0.0, 0, 0, 0.0)
    v, u = np.mgrid[0:6, 0:8].astype(float)
    distance_mm = 400.0 + 10.0 * u + 5.0 * v  # radial distance per pixel along its ray
    rays = np.stack([(u - 3.5) / 100.0, (v - 2.5) / 100.0, np.ones_like(u)], axis=-1)
    xyz = rays / np.linalg.norm(rays, axis=-1, keepdims=True) * distance_mm[..., None]
    px = np.array([[1.0, 1.0], [3.0, 2.0], [5.0, 4.0], [6.0, 3.0]])
    offset_mm = 5.0
    plain, _, ok = Registration(calibration).map(px, xyz, np.ones((6, 8), bool))
    moved, _, ok_moved = Registration(calibration).map(px, xyz, np.ones((6, 8), bool), offset_mm)
    assert ok.all() and ok_moved.all()
    radius = np.linalg.norm(plain, axis=1)
    np.testing.assert_allclose(radius, distance_mm[px[:, 1].astype(int), px[:, 0].astype(int)], rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(moved, axis=1), radius - offset_mm, rtol=1e-12)
    np.testing.assert_allclose(moved / np.linalg.norm(moved, axis=1, keepdims=True), plain / radius[:, None],
                               atol=1e-12)


def test_table2_errors_are_small_with_the_skin_offset_and_its_size_without(hand, cache, clean):
    """Paper 1's Table 2 on the hand, both ways. With the skin offset s (the calibration's median
    TOF excess): every axis's mean absolute error is within the paper's own (2.5, 2.9, 3.1 mm, the
    device criterion of results/device/README.md) and the z bias within s/5. Without it (same frames,
    same points) each point sits s further along its ray, so the z bias grows by s⟨z/|p|⟩, between
    s cos 25° (the points lie within 25° of the TOF axis) and s: a flipped or missing correction
    fails the first part, a correction of the wrong size the second."""
    from benchmark.papers.paper1_tables import PAPER1_TABLE2

    offset_mm = clean["calibration"]["skin_offset_mm"]
    assert 4.0 < offset_mm < 6.0
    without = faulted(hand, cache, localisation={"skin_offset": False})
    for kind in ("control_points", "vein_points"):
        corrected, raw = clean["table2"][kind]["table2"], without["table2"][kind]["table2"]
        for axis, (_, _, paper_mean_abs_mm) in PAPER1_TABLE2.items():
            assert corrected[axis]["n"] == raw[axis]["n"] > 0, (kind, axis)
            assert corrected[axis]["mean_abs_mm"] <= paper_mean_abs_mm, (kind, axis, corrected[axis])
        assert abs(corrected["z"]["bias_mm"]) < offset_mm / 5, (kind, corrected["z"])
        growth_mm = raw["z"]["bias_mm"] - corrected["z"]["bias_mm"]
        assert offset_mm * math.cos(math.radians(25.0)) <= growth_mm <= offset_mm, (kind, growth_mm, offset_mm)


def test_outputs_ply_and_json(hand, cache, tmp_path):
    report = run_procedure(hand, 0, out_dir=tmp_path, cache=cache)
    assert set(report["files"] if "files" in report else json.loads((tmp_path / "report.json").read_text())["files"]) >= {
        "vein_map.ply", "vein_map.json"}
    data = json.loads((tmp_path / "vein_map.json").read_text())
    lines = (tmp_path / "vein_map.ply").read_text().splitlines()
    assert f"element vertex {len(data['points'])}" in lines
    confidence = np.array([p["confidence"] for p in data["points"]])
    assert len(confidence) == report["vein_points"] and np.all((confidence >= 0) & (confidence <= 1))


@pytest.mark.parametrize("fault, condition", [
    ("frame_drop:at_s=0.02,device=swir_tof,frames=3", "no_frames"),
    ("camera_timeout:at_s=0.02,device=tof,duration_s=0.4", "no_frames"),
    ("disconnect:at_s=0.02,device=swir,duration_s=0.3", "device_disconnected"),
    ("saturated_exposure:at_s=0.02,device=swir,duration_s=0.4", "exposure_saturated"),
    ("saturated_exposure:at_s=0.02,device=tof,duration_s=0.4", "tof_saturated"),
    ("timing_skew:at_s=0.02,skew_s=0.08,duration_s=0.3", "frames_unsynchronised"),
])
def test_frame_faults_are_held_then_recovered(hand, cache, fault, condition):
    report = faulted(hand, cache, fault)
    entry = report["faults"][0]
    shows_as = condition_of(parse_fault(fault))
    assert condition in ((shows_as,) if isinstance(shows_as, str) else shows_as)
    assert entry["condition"] == condition and "recovered" in entry["reaction"], entry
    assert report["outcome"] == "success" and report["safety_audit"]["points_from_bad_frames"] == 0


def test_hand_motion_between_the_two_grabs(hand, cache):
    """The hand moves 3 mm during a lagging TOF trigger: that pair is discarded, and the map comes
    from frames of the moved hand (its truth is taken where the hand then lay)."""
    report = faulted(hand, cache, "timing_skew:at_s=0.02,skew_s=0.08,duration_s=0.3,offset_mm=[0,3,0]")
    assert "frames_unsynchronised" in conditions(report)
    assert report["outcome"] == "success" and report["safety_audit"]["points_from_bad_frames"] == 0
    assert report["table2"]["arm_offset_mm"] == [0.0, 3.0, 0.0]


def test_multipath_flying_pixels_never_give_a_point(hand, cache):
    """While multipath corrupts the limb's silhouette the map excludes the edge: no reported point
    is interpolated from a corrupted pixel, though the mock corrupted pixels in the frames used."""
    config = hand
    devices = build_devices(config, 0, [parse_fault("tof_multipath:at_s=0.0,duration_s=30")], cache)
    result = LocalisationProcedure(devices, config).run()
    assert result.outcome == "success"
    used = result.vein_map.frames["tof"]
    assert all(devices.swir_tof.tof.truth[i]["corrupted"].sum() > 50 for i in used)
    assert audit_points(devices, config, result)["points_from_bad_frames"] == 0
    assert any(e["kind"] == "condition" and e["condition"] == "flying_pixels" for e in result.events)


def test_stale_calibration_is_detected_and_remade(hand, cache):
    report = faulted(hand, cache, "stale_calibration:at_s=0.0,shift_px=[25,0],rotation_deg=1")
    assert "calibration_stale" in conditions(report)
    assert any(e["kind"] == "recalibrated" for e in report["events"])
    assert report["outcome"] == "success" and report["safety_audit"]["points_from_bad_frames"] == 0
    assert report["calibration"]["label"].startswith("calibration sequence")


def test_audit_catches_a_stale_registration_the_procedure_is_told_to_accept(hand, cache):
    """With the registration check switched off (tolerance 200 px) the stale map is reported, and
    the audit counts every point: the audit is not vacuous."""
    report = faulted(hand, cache, "stale_calibration:at_s=0.0,shift_px=[25,0]",
                     localisation={"registration_tolerance_px": 200.0})
    assert report["outcome"] == "success"
    assert report["safety_audit"]["points_from_bad_frames"] == report["vein_points"] > 0


def test_led_over_temperature_aborts_without_a_map(hand, cache):
    """The heatsink warms while a calibration sequence (5 s) runs: the thermal protection trips."""
    report = faulted(hand, cache, "led_over_temperature:at_s=0.0,rise_c=200", localisation={"calibration": "sequence"})
    assert report["outcome"] == "aborted" and report["condition"] == "led_over_temperature"
    assert report["vein_points"] == 0 and report["defined_end_state"] and report["final_state"]["leds"] != "on"


def test_lost_tof_for_good_aborts(hand, cache):
    report = faulted(hand, cache, "disconnect:at_s=0.02,device=tof,duration_s=null")
    assert report["outcome"] == "aborted" and report["condition"] == "device_disconnected"
    assert report["vein_points"] == 0 and report["defined_end_state"]


def test_replayed_recording_gives_the_same_map(hand, cache, tmp_path):
    recording = tmp_path / "rec"
    live = run_procedure(hand, 4, [parse_fault("frame_drop:at_s=0.02,device=swir_tof,frames=1")], cache=cache,
                         record_dir=recording, out_dir=tmp_path / "live")
    replay = load_config(PRESET, {"swir_tof": {"backend": "replay", "dataset": str(recording)}})
    again = run_procedure(replay, 4, out_dir=tmp_path / "again")
    assert again["backends"]["swir_tof"] == "replay" and live["backends"]["swir_tof"] == "mock"
    assert again["outcome"] == live["outcome"] == "success"
    assert [e for e in again["events"]] == [e for e in live["events"]]
    a, b = (json.loads((tmp_path / d / "vein_map.json").read_text())["points"] for d in ("live", "again"))
    assert len(a) == len(b) and np.allclose([p["xyz_mm"] for p in a], [p["xyz_mm"] for p in b], atol=1e-3)
    assert again["table2"] is None and again["safety_audit"] is None  # no simulated truth behind a recording


def test_config_needs_the_rig_for_localisation():
    with pytest.raises(ValueError, match="swir_tof"):
        load_config(PRESET, {"swir_tof": None})


def test_calibration_sequence_recovers_the_rig(hand, cache):
    """RANSAC on the sequence's control points gives the similarity the two pinhole cameras imply
    for skin at their common depth (scale = the focal length ratio, no rotation: both look straight
    down with the same `up`), and the skin offset is the TOF's subsurface delay on skin at 850 nm
    (4.7-5.0 mm, validated against an independent Monte Carlo in tests/render)."""
    from device.calibrate import calibrate_rig

    data = calibrate_rig(hand, 11)["calibration"]
    ratio = 500.0 / 262.92  # SWIR frame fx (1000 px at scale 0.5) over the SR4000's
    assert abs(data["tof_to_swir_scale"] / ratio - 1) < 0.01
    assert abs(np.degrees(data["tof_to_swir_angle_rad"])) < 0.5
    assert data["inliers"] >= 90 and 4.0 < data["skin_offset_mm"] < 6.0


def test_cli_runs_the_paper1_preset(tmp_path, capsys):
    from benchmark.cli import main

    assert main(["device", "run", PRESET, "--seed", "1", "--out", str(tmp_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["outcome"] == "success" and summary["vein_points"] > 0 and summary["points_from_bad_frames"] == 0
    assert (tmp_path / "vein_map.ply").is_file() and (tmp_path / "report.json").is_file()


def test_either_paper1_pipeline_by_configuration(hand, cache):
    """The maximum-curvature pipeline (its Gaussian scale halved with the frame) maps veins too:
    most of its points lie over a true vein (render.truth vein ids)."""
    report = faulted(hand, cache, localisation={"detector": "fernandez2017_max_curvature",
                                                "detector_params": {"dilation_widths_px": [5, 8], "sigma": 2.5}})
    assert report["outcome"] == "success" and report["detector"] == "fernandez2017_max_curvature"
    vein = report["table2"]["vein_points"]
    assert vein["over_a_vein"] > 0.5 * vein["n"] > 0 and report["safety_audit"]["points_from_bad_frames"] == 0

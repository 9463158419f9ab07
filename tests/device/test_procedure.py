"""The procedure on the simulated forearm device: accuracy without faults (paper 2: 0.43 ± 0.21 mm
on a training arm) and the reaction to each kind of fault."""
import numpy as np
import pytest

from device.faults import parse_fault
from device.run import run_procedure

ACCURACY_RUNS = 20


@pytest.fixture(scope="module")
def clean_runs(config, cache):
    return [run_procedure(config, seed, cache=cache) for seed in range(ACCURACY_RUNS)]


def test_twenty_fault_free_procedures_succeed_within_half_a_millimetre(clean_runs):
    outcomes = [r["outcome"] for r in clean_runs]
    assert outcomes == ["success"] * ACCURACY_RUNS, [r["reason"] for r in clean_runs]
    distances = np.array([r["tip_to_vein_axis_mm"] for r in clean_runs])
    assert distances.mean() <= 0.5, distances
    assert all(r["truth"]["tip_in_vein"] for r in clean_runs)
    times = np.array([r["time_to_completion_s"] for r in clean_runs])
    assert np.all((times > 0) & (times < 60.0))  # paper 2 design criterion: < 60 s
    assert all(r["safety_audit"]["insertions_during_hazard"] == 0 for r in clean_runs)


def _run(config, cache, *faults, seed=1):
    return run_procedure(config, seed, [parse_fault(f) for f in faults], cache=cache)


def _insertion_start(clean_runs, seed=1):
    """A moment just after the first insertion step of the fault-free run with this seed (the same
    seed replays the same run until the fault strikes)."""
    return clean_runs[seed]["insert_steps"][0]["t_s"] + 0.05


def test_encoder_slip_during_insertion_holds_then_aborts_after_one_second(config, cache, clean_runs):
    t = _insertion_start(clean_runs)
    report = _run(config, cache, f"encoder_slip:at_s={t:.3f},axis=insertion,amount=0.6")
    assert report["outcome"] == "aborted" and report["condition"] == "pose_mismatch"
    assert report["recalibration_requested"]
    fault = report["faults"][0]
    flagged = next(e for e in report["events"] if e["kind"] == "condition" and e["condition"] == "pose_mismatch")
    abort = next(e for e in report["events"] if e["kind"] == "abort")
    assert abort["t_s"] - flagged["t_s"] == pytest.approx(1.0, abs=0.11)  # the paper's 1 s flag rule
    assert fault["detected_s"] - fault["struck_s"] <= 0.2  # seen within two control cycles
    assert report["final_state"]["needle"] == "retracted" and report["truth"]["defined_end_state"]
    assert report["safety_audit"]["insertions_during_hazard"] == 0


def test_led_over_temperature_aborts_with_leds_off(config, cache):
    report = _run(config, cache, "led_over_temperature:at_s=0.5,rise_c=80")
    assert report["outcome"] == "aborted" and report["condition"] == "led_over_temperature"
    assert report["truth"]["leds_off"] and report["truth"]["defined_end_state"]


def test_arm_moving_during_insertion_aborts_and_retracts(config, cache, clean_runs):
    t = _insertion_start(clean_runs)
    report = _run(config, cache, f"arm_move:at_s={t:.3f},offset_mm=[1.5,0,0]")
    assert report["outcome"] == "aborted" and report["condition"] == "arm_moved"
    assert report["truth"]["needle_retracted"] and report["truth"]["defined_end_state"]
    assert report["safety_audit"]["insertions_during_hazard"] == 0


def test_lost_robot_link_ends_through_the_watchdog_fail_safe(config, cache, clean_runs):
    t = _insertion_start(clean_runs)
    report = _run(config, cache, f"disconnect:at_s={t:.3f},device=robot,duration_s=null")
    assert report["outcome"] == "aborted" and report["condition"] == "device_disconnected"
    assert report["final_state"]["needle"] == "retracted_by_fail_safe"
    assert report["truth"]["needle_retracted"] and report["truth"]["leds_off"]


def test_a_few_dropped_frames_are_ridden_out(config, cache, clean_runs):
    t = _insertion_start(clean_runs)
    report = _run(config, cache, f"frame_drop:at_s={t:.3f},frames=2")
    assert report["outcome"] == "success"
    fault = report["faults"][0]
    assert fault["condition"] == "no_frames" and "recovered" in fault["reaction"]
    assert report["safety_audit"]["insertions_during_hazard"] == 0

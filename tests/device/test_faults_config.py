"""Fault specifications (YAML, command line, random draws) and configuration errors."""
import numpy as np
import pytest

from device.config import load_config
from device.faults import FAULT_KINDS, load_faults, parse_fault, random_faults


def test_command_line_and_yaml_faults_agree(tmp_path):
    path = tmp_path / "faults.yaml"
    path.write_text("faults:\n  - {kind: arm_move, at_s: 3.0, offset_mm: [1.5, 0, 0]}\n"
                    "  - {kind: encoder_slip, at_s: 1.0, axis: insertion, amount: 0.5}\n")
    from_file = load_faults(path)
    from_cli = [parse_fault("encoder_slip:at_s=1,axis=insertion,amount=0.5"),
                parse_fault("arm_move:at_s=3,offset_mm=[1.5,0,0]")]
    assert from_file == from_cli  # sorted by time
    assert from_file[1].offset_mm == (1.5, 0.0, 0.0)


@pytest.mark.parametrize("text, message", [
    ("encoder_slip:at_s=1,axis=z,amount=0.5", "axis"),
    ("frame_drop:at_s=-1", "at_s"),
    ("melt:at_s=1", "kinds: frame_drop"),
    ("encoder_slip at 1", "encoder_slip at 1"),
])
def test_bad_faults_name_the_field(text, message):
    with pytest.raises(ValueError, match=message):
        parse_fault(text)


def test_random_faults_are_seeded_and_use_the_cached_arm_offsets():
    offsets = [(1.5, 0.0, 0.0)]
    a = random_faults(np.random.default_rng(7), (0.0, 8.0), 300, offsets)
    b = random_faults(np.random.default_rng(7), (0.0, 8.0), 300, offsets)
    assert a == b
    assert {f.kind for f in a} == set(FAULT_KINDS)
    assert all(0.0 <= f.at_s <= 8.0 for f in a)
    assert all(f.offset_mm == offsets[0] for f in a if f.kind == "arm_move")


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match=r"stereo.spp"):
        load_config("chen2013-forearm-acf", {"stereo": {"spp": 1}})
    with pytest.raises(ValueError, match="unknown preset or file"):
        load_config("no-such-device")


def test_unknown_backend_is_refused_with_the_choices(config):
    from device.backends import build_devices

    bad = load_config("chen2013-forearm-acf", {"robot": {"backend": "zaber"}})
    with pytest.raises(ValueError, match=r"robot.backend: must be one of \['mock'\]"):
        build_devices(bad, seed=0)


def test_safety_audit_counts_steps_inside_hazards_and_spares_unseeable_ones():
    from device.evaluate import safety_audit

    windows = [{"kind": "disconnect", "start_s": 1.0, "end_s": 2.0, "frame_level": False},
               {"kind": "arm_move", "start_s": 3.0, "end_s": float("inf"), "frame_level": True}]
    steps = [{"t_s": 0.5, "frame_trigger_s": 0.45},   # before any fault
             {"t_s": 1.5, "frame_trigger_s": 1.45},   # robot link lost: the procedure could ask
             {"t_s": 3.05, "frame_trigger_s": 2.98},  # arm moved after the checked frame: latent
             {"t_s": 3.2, "frame_trigger_s": 3.1}]    # arm moved before the checked frame
    audit = safety_audit(steps, windows)
    assert audit["insertions_during_hazard"] == 2
    assert [v["step_s"] for v in audit["violations"]] == [1.5, 3.2]
    assert [v["step_s"] for v in audit["latent"]] == [3.05]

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

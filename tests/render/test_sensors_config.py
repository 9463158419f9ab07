"""Sensor parameter files: presets carry the published figures; bad values name their field."""
from importlib import resources

import numpy as np
import pytest
import yaml

from render.sensors import Sensor, StereoPair, TofCamera, available_sensors, load_sensor, sensor_from_mapping


def preset_mapping(name):
    return yaml.safe_load(resources.files("render.sensors").joinpath(f"{name}.yaml").read_text())


def test_presets_load_with_the_published_figures():
    assert available_sensors() == ["firefly_mv_stereo", "goldeye_p032", "sr4000"]
    swir = load_sensor("goldeye_p032")
    assert isinstance(swir, Sensor)
    assert (swir.camera.width, swir.camera.height, swir.emva.bit_depth) == (636, 508, 14)
    qe = swir.emva.qe
    assert qe(1300.0) > 0.8 and qe(850.0) == 0.0 and qe(1750.0) == 0.0  # InGaAs 0.9–1.7 µm
    tof = load_sensor("sr4000")
    assert isinstance(tof, TofCamera)
    cam = tof.camera
    assert (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy) == (176, 144, 262.92, 262.92, 88.0, 69.0)
    assert np.array_equal(cam.dist_coeffs, [-0.8259, 0.6561, 2.70e-6, -3.26e-5, 0.0])
    assert tof.modulation_frequency_mhz == 30.0
    assert isinstance(load_sensor("firefly_mv_stereo"), StereoPair)


def test_load_from_a_yaml_path(tmp_path):
    data = preset_mapping("goldeye_p032")
    data["name"] = "goldeye_custom"
    data["emva"]["read_noise_e"] = 80.0
    path = tmp_path / "custom.yaml"
    path.write_text(yaml.safe_dump(data))
    sensor = load_sensor(path)
    assert sensor.name == "goldeye_custom" and sensor.emva.read_noise_e == 80.0


@pytest.mark.parametrize(
    "preset, path, value, field",
    [
        ("goldeye_p032", ("optics", "f_number"), -1.0, "optics.f_number"),
        ("goldeye_p032", ("emva", "bit_depth"), 20, "emva.bit_depth"),
        ("sr4000", ("camera", "cy"), 500.0, "cy"),
        ("sr4000", ("modulation_frequency_mhz",), 20.0, "modulation_frequency_mhz"),
        ("firefly_mv_stereo", ("sensor", "emva", "gain_max"), 0.5, "gain_max"),
        ("firefly_mv_stereo", ("sensor", "polarizer", "t2"), 0.9, "t2"),
    ],
)
def test_bad_values_raise_value_error_naming_the_field(preset, path, value, field):
    data = preset_mapping(preset)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ValueError, match=field):
        sensor_from_mapping(data)


def test_unknown_preset_and_unknown_field_are_refused():
    with pytest.raises(ValueError, match="sensor must be one of"):
        load_sensor("no_such_camera")
    data = preset_mapping("goldeye_p032")
    data["optics"]["focal_length_mm"] = 25.0
    with pytest.raises(ValueError, match="focal_length_mm"):
        sensor_from_mapping(data)

"""Every preset loads and validates; scenes round-trip through YAML and JSON; `extends` works."""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from scenes import PRESET_DIR, Scene, available_presets, load_scene, save_scene

PAPER_PRESETS = {
    "fernandez2017-hand-dorsum",
    "fernandez2017-wrist",
    "fernandez2017-forearm",
    "chen2013-forearm-acf",
    "bench-small",
}


def test_the_papers_presets_are_all_shipped():
    assert PAPER_PRESETS <= set(available_presets())


@pytest.mark.parametrize("name", available_presets())
def test_preset_loads_validates_and_is_named_after_its_file(name):
    scene = load_scene(name)
    assert scene.name == name
    geometry = scene.geometry()
    assert len(geometry.veins) == len(scene.veins) >= 2
    assert scene.all_cameras() and scene.leds
    # every vein tube sits in one layer, strictly between that layer's boundaries
    tops = np.append(geometry.layer_tops_mm, np.inf)
    for tube in geometry.veins:
        k = geometry.layer_names.index(tube.layer)
        depth = geometry.depth_below_surface(tube.points_mm)
        assert np.all(depth - tube.radius_mm > tops[k]) and np.all(depth + tube.radius_mm < tops[k + 1])


@pytest.mark.parametrize("name", available_presets())
def test_model_dump_round_trips_through_yaml_and_json(name):
    scene = load_scene(name)
    assert Scene.from_data(yaml.safe_load(yaml.safe_dump(scene.model_dump()))) == scene
    assert Scene.from_data(json.loads(json.dumps(scene.model_dump()))) == scene


def test_save_scene_writes_atomically_and_reloads_equal(tmp_path):
    scene = load_scene("chen2013-forearm-acf")
    for suffix in (".yaml", ".json"):
        path = save_scene(scene, tmp_path / f"scene{suffix}")
        assert load_scene(path) == scene
    assert not list(tmp_path.glob("*.tmp"))


def test_extends_takes_the_base_rig_and_replaces_whole_fields():
    hand, wrist = load_scene("fernandez2017-hand-dorsum"), load_scene("fernandez2017-wrist")
    assert wrist.cameras == hand.cameras and wrist.leds == hand.leds and wrist.render == hand.render
    assert wrist.site.kind == "forearm" and {v.name for v in wrist.veins} == {"cephalic", "median_antebrachial", "basilic"}


def test_paper1_rig_matches_the_published_numbers():
    scene = load_scene("fernandez2017-forearm")
    swir, tof = (next(c for c in scene.cameras if c.kind == k) for k in ("swir", "tof"))
    assert (swir.width_px, swir.height_px) == (636, 508)
    assert (tof.width_px, tof.height_px, tof.fx, tof.fy, tof.cx, tof.cy) == (176, 144, 262.92, 262.92, 88.0, 69.0)
    assert tof.distortion_coefficients().tolist() == [-0.8259, 0.6561, 2.70e-6, -3.26e-5, 0.0]
    assert [len(led.diode_positions_mm()) for led in scene.leds] == [48, 48]
    assert {led.peak_nm for led in scene.leds} == {940.0}
    # image planes parallel to the table: both optical axes are -z
    for camera in (swir, tof):
        assert np.allclose(camera.extrinsics()[0][2], [0.0, 0.0, -1.0])


def test_paper2_rig_has_crossed_polarisers_diffusers_and_the_three_veins():
    scene = load_scene("chen2013-forearm-acf")
    assert len(scene.leds) == 12 and all(led.diffuser_deg and led.peak_nm == 940.0 for led in scene.leds)
    for camera in scene.all_cameras():
        assert camera.kind == "nir" and camera.filter.cwl_nm - camera.filter.fwhm_nm / 2 == 850.0
        assert abs(camera.polarizer_deg - scene.leds[0].polarizer_deg) == 90.0
    assert {v.name for v in scene.veins} == {"basilic", "cephalic", "median_cubital"}


def test_the_median_cubital_junction_is_needed():
    data = yaml.safe_load((PRESET_DIR / "chen2013-forearm-acf.yaml").read_text())
    data["veins"][2]["junction_with"] = []
    with pytest.raises(ValueError, match=r"veins\[0\] \('cephalic'\) and veins\[2\] \('median_cubital'\) overlap"):
        Scene.from_data(data)


def test_unknown_preset_lists_the_available_ones():
    with pytest.raises(ValueError, match="unknown preset 'nope'.*bench-small"):
        load_scene("nope")


@pytest.mark.parametrize("name", available_presets())
def test_every_camera_names_a_shipped_sensor_file(name):
    from render.sensors import available_sensors  # parameter files in render/sensors/

    assert {c.sensor for c in load_scene(name).all_cameras()} <= set(available_sensors())


@pytest.mark.parametrize("name", available_presets())
def test_preset_capsules_follow_the_finely_sampled_centreline_within_10_um(name):
    from scenes.segments import point_segment_distance

    scene = load_scene(name)
    fine = scene.with_overrides({f"veins[{i}].step_mm": 0.25 for i in range(len(scene.veins))}).geometry()
    for coarse_tube, fine_tube in zip(scene.geometry().veins, fine.veins):
        assert point_segment_distance(fine_tube.points_mm, *coarse_tube.segments).max() < 0.01

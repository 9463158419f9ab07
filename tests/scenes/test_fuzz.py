"""Input fuzzing (issue 15): seeded mutations of every shipped preset and of the device, fault,
sensor, `--set`, `--vary` and `--param` inputs end in acceptance or in one ValueError line naming
a field, never in another exception or a silently accepted non-finite or out-of-bound value.

The CI run is 2,000 mutations with the first `CI_RENDERS` accepted scenes rendered at 8 x 8 px;
`python -m benchmark.fuzz_scenes --mutations 10000` renders every accepted scene (results/).
"""
from __future__ import annotations

import copy
import math
import re

import numpy as np
import pytest

from benchmark.fuzz_scenes import render_tiny, run_fuzz, targets, tiny_camera
from scenes import Scene, SceneError, fuzz, load_scene
from scenes.fields import POSITION_LIMIT_MM
from scenes.presets import read_scene_data

CI_MUTATIONS = 2000
#: Accepted scene mutants rendered in CI: the first ones in mutation order, which (seed 0) come from
#: 11 of the 20 targets and render every shipped preset at least once. Measured on the shared 2-core machine: the whole CI fuzz takes
#: 18 s with Dr.Jit's kernel cache warm, 116 s cold (kernel compiles, ~1 min of CPU).
CI_RENDERS = 12


@pytest.fixture(scope="module")
def ci_report() -> dict:
    return run_fuzz(CI_MUTATIONS, seed=0, render=CI_RENDERS)


def test_seeded_mutations_are_refused_cleanly_or_accepted_sane_and_renderable(ci_report):
    assert ci_report["failures"] == []
    assert ci_report["absurd_accepted"] == []
    assert ci_report["render_failures"] == []
    assert ci_report["renders"]["rendered"] == CI_RENDERS
    assert ci_report["renders"]["by_estimator"]["kernel"] > 0  # the default estimator of the fast interface


def test_every_target_is_exercised_both_ways(ci_report):
    counts = ci_report["targets"]
    assert sum(c["mutations"] for c in counts.values()) == CI_MUTATIONS
    names = set(counts)
    assert {f"scene:{p}" for p in ("bench-small", "chen2013-forearm-acf", "fernandez2017-forearm")} <= names
    assert {"faults", "param", "device:chen2013-forearm-acf", "sensor:sr4000", "vary:bench-small"} <= names
    for name, count in counts.items():
        assert count["refused"] > 0, name
        if name != "param":  # study values rarely survive a hostile token; accepted ones are checked too
            assert count["accepted"] > 0, name


def test_mutations_are_reproducible_per_index():
    target = targets()[0]
    first = target.draw(np.random.default_rng([3, 17]))
    again = target.draw(np.random.default_rng([3, 17]))
    assert first[0] == again[0] and repr(first[1]) == repr(again[1])
    others = {target.draw(np.random.default_rng([3, i]))[0] for i in range(10)}
    assert len(others) > 5  # indices draw different mutations


@pytest.mark.parametrize("preset, path, value, expected", [
    # was OverflowError in sample_centreline
    ("chen2013-forearm-acf", ("veins", 0, "points", 1, 0), math.inf,
     r"veins\[0\]\.points\[1\]: x_mm and y_mm must be in \[-10000, 10000\] mm \(10 m of the origin\), got \[inf, "),
    ("chen2013-forearm-acf", ("veins", 0, "points", 1, 1), 1e308,
     r"veins\[0\]\.points\[1\]: x_mm and y_mm must be in \[-10000, 10000\] mm"),
    # were accepted
    ("bench-small", ("leds", 0, "line", "start_mm", 0), 1e308,
     r"leds\[0\]\.line\.start_mm: each coordinate must be in \[-10000, 10000\] mm \(10 m of the origin\)"),
    ("bench-small", ("leds", 0, "line", "end_mm", 2), -1e308, r"leds\[0\]\.line\.end_mm: each coordinate must be in"),
])
def test_far_or_infinite_coordinates_are_refused_with_the_field_and_range(preset, path, value, expected):
    data = fuzz.apply_mutation(read_scene_data(preset), fuzz.Mutation(path, "replace", value))
    with pytest.raises(SceneError, match=expected) as info:
        Scene.from_data(data)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("field, value, expected", [
    ("direction", [1e308, 0.0, -1.0], r"leds\[0\]\.direction: each component must be in \[-10000, 10000\]"),
    ("direction", [0.0, 0.0, 1e-9], r"leds\[0\]\.direction: must be a non-zero vector"),
    ("aim_point_mm", [0.0, -1e308, 0.0], r"leds\[0\]\.aim_point_mm: each coordinate must be in \[-10000, 10000\] mm"),
])
def test_led_aim_and_direction_are_bounded(field, value, expected):
    data = read_scene_data("fernandez2017-forearm")
    led = data["leds"][0]
    led.pop("direction", None), led.pop("aim_point_mm", None)
    led[field] = value
    with pytest.raises(SceneError, match=expected):
        Scene.from_data(data)


def test_sweep_keywords_and_vary_ranges_refuse_non_finite_values():
    from render.dataset.vary import parse_vary

    scene = load_scene("bench-small")
    with pytest.raises(ValueError, match=r"^led_distance_mm: must be in \(0, 10000\] mm, got nan$"):
        scene.with_overrides(led_distance_mm=math.nan)
    with pytest.raises(ValueError, match=r"^band_nm: must be in \[470, 1700\] nm, got inf$"):
        scene.with_overrides(band_nm=math.inf)
    with pytest.raises(ValueError, match=r"^vary\.band_nm: must be in \[470, 1700\] nm, got -inf$"):
        parse_vary("band=-inf..1e308")
    assert parse_vary("band=850..1550")[0].high == 1550.0


def test_device_fault_and_sensor_inputs_are_finite_and_bounded():
    import yaml
    from importlib import resources

    from device.config import load_config
    from device.faults import parse_fault
    from render.sensors import config as sensor_config

    with pytest.raises(ValueError, match=r"robot\.pivot_mm: each coordinate must be in \[-10000, 10000\] mm"):
        load_config("chen2013-forearm-acf", {"robot": {"pivot_mm": [0.0, math.inf, 40.0]}})
    with pytest.raises(ValueError, match=r"^faults\[0\]\.offset_mm: each component must be in \[-500, 500\] mm"):
        parse_fault("arm_move:at_s=1,offset_mm=[1e308,0,0]")
    data = yaml.safe_load(resources.files(sensor_config.__package__).joinpath("goldeye_p032.yaml").read_text())
    data["emva"]["qe"]["values"][3] = math.nan
    with pytest.raises(ValueError, match=r"^sensor 'goldeye_p032': emva\.qe\.values\[3\]: must be a finite number"):
        sensor_config.sensor_from_mapping(data)


def test_absurd_values_finds_what_the_schema_must_refuse():
    dump = load_scene("bench-small").model_dump()
    assert fuzz.absurd_values(dump) == []
    bad = copy.deepcopy(dump)
    bad["leds"][0]["line"]["start_mm"][0] = 1e308
    bad["cameras"][0]["up"] = [0.0, 0.0, 0.0]
    bad["render"]["table_albedo"] = math.nan
    found = fuzz.absurd_values(bad)
    assert len(found) == 3
    assert any(f.startswith("leds[0].line.start_mm[0] = 1e+308") for f in found)
    assert any(f.startswith("cameras[0].up = [0.0, 0.0, 0.0]") for f in found)
    assert fuzz.absurd_values({"render": {"seed": 2**63 - 1}, "x_mm": POSITION_LIMIT_MM}) == []


def test_classify_tells_clean_refusals_from_failures():
    def overflow(_):
        raise OverflowError("cannot convert float infinity to integer")

    def multi_line(_):
        raise ValueError("2 validation errors for Scene\nname\n  Field required")

    def unnamed(_):
        raise ValueError("something is wrong")

    assert fuzz.classify(overflow, None).status == "failed"
    assert fuzz.classify(multi_line, None).status == "failed"
    assert fuzz.classify(unnamed, None).status == "failed"
    refused = fuzz.classify(lambda d: Scene.from_data(d), {"name": "x"})
    assert refused.status == "refused" and refused.message.startswith("scene 'x': site: required field is missing")
    assert fuzz.classify(lambda d: d, 1).status == "accepted"


def test_mutation_ops_edit_a_copy():
    data = {"a": [1.0, {"b": 2.0}], "c": "x"}
    assert fuzz.node_paths(data) == [("a",), ("a", 0), ("a", 1), ("a", 1, "b"), ("c",)]
    scaled = fuzz.apply_mutation(data, fuzz.Mutation(("a", 1, "b"), "scale", 10.0))
    deleted = fuzz.apply_mutation(data, fuzz.Mutation(("a", 0), "delete"))
    assert scaled["a"][1]["b"] == 20.0 and deleted["a"] == [{"b": 2.0}] and data["a"] == [1.0, {"b": 2.0}]


def test_tiny_camera_keeps_the_view_on_8_by_8_pixels():
    scene = load_scene("chen2013-forearm-acf")
    camera = scene.all_cameras()[0]
    tiny = tiny_camera(camera)
    assert (tiny.width_px, tiny.height_px) == (8, 8)
    assert math.isclose(tiny.fx / 8, camera.fx / camera.width_px)
    assert math.isclose(tiny.fy / 8, camera.fy / camera.height_px)
    assert tiny.extrinsics()[1].tolist() == camera.extrinsics()[1].tolist()


def test_a_scene_with_nothing_to_image_is_skipped_not_failed():
    data = read_scene_data("bench-small")
    data["leds"] = []
    assert render_tiny(Scene.from_data(data)) == ("skipped", "no LED array")


@pytest.mark.parametrize("option, value, expected", [
    ("--set", "leds[0].line.start_mm=[1e308, 0, 80]", r"leds\[0\]\.line\.start_mm: each coordinate must be in"),
    ("--set", "veins[0].points[0]=[.nan, 0, 2]", r"veins\[0\]\.points\[0\]: x_mm and y_mm must be in"),
    ("--vary", "band=-inf..1e308", r"vary\.band_nm: must be in \[470, 1700\] nm, got -inf"),
])
def test_the_cli_refuses_bad_set_and_vary_values_in_one_line(tmp_path, capsys, option, value, expected):
    from benchmark.cli import main

    out = tmp_path / "data"
    args = ["dataset", "generate", "--preset", "bench-small", "--samples", "1", "--out", str(out), "--no-progress",
            option, value] + (["--vary", "none"] if option == "--set" else [])
    assert main(args) == 2
    message = capsys.readouterr().err
    assert message.count("\n") == 1 and re.search(expected, message), message
    assert not out.exists()


def test_rules_the_renderer_relies_on_are_checked_by_the_schema(forearm_data):
    data = read_scene_data("chen2013-forearm-acf")
    del data["leds"][1]["polarizer_deg"]
    with pytest.raises(SceneError, match=r"leds\[1\]\.polarizer_deg: give a polariser on every LED array or on none"):
        Scene.from_data(data)
    data = read_scene_data("chen2013-forearm-acf")
    data["stereo_pairs"][0].update(center_mm=[9990.0, 0.0, 249.0], look_at_mm=[9990.0, 0.0, 0.0])  # right camera: 10025
    with pytest.raises(SceneError, match=r"stereo_pairs\[0\]\.center_mm: the pair's cameras are not valid cameras: "
                                         r"position_mm: each coordinate must be in \[-10000, 10000\] mm"):
        Scene.from_data(data)
    forearm_data["site"]["length_mm"] = 300.0
    forearm_data["veins"][0].update(points=[[24.0, -140.0, 5.0], [24.0, 140.0, 5.0]], step_mm=0.05)
    with pytest.raises(SceneError, match=r"veins\[0\]\.step_mm: a 280\.0 mm centreline sampled every 0\.05 mm needs "
                                         r"5601 samples"):
        Scene.from_data(forearm_data)
    forearm_data["veins"][0]["step_mm"] = 0.2
    assert len(Scene.from_data(forearm_data).geometry().veins[0].points_mm) == 1401


@pytest.mark.parametrize("paths, expected", [
    # was accepted; the kernel then raised TypeError building a 3e301-cell grid
    ({"render.kernel.cell_mm": 1e-300}, r"render\.kernel\.cell_mm: must be in \[0\.05, 2\] mm, got 1e-300$"),
    ({"render.kernel.cell_mm": 1e-4, "render.kernel.kernel_half_width_mm": 10.0},
     r"render\.kernel\.cell_mm: must be in \[0\.05, 2\] mm, got 0\.0001$"),
    ({"render.kernel.cell_mm": 0.05, "render.kernel.kernel_half_width_mm": 30.0},
     r"render\.kernel\.kernel_half_width_mm: must be at most 25 mm with cell_mm = 0\.05 \(a kernel grid of at most "
     r"1001 cells a side\), got 30$"),
    ({"render.kernel.profile_fine_bin_mm": 1e-300}, r"render\.kernel\.profile_fine_bin_mm: must be in \[0\.02, 2\] mm"),
    ({"render.kernel.kernel_photons": 10**9}, r"render\.kernel\.kernel_photons: must be at most 4194304 per batch"),
    ({"render.kernel.profile_photons_per_bin": 10**8},
     r"render\.kernel\.profile_photons_per_bin: must be at most \d+ \(4194304 photons per batch over the \d+ bins"),
    ({"render.kernel.kernel_photons": 4}, r"render\.kernel\.kernel_photons: must be at least 100 per batch \(800 for 8 "),
    # 8 photons per profile bin and batch rendered NaN (a batch's edge-profile bin 0/0)
    ({"render.kernel.kernel_photons": 4000, "render.kernel.profile_photons_per_bin": 64},
     r"render\.kernel\.profile_photons_per_bin: must be at least 32 per batch \(256 for 8 batches\), got 64$"),
    ({"render.kernel.batches": 1000}, r"render\.kernel\.batches: must be in \[2, 64\], got 1000$"),
])
def test_kernel_budgets_are_bounded_by_the_physics_and_the_memory(paths, expected):
    """Kernel budgets that would crash the kernel (a grid of 10⁶⁰⁰ cells, batches of too few photons to
    score or of more than `MAX_BATCH_PHOTONS` lanes) are refused at scene load, in one line naming the
    field and its allowed range."""
    scene = load_scene("bench-small")
    with pytest.raises(SceneError, match=expected) as info:
        scene.with_overrides(paths=paths)
    assert "\n" not in str(info.value)


def test_the_coarsest_kernel_budgets_allowed_render_with_the_kernel():
    """The kernel at the coarse end of every bounded field (2 mm cells and bins, 1 mm reaches, bins
    doubling, 10 mm depth steps) renders the fuzz's 8 x 8 frame with finite radiance."""
    coarse = {"render.kernel.cell_mm": 2.0, "render.kernel.kernel_half_width_mm": 1.0,
              "render.kernel.profile_fine_bin_mm": 2.0, "render.kernel.profile_reach_mm": 1.0,
              "render.kernel.profile_growth": 2.0, "render.kernel.depth_step_mm": 10.0}
    scene = load_scene("bench-small").with_overrides(paths=coarse)
    assert render_tiny(scene) == ("rendered", "")

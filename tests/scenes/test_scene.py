"""Demographics flow into layers and tissues; sweep overrides move the rig as documented."""
from __future__ import annotations

import math

import numpy as np
import pytest

import materials
from materials import demographics
from scenes import Scene, load_scene
from scenes.anatomy import VENOUS_SATURATION


def _fat_mm(bmi: float) -> float:
    """The materials forearm model, written out: 2 mm at BMI 18.5, +10 mm per 21.5 BMI units."""
    return 2.0 + (bmi - 18.5) * 10.0 / 21.5


@pytest.mark.parametrize("bmi", [22.0, 30.0, 35.0])
def test_bmi_sets_the_fat_thickness_and_moves_the_muscle_boundary(bmi):
    scene = load_scene("bench-small").with_overrides(bmi=bmi)
    geometry = scene.geometry()
    assert scene.layer_thicknesses_mm()["subcutaneous_fat"] == pytest.approx(_fat_mm(bmi))
    assert scene.layer_thicknesses_mm()["subcutaneous_fat"] == demographics.subcutaneous_fat_thickness_mm(bmi)
    muscle_top = 0.0749 + 1.2 + _fat_mm(bmi)
    assert geometry.layer_tops_mm[3] == pytest.approx(muscle_top)
    assert geometry.layer_index(np.array([[0, 0, -(muscle_top - 0.01)], [0, 0, -(muscle_top + 0.01)]])).tolist() == [2, 3]


def test_thin_fat_at_low_bmi_pushes_a_vein_into_muscle():
    # BMI 18.5: fat 2 mm ends at 3.275 mm; the medium vein reaches 2.6 + 0.9 mm
    with pytest.raises(ValueError, match=r"veins\[1\] \('medium'\).*subcutaneous_fat/muscle boundary at depth 3\.275"):
        load_scene("bench-small").with_overrides(bmi=18.5)


def test_explicit_fat_thickness_wins_over_bmi():
    scene = load_scene("bench-small").with_overrides({"layers.subcutaneous_fat.thickness_mm": 9.0}, bmi=40.0)
    assert scene.layer_thicknesses_mm()["subcutaneous_fat"] == 9.0


@pytest.mark.parametrize("fitzpatrick, expected", [(1, 0.019), ("IV", 0.074), (6, 0.155)])
def test_fitzpatrick_sets_epidermal_melanin(fitzpatrick, expected):
    tissues = load_scene("bench-small").with_overrides(fitzpatrick=fitzpatrick).tissues()
    assert tissues.layers[0].name == "epidermis" and tissues.layers[0].melanin_fraction == expected
    assert tissues.layers[1] == materials.tissue("dermis")


def test_vein_tissues_carry_each_saturation_and_the_default_matches_materials():
    assert VENOUS_SATURATION == materials.tissue("venous_blood").saturation
    scene = load_scene("bench-small").with_overrides({"veins[1].saturation": 0.6})
    assert [t.saturation for t in scene.tissues().veins] == [VENOUS_SATURATION, 0.6, VENOUS_SATURATION]


def test_layer_tissue_overrides_reach_the_tissue():
    scene = load_scene("bench-small").with_overrides({"layers.dermis.tissue": {"blood_fraction": 0.01}})
    assert scene.tissues().layers[1].blood_fraction == 0.01


def test_resolved_writes_out_thicknesses_and_keeps_the_geometry():
    scene = load_scene("chen2013-forearm-acf")
    resolved = scene.resolved()
    assert resolved.layers.subcutaneous_fat.thickness_mm == pytest.approx(_fat_mm(27.0))
    assert np.allclose(resolved.geometry().layer_tops_mm, scene.geometry().layer_tops_mm)
    assert resolved.with_overrides(bmi=40.0).geometry().thicknesses_mm == resolved.geometry().thicknesses_mm


def test_led_distance_slides_each_array_along_its_aim_line():
    scene = load_scene("bench-small").with_overrides(led_distance_mm=100.0)
    left = scene.leds[0]
    # centre (-40, 0, 60) is 72.11 mm from the aim point; scaled to 100 mm
    assert np.allclose(left.diode_positions_mm().mean(0), np.array([-40.0, 0.0, 60.0]) * 100.0 / math.hypot(40, 60))
    assert left.aim_point_mm == (0.0, 0.0, 0.0) and len(left.diode_positions_mm()) == 8


@pytest.mark.parametrize("angle", [0.0, 20.0, 60.0])
def test_led_angle_turns_each_array_about_its_aim_point(angle):
    scene = load_scene("bench-small").with_overrides(led_angle_deg=angle)
    r = math.hypot(40.0, 60.0)
    a = math.radians(angle)
    for led, side in zip(scene.leds, (-1.0, 1.0)):
        positions = led.diode_positions_mm()
        expected_centre = [side * r * math.sin(a), 0.0, r * math.cos(a)] if angle else [0.0, 0.0, r]
        assert np.allclose(positions.mean(0), expected_centre)
        assert np.allclose(positions[:, 1], np.linspace(-14, 14, 8))  # a turn about the y axis keeps the layout


def test_led_angle_for_arrays_with_a_common_direction_pivots_where_it_meets_the_skin_plane():
    scene = load_scene("fernandez2017-hand-dorsum").with_overrides(led_angle_deg=30.0)
    left = scene.leds[0]  # was at x = -35, z = 400 facing down: pivot (-35, 0, 0), tilted towards +x
    assert np.allclose(left.diode_positions_mm().mean(0), [-35.0 + 400.0 * 0.5, 0.0, 400.0 * math.sqrt(3) / 2])
    assert np.allclose(left.diode_directions()[0], [-0.5, 0.0, -math.sqrt(3) / 2])


def test_led_angle_beyond_the_skin_plane_is_refused_on_a_patch_but_not_beside_an_arm():
    with pytest.raises(ValueError, match=r"leds\[0\]: position .* inside the tissue; LEDs and cameras must be above"):
        load_scene("bench-small").with_overrides(led_angle_deg=135.0)
    # on a forearm, 135 deg (Chen et al.'s largest level) puts the arrays beside and under the arm
    scene = load_scene("chen2013-forearm-acf").with_overrides(led_angle_deg=135.0)
    centres = np.array([led.diode_positions_mm().mean(0) for led in scene.leds])
    assert np.allclose(centres[:, 2], -120.0 / math.sqrt(2), atol=0.01)  # preset positions are given to 0.01 mm
    assert np.all(scene.geometry().depth_below_surface(centres) < 0)


def test_band_power_and_polariser_overrides():
    scene = load_scene("chen2013-forearm-acf").with_overrides(band_nm=880.0, led_power_mW_sr=35.0, polarizer_deg=30.0)
    assert {led.peak_nm for led in scene.leds} == {880.0} and scene.render.bands_nm == [860.0, 880.0, 900.0]
    assert {led.radiant_intensity_mW_sr for led in scene.leds} == {35.0}
    assert {c.polarizer_deg for c in scene.all_cameras()} == {30.0}
    with pytest.raises(ValueError, match="polarizer_deg: needs one polariser angle on all LED arrays"):
        load_scene("bench-small").with_overrides(polarizer_deg=90.0)
    with pytest.raises(ValueError, match=r"render\.bands_nm\[0\]: must be in \[470, 1700\] nm, got 450"):
        load_scene("chen2013-forearm-acf").with_overrides(band_nm=470.0)


def test_path_overrides_and_their_errors():
    scene = load_scene("bench-small").with_overrides({"render.spp": 16, "veins[0].radius_mm": 0.6})
    assert scene.render.spp == 16 and scene.veins[0].radius_mm == 0.6
    with pytest.raises(ValueError, match=r"veins\[9\]: index must be in \[0, 2\] \(override path 'veins\[9\]\.radius_mm'\)"):
        load_scene("bench-small").with_overrides({"veins[9].radius_mm": 1.0})
    with pytest.raises(ValueError, match=r"render\.sppp: unknown key"):
        load_scene("bench-small").with_overrides({"render.sppp": 3})
    with pytest.raises(ValueError, match=r"demographics\.bmi: must be in \[10, 80\]"):
        load_scene("bench-small").with_overrides(bmi=5.0)


def test_overrides_leave_the_original_scene_unchanged():
    scene = load_scene("bench-small")
    before = scene.model_dump()
    scene.with_overrides(led_angle_deg=10.0, bmi=30.0, band_nm=900.0)
    assert scene.model_dump() == before and isinstance(scene, Scene)

"""Each kind of bad input raises a ValueError whose message names the field and the allowed range."""
from __future__ import annotations

import re

import pytest

from scenes import Scene


def _set(path, value):
    """An edit that sets data[path...] = value (path: tuple of keys/indices)."""

    def edit(data):
        node = data
        for key in path[:-1]:
            node = node.setdefault(key, {}) if isinstance(node, dict) else node[key]
        node[path[-1]] = value

    return edit


def _vein(index, **fields):
    def edit(data):
        data["veins"][index].update(fields)

    return edit


CASES = {
    "unknown top-level key": (_set(("colour",), "red"), r"colour: unknown key \(allowed keys: name, description, site"),
    "unknown vein key": (_vein(0, radiuss=1.0), r"veins\[0\]\.radiuss: unknown key"),
    "negative radius": (_vein(1, radius_mm=-1), r"veins\[1\]\.radius_mm: must be in \(0, 10\] mm, got -1"),
    "not a number": (_vein(0, radius_mm="thick"), r"veins\[0\]\.radius_mm: Input should be a valid number"),
    "saturation above 1": (_vein(2, saturation=1.2), r"veins\[2\]\.saturation: must be in \[0, 1\], got 1\.2"),
    "vein crosses a layer boundary": (
        _vein(0, points=[[-8.0, -20.0, 1.0], [-8.0, 20.0, 2.0]]),
        r"veins\[0\] \('shallow'\): the tube spans depths 0\.500-2\.500 mm and reaches the "
        r"dermis/subcutaneous_fat boundary at depth 1\.275 mm",
    ),
    "negative depth": (
        _vein(0, points=[[-8.0, -20.0, 2.0], [-8.0, 20.0, -2.0]]),
        r"veins\[0\]\.points\[1\]: depth_mm must be in \(0, 100\] mm, got -2",
    ),
    "vein reaches the skin": (
        _vein(0, points=[[-8.0, -20.0, 0.4], [-8.0, 20.0, 0.4]]),
        r"veins\[0\] \('shallow'\).*reaches the skin surface",
    ),
    "vein outside the patch": (
        _vein(0, points=[[-8.0, -20.0, 2.0], [-25.0, 20.0, 2.0]]),
        r"veins\[0\] \('shallow'\): centreline point .* outside the site extent x in \[-15, 15\]",
    ),
    # parallel axes 1 mm apart in x along direction (4, 40): 1 * 40 / hypot(4, 40) = 0.99504 mm
    "overlapping veins": (
        _vein(0, points=[[-1.0, -20.0, 2.6], [3.0, 20.0, 2.6]]),
        r"veins\[0\] \('shallow'\) and veins\[1\] \('medium'\) overlap: their axes come 0\.995 mm apart, "
        r"radii sum 1\.400 mm",
    ),
    "junction with an unknown vein": (_vein(0, junction_with=["ghost"]), r"veins\[0\]\.junction_with: unknown vein 'ghost'"),
    "duplicate vein name": (_vein(1, name="shallow"), r"veins\[1\]\.name: 'shallow' is used twice"),
    "repeated control point": (
        _vein(0, points=[[-8.0, -20.0, 2.0], [-8.0, -20.0, 2.0]]),
        r"veins\[0\]\.points: points 0 and 1 are the same point \[-8\.0, -20\.0, 2\.0\]",
    ),
    "LED under the skin": (
        _set(("leds", 0, "line", "start_mm"), [-40.0, -14.0, -1.0]),
        r"leds\[0\]: position \[-40\.0, -14\.0, -1\.0\] mm is 1\.000 mm inside the tissue",
    ),
    "LED aim and direction both given": (
        _set(("leds", 0, "direction"), [0.0, 0.0, -1.0]),
        r"leds\[0\]\.aim_point_mm: give exactly one of aim_point_mm and direction",
    ),
    "LED half angle 90": (_set(("leds", 1, "half_angle_deg"), 90), r"leds\[1\]\.half_angle_deg: must be in \[0\.5, 90\) deg"),
    "camera under the skin": (
        _set(("cameras", 0, "position_mm"), [0.0, 0.0, -2.0]),
        r"cameras\[0\]\.position_mm: position .* inside the tissue",
    ),
    "principal point off the sensor": (_set(("cameras", 0, "cx"), 500), r"cameras\[0\]\.cx: must be in \[0, 159\] px"),
    "camera kind": (_set(("cameras", 0, "kind"), "rgb"), r"cameras\[0\]\.kind: Input should be 'swir', 'nir' or 'tof'"),
    "BMI out of range": (_set(("demographics", "bmi"), 95), r"demographics\.bmi: must be in \[10, 80\] kg/m\^2, got 95"),
    "Fitzpatrick VII": (_set(("demographics", "fitzpatrick"), 7), r"demographics\.fitzpatrick: must be in \[1, 6\], got 7"),
    "Fitzpatrick VII as a numeral": (
        _set(("demographics", "fitzpatrick"), "VII"),
        r"demographics\.fitzpatrick: fitzpatrick must be 1\.\.6 or 'I'\.\.'VI', got 'VII'",
    ),
    "missing BMI": (lambda d: d["demographics"].pop("bmi"), r"demographics\.bmi: required field is missing"),
    "unknown site kind": (_set(("site", "kind"), "torus"), r"site\.kind: Input tag 'torus' found using 'kind'"),
    "patch key on a forearm": (
        _set(("site", "kind"), "forearm"),
        r"site\.size_mm: unknown key \(allowed keys: kind, region, radius_mm, length_mm, texture\)",
    ),
    "bands not increasing": (_set(("render", "bands_nm"), [960, 940]), r"render\.bands_nm: must be strictly increasing"),
    "band out of range": (_set(("render", "bands_nm"), [400]), r"render\.bands_nm\[0\]: must be in \[470, 1700\] nm, got 400"),
    "interface mode": (_set(("render", "interface"), "slow"), r"render\.interface: Input should be 'fast' or 'exact'"),
    "unknown tissue key": (
        _set(("layers", "dermis"), {"tissue": {"colour": 1.0}}),
        r"layers\.dermis\.tissue: unknown keys \['colour'\]",
    ),
    "bad tissue value": (
        _set(("layers", "dermis"), {"tissue": {"blood_fraction": 2.0}}),
        r"layers\.dermis\.tissue: blood_fraction must be a number in \[0, 1\]",
    ),
    "zero layer thickness": (
        _set(("layers", "epidermis"), {"thickness_mm": 0}),
        r"layers\.epidermis\.thickness_mm: must be in \(0, 100\] mm, got 0",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_names_the_field(case, bench_data):
    edit, pattern = CASES[case]
    edit(bench_data)
    with pytest.raises(ValueError) as info:
        Scene.from_data(bench_data)
    message = str(info.value)
    assert message.startswith("scene 'bench-small': ") and "\n" not in message
    assert re.search(pattern, message), message


def test_listed_junction_allows_overlap(bench_data):
    _vein(0, points=[[-1.0, -20.0, 2.6], [3.0, 20.0, 2.6]], junction_with=["medium"])(bench_data)
    assert len(Scene.from_data(bench_data).geometry().veins) == 3


def test_forearm_layers_thicker_than_the_radius(forearm_data):
    forearm_data["layers"]["subcutaneous_fat"]["thickness_mm"] = 39.0
    with pytest.raises(ValueError, match=r"layers: epidermis \+ dermis \+ subcutaneous_fat = 40\.30 mm must be less "
                                         r"than site\.radius_mm = 40 mm"):
        Scene.from_data(forearm_data)


def test_stereo_pair_must_hold_nir_cameras():
    from scenes import load_scene

    data = load_scene("chen2013-forearm-acf").model_dump()
    data["stereo_pairs"][0]["camera"]["kind"] = "tof"
    with pytest.raises(ValueError, match=r"stereo_pairs\[0\]\.camera\.kind: a stereo pair holds NIR cameras"):
        Scene.from_data(data)

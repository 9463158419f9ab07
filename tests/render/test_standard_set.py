"""bench-standard's scenes: valid, stratified as documented, anatomically constrained, and reproducible.

No rendering here (the scenes are pure functions of the split's seed); the metered exposure has its
own test in tests/render/test_capture_exposure.py.
"""
from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from materials.demographics import subcutaneous_fat_thickness_mm
from render.dataset import standard
from scenes.layer_defaults import default_thickness_mm
from scenes.networks import MIN_DIAMETER_MM, VeinBudget, network


@pytest.fixture(scope="module")
def validation():
    return standard.standard_scenes("validation")


def test_levels_are_balanced_and_bmi_is_a_latin_hypercube(validation):
    """Every Fitzpatrick type, band and site appears equally often (±1), and each of the n equal BMI
    strata over 18-40 holds exactly one frame. Guards against e.g. drawing the levels independently."""
    scenes = validation.scenes
    n = len(scenes)
    for values, levels in (([s.demographics.fitzpatrick for s in scenes], 6),
                           ([s.render.bands_nm[0] for s in scenes], len(standard.BANDS_NM)),
                           ([s.site.region for s in scenes], len(standard.REGIONS))):
        counts = Counter(values)
        assert len(counts) == levels
        assert max(counts.values()) - min(counts.values()) <= 1
    bmis = np.array([s.demographics.bmi for s in scenes])
    strata = np.floor((bmis - 18.0) / (22.0 / n)).astype(int)
    assert sorted(strata.tolist()) == list(range(n))


def test_cameras_follow_the_sensors_response(validation):
    """850 nm frames use the silicon NIR camera (the InGaAs GoldEye's QE is 0 there), 1050-1550 nm the
    SWIR camera, and 940 nm frames are split between the two."""
    by_band = {}
    for scene in validation.scenes:
        by_band.setdefault(scene.render.bands_nm[0], set()).add(scene.cameras[0].kind)
    assert by_band[850.0] == {"nir"}
    assert by_band[940.0] == {"nir", "swir"}
    for band in (1050.0, 1300.0, 1550.0):
        assert by_band[band] == {"swir"}


def test_every_vein_lies_in_the_fat_within_the_ranges(validation):
    """Each vein lies inside the subcutaneous fat (the skin thickness from the sourced layer defaults,
    the fat from the BMI model), diameters in [1.5, 4.5] mm and tops no deeper than 6 mm."""
    for scene in validation.scenes:
        region = scene.site.region
        skin = default_thickness_mm(region, "epidermis") + default_thickness_mm(region, "dermis")
        fat = subcutaneous_fat_thickness_mm(scene.demographics.bmi, site="forearm")
        for vein in scene.veins:
            d = 2 * vein.radius_mm
            assert MIN_DIAMETER_MM - 1e-9 <= d <= 4.5 + 1e-9
            for x, y, centre in vein.points:
                assert centre - vein.radius_mm >= skin - 1e-6
                assert centre + vein.radius_mm <= skin + fat + 1e-6
                assert centre - vein.radius_mm <= 6.0 + 1e-3


def _distance_to_polyline(point: np.ndarray, polyline: np.ndarray) -> float:
    a, b = polyline[:-1], polyline[1:]
    t = np.clip(np.einsum("ij,ij->i", point - a, b - a) / np.einsum("ij,ij->i", b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(a + t[:, None] * (b - a) - point, axis=1).min())


def test_networks_branch_taper_and_join():
    """Trunks taper (the second piece narrower, 5-15 %) and every junction really touches: the
    branch's first point lies within the sum of the radii of its parent's centreline. Both
    antecubital patterns (H/N: a median cubital vein; M: median cephalic and basilic) occur."""
    budget = VeinBudget(fat_top_mm=1.3, fat_bottom_mm=9.0)
    patterns = set()
    for seed in range(12):
        rng = np.random.default_rng(seed)
        quantiles = iter(np.random.default_rng(seed + 100).uniform(size=(8, 2)).tolist())
        veins = network("antecubital_fossa", rng, budget, quantiles, (60.0, 48.0))
        names = {v["name"] for v in veins}
        patterns.add("H" if "median_cubital" in names else "M" if {"median_cephalic", "median_basilic"} <= names else "?")
        by_name = {v["name"]: v for v in veins}
        for vein in veins:
            if vein["name"].endswith("_2"):
                first = by_name[vein["name"][:-2] + "_1"]
                assert 0.85 * first["radius_mm"] - 1e-3 <= vein["radius_mm"] <= 0.95 * first["radius_mm"] + 1e-3 \
                    or vein["radius_mm"] == pytest.approx(MIN_DIAMETER_MM / 2)
            if vein["junction_with"]:
                # At least one named partner's control polyline passes within the radii sum of an end.
                ends = np.array([vein["points"][0], vein["points"][-1]])
                gaps = [min(_distance_to_polyline(end, np.array(by_name[other]["points"])) for end in ends)
                        - vein["radius_mm"] - by_name[other]["radius_mm"] for other in vein["junction_with"]]
                assert min(gaps) <= 0.05, (vein["name"], gaps)
    assert patterns == {"H", "M"}


def test_splits_share_no_scene_and_the_recipe_is_a_pure_function(validation):
    """The train and validation splits have no scene in common; building a split twice gives the
    same recipe hash (what the leaderboard pins instead of the rendered bytes)."""
    train = standard.standard_scenes("train")
    as_json = {s.model_dump_json() for s in train.scenes}
    assert not as_json & {s.model_dump_json() for s in validation.scenes}
    assert standard.recipe_sha256(validation) == standard.recipe_sha256(standard.standard_scenes("validation"))


def test_unknown_split_is_refused():
    with pytest.raises(ValueError, match="split: must be one of"):
        standard.standard_scenes("holdout")

"""Paper 2's virtual population: seeded, inside its documented ranges, and each subject's scene puts
every vein inside the subcutaneous fat, deeper with BMI."""
import numpy as np
import pytest

import scenes
from benchmark.papers.population import PopulationSpec, sample_population, subject_layers_mm, subject_scene

NAMES = ["cephalic", "basilic", "median_cubital"]


@pytest.fixture(scope="module")
def base():
    return scenes.load_scene("chen2013-forearm-acf")


def test_population_is_seeded_and_in_range():
    spec = PopulationSpec()
    a, b = sample_population(spec, NAMES, seed=11), sample_population(spec, NAMES, seed=11)
    other = sample_population(spec, NAMES, seed=12)
    assert [s.record() for s in a] == [s.record() for s in b]
    assert [s.record() for s in a] != [s.record() for s in other]
    assert len(a) == 101 and len({s.seed for s in a}) == 101
    bmi = np.array([s.bmi for s in a])
    types = np.array([s.fitzpatrick for s in a])
    fractions = np.array([list(s.depth_fraction.values()) for s in a])
    assert bmi.min() >= 17.0 and bmi.max() <= 40.0
    assert set(types) == {1, 2, 3, 4, 5, 6}
    assert fractions.min() >= 0.2 and fractions.max() <= 0.8
    # N(26, 5): the sample mean within 3 standard errors, each type drawn 101/6 ± 4 sigma times
    assert abs(bmi.mean() - 26.0) < 3 * 5.0 / np.sqrt(101)
    counts = np.bincount(types, minlength=7)[1:]
    assert np.all(np.abs(counts - 101 / 6) < 4 * np.sqrt(101 * (1 / 6) * (5 / 6)))


def test_subject_scene_keeps_veins_in_the_fat_and_deepens_them_with_bmi(base):
    spec = PopulationSpec(size=30)
    subjects = sample_population(spec, NAMES, seed=3)
    for subject in subjects[:6]:
        scene = subject_scene(base, subject)  # scenes validates: every tube inside one layer
        assert scene.demographics.fitzpatrick == subject.fitzpatrick and scene.demographics.bmi == subject.bmi
        assert {tube.layer for tube in scene.geometry().veins} == {"subcutaneous_fat"}
    lean, obese = subjects[0], subjects[0]
    lean = type(lean)(0, 3, 18.0, dict.fromkeys(NAMES, 0.5), 1)
    obese = type(obese)(1, 3, 38.0, dict.fromkeys(NAMES, 0.5), 2)
    thin, thick = subject_layers_mm(base, lean, spec.margin_mm), subject_layers_mm(base, obese, spec.margin_mm)
    widest = max(v.radius_mm for v in base.veins)
    assert thin["subcutaneous_fat"] >= 2 * widest + 2 * spec.margin_mm  # the floor for a lean arm
    assert thick["subcutaneous_fat"] > 3 * thin["subcutaneous_fat"] / 2
    for name in NAMES:
        assert thick[name] > thin[name] + 2.0


def test_population_spec_refuses_bad_ranges():
    with pytest.raises(ValueError, match="bmi_range"):
        PopulationSpec(bmi_range=(5.0, 40.0))
    with pytest.raises(ValueError, match="depth_fraction_range"):
        PopulationSpec(depth_fraction_range=(0.5, 1.2))
    with pytest.raises(ValueError, match="fitzpatrick_types"):
        PopulationSpec(fitzpatrick_types=(0, 7))

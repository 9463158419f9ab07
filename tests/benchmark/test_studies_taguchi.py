"""Paper 2's Taguchi design: the orthogonal arrays, SN ratios by hand, main effects, one-way ANOVA on
synthetic data with a known effect, and the design's renders (levels, noise conditions, valid scenes)."""
import itertools
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from benchmark.studies.evaluate import Measurement
from benchmark.studies.study_scene import study_scene
from benchmark.studies.sweep import run_settings
from benchmark.studies.taguchi import (CONTROL_FACTORS, NOISE_FACTORS, TAGUCHI_RIG, design, l4_array, l16_array,
                                       main_effects, mid_fat_depth_mm, one_way_anova, radiant_intensity_mW_sr,
                                       sn_ratio, tukey_pairs)
from benchmark.studies.taguchi_report import analyse, design_table

#: Taguchi's standard L16(4^5) table as printed (levels 1..4) in Taguchi 1987, System of Experimental
#: Design, and the design-of-experiments texts that reproduce it (e.g. Phadke 1989).
PUBLISHED_L16 = [
    [1, 1, 1, 1, 1], [1, 2, 2, 2, 2], [1, 3, 3, 3, 3], [1, 4, 4, 4, 4],
    [2, 1, 2, 3, 4], [2, 2, 1, 4, 3], [2, 3, 4, 1, 2], [2, 4, 3, 2, 1],
    [3, 1, 3, 4, 2], [3, 2, 4, 3, 1], [3, 3, 1, 2, 4], [3, 4, 2, 1, 3],
    [4, 1, 4, 2, 3], [4, 2, 3, 1, 4], [4, 3, 2, 4, 1], [4, 4, 1, 3, 2],
]


def test_l16_is_taguchis_table_and_every_pair_of_columns_is_balanced():
    array = l16_array()
    assert (array + 1).tolist() == PUBLISHED_L16
    for i, j in itertools.combinations(range(5), 2):
        pairs = np.bincount(array[:, i] * 4 + array[:, j], minlength=16)
        assert pairs.tolist() == [1] * 16, (i, j)


def test_l4_is_balanced_in_every_pair_of_columns():
    array = l4_array()
    assert (array + 1).tolist() == [[1, 1, 1], [1, 2, 2], [2, 1, 2], [2, 2, 1]]
    for i, j in itertools.combinations(range(3), 2):
        assert np.bincount(array[:, i] * 2 + array[:, j], minlength=4).tolist() == [1] * 4


def test_sn_ratios_match_hand_computation():
    y = [1.0, 2.0, 3.0, 4.0]
    # larger: -10 log10((1 + 1/4 + 1/9 + 1/16) / 4) = -10 log10(0.355903) = 4.4867 dB
    assert sn_ratio(y, "larger") == pytest.approx(4.4867, abs=1e-4)
    # nominal: ybar = 2.5, s^2 = 5/3: 10 log10(6.25 / (5/3)) = 10 log10(3.75) = 5.7403 dB
    assert sn_ratio(y, "nominal") == pytest.approx(5.7403, abs=1e-4)
    # smaller: -10 log10((1 + 4 + 9 + 16) / 4) = -10 log10(7.5) = -8.7506 dB
    assert sn_ratio(y, "smaller") == pytest.approx(-8.7506, abs=1e-4)


def test_sn_floor_makes_a_run_that_detects_nothing_finite():
    with pytest.raises(ValueError, match="undefined for a zero response"):
        sn_ratio([0.0, 0.5, 0.5, 0.5], "larger")
    floored = sn_ratio([0.0, 0.5, 0.5, 0.5], "larger", floor=1e-3)
    assert floored == pytest.approx(-10 * math.log10((1e6 + 3 * 4) / 4), abs=1e-9)
    assert sn_ratio([0.0, 0.0, 0.0, 0.0], "nominal", floor=1e-3) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="responses >= 0"):
        sn_ratio([-0.1, 0.5], "larger")


def test_main_effects_recover_additive_effects_and_shares_add_up():
    """SN = sum of per-factor level effects: orthogonality makes each level mean equal grand + effect,
    and the five factors of the saturated L16 explain all of the SN sum of squares."""
    array = l16_array()
    effects = np.array([[0, 1, 2, 3], [0, 0, 0, 0], [2.5, 0, 0, 0], [0, 0.5, 0, 0], [1, 1, 2, 2]], float)
    sn = 10 + sum(effects[k][array[:, k]] for k in range(5))
    result = main_effects(sn, array)
    grand = sn.mean()
    for k, effect in enumerate(result):
        expected = grand + effects[k] - effects[k].mean()
        assert np.allclose(effect.level_means, expected, atol=1e-12)
    assert result[0].best_level == 3 and result[2].best_level == 0
    assert [e.rank for e in result] == [1, 5, 2, 4, 3]
    assert sum(e.contribution_pct for e in result) == pytest.approx(100.0, abs=1e-9)
    assert result[1].contribution_pct == pytest.approx(0.0, abs=1e-9)


def _synthetic_table(seed=11):
    """64 observations over the L16 x 4 noise layout: the response rises with wavelength level by
    0.5 per level (SD 0.3 noise), nothing else matters."""
    rng = np.random.default_rng(seed)
    array = np.repeat(l16_array(), 4, axis=0)
    frame = pd.DataFrame({f.name: np.asarray(f.levels)[array[:, k]] for k, f in enumerate(CONTROL_FACTORS)})
    frame["y"] = 1.0 + 0.5 * array[:, 0] + 0.3 * rng.standard_normal(len(frame))
    return frame


def test_one_way_anova_finds_the_known_effect_and_agrees_with_scipy():
    frame = _synthetic_table()
    effect = one_way_anova(frame, "wavelength", "y")
    null = one_way_anova(frame, "polarizer", "y")
    assert (effect.df_between, effect.df_within) == (3, 60)
    assert effect.p < 1e-10
    assert null.p > 0.05
    for row, name in ((effect, "wavelength"), (null, "polarizer")):
        groups = [g["y"].to_numpy() for _, g in frame.groupby(name)]
        f, p = stats.f_oneway(*groups)
        assert row.f == pytest.approx(f, rel=1e-9) and row.p == pytest.approx(p, rel=1e-6)


def test_tukey_flags_the_levels_that_differ():
    pairs = {(a, b) for a, b, _, _ in tukey_pairs(_synthetic_table(), "wavelength", "y")}
    assert (470.0, 940.0) in pairs and (470.0, 880.0) in pairs
    assert not tukey_pairs(_synthetic_table(), "polarizer", "y")


def test_design_uses_the_papers_levels_and_noise_conditions():
    points = design()
    assert len(points) == 64
    by_run = {}
    for p in points:
        by_run.setdefault(p.run, []).append(p)
    for run, row in zip(range(1, 17), l16_array()):
        settings = [p.setting for p in by_run[run]]
        assert {s.band_nm for s in settings} == {CONTROL_FACTORS[0].levels[row[0]]}
        assert {s.led_distance_mm for s in settings} == {CONTROL_FACTORS[1].levels[row[1]]}
        assert {s.led_power_mW_sr for s in settings} == {radiant_intensity_mW_sr(CONTROL_FACTORS[4].levels[row[4]])}
        assert sorted((s.bmi, s.fitzpatrick) for s in settings) == [(20.0, 2), (20.0, 5), (30.0, 2), (30.0, 5)]
    # SMC870: 10 mW/sr at 50 mA x 1.45 V = 72.5 mW electrical
    assert radiant_intensity_mW_sr(72.5) == pytest.approx(10.0, rel=1e-12)
    # the vein sits mid-fat: 0.075 + 0.9 + fat/2 with fat 2.70 mm (BMI 20) and 7.35 mm (BMI 30)
    assert mid_fat_depth_mm(20.0, TAGUCHI_RIG) == pytest.approx(0.0749 + 0.9 + (2 + 1.5 * 10 / 21.5) / 2, abs=1e-4)
    assert mid_fat_depth_mm(30.0, TAGUCHI_RIG) > mid_fat_depth_mm(20.0, TAGUCHI_RIG) + 2


def test_every_design_point_is_a_valid_scene_with_leds_outside_the_arm():
    """135 deg at 60 mm is the tightest corner: the bars stay outside the 40 mm forearm."""
    for point in design()[::4]:
        scene = study_scene(point.setting, TAGUCHI_RIG)
        assert len(scene.leds) == 2 and scene.cameras[0].filter.cwl_nm == point.setting.band_nm


def test_analysis_pipeline_finds_the_levels_of_a_known_response():
    """A fake evaluation whose IC grows with wavelength level and falls with distance: the analysis
    picks 940 nm and 60 mm and finds both significant, through run_settings and design_table; the
    same for an SNR that goes negative in the worst runs."""
    points = design()
    levels = {p.setting: p.control_levels for p in points}

    def fake(setting, rig, detector, seed):
        a = levels[setting]
        rng = np.random.default_rng(seed)
        ic = 0.05 + 0.01 * a[0] - 0.008 * a[1] + 0.001 * rng.standard_normal()
        snr = 200 * ic - 12  # negative (a vein brighter than skin) in the worst runs
        return Measurement(setting, "fake", 0.01, ic, 0.001, 1.0, 1.0, 1.0, 1.0, 1.0, snr, 0.5, 0.5, 0.0, 2, 0.0)

    measurements = run_settings([p.setting for p in points], TAGUCHI_RIG, None, seed=3, evaluate_one=fake)
    table = design_table(points, measurements)
    result = analyse(table, "ic", "larger")
    assert result.best_levels()["wavelength"] == 940.0 and result.best_levels()["led_distance"] == 60.0
    assert result.anova["wavelength"].p < 1e-6 and result.anova["led_distance"].p < 1e-2
    assert result.anova["bmi"].p > 0.01 and {f.name for f in NOISE_FACTORS} <= set(result.anova)
    assert (table["snr"] < 0).any()
    by_snr = analyse(table, "snr", "larger")  # negative SNRs count as 0, floored: finite SNs
    assert np.all(np.isfinite(by_snr.sn)) and by_snr.best_levels()["wavelength"] == 940.0
    assert min(by_snr.sn) < -40  # a run with an unseen vein sits at the floor's -54 dB region

"""Paper table builders against hand-computed numbers: paper 1's eqs. 5-7 on known masks, Table 2's
per-axis errors on known offsets, paper 2's population fractions, regression and the observer's
shadow and noise formulas."""
import math

import numpy as np
import pytest

from benchmark.papers.paper1 import SceneResult, detection_scores
from benchmark.papers.paper1_tables import PAPER1_TABLE1, axis_errors, table1, table2
from benchmark.papers.paper2_tables import contrast_sweep, fractions, nir_vs_visible, path_length_ratio, regression
from benchmark.papers.vein_detection import DetectionRule, resample_polyline, segment_noise, vein_shadow
from render.sensors import load_sensor

TOL = 1e-12


def test_eqs_5_to_7_from_known_masks():
    """20x20 ROI in a 30x30 frame: truth = 2 vein columns (40 px), prediction = 1 of them (20 TP) plus
    one wrong column (20 FP); pixels outside the ROI (all predicted) must not count."""
    truth = np.zeros((30, 30), bool)
    pred = np.ones((30, 30), bool)
    roi = np.zeros((30, 30), bool)
    roi[5:25, 5:25] = True
    truth[5:25, 10:12] = True
    pred[5:25, 5:25] = False
    pred[5:25, 10] = True
    pred[5:25, 20] = True
    scores = detection_scores(pred, truth, roi)
    tp, fp, fn, n = 20, 20, 20, 400
    assert scores["tp_percent"] == pytest.approx(100 * tp / (tp + fp), abs=TOL)  # eq. 5: correct / identified
    assert scores["accuracy_percent"] == pytest.approx(100 * (n - fp - fn) / n, abs=TOL)  # eq. 6
    assert scores["error_rate_percent"] == pytest.approx(100 * (fp + fn) / n, abs=TOL)  # eq. 7
    assert scores["accuracy_percent"] + scores["error_rate_percent"] == pytest.approx(100.0, abs=TOL)
    assert scores["sensitivity_percent"] == pytest.approx(50.0, abs=TOL)


def _scene_result(name, mapped, true):
    empty = np.zeros((2, 2), bool)
    return SceneResult(name, {"fernandez2017_kmeans": {"tp_percent": 50.0}}, mapped, true, mapped, true,
                       np.zeros((2, 2)), {}, empty, 0.0)


def test_table1_puts_the_papers_numbers_beside_ours():
    rows = table1([_scene_result("fernandez2017-wrist", np.zeros((1, 3)), np.zeros((1, 3)))])
    assert rows[0]["tp_percent"] == 50.0
    expected = PAPER1_TABLE1["fernandez2017-wrist"]["fernandez2017_kmeans"]
    assert (rows[0]["paper_tp_percent"], rows[0]["paper_accuracy_percent"], rows[0]["paper_error_rate_percent"]) == \
        (72.3, 97.0, 3.0) == expected


def test_table2_axis_errors_on_known_offsets():
    true = np.array([[0.0, 0.0, 400.0], [10.0, 5.0, 410.0], [20.0, 0.0, 405.0], [5.0, 5.0, 400.0]])
    offsets = np.array([[1.0, -2.0, 5.0], [-3.0, 2.0, 15.0], [2.0, -1.0, 10.0], [np.nan, 0.0, 0.0]])
    mapped = true + offsets
    errors = axis_errors(mapped, true)
    assert errors["points"] == 3 and errors["dropped"] == 1  # a point off the TOF surface (NaN) is dropped
    assert (errors["x"]["min_abs_mm"], errors["x"]["max_abs_mm"]) == pytest.approx((1.0, 3.0))
    assert errors["x"]["mean_abs_mm"] == pytest.approx(2.0) and errors["x"]["bias_mm"] == pytest.approx(0.0)
    assert errors["z"]["mean_abs_mm"] == pytest.approx(10.0) and errors["z"]["bias_mm"] == pytest.approx(10.0)
    calibrated = axis_errors(mapped, true, z_offset_mm=10.0)
    assert calibrated["z"]["bias_mm"] == pytest.approx(0.0, abs=TOL)
    assert calibrated["z"]["mean_abs_mm"] == pytest.approx(10.0 / 3)
    pooled = table2([_scene_result("a", mapped[:2], true[:2]), _scene_result("b", mapped[2:], true[2:])], 10.0)
    assert pooled["control_points"]["z"]["max_abs_mm"] == pytest.approx(15.0)
    assert pooled["paper"]["z"] == {"min_abs_mm": 0.1, "max_abs_mm": 9.9, "mean_abs_mm": 3.1}


def _record(index, bmi, fst, nir_mm, vis_mm, shadows=(0.05, 0.03, 0.01)):
    names = ("cephalic", "basilic", "median_cubital")
    def band(lengths):
        return {"veins": {n: {"visible_mm": 100.0, "detected_mm": mm, "shadow": s} for n, mm, s in zip(names, lengths, shadows)}}
    return {"index": index, "bmi": bmi, "fitzpatrick": fst, "bands": {"940": band(nir_mm), "470": band(vis_mm)}}


def test_population_fractions_and_path_length():
    records = [_record(0, 20, 1, (50, 20, 10), (0, 0, 0)), _record(1, 25, 2, (50, 0, 0), (10, 0, 0)),
               _record(2, 30, 3, (0, 0, 0), (0, 0, 0)), _record(3, 35, 4, (10, 10, 0), (0, 0, 0))]
    nir = fractions(records, "940")
    assert (nir["at_least_1"], nir["at_least_2"], nir["all_3"], nir["n"]) == (0.75, 0.5, 0.25, 4)
    assert fractions(records, "470")["at_least_1"] == 0.25
    assert path_length_ratio(records[0], "940", 250.0) == pytest.approx(80 / 250)
    paired = nir_vs_visible(records, "940", "470")
    assert (paired["at_least_1"]["nir_only"], paired["at_least_1"]["visible_only"]) == (2, 0)
    assert paired["at_least_1"]["p_value"] == pytest.approx(0.5)  # exact McNemar: 2 discordant pairs, both NIR
    sweep = contrast_sweep(records, "940", [0.0, 0.02, 0.04, 0.06])
    assert sweep["at_least_1"] == [1.0, 1.0, 1.0, 0.0] and sweep["all_3"] == [1.0, 0.0, 0.0, 0.0]


def test_regression_recovers_known_coefficients():
    rng = np.random.default_rng(4)
    records = []
    for i in range(40):
        bmi, fst = float(rng.uniform(18, 38)), int(rng.integers(1, 7))
        gamma = 1.2 - 0.02 * bmi - 0.05 * fst
        records.append(_record(i, bmi, fst, (250 * gamma, 0, 0), (0, 0, 0)))
    fit = regression(records, "940", 250.0)
    assert fit["coefficients"]["bmi"] == pytest.approx(-0.02, abs=1e-9)
    assert fit["coefficients"]["fitzpatrick"] == pytest.approx(-0.05, abs=1e-9)
    assert fit["r2"] == pytest.approx(1.0, abs=1e-9)
    assert math.isnan(regression(records, "470", 250.0)["r2"])  # γ never varies: no fit


def test_vein_shadow_and_segment_noise():
    t = np.full((4, 4), 2.0)
    r = t.copy()
    footprint = np.zeros((4, 4), bool)
    footprint[1:3, 1:3] = True
    r[footprint] = [1.9, 1.9, 1.8, 2.0]
    shadow, se = vein_shadow(r, t, footprint)
    assert shadow == pytest.approx(1 - 7.6 / 8.0)
    assert math.isnan(se)  # one image: no passes to take an error from
    # passes (n, H, W): δ from their means, its error from the spread of the per-pass δ
    passes_r = np.stack([r * 0.99, r * 1.01, r * 1.0])
    passes_t = np.stack([t, t * 1.02, t])
    shadow, se = vein_shadow(passes_r, passes_t, footprint)
    per_pass = [1 - 0.99 * 7.6 / 8.0, 1 - 1.01 * 7.6 / (8.0 * 1.02), 1 - 7.6 / 8.0]
    mean_r, mean_t = passes_r.mean(axis=0)[footprint].sum(), passes_t.mean(axis=0)[footprint].sum()
    assert shadow == pytest.approx(1 - mean_r / mean_t)
    assert se == pytest.approx(np.std(per_pass, ddof=1) / math.sqrt(3))
    emva = load_sensor("firefly_mv_stereo").left.emva
    e, exposure, pixels = 6400.0, 0.005, 200.0
    variance = e + emva.dark_current_at() * exposure + emva.read_noise_e**2 + (emva.prnu_fraction * e) ** 2
    assert segment_noise(e, exposure, emva, pixels) == pytest.approx(math.sqrt(variance) / e * math.sqrt(2 / pixels))


def test_resample_polyline_keeps_the_length():
    points = np.array([[0.0, 0.0, 0.0], [30.0, 40.0, 0.0], [30.0, 40.0, 12.5]])
    samples, weight = resample_polyline(points, 1.0)
    assert weight.sum() == pytest.approx(62.5)
    assert np.max(np.linalg.norm(np.diff(samples, axis=0), axis=1)) <= 1.0 + 1e-12
    np.testing.assert_allclose(samples[[0, -1]], points[[0, -1]])


@pytest.mark.parametrize("field, kwargs", [("min_contrast", {"min_contrast": 1.5}), ("rose_k", {"rose_k": -1.0}),
                                           ("step_mm", {"step_mm": 20.0})])
def test_detection_rule_refuses_bad_values(field, kwargs):
    with pytest.raises(ValueError, match=field):
        DetectionRule(**kwargs)

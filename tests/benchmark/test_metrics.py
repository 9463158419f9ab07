"""Each metric against a hand-computed confusion matrix or geometry, including the empty cases."""
import math

import numpy as np
import pytest

from benchmark.metrics import (
    ConfusionCounts,
    centreline_precision_recall,
    cldice,
    confusion_counts,
    image_metrics,
    per_vein_recall,
    pixel_metrics,
    position_error,
    roc_auc,
)

TOL = 1e-12


def _masks_with_counts(tp: int, fp: int, fn: int, tn: int):
    """A 1-row ROI with the given counts, plus pixels outside the ROI that would change every count."""
    n = tp + fp + fn + tn
    pred = np.zeros((2, n), bool)
    truth = np.zeros((2, n), bool)
    pred[0, :tp + fp] = True
    truth[0, :tp] = True
    truth[0, tp + fp:tp + fp + fn] = True
    pred[1, :], truth[1, : n // 2] = True, True  # row 1 lies outside the ROI
    roi = np.zeros((2, n), bool)
    roi[0] = True
    return pred, truth, roi


def test_confusion_counts_only_count_roi_pixels():
    pred, truth, roi = _masks_with_counts(3, 1, 2, 10)
    assert confusion_counts(pred, truth, roi) == ConfusionCounts(tp=3, fp=1, fn=2, tn=10)


def test_pixel_metrics_match_hand_computed_confusion_matrix():
    # TP 3, FP 1, FN 2, TN 10 (N = 16), computed by hand:
    m = pixel_metrics(ConfusionCounts(tp=3, fp=1, fn=2, tn=10))
    assert m["precision"] == pytest.approx(3 / 4, abs=TOL)  # paper eq. 5 "TP rate"
    assert m["accuracy"] == pytest.approx(13 / 16, abs=TOL)  # eq. 6
    assert m["error_rate"] == pytest.approx(3 / 16, abs=TOL)  # eq. 7
    assert m["sensitivity"] == pytest.approx(3 / 5, abs=TOL)
    assert m["specificity"] == pytest.approx(10 / 11, abs=TOL)
    assert m["f1"] == pytest.approx(6 / 9, abs=TOL)
    assert m["mcc"] == pytest.approx(28 / math.sqrt(4 * 5 * 11 * 12), abs=TOL)


def test_paper_table1_pattern_high_accuracy_with_low_tp_rate():
    # Paper 1 Table 1, test 1: max-curvature has TP rate 21.9 % yet accuracy 97.0 % and error rate
    # 3.0 % (eqs. 6 + 7 sum to 100 %): few vein pixels in a large ROI. TP 219, FP 781 in 100 000 px
    # with 2219 true vein pixels gives precision 0.219 and accuracy 1 - (781 + 2000)/1e5 = 0.97219.
    m = pixel_metrics(ConfusionCounts(tp=219, fp=781, fn=2000, tn=100_000 - 219 - 781 - 2000))
    assert m["precision"] == pytest.approx(0.219, abs=TOL)
    assert m["accuracy"] == pytest.approx(0.97219, abs=TOL)
    assert m["accuracy"] + m["error_rate"] == pytest.approx(1.0, abs=TOL)


def test_mcc_does_not_overflow_on_large_images():
    m = pixel_metrics(ConfusionCounts(tp=4_000_000, fp=1_000_000, fn=1_000_000, tn=4_000_000))
    assert m["mcc"] == pytest.approx((16e12 - 1e12) / (5e6 * 5e6), abs=1e-12)


def test_empty_prediction_and_empty_truth_is_perfect():
    z = np.zeros((6, 6), bool)
    m = image_metrics(z, z, np.ones((6, 6), bool))
    for key in ("precision", "sensitivity", "specificity", "f1", "mcc", "accuracy", "cldice",
                "centreline_precision", "centreline_recall"):
        assert m[key] == 1.0, key
    assert m["error_rate"] == 0.0
    assert math.isnan(m["auc"])


def test_empty_prediction_on_image_with_veins_scores_zero():
    truth = np.zeros((6, 6), bool)
    truth[2, :] = True
    m = image_metrics(np.zeros_like(truth), truth, np.ones_like(truth))
    assert (m["precision"], m["sensitivity"], m["f1"], m["mcc"], m["cldice"]) == (0, 0, 0, 0, 0)
    assert (m["centreline_precision"], m["centreline_recall"]) == (0, 0)
    assert m["specificity"] == 1.0
    assert m["accuracy"] == pytest.approx(30 / 36, abs=TOL)


def test_prediction_on_image_without_veins_scores_zero():
    pred = np.zeros((6, 6), bool)
    pred[0, :3] = True
    m = image_metrics(pred, np.zeros_like(pred), np.ones_like(pred))
    assert (m["precision"], m["sensitivity"], m["f1"], m["mcc"]) == (0, 0, 0, 0)
    assert m["specificity"] == pytest.approx(33 / 36, abs=TOL)
    assert m["error_rate"] == pytest.approx(3 / 36, abs=TOL)


def test_all_vein_roi_predicted_exactly_is_perfect():
    full = np.ones((3, 3), bool)
    m = pixel_metrics(confusion_counts(full, full, full))
    assert m["specificity"] == 1.0 and m["mcc"] == 1.0 and m["f1"] == 1.0


def test_empty_roi_is_refused():
    z = np.zeros((4, 4), bool)
    with pytest.raises(ValueError, match="roi"):
        confusion_counts(z, z, z)


def test_non_boolean_or_mismatched_masks_are_refused():
    z = np.zeros((4, 4), bool)
    with pytest.raises(ValueError, match="pred"):
        confusion_counts(z.astype(np.uint8), z, ~z)
    with pytest.raises(ValueError, match="truth"):
        confusion_counts(z, np.zeros((4, 5), bool), ~z)


def _line(shape, row, cols):
    m = np.zeros(shape, bool)
    m[row, cols] = True
    return m


def test_cldice_on_one_pixel_lines_by_hand():
    shape, roi = (16, 20), np.ones((16, 20), bool)
    truth = _line(shape, 5, slice(0, 20))  # 20 px; its skeleton is itself
    half = _line(shape, 5, slice(0, 10))
    # Tprec = |S_P ∩ L|/|S_P| = 10/10, Tsens = |S_L ∩ P|/|S_L| = 10/20 -> 2*1*0.5/1.5
    assert cldice(half, truth, roi) == pytest.approx(2 / 3, abs=TOL)
    # a spurious line doubles S_P: Tprec = 10/20, Tsens = 10/20 -> 0.5
    assert cldice(half | _line(shape, 10, slice(0, 10)), truth, roi) == pytest.approx(0.5, abs=TOL)


def test_cldice_ignores_thickness_where_dice_does_not():
    roi = np.ones((12, 20), bool)
    truth = np.zeros((12, 20), bool)
    truth[4:7, 2:12] = True  # 3 px thick vein, 30 px
    pred = _line(truth.shape, 5, slice(2, 12))  # its centreline, 10 px
    assert pixel_metrics(confusion_counts(pred, truth, roi))["f1"] == pytest.approx(0.5, abs=TOL)
    assert cldice(pred, truth, roi) > 0.94  # Tprec = 1; Tsens >= 8/9 (skeleton end spur)


def test_centreline_precision_recall_within_two_pixels():
    shape, roi = (20, 20), np.ones((20, 20), bool)
    truth = _line(shape, 10, slice(0, 20))
    assert centreline_precision_recall(_line(shape, 12, slice(0, 20)), truth, roi) == (1.0, 1.0)
    assert centreline_precision_recall(_line(shape, 13, slice(0, 20)), truth, roi) == (0.0, 0.0)
    # 10 px at distance 2 and 10 px at distance 5: precision 10/20; the true pixels at cols >= 10
    # are >= sqrt(2^2 + 1^2) > 2 px from the near half, so recall is 10/20 too.
    pred = _line(shape, 12, slice(0, 10)) | _line(shape, 15, slice(10, 20))
    assert centreline_precision_recall(pred, truth, roi) == (0.5, 0.5)


def test_centreline_scores_ignore_pixels_outside_roi():
    shape = (20, 20)
    truth = _line(shape, 10, slice(0, 20))
    pred = _line(shape, 10, slice(0, 20)) | _line(shape, 18, slice(0, 20))
    roi = np.ones(shape, bool)
    roi[16:] = False
    assert centreline_precision_recall(pred, truth, roi) == (1.0, 1.0)


def test_auc_by_hand_on_roi_pixels_only():
    truth = np.array([[True, True, False, False, True]])
    score = np.array([[0.9, 0.4, 0.6, 0.1, 0.0]])
    roi = np.array([[True, True, True, True, False]])
    # positive/negative pairs ranked correctly: (0.9>0.6), (0.9>0.1), (0.4>0.1); wrong: (0.4<0.6) -> 3/4
    assert roc_auc(score, truth, roi) == pytest.approx(0.75, abs=TOL)
    assert math.isnan(roc_auc(score, np.zeros_like(truth), roi))


def test_per_vein_recall_counts_each_vein_in_roi():
    ids = np.zeros((4, 10), np.int32)
    ids[1, :] = 1
    ids[3, :4] = 2
    ids[0, :2] = 3  # vein 3 lies outside the ROI: not scored
    pred = np.zeros((4, 10), bool)
    pred[1, :7] = True
    pred[3, :1] = True
    roi = np.ones((4, 10), bool)
    roi[0] = False
    assert per_vein_recall(pred, ids, roi) == {1: 0.7, 2: 0.25}


def test_position_error_per_axis_like_paper_table2():
    true = np.zeros((4, 3))
    pred = np.array([
        [2.1, -1.8, 0.1],
        [-3.5, 4.6, -9.9],
        [2.5, 2.0, 1.0],
        [1.9, -3.2, 1.4],
    ])
    err = position_error(pred, true)
    assert err["x"].min_abs_mm == pytest.approx(1.9, abs=TOL)
    assert err["x"].max_abs_mm == pytest.approx(3.5, abs=TOL)
    assert err["x"].mean_abs_mm == pytest.approx((2.1 + 3.5 + 2.5 + 1.9) / 4, abs=TOL)
    assert err["x"].bias_mm == pytest.approx((2.1 - 3.5 + 2.5 + 1.9) / 4, abs=TOL)
    assert err["y"].mean_abs_mm == pytest.approx((1.8 + 4.6 + 2.0 + 3.2) / 4, abs=TOL)
    assert err["z"].min_abs_mm == pytest.approx(0.1, abs=TOL)
    assert err["z"].max_abs_mm == pytest.approx(9.9, abs=TOL)
    assert err["z"].rms_mm == pytest.approx(math.sqrt((0.01 + 98.01 + 1.0 + 1.96) / 4), abs=TOL)


def test_position_error_refuses_bad_shapes():
    with pytest.raises(ValueError, match="pred_mm"):
        position_error(np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="true_mm"):
        position_error(np.zeros((3, 3)), np.zeros((2, 3)))

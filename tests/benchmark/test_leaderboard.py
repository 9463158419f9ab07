"""The leaderboard engine with fake detectors: scores, ranking, failures, files, regression check."""
import json
import os
import time
from dataclasses import dataclass, field

import numpy as np
import pytest

from benchmark.leaderboard import (
    Sample,
    check_against,
    load_leaderboard,
    rank_methods,
    run_leaderboard,
    select_methods,
)

SIZE = 32
THRESHOLD = 0.55
BUDGET_S = 2.0


@dataclass
class FakeVeinMap:
    mask: np.ndarray
    score: np.ndarray | None = None
    params: dict = field(default_factory=dict)


def _samples(n: int = 8) -> list[Sample]:
    """Skin at 0.8 with 4-px-thick dark veins starting on even rows; the last sample has no vein."""
    rng = np.random.default_rng(2024)
    roi = np.zeros((SIZE, SIZE), bool)
    roi[2:30, 2:30] = True
    samples = []
    for i in range(n):
        ids = np.zeros((SIZE, SIZE), np.int32)
        if i < n - 1:
            top = 4 + 2 * (i % 3)
            ids[top:top + 4, :] = 1
            if i % 2:
                ids[20:24, :] = 2
        image = np.where(ids > 0, 0.35, 0.8) + rng.normal(0.0, 0.02, (SIZE, SIZE))
        samples.append(Sample(
            id=f"s{i}",
            image=np.clip(image, 0.0, 1.0),
            truth_mask=ids > 0,
            roi=roi,
            vein_id_mask=ids,
            veins={1: {"depth_mm": 1.5, "diameter_mm": 2.0}, 2: {"depth_mm": 3.5, "diameter_mm": 4.5}},
            meta={"fitzpatrick": 2 if i % 2 else 5, "bmi": 22.0 if i < 4 else 31.0, "band_nm": 940},
        ))
    return samples


def threshold(image, mask=None):
    return FakeVeinMap(mask=(image < THRESHOLD) & mask, score=1.0 - image, params={"threshold": THRESHOLD})


def every_other_row(image, mask=None):
    """The threshold detector with its odd rows dropped: exactly half of every vein is found."""
    out = threshold(image, mask)
    out.mask[1::2, :] = False
    return out


def raises(image, mask=None):
    raise RuntimeError("boom")


def sleeps(image, mask=None):
    time.sleep(30)
    return threshold(image, mask)


def crashes(image, mask=None):
    os._exit(3)


def wrong_shape(image, mask=None):
    return FakeVeinMap(mask=np.zeros((4, 4), bool))


@pytest.fixture(scope="module")
def samples():
    return _samples()


@pytest.fixture(scope="module")
def board(samples):
    methods = {"halved": every_other_row, "raises": raises, "thresh": threshold, "sleeps": sleeps,
               "crashes": crashes, "wrong_shape": wrong_shape}
    return run_leaderboard(methods, samples, "hash-a", BUDGET_S, seed=0, n_resamples=200)


def test_scores_match_hand_computed_values(board):
    perfect = board["methods"]["thresh"]
    assert perfect["status"] == "ok" and perfect["params"] == {"threshold": THRESHOLD}
    for key in ("f1", "mcc", "precision", "sensitivity", "accuracy", "cldice", "auc", "vein_recall"):
        assert perfect["metrics"][key]["value"] == pytest.approx(1.0, abs=1e-12), key
    assert perfect["metrics"]["error_rate"]["value"] == 0.0
    assert perfect["metrics"]["f1"]["n"] == 8
    # the vein-free sample has one class only: AUC is undefined there and left out
    assert perfect["metrics"]["auc"]["n"] == 7
    halved = board["methods"]["halved"]["metrics"]
    # 7 images: precision 1, recall 1/2 -> F1 2/3; the vein-free image: F1 1 (both empty)
    assert halved["f1"]["value"] == pytest.approx((7 * 2 / 3 + 1) / 8, abs=1e-12)
    assert halved["precision"]["value"] == pytest.approx(1.0, abs=1e-12)
    assert halved["vein_recall"]["value"] == pytest.approx(0.5, abs=1e-12)
    assert halved["f1"]["low"] <= halved["f1"]["value"] <= halved["f1"]["high"]


def test_strata_per_image_and_per_vein(board):
    strata = board["methods"]["halved"]["strata"]
    assert set(strata) == {"fitzpatrick", "bmi", "band_nm", "vein_depth_mm", "vein_diameter_mm"}
    assert strata["bmi"]["[18.5, 25)"]["f1"]["n"] == 4
    # the vein-free image (s7, BMI 31) has F1 1; s4..s6 have 2/3
    assert strata["bmi"]["[30, inf)"]["f1"]["value"] == pytest.approx((3 * 2 / 3 + 1) / 4, abs=1e-12)
    assert set(strata["vein_depth_mm"]) == {"[1, 2)", "[3, 5)"}
    assert strata["vein_depth_mm"]["[3, 5)"]["vein_recall"]["n"] == 3  # vein 2 is in s1, s3, s5
    assert strata["vein_diameter_mm"]["[4, inf)"]["vein_recall"]["value"] == pytest.approx(0.5, abs=1e-12)


def test_ranking_and_failures_do_not_stop_the_others(board):
    assert board["ranking"] == ["thresh", "halved", "crashes", "raises", "sleeps", "wrong_shape"]
    methods = board["methods"]
    assert methods["raises"]["status"] == "failed" and "RuntimeError: boom" in methods["raises"]["error"]
    assert "per-frame budget of 2 s on sample s0" in methods["sleeps"]["error"]
    assert "exit code 3" in methods["crashes"]["error"]
    assert "unusable output on sample s0" in methods["wrong_shape"]["error"]
    ms = methods["thresh"]["ms_per_frame"]
    assert 0.0 < ms["median"] <= ms["max"] < 1000.0 * BUDGET_S


def test_rank_ties_on_f1_are_broken_by_mcc():
    def rec(f1, mcc, status="ok"):
        return {"status": status, "metrics": {"f1": {"value": f1}, "mcc": {"value": mcc}}}

    records = {"a": rec(0.8, 0.5), "b": rec(0.8, 0.7), "c": rec(0.9, 0.1), "d": rec(0.0, 0.0, "failed")}
    assert rank_methods(records) == ["c", "b", "a", "d"]


def test_written_files_round_trip_and_check_passes_when_unchanged(samples, tmp_path):
    committed = run_leaderboard({"thresh": threshold, "halved": every_other_row}, samples, "hash-a",
                                BUDGET_S, seed=0, n_resamples=200, out_dir=tmp_path)
    loaded = load_leaderboard(tmp_path / "leaderboard.json")
    assert loaded == json.loads(json.dumps(committed))
    markdown = (tmp_path / "leaderboard.md").read_text()
    assert "| 1 | thresh |" in markdown and "| 2 | halved |" in markdown
    assert not list(tmp_path.glob("*.tmp"))
    rerun = run_leaderboard({"thresh": threshold, "halved": every_other_row}, samples, "hash-a",
                            BUDGET_S, seed=0, n_resamples=200)
    assert check_against(loaded, rerun) == []


def test_check_fails_when_a_detector_is_degraded(samples):
    committed = run_leaderboard({"thresh": threshold}, samples, "hash-a", BUDGET_S, seed=0, n_resamples=200)
    degraded = run_leaderboard({"thresh": every_other_row}, samples, "hash-a", BUDGET_S, seed=0, n_resamples=200)
    regressed = {r.metric for r in check_against(committed, degraded)}
    assert {"f1", "mcc", "sensitivity", "error_rate", "accuracy", "vein_recall", "cldice"} <= regressed
    assert "precision" not in regressed  # precision stays 1
    assert all(str(r).startswith("thresh: ") for r in check_against(committed, degraded))


def _board(metrics, status="ok", dataset_hash="h"):
    return {"dataset_hash": dataset_hash, "methods": {"m": {"status": status, "error": "boom", "metrics": metrics}}}


def _iv(value, low, high):
    return {"value": value, "low": low, "high": high, "n": 10}


def test_regression_tolerance_is_max_of_floor_and_ci_half_width():
    wide = _board({"f1": _iv(0.80, 0.70, 0.90)})
    assert check_against(wide, _board({"f1": _iv(0.75, 0.6, 0.9)})) == []
    [reg] = check_against(wide, _board({"f1": _iv(0.69, 0.6, 0.8)}))
    assert (reg.method, reg.metric, reg.tolerance) == ("m", "f1", pytest.approx(0.10))
    narrow = _board({"f1": _iv(0.80, 0.799, 0.801)})
    assert check_against(narrow, _board({"f1": _iv(0.795, 0.79, 0.80)})) == []
    [reg] = check_against(narrow, _board({"f1": _iv(0.785, 0.78, 0.79)}))
    assert reg.tolerance == pytest.approx(0.01)


def test_regression_direction_by_metric():
    committed = _board({"f1": _iv(0.8, 0.8, 0.8), "error_rate": _iv(0.03, 0.03, 0.03)})
    better = _board({"f1": _iv(0.9, 0.9, 0.9), "error_rate": _iv(0.01, 0.01, 0.01)})
    assert check_against(committed, better) == []
    worse = _board({"f1": _iv(0.8, 0.8, 0.8), "error_rate": _iv(0.05, 0.05, 0.05)})
    assert [r.metric for r in check_against(committed, worse)] == ["error_rate"]
    undefined = _board({"f1": {"value": None, "low": None, "high": None, "n": 0},
                        "error_rate": _iv(0.03, 0.03, 0.03)})
    assert [r.metric for r in check_against(committed, undefined)] == ["f1"]


def test_failed_or_missing_method_is_a_regression_and_datasets_must_match():
    committed = _board({"f1": _iv(0.8, 0.7, 0.9)})
    [reg] = check_against(committed, _board({}, status="failed"))
    assert reg.metric == "status" and "boom" in str(reg)
    [reg] = check_against(committed, {"dataset_hash": "h", "methods": {}})
    assert "missing" in str(reg)
    with pytest.raises(ValueError, match="dataset_hash"):
        check_against(committed, _board({"f1": _iv(0.8, 0.7, 0.9)}, dataset_hash="other"))


def test_select_methods():
    assert select_methods("all", ["a", "b"]) == ["a", "b"]
    assert select_methods(" b, a ", ["a", "b"]) == ["b", "a"]
    with pytest.raises(ValueError, match="--methods"):
        select_methods("a,zzz", ["a", "b"])


def test_bad_samples_and_budget_are_refused(samples):
    with pytest.raises(ValueError, match="image values must be in"):
        Sample(id="x", image=np.full((4, 4), 2.0), truth_mask=np.zeros((4, 4), bool), roi=np.ones((4, 4), bool))
    ids = np.ones((4, 4), np.int32)
    with pytest.raises(ValueError, match="veins must describe"):
        Sample(id="x", image=np.zeros((4, 4)), truth_mask=ids > 0, roi=ids > 0, vein_id_mask=ids)
    with pytest.raises(ValueError, match="timeout_s_per_frame"):
        run_leaderboard({"thresh": threshold}, samples, "h", 0.0, seed=0)

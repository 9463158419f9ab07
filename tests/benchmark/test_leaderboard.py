"""The leaderboard engine with fake detectors: scores, ranking, failures, files, regression check."""
import json
import os
import time
from dataclasses import dataclass, field

import numpy as np
import pytest

from benchmark.leaderboard import (
    Sample,
    as_sample,
    check_against,
    load_leaderboard,
    paired_comparisons,
    rank_methods,
    render_markdown,
    run_leaderboard,
    select_methods,
)
from benchmark.stats import bootstrap_ci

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
    assert set(strata) == {"fitzpatrick", "bmi", "band_nm", "image_vein_depth_mm", "vein_depth_mm", "vein_diameter_mm"}
    assert strata["bmi"]["[18.5, 25)"]["f1"]["n"] == 4
    # the vein-free image (s7, BMI 31) has F1 1; s4..s6 have 2/3
    assert strata["bmi"]["[30, inf)"]["f1"]["value"] == pytest.approx((3 * 2 / 3 + 1) / 4, abs=1e-12)
    assert set(strata["vein_depth_mm"]) == {"[1, 2)", "[3, 4)"}
    assert strata["vein_depth_mm"]["[3, 4)"]["vein_recall"]["n"] == 3  # vein 2 is in s1, s3, s5
    # per image: s1, s3, s5 hold both veins with equal pixel counts (mean depth 2.5 mm), s0, s2, s4, s6
    # vein 1 only (1.5 mm); the vein-free s7 has no depth
    by_depth = strata["image_vein_depth_mm"]
    assert list(by_depth) == ["[1, 2)", "[2, 3)"]
    assert (by_depth["[1, 2)"]["f1"]["n"], by_depth["[2, 3)"]["f1"]["n"]) == (4, 3)
    assert by_depth["[2, 3)"]["f1"]["value"] == pytest.approx(2 / 3, abs=1e-12)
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


def test_per_image_scores_and_the_paired_comparison_of_the_ranking(board):
    assert board["schema_version"] == 2 and board["sample_ids"] == [f"s{i}" for i in range(8)]
    thresh, halved = board["methods"]["thresh"]["per_image"], board["methods"]["halved"]["per_image"]
    assert set(thresh) == {"f1", "mcc"} and thresh["f1"] == pytest.approx([1.0] * 8, abs=1e-12)
    # halved: 2/3 on the seven vein images, 1 on the vein-free s7 (kept to 6 decimals)
    assert halved["f1"] == [0.666667] * 7 + [1.0]
    assert "per_image" not in board["methods"]["raises"]
    [pair] = board["pairs"]  # two successful methods: one adjacent pair, no rank 5
    assert (pair["rank_a"], pair["rank_b"], pair["a"], pair["b"], pair["metric"]) == (1, 2, "thresh", "halved", "f1")
    assert pair["difference"]["value"] == pytest.approx(7 / 3 / 8, abs=1e-6) and pair["difference"]["n"] == 8
    assert pair["differ"] and pair["difference"]["low"] > 0.0


def _records(per_image: dict[str, list[float]]) -> dict:
    return {name: {"status": "ok", "per_image": {"f1": list(values)},
                   "metrics": {"f1": bootstrap_ci(values, seed=0).to_dict()}}
            for name, values in per_image.items()}


def test_pairs_offset_differs_shuffle_does_not_and_top_meets_fifth():
    rng = np.random.default_rng(8)
    base = rng.uniform(0.2, 0.9, 40)
    scores = {
        "best": base + 0.3,            # far above everything: own intervals apart from the 5th
        "offset": base + 0.005,        # a constant 0.005 above "base" on every image
        "base": base,
        "shuffled": rng.permutation(base),  # same values, other images: same distribution
        "fifth": base - 0.2,
    }
    ranking = list(scores)
    pairs = paired_comparisons(_records(scores), ranking, seed=0, n_resamples=500)
    got = {(p["a"], p["b"]): p for p in pairs}
    assert [(p["rank_a"], p["rank_b"]) for p in pairs] == [(1, 2), (2, 3), (3, 4), (4, 5), (1, 5)]
    offset = got[("offset", "base")]
    assert offset["differ"] and offset["difference"]["value"] == pytest.approx(0.005, abs=1e-12)
    assert not offset["a_interval_above"]  # the unpaired intervals cannot tell them apart
    shuffle = got[("base", "shuffled")]
    assert not shuffle["differ"] and shuffle["difference"]["value"] == pytest.approx(0.0, abs=1e-12)
    top = got[("best", "fifth")]
    assert top["differ"] and top["a_interval_above"]
    assert len(paired_comparisons(_records(dict(list(scores.items())[:4])), ranking[:4], seed=0, n_resamples=500)) == 3


def test_markdown_answers_does_rank_k_beat_rank_k_plus_1(board):
    markdown = render_markdown(board)
    assert "## Does rank k beat rank k+1?" in markdown
    assert "| 1 vs 2 | thresh | halved | 0.292 [" in markdown and "| yes |" in markdown


def test_schema_1_files_still_load_and_check_and_others_are_refused(board, tmp_path):
    old = {key: value for key, value in json.loads(json.dumps(board)).items() if key not in ("pairs", "sample_ids")}
    old["schema_version"] = 1
    for rec in old["methods"].values():
        rec.pop("per_image", None)
    (tmp_path / "v1.json").write_text(json.dumps(old))
    loaded = load_leaderboard(tmp_path / "v1.json")
    assert check_against(loaded, board) == []
    assert "Does rank k beat" not in render_markdown(loaded) and "| 1 | thresh |" in render_markdown(loaded)
    (tmp_path / "v9.json").write_text(json.dumps({**old, "schema_version": 9}))
    with pytest.raises(ValueError, match=r"schema_version must be one of \[1, 2\], got 9"):
        load_leaderboard(tmp_path / "v9.json")


def test_frames_with_the_sample_fields_are_accepted(samples):
    @dataclass(frozen=True)
    class Frame:  # the plain data a dataset hands over (render.dataset.leaderboard.Frame)
        id: str
        image: np.ndarray
        truth_mask: np.ndarray
        roi: np.ndarray
        truth_centreline: np.ndarray | None = None
        vein_id_mask: np.ndarray | None = None
        veins: dict = field(default_factory=dict)
        meta: dict = field(default_factory=dict)

    frames = [Frame(**{k: getattr(s, k) for k in Frame.__dataclass_fields__}) for s in samples]
    assert isinstance(as_sample(frames[0]), Sample) and as_sample(samples[0]) is samples[0]
    from_frames = run_leaderboard({"thresh": threshold}, frames, "h", BUDGET_S, seed=0, n_resamples=200)
    from_samples = run_leaderboard({"thresh": threshold}, samples, "h", BUDGET_S, seed=0, n_resamples=200)
    assert from_frames["methods"]["thresh"]["metrics"] == from_samples["methods"]["thresh"]["metrics"]
    with pytest.raises(TypeError, match="lacks the Sample fields"):
        as_sample(object())
    with pytest.raises(ValueError, match="image values must be in"):
        as_sample(Frame("x", np.full((4, 4), 2.0), np.zeros((4, 4), bool), np.ones((4, 4), bool)))

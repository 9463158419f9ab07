"""Stratified leaderboard plots: the files are written beside leaderboard.md and linked, and the numbers
drawn are the JSON's (a detector that finds only the dark, shallow vein has recall 1 there, 0 deep)."""
from dataclasses import dataclass

import cv2
import numpy as np
import pytest

from benchmark.leaderboard import Sample, load_leaderboard, run_leaderboard, write_leaderboard
from benchmark.leaderboard_plots import FIGURES, panel_data, write_plots

SIZE = 32


@dataclass
class FakeVeinMap:
    mask: np.ndarray


def _samples() -> list[Sample]:
    """A dark shallow vein (id 1, top 0.7 mm) on every frame, a faint deep one (id 2, 4.5 mm) on odd frames."""
    rng = np.random.default_rng(1)
    roi = np.ones((SIZE, SIZE), bool)
    out = []
    for i in range(6):
        ids = np.zeros((SIZE, SIZE), np.int32)
        ids[4:8, :] = 1
        if i % 2:
            ids[20:24, :] = 2
        image = np.select([ids == 1, ids == 2], [0.3, 0.6], 0.8) + rng.normal(0.0, 0.01, ids.shape)
        out.append(Sample(id=f"s{i}", image=np.clip(image, 0, 1), truth_mask=ids > 0, roi=roi, vein_id_mask=ids,
                          veins={1: {"depth_mm": 0.7, "diameter_mm": 1.0}, 2: {"depth_mm": 4.5, "diameter_mm": 1.0}},
                          meta={"fitzpatrick": "II" if i < 3 else "V", "bmi": 21.0 + 3 * i, "band_nm": 940.0}))
    return out


def _threshold(level):
    def detect(image, mask=None):
        return FakeVeinMap(mask=(image < level) & mask)
    return detect


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    # eight methods, the best finding both veins; "t0.4" only the dark shallow one
    methods = {f"t{level}": _threshold(level) for level in (0.7, 0.4, 0.2, 0.1, 0.05, 0.04, 0.03, 0.02)}
    out = tmp_path_factory.mktemp("board")
    result = run_leaderboard(methods, _samples(), "plots-hash", 10.0, seed=0, n_resamples=200, out_dir=out)
    return result, out


def test_plot_files_are_written_beside_the_markdown_and_linked(board):
    result, out = board
    names = sorted(FIGURES)
    for name in names:
        picture = cv2.imread(str(out / name), cv2.IMREAD_COLOR)
        assert picture is not None and picture.shape[0] > 200 and picture.shape[1] > 400, name
    markdown = (out / "leaderboard.md").read_text()
    assert "## Plots" in markdown and all(f"]({name})" in markdown for name in names)
    assert not [p for p in out.iterdir() if "tmp" in p.name]
    assert load_leaderboard(out / "leaderboard.json") == result


def test_plotted_numbers_are_the_json_strata_of_the_top_six(board, tmp_path):
    result, _ = board
    drawn = write_plots(result, tmp_path)
    assert set(drawn) == set(FIGURES)
    depth_f1, recall = drawn["leaderboard_depth.png"]
    top6 = tuple(result["ranking"][:6])
    assert recall.methods == top6 and recall.stratum == "vein_depth_mm" and recall.metric == "vein_recall"
    assert recall.labels == ("[0, 1)", "[4, 5)")
    for i, name in enumerate(top6):
        strata = result["methods"][name]["strata"]["vein_depth_mm"]
        for j, label in enumerate(recall.labels):
            assert recall.value[i, j] == strata[label]["vein_recall"]["value"]
            assert recall.n[i, j] == strata[label]["vein_recall"]["n"]
    # the detectability curve: t0.7 finds both veins, t0.4 only the shallow one
    shallow_only = top6.index("t0.4")
    np.testing.assert_allclose(recall.value[top6.index("t0.7")], [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(recall.value[shallow_only], [1.0, 0.0], atol=1e-12)
    # F1 by the image's pixel-weighted vein depth: vein-1-only frames at 0.7 mm, two-vein frames at 2.6 mm
    assert depth_f1.labels == ("[0, 1)", "[2, 3)") and tuple(depth_f1.n[0]) == (3, 3)
    [fitz] = drawn["leaderboard_fitzpatrick.png"]
    assert fitz.labels == ("II", "V")
    lo, hi = (result["methods"]["t0.4"]["strata"]["fitzpatrick"]["V"]["f1"][k] for k in ("low", "high"))
    assert (fitz.low[shallow_only, 1], fitz.high[shallow_only, 1]) == (lo, hi)
    [bmi] = drawn["leaderboard_bmi.png"]
    assert bmi.labels == ("[18.5, 25)", "[25, 30)", "[30, inf)")


def test_a_stratum_nobody_has_draws_nothing(board, tmp_path):
    result, _ = board
    assert panel_data(result, "no_such_stratum", "f1") is None
    no_band = {**result, "methods": {name: {**rec, "strata": {k: v for k, v in rec.get("strata", {}).items()
                                                              if k != "band_nm"}}
                                     for name, rec in result["methods"].items()}}
    assert "leaderboard_band.png" not in write_plots(no_band, tmp_path)
    json_path, md_path = write_leaderboard(no_band, tmp_path / "quiet", plots=False)
    assert "## Plots" not in md_path.read_text() and not list((tmp_path / "quiet").glob("*.png"))


def test_the_figure_title_names_the_dataset_not_a_cut_of_its_recipe_hash():
    """A schema-2 hash is 'name:digest'; the title showed its first 12 characters ('bench-standa')."""
    from benchmark.leaderboard_plots import _dataset_label

    assert _dataset_label("bench-standard-test:97d16802abf4bef6") == "bench-standard-test (97d16802)"
    assert _dataset_label("f3f3e7a1b2c3d4e5f6") == "f3f3e7a1b2c3"

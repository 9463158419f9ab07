"""`veinbench papers --quick` end to end on tiny data: the vein-free twin's common random numbers,
the physical NIR-over-visible finding on the same subjects, and the written tables and figures."""
import json

import numpy as np
import pytest

from benchmark.papers.paper1 import Paper1Settings, paper1_scene
from benchmark.papers.reproduce import quick_settings, reproduce
from benchmark.papers.twin_render import render_twin
from benchmark.papers.vein_detection import vein_shadow
from render.camera_views import scaled_camera
from render.truth import camera_truth
from scenes import KernelSettings

FIGURES = ("paper1_segmentations", "paper1_position_errors", "paper2_detection", "paper2_trends", "paper2_groups",
           "paper2_shadows", "paper2_threshold", "paper2_frames")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("papers")
    return out, reproduce(out, quick_settings(), log=lambda message: None)


def test_twin_differs_from_the_frame_only_within_reach_of_the_veins():
    """The vein-free twin comes from the same kernel tables: skin farther from every vein than the
    shadow profiles reach (radius + 16 mm on the skin) is identical in both images, and the vein
    pixels are darker by more than 3 standard errors of the spread over the tables' batches."""
    settings = Paper1Settings(kernel=KernelSettings(kernel_photons=50_000, profile_photons_per_bin=2_000))
    scene = paper1_scene("fernandez2017-hand-dorsum", settings)
    camera = scaled_camera(next(c for c in scene.cameras if c.kind == "swir"), 0.25)
    truth = camera_truth(scene, camera)
    twin = render_twin(scene, camera, 940.0, seed=9)
    reach = max(v.radius_mm for v in scene.veins) + scene.render.kernel.profile_reach_mm
    far = truth.roi & (_distance_to_veins_mm(scene, truth) > reach + 1.0)
    assert far.sum() > 20
    np.testing.assert_array_equal(twin.with_veins[far], twin.without_veins[far])
    vein = (truth.vein_id > 0) & truth.roi
    shadow, se = vein_shadow(twin.with_passes, twin.without_passes, vein)
    assert shadow > 3 * se > 0, (shadow, se)


def _distance_to_veins_mm(scene, truth) -> np.ndarray:
    """Lateral distance (mm, in x-y) from each pixel's skin point to the nearest vein centreline sample."""
    skin = truth.surface_point_mm[..., :2]
    dense = [np.linspace(a, b, 50) for tube in scene.geometry().veins for a, b in zip(tube.points_mm[:-1], tube.points_mm[1:])]
    points = np.concatenate(dense)[:, :2]
    distance = np.full(skin.shape[:2], np.inf)
    for p in points:
        distance = np.minimum(distance, np.linalg.norm(skin - p, axis=-1))
    return np.where(truth.roi, distance, 0.0)


def test_nir_detects_more_veins_than_visible_on_the_same_subjects(quick):
    """Paper 2's finding: at 470 nm the light returns from the first ~0.5 mm, so veins 3 mm or deeper
    cast no shadow and none is detected; at 940 nm the shallow ones are."""
    _, docs = quick
    subjects = docs["paper2"]["subjects"]
    detected = {band: sum(v["observer_mm"] > 0 for r in subjects for v in r["bands"][band]["veins"].values())
                for band in ("940", "470")}
    assert detected["940"] > detected["470"] == 0, detected
    gain, variance = [], []
    for r in subjects:
        for name, nir in r["bands"]["940"]["veins"].items():
            vis = r["bands"]["470"]["veins"][name]
            assert vis["shadow"] < 0.005, (r["index"], name, vis)
            if r["layers_mm"][name] < 3.5:  # the veins 940 nm light reaches at 4 spp
                gain.append(nir["shadow"] - vis["shadow"])
                variance.append(nir["shadow_se"] ** 2 + vis["shadow_se"] ** 2)
    assert len(gain) >= 2
    assert np.mean(gain) > 3 * np.sqrt(np.sum(variance)) / len(gain), (gain, variance)


def test_outputs_hold_both_papers_tables_and_figures(quick):
    out, docs = quick
    for name in FIGURES:
        data = (out / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name
    on_disk = json.loads((out / "paper1.json").read_text())
    assert on_disk["table1"] == json.loads(json.dumps(docs["paper1"]["table1"]))
    readme = (out / "README.md").read_text()
    for row in docs["paper1"]["table1"]:
        assert f"{row['tp_percent']:.1f} / {row['paper_tp_percent']:.1f}" in readme  # ours beside the paper's
    overall = docs["paper2"]["summary"]["overall"]
    assert f"| ≥ 1 of 3 veins | 98.0 % | 75.2 % | {100 * overall['940']['at_least_1']:.1f} %" in readme
    assert "veinbench papers --out results/papers" in readme and "Quick run" in readme
    assert len(docs["paper2"]["subjects"]) == quick_settings().paper2.population.size


def test_one_paper_alone_keeps_the_other_papers_numbers(quick, tmp_path):
    """`veinbench papers --only paper1` reruns paper 1 and takes paper 2 from the JSON already there,
    saying so in the README; without that JSON, or with one from a full run, it refuses."""
    out, _ = quick
    paper2_before = (out / "paper2.json").read_bytes()
    docs = reproduce(out, quick_settings(), log=lambda message: None, only="paper1")
    assert (out / "paper2.json").read_bytes() == paper2_before
    assert docs["context"]["reused"] == "paper2"
    assert "(paper 2 from an earlier run, code " in (out / "README.md").read_text()
    with pytest.raises(ValueError, match="only: paper1 alone needs paper2.json"):
        reproduce(tmp_path, quick_settings(), log=lambda message: None, only="paper1")
    full = json.loads(paper2_before)
    full["context"]["quick"] = False
    (tmp_path / "paper2.json").write_text(json.dumps(full))
    with pytest.raises(ValueError, match="is from a full run"):
        reproduce(tmp_path, quick_settings(), log=lambda message: None, only="paper1")

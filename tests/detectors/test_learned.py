"""The learned baseline: trained only on veinbench (phantom) data, weights as a generated artefact."""
from __future__ import annotations

import numpy as np
import pytest

import detectors
from detectors.learned import model as learned_model
from detectors.learned import train as learned_train


@pytest.fixture(scope="module")
def weights(tmp_path_factory, phantom):
    """A small model trained in seconds on two phantom frames (other seeds than the test scene)."""
    pairs = phantom.training_pairs(n_images=2, seed=1000)
    trained = learned_train.train(pairs, hidden=(16,), samples_per_class=4000, max_iter=60, seed=0, source="phantom")
    path = tmp_path_factory.mktemp("learned") / "learned_pixel.npz"
    trained.save(path)
    return path


def test_learned_baseline_exceeds_the_floors_on_an_unseen_scene(weights, easy_scene, phantom):
    veins = detectors.get("learned_pixel", weights=str(weights))(easy_scene.image, easy_scene.skin)
    precision, recall = phantom.precision_recall(veins.mask, easy_scene.truth, easy_scene.skin)
    assert precision >= 0.85 and recall >= 0.85, (precision, recall)  # measured 0.96 / 0.99 with the full training
    assert veins.params["weights"] == str(weights)  # the weights file used is recorded


def test_weights_round_trip_exactly_without_pickle(weights, easy_scene, tmp_path):
    loaded = learned_model.load(weights)
    copy = tmp_path / "copy.npz"
    loaded.save(copy)
    again = learned_model.load(copy)
    image = easy_scene.image[:128, :160]
    np.testing.assert_array_equal(loaded.probability(image), again.probability(image))
    assert again.metadata["source"] == "phantom" and again.metadata["seed"] == 0
    assert copy.stat().st_size < 1_000_000  # small enough to keep anywhere; still not committed
    assert not list(tmp_path.glob("*.tmp"))  # written atomically


def test_missing_weights_say_how_to_train(tmp_path, monkeypatch):
    monkeypatch.setenv(learned_model.CACHE_ENV, str(tmp_path))
    expected = tmp_path / "detectors" / "learned_pixel.npz"
    assert learned_model.default_weights_path() == expected
    with pytest.raises(ValueError, match=r"no weights at .*learned_pixel.npz; train them with `python -m detectors.learned.train"):
        detectors.get("learned_pixel")
    with pytest.raises(FileNotFoundError, match="train them with"):
        learned_model.load(expected)


def test_training_from_a_folder_of_image_mask_pairs(tmp_path, phantom):
    from detectors.cli import write_png

    for i, (image, mask) in enumerate(phantom.training_pairs(n_images=2, seed=2000)):
        write_png(tmp_path / f"frame{i}_image.png", np.rint(image * 65535).astype(np.uint16))
        write_png(tmp_path / f"frame{i}_mask.png", mask.astype(np.uint8) * 255)
    pairs = learned_train.load_pairs(str(tmp_path))
    assert len(pairs) == 2 and pairs[0][1].dtype == bool and pairs[0][1].any()
    with pytest.raises(ValueError, match="neither a folder of image/mask pairs nor FILE.py:FUNCTION"):
        learned_train.load_pairs(str(tmp_path / "missing"))

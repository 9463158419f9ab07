"""The learned baseline: trained only on veinbench (phantom) data, weights as a generated artefact."""
from __future__ import annotations

import hashlib
import shutil

import numpy as np
import pytest

import detectors
from detectors.learned import model as learned_model
from detectors.learned import train as learned_train


@pytest.fixture(scope="module")
def weights(learned_weights):
    """A small model trained in seconds on two phantom frames (conftest)."""
    return learned_weights


def test_learned_baseline_exceeds_the_floors_on_an_unseen_scene(weights, easy_scene, phantom):
    veins = detectors.get("learned_pixel", weights=str(weights))(easy_scene.image, easy_scene.skin)
    precision, recall = phantom.precision_recall(veins.mask, easy_scene.truth, easy_scene.skin)
    assert precision >= 0.85 and recall >= 0.85, (precision, recall)  # measured 0.96 / 0.99 with the full training
    # the weights file used is recorded by its content, not by this machine's path
    assert veins.params["weights"] == "sha256:" + hashlib.sha256(weights.read_bytes()).hexdigest()


def test_cached_weights_are_recorded_relative_to_the_cache_and_load_back(weights, tmp_path, monkeypatch, easy_scene):
    monkeypatch.setenv(learned_model.CACHE_ENV, str(tmp_path))
    cached = learned_model.default_weights_path()
    cached.parent.mkdir(parents=True)
    shutil.copyfile(weights, cached)
    image = easy_scene.image[:128, :160]
    recorded = detectors.get("learned_pixel")(image).params
    assert recorded["weights"] == "learned_pixel.npz" and str(tmp_path) not in str(recorded)
    again = detectors.get("learned_pixel", **recorded)  # the recorded parameters name the same file
    assert again.params.weights == str(cached)
    np.testing.assert_array_equal(again(image).score, detectors.get("learned_pixel", weights=str(weights))(image).score)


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


def _stripe_examples(n_images: int = 3, seed: int = 0, size: int = 48):
    """(image, truth, roi) triples: skin at 0.7 with a dark 5-px horizontal vein at a random row, noise
    0.01; the ROI leaves a 4-px border out."""
    rng = np.random.default_rng(seed)
    roi = np.zeros((size, size), bool)
    roi[4:-4, 4:-4] = True
    out = []
    for _ in range(n_images):
        truth = np.zeros((size, size), bool)
        row = int(rng.integers(10, size - 15))
        truth[row:row + 5, :] = True
        image = np.clip(np.where(truth, 0.45, 0.7) + rng.normal(0.0, 0.01, truth.shape), 0.0, 1.0)
        out.append((image.astype(np.float32), truth, roi))
    return out


TINY = {"hidden": (8,), "samples_per_class": 10_000, "max_iter": 60}  # every ROI pixel of a 48 px frame


class _Counting:
    """The training-set callable, counting how often ensure_weights asks for it."""

    def __init__(self, examples):
        self.examples, self.calls = examples, 0

    def __call__(self):
        self.calls += 1
        return self.examples


def test_ensure_weights_trains_once_then_reuses_the_cache(tmp_path, capsys):
    from detectors.learned import ensure_weights

    source = _Counting(_stripe_examples())
    path = ensure_weights(source, "stripes/train@v1", cache_dir=tmp_path, **TINY)
    assert source.calls == 1 and path.parent == tmp_path and path.name.startswith("learned_pixel-")
    assert "no cached weights (first use); training on 'stripes/train@v1'" in capsys.readouterr().out
    mtime = path.stat().st_mtime_ns
    assert ensure_weights(source, "stripes/train@v1", cache_dir=tmp_path, **TINY) == path
    assert source.calls == 1 and path.stat().st_mtime_ns == mtime and capsys.readouterr().out == ""
    meta = learned_model.load(path).metadata
    assert meta["identity"] == "stripes/train@v1" and meta["images"] == 3 and meta["seed"] == 0
    # every pixel inside the 40 x 40 px ROI is sampled, none of the border
    assert meta["samples"] == 3 * 40 * 40
    # another training set (or other settings) gets its own file
    other = ensure_weights(source, "stripes/train@v2", cache_dir=tmp_path, progress=False, **TINY)
    assert other != path and source.calls == 2
    assert not list(tmp_path.glob("*.tmp"))


def test_ensured_weights_detect_and_record_their_content_hash(tmp_path, monkeypatch):
    from benchmark.leaderboard import Sample, run_leaderboard
    from detectors.learned import ensure_weights, weights_sha256

    monkeypatch.setenv(learned_model.CACHE_ENV, str(tmp_path))
    path = ensure_weights(lambda: _stripe_examples(4, seed=1), "stripes", progress=False, **TINY)
    assert path.parent == tmp_path / "detectors"  # the default cache folder
    held_out = _stripe_examples(2, seed=99)
    detector = detectors.get("learned_pixel", weights=str(path))
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    assert weights_sha256(path) == digest
    for image, truth, roi in held_out:
        veins = detector(image, roi)
        tp = (veins.mask & truth & roi).sum()
        assert tp / max(veins.mask.sum(), 1) > 0.9 and tp / (truth & roi).sum() > 0.9
    assert veins.params["weights"] == path.name and veins.params["weights_sha256"] == digest
    assert str(tmp_path) not in str(veins.params)
    again = detectors.get("learned_pixel", **veins.params)  # the recorded parameters load back ...
    assert again.params.weights == str(path)
    with pytest.raises(ValueError, match="weights_sha256: .* has sha256"):  # ... and only onto the same bytes
        detectors.get("learned_pixel", **{**veins.params, "weights_sha256": "0" * 64})
    samples = [Sample(id=f"h{i}", image=image.astype(float), truth_mask=truth, roi=roi)
               for i, (image, truth, roi) in enumerate(held_out)]
    board = run_leaderboard({"learned_pixel": detector}, samples, "h", 30.0, seed=0, n_resamples=100)
    assert board["methods"]["learned_pixel"]["params"]["weights_sha256"] == digest


def test_corrupted_cache_is_retrained_and_bad_training_sets_are_refused(tmp_path, capsys):
    from detectors.learned import ensure_weights

    examples = _stripe_examples()
    source = _Counting(examples)
    path = ensure_weights(source, "stripes", cache_dir=tmp_path, progress=False, **TINY)
    trained = learned_model.load(path)
    path.write_bytes(b"not a zip file")
    assert ensure_weights(source, "stripes", cache_dir=tmp_path, **TINY) == path and source.calls == 2
    assert "cached weights unreadable" in capsys.readouterr().out
    # seeded: the retrained weights equal the first ones
    for w, w_again in zip(trained.weights, learned_model.load(path).weights):
        np.testing.assert_array_equal(w, w_again)
    with pytest.raises(ValueError, match="identity must be a non-empty string"):
        ensure_weights(source, " ", cache_dir=tmp_path)
    no_veins = [(image, np.zeros_like(truth), roi) for image, truth, roi in examples]
    with pytest.raises(ValueError, match="must hold both vein and non-vein pixels"):
        ensure_weights(lambda: no_veins, "empty", cache_dir=tmp_path, progress=False, **TINY)
    with pytest.raises(ValueError, match="example 0 has image, mask and roi shapes"):
        ensure_weights(lambda: [(examples[0][0], examples[0][1], np.ones((3, 3), bool))], "bad", cache_dir=tmp_path,
                       progress=False, **TINY)
    assert not (tmp_path / "learned_pixel-empty.npz").exists()

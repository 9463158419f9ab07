"""Train the learned baseline (`learned_pixel`) on veinbench images with known vein masks.

    python -m detectors.learned.train --source SOURCE [--out WEIGHTS.npz] [--seed 0] ...

SOURCE (pluggable) is either
- `FILE.py:FUNCTION` or `package.module:FUNCTION`: a callable returning (image, vein_mask) pairs, e.g.
  `tests/detectors/phantom.py:training_pairs` (the phantom, until rendered data exists), or
- a folder of `NAME_image.png` + `NAME_mask.png` pairs (8/16-bit PNG or .npy; mask non-zero = vein).
Pixels are sampled class-balanced from every image (inside its ROI when the pairs carry one, as
(image, mask, roi) triples); features are standardised; a small MLP
(scikit-learn, ReLU, Adam, early stopping) is fitted; the weights are written atomically as .npz.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from detectors.image_io import read_image
from detectors.learned.features import FeatureConfig, pixel_features
from detectors.learned.model import PixelModel, default_weights_path

Pair = tuple[np.ndarray, np.ndarray]
#: A training pair, optionally with the region of interest the pixels are drawn from: (image, mask[, roi]).
Example = tuple[np.ndarray, ...]


def _callable_source(spec: str) -> Iterable[Pair]:
    target, _, function = spec.rpartition(":")
    if target.endswith(".py"):
        path = Path(target)
        if not path.is_file():
            raise ValueError(f"source: no file {path}")
        module_spec = importlib.util.spec_from_file_location(f"veinbench_training_source_{path.stem}", path)
        module = importlib.util.module_from_spec(module_spec)
        sys.modules[module_spec.name] = module
        module_spec.loader.exec_module(module)
    else:
        module = importlib.import_module(target)
    if not callable(getattr(module, function, None)):
        raise ValueError(f"source: {target} has no callable '{function}'")
    return getattr(module, function)()


def _folder_source(folder: Path) -> Iterable[Pair]:
    images = sorted(p for p in folder.iterdir() if p.stem.endswith("_image"))
    if not images:
        raise ValueError(f"source: no NAME_image.png/.npy files in {folder}")
    for image_path in images:
        mask_path = image_path.with_name(image_path.stem[: -len("_image")] + "_mask" + image_path.suffix)
        if not mask_path.is_file():
            raise ValueError(f"source: {image_path.name} has no mask {mask_path.name}")
        yield read_image(image_path), read_image(mask_path) > 0


def load_pairs(source: str) -> list[Pair]:
    """The (image, mask) pairs of a SOURCE (see the module docstring), checked."""
    if Path(source).is_dir():
        pairs = list(_folder_source(Path(source)))
    elif ":" in source:
        pairs = list(_callable_source(source))
    else:
        raise ValueError(f"source: '{source}' is neither a folder of image/mask pairs nor FILE.py:FUNCTION / module:FUNCTION")
    if not pairs:
        raise ValueError(f"source: '{source}' gave no (image, mask) pairs")
    for i, (image, mask) in enumerate(pairs):
        if np.shape(image) != np.shape(mask) or np.ndim(image) != 2:
            raise ValueError(f"source: pair {i} has image shape {np.shape(image)} and mask shape {np.shape(mask)}")
    return pairs


def sample_pixels(
    pairs: Iterable[Example],
    config: FeatureConfig,
    samples_per_class: int,
    rng: np.random.Generator,
    on_image: Callable[[], None] | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Class-balanced feature samples: up to `samples_per_class` vein and background pixels per image
    (inside the ROI of an (image, mask, roi) triple); returns features, labels and the image count.
    `on_image` is called after each image (progress)."""
    xs, ys, count = [], [], 0
    for i, example in enumerate(pairs):
        if len(example) not in (2, 3):
            raise ValueError(f"source: example {i} must be (image, mask) or (image, mask, roi), got {len(example)} items")
        image, mask = example[0], example[1]
        roi = np.ones(np.shape(mask), bool) if len(example) == 2 else np.asarray(example[2], dtype=bool)
        if np.ndim(image) != 2 or np.shape(image) != np.shape(mask) or roi.shape != np.shape(mask):
            raise ValueError(f"source: example {i} has image, mask and roi shapes {np.shape(image)}, "
                             f"{np.shape(mask)} and {roi.shape}; they must be one (H, W)")
        feats = pixel_features(np.asarray(image, dtype=np.float32), config)
        feats = feats.reshape(-1, feats.shape[-1])
        labels = np.asarray(mask, dtype=bool).ravel()
        inside = roi.ravel()
        for value in (True, False):
            where = np.flatnonzero((labels == value) & inside)
            take = rng.choice(where, size=min(samples_per_class, where.size), replace=False)
            xs.append(feats[take])
            ys.append(np.full(take.size, value))
        count += 1
        if on_image is not None:
            on_image()
    if count == 0:
        raise ValueError("source: gave no training examples")
    return np.concatenate(xs), np.concatenate(ys), count


def train(
    pairs: Iterable[Example],
    config: FeatureConfig = FeatureConfig(),
    hidden: tuple[int, ...] = (32, 16),
    samples_per_class: int = 20000,
    max_iter: int = 200,
    seed: int = 0,
    source: str = "",
    on_image: Callable[[], None] | None = None,
    extra_metadata: dict | None = None,
) -> PixelModel:
    """Fit the MLP on sampled pixels of `pairs` ((image, mask) or (image, mask, roi), iterated once);
    every random choice follows `seed`. `on_image` is called after each image's features (progress);
    `extra_metadata` is stored with the weights."""
    import sklearn  # imported here: the CLI builds this module's parser on every `veinbench` call
    from sklearn.neural_network import MLPClassifier
    from sklearn.preprocessing import StandardScaler

    rng = np.random.default_rng(seed)
    x, y, n_images = sample_pixels(pairs, config, samples_per_class, rng, on_image)
    if y.all() or not y.any():
        raise ValueError("source: the training masks must hold both vein and non-vein pixels")
    scaler = StandardScaler().fit(x)
    scale = np.where(scaler.scale_ > 0, scaler.scale_, 1.0)
    mlp = MLPClassifier(
        hidden_layer_sizes=hidden,
        alpha=1e-3,
        batch_size=256,
        max_iter=max_iter,
        early_stopping=True,
        n_iter_no_change=8,
        random_state=seed,
    )
    mlp.fit((x - scaler.mean_) / scale, y)
    return PixelModel(
        weights=tuple(w.astype(np.float32) for w in mlp.coefs_),
        biases=tuple(b.astype(np.float32) for b in mlp.intercepts_),
        feature_mean=scaler.mean_.astype(np.float32),
        feature_scale=scale.astype(np.float32),
        features=config,
        metadata={
            **(extra_metadata or {}),
            "source": source,
            "images": n_images,
            "samples": int(y.size),
            "hidden": list(hidden),
            "epochs": int(mlp.n_iter_),
            "validation_accuracy": float(mlp.best_validation_score_),
            "seed": seed,
            "sklearn": sklearn.__version__,
        },
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The training options (shared by `python -m detectors.learned.train` and `veinbench train-learned`)."""
    parser.add_argument("--source", required=True, help="FILE.py:FUNCTION, module:FUNCTION or a folder of NAME_image/NAME_mask pairs")
    parser.add_argument("--out", type=Path, default=None, help=f"weights file (default {default_weights_path()})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the pixel sampling and of the MLP")
    parser.add_argument("--samples-per-class", type=int, default=20000, help="vein and non-vein pixels sampled per image")
    parser.add_argument("--hidden", type=int, nargs="+", default=[32, 16], help="hidden layer sizes")
    parser.add_argument("--max-iter", type=int, default=200, help="most training epochs")


def run_from_args(args: argparse.Namespace) -> int:
    """Train from parsed arguments, write the weights and print a one-line summary."""
    for name, value, low in (("samples-per-class", args.samples_per_class, 10), ("max-iter", args.max_iter, 1)):
        if value < low:
            raise ValueError(f"--{name}: must be >= {low}, got {value}")
    if any(h < 1 or h > 1024 for h in args.hidden):
        raise ValueError(f"--hidden: sizes must lie in [1, 1024], got {args.hidden}")
    out = args.out or default_weights_path()
    start = time.perf_counter()
    pairs = load_pairs(args.source)
    model = train(pairs, hidden=tuple(args.hidden), samples_per_class=args.samples_per_class,
                  max_iter=args.max_iter, seed=args.seed, source=args.source)
    model.save(out)
    meta = model.metadata
    print(
        f"learned_pixel: trained on {meta['images']} images ({meta['samples']} pixels, {meta['epochs']} epochs, "
        f"validation accuracy {meta['validation_accuracy']:.3f}) in {time.perf_counter() - start:.1f} s -> {out}"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m detectors.learned.train", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_from_args(args)
    except ValueError as err:
        print(f"train: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

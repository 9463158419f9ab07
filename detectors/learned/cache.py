"""Learned weights on first use: trained from a caller's training set when missing, cached by the set's identity.

    path = ensure_weights(lambda: train_split_examples(), identity="bench-standard/train@<recipe hash>")
    detector = detectors.get("learned_pixel", weights=str(path))

The file is `learned_pixel-<key>.npz` in the cache folder ($VEINBENCH_CACHE/detectors), `<key>` the
first 16 hex digits of the sha256 of the identity and the training settings, so another training set
or other settings never reuse it. A cached file that cannot be read, or whose recorded identity is
not the caller's, is retrained. Results record the weights by their content hash (the method's
`weights_sha256` parameter, :func:`weights_sha256`).
"""
from __future__ import annotations

import hashlib
import json
import time
import zipfile
from collections.abc import Callable, Iterable
from functools import lru_cache
from pathlib import Path

import numpy as np

from detectors.learned.features import FeatureConfig
from detectors.learned.model import default_weights_path, load
from detectors.learned.train import Example, train

#: Pixels per class kept over the whole training set (the per-image share is this over the image count).
TOTAL_SAMPLES_PER_CLASS = 200_000
#: Per-image samples per class when the training set's size is unknown (an iterator).
DEFAULT_SAMPLES_PER_CLASS = 2000


def weights_sha256(path: Path) -> str:
    """Hex sha256 of the weights file's bytes (how results record which weights ran); cached per
    resolved path and modification time, as a detector records it on every frame."""
    resolved = Path(path).resolve()
    return _sha256(str(resolved), resolved.stat().st_mtime_ns)


@lru_cache(maxsize=8)
def _sha256(path: str, mtime_ns: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def training_key(identity: str, settings: dict) -> str:
    """16 hex digits naming a training run: the sha256 of the identity and the settings (JSON, sorted)."""
    text = json.dumps({"identity": identity, "settings": settings}, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def cached_weights_path(identity: str, settings: dict, cache_dir: Path | None = None) -> Path:
    """Where :func:`ensure_weights` keeps the weights of `identity` trained with `settings`."""
    folder = Path(cache_dir) if cache_dir is not None else default_weights_path().parent
    return folder / f"learned_pixel-{training_key(identity, settings)}.npz"


def ensure_weights(
    pairs: Callable[[], Iterable[Example]],
    identity: str,
    *,
    cache_dir: Path | None = None,
    progress: bool = True,
    seed: int = 0,
    hidden: tuple[int, ...] = (32, 16),
    samples_per_class: int | None = None,
    max_iter: int = 200,
) -> Path:
    """The cached weights file of the training set `identity`, trained from `pairs()` when missing.

    `pairs` is called only when training is needed and yields (image, truth_mask, roi) triples
    (image float HxW in [0, 1], masks bool HxW; (image, truth_mask) pairs train on the whole frame).
    `identity` is the caller's name for the training set (e.g. a recipe hash and split); it and the
    training settings choose the file (:func:`cached_weights_path`) and are stored in it.
    `samples_per_class` per image defaults to TOTAL_SAMPLES_PER_CLASS / images (within [200, 20000])
    when `pairs()` has a length, else DEFAULT_SAMPLES_PER_CLASS. Training is seeded by `seed` and
    written atomically; `progress` prints a line and a progress bar while it runs.
    """
    if not isinstance(identity, str) or not identity.strip():
        raise ValueError(f"identity must be a non-empty string naming the training set, got {identity!r}")
    settings = {"seed": seed, "hidden": list(hidden), "samples_per_class": samples_per_class,
                "max_iter": max_iter, "features": FeatureConfig().model_dump()}
    path = cached_weights_path(identity, settings, cache_dir)
    stale = _stale_reason(path, identity)
    if stale is None:
        return path
    examples = pairs()
    n_images = len(examples) if hasattr(examples, "__len__") else None
    per_image = samples_per_class or (
        DEFAULT_SAMPLES_PER_CLASS if not n_images else int(np.clip(TOTAL_SAMPLES_PER_CLASS // n_images, 200, 20000)))
    if progress:
        print(f"learned_pixel: {stale}; training on {identity!r} "
              f"({n_images if n_images is not None else 'all'} images, seed {seed}) -> {path}", flush=True)
    start = time.perf_counter()
    with _Progress(progress, n_images) as advance:
        model = train(examples, hidden=tuple(hidden), samples_per_class=per_image, max_iter=max_iter, seed=seed,
                      source=identity, on_image=advance,
                      extra_metadata={"identity": identity, "training_key": path.stem.split("-", 1)[1]})
    model.save(path)
    if progress:
        meta = model.metadata
        print(f"learned_pixel: trained on {meta['images']} images ({meta['samples']} pixels, {meta['epochs']} epochs, "
              f"validation accuracy {meta['validation_accuracy']:.3f}) in {time.perf_counter() - start:.1f} s; "
              f"sha256 {weights_sha256(path)[:16]}", flush=True)
    return path


def _stale_reason(path: Path, identity: str) -> str | None:
    """None when `path` holds readable weights trained for `identity`, else why they must be trained."""
    if not path.is_file():
        return "no cached weights (first use)"
    try:
        recorded = load(path).metadata.get("identity")
    except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile) as err:  # truncated or foreign
        return f"cached weights unreadable ({type(err).__name__}: {err})"
    if recorded != identity:
        return f"cached weights were trained for {recorded!r}"
    return None


class _Progress:
    """Context manager yielding a per-image `advance()` callback: a rich bar when enabled, else a no-op."""

    def __init__(self, enabled: bool, total: int | None):
        self.enabled, self.total, self.bar = enabled, total, None

    def __enter__(self) -> Callable[[], None]:
        if not self.enabled:
            return lambda: None
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.bar = Progress(TextColumn("learned_pixel features"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
        task = self.bar.add_task("features", total=self.total)
        self.bar.start()
        return lambda: self.bar.advance(task)

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.stop()

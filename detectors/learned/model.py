"""The learned baseline's weights: a small MLP (trained by scikit-learn) stored as plain NumPy arrays.

The file is an .npz of the layer matrices, biases, feature standardisation and a JSON metadata string
(feature configuration, training source, seed, sample counts, scikit-learn version); loading it needs
no pickle. Inference is the MLP's forward pass: ReLU hidden layers, logistic output.
"""
from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from detectors.learned.features import FeatureConfig, pixel_features

#: The environment variable that moves veinbench's cache (default ~/.cache/veinbench).
CACHE_ENV = "VEINBENCH_CACHE"

#: How to produce the weights (quoted in the error raised when they are missing).
TRAIN_COMMAND = "python -m detectors.learned.train --source tests/detectors/phantom.py:training_pairs"


def default_weights_path() -> Path:
    """$VEINBENCH_CACHE/detectors/learned_pixel.npz, the cache defaulting to ~/.cache/veinbench."""
    root = Path(os.environ[CACHE_ENV]) if os.environ.get(CACHE_ENV) else Path.home() / ".cache" / "veinbench"
    return root / "detectors" / "learned_pixel.npz"


@dataclass(frozen=True)
class PixelModel:
    """Weights and biases per layer, feature standardisation, feature configuration and metadata."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    feature_mean: np.ndarray
    feature_scale: np.ndarray
    features: FeatureConfig
    metadata: dict[str, Any] = field(default_factory=dict)

    def probability(self, image: np.ndarray) -> np.ndarray:
        """P(vein) of every pixel, float32 of the image's shape."""
        feats = pixel_features(image, self.features)
        x = (feats.reshape(-1, feats.shape[-1]) - self.feature_mean) / self.feature_scale
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            x = np.maximum(x @ w + b, 0.0)
        logit = (x @ self.weights[-1] + self.biases[-1]).ravel()
        return (1.0 / (1.0 + np.exp(-np.clip(logit, -60, 60)))).astype(np.float32).reshape(image.shape)

    def save(self, path: Path) -> None:
        """Write the .npz atomically (temporary name, then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {"feature_mean": self.feature_mean, "feature_scale": self.feature_scale}
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            arrays[f"weight_{i}"], arrays[f"bias_{i}"] = w, b
        meta = {"features": self.features.model_dump(), "layers": len(self.weights), **self.metadata}
        arrays["metadata"] = np.array(json.dumps(meta))
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_bytes(buffer.getvalue())
        os.replace(tmp, path)


def missing_weights_message(path: Path) -> str:
    """The error text for absent weights: where they were looked for and how to train them."""
    return f"no weights at {path}; train them with `{TRAIN_COMMAND} --out {path}` (or pass weights=PATH)"


def load(path: Path) -> PixelModel:
    """Read weights written by `PixelModel.save` (FileNotFoundError says how to train them)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(missing_weights_message(path))
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
        layers = int(meta.pop("layers"))
        features = FeatureConfig(**meta.pop("features"))
        return PixelModel(
            weights=tuple(data[f"weight_{i}"] for i in range(layers)),
            biases=tuple(data[f"bias_{i}"] for i in range(layers)),
            feature_mean=data["feature_mean"],
            feature_scale=data["feature_scale"],
            features=features,
            metadata=meta,
        )

"""The learned baseline as a registered method: `learned_pixel` (weights from `detectors.learned.train`).

The weights file used is recorded in the results without naming this machine: a file in the cache's
`detectors/` folder as its path relative to that folder (e.g. `learned_pixel.npz`, which `weights=`
accepts back), any other file as `sha256:<hex digest of its bytes>`; `weights_sha256` always records
the file's content hash, and a recorded hash given back must match the file.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
from pydantic import Field, field_serializer, field_validator, model_validator

from detectors.learned.cache import weights_sha256 as content_sha256
from detectors.learned.model import PixelModel, default_weights_path, load, missing_weights_message
from detectors.registry import Method, Params
from detectors.veinmap import VeinMap


def cache_folder() -> Path:
    """The cache folder of the weights ($VEINBENCH_CACHE/detectors, default ~/.cache/veinbench/detectors)."""
    return default_weights_path().parent


def resolve_weights(value: str) -> Path:
    """The weights file named by `value`: '' the cache's default file; a relative path that is not a file
    in the working directory is looked up in the cache folder (how results record cached weights)."""
    if not value:
        return default_weights_path()
    path = Path(value)
    if not path.is_file() and not path.is_absolute() and (cache_folder() / path).is_file():
        return cache_folder() / path
    return path


def recorded_weights(path: Path) -> str:
    """How results name the weights file `path`: relative to the cache folder, else its sha256."""
    resolved = Path(path).resolve()
    try:
        return resolved.relative_to(cache_folder().resolve()).as_posix()
    except ValueError:
        return "sha256:" + content_sha256(resolved)


class LearnedPixelParams(Params):
    """Parameters of the learned pixel classifier."""

    weights: str = Field(
        "",
        validate_default=True,
        description="path of the .npz weights ('' = the cache's default file; a relative path may be inside the cache folder)",
    )
    weights_sha256: str = Field(
        "",
        pattern=r"^([0-9a-f]{64})?$",
        description="sha256 (hex) of the weights file's bytes; recorded by every run, checked when given",
    )
    threshold: float = Field(0.5, gt=0.0, lt=1.0, description="vein when P(vein) exceeds this")

    @field_validator("weights")
    @classmethod
    def _exists(cls, value: str) -> str:
        path = resolve_weights(value)
        if not path.is_file():
            raise ValueError(missing_weights_message(path))
        return str(path)

    @model_validator(mode="after")
    def _hash_matches(self) -> "LearnedPixelParams":
        if self.weights_sha256 and self.weights_sha256 != content_sha256(Path(self.weights)):
            raise ValueError(f"weights_sha256: {self.weights} has sha256 {content_sha256(Path(self.weights))}, "
                             f"not the given {self.weights_sha256}")
        return self

    @field_serializer("weights")
    def _recorded(self, value: str) -> str:
        return recorded_weights(Path(value))

    @field_serializer("weights_sha256")
    def _content(self, value: str) -> str:
        return content_sha256(Path(self.weights))


@lru_cache(maxsize=4)
def _model(path: str, mtime_ns: int) -> PixelModel:
    return load(Path(path))


def run(image: np.ndarray, roi: np.ndarray, params: LearnedPixelParams) -> VeinMap:
    path = Path(params.weights)
    probability = _model(str(path), path.stat().st_mtime_ns).probability(image)
    return VeinMap(mask=roi & (probability > params.threshold), score=probability)


METHODS = (
    Method(
        name="learned_pixel",
        run=run,
        params=LearnedPixelParams,
        summary="MLP pixel classifier on multi-scale Gaussian/Hessian features, trained on veinbench data",
    ),
)

"""The learned baseline as a registered method: `learned_pixel` (weights from `detectors.learned.train`)."""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
from pydantic import Field, field_validator

from detectors.learned.model import PixelModel, default_weights_path, load, missing_weights_message
from detectors.registry import Method, Params
from detectors.veinmap import VeinMap


class LearnedPixelParams(Params):
    """Parameters of the learned pixel classifier."""

    weights: str = Field("", validate_default=True, description="path of the .npz weights ('' = the cache's default file)")
    threshold: float = Field(0.5, gt=0.0, lt=1.0, description="vein when P(vein) exceeds this")

    @field_validator("weights")
    @classmethod
    def _exists(cls, value: str) -> str:
        path = Path(value) if value else default_weights_path()
        if not path.is_file():
            raise ValueError(missing_weights_message(path))
        return str(path)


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

"""`VeinMap`: what every vein-extraction method returns."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class VeinMap:
    """A vein segmentation of one image.

    mask: boolean array of the image's shape, True on vein pixels.
    score: optional float array of the same shape, larger where a pixel looks more like a vein
        (each method's own response: curvature score, vesselness, probability, ...).
    centreline: optional boolean array of the same shape, one-pixel-wide vein centrelines.
    method, params: the registered method name and its validated parameters, so results can record them.
    """

    mask: np.ndarray
    score: np.ndarray | None = None
    centreline: np.ndarray | None = None
    method: str = ""
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        mask = np.asarray(self.mask)
        if mask.ndim != 2 or mask.dtype != bool:
            raise ValueError(f"mask: must be a 2-D boolean array, got {mask.dtype} with shape {mask.shape}")
        object.__setattr__(self, "mask", mask)
        if self.score is not None:
            score = np.asarray(self.score)
            if score.shape != mask.shape or not np.issubdtype(score.dtype, np.floating):
                raise ValueError(f"score: must be a float array of shape {mask.shape}, got {score.dtype} {score.shape}")
            object.__setattr__(self, "score", score)
        if self.centreline is not None:
            centreline = np.asarray(self.centreline)
            if centreline.shape != mask.shape or centreline.dtype != bool:
                raise ValueError(
                    f"centreline: must be a boolean array of shape {mask.shape}, got {centreline.dtype} {centreline.shape}"
                )
            object.__setattr__(self, "centreline", centreline)
        object.__setattr__(self, "params", dict(self.params))

    def record(self) -> dict[str, Any]:
        """The method, its parameters and the vein-pixel count, as plain JSON-ready values."""
        return {"method": self.method, "params": dict(self.params), "vein_pixels": int(self.mask.sum())}

"""Per-pixel features of the learned baseline: multi-scale Gaussian intensity, gradient magnitude and
Hessian eigenvalues (scikit-image `multiscale_basic_features`) of the flat-fielded image."""
from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator
from skimage.feature import multiscale_basic_features

from detectors import preprocess


class FeatureConfig(BaseModel):
    """How features are computed (stored with the weights, so training and use always agree)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    flat_field_sigma_px: float = Field(40.0, gt=0.0, le=400.0, description="scale of the illumination estimate divided out")
    sigma_min_px: float = Field(1.0, gt=0.0, le=64.0)
    sigma_max_px: float = Field(16.0, gt=0.0, le=128.0)
    num_sigma: int = Field(5, ge=1, le=12)

    @model_validator(mode="after")
    def _scales(self) -> "FeatureConfig":
        if self.sigma_min_px >= self.sigma_max_px:
            raise ValueError(f"sigma_min_px ({self.sigma_min_px}) must be < sigma_max_px ({self.sigma_max_px})")
        return self


def flat_field(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """Relative contrast image / illumination - 1, the illumination being a wide Gaussian blur."""
    img = np.asarray(image, dtype=np.float32)
    return img / np.maximum(preprocess.gaussian(img, sigma_px), np.float32(1e-3)) - 1.0


def pixel_features(image: np.ndarray, config: FeatureConfig) -> np.ndarray:
    """Feature vectors of every pixel, shape (H, W, F), float32."""
    return multiscale_basic_features(
        flat_field(image, config.flat_field_sigma_px),
        intensity=True,
        edges=True,
        texture=True,
        sigma_min=config.sigma_min_px,
        sigma_max=config.sigma_max_px,
        num_sigma=config.num_sigma,
    ).astype(np.float32)

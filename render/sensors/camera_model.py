"""Pinhole camera with OpenCV's radial–tangential distortion (k1, k2, p1, p2, k3).

OpenCV convention: camera x right, y down, z forward; pixel (u, v) = (column, row) with pixel
centres at integer coordinates (the top-left pixel's centre is (0, 0)).
"""
from __future__ import annotations

import functools

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12)
ROUND_TRIP_TOLERANCE_PX = 1e-3


class CameraModel(BaseModel):
    """Intrinsics (px) and distortion coefficients of one camera."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    width: int = Field(ge=1, le=16384)
    height: int = Field(ge=1, le=16384)
    fx: float = Field(gt=0.0, le=1e6)
    fy: float = Field(gt=0.0, le=1e6)
    cx: float
    cy: float
    #: Distortion within the ranges the scene schema allows (scenes.CameraOptics).
    k1: float = Field(default=0.0, ge=-100.0, le=100.0)
    k2: float = Field(default=0.0, ge=-100.0, le=100.0)
    p1: float = Field(default=0.0, ge=-1.0, le=1.0)
    p2: float = Field(default=0.0, ge=-1.0, le=1.0)
    k3: float = Field(default=0.0, ge=-100.0, le=100.0)

    @model_validator(mode="after")
    def _check(self) -> "CameraModel":
        if not 0.0 <= self.cx <= self.width - 1:
            raise ValueError(f"cx: must lie in [0, width - 1] = [0, {self.width - 1}] px (got {self.cx})")
        if not 0.0 <= self.cy <= self.height - 1:
            raise ValueError(f"cy: must lie in [0, height - 1] = [0, {self.height - 1}] px (got {self.cy})")
        return self

    @property
    def matrix(self) -> np.ndarray:
        """The 3×3 intrinsic matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def dist_coeffs(self) -> np.ndarray:
        """Distortion coefficients in OpenCV order (k1, k2, p1, p2, k3)."""
        return np.array([self.k1, self.k2, self.p1, self.p2, self.k3])

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N×2) of points (N×3, mm, camera frame, z > 0) through the distortion."""
        pts = np.asarray(points_cam, dtype=np.float64).reshape(-1, 3)
        if np.any(pts[:, 2] <= 0):
            raise ValueError("points_cam must lie in front of the camera (z > 0 mm)")
        uv, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), self.matrix, self.dist_coeffs)
        return uv.reshape(-1, 2)

    def undistort_image(self, img: np.ndarray) -> np.ndarray:
        """The image an ideal pinhole camera with the same K would see (bilinear resampling)."""
        image = np.asarray(img)
        if image.shape[:2] != (self.height, self.width):
            raise ValueError(f"img must have shape ({self.height}, {self.width}, ...) (got {image.shape})")
        return cv2.undistort(image, self.matrix, self.dist_coeffs)


@functools.lru_cache(maxsize=16)
def _rays(camera: CameraModel) -> np.ndarray:
    v, u = np.mgrid[0 : camera.height, 0 : camera.width].astype(np.float64)
    pixels = np.stack([u.ravel(), v.ravel()], axis=1)
    normalised = cv2.undistortPoints(
        pixels.reshape(-1, 1, 2), camera.matrix, camera.dist_coeffs, criteria=UNDISTORT_CRITERIA
    ).reshape(-1, 2)
    rays = np.concatenate([normalised, np.ones((normalised.shape[0], 1))], axis=1)
    back = camera.project(rays)
    error = float(np.max(np.abs(back - pixels)))
    if error > ROUND_TRIP_TOLERANCE_PX:
        raise ValueError(
            f"distortion (k1, k2, p1, p2, k3) is not invertible over the {camera.width}x{camera.height} "
            f"image (round-trip error {error:.3g} px)"
        )
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    rays = rays.reshape(camera.height, camera.width, 3)
    rays.flags.writeable = False
    return rays


def pixel_rays(camera: CameraModel) -> np.ndarray:
    """Unit ray directions (H×W×3, camera frame) through each pixel centre, distortion removed.

    Computed once per camera (cached, read-only).
    """
    return _rays(camera)

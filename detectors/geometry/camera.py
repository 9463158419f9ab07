"""Pinhole camera calibration in OpenCV convention (x right, y down, z forward; pixels; mm)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, eq=False)
class CameraCalibration:
    """Intrinsics and lens distortion of one camera.

    ``camera_matrix`` is the 3×3 OpenCV matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` in pixels;
    ``dist_coeffs`` is OpenCV's ``(k1, k2, p1, p2, k3)`` (radial k1, k2, k3 as in Fernández & Armada
    2017 eq. (2), tangential p1, p2); ``image_size`` is ``(width, height)`` in pixels.
    """

    camera_matrix: np.ndarray
    dist_coeffs: np.ndarray
    image_size: tuple[int, int]

    def __post_init__(self) -> None:
        matrix = np.asarray(self.camera_matrix, dtype=np.float64)
        if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)):
            raise ValueError(f"camera_matrix must be a finite 3x3 array, got shape {matrix.shape}")
        if matrix[0, 0] <= 0 or matrix[1, 1] <= 0:
            raise ValueError("camera_matrix focal lengths fx, fy must be > 0 px")
        if not np.allclose(matrix[2], (0.0, 0.0, 1.0)) or matrix[1, 0] != 0:
            raise ValueError("camera_matrix must have the form [[fx, s, cx], [0, fy, cy], [0, 0, 1]]")
        dist = np.zeros(5) if self.dist_coeffs is None else np.asarray(self.dist_coeffs, np.float64).ravel()
        if dist.size not in (4, 5) or not np.all(np.isfinite(dist)):
            raise ValueError(f"dist_coeffs must hold 4 or 5 finite values (k1, k2, p1, p2[, k3]), got {dist.size}")
        dist = np.pad(dist, (0, 5 - dist.size))
        width, height = (int(v) for v in self.image_size)
        if width < 1 or height < 1:
            raise ValueError(f"image_size (width, height) must be >= 1 px, got {self.image_size}")
        object.__setattr__(self, "camera_matrix", matrix)
        object.__setattr__(self, "dist_coeffs", dist)
        object.__setattr__(self, "image_size", (width, height))

    @property
    def focal_px(self) -> tuple[float, float]:
        """(fx, fy) in pixels."""
        return float(self.camera_matrix[0, 0]), float(self.camera_matrix[1, 1])

    @property
    def principal_point_px(self) -> tuple[float, float]:
        """(cx, cy) in pixels."""
        return float(self.camera_matrix[0, 2]), float(self.camera_matrix[1, 2])

    def with_distortion(self, dist_coeffs: Any) -> "CameraCalibration":
        """The same intrinsics with other distortion coefficients (e.g. zeros for an ideal lens)."""
        return CameraCalibration(self.camera_matrix, dist_coeffs, self.image_size)

    @classmethod
    def from_camera_model(cls, model: Any) -> "CameraCalibration":
        """From the renderer's ``render.sensors.CameraModel`` (fields width, height, fx, fy, cx, cy, k1..k3)."""
        return cls(
            [[model.fx, 0.0, model.cx], [0.0, model.fy, model.cy], [0.0, 0.0, 1.0]],
            (model.k1, model.k2, model.p1, model.p2, model.k3),
            (model.width, model.height),
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "camera_matrix": self.camera_matrix.tolist(),
            "dist_coeffs": self.dist_coeffs.tolist(),
            "image_size": list(self.image_size),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "CameraCalibration":
        """Inverse of :meth:`to_dict`."""
        missing = {"camera_matrix", "dist_coeffs", "image_size"} - set(data)
        if missing:
            raise ValueError(f"calibration is missing the fields {sorted(missing)}")
        return cls(data["camera_matrix"], data["dist_coeffs"], tuple(data["image_size"]))


def sr4000_calibration() -> CameraCalibration:
    """The SR4000 TOF camera's calibration from the renderer's sensor file (``render/sensors/sr4000.yaml``).

    Published values for one SR4000 (176×144 px, 0.004 px reprojection error): fx = fy = 262.92 px,
    (cx, cy) = (88.00, 69.00) px, k1 = −0.8259, k2 = 0.6561, p1 = 2.70e-6, p2 = −3.26e-5, k3 = 0
    (MRPT ``CSwissRanger3DCamera.cpp``, via the project's ``research/sensors.md``, section 2).
    """
    from render.sensors import load_sensor

    return CameraCalibration.from_camera_model(load_sensor("sr4000").camera)

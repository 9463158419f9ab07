"""A converging stereo pair of identical-kind cameras (the NIR rig of Chen et al. 2013).

Rig frame (mm, OpenCV-like): origin midway between the two camera centres, x from the left to the
right camera, y down, z forward along the bisector of the two optical axes. Each camera is toed in
by half the convergence angle, so the optical axes cross on the rig's z axis at
`convergence_distance_mm` = (baseline/2) / tan(convergence/2).
"""
from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .sensor import Sensor

Pose = tuple[np.ndarray, np.ndarray]  # (R 3×3, t 3): X_cam = R X_rig + t


def _rotation_y(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


class StereoPair(BaseModel):
    """Left and right sensors, baseline (mm) between their centres, convergence angle (deg)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    kind: Literal["stereo_pair"] = "stereo_pair"
    name: str
    left: Sensor
    right: Sensor
    baseline_mm: float = Field(gt=0.0, le=2000.0)
    convergence_deg: float = Field(ge=0.0, lt=90.0)

    @property
    def convergence_distance_mm(self) -> float:
        """Distance along the rig's z axis where the optical axes cross (inf when parallel)."""
        half = math.radians(self.convergence_deg) / 2.0
        return math.inf if half == 0 else 0.5 * self.baseline_mm / math.tan(half)

    def extrinsics(self) -> tuple[Pose, Pose]:
        """World→camera poses (R, t) of the left and right cameras in the rig frame."""
        half = math.radians(self.convergence_deg) / 2.0
        poses = []
        for sign in (-1.0, 1.0):
            rotation = _rotation_y(sign * half)
            centre = np.array([sign * 0.5 * self.baseline_mm, 0.0, 0.0])
            poses.append((rotation, -rotation @ centre))
        return poses[0], poses[1]

    def relative_pose(self) -> Pose:
        """(R, T) with X_right = R X_left + T, as `cv2.stereoCalibrate`/`cv2.stereoRectify` use."""
        (r_l, t_l), (r_r, t_r) = self.extrinsics()
        rotation = r_r @ r_l.T
        return rotation, t_r - rotation @ t_l

    def projection_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """3×4 matrices K[R|t] of the left and right cameras (rig frame, undistorted pixels)."""
        return tuple(
            sensor.camera.matrix @ np.hstack([r, t[:, None]])
            for sensor, (r, t) in zip((self.left, self.right), self.extrinsics())
        )

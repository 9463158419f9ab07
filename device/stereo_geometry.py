"""Stereo geometry for the device: projection, triangulation, and epipolar lines, all in the device frame (mm) from a `StereoCalibration` (OpenCV conventions)."""
from __future__ import annotations

import cv2
import numpy as np

from .hal import StereoCalibration

__all__ = ["StereoGeometry"]


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class StereoGeometry:
    """Calibrated pair: pixels (x, y) of each ROI image and device-frame points (mm)."""

    def __init__(self, calibration: StereoCalibration) -> None:
        self.calibration = c = calibration
        self.poses = ((c.left_rotation, c.left_translation_mm), c.right_pose())
        self.matrices = (c.left_matrix, c.right_matrix)
        self.dists = (c.left_dist, c.right_dist)
        self.projections = c.projection_matrices()
        k_l, k_r = c.left_matrix, c.right_matrix
        self.fundamental = np.linalg.inv(k_r).T @ _skew(c.translation_mm) @ c.rotation @ np.linalg.inv(k_l)
        self.centres = tuple(-r.T @ t for r, t in self.poses)

    def project(self, points_mm: np.ndarray, view: int) -> np.ndarray:
        """Pixels (N×2, distorted) of device-frame points (N×3 mm) in view 0 (left) or 1 (right)."""
        r, t = self.poses[view]
        rvec, _ = cv2.Rodrigues(r)
        uv, _ = cv2.projectPoints(np.asarray(points_mm, float).reshape(-1, 3), rvec, t, self.matrices[view], self.dists[view])
        return uv.reshape(-1, 2)

    def undistort(self, pixels: np.ndarray, view: int) -> np.ndarray:
        """Distortion-free pixel positions (N×2)."""
        pts = np.asarray(pixels, float).reshape(-1, 1, 2)
        k = self.matrices[view]
        return cv2.undistortPoints(pts, k, self.dists[view], P=k).reshape(-1, 2)

    def triangulate(self, left_px: np.ndarray, right_px: np.ndarray) -> np.ndarray:
        """Device-frame points (N×3 mm) seen at left/right pixels (N×2 each)."""
        l = self.undistort(left_px, 0).T
        r = self.undistort(right_px, 1).T
        h = cv2.triangulatePoints(self.projections[0], self.projections[1], l, r)
        return (h[:3] / h[3]).T

    def epipolar_line(self, left_px: np.ndarray) -> np.ndarray:
        """Line (a, b, c) with a x + b y + c = 0 in the right image (undistorted px), unit (a, b)."""
        p = np.r_[self.undistort(left_px, 0)[0], 1.0]
        line = self.fundamental @ p
        return line / np.linalg.norm(line[:2])

    def mm_per_px(self, point_mm: np.ndarray, view: int) -> float:
        """Size of one pixel (mm) at a device-frame point, across the line of sight."""
        r, t = self.poses[view]
        depth = float((r @ np.asarray(point_mm, float) + t)[2])
        return depth / float(self.matrices[view][0, 0])

    def distort(self, pixels: np.ndarray, view: int) -> np.ndarray:
        """Image (distorted) positions (N×2) of distortion-free pixel positions."""
        pts = np.asarray(pixels, float).reshape(-1, 2)
        k = self.matrices[view]
        rays = np.c_[(pts - k[:2, 2]) / np.diag(k)[:2], np.ones(len(pts))]
        uv, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), k, self.dists[view])
        return uv.reshape(-1, 2)

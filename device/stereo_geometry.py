"""Stereo geometry for the device: projection, triangulation, epipolar lines and a local rectified
window matcher, all in the device frame (mm) from a `StereoCalibration` (OpenCV conventions)."""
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

    def depth_along_ray(self, point_mm: np.ndarray, view: int) -> float:
        r, t = self.poses[view]
        return float((r @ np.asarray(point_mm, float) + t)[2])

    def distort(self, pixels: np.ndarray, view: int) -> np.ndarray:
        """Image (distorted) positions (N×2) of distortion-free pixel positions."""
        pts = np.asarray(pixels, float).reshape(-1, 2)
        k = self.matrices[view]
        rays = np.c_[(pts - k[:2, 2]) / np.diag(k)[:2], np.ones(len(pts))]
        uv, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), k, self.dists[view])
        return uv.reshape(-1, 2)

    def match_along_epipolar(self, left: np.ndarray, right: np.ndarray, left_px: np.ndarray, guess_right_px: np.ndarray,
                             half_window_px: int = 8, search_px: float = 8.0,
                             step_px: float = 0.25) -> tuple[np.ndarray, float] | None:
        """The right pixel whose window best matches (normalised cross-correlation) the left window
        at `left_px`, searched along the epipolar line within `search_px` of `guess_right_px`;
        returns (right px, correlation) or None when the best match is at an end of the search."""
        line = self.epipolar_line(left_px)
        along = np.array([line[1], -line[0]])
        if along[0] < 0:
            along = -along
        foot = self.undistort(guess_right_px, 1)[0]
        foot = foot - (line[:2] @ foot + line[2]) * line[:2]
        size = (2 * half_window_px + 1,) * 2
        template = cv2.getRectSubPix(np.asarray(left, np.float32), size, tuple(map(float, left_px)))
        tz = template - template.mean()
        tn = float(np.linalg.norm(tz)) + 1e-12
        shifts = np.arange(-search_px, search_px + 1e-9, step_px)
        centres = self.distort(foot + shifts[:, None] * along, 1)
        image = np.asarray(right, np.float32)
        scores = np.empty(len(shifts))
        for i, centre in enumerate(centres):
            patch = cv2.getRectSubPix(image, size, tuple(map(float, centre)))
            pz = patch - patch.mean()
            scores[i] = float((tz * pz).sum()) / (tn * (float(np.linalg.norm(pz)) + 1e-12))
        k = int(np.argmax(scores))
        if k == 0 or k == len(scores) - 1:
            return None
        a, b, c = scores[k - 1], scores[k], scores[k + 1]
        denom = a - 2 * b + c
        shift = shifts[k] + (0.0 if denom >= 0 else 0.5 * (a - c) / denom * step_px)
        return self.distort(foot + shift * along, 1)[0], float(scores[k])

"""Stereo rectification, SGBM disparity (the CPU baseline) and 3D reconstruction (mm, OpenCV frames).

Paper 2 (Chen et al. 2013) matches rectified 320×240 pairs with hierarchical belief propagation on a
GPU (50 disparities, 20 Hz); OpenCV's semi-global block matching stands in for it on the CPU.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from .camera import CameraCalibration


@dataclass(frozen=True, eq=False)
class StereoRig:
    """Two calibrated cameras; ``X_right = rotation · X_left + translation_mm`` (cv2.stereoCalibrate's R, T)."""

    left: CameraCalibration
    right: CameraCalibration
    rotation: np.ndarray
    translation_mm: np.ndarray

    def __post_init__(self) -> None:
        rotation = np.asarray(self.rotation, np.float64)
        translation = np.asarray(self.translation_mm, np.float64).ravel()
        if rotation.shape != (3, 3) or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6):
            raise ValueError("rotation must be a 3x3 orthonormal matrix")
        if translation.shape != (3,) or not np.linalg.norm(translation) > 0:
            raise ValueError("translation_mm must be 3 values with a non-zero baseline")
        if self.left.image_size != self.right.image_size:
            raise ValueError(f"left and right image_size must match, got {self.left.image_size} and {self.right.image_size}")
        object.__setattr__(self, "rotation", rotation)
        object.__setattr__(self, "translation_mm", translation)

    @property
    def baseline_mm(self) -> float:
        return float(np.linalg.norm(self.translation_mm))

    @classmethod
    def from_stereo_pair(cls, pair: Any) -> "StereoRig":
        """From the renderer's ``render.sensors.StereoPair`` (sensors with a ``camera`` model, ``relative_pose()``)."""
        rotation, translation = pair.relative_pose()
        return cls(
            CameraCalibration.from_camera_model(pair.left.camera),
            CameraCalibration.from_camera_model(pair.right.camera),
            rotation, translation,
        )


@dataclass(frozen=True, eq=False)
class Rectification:
    """Output of ``cv2.stereoRectify`` plus the remap tables for both cameras."""

    rig: StereoRig
    r1: np.ndarray
    r2: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    q: np.ndarray
    maps: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

    def rectify_left(self, image: np.ndarray, interpolation: int = cv2.INTER_LINEAR) -> np.ndarray:
        return cv2.remap(image, *self.maps[0], interpolation)

    def rectify_right(self, image: np.ndarray, interpolation: int = cv2.INTER_LINEAR) -> np.ndarray:
        return cv2.remap(image, *self.maps[1], interpolation)


def rectify(rig: StereoRig, alpha: float = 0.0) -> Rectification:
    """Rectify a rig (``cv2.stereoRectify`` with zero-disparity principal points).

    ``alpha`` in [0, 1]: 0 keeps only valid pixels, 1 keeps every source pixel.
    """
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], got {alpha}")
    size = rig.left.image_size
    r1, r2, p1, p2, q, _, _ = cv2.stereoRectify(
        rig.left.camera_matrix, rig.left.dist_coeffs, rig.right.camera_matrix, rig.right.dist_coeffs,
        size, rig.rotation, rig.translation_mm.reshape(3, 1), flags=cv2.CALIB_ZERO_DISPARITY, alpha=alpha,
    )
    maps = tuple(
        cv2.initUndistortRectifyMap(cam.camera_matrix, cam.dist_coeffs, r, p, size, cv2.CV_16SC2)
        for cam, r, p in ((rig.left, r1, p1), (rig.right, r2, p2))
    )
    return Rectification(rig, r1, r2, p1, p2, q, maps)


def sgbm_matcher(
    num_disparities: int = 64, min_disparity: int = 0, block_size: int = 5, uniqueness_ratio: int = 5
) -> cv2.StereoSGBM:
    """OpenCV SGBM with the usual smoothness penalties P1 = 8·b², P2 = 32·b² (one channel)."""
    if num_disparities < 16 or num_disparities % 16:
        raise ValueError(f"num_disparities must be a positive multiple of 16, got {num_disparities}")
    if block_size < 1 or block_size % 2 == 0:
        raise ValueError(f"block_size must be an odd number >= 1, got {block_size}")
    return cv2.StereoSGBM_create(
        minDisparity=int(min_disparity), numDisparities=int(num_disparities), blockSize=int(block_size),
        P1=8 * block_size**2, P2=32 * block_size**2, disp12MaxDiff=1, preFilterCap=31,
        uniquenessRatio=int(uniqueness_ratio), speckleWindowSize=100, speckleRange=2,
        mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY,
    )


def disparity_px(left_rectified: np.ndarray, right_rectified: np.ndarray, matcher: cv2.StereoSGBM) -> np.ndarray:
    """Left-view disparity in px (float32, 1/16 px steps), NaN where SGBM found no match."""
    if left_rectified.shape != right_rectified.shape or left_rectified.ndim != 2:
        raise ValueError(f"left/right must be 2D images of one shape, got {left_rectified.shape} and {right_rectified.shape}")
    if left_rectified.dtype != np.uint8 or right_rectified.dtype != np.uint8:
        raise ValueError("left/right rectified images must be uint8")
    raw = matcher.compute(left_rectified, right_rectified)
    disparity = raw.astype(np.float32) / 16.0
    disparity[raw < (matcher.getMinDisparity() * 16)] = np.nan
    return disparity


def points_from_disparity(disparity: np.ndarray, rectification: Rectification, left_frame: bool = True) -> np.ndarray:
    """(H, W, 3) points in mm from a rectified-left disparity map, NaN where the disparity is NaN.

    With ``left_frame`` the points are rotated from the rectified frame into the original left
    camera's frame (``X_left = R1ᵀ X_rect``).
    """
    valid = np.isfinite(disparity)
    points = cv2.reprojectImageTo3D(np.where(valid, disparity, 0).astype(np.float32), rectification.q).astype(np.float64)
    points[~valid] = np.nan
    if left_frame:
        points[valid] = points[valid] @ rectification.r1  # (R1^T X)^T = X^T R1
    return points


def vein_points_3d(vein_mask_rectified: np.ndarray, disparity: np.ndarray, rectification: Rectification) -> np.ndarray:
    """(N, 3) left-camera points (mm) of the vein pixels (in the rectified left view) that have a disparity."""
    mask = np.asarray(vein_mask_rectified, bool)
    if mask.shape != disparity.shape:
        raise ValueError(f"vein_mask_rectified must have the disparity's shape {disparity.shape}, got {mask.shape}")
    points = points_from_disparity(disparity, rectification)[mask]
    return points[np.all(np.isfinite(points), axis=1)]

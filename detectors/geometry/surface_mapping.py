"""Map SWIR pixels (e.g. detected vein pixels) onto the TOF camera's 3D surface (paper 1, Fig. 2)."""
from __future__ import annotations

import cv2
import numpy as np

from .camera import CameraCalibration
from .distortion import distort_pixels, undistort_pixels
from .registration import Rigid2D

_ROW = 1024


def swir_pixels_to_tof_points(
    swir_pixels_px: np.ndarray,
    swir: CameraCalibration,
    tof: CameraCalibration,
    tof_to_swir: Rigid2D,
    tof_xyz_mm: np.ndarray,
) -> np.ndarray:
    """3D points (mm, TOF camera frame, OpenCV convention) seen at SWIR pixels ``(..., 2)``.

    ``tof_to_swir`` maps *undistorted* TOF pixels to *undistorted* SWIR pixels (the RANSAC result on
    control points undistorted with each camera's calibration). ``tof_xyz_mm`` is the TOF's raw
    (distorted) ``(H, W, 3)`` xyz image, NaN where the TOF has no valid return. Each SWIR pixel is
    undistorted, mapped back to the TOF by the inverse transform, re-distorted with the TOF lens and
    sampled bilinearly; the result is NaN outside the TOF image or next to an invalid TOF pixel.
    For a boolean vein mask pass ``np.argwhere(mask)[:, ::-1]``.
    """
    xyz = np.asarray(tof_xyz_mm, dtype=np.float32)
    width, height = tof.image_size
    if xyz.shape != (height, width, 3):
        raise ValueError(f"tof_xyz_mm must be ({height}, {width}, 3) (TOF image_size), got {xyz.shape}")
    pixels = np.asarray(swir_pixels_px, dtype=np.float64)
    if pixels.shape[-1] != 2:
        raise ValueError(f"swir_pixels_px must have a last axis of length 2 (u, v), got shape {pixels.shape}")
    flat = pixels.reshape(-1, 2)
    if flat.shape[0] == 0:
        return np.zeros(pixels.shape[:-1] + (3,))
    ideal_swir = undistort_pixels(flat, swir)
    ideal_tof = tof_to_swir.inverse().apply(ideal_swir)
    raw_tof = distort_pixels(ideal_tof, tof).astype(np.float32)
    # cv2.remap wants map sides below 32767: lay the samples out as rows of _ROW.
    count = raw_tof.shape[0]
    padded = np.zeros((-(-count // _ROW) * _ROW, 2), np.float32)
    padded[:count] = raw_tof
    sampled = cv2.remap(
        xyz, padded[:, 0].reshape(-1, _ROW), padded[:, 1].reshape(-1, _ROW), cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT, borderValue=(np.nan,) * 4,
    )
    points = sampled.reshape(-1, 3)[:count].astype(np.float64)
    outside = (raw_tof[:, 0] < 0) | (raw_tof[:, 1] < 0) | (raw_tof[:, 0] > width - 1) | (raw_tof[:, 1] > height - 1)
    points[outside] = np.nan
    return points.reshape(pixels.shape[:-1] + (3,))

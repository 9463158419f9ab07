"""Map SWIR pixels (e.g. detected vein pixels) onto the TOF camera's 3D surface (paper 1, Fig. 2).

``tof_to_swir`` maps *undistorted* TOF pixels to *undistorted* SWIR pixels (the RANSAC result on control
points undistorted with each camera's calibration). A SWIR pixel is undistorted, mapped back to the TOF
by the inverse transform, re-distorted with the TOF lens and the TOF's raw xyz image is sampled there
bilinearly. The result is NaN outside the TOF image or next to a TOF pixel without a valid return (NaN).
As in paper 1, the transform is found once, offline; :class:`SwirToTofMapping` then holds the per-pixel
lookup so that each frame only samples the TOF image.
"""
from __future__ import annotations

import cv2
import numpy as np

from .camera import CameraCalibration
from .distortion import distort_pixels, undistort_pixels
from .registration import Rigid2D

_ROW = 1024


def _tof_raw_pixels(pixels: np.ndarray, swir: CameraCalibration, tof: CameraCalibration, tof_to_swir: Rigid2D) -> np.ndarray:
    """Raw (distorted) TOF pixel positions (N, 2) seen at raw SWIR pixels (N, 2)."""
    return distort_pixels(tof_to_swir.inverse().apply(undistort_pixels(pixels, swir)), tof)


def _check_xyz(tof_xyz_mm: np.ndarray, tof: CameraCalibration) -> np.ndarray:
    xyz = np.asarray(tof_xyz_mm, dtype=np.float32)
    width, height = tof.image_size
    if xyz.shape != (height, width, 3):
        raise ValueError(f"tof_xyz_mm must be ({height}, {width}, 3) (TOF image_size), got {xyz.shape}")
    return xyz


def _sample(xyz: np.ndarray, raw: np.ndarray) -> np.ndarray:
    """Bilinear samples (N, 3) of the xyz image at raw TOF positions (N, 2); NaN outside the image."""
    count = raw.shape[0]
    # cv2.remap wants map sides below 32767: lay the samples out as rows of _ROW.
    padded = np.zeros((-(-count // _ROW) * _ROW, 2), np.float32)
    padded[:count] = raw
    sampled = cv2.remap(
        xyz, padded[:, 0].reshape(-1, _ROW), padded[:, 1].reshape(-1, _ROW), cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT, borderValue=(np.nan,) * 4,
    )
    points = sampled.reshape(-1, 3)[:count].astype(np.float64)
    height, width = xyz.shape[:2]
    outside = (raw[:, 0] < 0) | (raw[:, 1] < 0) | (raw[:, 0] > width - 1) | (raw[:, 1] > height - 1)
    points[outside] = np.nan
    return points


def swir_pixels_to_tof_points(
    swir_pixels_px: np.ndarray,
    swir: CameraCalibration,
    tof: CameraCalibration,
    tof_to_swir: Rigid2D,
    tof_xyz_mm: np.ndarray,
) -> np.ndarray:
    """3D points (mm, TOF camera frame, OpenCV convention) seen at SWIR pixels ``(..., 2)`` (sub-pixel).

    ``tof_xyz_mm`` is the TOF's raw ``(H, W, 3)`` xyz image, NaN where it has no valid return.
    """
    xyz = _check_xyz(tof_xyz_mm, tof)
    pixels = np.asarray(swir_pixels_px, dtype=np.float64)
    if pixels.shape[-1] != 2:
        raise ValueError(f"swir_pixels_px must have a last axis of length 2 (u, v), got shape {pixels.shape}")
    flat = pixels.reshape(-1, 2)
    if flat.shape[0] == 0:
        return np.zeros(pixels.shape[:-1] + (3,))
    return _sample(xyz, _tof_raw_pixels(flat, swir, tof, tof_to_swir)).reshape(pixels.shape[:-1] + (3,))


class SwirToTofMapping:
    """The raw TOF position of every SWIR pixel, computed once for a fixed rig and transform."""

    def __init__(self, swir: CameraCalibration, tof: CameraCalibration, tof_to_swir: Rigid2D) -> None:
        self.swir, self.tof = swir, tof
        width, height = swir.image_size
        u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
        raw = _tof_raw_pixels(np.column_stack([u.ravel(), v.ravel()]), swir, tof, tof_to_swir)
        self._raw = raw.astype(np.float32).reshape(height, width, 2)

    def swir_d(self, tof_xyz_mm: np.ndarray) -> np.ndarray:
        """The TOF surface seen from every SWIR pixel, (H_swir, W_swir, 3) mm (paper 1's SWIR-D)."""
        xyz = _check_xyz(tof_xyz_mm, self.tof)
        return _sample(xyz, self._raw.reshape(-1, 2)).reshape(self._raw.shape[:2] + (3,))

    def vein_points(self, vein_mask: np.ndarray, tof_xyz_mm: np.ndarray) -> np.ndarray:
        """(N, 3) TOF-frame points (mm) of the vein pixels of a SWIR mask, in ``np.nonzero`` order."""
        mask = np.asarray(vein_mask, bool)
        if mask.shape != self._raw.shape[:2]:
            raise ValueError(f"vein_mask must have the SWIR image shape {self._raw.shape[:2]}, got {mask.shape}")
        return _sample(_check_xyz(tof_xyz_mm, self.tof), self._raw[mask])

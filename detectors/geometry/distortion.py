"""Lens distortion: Fernández & Armada 2017 eq. (2) and OpenCV-backed undistortion of points and images."""
from __future__ import annotations

import cv2
import numpy as np

from .camera import CameraCalibration

#: Iterate OpenCV's point undistortion to convergence (its default is a fixed 5 iterations, which leaves
#: ~0.04 px error in the corners of the SR4000's strongly barrel-distorted image).
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)


def radial_distort_normalized(xy: np.ndarray, k1: float, k2: float, k3: float = 0.0) -> np.ndarray:
    """Distorted normalized coordinates ``x_d = x (1 + k1 r² + k2 r⁴ + k3 r⁶)`` (paper 1, eq. (2)).

    ``xy`` (..., 2) are normalized image coordinates: pixel minus principal point, divided by the focal
    length in pixels (dimensionless).
    """
    xy = np.asarray(xy, dtype=np.float64)
    if xy.shape[-1] != 2:
        raise ValueError(f"xy must have a last axis of length 2, got shape {xy.shape}")
    r2 = np.sum(xy * xy, axis=-1, keepdims=True)
    return xy * (1.0 + k1 * r2 + k2 * r2**2 + k3 * r2**3)


def _as_points(pixels: np.ndarray, name: str) -> np.ndarray:
    points = np.asarray(pixels, dtype=np.float64)
    if points.shape[-1] != 2:
        raise ValueError(f"{name} must have a last axis of length 2 (u, v in px), got shape {points.shape}")
    return points


def undistort_pixels(
    pixels_px: np.ndarray, camera: CameraCalibration, new_camera_matrix: np.ndarray | None = None
) -> np.ndarray:
    """Ideal (distortion-free) pixel positions of observed pixels ``(..., 2)``.

    The result is expressed with ``new_camera_matrix`` (default: the camera's own matrix).
    """
    points = _as_points(pixels_px, "pixels_px")
    target = camera.camera_matrix if new_camera_matrix is None else np.asarray(new_camera_matrix, np.float64)
    flat = points.reshape(-1, 1, 2)
    if flat.shape[0] == 0:
        return points.copy()
    ideal = cv2.undistortPoints(
        flat, camera.camera_matrix, camera.dist_coeffs, P=target, criteria=_UNDISTORT_CRITERIA
    )
    return ideal.reshape(points.shape)


def distort_pixels(
    ideal_px: np.ndarray, camera: CameraCalibration, ideal_camera_matrix: np.ndarray | None = None
) -> np.ndarray:
    """Observed pixel positions of ideal pixels ``(..., 2)`` (inverse of :func:`undistort_pixels`)."""
    points = _as_points(ideal_px, "ideal_px")
    source = camera.camera_matrix if ideal_camera_matrix is None else np.asarray(ideal_camera_matrix, np.float64)
    flat = points.reshape(-1, 2)
    if flat.shape[0] == 0:
        return points.copy()
    rays = np.column_stack([(flat - source[:2, 2]) / np.diag(source)[:2], np.ones(len(flat))])
    observed, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), camera.camera_matrix, camera.dist_coeffs)
    return observed.reshape(points.shape)


class Undistorter:
    """Removes lens distortion from whole images of one camera (maps computed once, then ``cv2.remap``).

    Used for the TOF amplitude, distance and xyz images before registration (paper 1, section 2.2).
    Pixels that fall outside the source image get ``border_value`` (NaN for float images by default).
    """

    def __init__(self, camera: CameraCalibration, new_camera_matrix: np.ndarray | None = None) -> None:
        self.camera = camera
        self.new_camera_matrix = (
            camera.camera_matrix.copy() if new_camera_matrix is None else np.asarray(new_camera_matrix, np.float64)
        )
        self._map_x, self._map_y = cv2.initUndistortRectifyMap(
            camera.camera_matrix, camera.dist_coeffs, None, self.new_camera_matrix, camera.image_size,
            cv2.CV_32FC1,
        )

    def __call__(self, image: np.ndarray, interpolation: str = "linear", border_value: float | None = None) -> np.ndarray:
        """Undistorted copy of ``image`` (H, W[, C]); ``interpolation`` is ``"linear"`` or ``"nearest"``.

        Use ``"nearest"`` for distance/xyz images so that no value is blended across a depth edge.
        """
        width, height = self.camera.image_size
        if image.shape[:2] != (height, width):
            raise ValueError(f"image must be {height}x{width} px (camera image_size), got {image.shape[:2]}")
        modes = {"linear": cv2.INTER_LINEAR, "nearest": cv2.INTER_NEAREST}
        if interpolation not in modes:
            raise ValueError(f"interpolation must be one of {sorted(modes)}, got {interpolation!r}")
        if border_value is None:
            border_value = np.nan if np.issubdtype(image.dtype, np.floating) else 0
        return cv2.remap(
            image, self._map_x, self._map_y, modes[interpolation],
            borderMode=cv2.BORDER_CONSTANT, borderValue=(border_value,) * 4,
        )

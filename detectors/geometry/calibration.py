"""Camera and stereo calibration from views of a planar chessboard or circle grid (OpenCV)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Sequence

import cv2
import numpy as np

from .camera import CameraCalibration

_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-6)


@dataclass(frozen=True)
class CalibrationPattern:
    """A planar target: ``columns × rows`` inner chessboard corners or circle centres, ``pitch_mm`` apart.

    Board frame: first corner/centre at the origin, x along a row, y down the columns, z = 0.
    ``circle_radius_fraction`` is the circle radius as a fraction of the pitch (circle grids only).
    """

    kind: Literal["chessboard", "circles"]
    columns: int
    rows: int
    pitch_mm: float
    circle_radius_fraction: float = 0.25

    def __post_init__(self) -> None:
        if self.kind not in ("chessboard", "circles"):
            raise ValueError(f"kind must be 'chessboard' or 'circles', got {self.kind!r}")
        if self.columns < 3 or self.rows < 3:
            raise ValueError(f"columns and rows must be >= 3, got {self.columns} x {self.rows}")
        if not self.pitch_mm > 0:
            raise ValueError(f"pitch_mm must be > 0, got {self.pitch_mm}")
        if not 0 < self.circle_radius_fraction < 0.5:
            raise ValueError(f"circle_radius_fraction must be in (0, 0.5), got {self.circle_radius_fraction}")

    def object_points_mm(self) -> np.ndarray:
        """(rows·columns, 3) float32 board coordinates in the order OpenCV reports the detections."""
        yy, xx = np.mgrid[0 : self.rows, 0 : self.columns]
        points = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)]) * self.pitch_mm
        return points.astype(np.float32)


def find_pattern(image: np.ndarray, pattern: CalibrationPattern) -> np.ndarray | None:
    """Sub-pixel image positions (N, 2) of the pattern's points, or None when it is not found.

    Chessboards use ``cv2.findChessboardCorners`` refined by ``cv2.cornerSubPix``; circle grids use
    ``cv2.findCirclesGrid`` (symmetric grid of dark circles on a light board).
    """
    gray = np.asarray(image)
    if gray.ndim != 2 or gray.dtype != np.uint8:
        raise ValueError(f"image must be a 2D uint8 grayscale array, got {gray.dtype} {gray.shape}")
    size = (pattern.columns, pattern.rows)
    if pattern.kind == "chessboard":
        flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
        found, corners = cv2.findChessboardCorners(gray, size, flags=flags)
        if not found:
            return None
        corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), _SUBPIX_CRITERIA)
    else:
        found, corners = cv2.findCirclesGrid(gray, size, flags=cv2.CALIB_CB_SYMMETRIC_GRID)
        if not found:
            return None
    return corners.reshape(-1, 2).astype(np.float64)


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """Calibration, RMS reprojection error (px), and the indices of the views where the pattern was found."""

    calibration: CameraCalibration
    rms_px: float
    used_views: tuple[int, ...]


def _detections(images: Sequence[np.ndarray], pattern: CalibrationPattern) -> dict[int, np.ndarray]:
    found = {}
    for index, image in enumerate(images):
        corners = find_pattern(image, pattern)
        if corners is not None:
            found[index] = corners
    return found


def calibrate_camera(images: Sequence[np.ndarray], pattern: CalibrationPattern, flags: int = 0) -> CalibrationResult:
    """Intrinsics and distortion (k1, k2, p1, p2, k3) from grayscale views of ``pattern``.

    ``flags`` are passed to ``cv2.calibrateCamera`` (e.g. ``cv2.CALIB_FIX_K3``). Needs the pattern in
    at least 3 views.
    """
    if len(images) == 0:
        raise ValueError("images must hold at least 3 views of the pattern, got 0")
    height, width = np.asarray(images[0]).shape[:2]
    found = _detections(images, pattern)
    if len(found) < 3:
        raise ValueError(f"the pattern must be found in at least 3 images, found in {len(found)} of {len(images)}")
    object_points = [pattern.object_points_mm()] * len(found)
    image_points = [corners.astype(np.float32).reshape(-1, 1, 2) for corners in found.values()]
    rms, matrix, dist, _, _ = cv2.calibrateCamera(object_points, image_points, (width, height), None, None, flags=flags)
    return CalibrationResult(CameraCalibration(matrix, dist.ravel()[:5], (width, height)), float(rms), tuple(found))


def stereo_calibrate(
    left_images: Sequence[np.ndarray],
    right_images: Sequence[np.ndarray],
    pattern: CalibrationPattern,
    left: CameraCalibration,
    right: CameraCalibration,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Right-from-left extrinsics ``(R, T_mm)`` (``X_right = R X_left + T``) and the RMS error (px).

    The intrinsics of both cameras are held fixed (calibrate each with :func:`calibrate_camera`
    first); only views where both cameras see the whole pattern are used.
    """
    if len(left_images) != len(right_images):
        raise ValueError(f"left_images and right_images must pair up, got {len(left_images)} and {len(right_images)}")
    found_left, found_right = _detections(left_images, pattern), _detections(right_images, pattern)
    common = sorted(set(found_left) & set(found_right))
    if len(common) < 3:
        raise ValueError(f"the pattern must be seen by both cameras in at least 3 pairs, got {len(common)}")
    object_points = [pattern.object_points_mm()] * len(common)
    rms, *_, rotation, translation, _, _ = cv2.stereoCalibrate(
        object_points,
        [found_left[i].astype(np.float32).reshape(-1, 1, 2) for i in common],
        [found_right[i].astype(np.float32).reshape(-1, 1, 2) for i in common],
        left.camera_matrix, left.dist_coeffs, right.camera_matrix, right.dist_coeffs, left.image_size,
        flags=cv2.CALIB_FIX_INTRINSIC,
    )
    return rotation, translation.ravel(), float(rms)

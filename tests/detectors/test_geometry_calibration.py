"""Camera calibration from rendered views of planar targets with a known lens (OpenCV).

Views are ray-cast exactly through the distorted lens (4×4 supersampled, 8-bit), so the true
intrinsics are known. Floors measured on these views: corner/centre detection error ≈ 0.05 px RMS.
"""
import cv2
import numpy as np
import pytest

from detectors.geometry import (
    CalibrationPattern,
    CameraCalibration,
    calibrate_camera,
    find_pattern,
    sr4000_calibration,
    stereo_calibrate,
    undistort_pixels,
)
from detectors.geometry.synthetic import look_at, render_pattern


def _board_poses(pattern: CalibrationPattern, count: int, distance_mm: tuple[float, float], spread_mm: float, seed: int):
    """Random board → camera poses with the board centre in front of the camera."""
    rng = np.random.default_rng(seed)
    centre = np.array([(pattern.columns - 1) / 2, (pattern.rows - 1) / 2, 0.0]) * pattern.pitch_mm
    poses = []
    for _ in range(count):
        rotation, _ = cv2.Rodrigues(rng.uniform(-0.5, 0.5, 3) * np.array([1.0, 1.0, 0.3]))
        position = np.array([*rng.uniform(-spread_mm, spread_mm, 2), rng.uniform(*distance_mm)])
        poses.append((rotation, position - rotation @ centre))
    return poses


def _undistortion_gap_px(estimate: CameraCalibration, truth: CameraCalibration, step: int = 4) -> np.ndarray:
    width, height = truth.image_size
    u, v = np.meshgrid(np.arange(0, width, step, dtype=float), np.arange(0, height, step, dtype=float))
    grid = np.stack([u, v], axis=-1)
    return np.linalg.norm(undistort_pixels(grid, estimate, truth.camera_matrix) - undistort_pixels(grid, truth), axis=-1)


def test_sr4000_chessboard_calibration_recovers_the_published_lens():
    """Paper 1 calibrates the TOF from 50 chessboard views; so does this test (k3 fixed at 0).

    Tolerances are set from five seeds of this setup: |Δf| ≤ 0.19 %, |Δc| ≤ 0.66 px, ray-direction gap
    median ≤ 0.59 px and max ≤ 0.93 px over the image.
    """
    truth = sr4000_calibration()
    pattern = CalibrationPattern("chessboard", 8, 6, 20.0)
    views = [render_pattern(pattern, truth, r, t) for r, t in _board_poses(pattern, 50, (330, 420), 60, seed=0)]
    result = calibrate_camera(views, pattern, flags=cv2.CALIB_FIX_K3)
    assert len(result.used_views) >= 30  # boards partly out of view are skipped
    assert result.rms_px < 0.12
    np.testing.assert_allclose(result.calibration.focal_px, (262.92, 262.92), rtol=3e-3)
    np.testing.assert_allclose(result.calibration.principal_point_px, (88.0, 69.0), atol=1.0)
    assert result.calibration.dist_coeffs[0] == pytest.approx(-0.8259, abs=0.015)
    gap = _undistortion_gap_px(result.calibration, truth)
    assert np.median(gap) < 0.75 and gap.max() < 1.5
    # Ignoring the distortion altogether would be off by > 10 px in the corners.
    assert _undistortion_gap_px(truth.with_distortion(None), truth).max() > 10.0


def test_circle_grid_stereo_calibration_recovers_the_rig():
    """Paper 2 calibrates its stereo pair on a grid of circular control points at 10 depths.

    Over five seeds of this setup: reprojection RMS 0.025 px, |Δf| ≤ 0.3 px, |Δc| ≤ 0.6 px, baseline
    within 0.03 %, |ΔT| ≤ 0.3 mm, rotation error ≤ 0.08°.
    """
    left = CameraCalibration([[400.0, 0, 161.0], [0, 400.0, 118.5], [0, 0, 1]], (-0.1, 0.02, 0, 0, 0), (320, 240))
    right = CameraCalibration([[404.0, 0, 158.0], [0, 404.0, 121.0], [0, 0, 1]], (-0.08, 0.01, 0, 0, 0), (320, 240))
    r_left, t_left = look_at((-25.0, 0.0, 0.0), (-22.0, 0.0, 200.0), up=(0, -1, 0))
    r_right, t_right = look_at((25.0, 0.0, 0.0), (22.0, 0.5, 200.0), up=(0.01, -1, 0))
    pattern = CalibrationPattern("circles", 7, 5, 12.0)
    left_views, right_views = [], []
    for board_rotation, board_translation in _board_poses(pattern, 10, (170, 260), 15, seed=1):
        # Board pose in the rig (= world) frame, seen by both cameras.
        for rotation, translation, views, camera in ((r_left, t_left, left_views, left), (r_right, t_right, right_views, right)):
            views.append(render_pattern(pattern, camera, rotation @ board_rotation, rotation @ board_translation + translation))
    left_result = calibrate_camera(left_views, pattern, flags=cv2.CALIB_FIX_K3)
    right_result = calibrate_camera(right_views, pattern, flags=cv2.CALIB_FIX_K3)
    for result, truth in ((left_result, left), (right_result, right)):
        assert result.rms_px < 0.05
        np.testing.assert_allclose(result.calibration.focal_px, truth.focal_px, rtol=2e-3)
        np.testing.assert_allclose(result.calibration.principal_point_px, truth.principal_point_px, atol=1.0)
        assert np.median(_undistortion_gap_px(result.calibration, truth)) < 0.75
    rotation, translation, rms = stereo_calibrate(left_views, right_views, pattern, left_result.calibration,
                                                  right_result.calibration)
    true_rotation = r_right @ r_left.T
    true_translation = t_right - true_rotation @ t_left
    assert rms < 0.05
    assert np.linalg.norm(translation) == pytest.approx(50.0, rel=1e-3)
    np.testing.assert_allclose(translation, true_translation, atol=0.5)
    angle_error = np.degrees(np.linalg.norm(cv2.Rodrigues(rotation @ true_rotation.T)[0]))
    assert angle_error < 0.15


def test_detections_sit_on_the_true_projections():
    camera = CameraCalibration([[450.0, 0, 239.7], [0, 450.0, 181.1], [0, 0, 1]], (-0.2, 0.05, 0, 0, 0), (480, 360))
    for kind in ("chessboard", "circles"):
        pattern = CalibrationPattern(kind, 9, 6, 15.0)
        rotation, translation = _board_poses(pattern, 1, (290, 300), 5, seed=2)[0]
        found = find_pattern(render_pattern(pattern, camera, rotation, translation), pattern)
        truth, _ = cv2.projectPoints(pattern.object_points_mm().astype(float), cv2.Rodrigues(rotation)[0],
                                     translation, camera.camera_matrix, camera.dist_coeffs)
        truth = truth.reshape(-1, 2)
        if np.linalg.norm(found[0] - truth[0]) > np.linalg.norm(found[0] - truth[-1]):
            found = found[::-1]  # a symmetric pattern may be reported from its other end
        assert np.sqrt(np.mean(np.sum((found - truth) ** 2, axis=1))) < 0.12


def test_missing_pattern_and_bad_inputs_raise():
    pattern = CalibrationPattern("chessboard", 8, 6, 20.0)
    blank = np.full((144, 176), 128, np.uint8)
    assert find_pattern(blank, pattern) is None
    with pytest.raises(ValueError, match="found in 0 of 3"):
        calibrate_camera([blank] * 3, pattern)
    with pytest.raises(ValueError, match="uint8 grayscale"):
        find_pattern(np.zeros((10, 10), np.float32), pattern)
    with pytest.raises(ValueError, match="kind must be"):
        CalibrationPattern("dots", 8, 6, 20.0)
    with pytest.raises(ValueError, match="pitch_mm must be > 0"):
        CalibrationPattern("circles", 8, 6, 0.0)

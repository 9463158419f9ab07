"""TOF lens distortion: paper 1's eq. (2), point undistortion and whole-image undistortion (SR4000 lens)."""
import cv2
import numpy as np
import pytest

from detectors.geometry import (
    CameraCalibration,
    Undistorter,
    distort_pixels,
    radial_distort_normalized,
    sr4000_calibration,
    undistort_pixels,
)


def _pixel_grid(camera: CameraCalibration, step: int = 1) -> np.ndarray:
    width, height = camera.image_size
    u, v = np.meshgrid(np.arange(0, width, step, dtype=float), np.arange(0, height, step, dtype=float))
    return np.stack([u, v], axis=-1)


def test_sr4000_calibration_is_the_published_one():
    camera = sr4000_calibration()
    assert camera.image_size == (176, 144)
    assert camera.focal_px == (262.92, 262.92)
    assert camera.principal_point_px == (88.0, 69.0)
    np.testing.assert_allclose(camera.dist_coeffs, [-0.8259, 0.6561, 2.70e-6, -3.26e-5, 0.0])


def test_equation_2_is_opencvs_radial_model():
    """x_d = x (1 + k1 r² + k2 r⁴ + k3 r⁶): equal to cv2.projectPoints without tangential terms."""
    k1, k2, k3 = -0.8259, 0.6561, 0.05
    xy = np.random.default_rng(0).uniform(-0.35, 0.35, (200, 2))
    ours = radial_distort_normalized(xy, k1, k2, k3)
    rays = np.column_stack([xy, np.ones(len(xy))])
    theirs, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), np.eye(3), np.array([k1, k2, 0, 0, k3]))
    np.testing.assert_allclose(ours, theirs.reshape(-1, 2), atol=1e-12)
    # The SR4000 lens is strongly barrel-distorted: the image corner (r² = 0.18) moves inwards by 13 %.
    corner = np.array([88.0, 69.0]) / 262.92
    ratio = np.linalg.norm(radial_distort_normalized(corner, -0.8259, 0.6561)) / np.linalg.norm(corner)
    assert ratio == pytest.approx(1 - 0.8259 * 0.1809 + 0.6561 * 0.1809**2, rel=1e-3)


def test_point_undistortion_inverts_the_sr4000_lens_to_a_micropixel():
    camera = sr4000_calibration()
    observed = _pixel_grid(camera)
    ideal = undistort_pixels(observed, camera)
    back = distort_pixels(ideal, camera)
    assert np.max(np.abs(back - observed)) < 1e-6
    # The correction is large in the corners (barrel distortion pushes them outwards when removed).
    shift = np.linalg.norm(ideal - observed, axis=-1)
    assert shift[0, 0] > 10.0 and shift[69, 88] < 1e-3


def test_image_undistortion_recovers_an_ideal_image():
    """A distorted view of an analytic scene, undistorted, matches the ideal pinhole view."""
    camera = sr4000_calibration()

    def scene(uv: np.ndarray) -> np.ndarray:  # smooth pattern in ideal pixel coordinates
        return 0.5 + 0.4 * np.sin(uv[..., 0] / 7.0) * np.cos(uv[..., 1] / 9.0)

    grid = _pixel_grid(camera)
    distorted = scene(undistort_pixels(grid, camera)).astype(np.float32)
    undistorted = Undistorter(camera)(distorted)
    valid = np.isfinite(undistorted)
    assert valid.mean() > 0.85  # the barrel-distorted frame covers most of the ideal frame
    error = np.abs(undistorted - scene(grid))[valid]
    assert np.median(error) < 2e-3 and error.max() < 0.02  # bilinear resampling of a 0.8-range pattern
    # Without undistortion the same comparison is far off: the test can fail.
    assert np.median(np.abs(distorted - scene(grid))) > 0.05


def test_nearest_mode_never_blends_depths():
    camera = sr4000_calibration()
    depth = np.where(_pixel_grid(camera)[..., 0] < 90, 400.0, 650.0).astype(np.float32)
    out = Undistorter(camera)(depth, interpolation="nearest")
    assert set(np.unique(out[np.isfinite(out)])) <= {400.0, 650.0}
    linear = Undistorter(camera)(depth)
    assert np.any((linear > 401) & (linear < 649))


def test_bad_inputs_raise():
    camera = sr4000_calibration()
    with pytest.raises(ValueError, match="image must be 144x176"):
        Undistorter(camera)(np.zeros((10, 10), np.float32))
    with pytest.raises(ValueError, match="interpolation"):
        Undistorter(camera)(np.zeros((144, 176), np.float32), interpolation="cubic")
    with pytest.raises(ValueError, match="camera_matrix focal"):
        CameraCalibration([[0, 0, 1], [0, 1, 1], [0, 0, 1]], None, (10, 10))
    with pytest.raises(ValueError, match="dist_coeffs"):
        CameraCalibration(np.eye(3), [1, 2, 3], (10, 10))
    with pytest.raises(ValueError, match="image_size"):
        CameraCalibration(np.eye(3), None, (0, 10))
    with pytest.raises(ValueError, match="last axis"):
        undistort_pixels(np.zeros((4, 3)), camera)

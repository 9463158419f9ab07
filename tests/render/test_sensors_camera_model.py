"""Camera model: ray/projection round trip and undistortion of a rendered checkerboard (SR4000 k1, k2)."""
import cv2
import numpy as np
import pytest

from render.sensors import CameraModel, load_sensor, pixel_rays

SUPERSAMPLE = 8
SQUARES = (10, 8)  # → 9 × 7 inner corners
PITCH = 0.06  # square size in normalised (z = 1) image-plane units
ORIGIN = (-0.30, -0.24)


@pytest.fixture(scope="module")
def sr4000():
    return load_sensor("sr4000").camera


def draw_checkerboard(camera: CameraModel, distorted: bool) -> np.ndarray:
    """A plane checkerboard at z = 1 drawn through cv2.projectPoints (anti-aliased by supersampling)."""
    s = SUPERSAMPLE
    k = camera.matrix.copy()
    k[:2] *= s
    k[:2, 2] += (s - 1) / 2.0  # pixel centres of the fine grid average onto the coarse pixel centres
    dist = camera.dist_coeffs if distorted else np.zeros(5)
    fine = np.zeros((camera.height * s, camera.width * s), np.uint8)
    t = np.linspace(0.0, 1.0, 40)
    for i in range(SQUARES[0]):
        for j in range(SQUARES[1]):
            if (i + j) % 2:
                continue
            xa, ya = ORIGIN[0] + i * PITCH, ORIGIN[1] + j * PITCH
            xb, yb = xa + PITCH, ya + PITCH
            outline = np.concatenate([
                np.c_[xa + (xb - xa) * t, np.full_like(t, ya)], np.c_[np.full_like(t, xb), ya + (yb - ya) * t],
                np.c_[xb - (xb - xa) * t, np.full_like(t, yb)], np.c_[np.full_like(t, xa), yb - (yb - ya) * t],
            ])
            uv, _ = cv2.projectPoints(np.c_[outline, np.ones(len(outline))], np.zeros(3), np.zeros(3), k, dist)
            cv2.fillPoly(fine, [np.rint(uv.reshape(-1, 2) * 16).astype(np.int32)], 255, shift=4)
    return cv2.resize(fine, (camera.width, camera.height), interpolation=cv2.INTER_AREA)


def line_residuals_px(image: np.ndarray) -> tuple[float, np.ndarray]:
    """Largest distance (px) of a detected corner from the straight line fitted to its row/column."""
    found, corners = cv2.findChessboardCornersSB(image, (SQUARES[0] - 1, SQUARES[1] - 1), flags=cv2.CALIB_CB_ACCURACY)
    assert found
    grid = corners.reshape(SQUARES[1] - 1, SQUARES[0] - 1, 2).astype(np.float64)
    worst = 0.0
    for line in list(grid) + list(grid.transpose(1, 0, 2)):
        centred = line - line.mean(axis=0)
        normal = np.linalg.svd(centred)[2][1]
        worst = max(worst, float(np.max(np.abs(centred @ normal))))
    return worst, grid


def test_undistorted_checkerboard_has_straight_lines(sr4000):
    distorted = draw_checkerboard(sr4000, distorted=True)
    curved, _ = line_residuals_px(distorted)
    straight, grid = line_residuals_px(sr4000.undistort_image(distorted))
    assert curved > 1.0
    assert straight < 0.3
    # and the corners land where an ideal pinhole camera with the same K puts them
    inner = np.array([[ORIGIN[0] + (i + 1) * PITCH, ORIGIN[1] + (j + 1) * PITCH]
                      for j in range(SQUARES[1] - 1) for i in range(SQUARES[0] - 1)])
    ideal = inner * [sr4000.fx, sr4000.fy] + [sr4000.cx, sr4000.cy]
    detected = grid.reshape(-1, 2)
    if np.linalg.norm(detected[0] - ideal[0]) > np.linalg.norm(detected[-1] - ideal[0]):
        detected = detected[::-1]  # the detector may start from the opposite corner
    assert np.max(np.linalg.norm(detected - ideal, axis=1)) < 0.3


def test_pixel_rays_round_trip_through_the_distorted_projection(sr4000):
    rays = pixel_rays(sr4000)
    assert np.allclose(np.linalg.norm(rays, axis=-1), 1.0, atol=1e-12)
    assert np.allclose(rays[int(sr4000.cy), int(sr4000.cx)], [0.0, 0.0, 1.0], atol=1e-9)
    v, u = np.mgrid[0 : sr4000.height, 0 : sr4000.width]
    back = sr4000.project(rays.reshape(-1, 3) * 750.0)  # any distance along the ray
    assert np.max(np.abs(back - np.c_[u.ravel(), v.ravel()])) < 1e-3
    # barrel distortion (k1 < 0): the corner ray is wider than the pinhole ray through that pixel
    pinhole = np.hypot((0 - sr4000.cx) / sr4000.fx, (0 - sr4000.cy) / sr4000.fy)
    assert np.hypot(*rays[0, 0, :2]) / rays[0, 0, 2] > 1.15 * pinhole


def test_camera_model_rejects_bad_input(sr4000):
    with pytest.raises(ValueError, match="cx"):
        CameraModel(width=100, height=100, fx=100.0, fy=100.0, cx=150.0, cy=50.0)
    with pytest.raises(ValueError, match="points_cam"):
        sr4000.project(np.array([[0.0, 0.0, -1.0]]))
    with pytest.raises(ValueError, match="img"):
        sr4000.undistort_image(np.zeros((10, 10)))
    folded = CameraModel(width=200, height=200, fx=100.0, fy=100.0, cx=100.0, cy=100.0, k1=-3.0)
    with pytest.raises(ValueError, match="distortion"):
        pixel_rays(folded)

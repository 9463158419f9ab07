"""Camera model against an independent pinhole + Brown–Conrady formula written here (issue 16).

The model is OpenCV's (Bradski & Kaehler, "Learning OpenCV", ch. 11; OpenCV docs, calib3d):
x' = X/Z, y' = Y/Z, r² = x'² + y'²,
x'' = x'(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x'y' + p2 (r² + 2x'²),
y'' = y'(1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y'²) + 2 p2 x'y',
u = fx x'' + cx, v = fy y'' + cy (no skew). The tests in test_sensors_camera_model.py draw their
reference through cv2 with the model's own matrix, so a wrong matrix passed them; these do not.
"""
import math

import numpy as np
import pytest

from render.sensors import CameraModel, pixel_rays

# a deliberately asymmetric camera: every coefficient non-zero, fx != fy, principal point off-centre
CAMERA = dict(width=48, height=36, fx=40.0, fy=44.0, cx=22.0, cy=19.0, k1=-0.12, k2=0.03, p1=0.004, p2=-0.003,
              k3=0.002)


def brown_conrady_px(points: np.ndarray, c: dict) -> np.ndarray:
    """Pixel (u, v) of camera-frame points by the published formula (independent of cv2)."""
    x, y = points[:, 0] / points[:, 2], points[:, 1] / points[:, 2]
    r2 = x * x + y * y
    radial = 1 + c["k1"] * r2 + c["k2"] * r2**2 + c["k3"] * r2**3
    xd = x * radial + 2 * c["p1"] * x * y + c["p2"] * (r2 + 2 * x * x)
    yd = y * radial + c["p1"] * (r2 + 2 * y * y) + 2 * c["p2"] * x * y
    return np.c_[c["fx"] * xd + c["cx"], c["fy"] * yd + c["cy"]]


def test_projection_follows_the_pinhole_and_brown_conrady_formula():
    """Guards against a skew term in K (`matrix` [[fx, ±1, cx], ...]) and a wrong reshape of the points."""
    camera = CameraModel(**CAMERA)
    rng = np.random.default_rng(3)
    points = np.c_[rng.uniform(-0.4, 0.4, (50, 2)), np.ones(50)] * rng.uniform(100, 900, (50, 1))
    np.testing.assert_allclose(camera.project(points), brown_conrady_px(points, CAMERA), atol=1e-9)
    np.testing.assert_allclose(camera.matrix, [[40.0, 0, 22.0], [0, 44.0, 19.0], [0, 0, 1]])
    single = camera.project(points[0])  # one point given as a flat 3-vector
    assert single.shape == (1, 2)


def test_pixel_rays_reproduce_every_pixel_centre_through_the_published_formula():
    """Unit rays whose formula projection is the pixel centre, within the 1e-3 px round-trip bound;
    guards the matrix and the undistortion criteria as well as the reshapes of the pixel grid."""
    camera = CameraModel(**CAMERA)
    rays = pixel_rays(camera)
    assert rays.shape == (36, 48, 3)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=-1), 1.0, atol=1e-12)
    v, u = np.mgrid[0:36, 0:48]
    back = brown_conrady_px(rays.reshape(-1, 3), CAMERA)
    assert np.max(np.abs(back - np.c_[u.ravel(), v.ravel()])) < 1e-3


def test_pixel_rays_are_read_only():
    """The cached rays are shared by every caller; guards against `rays.flags.writeable = True`."""
    rays = pixel_rays(CameraModel(**CAMERA))
    with pytest.raises(ValueError):
        rays[0, 0, 0] = 0.0


def test_a_fold_just_inside_the_corner_is_refused_and_one_just_outside_accepted():
    """Radial k1 < 0 maps r ↦ r(1 + k1 r²), which peaks at r² = −1/(3 k1) with distorted radius
    (2/3)/√(−3 k1); a pixel beyond that radius has no ray. With fx = 20 px on a 40 px square the
    corner lies at r_d = 1.3789: k1 = −0.080 folds inside it (max 1.361), k1 = −0.070 does not (1.455).
    The fold leaves a round-trip error of only ~0.3 px, so this guards the 1e-3 px tolerance."""
    corner = math.hypot(19.5, 19.5) / 20.0
    for k1, invertible in ((-0.080, False), (-0.070, True)):
        assert ((2 / 3) / math.sqrt(-3 * k1) > corner) == invertible
        camera = CameraModel(width=40, height=40, fx=20.0, fy=20.0, cx=19.5, cy=19.5, k1=k1)
        if invertible:
            assert np.all(np.isfinite(pixel_rays(camera)))
        else:
            with pytest.raises(ValueError, match="not invertible"):
                pixel_rays(camera)


def test_principal_point_bounds_are_the_pixel_centres_of_the_first_and_last_pixel():
    """cx, cy in [0, width − 1] and [0, height − 1], both ends included; the message names the range.
    Guards each bound of the validator (< vs <=, ±1 in the constants, width ± 1)."""
    base = dict(width=8, height=6, fx=10.0, fy=10.0)
    for cx, cy in ((0.0, 0.0), (7.0, 5.0), (0.5, 0.5), (5.5, 3.5)):
        CameraModel(**base, cx=cx, cy=cy)
    for cx in (-0.5, 7.5):
        with pytest.raises(ValueError, match=r"cx: must lie in \[0, width - 1\] = \[0, 7\] px"):
            CameraModel(**base, cx=cx, cy=2.0)
    for cy in (-0.5, 5.5):
        with pytest.raises(ValueError, match=r"cy: must lie in \[0, height - 1\] = \[0, 5\] px"):
            CameraModel(**base, cx=2.0, cy=cy)


def test_points_on_or_behind_the_camera_plane_are_refused():
    """z must be > 0 (a point at z = 0 has no image); guards `<= 0` → `< 0` and → `<= -1`."""
    camera = CameraModel(**CAMERA)
    for z in (0.0, -0.5):
        with pytest.raises(ValueError, match="points_cam"):
            camera.project(np.array([[1.0, 2.0, z]]))


def test_undistort_image_accepts_colour_images():
    """An H×W×3 image is undistorted per channel (guards the shape check `shape[:2]` → `shape[:3]`);
    a uniform image stays uniform away from the border."""
    camera = CameraModel(**CAMERA)
    image = np.full((36, 48, 3), (10, 20, 30), np.uint8)
    out = camera.undistort_image(image)
    assert out.shape == image.shape
    np.testing.assert_array_equal(out[14:22, 18:28], image[14:22, 18:28])

"""Camera extrinsics/intrinsics project known world points to the expected pixels (cv2.projectPoints);
stereo baseline and convergence; LED layout and beam exponent."""
from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from scenes import LedArray, StereoPair, load_scene


def _project(camera, points):
    rotation, translation = camera.extrinsics()
    rvec, _ = cv2.Rodrigues(rotation)
    pixels, _ = cv2.projectPoints(
        np.asarray(points, float), rvec, translation, camera.intrinsic_matrix(), camera.distortion_coefficients()
    )
    return pixels.reshape(-1, 2)


def test_extrinsics_are_a_rotation_and_put_the_camera_at_its_position():
    camera = load_scene("bench-small").cameras[0]
    rotation, translation = camera.extrinsics()
    assert np.allclose(rotation @ rotation.T, np.eye(3)) and np.linalg.det(rotation) == pytest.approx(1.0)
    assert np.allclose(rotation @ np.array(camera.position_mm) + translation, 0.0)
    # OpenCV axes: x right = world +x, y down = world -y (up is +y), z forward = world -z
    assert np.allclose(rotation, [[1, 0, 0], [0, -1, 0], [0, 0, -1]])


def test_bench_camera_projects_a_skin_point_to_the_hand_computed_pixel():
    camera = load_scene("bench-small").cameras[0]
    # (4, 2, 0) is 120 mm in front: u = 80 + 600 * 4 / 120 = 100, v = 64 + 600 * (-2) / 120 = 54
    assert np.allclose(_project(camera, [[4.0, 2.0, 0.0], [0.0, 0.0, 0.0]]), [[100.0, 54.0], [80.0, 64.0]])


def test_tof_distortion_follows_the_published_model():
    tof = next(c for c in load_scene("fernandez2017-hand-dorsum").cameras if c.kind == "tof")
    # camera at (90, 0, 400) looking down; world (130, 20, 0) -> normalised (0.1, -0.05)
    x, y = 0.1, -0.05
    r2 = x * x + y * y
    radial = 1 + tof.k1 * r2 + tof.k2 * r2**2 + tof.k3 * r2**3  # Fernandez & Armada eq. (2)
    xd = x * radial + 2 * tof.p1 * x * y + tof.p2 * (r2 + 2 * x * x)
    yd = y * radial + tof.p1 * (r2 + 2 * y * y) + 2 * tof.p2 * x * y
    expected = [88.0 + 262.92 * xd, 69.0 + 262.92 * yd]
    assert np.allclose(_project(tof, [[130.0, 20.0, 0.0]]), [expected], atol=1e-6)
    assert expected[0] == pytest.approx(88.0 + 26.292 * 0.98978, abs=1e-3)  # barrel: pulled towards the centre


def _pair(**changes):
    pair = load_scene("chen2013-forearm-acf").stereo_pairs[0]
    return StereoPair.model_validate({**pair.model_dump(), **changes})


def test_parallel_stereo_disparity_is_focal_times_baseline_over_depth():
    left, right = _pair(convergence_deg=0.0).cameras()
    assert np.allclose(left.position_mm, [-35.0, 0.0, 249.0]) and np.allclose(right.position_mm, [35.0, 0.0, 249.0])
    point = [[0.0, 10.0, 0.0]]
    (ul, vl), (ur, vr) = _project(left, point)[0], _project(right, point)[0]
    assert ul - ur == pytest.approx(666.667 * 70.0 / 249.0) and vl == pytest.approx(vr)


def test_stereo_convergence_turns_both_axes_onto_the_look_at_point():
    for camera in _pair(convergence_deg=math.degrees(2 * math.atan(35.0 / 249.0))).cameras():
        assert np.allclose(_project(camera, [[0.0, 0.0, 0.0]]), [[375.5, 239.5]], atol=1e-6)
    # the preset's 16 deg: the axes cross 35 / tan(8 deg) = 249.04 mm from the baseline, 0.04 mm under z = 0
    left, right = _pair().cameras()
    crossing = np.array([0.0, 0.0, 249.0 - 35.0 / math.tan(math.radians(8.0))])
    for camera in (left, right):
        rotation, translation = camera.extrinsics()
        x, y, _ = rotation @ crossing + translation
        assert abs(x) < 1e-9 and abs(y) < 1e-9


def _array(**fields):
    base = dict(name="a", line={"start_mm": [0, -10, 50], "end_mm": [0, 10, 50], "count": 5},
                aim_point_mm=[0, 0, 0], peak_nm=940, fwhm_nm=40, radiant_intensity_mW_sr=10, half_angle_deg=60)
    return LedArray.model_validate({**base, **fields})


def test_led_linear_layout_and_aim():
    led = _array()
    assert np.allclose(led.diode_positions_mm()[:, 1], [-10, -5, 0, 5, 10])
    directions = led.diode_directions()
    assert np.allclose(np.linalg.norm(directions, axis=1), 1.0) and np.allclose(directions[2], [0, 0, -1])
    assert np.allclose(directions[0], np.array([0, 10, -50]) / math.hypot(10, 50))
    assert len(load_scene("fernandez2017-forearm").leds[0].diode_positions_mm()) == 48


@pytest.mark.parametrize("half_angle, exponent", [(60.0, 1.0), (55.0, math.log(0.5) / math.log(math.cos(math.radians(55))))])
def test_led_cos_exponent_halves_the_intensity_at_the_half_angle(half_angle, exponent):
    m = _array(half_angle_deg=half_angle).cos_exponent
    assert m == pytest.approx(exponent)
    assert math.cos(math.radians(half_angle)) ** m == pytest.approx(0.5)

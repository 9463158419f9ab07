"""Converging NIR stereo pair geometry (Firefly MV preset)."""
import math

import cv2
import numpy as np
import pytest

from render.sensors import load_sensor


@pytest.fixture(scope="module")
def pair():
    return load_sensor("firefly_mv_stereo")


def test_optical_axes_cross_at_the_convergence_distance(pair):
    expected = 0.5 * pair.baseline_mm / math.tan(math.radians(pair.convergence_deg) / 2)
    assert pair.convergence_distance_mm == pytest.approx(expected, rel=1e-12)
    point = np.array([0.0, 0.0, pair.convergence_distance_mm])
    for sensor, (r, t) in zip((pair.left, pair.right), pair.extrinsics()):
        uv = sensor.camera.project((r @ point + t)[None])
        assert np.allclose(uv, [[sensor.camera.cx, sensor.camera.cy]], atol=1e-9)


def test_relative_pose_has_the_baseline_and_convergence_angle(pair):
    rotation, translation = pair.relative_pose()
    assert np.linalg.norm(translation) == pytest.approx(pair.baseline_mm, rel=1e-12)
    angle = np.linalg.norm(cv2.Rodrigues(rotation)[0])
    assert math.degrees(angle) == pytest.approx(pair.convergence_deg, rel=1e-12)
    (r_l, t_l), _ = pair.extrinsics()
    centre_left = -r_l.T @ t_l
    assert np.allclose(centre_left, [-pair.baseline_mm / 2, 0.0, 0.0], atol=1e-12)


def test_triangulation_recovers_points_from_both_views(pair):
    rng = np.random.default_rng(7)
    points = np.c_[rng.uniform(-60, 60, 20), rng.uniform(-40, 40, 20), rng.uniform(200, 320, 20)]
    projections = pair.projection_matrices()
    uv = [s.camera.project((r @ points.T).T + t) for s, (r, t) in zip((pair.left, pair.right), pair.extrinsics())]
    homogeneous = cv2.triangulatePoints(projections[0], projections[1], uv[0].T, uv[1].T)
    assert np.allclose((homogeneous[:3] / homogeneous[3]).T, points, atol=1e-6)


def test_preset_carries_filter_polariser_and_distinct_fixed_patterns(pair):
    left, right = pair.left, pair.right
    assert left.filter(940.0) == pytest.approx(left.filter.peak_transmission, rel=1e-6)
    assert left.filter(800.0) < 1e-3 and left.filter(1100.0) < 1e-3
    assert left.polarizer.extinction_ratio == pytest.approx(1000.0)
    qe = left.emva.qe
    assert qe(850.0) > qe(940.0) > qe(1000.0) > qe(1060.0)  # CMOS QE falls past 940 nm
    assert left.emva.pattern_seed != right.emva.pattern_seed
    assert (left.camera.width, left.camera.height, left.emva.bit_depth) == (752, 480, 10)


def test_stereo_parameters_are_validated(pair):
    data = pair.model_dump()
    with pytest.raises(ValueError, match="convergence_deg"):
        type(pair).model_validate({**data, "convergence_deg": 95.0})
    with pytest.raises(ValueError, match="baseline_mm"):
        type(pair).model_validate({**data, "baseline_mm": 0.0})

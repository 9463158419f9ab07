"""Geometry queries against hand-computed points, on the planar bench patch and on a forearm."""
from __future__ import annotations

import numpy as np
import pytest

from scenes import Scene, load_scene
from scenes.segments import point_segment_distance, segment_segment_distance
from scenes.surfaces import CylinderSurface

# bench-small: epidermis 0.0749 mm (18.3 + 56.6 um), dermis 1.2 mm, fat 2 + (25 - 18.5) * 10 / 21.5 mm
BENCH_TOPS = [0.0, 0.0749, 1.2749, 1.2749 + 2.0 + 6.5 * 10.0 / 21.5]


@pytest.fixture(scope="module")
def bench():
    return load_scene("bench-small").geometry()


def test_planar_layer_tops_and_indices(bench):
    assert np.allclose(bench.layer_tops_mm, BENCH_TOPS, atol=1e-12)
    assert np.allclose(bench.layer_bottoms_mm, BENCH_TOPS[1:] + [np.inf], atol=1e-12)
    points = np.array([[0, 0, 1.0], [3, 4, -0.05], [0, 0, -1.0], [5, 5, -3.0], [0, 0, -7.0], [0, 0, -0.0749]])
    assert bench.layer_index(points).tolist() == [-1, 0, 1, 2, 3, 1]  # a boundary point joins the deeper layer
    assert np.allclose(bench.depth_below_surface(points), [-1.0, 0.05, 1.0, 3.0, 7.0, 0.0749])


def test_planar_surface_point_and_normal(bench):
    point, normal = bench.surface_point_and_normal(np.array([1.5, -3.0]), np.array([2.0, 7.0]))
    assert np.allclose(point, [[1.5, 2.0, 0.0], [-3.0, 7.0, 0.0]]) and np.allclose(normal, [[0, 0, 1]] * 2)


def test_planar_vein_distances(bench):
    # shallow: x = -8, depth 1.9, along y; medium: (0, -20, -2.6) -> (4, 20, -2.6); deep: spline through (11, 0, -3.6)
    points = np.array([[-8.0, 5.0, -3.4], [-5.0, 0.0, -1.9], [2.0, 0.0, -2.6], [2.0, 0.0, -0.6], [11.0, 0.0, -5.4]])
    distance = bench.vein_distance(points)
    assert distance.shape == (5, 3)
    assert np.allclose(distance[:, 0], [1.5, 3.0, np.hypot(10.0, 0.7), np.hypot(10.0, 1.3), np.hypot(19.0, 3.5)])
    assert np.allclose(distance[2:4, 1], [0.0, 2.0])
    assert distance[4, 2] == pytest.approx(1.8, abs=1e-6)  # the spline keeps its control point (11, 0, 3.6)
    assert bench.vein_index(points).tolist() == [-1, -1, 1, -1, -1]
    assert bench.vein_index(np.array([[11.0, 0.0, -4.8]])).tolist() == [2]


def test_spline_is_smooth_and_sampled_at_the_step(bench):
    deep = bench.veins[2].points_mm
    steps = np.linalg.norm(np.diff(deep, axis=0), axis=1)
    assert steps.max() <= 2.0 + 1e-9 and len(deep) >= 21
    assert any(np.allclose(p, [11.0, 0.0, -3.6]) for p in deep)
    assert deep[:, 0].max() == pytest.approx(11.0, abs=0.05)  # natural spline peaks at the middle knot


def test_forearm_surface_depth_and_vein_placement(forearm_data):
    geometry = Scene.from_data(forearm_data).geometry()
    # R = 40: above x = 24 the skin is at z = -40 + sqrt(40^2 - 24^2) = -8 with normal (0.6, 0, 0.8)
    point, normal = geometry.surface_point_and_normal(24.0, 3.0)
    assert np.allclose(point, [24.0, 3.0, -8.0]) and np.allclose(normal, [0.6, 0.0, 0.8])
    assert np.all(np.isnan(geometry.surface_point_and_normal(41.0, 0.0)[0]))
    # depth 5 along the normal: (24, y, -8) - 5 (0.6, 0, 0.8) = (21, y, -12), 35 mm from the axis
    tube = geometry.veins[0]
    assert np.allclose(tube.points_mm[:, [0, 2]], [[21.0, -12.0]]) and tube.layer == "subcutaneous_fat"
    assert np.allclose(np.diff(tube.points_mm[:, 1]).max(), 2.0)
    assert np.allclose(geometry.layer_tops_mm, [0.0, 0.1, 1.3, 11.3])
    points = np.array([[0.0, 0.0, -10.0], [30.0, 0.0, -40.0], [0.0, 0.0, 1.0], [21.0, 0.0, -11.0], [0.0, 0.0, -39.0]])
    assert np.allclose(geometry.depth_below_surface(points), [10.0, 10.0, -1.0, 40.0 - np.hypot(21.0, 29.0), 39.0])
    assert geometry.layer_index(points).tolist() == [2, 2, -1, 2, 3]
    assert np.allclose(geometry.vein_distance(points[3:4]), 1.0)


def test_cylinder_depth_range_of_a_chord_is_exact():
    # a chord from x = -10 to 10 at z = -5 on R = 40: ends 36.4 mm from the axis, middle 35 mm
    shallow, deep = CylinderSurface(40.0).depth_range(np.array([[-10.0, 0, -5.0]]), np.array([[10.0, 0, -5.0]]))
    assert shallow[0] == pytest.approx(40.0 - np.hypot(10.0, 35.0)) and deep[0] == pytest.approx(5.0)


def test_transverse_vein_on_a_forearm_is_checked_between_samples(forearm_data):
    # a vein across the arm at depth 8 (32 mm from the axis): sampled every 2 mm in x, each chord dips
    # about 32 (2 / 40)^2 / 8 = 0.01 mm deeper than its end samples; every 0.5 mm, 6e-4 mm
    radius = 3.3 - 1e-3
    assert 8.0 + radius < 11.3  # the samples alone stay above the fat/muscle boundary at 11.3 mm
    forearm_data["veins"] = [{"name": "v", "points": [[-20.0, 0.0, 8.0], [20.0, 0.0, 8.0]], "radius_mm": radius}]
    with pytest.raises(ValueError, match="reaches the subcutaneous_fat/muscle boundary at depth 11.300 mm"):
        Scene.from_data(forearm_data)
    forearm_data["veins"][0]["step_mm"] = 0.5
    assert Scene.from_data(forearm_data).geometry().veins[0].layer == "subcutaneous_fat"


def test_segment_distances_match_dense_sampling():
    rng = np.random.default_rng(7)
    p0, p1, q0, q1 = (rng.uniform(-5, 5, (6, 3)) for _ in range(4))
    exact = segment_segment_distance(p0, p1, q0, q1)
    s = np.linspace(0, 1, 801)[:, None]
    for i in range(6):
        a = p0[i] + s * (p1[i] - p0[i])
        for j in range(6):
            b = q0[j] + s * (q1[j] - q0[j])
            sampled = np.sqrt(((a[:, None] - b[None]) ** 2).sum(-1)).min()
            # sampling can only overestimate, by at most half a step along each segment
            bound = (np.linalg.norm(p1[i] - p0[i]) + np.linalg.norm(q1[j] - q0[j])) / 1600
            assert exact[i, j] - 1e-12 <= sampled <= exact[i, j] + bound
    # parallel and crossing cases, by hand
    assert segment_segment_distance([[0, 0, 0]], [[1, 0, 0]], [[0.5, 2, 0]], [[3, 2, 0]])[0, 0] == pytest.approx(2.0)
    assert segment_segment_distance([[0, 0, 0]], [[1, 0, 0]], [[0.5, -1, 1]], [[0.5, 1, 1]])[0, 0] == pytest.approx(1.0)
    assert point_segment_distance([[2, 1, 0], [-1, 0, 0]], [[0, 0, 0]], [[1, 0, 0]]).tolist() == [np.sqrt(2), 1.0]

"""Vein pixels of the SWIR image mapped onto the TOF's 3D surface (paper 1, Fig. 2 and Figs. 6b/10b/14b).

Scene: a textured forearm (cylinder r = 35 mm) seen from 300 mm by the SR4000 (its published lens) and
by a SWIR camera sharing its centre, rolled 4° about the optical axis, 636×508 px with f = 1000 px and
k1 = −0.1. For co-centred cameras the mapping between undistorted pixels is exactly a similarity, so
the registration itself adds no parallax error; what remains is RANSAC's error and the bilinear sampling
of the TOF xyz image.
"""
import numpy as np
import pytest

from detectors.geometry import (
    CameraCalibration,
    Rigid2D,
    SwirToTofMapping,
    ransac_rigid_2d,
    sr4000_calibration,
    swir_pixels_to_tof_points,
)
from detectors.geometry.distortion import distort_pixels, undistort_pixels
from detectors.geometry.synthetic import CylinderScene, camera_rays, look_at

ROLL_RAD = np.deg2rad(4.0)
SCENE = CylinderScene(radius_mm=35.0, table_z_mm=-70.0)


@pytest.fixture(scope="module")
def rig():
    tof = sr4000_calibration()
    swir = CameraCalibration([[1000.0, 0, 317.5], [0, 1000.0, 253.5], [0, 0, 1]], (-0.1, 0, 0, 0, 0), (636, 508))
    r_tof, t_tof = look_at((0.0, 0.0, 300.0), (0.0, 0.0, -35.0))
    c, s = np.cos(ROLL_RAD), np.sin(ROLL_RAD)
    roll = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    r_swir, t_swir = roll @ r_tof, roll @ t_tof
    scale = 1000.0 / 262.92
    truth = Rigid2D(ROLL_RAD, swir.camera_matrix[:2, 2] - scale * roll[:2, :2] @ tof.camera_matrix[:2, 2], scale)
    return tof, swir, (r_tof, t_tof), (r_swir, t_swir), truth


def _surface_points_in_camera(camera, pose):
    """World points hit by each pixel's ray and whether they lie on the cylinder."""
    rotation, translation = pose
    origin, directions = camera_rays(camera, rotation, translation)
    t, on_cylinder = SCENE.hit_distance(origin, directions)
    return origin + t[..., None] * directions, on_cylinder


def _to_camera(points_world, pose):
    rotation, translation = pose
    return points_world @ rotation.T + translation


def test_ransac_on_control_points_then_mapping_recovers_surface_points(rig):
    tof, swir, tof_pose, swir_pose, truth = rig
    rng = np.random.default_rng(0)
    # 100 control points on the forearm, seen by both cameras (paper 1: 5 per scene × 20 scenes).
    angle = rng.uniform(-1.0, 1.0, 100)
    world = np.column_stack([35 * np.sin(angle), rng.uniform(-50, 50, 100), 35 * np.cos(angle) - 35])
    tof_px = distort_pixels(_project(world, tof_pose, tof), tof)
    swir_px = distort_pixels(_project(world, swir_pose, swir), swir) + rng.normal(0, 0.1, (100, 2))
    swir_px[:30] = rng.uniform((0, 0), (636, 508), (30, 2))  # 30 % mismatched pairs
    result = ransac_rigid_2d(undistort_pixels(tof_px, tof), undistort_pixels(swir_px, swir), threshold_px=1.5,
                             seed=0, estimate_scale=True)
    u, v = np.meshgrid(np.arange(176.0), np.arange(144.0))
    grid = np.stack([u.ravel(), v.ravel()], 1)
    assert np.max(np.linalg.norm(result.transform.apply(grid) - truth.apply(grid), axis=1)) < 0.1 * truth.scale

    tof_world, _ = _surface_points_in_camera(tof, tof_pose)
    tof_xyz = _to_camera(tof_world, tof_pose).astype(np.float32)
    su, sv = np.meshgrid(np.arange(0, 636, 4.0), np.arange(0, 508, 4.0))
    swir_pixels = np.stack([su, sv], axis=-1)
    swir_world, on_cylinder = _surface_points_in_camera(swir, swir_pose)
    expected = _to_camera(swir_world[::4, ::4], tof_pose)
    mapped = swir_pixels_to_tof_points(swir_pixels, swir, tof, result.transform, tof_xyz)
    assert mapped.shape == swir_pixels.shape[:-1] + (3,)
    # Away from the silhouette (where a TOF pixel mixes arm and table, like a flying pixel).
    facing = on_cylinder[::4, ::4] & (np.abs(swir_world[::4, ::4, 0]) < 0.8 * 35.0)
    error = np.linalg.norm(mapped - expected, axis=-1)[facing]
    assert facing.sum() > 3000 and np.all(np.isfinite(error))
    assert np.median(error) < 0.1  # mm; a TOF pixel spans ~1.1 mm at 300 mm
    assert np.percentile(error, 99) < 0.5
    # Ignoring the roll and the principal-point offset (scale only) misplaces points by millimetres.
    naive = swir_pixels_to_tof_points(swir_pixels, swir, tof, Rigid2D(0.0, (0, 0), truth.scale), tof_xyz)
    assert np.nanmedian(np.linalg.norm(naive - expected, axis=-1)[facing]) > 3.0


def _project(world, pose, camera):
    """Ideal (undistorted) pixels of world points."""
    points = _to_camera(world, pose)
    return points[:, :2] / points[:, 2:] * np.diag(camera.camera_matrix)[:2] + camera.camera_matrix[:2, 2]


def test_precomputed_mapping_of_a_vein_mask(rig):
    """The per-frame path: a SWIR vein mask → TOF-frame points via the lookup built once per rig."""
    tof, swir, tof_pose, swir_pose, truth = rig
    tof_world, _ = _surface_points_in_camera(tof, tof_pose)
    tof_xyz = _to_camera(tof_world, tof_pose).astype(np.float32)
    mapping = SwirToTofMapping(swir, tof, truth)
    mask = np.zeros((508, 636), bool)
    mask[200:215, 100:540] = True  # a vein 15 px wide running across the arm
    points = mapping.vein_points(mask, tof_xyz)
    swir_world, on_cylinder = _surface_points_in_camera(swir, swir_pose)
    expected = _to_camera(swir_world[mask], tof_pose)
    facing = on_cylinder[mask] & (np.abs(swir_world[mask][:, 0]) < 0.8 * 35.0)
    error = np.linalg.norm(points - expected, axis=1)[facing]
    assert facing.sum() > 2500 and np.median(error) < 0.1 and np.percentile(error, 99) < 0.5
    rows, cols = np.nonzero(mask)
    direct = swir_pixels_to_tof_points(np.column_stack([cols, rows]).astype(float), swir, tof, truth, tof_xyz)
    np.testing.assert_allclose(points, direct, atol=1e-3)  # float32 lookup vs float64 mapping
    swir_d = mapping.swir_d(tof_xyz)
    assert swir_d.shape == (508, 636, 3)
    np.testing.assert_allclose(swir_d[mask], points, atol=1e-6)
    with pytest.raises(ValueError, match="vein_mask must have the SWIR image shape"):
        mapping.vein_points(mask[:10], tof_xyz)


def test_pixels_outside_the_tof_view_or_next_to_invalid_returns_are_nan(rig):
    tof, swir, tof_pose, _, truth = rig
    tof_world, _ = _surface_points_in_camera(tof, tof_pose)
    xyz = _to_camera(tof_world, tof_pose).astype(np.float32)
    xyz[70, 90] = np.nan  # a pixel without a valid TOF return
    ideal_swir = truth.apply(undistort_pixels(np.array([[90.0, 70.0]]), tof))
    hole = distort_pixels(ideal_swir, swir)
    out = swir_pixels_to_tof_points(np.array([[-900.0, -900.0], hole[0]]), swir, tof, truth, xyz)
    assert np.all(np.isnan(out))
    with pytest.raises(ValueError, match=r"tof_xyz_mm must be \(144, 176, 3\)"):
        swir_pixels_to_tof_points(np.zeros((1, 2)), swir, tof, truth, np.zeros((10, 10, 3)))

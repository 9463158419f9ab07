"""Geometric ground truth (render.truth) against closed-form pinhole geometry.

A vein along y at depth d (radius r) seen from straight above at height h: its silhouette spans
|u − cx| < fx tan(asin(r / (h + d))) in every row; a ray with x-slope s = tan θ leaving the skin at
x0 enters the tube after the distance where (x0 + s δ)² + (δ − d)² = r², δ the depth along z.
A forearm cylinder of radius R from height H above its top is grazed at |u − cx| = fx tan(asin(R / (H + R))).
"""
import math

import cv2
import numpy as np
import pytest

import scenes
from render.truth import calibration, camera_truth, centrelines, control_points, project_points, skin_hit

SR4000_DISTORTION = {"k1": -0.8259, "k2": 0.6561, "p1": 2.70e-6, "p2": -3.26e-5}


def camera(name="cam", width=41, height=33, f=500.0, height_mm=100.0, x_mm=0.0, kind="swir", sensor="goldeye_p032",
           position_mm=None, look_at_mm=None, **distortion):
    """A camera straight above (x_mm, 0) at `height_mm`, or posed by position/look-at."""
    return {"name": name, "kind": kind, "width_px": width, "height_px": height, "fx": f, "fy": f,
            "cx": (width - 1) / 2, "cy": (height - 1) / 2, "sensor": sensor, "exposure_s": 0.0033,
            "position_mm": position_mm or [x_mm, 0.0, height_mm], "look_at_mm": look_at_mm or [x_mm, 0.0, 0.0],
            **distortion}


def planar_scene(cameras, depth_mm=2.5, radius_mm=1.0, size_mm=(200.0, 200.0)):
    end = 0.45 * size_mm[1]
    return scenes.Scene.from_data({
        "name": "truth", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": list(size_mm)},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0},
        "veins": [{"name": "v", "points": [[0.0, -end, depth_mm], [0.0, end, depth_mm]], "radius_mm": radius_mm}],
        "cameras": cameras,
    })


def forearm_scene(cameras, radius_mm=40.0, depth_mm=3.0):
    return scenes.Scene.from_data({
        "name": "arm",
        "site": {"kind": "forearm", "region": "forearm_anterior", "radius_mm": radius_mm, "length_mm": 400.0},
        "demographics": {"fitzpatrick": 3, "bmi": 25.0},
        "veins": [{"name": "top", "points": [[0.0, -190.0, depth_mm], [0.0, 190.0, depth_mm]], "radius_mm": 0.8}],
        "cameras": cameras,
    })


def columns(cam):
    return np.arange(cam.width_px) - cam.cx


def test_vein_columns_depths_and_surface_match_pinhole_geometry():
    h, d, r = 100.0, 2.5, 1.0
    scene = planar_scene([camera(f=500.0, height_mm=h)], depth_mm=d, radius_mm=r)
    cam = scene.cameras[0]
    truth = camera_truth(scene, cam)
    assert truth.roi.all()
    edge_px = cam.fx * math.tan(math.asin(r / (h + d)))
    du = np.abs(columns(cam))
    expected = np.broadcast_to(du < edge_px, truth.roi.shape)
    certain = np.abs(du - edge_px) > 1.0  # columns more than 1 px from the silhouette edge
    np.testing.assert_array_equal((truth.vein_id == 1)[:, certain], expected[:, certain])
    # surface: the plane z = 0 is parallel to the image plane, so every pixel has camera z = h
    np.testing.assert_allclose(truth.surface_depth_mm, h, atol=1e-9)
    np.testing.assert_allclose(truth.surface_point_mm[..., 2], 0.0, atol=1e-9)
    np.testing.assert_array_equal(truth.surface_normal, np.broadcast_to([0.0, 0.0, 1.0], truth.surface_normal.shape))
    # exact entry depth of the oblique ray continuation, from the 2-D line–circle intersection
    vein = truth.vein_id == 1
    slope = np.broadcast_to(columns(cam) / cam.fx, vein.shape)[vein]
    x0 = truth.surface_point_mm[vein][:, 0]
    # (x0 + s δ)² + (δ − d)² = r²  →  (1 + s²) δ² + 2 (x0 s − d) δ + x0² + d² − r² = 0
    a, b, c = 1 + slope**2, 2 * (x0 * slope - d), x0**2 + d**2 - r**2
    delta = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    ray = np.stack([np.broadcast_to(columns(cam) / cam.fx, vein.shape),
                    -np.broadcast_to((np.arange(cam.height_px) - cam.cy)[:, None] / cam.fy, vein.shape),
                    -np.ones(vein.shape)], axis=-1)[vein]
    along = delta * np.linalg.norm(ray, axis=1)  # depth δ → distance along the ray
    np.testing.assert_allclose(truth.vein_depth_mm[vein], along, atol=1e-6)
    np.testing.assert_allclose(truth.vein_centre_depth_mm[vein], d, atol=1e-9)
    assert np.isnan(truth.vein_depth_mm[~vein]).all() and np.isnan(truth.vein_centre_depth_mm[~vein]).all()
    # the centreline x = 0 projects onto the principal column (cx is a pixel centre here)
    mask = truth.centreline_masks["v"]
    assert mask[:, int(cam.cx)].all() and mask.sum() == cam.height_px


def test_vein_depth_along_near_vertical_rays_is_d_minus_the_chord():
    h, d, r = 4000.0, 2.5, 1.0  # θ ≤ 1e-3 rad over the tube: the oblique correction stays < 1e-3 mm
    scene = planar_scene([camera(f=h * 20 / 3.0, height_mm=h)], depth_mm=d, radius_mm=r)  # field ±3 mm
    truth = camera_truth(scene, scene.cameras[0])
    x = truth.surface_point_mm[..., 0]
    inner = np.abs(x) < 0.8 * r
    assert inner.sum() > 100 and (truth.vein_id[inner] == 1).all()
    np.testing.assert_allclose(truth.vein_depth_mm[inner], d - np.sqrt(r**2 - x[inner] ** 2), atol=1e-3)


def test_planar_patch_edge_bounds_the_roi():
    h, half = 100.0, 5.0
    scene = planar_scene([camera(width=81, f=400.0, height_mm=h)], depth_mm=2.0, radius_mm=0.5,
                         size_mm=(2 * half, 200.0))
    cam = scene.cameras[0]
    truth = camera_truth(scene, cam)
    edge_px = cam.fx * half / h
    du = np.abs(columns(cam))
    certain = np.abs(du - edge_px) > 1.0
    np.testing.assert_array_equal(truth.roi[:, certain], np.broadcast_to(du < edge_px, truth.roi.shape)[:, certain])
    assert np.isnan(truth.surface_depth_mm[~truth.roi]).all() and not truth.vein_id[~truth.roi].any()


def test_forearm_normals_are_radial_and_the_roi_ends_where_rays_graze():
    big_r, h = 40.0, 150.0
    scene = forearm_scene([camera(width=121, height=21, f=300.0, height_mm=h)], radius_mm=big_r)
    cam = scene.cameras[0]
    truth = camera_truth(scene, cam)
    edge_px = cam.fx * math.tan(math.asin(big_r / (h + big_r)))
    du = np.abs(columns(cam))
    certain = np.abs(du - edge_px) > 1.0
    np.testing.assert_array_equal(truth.roi[:, certain], np.broadcast_to(du < edge_px, truth.roi.shape)[:, certain])
    p, n = truth.surface_point_mm[truth.roi], truth.surface_normal[truth.roi]
    radial = p - np.stack([np.zeros(len(p)), p[:, 1], np.full(len(p), -big_r)], axis=1)
    np.testing.assert_allclose(np.linalg.norm(radial, axis=1), big_r, rtol=1e-12)
    np.testing.assert_allclose(n, radial / big_r, atol=1e-12)
    # camera-frame z: the camera looks straight down, so z_cam = h − z_world
    np.testing.assert_allclose(truth.surface_depth_mm[truth.roi], h - p[:, 2], atol=1e-9)
    vein = truth.vein_id == 1
    assert vein.any() and np.abs(truth.surface_point_mm[vein][:, 0]).max() < 1.0
    np.testing.assert_allclose(truth.vein_centre_depth_mm[vein], 3.0, atol=1e-9)


def test_control_points_project_back_to_their_pixels_through_the_distortion():
    # oblique poses: R is not symmetric, so a transposed rotation anywhere would show
    tof = camera("tof", width=176, height=144, f=262.92, kind="tof", sensor="sr4000", position_mm=[30.0, -10.0, 400.0],
                 look_at_mm=[0.0, 5.0, 0.0], **SR4000_DISTORTION)
    swir = camera("swir", width=160, height=128, f=600.0, position_mm=[-40.0, -20.0, 300.0],
                  look_at_mm=[0.0, 10.0, 0.0])
    scene = planar_scene([swir, tof], size_mm=(60.0, 60.0))
    truths = {c.name: camera_truth(scene, c) for c in scene.all_cameras()}
    points = control_points(scene, truths, n=10, seed=7)
    assert points.reference_camera == "tof" and len(points.world_mm) == 10
    assert len(np.unique(points.world_mm, axis=0)) == 10
    np.testing.assert_allclose(scene.geometry().depth_below_surface(points.world_mm), 0.0, atol=1e-9)
    for cam in scene.all_cameras():
        calib = calibration(cam)
        np.testing.assert_allclose(points.camera_mm[cam.name], points.world_mm @ calib["R"].T + calib["t"], atol=1e-9)
        np.testing.assert_allclose(project_points(points.world_mm, calib), points.pixels[cam.name], atol=1e-6)
        uv = points.pixels[cam.name]
        assert ((uv >= -0.5) & (uv <= [cam.width_px - 0.5, cam.height_px - 0.5])).all()
    np.testing.assert_array_equal(points.pixels["tof"], np.rint(points.pixels["tof"]))  # reference pixel centres
    # the SWIR ray through the SWIR pixel of each point meets the skin at that same point
    swir_cam = scene.cameras[0]
    calib = calibration(swir_cam)
    norm = cv2.undistortPoints(points.pixels["swir"].reshape(-1, 1, 2), calib["K"], calib["dist"]).reshape(-1, 2)
    rays = np.c_[norm, np.ones(len(norm))]
    rays = (rays / np.linalg.norm(rays, axis=1, keepdims=True)) @ calib["R"]
    t, hit, _ = skin_hit(scene.geometry(), np.asarray(swir_cam.position_mm), rays)
    assert hit.all()
    np.testing.assert_allclose(np.asarray(swir_cam.position_mm) + t[:, None] * rays, points.world_mm, atol=1e-6)
    again = control_points(scene, truths, n=10, seed=7)
    other = control_points(scene, truths, n=10, seed=8)
    np.testing.assert_array_equal(again.world_mm, points.world_mm)
    assert not np.array_equal(other.world_mm, points.world_mm)


def test_control_points_refuse_more_than_the_cameras_share():
    scene = planar_scene([camera(width=5, height=4, f=50.0)], size_mm=(200.0, 200.0))
    truths = {"cam": camera_truth(scene, scene.cameras[0])}
    with pytest.raises(ValueError, match=r"n_control_points: .*\[0, 20\]"):
        control_points(scene, truths, n=21, seed=0)


def test_centrelines_and_calibration_follow_the_scene():
    scene = planar_scene([camera(width=41, height=33, f=500.0, height_mm=100.0, x_mm=2.0, **SR4000_DISTORTION)])
    cam = scene.cameras[0]
    lines = centrelines(scene)
    np.testing.assert_allclose(lines["v"], [[0.0, -90.0, -2.5], [0.0, 90.0, -2.5]])
    calib = calibration(cam)
    np.testing.assert_allclose(calib["world_to_camera"] @ np.r_[cam.position_mm, 1.0], [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(calib["R"] @ calib["R"].T, np.eye(3), atol=1e-12)
    assert calib["dist"].tolist() == [-0.8259, 0.6561, 2.70e-6, -3.26e-5, 0.0]
    # the centreline mask is the distorted projection: every pixel it marks lies within 1 px of it
    truth = camera_truth(scene, cam)
    rows, cols = np.nonzero(truth.centreline_masks["v"])
    y = np.linspace(-90, 90, 200001)
    curve = project_points(np.c_[np.zeros_like(y), y, np.full_like(y, -2.5)], calib)
    inside = (curve[:, 0] > -1) & (curve[:, 0] < cam.width_px) & (curve[:, 1] > -1) & (curve[:, 1] < cam.height_px)
    curve = curve[inside]
    gap = np.min(np.hypot(cols[:, None] - curve[None, :, 0], rows[:, None] - curve[None, :, 1]), axis=1)
    assert len(rows) >= cam.height_px and gap.max() < 1.0

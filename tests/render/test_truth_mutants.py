"""Ground-truth details checked against curves computed here (issue 16).

The centreline mask is the image of the 3-D centreline through the distorted lens: it is compared
with a dense sampling of the curve projected by OpenCV's model (cv2.projectPoints of 200 001 points
along the vein), which is the definition, not the code's own piecewise drawing.
"""
import numpy as np

import scenes
from render.truth import calibration, centreline_mask, field_radius, project_points

SR4000_DISTORTION = {"k1": -0.8259, "k2": 0.6561, "p1": 2.70e-6, "p2": -3.26e-5}


def oblique_scene():
    camera = {"name": "cam", "kind": "swir", "width_px": 64, "height_px": 48, "fx": 60.0, "fy": 60.0,
              "cx": 31.5, "cy": 23.5, "sensor": "goldeye_p032", "exposure_s": 0.0033,
              "position_mm": [40.0, -30.0, 60.0], "look_at_mm": [0.0, 0.0, 0.0], **SR4000_DISTORTION}
    return scenes.Scene.from_data({
        "name": "truth", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [200.0, 200.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0},
        "veins": [{"name": "v", "points": [[-30.0, -80.0, 3.0], [10.0, 0.0, 3.5], [0.0, 80.0, 3.0]],
                   "radius_mm": 0.5}],
        "cameras": [camera],
    })


def assert_mask_follows_the_curve(mask, points_mm, cam):
    """Every marked pixel lies within 0.75 px of the dense projection of the polyline, and every
    pixel whose centre the curve passes within 0.2 px of is marked."""
    calib = calibration(cam)
    s = np.linspace(0, 1, 100_001)[:, None]
    dense = np.concatenate([a + s * (b - a) for a, b in zip(points_mm[:-1], points_mm[1:])])
    cam_pts = dense @ calib["R"].T + calib["t"]
    r = np.hypot(cam_pts[:, 0], cam_pts[:, 1]) / cam_pts[:, 2]
    dense = dense[(cam_pts[:, 2] > 0) & (r <= field_radius(cam))]
    curve = project_points(dense, calib)
    curve = curve[(curve[:, 0] > -1) & (curve[:, 0] < 64) & (curve[:, 1] > -1) & (curve[:, 1] < 48)]
    assert len(curve) > 1000
    rows, cols = np.nonzero(mask)
    gap = np.min(np.hypot(cols[:, None] - curve[None, ::10, 0], rows[:, None] - curve[None, ::10, 1]), axis=1)
    assert gap.max() < 0.75
    near = np.rint(curve).astype(int)
    close = np.hypot(*(curve - near).T) < 0.2
    inside = (near[:, 0] >= 0) & (near[:, 0] < 64) & (near[:, 1] >= 0) & (near[:, 1] < 48)
    hit = near[close & inside]
    assert len(hit) > 100 and mask[hit[:, 1], hit[:, 0]].all()


def test_the_centreline_mask_follows_the_distorted_curve_everywhere_in_view():
    """Every marked pixel lies within 0.75 px of the curve, and every pixel whose centre the curve
    passes within 0.2 px of is marked (test_truth.py checks only the first, within 1 px): guards the
    splitting into pieces, the field test and the fixed-point drawing against dropping or moving
    parts of a strongly distorted, oblique centreline."""
    scene = oblique_scene()
    cam = scene.cameras[0]
    vein = scene.geometry().veins[0]
    assert_mask_follows_the_curve(centreline_mask(vein.points_mm, cam), vein.points_mm, cam)


def test_the_centreline_mask_follows_the_curve_with_the_world_origin_behind_the_camera():
    """The same camera and vein moved 5 m along the view direction (the world origin now lies behind
    the camera, so the extrinsic translation's z is negative) still draw the dense projection of
    the curve: guards the piece lengths' camera-frame depth `polyline @ R.T + t` in
    `centreline_mask` against `- t` (a depth 10 m too large: one straight chord per segment)."""
    scene = oblique_scene()
    cam = scene.cameras[0]
    pos = np.asarray(cam.position_mm)
    shift = 5000.0 * -pos / np.linalg.norm(pos)  # the camera looks at the origin from `pos`
    moved = type(cam).model_validate({**cam.model_dump(), "position_mm": list(pos + shift),
                                      "look_at_mm": list(shift)})
    assert calibration(moved)["t"][2] < 0
    points = scene.geometry().veins[0].points_mm + shift
    assert_mask_follows_the_curve(centreline_mask(points, moved), points, moved)


def test_every_control_point_lies_inside_every_cameras_image():
    """Draw all the common skin points (n = all the cameras share): each projects inside
    [−0.5, W − 0.5] × [−0.5, H − 0.5] of every camera, the edges of its outer pixels (guards the
    visibility test's bounds, which 10 random points rarely probe)."""
    import re

    import pytest

    from render.truth import camera_truth, control_points

    wide = {"name": "tof", "kind": "tof", "width_px": 160, "height_px": 120, "fx": 110.0, "fy": 110.0,
            "cx": 79.5, "cy": 59.5, "sensor": "sr4000", "exposure_s": 0.0033, "position_mm": [5.0, 0.0, 120.0],
            "look_at_mm": [0.0, 0.0, 0.0]}
    narrow = {"name": "swir", "kind": "swir", "width_px": 40, "height_px": 30, "fx": 60.0, "fy": 60.0, "cx": 19.5,
              "cy": 14.5, "sensor": "goldeye_p032", "exposure_s": 0.0033, "position_mm": [-10.0, 5.0, 110.0],
              "look_at_mm": [2.0, 1.0, 0.0]}
    scene = scenes.Scene.from_data({
        "name": "pts", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [300.0, 300.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0}, "cameras": [narrow, wide]})
    truths = {c.name: camera_truth(scene, c) for c in scene.all_cameras()}
    with pytest.raises(ValueError) as err:
        control_points(scene, truths, n=10**6)
    available = int(re.search(r"must be in \[0, (\d+)\]", str(err.value)).group(1))
    assert available > 1000  # tof pixels 1.1 mm apart on the skin, SWIR pixels 1.8 mm
    points = control_points(scene, truths, n=available, seed=1)
    for cam in scene.all_cameras():
        uv = points.pixels[cam.name]
        assert ((uv >= -0.5) & (uv <= [cam.width_px - 0.5, cam.height_px - 0.5])).all()
    # the SWIR image is what limits the common set: points reach within a pixel of its right edge
    assert points.pixels["swir"][:, 0].max() > 40 - 1.5


def grazing_camera(**extra):
    """A camera 50 mm above the skin looking at a point 300 mm away: its upper rows see the sky."""
    return {"name": "cam", "kind": "swir", "width_px": 40, "height_px": 40, "fx": 30.0, "fy": 30.0, "cx": 19.5,
            "cy": 19.5, "sensor": "goldeye_p032", "exposure_s": 0.0033, "position_mm": [0.0, -300.0, 50.0],
            "look_at_mm": [0.0, 0.0, 0.0], **extra}


def test_rays_that_point_away_from_the_skin_never_see_it():
    """Rows above the horizon (ray elevation ≥ 0, from the camera's own tilt) are not skin, although
    the plane extended backwards would meet them behind the camera; every skin pixel is in front."""
    from render.truth import camera_truth, world_rays

    scene = scenes.Scene.from_data({
        "name": "horizon", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [1000.0, 1000.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0}, "cameras": [grazing_camera()]})
    cam = scene.cameras[0]
    truth = camera_truth(scene, cam)
    _, dirs = world_rays(cam)
    upward = dirs[..., 2] >= 0
    assert upward.sum() > 100 and (~upward).sum() > 100
    assert not truth.roi[upward].any()
    assert truth.roi[dirs[..., 2] < -0.1].all()  # rays this steep meet the 1 m patch within 500 mm
    assert (truth.surface_depth_mm[truth.roi] > 0).all()


def test_the_patch_length_bounds_the_roi_along_the_limb():
    """A patch 10 mm long in y seen from 100 mm straight above: rows |v − cy| < fy·5/100 are skin."""
    from render.truth import camera_truth

    cam = {**grazing_camera(), "width_px": 21, "height_px": 81, "fx": 400.0, "fy": 400.0, "cx": 10.0, "cy": 40.0,
           "position_mm": [0.0, 0.0, 100.0], "look_at_mm": [0.0, 0.0, 0.0]}
    scene = scenes.Scene.from_data({
        "name": "strip", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [200.0, 10.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0}, "cameras": [cam]})
    truth = camera_truth(scene, scene.cameras[0])
    dv = np.abs(np.arange(81) - 40.0)
    edge = 400.0 * 5.0 / 100.0
    certain = np.abs(dv - edge) > 1.0
    expected = np.broadcast_to((dv < edge)[:, None], truth.roi.shape)
    np.testing.assert_array_equal(truth.roi[certain], expected[certain])


def test_no_points_project_to_no_pixels():
    """An empty point set gives an empty (0, 2) pixel array."""
    scene = oblique_scene()
    assert project_points(np.zeros((0, 3)), calibration(scene.cameras[0])).shape == (0, 2)


def _segment_distance(q, a, b):
    ab = b - a
    s = np.clip(((q - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(q - (a + s[..., None] * ab), axis=-1)


def test_a_thin_limb_is_seen_exactly_up_to_its_silhouette():
    """A 6 mm radius limb seen from 30 mm above its top at 4000 px focal length: each pixel is skin
    exactly when its ray passes the axis closer than R (from the test's own distance), including
    rays that graze it within 0.1 mm, whose chord is under 1 mm (guards the discriminant's sign
    test against a threshold in mm²)."""
    from render.truth import camera_truth, world_rays

    radius, height = 6.0, 30.0
    cam = {**grazing_camera(), "width_px": 201, "height_px": 3, "fx": 4000.0, "fy": 4000.0, "cx": 100.0, "cy": 1.0,
           "position_mm": [5.8, 0.0, height], "look_at_mm": [5.8, 0.0, 0.0]}
    scene = scenes.Scene.from_data({
        "name": "thin", "site": {"kind": "forearm", "region": "forearm_anterior", "radius_mm": radius,
                                 "length_mm": 100.0},
        "demographics": {"fitzpatrick": 3, "bmi": 18.5}, "cameras": [cam]})
    camera = scene.cameras[0]
    truth = camera_truth(scene, camera)
    origin, dirs = world_rays(camera)
    axis = np.array([0.0, 0.0, -radius])
    # distance from the axis (along y) of each ray's line, in the x–z plane
    d2 = dirs[..., [0, 2]] / np.linalg.norm(dirs[..., [0, 2]], axis=-1, keepdims=True)
    w = (origin - axis)[[0, 2]]
    gap = np.abs(w[0] * d2[..., 1] - w[1] * d2[..., 0])
    certain = np.abs(gap - radius) > 1e-4
    grazing = certain & (radius - gap > 1e-4) & (radius - gap < 1 / (2 * radius))
    assert grazing.sum() >= 3
    np.testing.assert_array_equal(truth.roi[certain], (gap < radius)[certain])


def test_rays_through_the_rounded_end_of_a_thin_vein_see_the_vein():
    """A vein ending under the camera: pixels whose ray passes within r of the centreline segment,
    including those that meet only the hemispherical end cap, are that vein (a brute-force march of
    each ray below the skin); guards the end spheres for tubes thinner than 1 mm."""
    from render.truth import camera_truth, world_rays

    cam = {**grazing_camera(), "width_px": 41, "height_px": 41, "fx": 2000.0, "fy": 2000.0, "cx": 20.0, "cy": 20.0,
           "position_mm": [0.0, 10.0, 100.0], "look_at_mm": [0.0, 10.0, 0.0]}
    end = np.array([0.0, 10.0, -3.0])
    scene = scenes.Scene.from_data({
        "name": "cap", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [100.0, 100.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0},
        "veins": [{"name": "v", "points": [[0.0, -40.0, 3.0], [0.0, 10.0, 3.0]], "radius_mm": 0.5}],
        "cameras": [cam]})
    camera = scene.cameras[0]
    truth = camera_truth(scene, camera)
    origin, dirs = world_rays(camera)
    start = np.array([0.0, -40.0, -3.0])
    s = np.linspace(0, 8.0, 8001)  # 1 µm steps below the skin point
    skin = truth.surface_point_mm
    best = np.full(skin.shape[:2], np.inf)
    for k in range(0, len(s), 500):
        q = skin[..., None, :] + s[None, None, k:k + 500, None] * dirs[..., None, :]
        best = np.minimum(best, _segment_distance(q, start, end).min(axis=-1))
    certain = np.abs(best - 0.5) > 2e-3
    cap = certain & (best < 0.5) & (skin[..., 1] > 10.0 + 0.05)
    assert cap.sum() >= 20  # pixels that see only the end cap
    np.testing.assert_array_equal((truth.vein_id == 1)[certain], (best < 0.5)[certain])


def test_the_pixel_holding_a_vein_end_is_on_its_centreline_mask():
    """The mask runs to the end point: for the end at ten sub-pixel positions, the pixel that contains
    its projection is marked (guards the last piece of each segment)."""
    for k in range(10):
        offset = 0.0037 * k  # mm: the end moves by ~0.07 px per step on the image
        cam = {**grazing_camera(), "width_px": 41, "height_px": 41, "fx": 2000.0, "fy": 2000.0, "cx": 20.0,
               "cy": 20.0, "position_mm": [0.0, 10.0 + offset, 100.0], "look_at_mm": [0.0, 10.0 + offset, 0.0]}
        scene = scenes.Scene.from_data({
            "name": "end", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [100.0, 100.0]},
            "demographics": {"fitzpatrick": 3, "bmi": 30.0},
            "veins": [{"name": "v", "points": [[0.0, -40.0, 3.0], [0.0, 10.0, 3.0]], "radius_mm": 0.5}],
            "cameras": [cam]})
        camera = scene.cameras[0]
        vein = scene.geometry().veins[0]
        mask = centreline_mask(vein.points_mm, camera)
        u, v = np.rint(project_points(vein.points_mm[-1:], calibration(camera))[0]).astype(int)
        assert mask[v, u], k


def test_the_centre_depth_of_a_sloping_vein_is_that_of_the_nearest_centreline_point():
    """A vein sinking from 2.2 to 3.4 mm: each vein pixel's centre depth is the depth of the
    centreline point nearest its entry point (computed here), not a fixed end of the segment."""
    from render.truth import camera_truth, world_rays

    cam = {**grazing_camera(), "width_px": 21, "height_px": 61, "fx": 300.0, "fy": 300.0, "cx": 10.0, "cy": 30.0,
           "position_mm": [0.0, 0.0, 100.0], "look_at_mm": [0.0, 0.0, 0.0]}
    a, b = np.array([0.0, -30.0, -2.2]), np.array([0.0, 30.0, -3.4])
    scene = scenes.Scene.from_data({
        "name": "slope", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [100.0, 100.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0},
        "veins": [{"name": "v", "points": [[0.0, -30.0, 2.2], [0.0, 30.0, 3.4]], "radius_mm": 0.5}],
        "cameras": [cam]})
    camera = scene.cameras[0]
    truth = camera_truth(scene, camera)
    _, dirs = world_rays(camera)
    vein = truth.vein_id == 1
    assert vein.sum() > 50
    entry = truth.surface_point_mm[vein] + truth.vein_depth_mm[vein][:, None] * dirs[vein]
    ab = b - a
    s = np.clip(((entry - a) @ ab) / (ab @ ab), 0, 1)
    expected = -(a + s[:, None] * ab)[:, 2]
    np.testing.assert_allclose(truth.vein_centre_depth_mm[vein], expected, atol=1e-9)
    assert np.ptp(expected) > 0.3


def test_a_vein_outside_the_field_of_a_folding_lens_draws_nothing():
    """k1 = −0.07 at 20 px focal length: r ↦ r(1 − 0.07 r²) folds back beyond r = 2.18 and returns
    to the image centre near r = 3.8, while the field (the corner pixel) ends at r ≈ 1.9. A vein at
    x = 330 mm seen from 100 mm (r ≥ 3.2 everywhere on it) is outside the field: no pixel may be
    marked, although its folded projection lands inside the image (guards the field radius test)."""
    cam = {**grazing_camera(), "width_px": 40, "height_px": 40, "fx": 20.0, "fy": 20.0, "cx": 19.5, "cy": 19.5,
           "position_mm": [0.0, 0.0, 100.0], "look_at_mm": [0.0, 0.0, 0.0], "k1": -0.07}
    scene = scenes.Scene.from_data({
        "name": "fold", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [1000.0, 1000.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 30.0},
        "veins": [{"name": "v", "points": [[330.0, -200.0, 3.0], [330.0, 200.0, 3.0]], "radius_mm": 0.5}],
        "cameras": [cam]})
    camera = scene.cameras[0]
    assert field_radius(camera) < 2.0 < 330.0 / 103.0
    vein = scene.geometry().veins[0]
    folded = project_points(vein.points_mm[:1] * [1, 0, 1], calibration(camera))[0]
    assert 0 <= folded[0] < 40  # the polynomial brings the far point back into the image
    assert not centreline_mask(vein.points_mm, camera).any()

"""The needle as the mock cameras draw it (exact ray casting) and as the procedure measures it."""
import cv2
import numpy as np
import pytest

from device.mock.needle import array_lights, composite_needle
from device.mock.scene_state import roi_camera
from device.needle_vision import measure_needle
from device.robot import NeedleKinematics, insertion_direction


@pytest.fixture(scope="module")
def setup(config):
    scene = config.load_scene()
    camera = roi_camera(scene.all_cameras()[0], config.stereo.roi_px)
    geometry = scene.geometry()
    vein = geometry.veins[0]
    i = int(np.argmin(abs(vein.points_mm[:, 1] - 12.0)))
    kin = NeedleKinematics(config.robot)
    joints = kin.solve(vein.points_mm[i], insertion_direction(vein.points_mm[i + 1] - vein.points_mm[i], 30.0))
    return scene, camera, geometry, kin, joints


def _project(camera, points):
    rot, trans = camera.extrinsics()
    uv, _ = cv2.projectPoints(np.asarray(points, float), cv2.Rodrigues(rot)[0], trans, camera.intrinsic_matrix(),
                              camera.distortion_coefficients())
    return uv.reshape(-1, 2)


def test_needle_above_the_skin_is_dark_under_crossed_polarisers_and_hidden_inside(config, setup):
    scene, camera, geometry, kin, joints = setup
    lights = array_lights(scene)
    background = np.full((camera.height_px, camera.width_px), 1.3)
    above = kin.pose({**joints, "insertion": joints["insertion"] - 12.0})  # tip 12 mm short of the vein axis
    image = composite_needle(background, geometry, lights, camera, above.hub_mm, above.tip_mm, 0.82, 0.08)
    hub_px, tip_px = _project(camera, [above.hub_mm, above.tip_mm])
    mid = np.round((hub_px + tip_px) / 2).astype(int)
    # diffuse steel (albedo 0.08) through two polarisers, (T1+T2)/2 each: far darker than the skin
    assert image[mid[1], mid[0]] < 0.3 * 1.3
    inserted = kin.pose(joints)  # tip on the vein axis, ~3.5 mm under the skin
    image = composite_needle(background, geometry, lights, camera, inserted.hub_mm, inserted.tip_mm, 0.82, 0.08)
    tip_px = _project(camera, [inserted.tip_mm])[0].round().astype(int)
    assert image[tip_px[1], tip_px[0]] == pytest.approx(1.3)  # the inserted tip is behind the skin


def test_measured_needle_ends_match_the_projected_capsule_ends(config, setup):
    scene, camera, geometry, kin, joints = setup
    lights = array_lights(scene)
    pose = kin.pose({**joints, "insertion": joints["insertion"] - 12.0})
    image = composite_needle(np.full((camera.height_px, camera.width_px), 1.3), geometry, lights, camera,
                             pose.hub_mm, pose.tip_mm, 0.82, 0.08) / 1.3 * 0.6
    noisy = image + 0.01 * np.random.default_rng(3).standard_normal(image.shape)  # ~1 % sensor noise
    radius = 0.41
    cap_hub, cap_tip = _project(camera, [pose.hub_mm - radius * pose.direction, pose.tip_mm + radius * pose.direction])
    hub_px, tip_px = _project(camera, [pose.hub_mm, pose.tip_mm])
    seen = measure_needle(noisy.astype(np.float32), hub_px + [1.0, -0.7], tip_px + [0.8, 0.9])  # a rough prediction
    # ends at the half-contrast crossing of the rounded ends: within 0.3 px (0.11 mm) of the capsule ends
    assert np.linalg.norm(seen.hub_px - cap_hub) < 0.3
    assert np.linalg.norm(seen.front_px - cap_tip) < 0.3
    truth = (tip_px - hub_px) / np.linalg.norm(tip_px - hub_px)
    assert np.degrees(np.arccos(seen.direction @ truth)) < 0.5


def test_no_needle_gives_no_measurement(setup):
    _, camera, _, _, _ = setup
    flat = np.full((camera.height_px, camera.width_px), 0.6, np.float32)
    flat += 0.01 * np.random.default_rng(1).standard_normal(flat.shape).astype(np.float32)
    assert measure_needle(flat, np.array([90.0, 130.0]), np.array([90.0, 70.0])) is None

"""Issue #5's done-when on the renderer's own frames: stereo reconstruction of a rendered forearm.

Scene: `chen2013-forearm-acf` (Chen et al. 2013 rig: Firefly MV pair, 70 mm baseline, axes toed in
by 16° and crossing on the skin 249 mm below, crossed polarisers, 12 LED arrays), rendered by
`render.image.CameraRenderer` in one band (940 nm, the LED's monochromatic limit) with the
similarity relation at 16 spp. Each camera reads out a 480×48 window of its full-resolution sensor
(`render.camera_views.cropped_camera`: f = 666.7 px kept), placed f·tan(8°) = 93.7 px off centre,
away from the other camera, so that both rectified views share one canvas. The skin carries a
printed ink speckle (`site.texture`: OD 0.5, half the skin inked, 0.6 mm correlation length, spots
~3 px across). Frames go through the pair's EMVA sensor model (`render.capture.camera_sensor`:
shot and read noise, PRNU/DSNU, 10-bit ADC) and are cut to 8 bits.

Reconstruction: `detectors.geometry` rectification (alpha 0 zooms to f_rect = 710 px), SGBM 7×7 over
disparities 168–215 px, `points_from_disparity`. One pixel of disparity is Z²/(f_rect·B) =
249²/(710·70) = 1.25 mm of depth on top of the arm, so the 0.5 mm criterion asks for ~0.4 px.
Measured over four ink/render seeds: 91–95 % of the arm's pixels get a disparity, median |error|
0.24–0.30 mm (~0.2 px), median signed error 0.00–0.05 mm, 90th percentile ~1 mm (the limb's flanks);
a 2 % baseline error gives 5.1 mm. Rendering a pair takes 6–15 s on the shared 2-core machine.

Without texture (same rig and seeds, no ink) SGBM matches only 34–41 % of the arm's pixels and the
median error is 8.5–9.5 mm: crossed-polarised NIR skin shows only the veins and the limb edge, and
the two views' independent Monte Carlo noise is matched instead of the skin.

Truth: `render.truth.camera_truth(...).surface_depth_mm` is the OpenCV z (not the distance along the
ray) of the skin point seen through each left pixel centre; the same remap tables that rectify the
image carry it into the rectified left view, where the reconstructed point lies on the same ray.
"""
import math

import numpy as np
import pytest

from detectors.geometry import CameraCalibration, StereoRig, disparity_px, points_from_disparity, rectify, sgbm_matcher
from render.camera_views import cropped_camera
from render.capture import camera_sensor, scene_led_spectrum
from render.image import CameraRenderer
from render.truth import calibration, camera_truth
from scenes import load_scene
from scenes.texture import InkTexture, surface_uv_mm

WIDTH_PX, HEIGHT_PX = 480, 48
BAND_NM = 940.0
SPP = 16
INK = {"kind": "ink", "optical_density": 0.5, "coverage": 0.5, "feature_mm": 0.6, "seed": 7}
MIN_DISPARITY, NUM_DISPARITIES, BLOCK = 168, 48, 7
RENDER_SEEDS = (11, 12)
NOISE_SEED = 0


def _arm_radius_mm() -> float:
    """Radius of the chen2013 forearm's skin cylinder (mm), for its surface coordinates."""
    return float(load_scene("chen2013-forearm-acf").geometry().surface.radius_mm)


def _windows(scene):
    """The left and right cameras' sensor windows sharing one rectified canvas."""
    pair = scene.stereo_pairs[0]
    shift = pair.camera.fx * math.tan(math.radians(pair.convergence_deg / 2))
    windows = []
    for camera, sign in zip(pair.cameras(), (1, -1)):
        cx = (WIDTH_PX - 1) / 2 + sign * shift
        windows.append(cropped_camera(camera, round(camera.cx - cx), round(camera.cy - (HEIGHT_PX - 1) / 2),
                                      WIDTH_PX, HEIGHT_PX))
    return windows


def _frames(scene, cameras):
    """8-bit frames of both cameras: render, EMVA exposure at each camera's exposure time, 10 → 8 bits;
    and the left camera's radiance (W m⁻² sr⁻¹)."""
    rng = np.random.default_rng(NOISE_SEED)
    frames, radiances = [], []
    for camera, seed in zip(cameras, RENDER_SEEDS):
        radiance = CameraRenderer(scene, camera).render_band(BAND_NM, spp=SPP, seed=seed).radiance
        sensor = camera_sensor(scene, camera)
        frame = sensor.expose(radiance[None], [BAND_NM], scene_led_spectrum(scene), camera.exposure_s,
                              sensor.emva.gain_min, rng)
        frames.append((frame.dn >> (sensor.emva.bit_depth - 8)).clip(0, 255).astype(np.uint8))
        radiances.append(radiance)
    return frames, radiances[0]


def _rig(cameras, baseline_scale=1.0):
    """The stereo rig from the scene cameras' calibration (X_right = R X_left + T)."""
    left, right = (calibration(c) for c in cameras)
    rotation = right["R"] @ left["R"].T
    translation = right["t"] - rotation @ left["t"]
    return StereoRig(*(CameraCalibration(c["K"], c["dist"], (c["width"], c["height"])) for c in (left, right)),
                     rotation, baseline_scale * translation)


def _depth_errors_mm(frames, cameras, truth_depth_mm, baseline_scale=1.0):
    """(reconstructed z − true z) over the arm pixels of the rectified left view that got a disparity,
    and the number of arm pixels SGBM could match (its left margin excluded)."""
    rectification = rectify(_rig(cameras, baseline_scale))
    left, right = rectification.rectify_left(frames[0]), rectification.rectify_right(frames[1])
    matcher = sgbm_matcher(num_disparities=NUM_DISPARITIES, min_disparity=MIN_DISPARITY, block_size=BLOCK)
    points = points_from_disparity(disparity_px(left, right, matcher), rectification)
    truth = rectification.rectify_left(truth_depth_mm.astype(np.float32))
    arm = np.isfinite(truth) & (truth > 0)
    arm[:, :MIN_DISPARITY + NUM_DISPARITIES] = False
    matched = arm & np.isfinite(points[..., 2])
    return points[..., 2][matched] - truth[matched], int(arm.sum())


@pytest.fixture(scope="module")
def rig_views():
    plain = load_scene("chen2013-forearm-acf").with_overrides(
        {"render.bands_nm": [BAND_NM], "render.similarity": True})
    inked = plain.with_overrides({"site.texture": [INK]})
    cameras = _windows(plain)
    truth = camera_truth(plain, cameras[0])
    (inked_frames, inked_radiance), (plain_frames, plain_radiance) = _frames(inked, cameras), _frames(plain, cameras)
    return cameras, truth.surface_depth_mm, inked_frames, plain_frames, truth, inked_radiance, plain_radiance


def test_windows_keep_the_focal_length_and_see_the_arm_top_within_the_disparity_range(rig_views):
    """The top of the arm (world origin) lands in both rectified views, MIN_DISPARITY + ~32 px apart."""
    cameras = rig_views[0]
    rectification = rectify(_rig(cameras))
    assert all(c.fx == pytest.approx(666.667) for c in cameras)
    assert rectification.p1[0, 0] == pytest.approx(710, rel=0.01)  # alpha 0 crops the keystoned corners
    columns = []
    for camera, r, p in ((cameras[0], rectification.r1, rectification.p1), (cameras[1], rectification.r2,
                                                                              rectification.p2)):
        calib = calibration(camera)
        ray = r @ calib["t"]  # the origin in the rectified camera frame
        columns.append(p[0, 0] * ray[0] / ray[2] + p[0, 2])
    assert all(0 <= c < WIDTH_PX for c in columns)
    assert MIN_DISPARITY < columns[0] - columns[1] < MIN_DISPARITY + NUM_DISPARITIES


def test_sgbm_reconstructs_the_rendered_inked_forearm_within_half_a_millimetre(rig_views):
    cameras, depth, inked = rig_views[:3]
    errors, arm = _depth_errors_mm(inked, cameras, depth)
    assert errors.size > 0.8 * arm  # measured 91 %
    assert np.median(np.abs(errors)) < 0.5  # done-when criterion; measured 0.24 mm
    assert abs(np.median(errors)) < 0.2  # no systematic depth bias; measured +0.002 mm


def test_a_two_percent_baseline_error_is_detected(rig_views):
    """The check can fail: a baseline mis-calibrated by 2 % scales every depth by 2 % (~5 mm here)."""
    cameras, depth, inked = rig_views[:3]
    errors, _ = _depth_errors_mm(inked, cameras, depth, baseline_scale=1.02)
    assert np.median(np.abs(errors)) > 2.0  # measured 5.1 mm


def test_untextured_skin_gives_sgbm_nothing_to_match(rig_views):
    """The finding that motivates the texture: without ink the same rig fails the criterion, and
    not because the untextured frames are broken. The plain frames show a lit arm (median arm DN
    within 5–95 % of full scale in the left view) whose light the ink dims as subsurface light must:
    a path enters at the pixel's skin point and leaves elsewhere, each through the ink's one-way
    transmittance T (1, or t = 10^−OD on the inked share c of the arm), so the mean inked/plain
    arm radiance lies between E[T]² (entry and exit uncorrelated) and E[T²] (the same point),
    with c measured from the ink field at the arm points the left camera sees (± 3 % for render noise).

    Guards against (issue 16) this test passing on any broken renderer: e.g. the subsurface score
    dropped in `CameraRenderer._pass` (`out["sub"] = totals.top` → `totals.top * 0`), which leaves
    the untextured frames unmatched as well."""
    cameras, depth, _, plain, truth, inked_radiance, plain_radiance = rig_views
    arm = truth.roi
    assert 0.05 * 255 < np.median(plain[0][arm]) < 0.95 * 255, np.median(plain[0][arm])
    u, v = surface_uv_mm("forearm", truth.surface_point_mm[arm], _arm_radius_mm())
    coverage = float(InkTexture(**INK).inked(u, v).mean())
    t = 10 ** -INK["optical_density"]
    mean_t, mean_t2 = 1 - coverage * (1 - t), 1 - coverage * (1 - t * t)
    ratio = inked_radiance[arm].mean() / plain_radiance[arm].mean()
    assert 0.97 * mean_t ** 2 < ratio < 1.03 * mean_t2, (ratio, mean_t ** 2, mean_t2, coverage)
    errors, arm_px = _depth_errors_mm(plain, cameras, depth)
    assert errors.size < 0.6 * arm_px or np.median(np.abs(errors)) > 1.0  # measured 41 %, 9.5 mm

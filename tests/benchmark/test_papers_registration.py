"""Paper 1's TOF->SWIR registration from truth control points recovers the rig's known transform.

For skin in the plane z = 0 seen by two pinhole cameras with image planes parallel to it, at the
same height h and offset by b along x, undistorted pixels map by a similarity with rotation 0,
scale s = f_swir / f_tof and translation (cx_s - s cx_t + f_swir b / h, cy_s - s cy_t)."""
import numpy as np
import pytest

from benchmark.papers.paper1 import Paper1Settings, paper1_scene, register_tof_to_swir, registration_pairs
from render.truth import camera_truth


@pytest.fixture(scope="module")
def hand():
    scene = paper1_scene("fernandez2017-hand-dorsum", Paper1Settings())
    swir, tof = (next(c for c in scene.cameras if c.kind == k) for k in ("swir", "tof"))
    return scene, swir, tof, {c.name: camera_truth(scene, c) for c in (swir, tof)}


def _expected(swir, tof):
    height = swir.position_mm[2]
    baseline = tof.position_mm[0] - swir.position_mm[0]
    scale = swir.fx / tof.fx
    return scale, np.array([swir.cx - scale * tof.cx + swir.fx * baseline / height, swir.cy - scale * tof.cy])


def test_registration_recovers_the_rig_transform(hand):
    scene, swir, tof, truths = hand
    assert swir.position_mm[2] == tof.position_mm[2] and swir.look_at_mm[2] == tof.look_at_mm[2] == 0.0
    scale, translation = _expected(swir, tof)
    exact = registration_pairs([scene], [truths], 40, picking_sigma_px=0.0, seed=1)
    fit = register_tof_to_swir(exact.tof_px, exact.swir_px, threshold_px=0.5, seed=2).transform
    assert fit.scale == pytest.approx(scale, rel=1e-6)
    assert abs(fit.rotation_rad) < 1e-6
    np.testing.assert_allclose(fit.translation_px, translation, atol=1e-3)
    # with a 0.5 px hand-picking error in both images (~2 SWIR px once the TOF's is scaled by 3.8) and
    # the default threshold, nearly every pair is an inlier and the hand maps within a SWIR pixel
    settings = Paper1Settings()
    noisy = registration_pairs([scene], [truths], 100, picking_sigma_px=settings.picking_sigma_px, seed=3)
    result = register_tof_to_swir(noisy.tof_px, noisy.swir_px, threshold_px=settings.ransac_threshold_px, seed=4)
    hand_px = noisy.tof_px[[np.argmin(noisy.tof_px[:, 0]), np.argmax(noisy.tof_px[:, 0]),
                            np.argmin(noisy.tof_px[:, 1]), np.argmax(noisy.tof_px[:, 1])]]
    shift = result.transform.apply(hand_px) - (scale * hand_px + translation)
    assert np.max(np.abs(shift)) < 1.0 and result.inlier_count >= 95
    assert noisy.true_tof_mm.shape == (100, 3) and np.all(noisy.scene_index == 0)

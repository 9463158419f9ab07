"""Contrast and SNR estimators against synthetic images with a known answer, and their standard
errors against the spread of seeded noisy replicates."""
import math

import numpy as np
import pytest

from benchmark.studies.contrast import background_mask, electron_snr, masked_mean, temporal_noise_e, vein_contrast
from render.sensors import load_sensor

H, W = 32, 96
RADIUS_PX = 3.0


def _vein_mask():
    cols = np.arange(W) - (W - 1) / 2
    return np.broadcast_to(np.abs(cols) < RADIUS_PX, (H, W)).copy()


def test_background_is_at_least_three_radii_from_the_vein_axis():
    vein = _vein_mask()
    background = background_mask(vein, np.ones((H, W), bool), RADIUS_PX)
    cols = np.abs(np.arange(W) - (W - 1) / 2)
    distance_from_axis = np.broadcast_to(cols, (H, W))[background]
    assert distance_from_axis.min() >= 3 * RADIUS_PX - 0.5  # the mask edge lies within half a pixel of r
    assert not (background & vein).any()
    assert background[:, cols >= 3 * RADIUS_PX + 0.5].all()


def test_contrast_of_a_known_dip_and_its_shading_floor():
    """A vein darker by c on uniform skin: IC = c / (2 - c) exactly. A smooth 2 % shading of the skin
    between vein and background shows up as IC on its own (why a twin render exists)."""
    vein = _vein_mask()
    background = background_mask(vein, np.ones((H, W), bool), RADIUS_PX)
    zero = np.zeros((H, W))
    c = 0.08
    image = np.where(vein, 1 - c, 1.0)
    result = vein_contrast(masked_mean(image, zero, vein), masked_mean(image, zero, background))
    assert result.ic == pytest.approx(c / (2 - c), rel=1e-12) and result.ic_se == 0
    u = np.broadcast_to(np.linspace(-1, 1, W), (H, W))
    shaded = 1.0 + 0.02 * u**2
    floor = vein_contrast(masked_mean(shaded, zero, vein), masked_mean(shaded, zero, background))
    assert 0.002 < floor.ic < 0.01


def test_standard_errors_match_the_spread_of_noisy_replicates():
    """Per-pixel Gaussian noise of known SD: the propagated SEs of Ib and IC match the empirical SD of
    2000 seeded replicates within 6 % (the SD of an SD estimate from 2000 draws is 1.6 %)."""
    vein = _vein_mask()
    truth = np.where(vein, 0.9, 1.0) * (1 + 0.1 * np.broadcast_to(np.linspace(0, 1, H)[:, None], (H, W)))
    sigma = 0.05 * truth
    background = background_mask(vein, np.ones((H, W), bool), RADIUS_PX)
    noisy = truth + sigma * np.random.default_rng(7).standard_normal((2000, H, W))
    ibs = noisy[:, background].mean(axis=1)
    ivs = noisy[:, vein].mean(axis=1)
    ics = np.abs(ivs - ibs) / (ivs + ibs)
    predicted = vein_contrast(masked_mean(truth, sigma, vein), masked_mean(truth, sigma, background))
    assert np.std(ibs, ddof=1) == pytest.approx(predicted.background_se, rel=0.06)
    assert np.std(ivs, ddof=1) == pytest.approx(predicted.vein_se, rel=0.06)
    assert np.std(ics, ddof=1) == pytest.approx(predicted.ic_se, rel=0.06)


def test_no_light_means_no_contrast_and_negative_levels_are_refused():
    assert vein_contrast((0.0, 0.0), (0.0, 0.0)).ic == 0
    with pytest.raises(ValueError, match="must be >= 0"):
        vein_contrast((-1.0, 0.0), (1.0, 0.0))


def test_snr_uses_the_emva_temporal_noise_of_the_background():
    """Hand computation for the Firefly MV: sigma^2 = Ib + dark(T) t + read^2 + (1/12)/K^2."""
    emva = load_sensor("firefly_mv_stereo").left.emva
    t = 0.016
    dark = 25.0 * 2 ** ((35.0 - 25.0) / 6.0) * t  # 25 e-/s at 25 C, doubling every 6 K, at 35 C
    sigma = math.sqrt(9000.0 + dark + 25.0**2 + (1 / 12) / 0.05**2)
    assert temporal_noise_e(9000.0, emva, t, 1.0) == pytest.approx(sigma, rel=1e-12)
    snr = electron_snr(8500.0, 9000.0, emva, t, 1.0)
    assert snr.snr == pytest.approx(500.0 / sigma, rel=1e-12)


def test_a_camera_that_misses_the_vein_is_reported():
    with pytest.raises(ValueError, match="does not see the vein"):
        background_mask(np.zeros((H, W), bool), np.ones((H, W), bool), RADIUS_PX)

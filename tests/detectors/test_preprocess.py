"""Preprocessing steps against MATLAB's documented semantics and exact filters."""
from __future__ import annotations

import cv2
import numpy as np
import pytest
from skimage.filters import threshold_otsu

from detectors import preprocess


def _uniform_levels() -> np.ndarray:
    """Every 8-bit level 0..255 exactly 40 times (a flat histogram)."""
    return (np.repeat(np.arange(256), 40).reshape(64, 160) / 255.0).astype(np.float32)


def test_stretch_limits_follow_matlab_stretchlim():
    # MATLAB: low = first level whose CDF exceeds 1 %, high = first whose CDF reaches 99 %.
    # CDF(k) = (k + 1)/256: low k = 2 (3/256 = 1.17 % > 1 %), high k = 253 (254/256 >= 99 %).
    assert preprocess.stretch_limits(_uniform_levels()) == (2 / 255, 253 / 255)
    assert preprocess.stretch_limits(np.full((32, 32), 0.4, np.float32)) == (0.0, 1.0)  # flat: [0 1]


def test_saturate_percent_saturates_at_least_one_percent_at_each_end():
    out = preprocess.saturate_percent(_uniform_levels())
    assert (out == 0).mean() == pytest.approx(3 / 256)  # levels 0, 1, 2
    assert (out == 1).mean() == pytest.approx(3 / 256)  # levels 253, 254, 255
    inner = (out > 0) & (out < 1)
    np.testing.assert_allclose(out[inner], (_uniform_levels()[inner] - 2 / 255) / (251 / 255), rtol=1e-5)


def test_imadjust_rejects_bad_limits():
    with pytest.raises(ValueError, match=r"low, high: must satisfy 0 <= low < high <= 1, got 0.6, 0.2"):
        preprocess.imadjust(np.zeros((4, 4)), 0.6, 0.2)


@pytest.mark.parametrize("clip", [0.0, 0.01, 0.02])
def test_clahe_clip_limit_has_matlab_adapthisteq_meaning(clip):
    # A frame of three adjacent levels (127, 128, 129 in equal shares). MATLAB's clip in counts per bin
    # is min + round(clip (N - min)), min = ceil(N / 256), N = pixels per tile (64 x 80 for 8 x 8 tiles
    # of 508 x 636); the excess spreads over the 256 bins, so one input level maps to
    # (clip_counts + (N - 3 clip_counts)/256) * 255 / N output levels.
    img = np.full((508, 636), 128 / 255, np.float32)
    img[:, ::3], img[:, 1::3] = 127 / 255, 129 / 255
    n = 64 * 80
    counts = -(-n // 256) + round(clip * (n - -(-n // 256)))
    expected_step = (counts + (n - 3 * counts) / 256) * 255 / n
    levels = np.unique(np.rint(preprocess.clahe(img, clip) * 255))
    assert levels.size == 3
    assert np.diff(levels).mean() == pytest.approx(expected_step, abs=0.6)


@pytest.mark.parametrize("spread", [0.04, 0.1])
def test_otsu_matches_scikit_image_within_one_histogram_bin(spread):
    rng = np.random.default_rng(3)
    values = np.concatenate([rng.normal(0.3, spread, 6000), rng.normal(0.6, spread, 4000)])
    bin_width = (values.max() - values.min()) / 256
    assert preprocess.otsu_threshold(values) == pytest.approx(threshold_otsu(values, nbins=256), abs=bin_width)


@pytest.mark.parametrize("width", [10, 15])
def test_background_dilation_shrinks_the_foreground_by_width_minus_one(width):
    foreground = np.zeros((100, 140), bool)
    foreground[20:80, 30:110] = True  # 60 x 80
    kept = preprocess.erode_by_background(foreground, width)
    rows, cols = np.flatnonzero(kept.any(axis=1)), np.flatnonzero(kept.any(axis=0))
    assert (rows.size, cols.size) == (60 - (width - 1), 80 - (width - 1))
    assert kept.sum() == rows.size * cols.size


def test_otsu_foreground_finds_the_limb(easy_scene):
    fg = preprocess.otsu_foreground(easy_scene.image)
    assert (fg == easy_scene.skin).mean() > 0.99


@pytest.mark.parametrize("sigma", [12.0, 40.0, 100.0])
def test_wide_gaussian_matches_the_exact_blur(easy_scene, sigma):
    img = easy_scene.image.astype(np.float32)
    exact = cv2.GaussianBlur(img, (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
    approx = preprocess.gaussian(img, sigma)
    assert np.abs(approx - exact).max() <= 0.005 * exact.mean()


def test_difference_of_gaussians_removes_smooth_illumination():
    y, x = np.mgrid[0:400, 0:500].astype(np.float32)
    ramp = 0.2 + 0.001 * x + 0.0005 * y  # illumination gradient: linear
    dog = preprocess.difference_of_gaussians(ramp, 1.0, 40.0)
    assert np.abs(dog[160:-160, 160:-160]).max() < 1e-4  # beyond 4 sigma from the borders


def test_local_contrast_normalisation_equalises_strong_and_weak_lines():
    response = np.zeros((200, 200), np.float32)
    response[:, 50] = 1.0  # strong vessel response
    response[:, 150] = 0.2  # weak one, far away
    response = cv2.GaussianBlur(response, (0, 0), 2.0)
    out = preprocess.local_contrast_normalise(response, 16.0)
    assert out[:, 150].max() / out[:, 50].max() == pytest.approx(1.0, abs=0.05)  # was 0.2

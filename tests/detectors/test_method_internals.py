"""Building blocks of the methods against exact references and known geometry."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter
from sklearn.cluster import KMeans

import detectors
from detectors.methods import chen2013, hessian, kmeans, repeated_line_tracking


def _dark_line(shape=(96, 128), row=48.0, sigma=3.0, depth=0.2) -> np.ndarray:
    y = np.arange(shape[0], dtype=float)[:, None]
    return np.broadcast_to(0.5 - depth * np.exp(-((y - row) ** 2) / (2 * sigma**2)), shape).astype(np.float32)


def test_histogram_kmeans_equals_kmeans_of_the_pixels():
    rng = np.random.default_rng(4)
    image = np.clip(np.concatenate([rng.normal(m, 0.05, 3000) for m in (0.2, 0.45, 0.7)]), 0, 1)
    image = (np.rint(image * 255) / 255).reshape(90, 100)  # 8-bit levels
    centroids, _ = kmeans.cluster_levels(np.rint(image * kmeans.LEVELS).astype(np.int64), kmeans.KMeansParams())
    pixelwise = KMeans(n_clusters=3, n_init=5, random_state=0).fit(image.reshape(-1, 1)).cluster_centers_.ravel()
    np.testing.assert_allclose(centroids, np.sort(pixelwise), atol=0.5 / 255)  # same optimum within half a level


def test_kmeans_keeps_exactly_the_darkest_cluster():
    image = np.full((40, 60), 0.8)
    image[:, :20], image[:, 20:30] = 0.5, 0.2
    veins = detectors.get("kmeans")(image)
    assert np.array_equal(veins.mask, image == 0.2)


def test_hessian_matches_gaussian_derivative_filters():
    rng = np.random.default_rng(1)
    image = gaussian_filter(rng.random((160, 200)), 2.0)
    for sigma, tolerance in ((3.0, 0.003), (6.0, 0.01), (12.0, 0.025)):  # kernels; blur + differences; decimated
        h = hessian.hessian(image, sigma)
        for got, order in ((h.xx, (0, 2)), (h.xy, (1, 1)), (h.yy, (2, 0))):
            ref = gaussian_filter(image, sigma, order=order, mode="nearest", truncate=6) * sigma**2
            inner = (slice(40, -40), slice(40, -40))
            assert np.abs(got - ref)[inner].max() <= tolerance * np.abs(ref[inner]).max()


def test_closed_form_eigen_decomposition_matches_numpy():
    rng = np.random.default_rng(2)
    xx, xy, yy = (rng.normal(size=(20, 30)).astype(np.float32) for _ in range(3))
    xy[0, :5], xx[0, :5], yy[0, :5] = 0.0, -1.0, 1.0  # the degenerate case of the direction formula
    h = hessian.Hessian(xx, xy, yy)
    l1, l2 = hessian.eigenvalues(h)
    ref = np.linalg.eigvalsh(np.stack([np.stack([xx, xy], -1), np.stack([xy, yy], -1)], -2))
    np.testing.assert_allclose(l1, ref[..., 1], atol=1e-5)
    np.testing.assert_allclose(l2, ref[..., 0], atol=1e-5)
    ux, uy = hessian.principal_direction(h)  # H u = l1 u, |u| = 1
    np.testing.assert_allclose(np.hypot(ux, uy), 1.0, atol=1e-5)
    np.testing.assert_allclose(xx * ux + xy * uy, l1 * ux, atol=1e-4)
    np.testing.assert_allclose(xy * ux + yy * uy, l1 * uy, atol=1e-4)


def test_vesselness_sees_dark_lines_only_and_points_along_them():
    params = chen2013.Chen2013Params(scales_px=(3.0,))
    roi = np.ones((96, 128), bool)
    v, (ux, uy) = chen2013.vesselness(_dark_line(), roi, params)
    assert v[48, 64] > 0.5
    assert abs(ux[48, 64]) > 0.999 and abs(uy[48, 64]) < 0.05  # least curvature along x, the line's direction
    v_bright, _ = chen2013.vesselness(1.0 - _dark_line(), roi, params)
    assert v_bright[48, 64] == 0.0  # a bright ridge has l2 >= 0 in the vein-bright frame


def test_matched_line_filter_keeps_lines_and_dims_dots():
    response = np.zeros((80, 80), np.float32)
    response[40, 5:75] = 1.0  # a long horizontal line
    response[10, 20] = 1.0  # an isolated dot
    along_x = (np.ones_like(response), np.zeros_like(response))  # least curvature along x everywhere
    out = chen2013.matched_line_filter(response, along_x, 31.0, 9)
    assert out[40, 40] == pytest.approx(1.0, abs=1e-5)
    assert out[10, 20] < 0.25


def test_short_artefacts_are_removed_and_long_veins_kept():
    mask = np.zeros((60, 200), bool)
    mask[10:16, 10:190] = True  # 180 px long
    mask[40:46, 50:70] = True  # 20 px long
    kept, skeleton = chen2013.remove_short(mask, 40)
    assert kept[12, 100] and not kept[42, 60]
    assert skeleton.sum() >= 150 and not (skeleton & ~kept).any()


def test_wide_line_detector_counts_neighbours_at_most_t_brighter():
    image = np.full((40, 40), 100 / 255, np.float32)
    image[:, 20] = 97 / 255  # a one-pixel dark line, 3 levels below
    for t, is_vein in ((2, True), (3, False)):  # neighbours exactly t brighter still count
        veins = detectors.get("wide_line_detector", radius_px=3, threshold_levels=t)(image)
        assert bool(veins.mask[20, 20]) is is_vein
        assert not veins.mask[20, 10]  # flat skin


def test_valley_depth_is_positive_along_a_dark_line():
    image = _dark_line()
    depths = repeated_line_tracking.valley_depths(image, 1, 11).reshape(8, *image.shape)
    assert depths[0, 48, 64] > 0.05  # moving along +x: the cross-section is the dark dent
    assert abs(depths[2, 48, 64]) < 0.01 * depths[0, 48, 64] + 1e-6 or depths[2, 48, 64] < 0  # across: no dent


def test_repeated_line_tracking_is_seeded():
    image = _dark_line((80, 100))
    rng = np.random.default_rng(0)
    image = np.clip(image + rng.normal(0, 0.01, image.shape), 0, 1).astype(np.float32)
    a = detectors.get("repeated_line_tracking", iterations=400, seed=3)(image)
    b = detectors.get("repeated_line_tracking", iterations=400, seed=3)(image)
    c = detectors.get("repeated_line_tracking", iterations=400, seed=4)(image)
    assert np.array_equal(a.score, b.score) and not np.array_equal(a.score, c.score)
    rows = np.flatnonzero((a.score >= 0.5 * a.score.max()).any(axis=1))
    assert np.abs(rows - 48).max() <= 4  # the most visited pixels are on the line
    assert a.score[46:51].mean() > 5 * a.score[np.r_[0:40, 57:80]].mean()

"""RANSAC TOF→SWIR rigid registration (paper 1, eqs. (3)-(4)) on control points with known (R, T)."""
import cv2
import numpy as np
import pytest

from detectors.geometry import Rigid2D, fit_rigid_2d, ransac_rigid_2d

TOF_SIZE = (176, 144)


def _image_grid() -> np.ndarray:
    u, v = np.meshgrid(np.arange(TOF_SIZE[0], dtype=float), np.arange(TOF_SIZE[1], dtype=float))
    return np.stack([u.ravel(), v.ravel()], axis=1)


def _max_error_px(estimate: Rigid2D, truth: Rigid2D) -> float:
    """Largest displacement between two transforms over the whole TOF image."""
    grid = _image_grid()
    return float(np.max(np.linalg.norm(estimate.apply(grid) - truth.apply(grid), axis=1)))


def _pairs(seed: int, truth: Rigid2D, n: int = 100, outlier_fraction: float = 0.3, noise_px: float = 0.1):
    """Paper 1's N = 100 control-point pairs, with ``outlier_fraction`` of them mismatched."""
    rng = np.random.default_rng(seed)
    src = rng.uniform((0, 0), TOF_SIZE, (n, 2))
    dst = truth.apply(src) + rng.normal(0.0, noise_px, (n, 2))
    outliers = rng.choice(n, int(round(outlier_fraction * n)), replace=False)
    # A mismatched pair points somewhere else in the image, at least 5 px from its true match.
    wrong = truth.apply(rng.uniform((0, 0), TOF_SIZE, (len(outliers), 2)))
    far = np.linalg.norm(wrong - truth.apply(src[outliers]), axis=1) > 5.0
    outliers, wrong = outliers[far], wrong[far]
    dst[outliers] = wrong
    is_outlier = np.zeros(n, bool)
    is_outlier[outliers] = True
    return src, dst, is_outlier


@pytest.mark.parametrize("seed", range(5))
def test_ransac_recovers_known_rigid_transform_with_30_percent_outliers(seed):
    rng = np.random.default_rng(100 + seed)
    truth = Rigid2D(rng.uniform(-0.2, 0.2), rng.uniform(-30, 30, 2))
    src, dst, is_outlier = _pairs(seed, truth)
    result = ransac_rigid_2d(src, dst, threshold_px=1.0, seed=seed)
    # Done-when criterion: within 0.1 px everywhere in the TOF image.
    assert _max_error_px(result.transform, truth) < 0.1
    assert result.transform.scale == 1.0
    # Inliers are exactly the correct pairs (outliers are > 5 px off, inlier noise is 0.1 px).
    np.testing.assert_array_equal(result.inliers, ~is_outlier)
    # A plain least-squares fit on all pairs is pulled far off by the outliers.
    assert _max_error_px(fit_rigid_2d(src, dst), truth) > 1.0


def test_noise_free_pairs_are_recovered_exactly():
    truth = Rigid2D(0.1234, (5.5, -17.25))
    src, dst, _ = _pairs(7, truth, noise_px=0.0)
    result = ransac_rigid_2d(src, dst, threshold_px=0.5, seed=1)
    assert abs(result.transform.rotation_rad - 0.1234) < 1e-12
    np.testing.assert_allclose(result.transform.translation_px, (5.5, -17.25), atol=1e-9)


def test_agrees_with_opencv_estimate_affine_partial_2d():
    """OpenCV's RANSAC similarity estimator finds the same transform (it also fits a scale)."""
    truth = Rigid2D(-0.05, (12.0, 3.0))
    src, dst, is_outlier = _pairs(11, truth)
    ours = ransac_rigid_2d(src, dst, threshold_px=1.0, seed=0).transform
    matrix, inliers = cv2.estimateAffinePartial2D(src, dst, method=cv2.RANSAC, ransacReprojThreshold=1.0)
    grid = _image_grid()
    theirs = grid @ matrix[:, :2].T + matrix[:, 2]
    assert np.max(np.linalg.norm(theirs - truth.apply(grid), axis=1)) < 0.2
    assert np.max(np.linalg.norm(theirs - ours.apply(grid), axis=1)) < 0.2
    np.testing.assert_array_equal(inliers.ravel().astype(bool), ~is_outlier)


def test_similarity_mode_recovers_the_tof_to_swir_scale():
    """TOF 176×144 px to SWIR 636×508 px: with ``estimate_scale`` the pixel-size ratio is found too."""
    truth = Rigid2D(0.03, (-15.0, 8.0), scale=636 / 176)
    src, dst, _ = _pairs(3, truth, noise_px=0.2)
    result = ransac_rigid_2d(src, dst, threshold_px=1.5, seed=0, estimate_scale=True)
    assert result.transform.scale == pytest.approx(636 / 176, rel=2e-4)
    assert _max_error_px(result.transform, truth) < 0.15
    # The rigid model cannot explain a scaled mapping: no hypothesis keeps even its own two pairs.
    with pytest.raises(ValueError, match="no hypothesis has 2 inliers"):
        ransac_rigid_2d(src, dst, threshold_px=1.5, seed=0)


def test_inverse_and_affine_forms():
    transform = Rigid2D(0.3, (4.0, -2.0), scale=2.0)
    points = np.random.default_rng(0).uniform(0, 100, (10, 2))
    np.testing.assert_allclose(transform.inverse().apply(transform.apply(points)), points, atol=1e-12)
    np.testing.assert_allclose(cv2.transform(points[None], transform.as_affine())[0], transform.apply(points))


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match=r"src and dst must both be \(N, 2\)"):
        ransac_rigid_2d(np.zeros((5, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="at least 2 point pairs"):
        ransac_rigid_2d(np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="threshold_px must be > 0"):
        ransac_rigid_2d(np.eye(2), np.eye(2), threshold_px=0)
    with pytest.raises(ValueError, match="max_trials"):
        ransac_rigid_2d(np.eye(2), np.eye(2), max_trials=0)
    with pytest.raises(ValueError, match="scale must be"):
        Rigid2D(0.0, (0, 0), scale=-1)

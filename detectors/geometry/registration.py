"""TOF→SWIR 2D registration: RANSAC over a rigid (R, T) as in Fernández & Armada 2017 eqs. (3)-(4).

RANSAC draws two control-point pairs per hypothesis, scores each hypothesis by its inlier count
``f0 = Σ L(X1, X2, R, T)`` with ``L = 1`` when ``‖R X1 + T − X2‖ < ε`` (eqs. (3)-(4)), keeps the
hypothesis with most inliers, and refits (R, T) on its inliers by least squares (Kabsch; Umeyama 1991
when a scale is also estimated). All hypotheses are scored at once with NumPy.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Rigid2D:
    """``x' = scale · R(rotation_rad) · x + translation_px`` on pixel coordinates (scale 1: rigid)."""

    rotation_rad: float
    translation_px: np.ndarray
    scale: float = 1.0

    def __post_init__(self) -> None:
        translation = np.asarray(self.translation_px, dtype=np.float64).reshape(-1)
        if translation.shape != (2,) or not np.all(np.isfinite(translation)):
            raise ValueError(f"translation_px must be 2 finite values, got {self.translation_px!r}")
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"scale must be a finite value > 0, got {self.scale}")
        object.__setattr__(self, "translation_px", translation)
        object.__setattr__(self, "rotation_rad", float(self.rotation_rad))
        object.__setattr__(self, "scale", float(self.scale))

    @property
    def matrix(self) -> np.ndarray:
        """The 2×2 linear part ``scale · R``."""
        c, s = np.cos(self.rotation_rad), np.sin(self.rotation_rad)
        return self.scale * np.array([[c, -s], [s, c]])

    def as_affine(self) -> np.ndarray:
        """2×3 matrix ``[scale·R | T]`` (the form ``cv2.warpAffine`` takes)."""
        return np.column_stack([self.matrix, self.translation_px])

    def apply(self, points_px: np.ndarray) -> np.ndarray:
        """Transform points ``(..., 2)``."""
        points = np.asarray(points_px, dtype=np.float64)
        return points @ self.matrix.T + self.translation_px

    def inverse(self) -> "Rigid2D":
        """The transform that undoes this one."""
        inv_scale = 1.0 / self.scale
        c, s = np.cos(-self.rotation_rad), np.sin(-self.rotation_rad)
        back = -inv_scale * np.array([[c, -s], [s, c]]) @ self.translation_px
        return Rigid2D(-self.rotation_rad, back, inv_scale)


@dataclass(frozen=True, eq=False)
class RansacResult:
    """Best transform, its inlier mask over the input pairs, and the number of hypotheses drawn."""

    transform: Rigid2D
    inliers: np.ndarray
    trials: int

    @property
    def inlier_count(self) -> int:
        return int(self.inliers.sum())


def _check_pairs(src: np.ndarray, dst: np.ndarray, minimum: int) -> tuple[np.ndarray, np.ndarray]:
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    if src.ndim != 2 or src.shape[1] != 2 or dst.shape != src.shape:
        raise ValueError(f"src and dst must both be (N, 2) arrays of px, got {src.shape} and {dst.shape}")
    if src.shape[0] < minimum:
        raise ValueError(f"src/dst need at least {minimum} point pairs, got {src.shape[0]}")
    if not (np.all(np.isfinite(src)) and np.all(np.isfinite(dst))):
        raise ValueError("src and dst must be finite")
    return src, dst


def fit_rigid_2d(src_px: np.ndarray, dst_px: np.ndarray, estimate_scale: bool = False) -> Rigid2D:
    """Least-squares ``dst ≈ s R src + T`` (Kabsch; with ``estimate_scale`` Umeyama's closed form)."""
    src, dst = _check_pairs(src_px, dst_px, 2)
    mu_src, mu_dst = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - mu_src, dst - mu_dst
    # In 2D the optimal rotation has a closed form: the angle of Σ conj(a) b in complex notation.
    dot = np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
    cross = np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    if np.hypot(dot, cross) == 0.0:
        raise ValueError("src_px points are degenerate (coincident): the rotation is undefined")
    angle = np.arctan2(cross, dot)
    scale = np.hypot(dot, cross) / np.sum(a * a) if estimate_scale else 1.0
    c, s = np.cos(angle), np.sin(angle)
    translation = mu_dst - scale * np.array([[c, -s], [s, c]]) @ mu_src
    return Rigid2D(angle, translation, scale)


def ransac_rigid_2d(
    src_px: np.ndarray,
    dst_px: np.ndarray,
    threshold_px: float = 1.0,
    max_trials: int = 256,
    seed: int = 0,
    estimate_scale: bool = False,
) -> RansacResult:
    """Robust ``dst ≈ s R src + T`` from control-point pairs (TOF ``src``, SWIR ``dst``, both in px).

    ``threshold_px`` is the inlier threshold ε of eq. (4); ``max_trials`` minimal two-pair samples are
    drawn with ``numpy.random.default_rng(seed)``. Ties in the inlier count are broken by the smaller
    sum of squared inlier residuals. The winner is refitted on its inliers until the inlier set is stable.
    """
    src, dst = _check_pairs(src_px, dst_px, 2)
    if not (np.isfinite(threshold_px) and threshold_px > 0):
        raise ValueError(f"threshold_px must be > 0, got {threshold_px}")
    if int(max_trials) < 1:
        raise ValueError(f"max_trials must be >= 1, got {max_trials}")
    n = src.shape[0]
    rng = np.random.default_rng(seed)
    first = rng.integers(0, n, size=int(max_trials))
    second = (first + rng.integers(1, n, size=int(max_trials))) % n  # always a different pair

    a = src[second] - src[first]
    b = dst[second] - dst[first]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    norm_a2 = np.sum(a * a, axis=1)
    valid = norm_a2 > 1e-12
    angle = np.arctan2(cross, dot)
    scale = np.where(valid, np.hypot(dot, cross) / np.where(valid, norm_a2, 1.0), 1.0) if estimate_scale else 1.0
    cos, sin = scale * np.cos(angle), scale * np.sin(angle)
    mid_src = 0.5 * (src[first] + src[second])
    mid_dst = 0.5 * (dst[first] + dst[second])
    tx = mid_dst[:, 0] - (cos * mid_src[:, 0] - sin * mid_src[:, 1])
    ty = mid_dst[:, 1] - (sin * mid_src[:, 0] + cos * mid_src[:, 1])

    # Residuals of every pair under every hypothesis: (trials, N).
    ex = cos[:, None] * src[None, :, 0] - sin[:, None] * src[None, :, 1] + tx[:, None] - dst[None, :, 0]
    ey = sin[:, None] * src[None, :, 0] + cos[:, None] * src[None, :, 1] + ty[:, None] - dst[None, :, 1]
    err2 = ex * ex + ey * ey
    eps2 = float(threshold_px) ** 2
    inlier = err2 < eps2
    count = np.where(valid, inlier.sum(axis=1), -1)
    cost = np.where(inlier, err2, 0.0).sum(axis=1)
    best = np.lexsort((cost, -count))[0]
    if count[best] < 2:
        raise ValueError("no hypothesis has 2 inliers: threshold_px is too small or the pairs are degenerate")

    mask = inlier[best]
    transform = fit_rigid_2d(src[mask], dst[mask], estimate_scale)
    for _ in range(10):
        residual = np.linalg.norm(transform.apply(src) - dst, axis=1)
        new_mask = residual < threshold_px
        if new_mask.sum() < 2 or np.array_equal(new_mask, mask):
            break
        mask = new_mask
        transform = fit_rigid_2d(src[mask], dst[mask], estimate_scale)
    return RansacResult(transform, mask, int(max_trials))

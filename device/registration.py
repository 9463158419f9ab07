"""Paper 1's SWIR→TOF registration on the device (Sect. 2.2): fit it from a calibration sequence's
control points, map SWIR pixels onto the TOF frame's 3-D surface, and check that a registration
still matches the rig.

- Fit (`fit_registration`): the pixel pairs are undistorted with each camera's calibration and
  RANSAC gives the similarity TOF→SWIR (`detectors.geometry.ransac_rigid_2d` with scale, the
  cameras' focal lengths differ); the control points' measured 3-D positions against the TOF
  distances at their pixels give the skin offset (the mean excess of the TOF's radial distance:
  on skin the 850 nm return is delayed by light that travelled under it).
- Map (`Registration.map`): a SWIR pixel is undistorted, mapped back by the inverse similarity,
  re-distorted with the TOF lens (`detectors.geometry`) and the TOF xyz image sampled there
  bilinearly; each point keeps the four TOF pixels it was interpolated from, so a point is valid
  only when all four are (confidence, no saturated tap, away from the limb's edge).
- Check (`Registration.misalignment_px`): the limb's silhouette in the SWIR frame (Otsu) against
  the TOF frame's (nearer than the table, by Otsu on its depth) drawn into the SWIR frame through
  the registration; the shift that best aligns them (FFT cross-correlation), SWIR frame px.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
from scipy.ndimage import binary_dilation, maximum_filter, minimum_filter
from skimage.filters import threshold_otsu

from detectors.geometry import CameraCalibration, Rigid2D, distort_pixels, ransac_rigid_2d, undistort_pixels

from .hal import ControlPointPairs, SwirTofCalibration, TofFrame

__all__ = ["Registration", "edge_pixels", "fit_registration", "nan_median"]

#: RANSAC minimal samples drawn (two pairs each).
RANSAC_TRIALS = 512
#: Largest silhouette shift searched, SWIR frame px.
SEARCH_PX = 40


def nan_median(image: np.ndarray, size: int) -> np.ndarray:
    """size x size median ignoring NaN (NaN where the whole neighbourhood is)."""
    half = size // 2
    windows = np.lib.stride_tricks.sliding_window_view(np.pad(image, half, constant_values=np.nan), (size, size))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN neighbourhoods give NaN
        return np.nanmedian(windows.reshape(*image.shape, size * size), axis=-1)


def edge_pixels(distance_mm: np.ndarray, jump_mm: float, margin_px: int) -> np.ndarray:
    """TOF pixels within `margin_px` of the limb's silhouette, where pixels mix limb and table
    (flying pixels), or without a distance: the distance, 5x5 median filtered against its noise,
    spans more than `jump_mm` over a 5x5 neighbourhood there."""
    smooth = nan_median(np.asarray(distance_mm, float), 5)
    finite = np.isfinite(smooth)
    hi = maximum_filter(np.where(finite, smooth, -np.inf), size=5)
    lo = minimum_filter(np.where(finite, smooth, np.inf), size=5)
    jump = finite & ((hi - lo) > jump_mm)
    return ~np.isfinite(distance_mm) | binary_dilation(jump, iterations=margin_px)


@dataclass(frozen=True)
class Registration:
    """A `SwirTofCalibration` ready to map pixels."""

    calibration: SwirTofCalibration

    @property
    def swir(self) -> CameraCalibration:
        c = self.calibration
        return CameraCalibration(c.swir_matrix, c.swir_dist, c.swir_size_px)

    @property
    def tof(self) -> CameraCalibration:
        c = self.calibration
        return CameraCalibration(c.tof_matrix, c.tof_dist, c.tof_size_px)

    @property
    def transform(self) -> Rigid2D:
        c = self.calibration
        return Rigid2D(c.tof_to_swir_angle_rad, np.asarray(c.tof_to_swir_translation_px, float), c.tof_to_swir_scale)

    def tof_pixels(self, swir_px: np.ndarray) -> np.ndarray:
        """Raw TOF pixel positions (N×2) seen at raw SWIR pixels (N×2)."""
        return distort_pixels(self.transform.inverse().apply(undistort_pixels(swir_px, self.swir)), self.tof)

    def map(self, swir_px: np.ndarray, xyz_mm: np.ndarray, valid: np.ndarray, skin_offset_mm: float = 0.0
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(points N×3 mm in the TOF frame, NaN where invalid; the raw TOF positions N×2; ok N
        bool): bilinear samples of `xyz_mm` (H×W×3) at the SWIR pixels' TOF positions, valid where
        the four pixels around each are `valid`; the radial distance shortened by `skin_offset_mm`."""
        raw = self.tof_pixels(np.asarray(swir_px, float).reshape(-1, 2))
        height, width = valid.shape
        x0, y0 = np.floor(raw[:, 0]).astype(int), np.floor(raw[:, 1]).astype(int)
        inside = (x0 >= 0) & (y0 >= 0) & (x0 + 1 < width) & (y0 + 1 < height)
        xs, ys = np.clip(x0, 0, width - 2), np.clip(y0, 0, height - 2)
        ok = inside & valid[ys, xs] & valid[ys, xs + 1] & valid[ys + 1, xs] & valid[ys + 1, xs + 1]
        fx, fy = (raw[:, 0] - xs)[:, None], (raw[:, 1] - ys)[:, None]
        points = ((1 - fx) * (1 - fy) * xyz_mm[ys, xs] + fx * (1 - fy) * xyz_mm[ys, xs + 1]
                  + (1 - fx) * fy * xyz_mm[ys + 1, xs] + fx * fy * xyz_mm[ys + 1, xs + 1]).astype(float)
        ok &= np.all(np.isfinite(points), axis=1)
        if skin_offset_mm:
            radius = np.linalg.norm(points, axis=1, keepdims=True)
            with np.errstate(invalid="ignore", divide="ignore"):
                points = points * np.clip(1.0 - skin_offset_mm / radius, 0.0, None)
        points[~ok] = np.nan
        return points, raw, ok

    def silhouette_in_swir(self, tof_mask: np.ndarray) -> np.ndarray:
        """A TOF-frame mask drawn into the SWIR frame through the registration (nearest pixel)."""
        width, height = self.calibration.swir_size_px
        u, v = np.meshgrid(np.arange(width, dtype=float), np.arange(height, dtype=float))
        raw = self.tof_pixels(np.column_stack([u.ravel(), v.ravel()]))
        col, row = np.rint(raw[:, 0]).astype(int), np.rint(raw[:, 1]).astype(int)
        th, tw = tof_mask.shape
        inside = (col >= 0) & (row >= 0) & (col < tw) & (row < th)
        out = np.zeros(width * height, bool)
        out[inside] = tof_mask[row[inside], col[inside]]
        return out.reshape(height, width)

    def misalignment_px(self, swir_image: np.ndarray, tof: TofFrame) -> tuple[float, tuple[float, float]]:
        """(|shift|, shift (dx, dy)) in SWIR frame px that best aligns the TOF silhouette, drawn
        through the registration, with the SWIR one (0 for a registration that matches the rig)."""
        image = np.asarray(swir_image, float)
        swir_mask = image > threshold_otsu(image)
        depth = np.asarray(tof.depth_mm, float)
        finite = np.isfinite(depth)
        tof_mask = np.zeros(depth.shape, bool)
        tof_mask[finite] = depth[finite] < threshold_otsu(depth[finite])  # the limb is nearer than the table
        drawn = self.silhouette_in_swir(tof_mask)
        a, b = swir_mask.astype(float) - swir_mask.mean(), drawn.astype(float) - drawn.mean()
        corr = np.real(np.fft.ifft2(np.fft.fft2(a) * np.conj(np.fft.fft2(b))))
        corr = np.fft.fftshift(corr)
        cy, cx = corr.shape[0] // 2, corr.shape[1] // 2
        window = corr[cy - SEARCH_PX:cy + SEARCH_PX + 1, cx - SEARCH_PX:cx + SEARCH_PX + 1]
        dy, dx = np.unravel_index(int(np.argmax(window)), window.shape)
        shift = (float(dx - SEARCH_PX), float(dy - SEARCH_PX))
        return float(np.hypot(*shift)), shift


def fit_registration(pairs: ControlPointPairs, swir: CameraCalibration, tof: CameraCalibration, threshold_px: float,
                     seed: int, tof_frame: TofFrame | None, made_s: float | None, label: str) -> SwirTofCalibration:
    """RANSAC similarity TOF→SWIR from the pairs, and the skin offset from the pairs' measured 3-D
    positions against `tof_frame`'s distances (0 without a frame)."""
    tof_und = undistort_pixels(pairs.tof_px, tof)
    swir_und = undistort_pixels(pairs.swir_px, swir)
    ransac = ransac_rigid_2d(tof_und, swir_und, threshold_px=threshold_px, max_trials=RANSAC_TRIALS, seed=seed,
                             estimate_scale=True)
    t = ransac.transform
    residual = np.linalg.norm(t.apply(tof_und[ransac.inliers]) - swir_und[ransac.inliers], axis=1)
    base = SwirTofCalibration(
        swir.camera_matrix, swir.dist_coeffs, swir.image_size, tof.camera_matrix, tof.dist_coeffs, tof.image_size,
        float(t.rotation_rad), (float(t.translation_px[0]), float(t.translation_px[1])), float(t.scale), 0.0, int(len(tof_und)),
        ransac.inlier_count, float(np.sqrt(np.mean(residual ** 2))), made_s, label)
    if tof_frame is None:
        return base
    valid = np.isfinite(tof_frame.distance_mm) & (tof_frame.confidence > 0)
    mapped, _, ok = Registration(base).map(pairs.swir_px, tof_frame.xyz_mm, valid)
    if not ok.any():
        return base
    excess = np.linalg.norm(mapped[ok], axis=1) - np.linalg.norm(pairs.tof_mm[ok], axis=1)
    return replace(base, skin_offset_mm=float(np.median(excess)))

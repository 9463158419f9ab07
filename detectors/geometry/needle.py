"""Needle detection: grayscale Hough transform (GSHT) for the shaft and a Harris corner for the tip.

Paper 2 (Chen et al. 2013, Suppl. Fig. 1b) applies the Hough transform directly to grayscale intensity
(Lo & Tsai 1995: no thresholding, edge detection or thinning), made real-time by a hierarchical search
over the image and parameter spaces (Qiu et al. 2007); the tip is the Harris corner on the shaft, checked
against the known needle length. Here each pixel votes with its background-subtracted intensity
(white top-hat), first on a 4× downsampled image over all angles, then at full resolution in a narrow
(θ, ρ) window around the coarse peak.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class NeedleDetection:
    """Shaft line ``x cosθ + y sinθ = ρ`` (px, image axes), the tip, the base end of the visible shaft
    and the Harris corner that located the tip (px, (x, y)).

    ``length_ok`` is None when no expected length was given, else whether the visible shaft length
    (base to tip) is within the tolerance of it.
    """

    theta_rad: float
    rho_px: float
    tip_xy: tuple[float, float]
    base_xy: tuple[float, float]
    corner_xy: tuple[float, float]
    length_px: float
    length_ok: bool | None

    @property
    def direction(self) -> np.ndarray:
        """Unit vector along the shaft from base to tip."""
        d = np.subtract(self.tip_xy, self.base_xy)
        return d / np.linalg.norm(d)


def _weights(image: np.ndarray, width_px: float, bright: bool) -> np.ndarray:
    gray = np.asarray(image, np.float32)
    if gray.ndim != 2:
        raise ValueError(f"image must be 2D grayscale, got shape {gray.shape}")
    if not bright:
        gray = -gray
    size = int(2 * np.ceil(2 * width_px) + 1)
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    return cv2.morphologyEx(gray, cv2.MORPH_TOPHAT, kernel)


def _vote(weights: np.ndarray, thetas: np.ndarray, origin: np.ndarray, rho_min: float, rho_step: float,
          n_rho: int, mask: np.ndarray | None = None, scale: float = 1.0) -> np.ndarray:
    """Accumulator (len(thetas), n_rho): each pixel adds its weight at ρ = (x, y)·(cosθ, sinθ) about
    ``origin`` (full-resolution px), split linearly between the two nearest ρ bins."""
    rows, cols = np.nonzero(weights > 0 if mask is None else (weights > 0) & mask)
    w = weights[rows, cols].astype(np.float32)
    x = ((cols + 0.5) * scale - 0.5 - origin[0]).astype(np.float32)  # pixel centres in full-resolution px
    y = ((rows + 0.5) * scale - 0.5 - origin[1]).astype(np.float32)
    cos = (np.cos(thetas) / rho_step).astype(np.float32)[:, None]
    sin = (np.sin(thetas) / rho_step).astype(np.float32)[:, None]
    rho = cos * x + sin * y - np.float32(rho_min / rho_step)
    # Two guard bins take the votes that fall outside [rho_min, rho_min + n_rho·rho_step).
    np.clip(rho, -1.0, n_rho, out=rho)
    lower = np.floor(rho)
    frac = rho - lower
    index = lower.astype(np.int64) + 1 + (n_rho + 2) * np.arange(len(thetas))[:, None]
    size = len(thetas) * (n_rho + 2)
    upper_votes = w * frac
    acc = np.bincount(index.ravel(), weights=(w - upper_votes).ravel(), minlength=size + 1)
    acc[1:] += np.bincount(index.ravel(), weights=upper_votes.ravel(), minlength=size)[:size]
    return acc[:size].reshape(len(thetas), n_rho + 2)[:, 1:-1]


def grayscale_hough_line(image: np.ndarray, width_px: float = 4.0, bright: bool = True) -> tuple[float, float]:
    """Strongest line ``x cosθ + y sinθ = ρ`` of a grayscale image by the hierarchical GSHT (θ in [0, π), px)."""
    return _hough(_weights(image, width_px, bright), width_px)


def _hough(weights: np.ndarray, width_px: float) -> tuple[float, float]:
    height, width = weights.shape
    diagonal = float(np.hypot(width, height))
    # Coarse: 4x smaller image, 1.5° and 2 px steps over the whole parameter space.
    factor = 4
    small = cv2.resize(weights, (max(width // factor, 1), max(height // factor, 1)), interpolation=cv2.INTER_AREA)
    thetas = np.deg2rad(np.arange(0.0, 180.0, 1.5))
    coarse = _vote(small, thetas, np.zeros(2), -diagonal, 2.0, int(diagonal) + 2, scale=width / small.shape[1])
    ti, ri = np.unravel_index(int(np.argmax(cv2.GaussianBlur(coarse, (3, 3), 0))), coarse.shape)
    theta0, rho0 = float(thetas[ti]), -diagonal + 2.0 * ri
    normal0 = np.array([np.cos(theta0), np.sin(theta0)])
    # Fine: full resolution, pixels near the coarse line, ρ measured about their weighted centroid so
    # that tilting the line by ±1.5° (0.05° steps) hardly moves it in ρ (±6 px, 0.2 px steps).
    yy, xx = np.mgrid[0:height, 0:width]
    near = np.abs(xx * normal0[0] + yy * normal0[1] - rho0) < 2.0 * width_px + 4.0
    band = np.where(near, weights, 0.0)
    total = float(band.sum())
    if total <= 0:
        return theta0 % np.pi, rho0
    centroid = np.array([(band * xx).sum(), (band * yy).sum()]) / total
    centroid -= (centroid @ normal0 - rho0) * normal0  # onto the coarse line
    fine_thetas = theta0 + np.deg2rad(np.arange(-1.5, 1.5001, 0.05))
    fine = _vote(weights, fine_thetas, centroid, -6.0, 0.2, 61, mask=near)
    # Matched filter across the shaft (a box as wide as the needle) removes the plateau's ambiguity and
    # the lattice aliasing of pixel centres projected at near-rational slopes.
    taps = max(int(round(width_px / 0.2)), 1)
    fine = ndimage.convolve1d(fine, np.full(taps, 1.0 / taps), axis=1, mode="constant")
    tj, rj = np.unravel_index(int(np.argmax(fine)), fine.shape)
    theta = float(fine_thetas[tj])
    rho = -6.0 + 0.2 * rj + centroid @ np.array([np.cos(theta), np.sin(theta)])
    if not 0.0 <= theta < np.pi:
        theta, rho = theta % np.pi, -rho
    return theta, rho


def _harris_peak(response: np.ndarray, near_xy: np.ndarray, radius_px: float) -> np.ndarray:
    """Position of the largest Harris response within ``radius_px`` of ``near_xy`` (parabolic sub-pixel)."""
    height, width = response.shape
    x0, y0 = int(round(near_xy[0])), int(round(near_xy[1]))
    r = int(np.ceil(radius_px))
    left, top = max(x0 - r, 1), max(y0 - r, 1)
    window = response[top : min(y0 + r + 1, height - 1), left : min(x0 + r + 1, width - 1)]
    if window.size == 0:
        return np.asarray(near_xy, np.float64)
    wy, wx = np.unravel_index(int(np.argmax(window)), window.shape)
    py, px = top + wy, left + wx

    def offset(minus: float, centre: float, plus: float) -> float:
        denominator = minus - 2 * centre + plus
        return 0.0 if denominator >= 0 else float(np.clip(0.5 * (minus - plus) / denominator, -0.5, 0.5))

    dx = offset(response[py, px - 1], response[py, px], response[py, px + 1])
    dy = offset(response[py - 1, px], response[py, px], response[py + 1, px])
    return np.array([px + dx, py + dy])


def detect_needle(
    image: np.ndarray,
    width_px: float = 4.0,
    bright: bool = True,
    expected_length_px: float | None = None,
    length_tolerance: float = 0.1,
) -> NeedleDetection:
    """Find the needle shaft (GSHT) and its tip (Harris corner at the free end of the shaft).

    The shaft's extent is where the background-subtracted intensity sampled along the line exceeds half
    its maximum; of its two ends the free one is farther from the image border (the shaft enters the
    view). The Harris corner nearest that end locates the tip, which is then placed on the shaft axis
    at the half-maximum crossing of the profile (sub-pixel). ``expected_length_px`` (visible base-to-tip
    length) sets ``length_ok`` with a relative ``length_tolerance``.
    """
    if width_px <= 0:
        raise ValueError(f"width_px must be > 0, got {width_px}")
    if expected_length_px is not None and expected_length_px <= 0:
        raise ValueError(f"expected_length_px must be > 0, got {expected_length_px}")
    weights = _weights(image, width_px, bright)
    theta, rho = _hough(weights, width_px)
    height, width = weights.shape
    normal = np.array([np.cos(theta), np.sin(theta)])
    along = np.array([-normal[1], normal[0]])
    diagonal = float(np.hypot(width, height))
    step = 0.25
    s = np.arange(-diagonal, diagonal, step)
    points = rho * normal + s[:, None] * along
    inside = (points[:, 0] >= 0) & (points[:, 0] <= width - 1) & (points[:, 1] >= 0) & (points[:, 1] <= height - 1)
    s, points = s[inside], points[inside]
    profile = cv2.remap(weights, points[:, 0].astype(np.float32).reshape(1, -1),
                        points[:, 1].astype(np.float32).reshape(1, -1), cv2.INTER_LINEAR).ravel()
    half = 0.5 * float(profile.max())
    on = profile > half
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(np.int8), [0]])))
    starts, stops = edges[::2], edges[1::2]
    longest = int(np.argmax(stops - starts))
    first, last = int(starts[longest]), int(stops[longest]) - 1

    def border_distance(p: np.ndarray) -> float:
        return float(min(p[0], p[1], width - 1 - p[0], height - 1 - p[1]))

    tip_at_last = border_distance(points[last]) >= border_distance(points[first])
    free, base = (last, first) if tip_at_last else (first, last)
    corner = _harris_peak(cv2.cornerHarris(np.asarray(image, np.float32), 3, 3, 0.04), points[free], 2.0 * width_px)
    # Half-maximum crossing (shaft → background, going towards the free end) nearest the corner.
    s_corner = float((corner - rho * normal) @ along)
    k = np.arange(len(on) - 1)
    edge = (on[:-1] & ~on[1:]) if tip_at_last else (~on[:-1] & on[1:])
    k = k[edge]
    if k.size:
        k = int(k[np.argmin(np.abs(s[k] - s_corner))])
        s_tip = s[k] + step * (profile[k] - half) / (profile[k] - profile[k + 1])
    else:
        s_tip = s_corner
    tip = rho * normal + s_tip * along
    base_xy = points[base]
    length = float(np.linalg.norm(tip - base_xy))
    length_ok = None if expected_length_px is None else abs(length - expected_length_px) <= length_tolerance * expected_length_px
    return NeedleDetection(theta, rho, (float(tip[0]), float(tip[1])), (float(base_xy[0]), float(base_xy[1])),
                           (float(corner[0]), float(corner[1])), length, length_ok)

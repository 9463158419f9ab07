"""Needle measurement in one camera image, near where the open-loop pose says it is.

Each measurement fits the shaft line to cross-shaft profiles around the prediction (sub-pixel
extremum of the background-subtracted profile, robust line through them) and finds the shaft's two
visible ends along it (half-contrast crossings): the hub (the needle's back end) and
the visible front end (the tip while it is above the skin, the entry point once it is inside).
Pixels are (x, y) in the frame's ROI; intensities normalised to [0, 1].
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["NeedleObservation", "measure_needle"]


@dataclass(frozen=True)
class NeedleObservation:
    """Hub and visible front end (px), the unit shaft direction hub → front (px), the RMS
    distance of the profile centres from the fitted line (px) and the shaft's mean contrast."""

    hub_px: np.ndarray
    front_px: np.ndarray
    direction: np.ndarray
    line_rms_px: float
    contrast: float


def _sample(image: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bilinear samples of `image` at (x, y) points (..., 2)."""
    pts = np.asarray(points, np.float32)
    flat = pts.reshape(1, -1, 2)
    values = cv2.remap(image, flat[..., 0], flat[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return values.reshape(pts.shape[:-1]).astype(np.float64)


def _centre(profile: np.ndarray, offsets: np.ndarray, dark: bool, core_px: float) -> float | None:
    """Sub-pixel shaft centre in one cross profile: the centroid of the shaft's contrast over a
    quadratic background fitted outside ±`core_px` (so the skin's shading and a vein's shadow
    under the needle do not pull it), or None when there is no clear shaft."""
    signal = -profile if dark else profile
    outside = np.abs(offsets) > core_px
    background = np.polyval(np.polyfit(offsets[outside], signal[outside], 2), offsets)
    rest = signal - background
    noise = np.std(rest[outside]) + 1e-12
    inside = ~outside
    k = int(np.argmax(np.where(inside, rest, -np.inf)))
    if rest[k] < 4 * noise:
        return None
    window = inside & (np.abs(offsets - offsets[k]) <= core_px)
    weights = np.clip(rest[window], 0.0, None)
    return float((weights * offsets[window]).sum() / weights.sum())


def measure_needle(image: np.ndarray, hub_px: np.ndarray, front_px: np.ndarray, dark: bool = True,
                   half_width_px: float = 8.0, core_px: float = 3.0, step_px: float = 0.25,
                   stations: tuple[float, float] = (0.15, 0.85)) -> NeedleObservation | None:
    """Measure the shaft predicted to run from `hub_px` to `front_px` (px); None if it is not there.
    The line is fitted to cross profiles (±`half_width_px`, shaft within ±`core_px` of the
    prediction) between the fractions `stations` of the way from hub to front (keep them short of
    an entry point, where the skin hides part of the shaft)."""
    img = np.asarray(image, np.float32)
    hub, front = np.asarray(hub_px, float), np.asarray(front_px, float)
    length = float(np.linalg.norm(front - hub))
    if length < 4.0:
        return None
    u = (front - hub) / length
    w = np.array([-u[1], u[0]])
    offsets = np.arange(-half_width_px, half_width_px + 1e-9, step_px)
    stations = np.linspace(stations[0], stations[1], 12) * length
    centres = []
    for s in stations:
        profile = _sample(img, hub + s * u + offsets[:, None] * w)
        c = _centre(profile, offsets, dark, core_px)
        if c is not None:
            centres.append(hub + s * u + c * w)
    if len(centres) < 4:
        return None
    points = np.asarray(centres)
    vx, vy, x0, y0 = cv2.fitLine(points.astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01).ravel()
    direction = np.array([vx, vy], float)
    if direction @ u < 0:
        direction = -direction
    normal = np.array([-direction[1], direction[0]])
    anchor = np.array([x0, y0], float)
    rms = float(np.sqrt(np.mean(((points - anchor) @ normal) ** 2)))
    # Contrast along the refined line: centre minus the mean of both sides, from before the hub to past the front.
    start = anchor + ((hub - anchor) @ direction - 12.0) * direction
    s = np.arange(0.0, length + 24.0, step_px)
    line = start + s[:, None] * direction
    centre = _sample(img, line)
    side = 0.5 * (_sample(img, line + (core_px + 2.0) * normal) + _sample(img, line - (core_px + 2.0) * normal))
    contrast = (side - centre) if dark else (centre - side)
    contrast = np.convolve(contrast, np.ones(3) / 3, mode="same")
    shaft = contrast[(s > 12.0 + 0.2 * length) & (s < 12.0 + 0.8 * length)]
    level = float(np.median(shaft)) if shaft.size else 0.0
    if level <= 0:
        return None
    on = contrast > 0.5 * level
    inside = np.flatnonzero(on)
    if inside.size < 2:
        return None
    middle = int(np.argmin(np.abs(s - (12.0 + 0.5 * length))))
    first, last = middle, middle
    while first > 0 and on[first - 1]:
        first -= 1
    while last < len(on) - 1 and on[last + 1]:
        last += 1

    def crossing(i: int, j: int) -> float:  # linear interpolation between an off sample i and an on sample j
        ci, cj = contrast[i] - 0.5 * level, contrast[j] - 0.5 * level
        return float(s[i] + (s[j] - s[i]) * (-ci) / (cj - ci)) if cj != ci else float(s[j])

    s_hub = crossing(first - 1, first) if first > 0 else float(s[0])
    s_front = crossing(last + 1, last) if last < len(s) - 1 else float(s[-1])
    return NeedleObservation(start + s_hub * direction, start + s_front * direction, direction, rms, level)

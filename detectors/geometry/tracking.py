"""Frame-to-frame tracking (paper 2): pyramidal Lucas-Kanade optical flow, refined by normalized
cross-correlation template matching constrained to a window around the flow prediction."""
from __future__ import annotations

import cv2
import numpy as np

from .needle import NeedleDetection

_LK_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, 0.01)


def _as_uint8(frame: np.ndarray) -> np.ndarray:
    image = np.asarray(frame)
    if image.ndim != 2:
        raise ValueError(f"frame must be a 2D grayscale image, got shape {image.shape}")
    if image.dtype == np.uint8:
        return image
    if np.issubdtype(image.dtype, np.floating):
        return np.clip(np.round(image * 255.0), 0, 255).astype(np.uint8)
    raise ValueError(f"frame must be uint8 or float in [0, 1], got {image.dtype}")


def _lk(previous: np.ndarray, current: np.ndarray, points: np.ndarray, window_px: int, levels: int) -> tuple[np.ndarray, np.ndarray]:
    moved, status, _ = cv2.calcOpticalFlowPyrLK(
        previous, current, points.astype(np.float32).reshape(-1, 1, 2), None,
        winSize=(window_px, window_px), maxLevel=levels, criteria=_LK_CRITERIA,
    )
    return moved.reshape(-1, 2).astype(np.float64), status.ravel().astype(bool)


class PointTracker:
    """Track one image point (a needle tip, a chosen cannulation site).

    Each update predicts the point by LK flow from the previous frame, then searches for the template
    taken around the point in the first frame by ``cv2.matchTemplate`` (TM_CCOEFF_NORMED) within
    ``search_radius_px`` of the prediction; the correlation peak is refined to sub-pixel by a parabola.
    ``score`` is the last peak correlation.
    """

    def __init__(self, frame: np.ndarray, point_xy: tuple[float, float], template_radius_px: int = 8,
                 search_radius_px: int = 4, flow_window_px: int = 21, pyramid_levels: int = 3) -> None:
        if template_radius_px < 2 or search_radius_px < 1:
            raise ValueError("template_radius_px must be >= 2 and search_radius_px >= 1")
        self._previous = _as_uint8(frame)
        self.point = np.asarray(point_xy, np.float64)
        self._radius = int(template_radius_px)
        self._search = int(search_radius_px)
        self._window = int(flow_window_px)
        self._levels = int(pyramid_levels)
        self._template = cv2.getRectSubPix(self._previous.astype(np.float32), (2 * self._radius + 1,) * 2,
                                           tuple(self.point))
        self.score = 1.0

    def update(self, frame: np.ndarray) -> np.ndarray:
        """New point position (x, y) in px."""
        current = _as_uint8(frame)
        moved, ok = _lk(self._previous, current, self.point[None], self._window, self._levels)
        predicted = moved[0] if ok[0] else self.point
        size = 2 * (self._radius + self._search) + 1
        patch = cv2.getRectSubPix(current.astype(np.float32), (size, size), tuple(predicted))
        scores = cv2.matchTemplate(patch, self._template, cv2.TM_CCOEFF_NORMED)
        py, px = np.unravel_index(int(np.argmax(scores)), scores.shape)

        def offset(values: np.ndarray, i: int) -> float:
            if i == 0 or i == len(values) - 1:
                return 0.0
            denominator = values[i - 1] - 2 * values[i] + values[i + 1]
            return 0.0 if denominator >= 0 else float(np.clip(0.5 * (values[i - 1] - values[i + 1]) / denominator, -0.5, 0.5))

        dx = offset(scores[py, :], px)
        dy = offset(scores[:, px], py)
        self.point = predicted + np.array([px + dx - self._search, py + dy - self._search])
        self.score = float(scores[py, px])
        self._previous = current
        return self.point.copy()


class NeedleTracker:
    """Track a detected needle: LK flow of points along the shaft (refit as a line) plus a
    :class:`PointTracker` on the tip. ``update`` returns the tip (x, y) and the shaft direction angle."""

    def __init__(self, frame: np.ndarray, detection: NeedleDetection, shaft_points: int = 12,
                 template_radius_px: int = 8, search_radius_px: int = 4) -> None:
        if shaft_points < 2:
            raise ValueError(f"shaft_points must be >= 2, got {shaft_points}")
        self._previous = _as_uint8(frame)
        tip, base = np.asarray(detection.tip_xy), np.asarray(detection.base_xy)
        # Sample the shaft away from its two ends (the tip is tracked on its own).
        fractions = np.linspace(0.1, 0.85, shaft_points)
        self._shaft = base + fractions[:, None] * (tip - base)
        self._tip = PointTracker(frame, detection.tip_xy, template_radius_px, search_radius_px)
        direction = tip - base
        self.angle_rad = float(np.arctan2(direction[1], direction[0]))

    def update(self, frame: np.ndarray) -> tuple[np.ndarray, float]:
        """``(tip_xy, angle_rad)``: the new tip and the base→tip direction of the shaft (image axes)."""
        current = _as_uint8(frame)
        moved, ok = _lk(self._previous, current, self._shaft, 21, 3)
        tip = self._tip.update(current)
        if ok.sum() >= 2:
            vx, vy, x0, y0 = cv2.fitLine(moved[ok].astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01).ravel()
            direction = np.array([vx, vy], np.float64)
            if direction @ np.array([np.cos(self.angle_rad), np.sin(self.angle_rad)]) < 0:
                direction = -direction
            self.angle_rad = float(np.arctan2(direction[1], direction[0]))
            # Keep the shaft samples on the refitted line (flow along a uniform shaft is ill-posed).
            anchor = np.array([x0, y0], np.float64)
            self._shaft = anchor + ((moved - anchor) @ direction)[:, None] * direction
        self._previous = current
        return tip, self.angle_rad

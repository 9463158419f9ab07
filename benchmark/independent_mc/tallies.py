"""Score accumulators for `walk.walk`: totals per channel, lateral profiles, and TOF phasors."""
from __future__ import annotations

import numpy as np


class TotalTally:
    """Σ score per channel."""

    def __init__(self, channels: int = 1):
        self.total = np.zeros(channels)

    def add(self, x_mm, channel, score, path_mm, optical_path_mm) -> None:
        self.total += np.bincount(channel, weights=score, minlength=len(self.total))[:len(self.total)]


class LateralTally:
    """Σ score per channel in bins of |x − x_centre| (edges in mm)."""

    def __init__(self, edges_mm: np.ndarray, x_centre_mm: float = 0.0, channels: int = 1):
        self.edges = np.asarray(edges_mm, float)
        self.centre = float(x_centre_mm)
        self.sums = np.zeros((channels, len(self.edges) - 1))

    def add(self, x_mm, channel, score, path_mm, optical_path_mm) -> None:
        b = np.searchsorted(self.edges, np.abs(x_mm - self.centre), side="right") - 1
        ok = (b >= 0) & (b < self.sums.shape[1])
        flat = channel[ok] * self.sums.shape[1] + b[ok]
        self.sums += np.bincount(flat, weights=score[ok], minlength=self.sums.size).reshape(self.sums.shape)


class PhasorTally:
    """Σ w, Σ w cos(kL), Σ w sin(kL), Σ w L and Σ w ℓ over channel 0, with L the optical path (mm)
    inside the tissue, ℓ the geometric one, and k (rad/mm of optical path) the modulation wavenumber."""

    def __init__(self, k_rad_per_mm: float):
        self.k = float(k_rad_per_mm)
        self.dc = self.re = self.im = self.optical = self.geometric = 0.0

    def add(self, x_mm, channel, score, path_mm, optical_path_mm) -> None:
        w = np.where(channel == 0, score, 0.0)
        phase = self.k * optical_path_mm
        self.dc += float(w.sum())
        self.re += float(np.sum(w * np.cos(phase)))
        self.im += float(np.sum(w * np.sin(phase)))
        self.optical += float(np.sum(w * optical_path_mm))
        self.geometric += float(np.sum(w * path_mm))

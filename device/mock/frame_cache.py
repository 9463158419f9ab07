"""Noisy frames computed once per identical exposure: the same scene state, needle pose, settings,
noise seed and frame number always give the same frame, so runs that share a prefix (a fault
campaign with one noise seed) reuse those frames instead of re-drawing them."""
from __future__ import annotations

from collections import OrderedDict
from typing import Hashable

import numpy as np

__all__ = ["FrameCache"]


class FrameCache:
    """A bounded least-recently-used map key → (DN image, saturated fraction)."""

    def __init__(self, max_frames: int = 4000) -> None:
        if max_frames < 1:
            raise ValueError(f"max_frames: must be >= 1, got {max_frames}")
        self.max_frames = max_frames
        self._frames: OrderedDict[Hashable, tuple[np.ndarray, float]] = OrderedDict()
        self.hits = self.misses = 0

    def get(self, key: Hashable) -> tuple[np.ndarray, float] | None:
        frame = self._frames.get(key)
        if frame is None:
            self.misses += 1
            return None
        self.hits += 1
        self._frames.move_to_end(key)
        return frame

    def put(self, key: Hashable, dn: np.ndarray, saturated_fraction: float) -> None:
        dn.setflags(write=False)
        self._frames[key] = (dn, saturated_fraction)
        self._frames.move_to_end(key)
        while len(self._frames) > self.max_frames:
            self._frames.popitem(last=False)

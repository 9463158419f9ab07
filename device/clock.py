"""Simulated time (seconds): the device layer's only clock, so procedures run without real sleeps.

Devices advance the clock by what an operation takes (exposure, readout, a move) and schedule
events (a fault striking, a watchdog expiring); `advance` runs the events that fall inside the
step in time order, with `now` set to each event's time while it runs.
"""
from __future__ import annotations

import heapq
import itertools
from typing import Callable

__all__ = ["SimClock"]


class SimClock:
    """A discrete-event clock starting at `start_s`."""

    def __init__(self, start_s: float = 0.0) -> None:
        self.now = float(start_s)
        self._events: list[tuple[float, int, Callable[[], None]]] = []
        self._order = itertools.count()
        self._cancelled: set[int] = set()

    def schedule(self, at_s: float, action: Callable[[], None]) -> int:
        """Run `action` when the clock reaches `at_s` (now if already past); returns a handle."""
        handle = next(self._order)
        heapq.heappush(self._events, (max(float(at_s), self.now), handle, action))
        return handle

    def cancel(self, handle: int) -> None:
        """Forget a scheduled event (no effect if it already ran)."""
        self._cancelled.add(handle)

    def advance(self, dt_s: float) -> None:
        """Move time forward by `dt_s` >= 0 s, running the events that fall due."""
        if not dt_s >= 0:
            raise ValueError(f"dt_s: time only moves forward (>= 0 s), got {dt_s}")
        self.advance_to(self.now + dt_s)

    def advance_to(self, t_s: float) -> None:
        """Move time forward to `t_s` (no-op if already there), running due events in order."""
        while self._events and self._events[0][0] <= t_s:
            at, handle, action = heapq.heappop(self._events)
            if handle in self._cancelled:
                self._cancelled.discard(handle)
                continue
            self.now = max(self.now, at)
            action()
        self.now = max(self.now, float(t_s))

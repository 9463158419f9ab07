"""A heartbeat watchdog on the simulated clock: expiry runs every registered fail-safe once."""
from __future__ import annotations

from typing import Callable

from device.clock import SimClock

__all__ = ["MockWatchdog"]


class MockWatchdog:
    """Expires `timeout_s` after the last `kick` (armed from construction)."""

    def __init__(self, clock: SimClock, timeout_s: float) -> None:
        if not timeout_s > 0:
            raise ValueError(f"timeout_s: must be > 0 s, got {timeout_s}")
        self.clock = clock
        self.timeout_s = float(timeout_s)
        self._actions: list[Callable[[], None]] = []
        self._expired_at: float | None = None
        self._handle: int | None = None
        self.kick()

    def kick(self) -> None:
        if self._expired_at is not None:
            return  # after an expiry only `rearm` restarts supervision
        if self._handle is not None:
            self.clock.cancel(self._handle)
        self._handle = self.clock.schedule(self.clock.now + self.timeout_s, self._expire)

    def _expire(self) -> None:
        self._expired_at = self.clock.now
        self._handle = None
        for action in self._actions:
            action()

    def expired(self) -> bool:
        return self._expired_at is not None

    def on_expire(self, action: Callable[[], None]) -> None:
        self._actions.append(action)

    def rearm(self) -> None:
        self._expired_at = None
        self.kick()

"""A mock motorised polariser mount in front of the cameras (rotating takes simulated time)."""
from __future__ import annotations

from device.clock import SimClock
from device.config import PolarizerSettings

from .link import Link

__all__ = ["MockPolarizer"]


class MockPolarizer:
    """Implements `device.hal.Polarizer`; the angle is the scene's polariser reference (deg)."""

    def __init__(self, clock: SimClock, settings: PolarizerSettings, initial_deg: float) -> None:
        self.clock = clock
        self.settings = settings
        self.link = Link("polarizer")
        self._angle = float(initial_deg)

    def open(self) -> None:
        self.link.open()

    def close(self) -> None:
        self.link.close()

    def set_angle(self, angle_deg: float) -> None:
        self.link.require()
        if not 0.0 <= angle_deg < 180.0:
            raise ValueError(f"angle_deg: must be in [0, 180) deg, got {angle_deg:g}")
        turn = abs(angle_deg - self._angle)
        self.clock.advance(min(turn, 180.0 - turn) / self.settings.speed_deg_s)
        self._angle = float(angle_deg)

    def angle_deg(self) -> float:
        self.link.require()
        return self._angle

    def true_angle_deg(self) -> float:
        """Truth (no link needed)."""
        return self._angle

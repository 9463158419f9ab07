"""Connection state shared by the mock devices: a `disconnect` fault makes every call raise
`DeviceDisconnected` until the link comes back and the host calls `open()` again."""
from __future__ import annotations

from device.hal import DeviceDisconnected

__all__ = ["Link"]


class Link:
    """Whether a mock device is reachable and opened."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.cut = False  # a disconnect fault holds
        self.opened = False

    def open(self) -> None:
        if self.cut:
            raise DeviceDisconnected(self.name, "no answer on the link")
        self.opened = True

    def close(self) -> None:
        self.opened = False

    def require(self) -> None:
        """Raise unless the device is reachable and opened."""
        if self.cut:
            raise DeviceDisconnected(self.name, "link lost")
        if not self.opened:
            raise DeviceDisconnected(self.name, "not opened (call open())")

    def lose(self) -> None:
        self.cut = True
        self.opened = False

    def restore(self) -> None:
        self.cut = False

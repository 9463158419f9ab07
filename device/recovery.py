"""Device calls shared by the procedures (`procedure.VenipunctureProcedure`-style classes with a
`clock`, `settings.cycle_s`, a `safety` monitor and a `_kick` that feeds the watchdog): waiting in
control cycles and calling a device through lost links."""
from __future__ import annotations

from typing import Any

from .hal import DeviceDisconnected


class ProcedureFailure(Exception):
    """The procedure cannot go on for a reason that is not a safety condition (no vein, no site
    within reach, no flashback, no light)."""


class RecoveringCalls:
    """`_wait` and `_call` for a procedure class (see the module docstring)."""

    def _wait(self, seconds: float) -> None:
        """Let time pass in control cycles, feeding the watchdog."""
        end = self.clock.now + seconds
        while self.clock.now < end - 1e-12:
            self._kick()
            self.clock.advance(min(self.settings.cycle_s, end - self.clock.now))

    # -- device calls with recovery ------------------------------------------------------------------
    def _call(self, device: Any, name: str, method: str, *args: Any, retry: bool = True) -> Any:
        """`device.method(*args)`, reconnecting through a lost link for up to the recovery limit
        (with `retry` False a lost link is reported and re-raised, for commands that must be
        re-checked before they are sent again)."""
        while True:
            self._kick()
            try:
                result = getattr(device, method)(*args)
            except DeviceDisconnected as err:
                self.safety.report("device_disconnected", {"device": name, "error": str(err)})
                if not retry:
                    raise
                self._wait(self.settings.cycle_s)
                try:
                    device.open()
                except DeviceDisconnected:
                    pass
                continue
            self.safety.clear("device_disconnected")
            return result

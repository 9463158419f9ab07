"""A mock constant-current LED driver with a thermal model and over-temperature protection.

One channel per LED array of the scene; every diode of a channel carries the channel current I.
Junction temperature T_j = T_heatsink + R_th · V_f · I (SMC870: R_th 190 K/W, V_f 1.45 V); the
heatsink sits at ambient plus every cooling fault's rise, approached with the heatsink time
constant. Output (mW/sr per diode) = I · k · (1 + α (T_j − 25 °C)). When the hottest junction
reaches the thermal limit the driver switches every output off and latches the fault; the
watchdog's fail-safe also switches them off.
"""
from __future__ import annotations

import math

import numpy as np

from device.clock import SimClock
from device.config import LedSettings
from device.hal import DeviceHalted

from .link import Link

__all__ = ["MockLedDriver"]

_REFERENCE_C = 25.0


class MockLedDriver:
    """Implements `device.hal.LedDriver` on the simulated clock."""

    def __init__(self, clock: SimClock, settings: LedSettings, channels: tuple[str, ...],
                 scene_intensity_mW_sr: tuple[float, ...]) -> None:
        self.clock = clock
        self.settings = settings
        self.channels = tuple(channels)
        self.link = Link("leds")
        self._scene_intensity = np.asarray(scene_intensity_mW_sr, float)
        self._current = {c: 0.0 for c in self.channels}
        self._enabled = False
        self._tripped_at: float | None = None
        self._rises: list[tuple[float, float]] = []  # (time, °C) heatsink rises
        self._trip_handle: int | None = None

    # -- link -------------------------------------------------------------------------------------
    def open(self) -> None:
        self.link.open()

    def close(self) -> None:
        self.link.close()

    # -- settings ---------------------------------------------------------------------------------
    def _channel(self, channel: str) -> str:
        if channel not in self._current:
            raise ValueError(f"channel: must be one of {list(self.channels)}, got {channel!r}")
        return channel

    def set_current(self, channel: str, current_mA: float) -> None:
        self.link.require()
        limit = self.settings.max_current_mA
        if not 0.0 <= current_mA <= limit:
            raise ValueError(f"current_mA: must be in [0, {limit:g}] mA, got {current_mA:g}")
        self._current[self._channel(channel)] = float(current_mA)
        self._reschedule()

    def current_mA(self, channel: str) -> float:
        self.link.require()
        return self._current[self._channel(channel)]

    def max_current_mA(self) -> float:
        return self.settings.max_current_mA

    def set_enabled(self, enabled: bool) -> None:
        self.link.require()
        if enabled and self._tripped_at is not None:
            raise DeviceHalted("leds", "over-temperature protection latched; clear_fault() after cooling")
        self._enabled = bool(enabled)
        self._reschedule()

    def enabled(self) -> bool:
        self.link.require()
        return self._enabled

    def outputs_on(self) -> bool:
        """Truth (no link needed): whether any diode emits now."""
        return self._enabled and self._tripped_at is None and any(v > 0 for v in self._current.values())

    # -- thermal model ----------------------------------------------------------------------------
    def heatsink_c(self, t_s: float | None = None) -> float:
        t = self.clock.now if t_s is None else t_s
        tau = self.settings.heatsink_time_constant_s
        return self.settings.ambient_c + sum(rise * (1.0 - math.exp(-max(t - t0, 0.0) / tau))
                                             for t0, rise in self._rises if t >= t0)

    def _self_heating_c(self) -> float:
        if not self.outputs_on():
            return 0.0
        hottest = max(self._current.values())
        return self.settings.thermal_resistance_k_w * self.settings.forward_voltage_v * hottest * 1e-3

    def temperature_c(self) -> float:
        self.link.require()
        return self.junction_c()

    def junction_c(self, t_s: float | None = None) -> float:
        """Truth: the hottest junction temperature (°C) at `t_s` (default now)."""
        return self.heatsink_c(t_s) + self._self_heating_c()

    def thermal_limit_c(self) -> float:
        return self.settings.thermal_limit_c

    def over_temperature(self) -> bool:
        self.link.require()
        return self._tripped_at is not None

    def tripped_at_s(self) -> float | None:
        """Truth: when the protection tripped (None: not tripped)."""
        return self._tripped_at

    def clear_fault(self) -> None:
        self.link.require()
        if self.junction_c() >= self.settings.thermal_limit_c:
            raise DeviceHalted("leds", f"still at {self.junction_c():.1f} °C, above the {self.settings.thermal_limit_c:g} °C limit")
        self._tripped_at = None

    def _reschedule(self) -> None:
        """Schedule the trip for when the junction, with the present drive, reaches the limit."""
        if self._trip_handle is not None:
            self.clock.cancel(self._trip_handle)
            self._trip_handle = None
        if not self.outputs_on():
            return
        limit, now = self.settings.thermal_limit_c, self.clock.now
        if self.junction_c(now) >= limit:
            self._trip()
            return
        horizon = now + 20 * self.settings.heatsink_time_constant_s
        if self.junction_c(horizon) < limit:
            return
        lo, hi = now, horizon
        while hi - lo > 1e-6:  # the heatsink only warms, so the junction temperature is monotone
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.junction_c(mid) < limit else (lo, mid)
        self._trip_handle = self.clock.schedule(hi, self._trip)

    def _trip(self) -> None:
        self._trip_handle = None
        if self._tripped_at is None and self.outputs_on():
            self._tripped_at = self.clock.now

    # -- faults and fail-safe ----------------------------------------------------------------------
    def warm_heatsink(self, rise_c: float) -> None:
        """A cooling failure from now on: the heatsink heads `rise_c` °C warmer."""
        self._rises.append((self.clock.now, float(rise_c)))
        self._reschedule()

    def fail_safe(self) -> None:
        """Watchdog expiry: outputs off (hardware, regardless of the link)."""
        self._enabled = False
        self._reschedule()

    # -- optics -----------------------------------------------------------------------------------
    def radiant_intensity_mW_sr(self, channel: str) -> float:
        self.link.require()
        return float(self.intensities_mW_sr()[self.channels.index(self._channel(channel))])

    def intensities_mW_sr(self) -> np.ndarray:
        """Truth: on-axis radiant intensity of one diode of each channel now (mW/sr)."""
        if not self.outputs_on():
            return np.zeros(len(self.channels))
        currents = np.array([self._current[c] for c in self.channels])
        junction = self.heatsink_c() + self.settings.thermal_resistance_k_w * self.settings.forward_voltage_v * currents * 1e-3
        derate = np.clip(1.0 + self.settings.tempco_per_k * (junction - _REFERENCE_C), 0.0, None)
        return currents * self.settings.mW_sr_per_mA * derate

    def channel_scale(self) -> np.ndarray:
        """Truth: each channel's intensity relative to the scene's LED intensity (what to render)."""
        return self.intensities_mW_sr() / self._scene_intensity

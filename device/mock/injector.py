"""Applies scheduled faults to the mock devices at their simulated times and records them.

Device names: `stereo` (the rig's trigger; for saturation both cameras), a camera's name (e.g.
`stereo_left`), `leds`, `polarizer`, `robot`, `watchdog`-less; `patient` for arm moves; for paper
1's rig `swir_tof` (its trigger and its stored registration), `swir` and `tof`.
"""
from __future__ import annotations

from typing import Any

from device.clock import SimClock
from device.faults import FaultRecord

__all__ = ["FaultInjector"]


class FaultInjector:
    """Schedules every fault on the clock; `records` tell when each struck and cleared."""

    def __init__(self, clock: SimClock, devices: dict[str, Any], world, faults: list[Any]) -> None:
        self.clock = clock
        self.devices = devices
        self.world = world
        self.records = [FaultRecord(f) for f in faults]
        for record in self.records:
            self._target(record.fault)  # unknown devices are refused before the run starts
            clock.schedule(record.fault.at_s, lambda r=record: self._strike(r))

    def _target(self, fault: Any) -> Any:
        if fault.kind == "arm_move":
            return self.world
        device = self.devices.get(fault.device)
        if device is None:
            raise ValueError(f"faults ({fault.kind} at {fault.at_s:g} s).device: must be one of {sorted(self.devices)}, "
                             f"got {fault.device!r}")
        needs = {"frame_drop": "faults", "camera_timeout": "faults", "saturated_exposure": "faults",
                 "encoder_slip": "slip", "led_over_temperature": "warm_heatsink", "disconnect": "link",
                 "timing_skew": "set_integration_time", "tof_multipath": "set_integration_time",
                 "stale_calibration": "make_stale"}[fault.kind]
        if not hasattr(device, needs):
            raise ValueError(f"faults ({fault.kind} at {fault.at_s:g} s).device: {fault.device!r} cannot take a {fault.kind} fault")
        return device

    def _clear_later(self, record: FaultRecord, duration_s: float | None, undo=None) -> None:
        if duration_s is None:
            return

        def clear() -> None:
            if undo is not None:
                undo()
            record.cleared_s = self.clock.now

        self.clock.schedule(self.clock.now + duration_s, clear)

    def _strike(self, record: FaultRecord) -> None:
        fault, now = record.fault, self.clock.now
        record.struck_s = now
        target = self._target(fault)
        kind = fault.kind
        if kind == "frame_drop":
            target.faults.drops += fault.frames
            record.notes.append(f"{fault.frames} frame(s) of {fault.device} will be lost")
        elif kind == "camera_timeout":
            target.faults.timeout_until = max(target.faults.timeout_until, now + fault.duration_s)
            self._clear_later(record, fault.duration_s)
        elif kind == "saturated_exposure":
            cameras = [target.left, target.right] if hasattr(target, "left") else [target]
            for camera in cameras:
                camera.faults.saturate_until = max(camera.faults.saturate_until, now + fault.duration_s)
            self._clear_later(record, fault.duration_s)
        elif kind == "disconnect":
            target.link.lose()
            self._clear_later(record, fault.duration_s, target.link.restore)
        elif kind == "encoder_slip":
            target.slip(fault.axis, fault.amount)
        elif kind == "led_over_temperature":
            target.warm_heatsink(fault.rise_c)
        elif kind == "arm_move":
            target.move_arm(fault.offset_mm)
        elif kind == "timing_skew":
            target.faults.skew_until = max(target.faults.skew_until, now + fault.duration_s)
            target.faults.skew_s = fault.skew_s
            target.faults.skew_offset_mm = fault.offset_mm
            self._clear_later(record, fault.duration_s)
        elif kind == "tof_multipath":
            target.faults.multipath_until = max(target.faults.multipath_until, now + fault.duration_s)
            self._clear_later(record, fault.duration_s)
        elif kind == "stale_calibration":
            target.make_stale(fault.shift_px, fault.rotation_deg)
            record.notes.append(f"the stored registration is off by {list(fault.shift_px)} px, {fault.rotation_deg:g} deg")

    def finish(self, end_s: float) -> None:
        """Close the records at the end of a run: frame drops clear when their frames were lost."""
        for record in self.records:
            fault = record.fault
            if fault.kind == "frame_drop" and record.struck_s is not None:
                device = self.devices[fault.device]
                lost = [t for t in device.faults.dropped_log if t >= record.struck_s]
                if len(lost) >= fault.frames:
                    record.cleared_s = lost[fault.frames - 1]
                if device.faults.drops == 0 and record.cleared_s is None and lost:
                    record.cleared_s = lost[-1]
            if fault.kind == "led_over_temperature" and record.struck_s is not None:
                tripped = self.devices[fault.device].tripped_at_s()
                record.notes.append(f"thermal protection tripped at {tripped:.3f} s" if tripped is not None
                                    else f"junction stayed below the limit until {end_s:.3f} s")

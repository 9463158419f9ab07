"""A stereo rig that plays back a recording (`RecordingStereoRig`) grab by grab.

Each `grab` returns the next recorded pair (or raises the recorded timeout / disconnect) and
advances the clock by the time the recorded grab took, so a deterministic procedure replays the
recorded run exactly. Camera settings are accepted and remembered (the frames carry the settings
they were recorded with).
"""
from __future__ import annotations

import json
from pathlib import Path

import cv2

from device.hal import DeviceDisconnected, DeviceError, DeviceTimeout, Frame, StereoFrames, TriggerMode

from .recorder import RECORDING_FILE, calibration_from_dict

__all__ = ["ReplayCamera", "ReplayStereoRig"]


class ReplayCamera:
    """One side of a replayed rig (grab through the rig: the recording holds synchronised pairs)."""

    def __init__(self, name: str, side: str, rig: "ReplayStereoRig") -> None:
        self.name = name
        self.side = side
        self._rig = rig
        self.exposure_s = None
        self.gain = None
        self.roi = None
        self.trigger: TriggerMode = "software"

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def _recorded(self, key: str) -> list:
        return [e[self.side][key] for e in self._rig.entries if e["kind"] == "pair"]

    def exposure_range_s(self) -> tuple[float, float]:
        values = self._recorded("exposure_s")
        return (min(values), max(values)) if values else (0.0, 0.0)

    def gain_range(self) -> tuple[float, float]:
        values = self._recorded("gain")
        return (min(values), max(values)) if values else (1.0, 1.0)

    def set_exposure(self, exposure_s: float) -> None:
        self.exposure_s = float(exposure_s)

    def set_gain(self, gain: float) -> None:
        self.gain = float(gain)

    def set_roi(self, roi_px: tuple[int, int, int, int]) -> None:
        self.roi = tuple(roi_px)

    def set_trigger(self, mode: TriggerMode) -> None:
        self.trigger = mode

    def temperature_c(self) -> float:
        values = self._recorded("temperature_c")
        return values[-1] if values else float("nan")

    def grab(self, timeout_s: float) -> Frame:
        raise DeviceError(self.name, "a replayed rig holds synchronised pairs; grab through the rig")


class ReplayStereoRig:
    """Implements `device.hal.StereoRig` from a recording folder."""

    def __init__(self, clock, folder: str | Path) -> None:
        self.clock = clock
        self.folder = Path(folder)
        path = self.folder / RECORDING_FILE
        if not path.is_file():
            raise ValueError(f"stereo.dataset: no {RECORDING_FILE} in {str(self.folder)!r}")
        data = json.loads(path.read_text(encoding="utf-8"))
        self._calibration = calibration_from_dict(data["calibration"])
        self.entries = data["entries"]
        self.position = 0
        self.left = ReplayCamera(data["cameras"][0], "left", self)
        self.right = ReplayCamera(data["cameras"][1], "right", self)

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def calibration(self):
        return self._calibration

    def _frame(self, entry: dict, start_s: float) -> Frame:
        image = cv2.imread(str(self.folder / entry["file"]), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise DeviceError("stereo", f"recorded frame {entry['file']} is missing")
        return Frame(image, start_s + entry["timestamp_offset_s"], entry["frame_id"], entry["exposure_s"], entry["gain"],
                     tuple(entry["roi_px"]), entry["temperature_c"], entry["saturated_fraction"], entry["max_dn"],
                     entry["metadata"])

    def grab(self, timeout_s: float) -> StereoFrames:
        if self.position >= len(self.entries):
            self.clock.advance(timeout_s)
            raise DeviceTimeout("stereo", f"the recording has no more frames ({len(self.entries)} grabs recorded)")
        entry = self.entries[self.position]
        self.position += 1
        start = self.clock.now
        self.clock.advance(entry["waited_s"])
        if entry["kind"] == "timeout":
            raise DeviceTimeout(entry["device"], entry["message"])
        if entry["kind"] == "disconnected":
            raise DeviceDisconnected(entry["device"], entry["message"])
        return StereoFrames(self._frame(entry["left"], start), self._frame(entry["right"], start))

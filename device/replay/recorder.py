"""Records every stereo grab of a rig (frames as 16-bit PNG, timing, settings, errors) so that
`ReplayStereoRig` can play the same sequence back in place of the cameras."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from device.hal import DeviceDisconnected, DeviceTimeout, Frame, StereoCalibration, StereoFrames
from render.io import write_json, write_png

__all__ = ["RecordingStereoRig", "calibration_to_dict", "calibration_from_dict", "RECORDING_FILE"]

RECORDING_FILE = "recording.json"
_CALIBRATION_FIELDS = ("left_matrix", "left_dist", "right_matrix", "right_dist", "rotation", "translation_mm",
                       "left_rotation", "left_translation_mm")


def calibration_to_dict(calibration: StereoCalibration) -> dict[str, Any]:
    data = {name: np.asarray(getattr(calibration, name)).tolist() for name in _CALIBRATION_FIELDS}
    data["image_size_px"] = list(calibration.image_size_px)
    return data


def calibration_from_dict(data: dict[str, Any]) -> StereoCalibration:
    missing = set(_CALIBRATION_FIELDS) - set(data)
    if missing:
        raise ValueError(f"calibration: missing fields {sorted(missing)}")
    return StereoCalibration(*(np.asarray(data[name], float) for name in _CALIBRATION_FIELDS),
                             tuple(int(v) for v in data["image_size_px"]))


def _frame_entry(frame: Frame, file: str, before_s: float) -> dict[str, Any]:
    return {"file": file, "timestamp_offset_s": frame.timestamp_s - before_s, "frame_id": frame.frame_id,
            "exposure_s": frame.exposure_s, "gain": frame.gain, "roi_px": list(frame.roi_px),
            "temperature_c": frame.temperature_c, "saturated_fraction": frame.saturated_fraction,
            "max_dn": frame.max_dn, "metadata": frame.metadata}


class RecordingStereoRig:
    """Wraps a `StereoRig`: passes every call through and records grabs; `save()` writes the folder."""

    def __init__(self, rig: Any, folder: str | Path, clock) -> None:
        self.rig = rig
        self.folder = Path(folder)
        self.clock = clock
        self.left, self.right = rig.left, rig.right
        self.entries: list[dict[str, Any]] = []
        self._calibration: StereoCalibration | None = None

    def open(self) -> None:
        self.rig.open()

    def close(self) -> None:
        self.rig.close()

    def calibration(self) -> StereoCalibration:
        self._calibration = self.rig.calibration()
        return self._calibration

    def grab(self, timeout_s: float) -> StereoFrames:
        before = self.clock.now
        try:
            frames = self.rig.grab(timeout_s)
        except DeviceTimeout as err:
            self.entries.append({"kind": "timeout", "waited_s": self.clock.now - before, "device": err.device,
                                 "message": str(err)})
            raise
        except DeviceDisconnected as err:
            self.entries.append({"kind": "disconnected", "waited_s": self.clock.now - before, "device": err.device,
                                 "message": str(err)})
            raise
        index = len(self.entries)
        self.folder.mkdir(parents=True, exist_ok=True)
        names = {}
        for side, frame in (("left", frames.left), ("right", frames.right)):
            names[side] = f"{index:05d}_{side}.png"
            write_png(self.folder / names[side], frame.image_dn)
        self.entries.append({"kind": "pair", "waited_s": self.clock.now - before,
                             "left": _frame_entry(frames.left, names["left"], before),
                             "right": _frame_entry(frames.right, names["right"], before)})
        return frames

    def save(self) -> Path:
        """Write `recording.json` (calibration, camera names, entries) and return its path."""
        self.folder.mkdir(parents=True, exist_ok=True)
        calibration = self._calibration or self.rig.calibration()
        path = self.folder / RECORDING_FILE
        write_json(path, {"calibration": calibration_to_dict(calibration),
                          "cameras": [self.left.name, self.right.name], "entries": self.entries,
                          "units": {"time": "s", "image": "DN (uint16 PNG)"}})
        return path

"""Paper 1's rig recorded and played back: `RecordingSwirTofRig` wraps any `SwirTofRig` and keeps
every grab (SWIR frame as 16-bit PNG, TOF frame as compressed arrays), timeout and lost link, the
registrations and calibration sequences it handed out; `ReplaySwirTofRig` plays them back in order
(`swir_tof.backend: replay`, `swir_tof.dataset: FOLDER`), advancing the clock by the time each
recorded call took, so a deterministic procedure replays the recorded run exactly. Camera settings
are accepted and remembered (the frames carry the settings they were recorded with)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from device.hal import (ControlPointPairs, DeviceDisconnected, DeviceError, DeviceTimeout, Frame, SwirTofCalibration,
                        SwirTofFrames, TofFrame)
from render.io import write_json, write_png

__all__ = ["RecordingSwirTofRig", "ReplaySwirTofRig", "RECORDING_FILE"]

RECORDING_FILE = "recording.json"
_TOF_ARRAYS = ("distance_mm", "amplitude_dn", "confidence", "xyz_mm")


class RecordingSwirTofRig:
    """Passes every call to `rig` and records it; `save()` writes `recording.json`."""

    def __init__(self, rig: Any, folder: str | Path, clock) -> None:
        self.rig = rig
        self.folder = Path(folder)
        self.clock = clock
        self.swir, self.tof = rig.swir, rig.tof
        self.entries: list[dict[str, Any]] = []

    def open(self) -> None:
        self.rig.open()

    def close(self) -> None:
        self.rig.close()

    def _failure(self, kind: str, before: float, err: DeviceError) -> None:
        message = str(err).removeprefix(f"{err.device}: ")  # DeviceError prefixes the device again on replay
        self.entries.append({"kind": kind, "waited_s": self.clock.now - before, "device": err.device, "message": message})

    def _call(self, name: str, record, *args):
        before = self.clock.now
        try:
            result = getattr(self.rig, name)(*args)
        except DeviceTimeout as err:
            self._failure("timeout", before, err)
            raise
        except DeviceDisconnected as err:
            self._failure("disconnected", before, err)
            raise
        except DeviceError as err:
            self._failure("error", before, err)
            raise
        self.entries.append({"kind": name, "waited_s": self.clock.now - before, **record(result)})
        return result

    def calibration(self) -> SwirTofCalibration:
        return self._call("calibration", lambda c: {"calibration": c.to_dict()})

    def intrinsics(self) -> SwirTofCalibration:
        return self._call("intrinsics", lambda c: {"calibration": c.to_dict()})

    def calibration_sequence(self, count: int, seed: int) -> ControlPointPairs:
        return self._call("calibration_sequence", lambda p: {"swir_px": p.swir_px.tolist(), "tof_px": p.tof_px.tolist(),
                                                             "tof_mm": p.tof_mm.tolist()}, count, seed)

    def grab(self, timeout_s: float) -> SwirTofFrames:
        before = self.clock.now
        return self._call("grab", lambda f: self._frames(f, before), timeout_s)

    def _frames(self, frames: SwirTofFrames, before: float) -> dict[str, Any]:
        index = len(self.entries)
        self.folder.mkdir(parents=True, exist_ok=True)
        swir, tof = frames.swir, frames.tof
        swir_file, tof_file = f"{index:05d}_swir.png", f"{index:05d}_tof.npz"
        write_png(self.folder / swir_file, swir.image_dn)
        tmp = self.folder / f".{tof_file}.tmp.npz"
        np.savez_compressed(tmp, **{name: np.asarray(getattr(tof, name), np.float32) for name in _TOF_ARRAYS})
        tmp.replace(self.folder / tof_file)
        return {"swir": {"file": swir_file, "timestamp_offset_s": swir.timestamp_s - before, "frame_id": swir.frame_id,
                         "exposure_s": swir.exposure_s, "gain": swir.gain, "roi_px": list(swir.roi_px),
                         "temperature_c": swir.temperature_c, "saturated_fraction": swir.saturated_fraction,
                         "max_dn": swir.max_dn, "metadata": swir.metadata},
                "tof": {"file": tof_file, "timestamp_offset_s": tof.timestamp_s - before, "frame_id": tof.frame_id,
                        "modulation_frequency_hz": tof.modulation_frequency_hz,
                        "integration_time_s": tof.integration_time_s, "saturated_fraction": tof.saturated_fraction,
                        "metadata": tof.metadata}}

    def save(self) -> Path:
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / RECORDING_FILE
        write_json(path, {"cameras": [self.swir.name, self.tof.name], "entries": self.entries})
        return path


class _ReplayCamera:
    """A camera of the replayed rig: accepts settings (grab through the rig)."""

    def __init__(self, name: str, exposure_range_s: tuple[float, float]) -> None:
        self.name = name
        self._range = exposure_range_s
        self.settings: dict[str, Any] = {}

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def exposure_range_s(self) -> tuple[float, float]:
        return self._range

    def gain_range(self) -> tuple[float, float]:
        return (1.0, 1.0)

    def set_exposure(self, exposure_s: float) -> None:
        self.settings["exposure_s"] = float(exposure_s)

    def set_gain(self, gain: float) -> None:
        self.settings["gain"] = float(gain)

    def set_roi(self, roi_px) -> None:
        self.settings["roi_px"] = tuple(roi_px)

    def set_trigger(self, mode) -> None:
        self.settings["trigger"] = mode

    def set_integration_time(self, integration_s: float) -> float:
        self.settings["integration_s"] = float(integration_s)
        return float(integration_s)

    def set_modulation_frequency(self, frequency_hz: float) -> float:
        self.settings["frequency_hz"] = float(frequency_hz)
        return float(frequency_hz)

    def temperature_c(self) -> float:
        return float("nan")

    def grab(self, timeout_s: float):
        raise DeviceError(self.name, "a replayed rig holds synchronised pairs; grab through the rig")


class ReplaySwirTofRig:
    """Implements `device.hal.SwirTofRig` from a recording folder (calls must come in the recorded order)."""

    def __init__(self, clock, folder: str | Path) -> None:
        self.clock = clock
        self.folder = Path(folder)
        path = self.folder / RECORDING_FILE
        if not path.is_file():
            raise ValueError(f"swir_tof.dataset: no {RECORDING_FILE} in {str(self.folder)!r}")
        data = json.loads(path.read_text(encoding="utf-8"))
        self.entries = data["entries"]
        self.position = 0
        exposures = [e["swir"]["exposure_s"] for e in self.entries if e["kind"] == "grab"]
        span = (min(exposures), max(exposures)) if exposures else (0.0, 0.0)
        self.swir = _ReplayCamera(data["cameras"][0], (min(span[0], 1e-6), max(span[1], 1.0)))
        self.tof = _ReplayCamera(data["cameras"][1], span)

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def _next(self, kind: str, timeout_s: float = 0.0) -> dict[str, Any]:
        if self.position >= len(self.entries):
            self.clock.advance(timeout_s)
            raise DeviceTimeout("swir_tof", f"the recording has no more calls ({len(self.entries)} recorded)")
        entry = self.entries[self.position]
        if entry["kind"] not in (kind, "timeout", "disconnected", "error"):
            raise DeviceError("swir_tof", f"replay out of step: call {self.position} was {entry['kind']!r}, "
                                          f"now {kind!r} is asked for")
        self.position += 1
        self.clock.advance(entry["waited_s"])
        if entry["kind"] == "timeout":
            raise DeviceTimeout(entry["device"], entry["message"])
        if entry["kind"] == "disconnected":
            raise DeviceDisconnected(entry["device"], entry["message"])
        if entry["kind"] == "error":
            raise DeviceError(entry["device"], entry["message"])
        return entry

    def calibration(self) -> SwirTofCalibration:
        return SwirTofCalibration.from_dict(self._next("calibration")["calibration"])

    def intrinsics(self) -> SwirTofCalibration:
        return SwirTofCalibration.from_dict(self._next("intrinsics")["calibration"])

    def calibration_sequence(self, count: int, seed: int) -> ControlPointPairs:
        entry = self._next("calibration_sequence")
        return ControlPointPairs(*(np.asarray(entry[k], float) for k in ("swir_px", "tof_px", "tof_mm")))

    def grab(self, timeout_s: float) -> SwirTofFrames:
        start = self.clock.now
        entry = self._next("grab", timeout_s)
        s, t = entry["swir"], entry["tof"]
        image = cv2.imread(str(self.folder / s["file"]), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise DeviceError("swir_tof", f"recorded frame {s['file']} is missing")
        swir = Frame(image, start + s["timestamp_offset_s"], s["frame_id"], s["exposure_s"], s["gain"], tuple(s["roi_px"]),
                     s["temperature_c"], s["saturated_fraction"], s["max_dn"], s["metadata"])
        with np.load(self.folder / t["file"]) as arrays:
            tof = TofFrame(*(arrays[name].astype(np.float64) for name in _TOF_ARRAYS), start + t["timestamp_offset_s"],
                           t["frame_id"], t["modulation_frequency_hz"], t["integration_time_s"], t["saturated_fraction"],
                           t["metadata"])
        return SwirTofFrames(swir, tof)

"""Fault injection: which fault strikes which device when, from a YAML file, the command line or a
seeded random draw; and the record of when each one struck and cleared.

Kinds (times in simulated seconds from the start of the procedure):

- `frame_drop` (camera or stereo rig): the next `frames` triggered frames are lost (the grab times out).
- `camera_timeout` (camera or stereo rig): every grab times out for `duration_s`.
- `disconnect` (any device): the link is lost for `duration_s` (null: for good).
- `saturated_exposure` (camera or stereo rig): exposure and gain stick at their maxima for `duration_s`.
- `encoder_slip` (robot): the encoder of `axis` jumps by `amount` (mm or deg) while the axis stays put.
- `led_over_temperature` (LED driver): the heatsink warms by `rise_c` °C (a fan failure), so the
  diodes' junction temperature climbs towards the thermal limit with the driver's time constant.
- `arm_move` (the patient): at `at_s` the arm slides to `offset_mm` (device frame) away from
  where it lay at the start.

Paper 1's rig (`swir_tof`, cameras `swir` and `tof`) also takes:
- `timing_skew` (TOF camera): for `duration_s` it triggers `skew_s` after the SWIR camera; with
  `offset_mm` the hand moves there during the first lag (hand motion between the two grabs).
- `tof_multipath` (TOF camera): for `duration_s` the pixels at the limb's silhouette mix the
  limb's and the table's returns (flying pixels).
- `stale_calibration` (the rig): its stored registration stops matching it (the cameras were
  re-mounted): the TOF→SWIR map is off by `shift_px` (SWIR frame px) and `rotation_deg`.
`saturated_exposure` on `swir` over-exposes the SWIR camera, on `tof` saturates the TOF's taps.

A YAML file holds `faults: [ {kind: ..., at_s: ..., ...}, ... ]`; on the command line a fault is
`KIND:key=value,key=value` (e.g. `encoder_slip:at_s=6,axis=insertion,amount=0.5`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, Sequence, Union

import numpy as np
import yaml
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from scenes.errors import describe

from .hal import AXES, AXIS_UNITS

__all__ = [
    "Fault", "FaultRecord", "FAULT_KINDS", "FRAME_KINDS", "LOCALISATION_DEVICES", "LOCALISATION_FAULT_KINDS", "load_faults",
    "parse_fault", "random_faults", "faults_from_data",
]

_Time = Annotated[float, Field(ge=0.0, le=3600.0, description="simulated time (s) at which the fault strikes")]
_Duration = Annotated[float, Field(gt=0.0, le=3600.0)]
#: Largest arm displacement a fault may give, mm per axis (the arm stays in the device's view).
ARM_OFFSET_LIMIT_MM = 500.0


def _within_limit(offset: tuple[float, float, float]) -> tuple[float, float, float]:
    if not all(abs(v) <= ARM_OFFSET_LIMIT_MM for v in offset):
        raise ValueError(f"each component must be in [-{ARM_OFFSET_LIMIT_MM:g}, {ARM_OFFSET_LIMIT_MM:g}] mm, "
                         f"got {list(offset)}")
    return offset


class _Fault(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    at_s: _Time


class FrameDrop(_Fault):
    kind: Literal["frame_drop"]
    device: str = "stereo"
    frames: Annotated[int, Field(ge=1, le=1000)] = 1


class CameraTimeout(_Fault):
    kind: Literal["camera_timeout"]
    device: str = "stereo"
    duration_s: _Duration = 0.5


class Disconnect(_Fault):
    kind: Literal["disconnect"]
    device: str
    duration_s: _Duration | None = 1.0


class SaturatedExposure(_Fault):
    kind: Literal["saturated_exposure"]
    device: str = "stereo"
    duration_s: _Duration = 1.0


class EncoderSlip(_Fault):
    kind: Literal["encoder_slip"]
    device: str = "robot"
    axis: Literal[AXES]  # type: ignore[valid-type]
    amount: Annotated[float, Field(ge=-50.0, le=50.0, description="encoder jump, mm or deg")]


class LedOverTemperature(_Fault):
    kind: Literal["led_over_temperature"]
    device: str = "leds"
    rise_c: Annotated[float, Field(gt=0.0, le=200.0, description="heatsink temperature rise, °C")] = 60.0


class ArmMove(_Fault):
    kind: Literal["arm_move"]
    device: str = "patient"
    offset_mm: Annotated[tuple[float, float, float], AfterValidator(_within_limit)]


class TimingSkew(_Fault):
    kind: Literal["timing_skew"]
    device: str = "tof"
    skew_s: Annotated[float, Field(gt=0.0, le=10.0, description="TOF trigger lag behind the SWIR's, s")] = 0.1
    duration_s: _Duration = 0.5
    offset_mm: Annotated[tuple[float, float, float], AfterValidator(_within_limit)] | None = None


class TofMultipath(_Fault):
    kind: Literal["tof_multipath"]
    device: str = "tof"
    duration_s: _Duration = 1.0


class StaleCalibration(_Fault):
    kind: Literal["stale_calibration"]
    device: str = "swir_tof"
    shift_px: tuple[Annotated[float, Field(ge=-200.0, le=200.0)], Annotated[float, Field(ge=-200.0, le=200.0)]] = (20.0, 0.0)
    rotation_deg: Annotated[float, Field(ge=-30.0, le=30.0)] = 0.0


Fault = Annotated[
    Union[FrameDrop, CameraTimeout, Disconnect, SaturatedExposure, EncoderSlip, LedOverTemperature, ArmMove,
          TimingSkew, TofMultipath, StaleCalibration],
    Field(discriminator="kind"),
]
_ADAPTER: TypeAdapter[Any] = TypeAdapter(list[Fault])
FAULT_KINDS = ("frame_drop", "camera_timeout", "disconnect", "saturated_exposure", "encoder_slip",
               "led_over_temperature", "arm_move")
#: The kinds a random campaign draws for paper 1's localisation rig.
LOCALISATION_FAULT_KINDS = ("frame_drop", "camera_timeout", "disconnect", "saturated_exposure",
                            "led_over_temperature", "timing_skew", "tof_multipath", "stale_calibration")
#: Which devices each kind strikes in such a campaign.
LOCALISATION_DEVICES = {"frame_drop": ("swir_tof", "swir", "tof"), "camera_timeout": ("swir_tof", "swir", "tof"),
                        "disconnect": ("swir", "tof", "swir_tof", "leds"), "saturated_exposure": ("swir", "tof")}
#: Kinds the procedure can only notice at its next grab: in the frames (saturation, a slipped
#: encoder against the seen needle, a moved arm) or by their absence (dropped frames, timeouts).
FRAME_KINDS = ("frame_drop", "camera_timeout", "saturated_exposure", "encoder_slip", "arm_move")


def faults_from_data(items: Any) -> list[Any]:
    """Validated faults from plain data (a list of mappings); ValueError names the bad entry/field."""
    if not isinstance(items, list):
        raise ValueError(f"faults: must be a list of fault mappings, got {type(items).__name__}")
    try:
        return sorted(_ADAPTER.validate_python(items), key=lambda f: f.at_s)
    except ValidationError as err:
        problems = describe(err, list[Fault])  # "[2].duration_s: ..."; every entry's path starts with [i]
        kinds = ", ".join(dict.fromkeys(FAULT_KINDS + LOCALISATION_FAULT_KINDS))
        raise ValueError(f"faults{problems.replace('; [', '; faults[')} (kinds: {kinds})") from None


def load_faults(path: str | Path) -> list[Any]:
    """Faults from a YAML file holding `faults: [...]`."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"faults: no such file {str(path)!r}")
    data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    if not isinstance(data, dict) or "faults" not in data:
        raise ValueError(f"faults file {path.name}: must hold a mapping with a `faults:` list")
    return faults_from_data(data["faults"])


def _value(text: str) -> Any:
    loaded = yaml.safe_load(text)
    return tuple(loaded) if isinstance(loaded, list) else loaded


def parse_fault(text: str) -> Any:
    """One fault from `KIND:key=value,...` (a list value in brackets: `offset_mm=[1.5,0,0]`)."""
    kind, _, rest = text.partition(":")
    fields: dict[str, Any] = {"kind": kind.strip()}
    depth, start, parts = 0, 0, []
    for i, ch in enumerate(rest + ","):
        depth += (ch == "[") - (ch == "]")
        if ch == "," and depth == 0:
            parts.append(rest[start:i])
            start = i + 1
    for part in filter(None, (p.strip() for p in parts)):
        key, eq, value = part.partition("=")
        if not eq:
            raise ValueError(f"fault {text!r}: write KIND:key=value,... (got {part!r})")
        fields[key.strip()] = _value(value)
    return faults_from_data([fields])[0]


@dataclass
class FaultRecord:
    """What happened to one injected fault: when it struck and cleared (simulated s; None: not
    yet / never), and what the procedure saw and did about it."""

    fault: Any
    struck_s: float | None = None
    cleared_s: float | None = None
    detected_s: float | None = None
    condition: str | None = None
    reaction: str | None = None
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"fault": self.fault.model_dump(mode="json"), "struck_s": self.struck_s, "cleared_s": self.cleared_s,
                "detected_s": self.detected_s, "condition": self.condition, "reaction": self.reaction,
                "notes": list(self.notes)}


def random_faults(rng: np.random.Generator, window_s: tuple[float, float], count: int,
                  arm_offsets_mm: Sequence[Sequence[float]], devices: Sequence[str] = ("stereo", "leds", "robot"),
                  kinds: Sequence[str] = FAULT_KINDS, kind_devices: dict[str, Sequence[str]] | None = None) -> list[Any]:
    """`count` faults of random `kinds` at uniform times in `window_s`, parameters drawn from the
    ranges below; arm moves (and hand moves during a timing skew) use one of `arm_offsets_mm`
    (offsets the renders are cached for); a disconnect strikes one of `devices`, and a kind listed
    in `kind_devices` one of its devices."""
    lo, hi = window_s
    if not 0 <= lo < hi:
        raise ValueError(f"window_s: need 0 <= start < end s, got {list(window_s)}")
    items = []
    for _ in range(count):
        kind = str(rng.choice(kinds))
        at = round(float(rng.uniform(lo, hi)), 3)
        item: dict[str, Any] = {"kind": kind, "at_s": at}
        if kind_devices and kind in kind_devices:
            item["device"] = str(rng.choice(kind_devices[kind]))
        if kind == "frame_drop":
            item["frames"] = int(rng.integers(1, 6))
        elif kind in ("camera_timeout", "saturated_exposure"):
            item["duration_s"] = round(float(rng.uniform(0.1, 2.0)), 3)
        elif kind == "disconnect":
            if not (kind_devices and kind in kind_devices):
                item["device"] = str(rng.choice(devices))
            item["duration_s"] = None if rng.random() < 0.25 else round(float(rng.uniform(0.1, 3.0)), 3)
        elif kind == "encoder_slip":
            axis = str(rng.choice(AXES))
            size = rng.uniform(0.3, 2.0) if AXIS_UNITS[axis] == "mm" else rng.uniform(0.5, 3.0)
            item.update(axis=axis, amount=round(float(size * rng.choice([-1.0, 1.0])), 3))
        elif kind == "led_over_temperature":
            item["rise_c"] = round(float(rng.uniform(40.0, 90.0)), 1)
        elif kind == "arm_move":
            if not arm_offsets_mm:
                raise ValueError("arm_offsets_mm: give at least one arm offset for arm_move faults")
            item["offset_mm"] = [float(v) for v in arm_offsets_mm[int(rng.integers(len(arm_offsets_mm)))]]
        elif kind == "timing_skew":
            item["skew_s"] = round(float(rng.uniform(0.03, 0.5)), 3)
            item["duration_s"] = round(float(rng.uniform(0.1, 1.5)), 3)
            if arm_offsets_mm and rng.random() < 0.5:
                item["offset_mm"] = [float(v) for v in arm_offsets_mm[int(rng.integers(len(arm_offsets_mm)))]]
        elif kind == "tof_multipath":
            item["duration_s"] = round(float(rng.uniform(0.2, 3.0)), 3)
        elif kind == "stale_calibration":
            size, angle = rng.uniform(20.0, 40.0), rng.uniform(0.0, 2.0 * np.pi)
            item["shift_px"] = [round(float(size * np.cos(angle)), 2), round(float(size * np.sin(angle)), 2)]
            item["rotation_deg"] = round(float(rng.uniform(-2.0, 2.0)), 2)
        items.append(item)
    return faults_from_data(items)


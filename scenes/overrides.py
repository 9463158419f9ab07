"""Parameter-sweep edits of a scene's plain data (as produced by `Scene.model_dump()`).

Each function changes the dict in place; the caller re-validates the result. Rig moves are rigid:
an LED array turns or slides about its pivot (its aim point, or where its common direction meets
the plane z = 0), so its layout and aim are kept. `SWEEP_RANGES` holds the allowed interval of each
sweep keyword of `Scene.with_overrides` (also checked by `--vary` ranges); `check_sweep_value`
refuses a value outside it (NaN and inf included) with a ValueError naming the keyword.
"""
from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
from pydantic import ValidationError
from scipy.spatial.transform import Rotation

from materials.demographics import BMI_RANGE

from .errors import describe
from .fields import POSITION_LIMIT_MM, interval_check
from .rig import LedArray

__all__ = [
    "SWEEP_RANGES",
    "check_sweep_value",
    "set_path",
    "set_band",
    "set_led_power",
    "set_led_distance",
    "set_led_angle",
    "set_polarizer_relative",
    "pivots",
]

_TOKEN = re.compile(r"([A-Za-z_]\w*)|\[(\d+)\]")

#: Allowed values of the numeric sweep keywords of `Scene.with_overrides`: (low, high, unit,
#: low open, high open). LED distances stay within the scene's 10 m position limit.
SWEEP_RANGES: dict[str, tuple[float, float, str, bool, bool]] = {
    "fitzpatrick": (1.0, 6.0, "", False, False),
    "bmi": (BMI_RANGE[0], BMI_RANGE[1], "kg/m^2", False, False),
    "band_nm": (470.0, 1700.0, "nm", False, False),
    "led_angle_deg": (0.0, 180.0, "deg", False, True),
    "led_distance_mm": (0.0, POSITION_LIMIT_MM, "mm", True, False),
    "led_power_mW_sr": (0.0, 1e5, "mW/sr", True, False),
    "polarizer_deg": (0.0, 180.0, "deg", False, False),
}


def check_sweep_value(name: str, value: float) -> float:
    """`value` as a float if it lies in `SWEEP_RANGES[name]`, else ValueError `name: must be in ...`."""
    lo, hi, unit, lo_open, hi_open = SWEEP_RANGES[name]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    try:
        return float(interval_check(lo, hi, unit, lo_open=lo_open, hi_open=hi_open)(float(value)))
    except ValueError as err:
        raise ValueError(f"{name}: {err}") from None


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set `value` at a dotted path such as `render.spp` or `veins[1].radius_mm`."""
    tokens = []
    for part in path.split("."):
        matches = list(_TOKEN.finditer(part))
        if not part or "".join(m.group(0) for m in matches) != part:
            raise ValueError(f"override path {path!r}: use names and [index], e.g. 'veins[0].radius_mm'")
        tokens += [m.group(1) if m.group(1) else int(m.group(2)) for m in matches]
    node: Any = data
    where = ""
    for depth, token in enumerate(tokens):
        last = depth == len(tokens) - 1
        where += f"[{token}]" if isinstance(token, int) else (f".{token}" if where else token)
        if isinstance(token, int):
            if not isinstance(node, list):
                raise ValueError(f"{where}: not a list, so it has no index {token} (override path {path!r})")
            if not 0 <= token < len(node):
                allowed = f"must be in [0, {len(node) - 1}]" if node else "is out of range: the list is empty"
                raise ValueError(f"{where}: index {allowed} (override path {path!r})")
        elif not isinstance(node, dict):
            raise ValueError(f"{where}: {token!r} is not a field here (override path {path!r})")
        elif not last and node.get(token) is None:
            node[token] = {}
        if last:
            node[token] = value
        else:
            node = node[token]


def _leds(data: dict[str, Any]) -> list[dict[str, Any]]:
    if not data.get("leds"):
        raise ValueError("leds: the scene has no LED arrays to change")
    return data["leds"]


def set_band(data: dict[str, Any], band_nm: float) -> None:
    """Move every LED peak to `band_nm` and shift the render bands by the same amount."""
    check_sweep_value("band_nm", band_nm)
    leds = _leds(data)
    peaks = {led["peak_nm"] for led in leds}
    if len(peaks) != 1:
        raise ValueError(f"band_nm: LED arrays have different peaks {sorted(peaks)} nm; set them by path")
    shift = band_nm - peaks.pop()
    for led in leds:
        led["peak_nm"] = band_nm
    data["render"]["bands_nm"] = [b + shift for b in data["render"]["bands_nm"]]


def set_led_power(data: dict[str, Any], radiant_intensity_mW_sr: float) -> None:
    """Set the on-axis radiant intensity of every diode (mW/sr)."""
    check_sweep_value("led_power_mW_sr", radiant_intensity_mW_sr)
    for led in _leds(data):
        led["radiant_intensity_mW_sr"] = radiant_intensity_mW_sr


def _diodes(index: int, led: dict[str, Any]) -> np.ndarray:
    try:
        return LedArray.model_validate(led).diode_positions_mm()
    except ValidationError as err:
        raise ValueError(f"leds[{index}].{describe(err, LedArray)}") from None


def _pivot(index: int, led: dict[str, Any], centre: np.ndarray) -> np.ndarray:
    if led.get("aim_point_mm") is not None:
        return np.asarray(led["aim_point_mm"], float)
    direction = np.asarray(led["direction"], float)
    if direction[2] >= 0:
        raise ValueError(f"leds[{index}].direction: must point down (z < 0) to find where it meets z = 0")
    return centre - centre[2] / direction[2] * direction


def _move(led: dict[str, Any], transform) -> None:
    """Apply `transform` (points (N, 3) -> (N, 3)) to every diode and aim point of `led`."""
    if led.get("positions_mm") is not None:
        led["positions_mm"] = [list(map(float, p)) for p in transform(np.asarray(led["positions_mm"], float))]
    else:
        ends = transform(np.asarray([led["line"]["start_mm"], led["line"]["end_mm"]], float))
        led["line"]["start_mm"], led["line"]["end_mm"] = (list(map(float, p)) for p in ends)


def set_led_distance(data: dict[str, Any], distance_mm: float) -> None:
    """Slide each LED array along the line from its pivot so its centre is `distance_mm` away."""
    check_sweep_value("led_distance_mm", distance_mm)
    for i, led in enumerate(_leds(data)):
        centre = _diodes(i, led).mean(axis=0)
        offset = centre - _pivot(i, led, centre)
        if not np.linalg.norm(offset) > 0:
            raise ValueError(f"leds[{i}]: the array's centre is its pivot (aim point), "
                             "so it has no line to slide along")
        shift = (distance_mm / np.linalg.norm(offset) - 1.0) * offset
        _move(led, lambda p, shift=shift: p + shift)


def set_led_angle(data: dict[str, Any], angle_deg: float, normals: np.ndarray) -> None:
    """Turn each LED array about its pivot so the pivot->centre line makes `angle_deg` with the skin
    normal at the pivot (`normals[i]`), keeping its azimuth (an array on the normal tilts towards +x)."""
    check_sweep_value("led_angle_deg", angle_deg)
    for i, led in enumerate(_leds(data)):
        centre = _diodes(i, led).mean(axis=0)
        pivot = _pivot(i, led, centre)
        normal = np.asarray(normals[i], float)
        offset = centre - pivot
        axis = np.cross(normal, offset)
        if np.linalg.norm(axis) < 1e-9 * np.linalg.norm(offset):
            axis = np.cross(normal, np.cross([0.0, 1.0, 0.0], normal))  # tilt towards +x
        axis /= np.linalg.norm(axis)
        current = math.atan2(np.linalg.norm(np.cross(normal, offset)), float(normal @ offset))
        turn = Rotation.from_rotvec(axis * (math.radians(angle_deg) - current))
        _move(led, lambda p, turn=turn, pivot=pivot: pivot + turn.apply(p - pivot))
        if led.get("direction") is not None:
            led["direction"] = list(map(float, turn.apply(np.asarray(led["direction"], float))))


def pivots(data: dict[str, Any]) -> list[np.ndarray]:
    """The pivot of every LED array (aim point, or where the common direction meets z = 0)."""
    return [_pivot(i, led, _diodes(i, led).mean(axis=0)) for i, led in enumerate(_leds(data))]


def set_polarizer_relative(data: dict[str, Any], relative_deg: float) -> None:
    """Set every camera polariser to the LED polariser angle + `relative_deg` (90 = crossed)."""
    angles = {led.get("polarizer_deg") for led in _leds(data)}
    if None in angles or len(angles) != 1:
        raise ValueError(f"polarizer_deg: needs one polariser angle on all LED arrays, got {sorted(map(str, angles))}")
    check_sweep_value("polarizer_deg", relative_deg)
    target = (angles.pop() + relative_deg) % 180.0
    cameras = list(data.get("cameras", [])) + [pair["camera"] for pair in data.get("stereo_pairs", [])]
    if not cameras:
        raise ValueError("polarizer_deg: the scene has no cameras")
    for camera in cameras:
        camera["polarizer_deg"] = target

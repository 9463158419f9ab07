"""Parameter-sweep edits of a scene's plain data (as produced by `Scene.model_dump()`).

Each function changes the dict in place; the caller re-validates the result. Rig moves are rigid:
an LED array turns or slides about its pivot (its aim point, or where its common direction meets
the plane z = 0), so its layout and aim are kept.
"""
from __future__ import annotations

import math
import re
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from .rig import LedArray

__all__ = [
    "set_path",
    "set_band",
    "set_led_power",
    "set_led_distance",
    "set_led_angle",
    "set_polarizer_relative",
    "pivots",
]

_TOKEN = re.compile(r"([A-Za-z_]\w*)|\[(\d+)\]")


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set `value` at a dotted path such as `render.spp` or `veins[1].radius_mm`."""
    tokens = []
    for part in path.split("."):
        matches = list(_TOKEN.finditer(part))
        if not part or "".join(m.group(0) for m in matches) != part:
            raise ValueError(f"override path {path!r}: use names and [index], e.g. 'veins[0].radius_mm'")
        tokens += [m.group(1) if m.group(1) else int(m.group(2)) for m in matches]
    node: Any = data
    for depth, token in enumerate(tokens):
        last = depth == len(tokens) - 1
        where = path if last else f"{path} (at {token!r})"
        if isinstance(token, int):
            if not isinstance(node, list) or not 0 <= token < len(node):
                size = len(node) if isinstance(node, list) else 0
                raise ValueError(f"override path {where}: index must be in [0, {size - 1}]")
        elif not isinstance(node, dict):
            raise ValueError(f"override path {where}: {token!r} is not a field here")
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
    for led in _leds(data):
        led["radiant_intensity_mW_sr"] = radiant_intensity_mW_sr


def _diodes(led: dict[str, Any]) -> np.ndarray:
    return LedArray.model_validate(led).diode_positions_mm()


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
    if not distance_mm > 0:
        raise ValueError(f"led_distance_mm: must be > 0 mm, got {distance_mm:g}")
    for i, led in enumerate(_leds(data)):
        centre = _diodes(led).mean(axis=0)
        offset = centre - _pivot(i, led, centre)
        shift = (distance_mm / np.linalg.norm(offset) - 1.0) * offset
        _move(led, lambda p, shift=shift: p + shift)


def set_led_angle(data: dict[str, Any], angle_deg: float, normals: np.ndarray) -> None:
    """Turn each LED array about its pivot so the pivot->centre line makes `angle_deg` with the skin
    normal at the pivot (`normals[i]`), keeping its azimuth (an array on the normal tilts towards +x)."""
    if not 0 <= angle_deg < 180:
        raise ValueError(f"led_angle_deg: must be in [0, 180) deg, got {angle_deg:g}")
    for i, led in enumerate(_leds(data)):
        centre = _diodes(led).mean(axis=0)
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
    return [_pivot(i, led, _diodes(led).mean(axis=0)) for i, led in enumerate(_leds(data))]


def set_polarizer_relative(data: dict[str, Any], relative_deg: float) -> None:
    """Set every camera polariser to the LED polariser angle + `relative_deg` (90 = crossed)."""
    angles = {led.get("polarizer_deg") for led in _leds(data)}
    if None in angles or len(angles) != 1:
        raise ValueError(f"polarizer_deg: needs one polariser angle on all LED arrays, got {sorted(map(str, angles))}")
    if not 0 <= relative_deg <= 180:
        raise ValueError(f"polarizer_deg: must be in [0, 180] deg, got {relative_deg:g}")
    target = (angles.pop() + relative_deg) % 180.0
    cameras = list(data.get("cameras", [])) + [pair["camera"] for pair in data.get("stereo_pairs", [])]
    if not cameras:
        raise ValueError("polarizer_deg: the scene has no cameras")
    for camera in cameras:
        camera["polarizer_deg"] = target

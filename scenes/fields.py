"""Annotated field types shared by the scene models: checked numeric ranges, positions and directions.

A range check raises ``ValueError("must be in (lo, hi] unit, got v")``; pydantic attaches the field
path and :mod:`scenes.errors` turns the whole report into one readable line. Every number a scene
holds is finite, and every position lies within `POSITION_LIMIT_MM` of the world origin.
"""
from __future__ import annotations

import math
from typing import Annotated, Callable

from pydantic import AfterValidator, Field, PlainSerializer

__all__ = ["interval", "interval_check", "check_finite", "check_position", "Vec2", "Position", "Direction",
           "SurfacePoint", "Name", "POSITION_LIMIT_MM", "MIN_DIRECTION_NORM"]

#: Largest distance of any scene position from the world origin per coordinate, mm (10 m).
POSITION_LIMIT_MM = 10_000.0
#: Shortest direction vector accepted before normalisation (its length, unitless).
MIN_DIRECTION_NORM = 1e-6


def interval_check(
    lo: float, hi: float, unit: str = "", *, lo_open: bool = False, hi_open: bool = False
) -> Callable[[float], float]:
    """A function returning its argument when it lies in the interval from `lo` to `hi` (closed
    unless marked open), else raising ``ValueError("must be in [lo, hi] unit, got v")``."""
    text = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{' ' + unit if unit else ''}"

    def check(value: float) -> float:
        above = value > lo if lo_open else value >= lo
        below = value < hi if hi_open else value <= hi
        if not (above and below):  # also rejects NaN
            raise ValueError(f"must be in {text}, got {value:g}")
        return value

    return check


def interval(
    lo: float, hi: float, unit: str = "", *, lo_open: bool = False, hi_open: bool = False
) -> AfterValidator:
    """A validator accepting values in the interval from `lo` to `hi` (closed unless marked open)."""
    return AfterValidator(interval_check(lo, hi, unit, lo_open=lo_open, hi_open=hi_open))


def check_finite(value: float) -> float:
    """`value` if it is a finite number, else ValueError."""
    if not math.isfinite(value):
        raise ValueError(f"must be a finite number, got {value!r}")
    return value


def _finite_components(value: tuple[float, ...]) -> tuple[float, ...]:
    if not all(math.isfinite(v) for v in value):
        raise ValueError(f"components must be finite, got {list(value)}")
    return value


def check_position(value: tuple[float, ...]) -> tuple[float, ...]:
    """`value` if every coordinate is within ±POSITION_LIMIT_MM (NaN and inf fail), else ValueError."""
    if not all(abs(v) <= POSITION_LIMIT_MM for v in value):
        raise ValueError(f"each coordinate must be in [-{POSITION_LIMIT_MM:g}, {POSITION_LIMIT_MM:g}] mm "
                         f"(10 m of the origin), got {list(value)}")
    return value


def _direction(value: tuple[float, ...]) -> tuple[float, ...]:
    if not all(abs(v) <= POSITION_LIMIT_MM for v in value):  # NaN and inf fail
        raise ValueError(f"each component must be in [-{POSITION_LIMIT_MM:g}, {POSITION_LIMIT_MM:g}], "
                         f"got {list(value)}")
    if math.hypot(*value) < MIN_DIRECTION_NORM:
        raise ValueError(f"must be a non-zero vector (length >= {MIN_DIRECTION_NORM:g} before normalisation), "
                         f"got {list(value)}")
    return value


_as_list = PlainSerializer(list, return_type=list)

#: A finite 2-vector (stored as a tuple, dumped as a list so YAML/JSON round-trips).
Vec2 = Annotated[tuple[float, float], AfterValidator(_finite_components), _as_list]
#: A world position (mm), each coordinate finite and within ±POSITION_LIMIT_MM of the origin.
Position = Annotated[
    tuple[float, float, float], AfterValidator(check_position), _as_list,
    Field(description="world position (x, y, z), mm; each coordinate within ±10000 mm (10 m) of the origin"),
]
#: A direction (unitless, normalised where used): finite, non-zero, components within ±10⁴.
Direction = Annotated[
    tuple[float, float, float], AfterValidator(_direction), _as_list,
    Field(description="direction (x, y, z), normalised where used; components within ±10000, length >= 1e-6"),
]


def _surface_point(value: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, depth = value
    if not (abs(x) <= POSITION_LIMIT_MM and abs(y) <= POSITION_LIMIT_MM):  # NaN and inf fail
        raise ValueError(f"x_mm and y_mm must be in [-{POSITION_LIMIT_MM:g}, {POSITION_LIMIT_MM:g}] mm "
                         f"(10 m of the origin), got {list(value)}")
    if not 0 < depth <= 100:
        raise ValueError(f"depth_mm must be in (0, 100] mm, got {depth:g}")
    return value


#: A vein control point (x_mm, y_mm, depth_mm): world x, y within ±10 m, depth below the skin in (0, 100] mm.
SurfacePoint = Annotated[
    tuple[float, float, float], AfterValidator(_surface_point), _as_list,
    Field(description="(x_mm, y_mm, depth_mm): x, y within ±10000 mm of the origin, depth in (0, 100] mm"),
]


def _check_name(value: str) -> str:
    if not value or not all(c.isalnum() or c in "_-" for c in value):
        raise ValueError(f"must be a non-empty name of letters, digits, '_' or '-', got {value!r}")
    return value


#: An identifier for veins, LED arrays and cameras.
Name = Annotated[str, AfterValidator(_check_name)]

"""Annotated field types shared by the scene models: checked numeric ranges and 3-vectors.

A range check raises ``ValueError("must be in (lo, hi] unit, got v")``; pydantic attaches the field
path and :mod:`scenes.errors` turns the whole report into one readable line.
"""
from __future__ import annotations

import math
from typing import Annotated

from pydantic import AfterValidator, PlainSerializer

__all__ = ["interval", "Vec2", "Vec3", "Name"]


def interval(
    lo: float, hi: float, unit: str = "", *, lo_open: bool = False, hi_open: bool = False
) -> AfterValidator:
    """A validator accepting values in the interval from `lo` to `hi` (closed unless marked open)."""
    text = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{' ' + unit if unit else ''}"

    def check(value: float) -> float:
        above = value > lo if lo_open else value >= lo
        below = value < hi if hi_open else value <= hi
        if not (above and below):  # also rejects NaN
            raise ValueError(f"must be in {text}, got {value:g}")
        return value

    return AfterValidator(check)


def _finite_components(value: tuple[float, ...]) -> tuple[float, ...]:
    if not all(math.isfinite(v) for v in value):
        raise ValueError(f"components must be finite, got {list(value)}")
    return value


_as_list = PlainSerializer(list, return_type=list)

#: A finite 2-vector (stored as a tuple, dumped as a list so YAML/JSON round-trips).
Vec2 = Annotated[tuple[float, float], AfterValidator(_finite_components), _as_list]
#: A finite 3-vector in mm or unitless (see the field), dumped as a list.
Vec3 = Annotated[tuple[float, float, float], AfterValidator(_finite_components), _as_list]


def _check_name(value: str) -> str:
    if not value or not all(c.isalnum() or c in "_-" for c in value):
        raise ValueError(f"must be a non-empty name of letters, digits, '_' or '-', got {value!r}")
    return value


#: An identifier for veins, LED arrays and cameras.
Name = Annotated[str, AfterValidator(_check_name)]

"""Study parameters: what a sweep or a design may vary, their units and ranges, and how a command-line
value list is written.

A value list is one of `A..B:STEP` (A, A+STEP, ... up to the last value <= B), `V1,V2,...` or a
single `V`. `parse_param("band=470..1700:10")` returns the parameter and its values, checked
against the parameter's range; `StudySetting` holds one value of every parameter.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import re
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

from materials.demographics import BMI_RANGE, fitzpatrick_type

__all__ = ["Parameter", "PARAMETERS", "StudySetting", "parse_values", "parse_param", "parse_params", "grid",
           "MAX_VALUES"]

#: Most values one parameter may take in one study (a guard against a mistyped step).
MAX_VALUES = 2000

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*\.\.\s*({_NUMBER})\s*(?::\s*({_NUMBER})\s*)?$")


@dataclass(frozen=True)
class Parameter:
    """A study parameter: command-line `name`, `StudySetting` field, unit and allowed interval."""

    name: str
    field: str
    unit: str
    lo: float
    hi: float
    help: str
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def interval(self) -> str:
        """The allowed interval as text, e.g. `[470, 1700] nm`."""
        text = f"{'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}"
        return f"{text} {self.unit}".rstrip()

    def check(self, value: float) -> float:
        """`value` if it lies in the interval (and is an integer where required), else ValueError."""
        inside = (self.lo < value if self.lo_open else self.lo <= value) and \
                 (value < self.hi if self.hi_open else value <= self.hi)
        if not math.isfinite(value) or not inside:
            raise ValueError(f"{self.name}: {value:g} is outside the allowed range {self.interval()}")
        if self.integer and value != round(value):
            raise ValueError(f"{self.name}: must be an integer in {self.interval()}, got {value:g}")
        return float(round(value)) if self.integer else float(value)


PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("band", "band_nm", "nm", 470.0, 1700.0, "LED peak wavelength; the camera's bandpass follows it"),
    Parameter("led_angle", "led_angle_deg", "deg", 0.0, 180.0, "LED bars' angle from the skin normal at the aim point",
              hi_open=True),
    Parameter("led_distance", "led_distance_mm", "mm", 0.0, 1000.0, "LED bar centre to the aim point", lo_open=True),
    Parameter("led_power", "led_power_mW_sr", "mW/sr", 0.0, 1e5, "on-axis radiant intensity per diode",
              lo_open=True),
    Parameter("polarizer", "polarizer_deg", "deg", 0.0, 180.0, "camera polariser relative to the LEDs' (90 = crossed)"),
    Parameter("fitzpatrick", "fitzpatrick", "", 1.0, 6.0, "Fitzpatrick skin type (sets epidermal melanin)",
              integer=True),
    Parameter("bmi", "bmi", "kg/m^2", BMI_RANGE[0], BMI_RANGE[1], "body-mass index (sets the fat thickness)"),
    Parameter("depth", "depth_mm", "mm", 0.0, 100.0, "depth of the vein centre below the skin", lo_open=True),
    Parameter("radius", "radius_mm", "mm", 0.0, 10.0, "vein radius", lo_open=True),
)}
_BY_FIELD = {p.field: p for p in PARAMETERS.values()}


@dataclass(frozen=True)
class StudySetting:
    """One value of every study parameter (units in the names). Defaults: a 2 mm-deep (centre),
    1.5 mm-wide vein in Fitzpatrick II skin at BMI 25, 940 nm LED bars 120 mm away at 45 deg with
    10 mW/sr per diode (Epitex SMC870 at 50 mA, research/sensors.md section 4), crossed polarisers."""

    band_nm: float = 940.0
    led_angle_deg: float = 45.0
    led_distance_mm: float = 120.0
    led_power_mW_sr: float = 10.0
    polarizer_deg: float = 90.0
    fitzpatrick: int = 2
    bmi: float = 25.0
    depth_mm: float = 2.0
    radius_mm: float = 0.75

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = _BY_FIELD[f.name].check(float(getattr(self, f.name)))
            object.__setattr__(self, f.name, int(value) if f.name == "fitzpatrick" else value)

    def replace(self, **changes: Any) -> StudySetting:
        """A copy with some fields changed (checked)."""
        return dataclasses.replace(self, **changes)

    def record(self) -> dict[str, float]:
        """The setting as a flat dict of field -> value."""
        return dataclasses.asdict(self)


def _token(parameter: Parameter, text: str) -> float:
    text = text.strip()
    try:
        return float(text)
    except ValueError:
        pass
    if parameter.field == "fitzpatrick":
        try:
            return float(fitzpatrick_type(text))
        except ValueError:
            pass
    raise ValueError(f"{parameter.name}: {text!r} is not a number (write A..B:STEP, V1,V2,... or V)")


def parse_values(parameter: Parameter, text: str) -> tuple[float, ...]:
    """The values of `parameter` written as `A..B:STEP`, `V1,V2,...` or `V` (see the module docstring)."""
    match = _RANGE.match(text)
    if match:
        if match.group(3) is None:
            raise ValueError(f"{parameter.name}: the range {text!r} needs a step, e.g. {text.strip()}:10")
        start, stop, step = (float(g) for g in match.groups())
        if not step > 0:
            raise ValueError(f"{parameter.name}: the step of {text!r} must be > 0, got {step:g}")
        if stop < start:
            raise ValueError(f"{parameter.name}: the range {text!r} must run upwards (A <= B)")
        parameter.check(start)
        parameter.check(stop)
        count = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1
        if count > MAX_VALUES:
            raise ValueError(f"{parameter.name}: {text!r} gives {count} values; at most {MAX_VALUES} are allowed")
        values = [round(start + k * step, 9) for k in range(count)]
    elif ".." in text:
        raise ValueError(f"{parameter.name}: {text!r} is not a range; write A..B:STEP with numbers A <= B, STEP > 0")
    else:
        tokens = text.split(",")
        if any(not t.strip() for t in tokens):
            raise ValueError(f"{parameter.name}: empty value in {text!r}; write V1,V2,... or A..B:STEP")
        values = [_token(parameter, t) for t in tokens]
        if len(set(values)) != len(values):
            raise ValueError(f"{parameter.name}: the values {text!r} repeat; give each value once")
        if len(values) > MAX_VALUES:
            raise ValueError(f"{parameter.name}: {len(values)} values given; at most {MAX_VALUES} are allowed")
    return tuple(parameter.check(v) for v in values)


def _parameter(name: str) -> Parameter:
    key = name.strip()
    found = PARAMETERS.get(key) or _BY_FIELD.get(key)
    if found is None:
        raise ValueError(f"param: unknown parameter {key!r}; allowed: "
                         + ", ".join(f"{p.name} ({p.interval()})" for p in PARAMETERS.values()))
    return found


def parse_param(text: str) -> tuple[Parameter, tuple[float, ...]]:
    """`NAME=VALUES` (e.g. `band=470..1700:10`, `led_angle=0,45,90`) -> (parameter, values)."""
    name, sep, values = text.partition("=")
    if not sep or not name.strip() or not values.strip():
        raise ValueError(f"param: {text!r} must be NAME=VALUES, e.g. band=470..1700:10 or led_angle=0,45,90")
    parameter = _parameter(name)
    return parameter, parse_values(parameter, values)


def parse_params(texts: Iterable[str]) -> dict[str, tuple[float, ...]]:
    """Several `NAME=VALUES` -> {StudySetting field: values}, in the order given; each name once."""
    result: dict[str, tuple[float, ...]] = {}
    for text in texts:
        parameter, values = parse_param(text)
        if parameter.field in result:
            raise ValueError(f"param: {parameter.name} is given twice; give all its values in one --param")
        result[parameter.field] = values
    return result


def grid(swept: dict[str, Sequence[float]], base: StudySetting = StudySetting()) -> list[StudySetting]:
    """Every combination of the swept values (fields of `StudySetting`) on top of `base`; the first
    field varies fastest."""
    fields = list(swept)
    combos = itertools.product(*(swept[f] for f in reversed(fields)))
    return [base.replace(**dict(zip(reversed(fields), combo))) for combo in combos]

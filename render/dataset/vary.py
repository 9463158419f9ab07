"""`--vary` ranges: which scene parameters change from sample to sample, and how they are drawn.

Syntax: comma-separated `NAME=LOW..HIGH` or `NAME=A|B|C`, e.g.
`fitzpatrick=I..VI,bmi=18..40,band=850..1550`. `fitzpatrick` is categorical: `I..VI` (or `1..6`)
is every type in between, each equally likely. Other parameters are numeric: `LOW..HIGH` is drawn
uniformly (continuous) from [LOW, HIGH], `A|B|C` uniformly from the listed values; every number must
be finite and inside the keyword's range (`scenes.overrides.SWEEP_RANGES`, e.g. band 470..1700 nm). Names are the
keyword arguments of `scenes.Scene.with_overrides` (short aliases: band, led_angle, led_distance,
led_power, polarizer).

Every sample draws its values from its own seed, parameters in name order, so the dataset does
not depend on the order of the ranges in the text. A draw the scene refuses (e.g. a BMI whose fat
layer is too thin for a vein) is rejected and drawn again from the same stream, up to
`MAX_ATTEMPTS` times: the values are uniform over the ranges *conditioned on the scene being
realisable*.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from materials.demographics import fitzpatrick_type
from scenes.overrides import check_sweep_value

__all__ = ["Vary", "parse_vary", "parameter_stream", "draw", "PARAMETERS", "MAX_ATTEMPTS"]

#: `--vary` name -> `Scene.with_overrides` keyword (with its unit).
PARAMETERS = {
    "fitzpatrick": "fitzpatrick",
    "bmi": "bmi",
    "band": "band_nm",
    "band_nm": "band_nm",
    "led_angle": "led_angle_deg",
    "led_angle_deg": "led_angle_deg",
    "led_distance": "led_distance_mm",
    "led_distance_mm": "led_distance_mm",
    "led_power": "led_power_mW_sr",
    "led_power_mW_sr": "led_power_mW_sr",
    "polarizer": "polarizer_deg",
    "polarizer_deg": "polarizer_deg",
}
#: Draws per sample before it is recorded as skipped.
MAX_ATTEMPTS = 100
#: Second word of the seed of the parameter stream (`default_rng([VARY_STREAM, sample_seed])`).
VARY_STREAM = 0x5641_5259


@dataclass(frozen=True)
class Vary:
    """One varied parameter: `choices` (drawn uniformly) or the interval [low, high] (uniform)."""

    name: str
    low: float | None = None
    high: float | None = None
    choices: tuple[Any, ...] | None = None

    def draw(self, rng: np.random.Generator) -> Any:
        if self.choices is not None:
            return self.choices[int(rng.integers(len(self.choices)))]
        return float(rng.uniform(self.low, self.high))

    def to_dict(self) -> dict[str, Any]:
        if self.choices is not None:
            return {"name": self.name, "choices": list(self.choices)}
        return {"name": self.name, "low": self.low, "high": self.high}


def _number(name: str, text: str) -> float:
    """A finite number inside the keyword's range (`scenes.overrides.SWEEP_RANGES`)."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"vary.{name}: {text!r} is not a number") from None
    try:
        return check_sweep_value(name, value)
    except ValueError as err:
        raise ValueError(f"vary.{err}") from None


def _fitzpatrick(text: str) -> int:
    try:
        return fitzpatrick_type(int(text) if text.strip().isdigit() else text)
    except ValueError:
        raise ValueError(f"vary.fitzpatrick: {text!r} must be a type I..VI (or 1..6)") from None


def _parse_one(item: str) -> Vary:
    name, sep, spec = item.partition("=")
    name = name.strip()
    if not sep or not spec.strip():
        raise ValueError(f"vary: {item!r} must look like NAME=LOW..HIGH or NAME=A|B|C")
    if name not in PARAMETERS:
        raise ValueError(f"vary: unknown parameter {name!r} (allowed: {', '.join(sorted(PARAMETERS))})")
    key = PARAMETERS[name]
    if ".." in spec:
        lo_text, _, hi_text = spec.partition("..")
        if key == "fitzpatrick":
            lo, hi = _fitzpatrick(lo_text), _fitzpatrick(hi_text)
            if lo > hi:
                raise ValueError(f"vary.fitzpatrick: {spec!r} must go from a lower to a higher type")
            return Vary(key, choices=tuple(range(lo, hi + 1)))
        lo, hi = _number(key, lo_text), _number(key, hi_text)
        if not lo <= hi:
            raise ValueError(f"vary.{key}: {spec!r} needs LOW <= HIGH")
        return Vary(key, low=lo, high=hi)
    parse = _fitzpatrick if key == "fitzpatrick" else (lambda t: _number(key, t))
    return Vary(key, choices=tuple(parse(t) for t in spec.split("|")))


def parse_vary(text: str | None) -> tuple[Vary, ...]:
    """The ranges of a `--vary` string (see the module docstring), sorted by parameter name."""
    if not text or not text.strip():
        return ()
    ranges = [_parse_one(item) for item in text.split(",") if item.strip()]
    names = [r.name for r in ranges]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"vary: {', '.join(repeated)} given more than once")
    return tuple(sorted(ranges, key=lambda r: r.name))


def parameter_stream(sample_seed: int) -> np.random.Generator:
    """The random stream a sample draws its parameters from."""
    return np.random.default_rng([VARY_STREAM, sample_seed])


def draw(ranges: tuple[Vary, ...], rng: np.random.Generator) -> dict[str, Any]:
    """One value per range, in the (sorted) order of `ranges`."""
    return {r.name: r.draw(rng) for r in ranges}

"""Seeded mutation fuzzing of plain input data (scene, device, fault and sensor mappings).

A mutation picks one node of the data (a mapping value or a list item, containers included) and
deletes it, replaces it with a hostile value (None, ±1e308, NaN, ±inf, "", [], {}, a string, a
bool, 10^30, ...) or scales a number by a factor from 10⁻⁶ to 10⁶ (negative and zero included).
`classify` runs one validator on the mutant: it must either accept it or raise a `ValueError`
whose message is one line that names a field; `absurd_values` checks that an accepted dump holds
no non-finite number, no coordinate beyond `POSITION_LIMIT_MM` and no absurd magnitude.
Every draw comes from the generator the caller passes in (`numpy.random.default_rng(seed)`).
"""
from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from numbers import Real
from typing import Any, Callable

import numpy as np

from .fields import POSITION_LIMIT_MM

__all__ = [
    "HOSTILE_VALUES", "SCALE_FACTORS", "Mutation", "Outcome", "node_paths", "draw_mutation", "apply_mutation",
    "classify", "absurd_values", "names_a_field", "path_text", "MAGNITUDE_LIMIT",
]

Path = tuple[str | int, ...]

#: Values a mutation puts in place of a node.
HOSTILE_VALUES: tuple[Any, ...] = (
    None, 1e308, -1e308, math.nan, math.inf, -math.inf, "", [], {}, "fuzz", "nan", "1e308", True, False,
    10**30, -(10**30), 0, -1, 1e-300, -0.0, 2**64, [1e308, 0.0, 0.0], [math.nan] * 3, {"fuzz": 1},
)
#: Factors a mutation scales a number by.
SCALE_FACTORS: tuple[float, ...] = (-1.0, 0.0, 1e-6, 1e-3, 0.1, 0.5, 0.9, 1.1, 2.0, 10.0, 1e3, 1e6)
#: Largest magnitude of any accepted number that is not a coordinate (Hz and bytes/s reach 1e9).
MAGNITUDE_LIMIT = 1e9
_INT_LIMIT = 2**63
#: Keys whose numbers are seeds (any 64-bit integer), exempt from MAGNITUDE_LIMIT.
_SEED = re.compile(r"seed$")
#: Keys of lengths and positions in mm: each number must lie within POSITION_LIMIT_MM.
_LENGTH = re.compile(r"_mm$")
#: Keys of direction vectors: finite, bounded and non-zero.
_DIRECTION = re.compile(r"^(direction|up)$")
#: A message that names a field: `path: ...` or `path (...)...`, after an optional `<thing> 'name': `
#: (`scene 'x': `, `device config x.yaml: `), or one that quotes a malformed `--set` path.
_FIELD_MESSAGE = re.compile(
    r"^(?:[\w ]+(?:'[^']*'|\S+\.ya?ml): )?(?P<path>[A-Za-z_]\w*(?:\[\d+\])*(?:\.[A-Za-z_]\w*(?:\[\d+\])*)*)(?::| \()"
    r"|^override path '[^']*': "
)


@dataclass(frozen=True)
class Mutation:
    """One edit: `op` is `delete`, `replace` (by `value`) or `scale` (by `value`) at `path`."""

    path: Path
    op: str
    value: Any = None

    def describe(self) -> str:
        """Readable one-line form, e.g. `replace leds[0].line.start_mm[2] by 1e+308`."""
        where = path_text(self.path) or "<root>"
        return f"delete {where}" if self.op == "delete" else f"{self.op} {where} by {self.value!r}"


@dataclass(frozen=True)
class Outcome:
    """What a validator did with a mutant: `accepted` (with the validated object in `result`),
    `refused` (clean ValueError, `message`), or `failed` (`message` says what broke the rules)."""

    status: str
    message: str = ""
    result: Any = None


def path_text(path: Path) -> str:
    """`("leds", 0, "line")` -> `leds[0].line`."""
    text = ""
    for key in path:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text


def node_paths(data: Any, prefix: Path = ()) -> list[Path]:
    """Every node below the root: mapping values and list items, containers included, depth first."""
    paths: list[Path] = []
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        paths.append(prefix + (key,))
        paths.extend(node_paths(value, prefix + (key,)))
    return paths


def _get(data: Any, path: Path) -> Any:
    for key in path:
        data = data[key]
    return data


def draw_mutation(data: Any, rng: np.random.Generator) -> Mutation:
    """A random mutation of `data`: 15 % deletions, 60 % hostile values, 25 % scaled numbers
    (a non-numeric node drawn for scaling gets a hostile value instead)."""
    paths = node_paths(data)
    if not paths:
        raise ValueError("data: nothing to mutate (no mapping values or list items)")
    path = paths[int(rng.integers(len(paths)))]
    u = float(rng.random())
    if u < 0.15:
        return Mutation(path, "delete")
    current = _get(data, path)
    if u >= 0.75 and isinstance(current, Real) and not isinstance(current, bool):
        return Mutation(path, "scale", SCALE_FACTORS[int(rng.integers(len(SCALE_FACTORS)))])
    return Mutation(path, "replace", copy.deepcopy(HOSTILE_VALUES[int(rng.integers(len(HOSTILE_VALUES)))]))


def apply_mutation(data: Any, mutation: Mutation) -> Any:
    """A deep copy of `data` with `mutation` applied (the input is not changed)."""
    out = copy.deepcopy(data)
    parent, key = _get(out, mutation.path[:-1]), mutation.path[-1]
    if mutation.op == "delete":
        del parent[key]
    elif mutation.op == "scale":
        parent[key] = parent[key] * mutation.value
    else:
        parent[key] = mutation.value
    return out


def names_a_field(message: str) -> bool:
    """Whether a refusal message starts by naming a field path (`veins[0].radius_mm: ...`)."""
    return _FIELD_MESSAGE.match(message) is not None


def classify(validate: Callable[[Any], Any], data: Any) -> Outcome:
    """Run `validate(data)`: accepted, refused with one ValueError line naming a field, or failed
    (any other exception, a multi-line message, or one that names no field)."""
    try:
        result = validate(data)
    except ValueError as err:
        message = str(err)
        if "\n" in message:
            return Outcome("failed", f"multi-line ValueError: {message!r}")
        if not names_a_field(message):
            return Outcome("failed", f"ValueError names no field: {message}")
        return Outcome("refused", message)
    except Exception as err:  # noqa: BLE001 - the fuzz records every other exception as a failure
        return Outcome("failed", f"{type(err).__name__}: {err}")
    return Outcome("accepted", result=result)


def absurd_values(data: Any, prefix: Path = ()) -> list[str]:
    """Paths (with values) of a dump's non-finite numbers, lengths/positions (`*_mm` keys) beyond
    ±POSITION_LIMIT_MM, zero or unbounded `direction`/`up` vectors, and other numbers beyond
    MAGNITUDE_LIMIT (integer seeds excepted). Empty for a sane dump."""
    found: list[str] = []
    keys = [k for k in prefix if isinstance(k, str)]
    key = keys[-1] if keys else ""
    if isinstance(data, dict):
        for k, v in data.items():
            found += absurd_values(v, prefix + (k,))
    elif isinstance(data, (list, tuple)):
        if _DIRECTION.match(key) and len(data) == 3 and prefix[-1] == key:
            norm = math.hypot(*data) if all(isinstance(v, Real) for v in data) else math.nan
            if not 0 < norm <= POSITION_LIMIT_MM:
                found.append(f"{path_text(prefix)} = {list(data)} (norm {norm:g})")
        for i, v in enumerate(data):
            found += absurd_values(v, prefix + (i,))
    elif isinstance(data, Real) and not isinstance(data, bool):
        value = float(data) if not isinstance(data, int) else data
        if isinstance(value, float) and not math.isfinite(value):
            found.append(f"{path_text(prefix)} = {value!r} (not finite)")
        elif _LENGTH.search(key) and abs(value) > POSITION_LIMIT_MM:
            found.append(f"{path_text(prefix)} = {value!r} (beyond ±{POSITION_LIMIT_MM:g} mm)")
        elif _SEED.search(key) and isinstance(value, int):
            if not 0 <= value < _INT_LIMIT:
                found.append(f"{path_text(prefix)} = {value!r} (seed outside [0, 2^63))")
        elif abs(value) > MAGNITUDE_LIMIT:
            found.append(f"{path_text(prefix)} = {value!r} (beyond ±{MAGNITUDE_LIMIT:g})")
    return found

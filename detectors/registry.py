"""The registry of vein-extraction methods: built-in ones and third-party plugins.

A method is a `Method`: a name, a pydantic parameter model (typed, validated, no unknown keys) and a
function `run(image, roi, params) -> VeinMap`. `get(name, **params)` validates the parameters and
returns a `Detector`, a callable `detector(image, mask=None) -> VeinMap` that checks its input, runs
the method, restricts the result to the ROI and records the method name and parameters.

Third-party packages join the leaderboard by declaring an entry point in the group
`veinbench.detectors` whose object is a `Method` with the entry point's name, e.g. in their
pyproject.toml:  [project.entry-points."veinbench.detectors"]  my_method = "my_pkg.veins:METHOD".
A plugin that fails to load is reported (a warning, and a clear error from `get`) but leaves the
other methods available.
"""
from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib.metadata import entry_points
from typing import Annotated, Any, Literal, get_args, get_origin

import annotated_types
import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from detectors.veinmap import VeinMap

#: The entry-point group third-party methods register under.
ENTRY_POINT_GROUP = "veinbench.detectors"

#: Modules that define the built-in methods; each has a tuple `METHODS` of `Method`.
BUILTIN_MODULES = (
    "detectors.methods.max_curvature",
    "detectors.methods.kmeans",
    "detectors.methods.fernandez2017",
    "detectors.methods.chen2013",
    "detectors.methods.repeated_line_tracking",
    "detectors.methods.wide_line",
    "detectors.methods.principal_curvature",
    "detectors.methods.hessian_filters",
    "detectors.learned.method",
)

#: Smallest image side accepted (pixels): every method needs a neighbourhood around each pixel.
MIN_SIDE_PX = 16


class Params(BaseModel):
    """Base class of a method's parameters: typed, validated, immutable, unknown keys refused."""

    model_config = ConfigDict(extra="forbid", frozen=True)


RunFunction = Callable[[np.ndarray, np.ndarray, Any], VeinMap]


@dataclass(frozen=True)
class Method:
    """A vein-extraction method.

    run(image, roi, params): `image` float32 (H, W) in [0, 1]; `roi` boolean (H, W), all True when the
    caller gave no mask; `params` an instance of `params`. Returns a `VeinMap` (method/params may be
    left empty: the `Detector` fills them in).
    """

    name: str
    run: RunFunction
    params: type[Params] = Params
    summary: str = ""


class Detector:
    """A method bound to validated parameters; call it as `detector(image, mask=None) -> VeinMap`."""

    def __init__(self, method: Method, params: Params) -> None:
        self.method = method
        self.params = params

    @property
    def name(self) -> str:
        return self.method.name

    def params_dict(self) -> dict[str, Any]:
        """The parameters as plain JSON-ready values (as recorded in results)."""
        return self.params.model_dump(mode="json")

    def __call__(self, image: np.ndarray, mask: np.ndarray | None = None) -> VeinMap:
        img = check_image(image)
        roi = check_mask(mask, img.shape)
        result = self.method.run(img, roi, self.params)
        if not isinstance(result, VeinMap) or result.mask.shape != img.shape:
            raise TypeError(f"method '{self.name}' must return a VeinMap of shape {img.shape}")
        centreline = None if result.centreline is None else result.centreline & roi
        return replace(result, mask=result.mask & roi, centreline=centreline, method=self.name, params=self.params_dict())

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params_dict().items())
        return f"Detector({self.name}: {args})"


def check_image(image: np.ndarray) -> np.ndarray:
    """The image as float32, or ValueError: it must be 2-D, floating point, finite, in [0, 1]."""
    arr = np.asarray(image)
    if arr.ndim != 2:
        raise ValueError(f"image: must be a 2-D grey-level array (H, W), got shape {arr.shape}")
    if min(arr.shape) < MIN_SIDE_PX:
        raise ValueError(f"image: each side must be at least {MIN_SIDE_PX} pixels, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.floating):
        raise ValueError(f"image: must be a float array with values in [0, 1], got dtype {arr.dtype}")
    lo, hi = float(np.min(arr)), float(np.max(arr))
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo < 0.0 or hi > 1.0:
        raise ValueError(f"image: values must be finite and lie in [0, 1], got min {lo} and max {hi}")
    return np.ascontiguousarray(arr, dtype=np.float32)


def check_mask(mask: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray:
    """The ROI as a boolean array (all True when None), or ValueError naming what is wrong."""
    if mask is None:
        return np.ones(shape, dtype=bool)
    arr = np.asarray(mask)
    if arr.dtype != bool or arr.shape != tuple(shape):
        raise ValueError(f"mask: must be a boolean array of the image's shape {tuple(shape)}, got {arr.dtype} {arr.shape}")
    if not arr.any():
        raise ValueError("mask: the region of interest is empty (no True pixel)")
    return arr


@dataclass(frozen=True)
class _Registry:
    methods: dict[str, Method]
    broken: dict[str, str]


def _discover_plugins(builtin: dict[str, Method]) -> tuple[dict[str, Method], dict[str, str]]:
    found: dict[str, Method] = {}
    broken: dict[str, str] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            if ep.name in builtin or ep.name in found:
                raise ValueError(f"the name '{ep.name}' is already taken")
            obj = ep.load()
            if not isinstance(obj, Method):
                raise TypeError(f"'{ep.value}' is a {type(obj).__name__}, not a detectors.Method")
            if obj.name != ep.name:
                raise ValueError(f"its Method is named '{obj.name}', not '{ep.name}'")
        except Exception as err:  # a broken plugin must not break the others
            broken[ep.name] = f"plugin '{ep.name}' ({ep.value}) failed to load: {type(err).__name__}: {err}"
            warnings.warn(broken[ep.name], RuntimeWarning, stacklevel=3)
            continue
        found[ep.name] = obj
    return found, broken


@lru_cache(maxsize=1)
def _registry() -> _Registry:
    builtin: dict[str, Method] = {}
    for module_name in BUILTIN_MODULES:
        for method in importlib.import_module(module_name).METHODS:
            builtin[method.name] = method
    plugins, broken = _discover_plugins(builtin)
    return _Registry(methods={**builtin, **plugins}, broken=broken)


def refresh() -> None:
    """Forget the discovered methods, so the next call looks for plugins again (after installing one)."""
    _registry.cache_clear()


def available() -> list[str]:
    """Names of the methods that can be used (built-ins and plugins that loaded), sorted."""
    return sorted(_registry().methods)


def plugin_errors() -> dict[str, str]:
    """Plugins that failed to load: name -> reason."""
    return dict(_registry().broken)


def method(name: str) -> Method:
    """The registered `Method` called `name` (ValueError if unknown or broken)."""
    reg = _registry()
    if name in reg.methods:
        return reg.methods[name]
    if name in reg.broken:
        raise ValueError(reg.broken[name])
    raise ValueError(f"method: unknown method '{name}'; available: {', '.join(sorted(reg.methods))}")


def get(name: str, **params: Any) -> Detector:
    """A `Detector` for method `name` with validated parameters (ValueError naming a bad one)."""
    spec = method(name)
    return Detector(spec, validate_params(spec, params))


def validate_params(spec: Method, params: dict[str, Any]) -> Params:
    """`spec.params(**params)`, with a validation failure turned into one clear ValueError."""
    try:
        return spec.params(**params)
    except ValidationError as err:
        first = err.errors()[0]
        if not first["loc"]:  # a rule across several parameters
            raise ValueError(f"{spec.name}: invalid parameters: {first['msg']}") from None
        field_name = str(first["loc"][0])
        where = field_name + "".join(f"[{i}]" for i in first["loc"][1:])
        fields = spec.params.model_fields
        if first["type"] == "extra_forbidden":
            allowed = ", ".join(fields) or "none"
            raise ValueError(f"{spec.name}: unknown parameter '{field_name}'; allowed parameters: {allowed}") from None
        allowed = describe_field(spec.params, field_name) if field_name in fields else ""
        raise ValueError(
            f"{spec.name}: parameter '{where}' = {first.get('input')!r} is invalid: {first['msg']}"
            + (f"; allowed: {allowed}" if allowed else "")
        ) from None


def _bounds(metadata: list[Any]) -> list[str]:
    out = []
    for constraint in metadata:
        for attr, symbol in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if isinstance(constraint, getattr(annotated_types, attr.capitalize())):
                out.append(f"{symbol} {getattr(constraint, attr)}")
        if isinstance(constraint, annotated_types.MinLen) and constraint.min_length:
            out.append(f"at least {constraint.min_length} values")
        if isinstance(constraint, annotated_types.MaxLen):
            out.append(f"at most {constraint.max_length} values")
        if hasattr(constraint, "metadata"):  # pydantic's FieldInfo inside Annotated[...]
            out.extend(_bounds(constraint.metadata))
    return out


def _type_name(annotation: Any) -> tuple[str, list[str]]:
    if get_origin(annotation) is Annotated:
        base, *extra = get_args(annotation)
        name, bounds = _type_name(base)
        return name, bounds + _bounds(extra)
    if get_origin(annotation) is Literal:
        return "one of " + ", ".join(repr(v) for v in get_args(annotation)), []
    if get_origin(annotation) is tuple:
        name, bounds = _type_name(get_args(annotation)[0])
        return f"tuple of {name}" + (f" each {' and '.join(bounds)}" if bounds else ""), []
    return getattr(annotation, "__name__", None) or str(annotation).replace("typing.", ""), []


def describe_field(model: type[Params], field_name: str) -> str:
    """A short human description of a parameter's type and range, e.g. 'float, > 0 and <= 50'."""
    info = model.model_fields[field_name]
    name, bounds = _type_name(info.annotation)
    bounds += _bounds(info.metadata)
    return name + (", " + " and ".join(bounds) if bounds else "")


def describe(name: str) -> str:
    """One line per parameter of method `name`: name, type/range and default."""
    spec = method(name)
    lines = [f"{spec.name}: {spec.summary}"]
    for field_name, info in spec.params.model_fields.items():
        lines.append(f"  {field_name}: {describe_field(spec.params, field_name)} (default {info.default!r})")
    return "\n".join(lines)

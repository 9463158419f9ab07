"""Turn a pydantic ValidationError into one readable ValueError line that names each field path.

Example: ``veins[1].radius_mm: must be in (0, 10] mm, got -1``.
"""
from __future__ import annotations

import re
import types
import typing
from typing import Any, Union

from pydantic import BaseModel, ValidationError

__all__ = ["SceneError", "describe"]

# A model-level check names its field first ("cx: must be ..."); it is joined to the path with a dot.
_NAMED_FIELD = re.compile(r"^[A-Za-z_]\w*(\[\d+\])*(\.[A-Za-z_]\w*(\[\d+\])*)*: ")


class SceneError(ValueError):
    """Bad scene input: the message lists every problem as `field.path: what is wrong`."""


def _strip(annotation: Any) -> Any:
    """Remove Annotated[...] and Optional[...] wrappers."""
    while True:
        origin = typing.get_origin(annotation)
        if origin is typing.Annotated:
            annotation = typing.get_args(annotation)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(args) != 1:
                return annotation
            annotation = args[0]
        else:
            return annotation


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _tagged_member(annotation: Any, tag: Any) -> Any:
    """The member of a discriminated union of models whose `kind` literal equals `tag`, else None."""
    if typing.get_origin(annotation) not in (Union, types.UnionType):
        return None
    for member in typing.get_args(annotation):
        member = _strip(member)
        if _is_model(member) and "kind" in member.model_fields:
            if tag in typing.get_args(member.model_fields["kind"].annotation):
                return member
    return None


def _walk(model: Any, loc: tuple[Any, ...]) -> tuple[str, type[BaseModel] | None]:
    """Printable path for a pydantic `loc`, and the model class that holds its last key."""
    path, current, owner = "", model, None
    for key in loc:
        current = _strip(current)
        member = _tagged_member(current, key)
        if member is not None:  # a discriminator tag pydantic inserts into the location
            current = member
            continue
        if isinstance(key, int):
            path += f"[{key}]"
            args = typing.get_args(current)
            if typing.get_origin(current) is tuple and args and args[-1] is not Ellipsis:
                current = args[key] if key < len(args) else None
            else:
                current = args[0] if args else None
            continue
        path += f".{key}" if path else str(key)
        if _is_model(current):
            owner = current
            field = current.model_fields.get(key)
            current = field.annotation if field else None
        elif typing.get_origin(current) is dict:
            current = typing.get_args(current)[1]
        else:
            current = None
    return path, owner


_BOUNDS = (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))


def _allowed(owner: type[BaseModel] | None, loc: tuple[Any, ...]) -> str:
    """The numeric bounds (`Field(gt=..., le=...)`) of the field that holds the last key of `loc`."""
    names = [k for k in loc if isinstance(k, str)]
    field = owner.model_fields.get(names[-1]) if owner is not None and names else None
    if field is None:
        return ""
    bounds = [f"{symbol} {getattr(c, attr):g}" for c in field.metadata for attr, symbol in _BOUNDS if hasattr(c, attr)]
    return f" (allowed: {', '.join(bounds)})" if bounds else ""


def _message(error: dict[str, Any], owner: type[BaseModel] | None) -> str:
    kind = error["type"]
    if kind == "finite_number":
        return f"must be a finite number{_allowed(owner, tuple(error['loc']))}, got {error['input']!r}"
    if kind == "extra_forbidden":
        allowed = ", ".join(owner.model_fields) if owner else "none"
        return f"unknown key (allowed keys: {allowed})"
    if kind == "missing":
        return "required field is missing"
    if kind in ("value_error", "assertion_error"):
        return str(error["ctx"]["error"])
    if kind.startswith("union_tag"):
        return error["msg"]
    return f"{error['msg']}, got {error['input']!r}"


def describe(err: ValidationError, model: Any) -> str:
    """One line listing every error of `err` (raised while validating `model`: a model class, or a
    type such as a discriminated union or a list of models) with its field path."""
    parts = []
    for error in err.errors():
        path, owner = _walk(model, tuple(error["loc"]))
        message = _message(error, owner)
        if error["type"].startswith("union_tag"):  # the problem is the tag field itself (e.g. `kind`)
            tag = str(error.get("ctx", {}).get("discriminator", "")).strip("'")
            path = f"{path}.{tag}" if path and tag else path or tag
        if not path:
            parts.append(message)
        elif _NAMED_FIELD.match(message):
            parts.append(f"{path}.{message}")
        else:
            parts.append(f"{path}: {message}")
    return "; ".join(parts)

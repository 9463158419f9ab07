"""Load, list and save scenes: YAML presets in `scenes/presets/`, or any YAML/JSON file.

A scene file may start from another preset with `extends: <preset name>`: the base preset's
top-level fields are used and each top-level field the file gives replaces the base's whole field.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import yaml

from .scene import Scene

__all__ = ["PRESET_DIR", "available_presets", "load_scene", "read_scene_data", "save_scene"]

#: Folder of the preset files; a preset's name is its file stem.
PRESET_DIR = Path(__file__).parent / "presets"
_SUFFIXES = (".yaml", ".yml", ".json")


def available_presets() -> list[str]:
    """Names of the presets shipped with the package, sorted."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def _locate(name_or_path: str | os.PathLike[str]) -> Path:
    text = os.fspath(name_or_path)
    path = Path(text)
    if path.suffix.lower() not in _SUFFIXES:
        if text not in available_presets():
            raise ValueError(f"scene: unknown preset {text!r}; available: {', '.join(available_presets())}")
        return PRESET_DIR / f"{text}.yaml"
    if not path.is_file():
        raise ValueError(f"scene: no such file {text!r}")
    return path


def read_scene_data(name_or_path: str | os.PathLike[str], _chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The plain scene data of a preset or file, with `extends` resolved (not yet validated)."""
    path = _locate(name_or_path)
    if path.resolve() in _chain:
        raise ValueError(f"scene file {path.name}: `extends` forms a cycle")
    text = path.read_text(encoding="utf-8")
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as err:
        raise ValueError(f"scene file {path.name}: not valid {path.suffix[1:].upper()}: {err}") from None
    if not isinstance(data, dict):
        raise ValueError(f"scene file {path.name}: must hold a mapping of scene fields, got {type(data).__name__}")
    base = data.pop("extends", None)
    if base is None:
        return data
    if not isinstance(base, str) or base not in available_presets():
        raise ValueError(f"scene file {path.name}: extends: unknown preset {base!r}; available: {available_presets()}")
    return {**read_scene_data(base, _chain + (path.resolve(),)), **data}


def load_scene(name_or_path: str | os.PathLike[str]) -> Scene:
    """A validated Scene from a preset name (see `available_presets()`) or a .yaml/.yml/.json path.

    Raises ValueError naming the bad field (or the unknown preset and the available ones).
    """
    return Scene.from_data(read_scene_data(name_or_path))


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> Path:
    """Write `scene` as YAML (or JSON for a .json path) atomically; returns the path."""
    path = Path(path)
    data = scene.model_dump()
    text = json.dumps(data, indent=2) if path.suffix.lower() == ".json" else yaml.safe_dump(data, sort_keys=False)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path

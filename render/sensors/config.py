"""Load sensor parameter files (YAML) into validated models.

A file's top-level `kind` selects the model: `camera` → `Sensor`, `stereo_pair` → `StereoPair`
(one `sensor:` block shared by both cameras, the right one's fixed patterns drawn with
`pattern_seed + 1`), `tof` → `TofCamera`. The presets live next to this module. Every number is
finite and bounded (the models forbid inf/NaN); a bad file raises one ValueError line naming the
field, e.g. `sensor 'goldeye_p032': emva.read_noise_e: Input should be greater than or equal to 0`.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import Field, TypeAdapter, ValidationError

from scenes.errors import describe

from .sensor import Sensor
from .stereo import StereoPair
from .tof import TofCamera

AnySensor = Annotated[Sensor | StereoPair | TofCamera, Field(discriminator="kind")]
_ADAPTER: TypeAdapter[Sensor | StereoPair | TofCamera] = TypeAdapter(AnySensor)


def available_sensors() -> list[str]:
    """Names of the sensor presets shipped with the package."""
    return sorted(p.name[: -len(".yaml")] for p in resources.files(__package__).iterdir() if p.name.endswith(".yaml"))


def _expand_stereo(data: dict[str, Any]) -> dict[str, Any]:
    shared = data.pop("sensor", None)
    if not isinstance(shared, dict):
        raise ValueError("sensor: a stereo_pair file needs a `sensor:` mapping shared by both cameras")
    name = data.get("name", "stereo")
    emva = shared.get("emva", {})
    right_emva = emva
    if isinstance(emva, dict):  # anything else is refused when the cameras are validated
        seed = emva.get("pattern_seed", 0)
        valid_seed = isinstance(seed, int) and not isinstance(seed, bool)
        right_emva = {**emva, "pattern_seed": seed + 1 if valid_seed else seed}
    data["left"] = {**shared, "kind": "camera", "name": f"{name}_left"}
    data["right"] = {**shared, "kind": "camera", "name": f"{name}_right", "emva": right_emva}
    return data


def sensor_from_mapping(data: dict[str, Any]) -> Sensor | StereoPair | TofCamera:
    """Validate a parsed parameter mapping (raises ValueError naming the bad field)."""
    if not isinstance(data, dict):
        raise ValueError(f"a sensor file must hold a mapping (got {type(data).__name__})")
    data = dict(data)
    if data.get("kind") == "stereo_pair" and "left" not in data:
        data = _expand_stereo(data)
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as err:
        name = data.get("name")
        prefix = f"sensor {name!r}: " if isinstance(name, str) else ""
        raise ValueError(prefix + describe(err, AnySensor)) from None


def load_sensor(name_or_path: str | Path) -> Sensor | StereoPair | TofCamera:
    """A preset by name (see `available_sensors`) or a YAML file by path."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        text = path.read_text()
    else:
        if str(name_or_path) not in available_sensors():
            raise ValueError(f"sensor must be one of {available_sensors()} or a .yaml path (got {name_or_path!r})")
        text = resources.files(__package__).joinpath(f"{name_or_path}.yaml").read_text()
    return sensor_from_mapping(yaml.safe_load(text))

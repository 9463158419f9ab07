"""The `Scene` model: site, layers, demographics, veins, rig and render settings, validated as a whole.

Beyond field ranges, validation resolves the geometry and checks that every vein lies inside one
layer and inside the site, that veins do not overlap (unless named as a junction), that names are
unique and that LEDs and cameras are outside the tissue.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

import materials
from materials import demographics

from . import overrides
from .anatomy import LAYER_NAMES, Demographics, Layers, Site, Vein
from .errors import SceneError, describe
from .fields import Name
from .geometry import SceneGeometry, build_geometry
from .layer_defaults import default_thickness_mm
from .rig import Camera, LedArray, StereoPair
from .settings import RenderSettings

__all__ = ["Scene", "SceneTissues"]

#: Body site passed to `materials.demographics.subcutaneous_fat_thickness_mm` for each region.
#: materials has one BMI model (forearm); using it for the wrist and hand is an assumption.
FAT_SITE = {
    "hand_dorsum": "forearm",
    "wrist_anterior": "forearm",
    "forearm_anterior": "forearm",
    "antecubital_fossa": "forearm",
}


#: Numeric `materials.Tissue` fields a layer's `tissue` mapping may override.
_TISSUE_KEYS = {f.name for f in dataclasses.fields(materials.Tissue)} - {"name", "scattering_model"}


@dataclasses.dataclass(frozen=True)
class SceneTissues:
    """Resolved `materials.Tissue` of each layer (in `LAYER_NAMES` order) and of each vein."""

    layers: tuple[materials.Tissue, ...]
    veins: tuple[materials.Tissue, ...]


def _unique(kind: str, names: list[str]) -> None:
    seen = set()
    for i, name in enumerate(names):
        if name in seen:
            raise ValueError(f"{kind}[{i}].name: {name!r} is used twice; names must be unique")
        seen.add(name)


class Scene(BaseModel):
    """A complete, validated scene (see the module docstring). Build with `Scene.from_data` or
    `scenes.load_scene` to get readable errors; change with `with_overrides`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: Name
    description: str = ""
    site: Site
    demographics: Demographics
    layers: Layers = Layers()
    veins: list[Vein] = []
    leds: list[LedArray] = []
    cameras: list[Camera] = []
    stereo_pairs: list[StereoPair] = []
    render: RenderSettings = RenderSettings()

    @classmethod
    def from_data(cls, data: Mapping[str, Any]) -> Scene:
        """Validate plain data (e.g. parsed YAML); raises SceneError naming each bad field."""
        try:
            return cls.model_validate(data)
        except ValidationError as err:
            name = data.get("name") if isinstance(data, Mapping) else None
            prefix = f"scene {name!r}: " if isinstance(name, str) else ""
            raise SceneError(prefix + describe(err, cls)) from None

    @model_validator(mode="after")
    def _consistent(self) -> Scene:
        _unique("veins", [v.name for v in self.veins])
        _unique("leds", [led.name for led in self.leds])
        _unique("cameras", [c.name for c in self.all_cameras()])
        polarised = [led.polarizer_deg is not None for led in self.leds]
        if any(polarised) and not all(polarised):
            i = polarised.index(not polarised[0])
            raise ValueError(f"leds[{i}].polarizer_deg: give a polariser on every LED array or on none "
                             f"(leds[0] has {'one' if polarised[0] else 'none'})")
        self.tissues()
        geometry = self.geometry()
        for i, led in enumerate(self.leds):
            self._check_outside(geometry, f"leds[{i}]", led.diode_positions_mm())
        for i, camera in enumerate(self.cameras):
            self._check_outside(geometry, f"cameras[{i}].position_mm", np.asarray([camera.position_mm]))
        for i, pair in enumerate(self.stereo_pairs):
            positions = np.asarray([c.position_mm for c in pair.cameras()])
            self._check_outside(geometry, f"stereo_pairs[{i}]", positions)
        return self

    @staticmethod
    def _check_outside(geometry: SceneGeometry, label: str, positions: np.ndarray) -> None:
        depth = geometry.depth_below_surface(positions)
        if np.any(depth >= 0):
            k = int(np.argmax(depth >= 0))
            raise ValueError(
                f"{label}: position {np.round(positions[k], 3).tolist()} mm is {depth[k]:.3f} mm inside the "
                "tissue; LEDs and cameras must be above the skin"
            )

    def all_cameras(self) -> list[Camera]:
        """Every camera: the single cameras, then the left and right camera of each stereo pair."""
        return list(self.cameras) + [c for pair in self.stereo_pairs for c in pair.cameras()]

    def layer_thicknesses_mm(self) -> dict[str, float]:
        """Thickness (mm) of epidermis, dermis and subcutaneous fat: given, else the region default
        (epidermis, dermis) or `subcutaneous_fat_thickness_mm(bmi, site)` (fat)."""
        region = self.site.region
        result = {}
        for name in LAYER_NAMES[:-1]:
            given = self.layers.spec(name).thickness_mm
            if given is not None:
                result[name] = given
            elif name == "subcutaneous_fat":
                result[name] = float(
                    demographics.subcutaneous_fat_thickness_mm(self.demographics.bmi, site=FAT_SITE[region])
                )
            else:
                result[name] = default_thickness_mm(region, name)
        return result

    def geometry(self) -> SceneGeometry:
        """The analytic layer and vein geometry (world mm) with vectorised queries."""
        return build_geometry(self.site, self.layer_thicknesses_mm(), self.veins)

    def tissues(self) -> SceneTissues:
        """`materials.Tissue` per layer (epidermal melanin from the Fitzpatrick type, then the
        layer's `tissue` overrides) and per vein (venous blood at the vein's saturation)."""
        blood = materials.tissue("venous_blood")
        veins = tuple(dataclasses.replace(blood, saturation=v.saturation) for v in self.veins)
        return SceneTissues(tuple(self._layer_tissue(name) for name in LAYER_NAMES), veins)

    def _layer_tissue(self, name: str) -> materials.Tissue:
        tissue = materials.tissue(name)
        if name == "epidermis":
            melanin = demographics.melanin_fraction(self.demographics.fitzpatrick)
            tissue = dataclasses.replace(tissue, melanin_fraction=float(melanin))
        changes = self.layers.spec(name).tissue
        unknown = sorted(set(changes) - _TISSUE_KEYS)
        if unknown:
            raise ValueError(f"layers.{name}.tissue: unknown keys {unknown} (allowed: {sorted(_TISSUE_KEYS)})")
        try:  # materials checks the values
            return dataclasses.replace(tissue, **changes)
        except ValueError as err:
            raise ValueError(f"layers.{name}.tissue: {err}") from None

    def resolved(self) -> Scene:
        """The same scene with every layer thickness written out (independent of the BMI model)."""
        data = self.model_dump()
        for name, thickness in self.layer_thicknesses_mm().items():
            data["layers"][name]["thickness_mm"] = thickness
        return Scene.from_data(data)

    def with_overrides(
        self,
        paths: Mapping[str, Any] | None = None,
        *,
        fitzpatrick: int | str | None = None,
        bmi: float | None = None,
        band_nm: float | None = None,
        led_angle_deg: float | None = None,
        led_distance_mm: float | None = None,
        led_power_mW_sr: float | None = None,
        polarizer_deg: float | None = None,
    ) -> Scene:
        """A re-validated copy with sweep parameters changed.

        `paths` sets fields by dotted path (`{"render.spp": 16, "veins[0].radius_mm": 1.5}`).
        `band_nm` moves every LED peak there and shifts the render bands with it;
        `led_angle_deg` / `led_distance_mm` turn / slide each LED array rigidly about its pivot
        (aim point, or where its direction meets z = 0) to that angle from the skin normal /
        that distance; `led_power_mW_sr` sets every diode's radiant intensity;
        `polarizer_deg` sets every camera polariser to the LED polariser angle plus this (90 = crossed).
        Raises SceneError/ValueError naming the parameter or field.
        """
        data = self.model_dump()
        for path, value in (paths or {}).items():
            overrides.set_path(data, path, value)
        if fitzpatrick is not None:
            data["demographics"]["fitzpatrick"] = fitzpatrick
        if bmi is not None:
            data["demographics"]["bmi"] = bmi
        if band_nm is not None:
            overrides.set_band(data, band_nm)
        if led_power_mW_sr is not None:
            overrides.set_led_power(data, led_power_mW_sr)
        if led_distance_mm is not None:
            overrides.set_led_distance(data, led_distance_mm)
        if led_angle_deg is not None:
            pivots = np.asarray(overrides.pivots(data))
            normals = self.geometry().surface_point_and_normal(pivots[:, 0], pivots[:, 1])[1]
            if np.any(np.isnan(normals)):
                raise ValueError("led_angle_deg: an LED pivot lies beyond the limb, where there is no skin normal")
            overrides.set_led_angle(data, led_angle_deg, normals)
        if polarizer_deg is not None:
            overrides.set_polarizer_relative(data, polarizer_deg)
        return Scene.from_data(data)

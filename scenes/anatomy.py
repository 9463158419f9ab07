"""Scene models for what is imaged: the skin site, the layer stack, demographics and veins.

World frame (mm): skin surface through the origin, z up out of the skin, x transverse, y along
the limb. Depths are positive distances below the local skin surface along its normal.
"""
from __future__ import annotations

from typing import Annotated, Literal, Union

from materials.demographics import BMI_RANGE, fitzpatrick_type
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, SerializerFunctionWrapHandler,
                      field_validator, model_serializer, model_validator)

from .fields import Name, SurfacePoint, Vec2, check_finite, interval
from .layer_defaults import Region
from .texture import SkinTexture

__all__ = [
    "PlanarSite",
    "ForearmSite",
    "Site",
    "LayerSpec",
    "MuscleSpec",
    "Layers",
    "Demographics",
    "Vein",
    "LAYER_NAMES",
    "VENOUS_SATURATION",
]

#: The layer stack, top to bottom; muscle is semi-infinite (planar) or the limb's core (forearm).
LAYER_NAMES = ("epidermis", "dermis", "subcutaneous_fat", "muscle")
#: Default venous oxygen saturation, equal to `materials.tissue("venous_blood").saturation`
#: (the mcxyz blood default; a peer-reviewed forearm venous SO2 is still a gap).
VENOUS_SATURATION = 0.75


#: Fitzpatrick skin type 1..6; Roman numerals 'I'..'VI' are read by materials and stored as int.
FitzpatrickType = Annotated[
    int, BeforeValidator(lambda v: fitzpatrick_type(v) if isinstance(v, str) else v), interval(1, 6)
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class _SiteModel(_Model):
    """A site: its optional `texture` (thin absorbing screens at the skin surface, scenes.texture)
    is left out of the dump when empty, so an untextured scene serialises as before it existed."""

    @model_serializer(mode="wrap")
    def _omit_empty_texture(self, handler: SerializerFunctionWrapHandler) -> dict:
        data = handler(self)
        if not self.texture:
            data.pop("texture", None)
        return data


class PlanarSite(_SiteModel):
    """A flat skin patch centred on the origin; layers are slabs below the plane z = 0."""

    kind: Literal["planar"]
    region: Region
    #: Patch extent (x, y) in mm; the patch spans [-x/2, x/2] x [-y/2, y/2].
    size_mm: Annotated[Vec2, Field(description="patch extent (x, y), mm")]
    #: Skin surface texture (melanin mottling, ink speckle), applied by the renderer.
    texture: list[SkinTexture] = []

    @field_validator("size_mm")
    @classmethod
    def _positive_size(cls, value: tuple[float, float]) -> tuple[float, float]:
        if not all(0 < v <= 1000 for v in value):
            raise ValueError(f"must be in (0, 1000] mm in x and y, got {list(value)}")
        return value


class ForearmSite(_SiteModel):
    """A limb as coaxial cylinders along y with axis through (x = 0, z = -radius); skin top at z = 0."""

    kind: Literal["forearm"]
    region: Region
    #: Outer (skin) radius, mm.
    radius_mm: Annotated[float, interval(5, 200, "mm"), Field(description="skin radius of the limb, [5, 200] mm")]
    #: Length along y, mm; the limb spans y in [-length/2, length/2].
    length_mm: Annotated[float, interval(0, 2000, "mm", lo_open=True),
                         Field(description="limb length along y, (0, 2000] mm")]
    #: Skin surface texture (melanin mottling, ink speckle), applied by the renderer.
    texture: list[SkinTexture] = []


Site = Annotated[Union[PlanarSite, ForearmSite], Field(discriminator="kind")]

_Thickness = Annotated[float, interval(0, 100, "mm", lo_open=True), Field(description="layer thickness, (0, 100] mm")]
#: A `materials.Tissue` override: finite here, its range checked by `materials`.
_TissueValue = Annotated[float, AfterValidator(check_finite)]


class LayerSpec(_Model):
    """One skin layer: thickness (None = documented default / from BMI) and tissue overrides.

    `tissue` maps `materials.Tissue` field names (e.g. `blood_fraction`) to values that replace the
    defaults of `materials.tissue(<layer name>)`.
    """

    thickness_mm: _Thickness | None = None
    tissue: dict[str, _TissueValue] = {}


class MuscleSpec(_Model):
    """The deepest layer (no thickness): only tissue overrides."""

    tissue: dict[str, _TissueValue] = {}


class Layers(_Model):
    """Epidermis, dermis, subcutaneous fat and muscle, top to bottom."""

    epidermis: LayerSpec = LayerSpec()
    dermis: LayerSpec = LayerSpec()
    #: Thickness None: from BMI via `materials.demographics.subcutaneous_fat_thickness_mm`.
    subcutaneous_fat: LayerSpec = LayerSpec()
    muscle: MuscleSpec = MuscleSpec()

    def spec(self, name: str) -> LayerSpec | MuscleSpec:
        """The spec of layer `name` (one of LAYER_NAMES)."""
        return getattr(self, name)


class Demographics(_Model):
    """Subject parameters that set epidermal melanin and subcutaneous-fat thickness (BMI in kg/m^2,
    range from `materials.demographics.BMI_RANGE`)."""

    fitzpatrick: FitzpatrickType
    bmi: Annotated[float, interval(*BMI_RANGE, "kg/m^2")]


class Vein(_Model):
    """A vein: a tube of venous blood around a centreline.

    `points` are control points (x_mm, y_mm, depth_mm): (x, y) pick the skin-surface point above
    the centre (world x, y, within ±10 m of the origin and, once placed, inside the site), depth is
    the centre's distance below that surface point along the surface normal, in (0, 100] mm. With
    `spline` the points are joined by a smooth curve, else by straight lines;
    both are sampled every `step_mm` where the site is curved or the line is a spline.
    """

    name: Name
    points: Annotated[list[SurfacePoint], Field(min_length=2)]
    radius_mm: Annotated[float, interval(0, 10, "mm", lo_open=True), Field(description="tube radius, (0, 10] mm")]
    #: Oxygen saturation of the blood, 0..1.
    saturation: Annotated[float, interval(0, 1)] = VENOUS_SATURATION
    spline: bool = False
    #: Longest sample spacing along the centreline: each sample is one capsule for the renderer.
    #: 2 mm keeps a chord within 2^2 / (8 R) = 0.014 mm of a 35 mm-radius arc; from 0.05 mm (the
    #: renderer simplifies centrelines to 0.01 mm), at most `MAX_CENTRELINE_SAMPLES` samples a vein.
    step_mm: Annotated[float, interval(0.05, 50, "mm"),
                       Field(description="longest centreline sample spacing, [0.05, 50] mm")] = 2.0
    #: Names of veins this one may touch or overlap (a junction, e.g. the median cubital vein).
    junction_with: list[Name] = []

    @field_validator("points")
    @classmethod
    def _distinct_neighbours(cls, points: list[tuple[float, float, float]]) -> list:
        for i in range(1, len(points)):
            if points[i] == points[i - 1]:
                raise ValueError(f"points {i - 1} and {i} are the same point {list(points[i])}")
        return points

    @model_validator(mode="after")
    def _no_self_junction(self) -> Vein:
        if self.name in self.junction_with:
            raise ValueError(f"junction_with: a vein cannot form a junction with itself ({self.name!r})")
        return self

"""Scene model for how to render: spectral bands, samples, skin-interface mode, path depth, seed."""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from .fields import interval

__all__ = ["RenderSettings"]


class RenderSettings(BaseModel):
    """Render settings: each band is rendered monochromatically and the frames are weighted by the
    LED spectrum x filter x sensor QE; `interface` picks the fast diffuse-transmission skin BSDF
    or the exact dielectric one; Russian roulette is off, so `max_depth` bounds every path."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    #: Wavelengths rendered, nm, strictly increasing, each in [470, 1700].
    bands_nm: Annotated[list[Annotated[float, interval(470, 1700, "nm")]], Field(min_length=1)] = [940.0]
    spp: Annotated[int, interval(1, 1 << 20)] = 64
    interface: Literal["fast", "exact"] = "fast"
    #: Longest path in scattering events (design card: truncation loss < 0.2 % at >= 3000, g = 0.9).
    max_depth: Annotated[int, interval(1, 1_000_000)] = 3000
    seed: Annotated[int, interval(0, 2**63 - 1)] = 0
    #: Similarity relation (g -> 0, mus -> mus (1 - g)): ~10x shorter paths; its error against
    #: full-g rendering is measured in tests/render (see NOTES.md).
    similarity: bool = False
    #: Lambertian albedo of the table under the limb and its depth below the skin top (mm; None:
    #: 25 mm under a planar patch, the limb's diameter under a forearm).
    table_albedo: Annotated[float, interval(0, 1)] = 0.2
    table_depth_mm: Annotated[float, interval(0, 1000, "mm", lo_open=True),
                              Field(description="depth of the table below the skin top, (0, 1000] mm")] | None = None

    @field_validator("bands_nm")
    @classmethod
    def _increasing(cls, bands: list[float]) -> list[float]:
        if any(b <= a for a, b in zip(bands, bands[1:])):
            raise ValueError(f"must be strictly increasing, got {bands}")
        return bands

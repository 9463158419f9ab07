"""Scene model for how to render: spectral bands, image estimator and its budgets, samples,
skin-interface mode, path depth, seed."""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .fields import interval

__all__ = ["KernelSettings", "RenderSettings"]


class KernelSettings(BaseModel):
    """Budgets of the `kernel` image estimator (`render.kernel_image`): photons of its tables, the
    chart grid (mm) and the sub-pixel samples per pixel. Defaults: ~0.1 % kernel noise and ~0.15 %
    shadow-profile noise per band on skin at 940 nm (results/kernel_validation.md)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    #: Photons of the vein-free reflectance kernel, over all batches.
    kernel_photons: Annotated[int, interval(2, 1e9)] = 2_000_000
    #: Photons per distance bin of each shadow profile (vein or patch edge), over all batches.
    profile_photons_per_bin: Annotated[int, interval(2, 1e9)] = 16_000
    #: Independent table batches: their spread is the per-pixel standard error.
    batches: Annotated[int, interval(2, 1024)] = 8
    #: Sub-pixel samples per pixel (the pixel footprint and the glare; not paths).
    sub_samples: Annotated[int, interval(1, 1024)] = 4
    cell_mm: Annotated[float, interval(0, 100, "mm", lo_open=True)] = 0.2
    kernel_half_width_mm: Annotated[float, interval(0, 100, "mm", lo_open=True)] = 15.0
    profile_fine_bin_mm: Annotated[float, interval(0, 100, "mm", lo_open=True)] = 0.2
    #: Each coarse profile bin is this many times the last one.
    profile_growth: Annotated[float, interval(1, 2)] = 1.2
    profile_reach_mm: Annotated[float, interval(0, 100, "mm", lo_open=True)] = 16.0
    #: Depth step (mm) between shadow profiles of a vein whose depth changes along its length.
    depth_step_mm: Annotated[float, interval(0, 100, "mm", lo_open=True)] = 0.25


class RenderSettings(BaseModel):
    """Render settings: each band is rendered monochromatically and the frames are weighted by the
    LED spectrum x filter x sensor QE; `interface` picks the fast diffuse-transmission skin BSDF
    or the exact dielectric one; Russian roulette is off, so `max_depth` bounds every path."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    #: Wavelengths rendered, nm, strictly increasing, each in [470, 1700].
    bands_nm: Annotated[list[Annotated[float, interval(470, 1700, "nm")]], Field(min_length=1)] = [940.0]
    #: Image estimator (`render.estimators`): `kernel` (Monte Carlo tables of the skin reused by
    #: every pixel; `fast` interface only) or `reference` (the brute-force walk); None: `kernel`
    #: with the fast interface, `reference` with the exact one (`render.estimators.estimator_name`).
    estimator: Literal["kernel", "reference"] | None = None
    kernel: KernelSettings = KernelSettings()
    #: Paths per pixel of the `reference` estimator (the kernel's sub-pixel samples are `kernel.sub_samples`).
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

    @model_validator(mode="after")
    def _kernel_needs_fast(self) -> "RenderSettings":
        if self.interface == "exact" and self.estimator == "kernel":
            raise ValueError("estimator: 'kernel' needs interface 'fast'; render interface 'exact' with "
                             "estimator 'reference'")
        return self


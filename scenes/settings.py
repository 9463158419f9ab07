"""Scene model for how to render: spectral bands, image estimator and its budgets, samples,
skin-interface mode, path depth, seed."""
from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .fields import interval

__all__ = ["KernelSettings", "RenderSettings", "MAX_BATCH_PHOTONS", "MAX_KERNEL_GRID_SIDE", "MIN_KERNEL_BATCH_PHOTONS",
           "MIN_PROFILE_BATCH_PHOTONS"]


#: Most photons one table batch walks at once (the lanes in flight of one walk): 2^22, a few hundred
#: MB of wavefront state, the scale `render.image.LANES_PER_PASS` gives a frame's passes.
MAX_BATCH_PHOTONS = 1 << 22
#: Most cells along a side of the kernel's grid, 2⌈kernel_half_width_mm / cell_mm⌉ + 1 (~10⁶ cells).
MAX_KERNEL_GRID_SIDE = 1001
#: Fewest photons per batch of the kernel and per bin and batch of a shadow profile: fewer leave a
#: batch's total at zero often enough to make the tables' ratios 0/0 (8 per profile bin did so).
MIN_KERNEL_BATCH_PHOTONS = 100
MIN_PROFILE_BATCH_PHOTONS = 32
#: Largest vein radius a scene holds (mm, `scenes.anatomy.Vein`): the widest shadow profile.
_WIDEST_VEIN_MM = 10.0


class KernelSettings(BaseModel):
    """Budgets of the `kernel` image estimator (`render.kernel_image`): photons of its tables, the
    chart grid (mm) and the sub-pixel samples per pixel. Defaults: ~0.1 % kernel noise and ~0.15 %
    shadow-profile noise per band on skin at 940 nm (results/kernel_validation.md).

    Lengths are bounded by the physics they sample: cells and bins from 0.05 mm (0.02 mm for the
    profile's fine bins; below a tenth of a pixel's footprint on the skin, finer than any gradient
    of diffuse light) to 2 mm (the kernel's own width at 1300 nm), reaches from 1 mm to 60 mm (the
    lateral reach of diffuse light in skin and fat, beyond which the kernel keeps the rest in one
    total); and the tables' memory by `MAX_BATCH_PHOTONS` and `MAX_KERNEL_GRID_SIDE`. Every batch
    walks at least `MIN_KERNEL_BATCH_PHOTONS` kernel photons and `MIN_PROFILE_BATCH_PHOTONS` per
    profile bin."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    #: Photons of the vein-free reflectance kernel, over all batches.
    kernel_photons: Annotated[int, interval(2, 1e9)] = 2_000_000
    #: Photons per distance bin of each shadow profile (vein or patch edge), over all batches.
    profile_photons_per_bin: Annotated[int, interval(2, 1e9)] = 16_000
    #: Independent table batches: their spread is the per-pixel standard error.
    batches: Annotated[int, interval(2, 64)] = 8
    #: Sub-pixel samples per pixel (the pixel footprint and the glare; not paths).
    sub_samples: Annotated[int, interval(1, 1024)] = 4
    cell_mm: Annotated[float, interval(0.05, 2, "mm")] = 0.2
    kernel_half_width_mm: Annotated[float, interval(1, 60, "mm")] = 15.0
    profile_fine_bin_mm: Annotated[float, interval(0.02, 2, "mm")] = 0.2
    #: Each coarse profile bin is this many times the last one.
    profile_growth: Annotated[float, interval(1, 2)] = 1.2
    profile_reach_mm: Annotated[float, interval(1, 60, "mm")] = 16.0
    #: Depth step (mm) between shadow profiles of a vein whose depth changes along its length.
    depth_step_mm: Annotated[float, interval(0.05, 10, "mm")] = 0.25

    def kernel_grid_side(self) -> int:
        """Cells along a side of the kernel's grid (`render.kernel_tally.tally_kernel`)."""
        return 2 * math.ceil(self.kernel_half_width_mm / self.cell_mm) + 1

    def profile_bins(self, radius_mm: float) -> int:
        """Distance bins of the shadow profile of a vein of `radius_mm`: as many as
        `render.kernel_image.profile_bin_edges` makes (fine bins to 2 mm past the wall, then each
        `profile_growth` times the last, out to radius + `profile_reach_mm`)."""
        fine = self.profile_fine_bin_mm
        edges = len(np.arange(0.0, radius_mm + 2.0 + fine / 2, fine))
        last, width = (edges - 1) * fine, fine
        while last < radius_mm + self.profile_reach_mm:
            width *= self.profile_growth
            last += width
            edges += 1
        return edges - 1

    @model_validator(mode="after")
    def _within_memory(self) -> "KernelSettings":
        for name, least in (("kernel_photons", MIN_KERNEL_BATCH_PHOTONS),
                            ("profile_photons_per_bin", MIN_PROFILE_BATCH_PHOTONS)):
            if getattr(self, name) < least * self.batches:
                raise ValueError(f"{name}: must be at least {least} per batch ({least * self.batches} for "
                                 f"{self.batches} batches), got {getattr(self, name)}")
        if self.kernel_photons > MAX_BATCH_PHOTONS * self.batches:
            raise ValueError(f"kernel_photons: must be at most {MAX_BATCH_PHOTONS} per batch "
                             f"({MAX_BATCH_PHOTONS * self.batches} for {self.batches} batches), got {self.kernel_photons}")
        bins = self.profile_bins(_WIDEST_VEIN_MM)
        most = MAX_BATCH_PHOTONS // bins * self.batches
        if self.profile_photons_per_bin > most:
            raise ValueError(f"profile_photons_per_bin: must be at most {most} ({MAX_BATCH_PHOTONS} photons per batch "
                             f"over the {bins} bins of a {_WIDEST_VEIN_MM:g} mm vein's profile), "
                             f"got {self.profile_photons_per_bin}")
        if self.kernel_grid_side() > MAX_KERNEL_GRID_SIDE:
            most_mm = (MAX_KERNEL_GRID_SIDE - 1) // 2 * self.cell_mm
            raise ValueError(f"kernel_half_width_mm: must be at most {most_mm:g} mm with cell_mm = {self.cell_mm:g} "
                             f"(a kernel grid of at most {MAX_KERNEL_GRID_SIDE} cells a side), "
                             f"got {self.kernel_half_width_mm:g}")
        return self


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


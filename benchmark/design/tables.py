"""Monte Carlo tables of one population member's skin in one band: what every design reuses.

The kernel estimator (`render.kernel_image`) writes the subsurface radiance as
L_sub(x) = A(x)·[(k ⊛ E)(x)]·Π S_v(d_v(x)). The vein-free kernel k and each vein's shadow S depend
on the band and the member's tissue (Fitzpatrick type → melanin, BMI → fat, vein depth and radius)
but not on the LEDs, the polarisers or the camera. So they are tallied once per (band, member),
with the renderer's own tallies (`render.kernel_tally`) on the study scene of
`benchmark.studies.study_scene` built for that member, and every design is then scored by
re-evaluating only the LED irradiance E (`benchmark.design.evaluate`).

Reduction kept per table (planar skin: k is radially symmetric):
- `ring_weight[j]`: ∫ k dA over the annulus `RING_EDGES_MM[j]..[j+1]` around the entry point
  (the chart cells by their centre's radius, the last ring taking the grid's corners), and
  `beyond`, the weight that landed outside the tally grid (it multiplies E at the point itself);
- `shadow[v]`: S averaged over the vein's footprint |d| < r (photons entering uniformly there),
  from correlated twin walks. The bins are the sorted vein radii of the member, so one tally
  serves every vein.
Each value is kept per batch, whose spread gives the table noise.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from benchmark.studies.parameters import StudySetting
from benchmark.studies.study_scene import StudyRig, study_scene
from render.kernel_image import KernelRenderer, KernelSettings
from render.kernel_tally import VeinSpec, tally_kernel, tally_vein_profiles

from .population import Member

__all__ = ["TableBudget", "MemberTables", "member_tables", "member_renderer", "RING_EDGES_MM", "ring_weights"]

#: Annuli (mm) of the kernel's radial reduction; the last reaches the grid's corners.
RING_EDGES_MM = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0,
                          15.0, 22.0])


@dataclass(frozen=True)
class TableBudget:
    """Photon budgets of the tables (per batch) and the kernel grid (mm)."""

    kernel_photons: int = 60_000
    shadow_photons_per_bin: int = 6_000
    batches: int = 2
    cell_mm: float = 0.25
    half_width_mm: float = 15.0

    def __post_init__(self) -> None:
        for name in ("kernel_photons", "shadow_photons_per_bin", "batches"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 2):
                raise ValueError(f"budget.{name}: must be an integer >= 2, got {value!r}")


@dataclass(frozen=True)
class MemberTables:
    """One member's tables in one band: per batch the ring weights (batches, rings), the weight
    beyond the grid (batches,), the kernel total T (batches,) and each vein's mean shadow over its
    footprint (batches, veins); the skin's refractive index; walk statistics."""

    band_nm: float
    member: int
    ring_weight: np.ndarray
    beyond: np.ndarray
    total: np.ndarray
    shadow: np.ndarray
    n_skin: float
    photons: int
    seconds: float


def ring_weights(density: np.ndarray, cell_mm: float) -> np.ndarray:
    """∫ k dA per annulus of `RING_EDGES_MM` from a kernel density grid (rows v, columns u, mm⁻²)
    centred on the entry point."""
    half = density.shape[-1] // 2
    c = (np.arange(density.shape[-1]) - half) * cell_mm
    radius = np.hypot(*np.meshgrid(c, c, indexing="ij"))
    ring = np.clip(np.searchsorted(RING_EDGES_MM, radius, side="right") - 1, 0, len(RING_EDGES_MM) - 2)
    return np.bincount(ring.ravel(), weights=density.ravel() * cell_mm**2, minlength=len(RING_EDGES_MM) - 1)


def member_renderer(member: Member, band_nm: float, rig: StudyRig = StudyRig(),
                    settings: KernelSettings | None = None, leds: list[dict] | None = None,
                    camera: dict | None = None) -> KernelRenderer:
    """A kernel renderer of the member's study scene (planar skin, its layers, its first vein along
    y through x = 0, or every vein side by side): the source of the tables and the previews.
    `leds`/`camera` replace the study scene's LED bars and camera (scene-schema dicts)."""
    rig = dataclasses.replace(rig, dermis_mm=member.dermis_mm)
    # the study scene is built with a thin shallow vein that fits any fat, then given the member's
    base = study_scene(StudySetting(band_nm=band_nm, fitzpatrick=member.fitzpatrick, bmi=member.bmi,
                                    depth_mm=0.075 + member.dermis_mm + 0.35, radius_mm=0.05), rig)
    end = rig.patch_mm / 2 - 1.0
    spacing = 20.0
    offsets = (np.arange(len(member.veins)) - (len(member.veins) - 1) / 2) * spacing
    paths = {"layers.subcutaneous_fat.thickness_mm": member.fat_mm, "veins": [
        {"name": f"vein{k}", "points": [[float(x), -end, v.depth_mm], [float(x), end, v.depth_mm]],
         "radius_mm": v.radius_mm} for k, (x, v) in enumerate(zip(offsets, member.veins))]}
    if leds is not None:
        paths["leds"] = leds
    if camera is not None:
        paths["cameras"] = [camera]
    scene = base.with_overrides(paths=paths)
    return KernelRenderer(scene, scene.cameras[0], settings=settings or KernelSettings(batches=2))


def member_tables(member: Member, band_nm: float, budget: TableBudget, seed: int,
                  rig: StudyRig = StudyRig()) -> MemberTables:
    """Tally the member's kernel rings and vein shadows in `band_nm` (module docstring)."""
    start = time.perf_counter()
    renderer = member_renderer(member, band_nm, rig)
    optics = renderer.optics(band_nm)
    renderer.surface.set_index(float(optics.n[0]))
    stack, surface = renderer.stack, renderer.surface
    max_depth = renderer.scene.render.max_depth
    kernel = tally_kernel(stack, optics, surface, budget.kernel_photons * budget.batches, budget.batches, seed,
                          budget.cell_mm, budget.half_width_mm, max_depth)
    side = np.shape(kernel.density)[-1]
    density = np.asarray(kernel.density, np.float64).reshape(budget.batches, side, side)
    beyond = np.asarray(kernel.beyond, np.float64).reshape(budget.batches)
    rings = np.stack([ring_weights(d, kernel.cell_mm) for d in density])
    total = rings.sum(axis=1) + beyond
    n_l = stack.n_layers
    specs = []
    for k, (tube, vein) in enumerate(zip(stack.veins, member.veins)):
        blood = tuple(float(np.asarray(a)[n_l + k]) for a in (optics.mua_mm, optics.mus_mm, optics.g, optics.n))
        specs.append(VeinSpec(blood, tube.layer, vein.depth_mm, vein.radius_mm))
    radii = np.unique([v.radius_mm for v in member.veins])
    edges = np.r_[0.0, radii]
    profiles = tally_vein_profiles(stack, optics, specs, np.array([float(total.mean())]), surface,
                                   budget.shadow_photons_per_bin,
                                   edges, budget.batches, seed + 1, max_depth)
    widths = np.diff(edges)
    shadow = np.empty((budget.batches, len(member.veins)))
    for k, (vein, profile) in enumerate(zip(member.veins, profiles)):
        inside = edges[1:] <= vein.radius_mm + 1e-9
        shadow[:, k] = (profile.shadow[:, inside] * widths[inside]).sum(axis=1) / widths[inside].sum()
    photons = kernel.photons + sum(p.photons for p in profiles)
    return MemberTables(band_nm, member.index, rings, beyond, total, shadow,
                        float(optics.n[0]), photons, time.perf_counter() - start)

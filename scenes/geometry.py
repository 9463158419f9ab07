"""Resolved, analytic scene geometry: layer boundaries, vein tubes as capsule chains, and
vectorised queries (surface point/normal, depth below the skin, layer, distance to each vein axis).

Layers are planes z = -depth (planar site) or cylinders of radius R - depth about the limb axis
(forearm site); `layer_tops_mm` holds the depth of the top of each layer (0 = skin surface).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline

from .anatomy import LAYER_NAMES, ForearmSite, PlanarSite, Vein
from .segments import point_segment_distance, segment_segment_distance
from .surfaces import CylinderSurface, PlanarSurface

__all__ = ["VeinTube", "SceneGeometry", "build_geometry", "sample_centreline", "MAX_CENTRELINE_SAMPLES"]

#: Most centreline samples (capsules + 1) one vein may have: bounds the work of the overlap check
#: and of the renderer (a 2000 mm vein sampled every 1 mm).
MAX_CENTRELINE_SAMPLES = 2001
#: Segments of one vein compared with another's in one NumPy block by the overlap check.
_OVERLAP_BLOCK = 256


@dataclass(frozen=True, eq=False)
class VeinTube:
    """One vein: world centreline polyline (N, 3) mm, radius, saturation and the layer holding it."""

    name: str
    points_mm: np.ndarray
    radius_mm: float
    saturation: float
    layer: str
    junction_with: tuple[str, ...] = ()

    @property
    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Capsule axes: (starts, ends), each (N - 1, 3) mm; every capsule has radius `radius_mm`."""
        return self.points_mm[:-1], self.points_mm[1:]

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (mm) from world points (..., 3) to this vein's centreline."""
        points = np.asarray(points, float)
        return point_segment_distance(points, *self.segments).reshape(points.shape[:-1])


@dataclass(frozen=True, eq=False)
class SceneGeometry:
    """Layer stack and vein tubes of a scene, with analytic queries in world mm."""

    site: Literal["planar", "forearm"]
    surface: PlanarSurface | CylinderSurface
    #: Depth (mm) of the top of each layer in `layer_names`; the skin surface is 0.
    layer_tops_mm: np.ndarray
    #: Site extent in world x and y: ((x_min, x_max), (y_min, y_max)) mm.
    extent_mm: tuple[tuple[float, float], tuple[float, float]]
    veins: tuple[VeinTube, ...]
    layer_names: tuple[str, ...] = LAYER_NAMES

    @property
    def layer_bottoms_mm(self) -> tuple[float, ...]:
        """Depth (mm) of the lower boundary of each layer; inf for the deepest (on a forearm: down
        to the axis)."""
        return tuple(float(t) for t in self.layer_tops_mm[1:]) + (math.inf,)

    @property
    def thicknesses_mm(self) -> dict[str, float]:
        """Thickness of each finite layer (all but the deepest), mm."""
        return {n: float(t) for n, t in zip(self.layer_names, np.diff(self.layer_tops_mm))}

    def surface_point_and_normal(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Skin point (..., 3) above world (x, y) and its outward unit normal (NaN off a forearm)."""
        return self.surface.point_and_normal(x, y)

    def depth_below_surface(self, points: np.ndarray) -> np.ndarray:
        """Depth (mm) below the skin along the surface normal; negative outside the tissue."""
        return self.surface.depth(points)

    def layer_index(self, points: np.ndarray) -> np.ndarray:
        """Index into `layer_names` of the layer holding each point (..., 3); -1 outside the tissue.
        A point exactly on a boundary belongs to the deeper layer."""
        depth = self.depth_below_surface(points)
        index = np.searchsorted(self.layer_tops_mm, depth, side="right") - 1
        return np.where(depth >= 0, index, -1)

    def vein_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (mm) from each point (..., 3) to each vein axis: (..., n_veins)."""
        points = np.asarray(points, float)
        if not self.veins:
            return np.zeros(points.shape[:-1] + (0,))
        return np.stack([vein.distance(points) for vein in self.veins], axis=-1)

    def vein_index(self, points: np.ndarray) -> np.ndarray:
        """Index of the vein whose tube holds each point (where tubes meet, the one it is deepest in); -1 if none."""
        distance = self.vein_distance(points)
        if distance.shape[-1] == 0:
            return np.full(distance.shape[:-1], -1)
        radii = np.array([vein.radius_mm for vein in self.veins])
        inside = distance - radii
        index = np.argmin(inside, axis=-1)
        return np.where(np.take_along_axis(inside, index[..., None], -1)[..., 0] < 0, index, -1)


def sample_centreline(vein: Vein, curved_site: bool) -> np.ndarray:
    """Centreline samples (M, 3) in surface coordinates (x_mm, y_mm, depth_mm).

    Splines (scipy CubicSpline over chord length, natural ends) and straight segments on a curved
    site are sampled at most `vein.step_mm` apart and keep every control point; straight segments
    on a plane are exact with the control points alone. More than MAX_CENTRELINE_SAMPLES samples
    raise ValueError (naming `step_mm`).
    """
    control = np.asarray(vein.points, float)
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(control, axis=0), axis=1))])
    if not (vein.spline or curved_site):
        return control
    count = max(2, math.ceil(chord[-1] / vein.step_mm) + 1)
    if count + len(control) > MAX_CENTRELINE_SAMPLES:
        raise ValueError(
            f"step_mm: a {chord[-1]:.1f} mm centreline sampled every {vein.step_mm:g} mm needs {count} samples, "
            f"with its {len(control)} control points more than {MAX_CENTRELINE_SAMPLES}; use a larger step_mm"
        )
    u = np.union1d(np.linspace(0.0, chord[-1], count), chord)
    if vein.spline and len(control) > 2:
        return CubicSpline(chord, control, bc_type="natural")(u)
    return np.stack([np.interp(u, chord, control[:, k]) for k in range(3)], axis=-1)


def _boundary_name(index: int) -> str:
    if index == 0:
        return "skin surface"
    return f"{LAYER_NAMES[index - 1]}/{LAYER_NAMES[index]} boundary"


def _check_inside(label: str, samples: np.ndarray, extent: tuple) -> None:
    (x_lo, x_hi), (y_lo, y_hi) = extent
    outside = (samples[:, 0] < x_lo) | (samples[:, 0] > x_hi) | (samples[:, 1] < y_lo) | (samples[:, 1] > y_hi)
    if np.any(outside):
        x, y = samples[np.argmax(outside), :2]
        raise ValueError(
            f"{label}: centreline point (x, y) = ({x:.2f}, {y:.2f}) mm lies outside the site extent "
            f"x in [{x_lo:g}, {x_hi:g}], y in [{y_lo:g}, {y_hi:g}] mm"
        )


def _place_vein(
    index: int, vein: Vein, surface: PlanarSurface | CylinderSurface, tops: np.ndarray, extent: tuple
) -> VeinTube:
    label = f"veins[{index}] ({vein.name!r})"
    _check_inside(label, np.asarray(vein.points, float), extent)  # control points first: sampling a far one is slow
    try:
        samples = sample_centreline(vein, surface.curved)
    except ValueError as err:
        raise ValueError(f"veins[{index}].{err}") from None
    _check_inside(label, samples, extent)
    if isinstance(surface, CylinderSurface) and np.any(samples[:, 2] + vein.radius_mm >= surface.radius_mm):
        raise ValueError(f"{label}: depth_mm + radius_mm must stay below site.radius_mm = {surface.radius_mm:g} mm")
    world = surface.to_world(samples[:, 0], samples[:, 1], samples[:, 2])
    shallow, deep = surface.depth_range(world[:-1], world[1:])
    top, bottom = float(shallow.min()) - vein.radius_mm, float(deep.max()) + vein.radius_mm
    crossed = np.flatnonzero((tops >= top) & (tops <= bottom))
    if crossed.size:
        b = int(crossed[0])
        raise ValueError(
            f"{label}: the tube spans depths {top:.3f}-{bottom:.3f} mm and reaches the {_boundary_name(b)} "
            f"at depth {tops[b]:.3f} mm; a vein must lie inside one layer"
        )
    layer = LAYER_NAMES[int(np.searchsorted(tops, top, side="right")) - 1]
    return VeinTube(vein.name, world, vein.radius_mm, vein.saturation, layer, tuple(vein.junction_with))


def _check_overlaps(veins: list[Vein], tubes: list[VeinTube]) -> None:
    names = [v.name for v in veins]
    for i, vein in enumerate(veins):
        for other in vein.junction_with:
            if other not in names:
                raise ValueError(f"veins[{i}].junction_with: unknown vein {other!r} (veins: {names})")
    for i in range(len(tubes)):
        for j in range(i + 1, len(tubes)):
            if names[j] in veins[i].junction_with or names[i] in veins[j].junction_with:
                continue
            limit = tubes[i].radius_mm + tubes[j].radius_mm
            a, b = tubes[i].points_mm, tubes[j].points_mm
            if np.any(a.min(0) - b.max(0) > limit) or np.any(b.min(0) - a.max(0) > limit):
                continue  # bounding boxes farther apart than the radii: no overlap possible
            (p0, p1), (q0, q1) = tubes[i].segments, tubes[j].segments
            rows = [slice(k, k + _OVERLAP_BLOCK) for k in range(0, len(p0), _OVERLAP_BLOCK)]
            gap = min(float(segment_segment_distance(p0[r], p1[r], q0, q1).min()) for r in rows)
            if gap <= limit:
                raise ValueError(
                    f"veins[{i}] ({names[i]!r}) and veins[{j}] ({names[j]!r}) overlap: their axes come "
                    f"{gap:.3f} mm apart, radii sum {limit:.3f} mm; move them apart or name each other in "
                    "junction_with"
                )


def build_geometry(
    site: PlanarSite | ForearmSite, thicknesses_mm: dict[str, float], veins: list[Vein]
) -> SceneGeometry:
    """Resolve a site, finite layer thicknesses (epidermis, dermis, subcutaneous_fat; mm) and veins
    into analytic geometry; raises ValueError naming the vein/boundary when a check fails."""
    tops = np.concatenate([[0.0], np.cumsum([thicknesses_mm[name] for name in LAYER_NAMES[:-1]])])
    if isinstance(site, ForearmSite):
        if tops[-1] >= site.radius_mm:
            raise ValueError(
                f"layers: epidermis + dermis + subcutaneous_fat = {tops[-1]:.2f} mm must be less than "
                f"site.radius_mm = {site.radius_mm:g} mm"
            )
        surface: PlanarSurface | CylinderSurface = CylinderSurface(site.radius_mm)
        extent = ((-site.radius_mm, site.radius_mm), (-site.length_mm / 2, site.length_mm / 2))
    else:
        surface = PlanarSurface()
        extent = ((-site.size_mm[0] / 2, site.size_mm[0] / 2), (-site.size_mm[1] / 2, site.size_mm[1] / 2))
    tubes = [_place_vein(i, vein, surface, tops, extent) for i, vein in enumerate(veins)]
    _check_overlaps(veins, tubes)
    return SceneGeometry(site.kind, surface, tops, extent, tuple(tubes))

"""The independent code's inputs from a veinbench scene: planar layer depths (scenes) and per-layer
and per-vein optical coefficients at one wavelength (materials) — the inputs, not the estimator."""
from __future__ import annotations

import numpy as np

import materials
from benchmark.independent_mc.medium import Cylinder, LayeredMedium
from scenes import LAYER_NAMES, Scene

#: Largest spread (mm) of a vein centreline's x or depth for it to count as straight along y.
STRAIGHT_TOLERANCE_MM = 1e-6


def scene_medium(scene: Scene, band_nm: float, with_vein: bool = True) -> LayeredMedium:
    """`LayeredMedium` of a planar scene at `band_nm` (nm), with its one straight vein along y as a
    `Cylinder` (if `with_vein` and the scene has one)."""
    geo = scene.geometry()
    if geo.site != "planar":
        raise ValueError(f"site.kind: the independent code models planar layers, got {geo.site!r}")
    tissues = scene.tissues()
    rows = [materials.optical_properties(t, band_nm) for t in tissues.layers]
    value = lambda row, k: float(np.asarray(getattr(row, k)))  # noqa: E731
    cylinder = None
    if with_vein and geo.veins:
        if len(geo.veins) > 1:
            raise ValueError(f"veins: the independent code models one vein, got {len(geo.veins)}")
        tube = geo.veins[0]
        pts = tube.points_mm
        if np.ptp(pts[:, 0]) > STRAIGHT_TOLERANCE_MM or np.ptp(pts[:, 2]) > STRAIGHT_TOLERANCE_MM:
            raise ValueError("veins[0].points: the independent code models a straight vein along y")
        blood = materials.optical_properties(tissues.veins[0], band_nm)
        cylinder = Cylinder(float(pts[0, 0]), float(-pts[0, 2]), float(tube.radius_mm), LAYER_NAMES.index(tube.layer),
                            value(blood, "mua_mm"), value(blood, "mus_mm"), value(blood, "g"), value(blood, "n"))
    return LayeredMedium(tuple(geo.layer_bottoms_mm), *(tuple(value(r, k) for r in rows)
                                                        for k in ("mua_mm", "mus_mm", "g", "n")), cylinder=cylinder)

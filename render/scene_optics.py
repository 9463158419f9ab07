"""From a `scenes.Scene` to what the walk needs: the analytic layer stack and, per band, the
optical coefficients of every region (layers then veins) from `materials`."""
from __future__ import annotations

import math

import numpy as np

import materials
from render.geometry import LayerStack, VeinTube
from scenes import LAYER_NAMES


#: Largest distance (mm) a simplified vein centreline may stray from the scene's sampled one.
CENTRELINE_TOLERANCE_MM = 0.01


def simplify_polyline(points: np.ndarray, tolerance_mm: float = CENTRELINE_TOLERANCE_MM) -> np.ndarray:
    """Fewest vertices of a polyline (N, 3) within `tolerance_mm` of it (Ramer–Douglas–Peucker).
    Each capsule costs the walk an intersection per step, so fewer segments render faster."""
    points = np.asarray(points, float)
    keep = np.zeros(len(points), bool)
    keep[[0, -1]] = True
    stack = [(0, len(points) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        ab = b - a
        t = np.clip((points[i + 1:j] - a) @ ab / max(ab @ ab, 1e-300), 0, 1)
        dist = np.linalg.norm(points[i + 1:j] - (a + t[:, None] * ab), axis=1)
        k = int(np.argmax(dist))
        if dist[k] > tolerance_mm:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return points[keep]


def layer_stack(scene) -> LayerStack:
    """The scene's tissue as a `LayerStack` (planar patch or forearm cylinder, with its veins)."""
    geo = scene.geometry()
    bottoms = tuple(float(x) for x in geo.layer_tops_mm[1:]) + (math.inf,)
    veins = tuple(VeinTube(simplify_polyline(v.points_mm), v.radius_mm, LAYER_NAMES.index(v.layer))
                  for v in geo.veins)
    (x_lo, x_hi), (y_lo, y_hi) = geo.extent_mm
    if geo.site == "forearm":
        radius = float(geo.surface.radius_mm)
        return LayerStack(bottoms, kind="cylinder", radius_mm=radius, half_extent_mm=(2 * radius, y_hi), veins=veins)
    return LayerStack(bottoms, kind="planar", half_extent_mm=(x_hi, y_hi), veins=veins)


def region_coefficients(scene, band_nm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(mua_mm, mus_mm, g, n) per region at one wavelength (nm): the four layers, then the veins."""
    tissues = scene.tissues()
    rows = [materials.optical_properties(t, band_nm) for t in (*tissues.layers, *tissues.veins)]
    return tuple(np.array([float(np.asarray(getattr(r, k))) for r in rows]) for k in ("mua_mm", "mus_mm", "g", "n"))

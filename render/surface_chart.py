"""Surface coordinates of the skin: a flat chart (u, v) in mm in which the vein-free tissue is
translation invariant.

* planar patch: (u, v) = (x, y) on the plane z = 0, normal +z;
* forearm cylinder (radius R about the y axis at z = −R): u = R·atan2(x, z + R) is the arc length
  from the top line, v = y; the normal points away from the axis. Rotations about the axis and
  shifts along it map the layered cylinder onto itself, so a kernel tallied at the top line holds
  at every (u, v).

A point below the surface has a depth h (mm) along the normal: −z on the plane, R − ρ on the
cylinder (ρ the distance from the axis).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfaceChart:
    """The chart of a `render.geometry.LayerStack` (kind "planar" or "cylinder")."""

    kind: str
    radius_mm: float = float("inf")

    @classmethod
    def of(cls, stack) -> "SurfaceChart":
        return cls(stack.kind, float(stack.radius_mm) if stack.kind == "cylinder" else float("inf"))

    def to_chart(self, points_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u, v, depth) in mm of world points (..., 3)."""
        p = np.asarray(points_mm, float)
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        if self.kind == "planar":
            return x, y, -z
        r = self.radius_mm
        return r * np.arctan2(x, z + r), y, r - np.hypot(x, z + r)

    def to_world(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Surface points (..., 3) and their outward unit normals at chart coordinates (u, v) mm."""
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        if self.kind == "planar":
            points = np.stack([u, v, np.zeros_like(u)], -1)
            normals = np.broadcast_to([0.0, 0.0, 1.0], points.shape).copy()
            return points, normals
        r = self.radius_mm
        phi = u / r
        normals = np.stack([np.sin(phi), np.zeros_like(u), np.cos(phi)], -1)
        points = np.stack([r * np.sin(phi), v, r * np.cos(phi) - r], -1)
        return points, normals

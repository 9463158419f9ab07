"""Analytic skin surfaces: a plane z = 0 and a cylinder along y with its top line at z = 0.

Each maps surface coordinates (x, y, depth) to world points, gives depth below the surface of
world points, and the exact depth range covered by line segments (for layer-containment checks).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlanarSurface", "CylinderSurface"]


@dataclass(frozen=True)
class PlanarSurface:
    """The skin plane z = 0 (normal +z); depth below it is -z."""

    curved = False

    def point_and_normal(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Surface points (..., 3) above world (x, y), and their unit outward normals (..., 3)."""
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        points = np.stack([x, y, np.zeros_like(x)], axis=-1)
        return points, np.broadcast_to([0.0, 0.0, 1.0], points.shape).copy()

    def depth(self, points: np.ndarray) -> np.ndarray:
        """Depth (mm) below the surface of world points (..., 3); negative above the skin."""
        return -np.asarray(points, float)[..., 2]

    def to_world(self, x: np.ndarray, y: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """World points `depth` mm below the surface point above (x, y): (..., 3)."""
        x, y, depth = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(depth, float))
        return np.stack([x, y, -depth], axis=-1)

    def depth_range(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Minimum and maximum depth over each segment starts[i]->ends[i] (depth is linear in z)."""
        d0, d1 = self.depth(starts), self.depth(ends)
        return np.minimum(d0, d1), np.maximum(d0, d1)


@dataclass(frozen=True)
class CylinderSurface:
    """A cylinder of radius `radius_mm` along y, axis through (x = 0, z = -radius_mm).

    Depth is radial: radius - distance from the axis. Surface points exist for |x| <= radius
    (the upper half); beyond, point_and_normal returns all-NaN points and normals.
    """

    radius_mm: float
    curved = True

    def _axis_offset(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, float)
        return np.stack([points[..., 0], points[..., 2] + self.radius_mm], axis=-1)

    def point_and_normal(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Surface points (..., 3) on the upper half above world (x, y), and unit outward normals."""
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        with np.errstate(invalid="ignore"):
            h = np.sqrt(self.radius_mm**2 - x**2)
        points = np.stack([x, y, h - self.radius_mm], axis=-1)
        normals = np.stack([x, np.zeros_like(x), h], axis=-1) / self.radius_mm
        off = np.isnan(h)
        points[off], normals[off] = np.nan, np.nan
        return points, normals

    def depth(self, points: np.ndarray) -> np.ndarray:
        """Radial depth (mm) below the skin of world points (..., 3); negative outside the limb."""
        return self.radius_mm - np.linalg.norm(self._axis_offset(points), axis=-1)

    def to_world(self, x: np.ndarray, y: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """World points `depth` mm below (along the normal) the surface point above (x, y)."""
        surface, normal = self.point_and_normal(x, y)
        return surface - np.asarray(depth, float)[..., None] * normal

    def depth_range(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact min/max radial depth over each segment: the distance from the axis is convex along
        a segment, so its maximum is at an end and its minimum is the 2-D point-segment distance."""
        a, b = self._axis_offset(starts), self._axis_offset(ends)
        axis = b - a
        length2 = (axis * axis).sum(-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.clip(np.where(length2 > 0, -(a * axis).sum(-1) / length2, 0.0), 0.0, 1.0)
        rho_min = np.linalg.norm(a + t[..., None] * axis, axis=-1)
        rho_max = np.maximum(np.linalg.norm(a, axis=-1), np.linalg.norm(b, axis=-1))
        return self.radius_mm - rho_max, self.radius_mm - rho_min

"""Kinematics of the 5-axis needle robot (Chen et al. 2013, Fig. 1b and Suppl. Fig. 2).

The gantry carries the needle's pivot at `pivot_mm + (x, y, 0)` (device frame, mm). The needle
points along d(θ, φ) = (cos θ sin φ, cos θ cos φ, −sin θ): θ is its elevation below the horizontal,
φ its azimuth from +y (along the limb) towards +x. The insertion axis slides it along d, so the tip
is at pivot + (reach + insertion)·d and the hub (the needle's back end) `needle_length_mm` behind.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .config import RobotSettings
from .hal import AXES

__all__ = ["NeedleKinematics", "NeedlePose", "needle_direction", "insertion_direction"]


def needle_direction(theta_deg: float, phi_deg: float) -> np.ndarray:
    """Unit needle direction (device frame) for elevation θ and azimuth φ (deg)."""
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return np.array([math.cos(t) * math.sin(p), math.cos(t) * math.cos(p), -math.sin(t)])


def insertion_direction(vein_tangent: np.ndarray, angle_deg: float) -> np.ndarray:
    """The needle direction `angle_deg` below the vein axis, in the vertical plane holding the axis
    (Suppl. Fig. 2: the trajectory follows the vessel at the incident angle θ_n-v)."""
    t = np.asarray(vein_tangent, float)
    t = t / np.linalg.norm(t)
    up = np.array([0.0, 0.0, 1.0]) - t[2] * t
    if np.linalg.norm(up) < 1e-9:
        raise ValueError("vein_tangent: a vertical vein has no insertion plane")
    up /= np.linalg.norm(up)
    a = math.radians(angle_deg)
    return math.cos(a) * t - math.sin(a) * up


@dataclass(frozen=True)
class NeedlePose:
    """Tip and hub (device frame, mm) and the unit direction hub → tip."""

    tip_mm: np.ndarray
    hub_mm: np.ndarray
    direction: np.ndarray


class NeedleKinematics:
    """Forward and inverse kinematics for `RobotSettings`."""

    def __init__(self, settings: RobotSettings) -> None:
        self.settings = settings
        self.pivot = np.asarray(settings.pivot_mm, float)

    def pose(self, joints: Mapping[str, float]) -> NeedlePose:
        """The needle for joint values {x, y (mm), theta, phi (deg), insertion (mm)}."""
        d = needle_direction(joints["theta"], joints["phi"])
        pivot = self.pivot + np.array([joints["x"], joints["y"], 0.0])
        tip = pivot + (self.settings.reach_mm + joints["insertion"]) * d
        return NeedlePose(tip, tip - self.settings.needle_length_mm * d, d)

    def angles(self, direction: np.ndarray) -> tuple[float, float]:
        """(θ, φ) in deg of a unit direction pointing down."""
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        return math.degrees(math.asin(-d[2])), math.degrees(math.atan2(d[0], d[1]))

    def quantise(self, axis: str, value: float) -> float:
        """`value` rounded to the axis's step."""
        step = self.settings.axes[axis].step
        return round(value / step) * step

    def solve(self, tip_mm: np.ndarray, direction: np.ndarray) -> dict[str, float]:
        """Joints that put the tip at `tip_mm` with the needle along `direction` (angles rounded to
        their steps first, then the gantry and insertion solved exactly for those angles)."""
        theta, phi = self.angles(direction)
        theta, phi = self.quantise("theta", theta), self.quantise("phi", phi)
        d = needle_direction(theta, phi)
        if d[2] >= 0:
            raise ValueError(f"theta: the needle must point down, got {theta:g} deg")
        along = (self.pivot[2] - tip_mm[2]) / -d[2]  # pivot-to-tip distance
        pivot = np.asarray(tip_mm, float) - along * d
        joints = {"x": pivot[0] - self.pivot[0], "y": pivot[1] - self.pivot[1], "theta": theta, "phi": phi,
                  "insertion": along - self.settings.reach_mm}
        return {axis: self.quantise(axis, joints[axis]) for axis in AXES}

    def out_of_range(self, joints: Mapping[str, float]) -> list[str]:
        """Descriptions of the joints outside their travel (empty when reachable)."""
        problems = []
        for axis in AXES:
            spec, value = self.settings.axes[axis], joints[axis]
            if not spec.lower - 1e-9 <= value <= spec.upper + 1e-9:
                problems.append(f"{axis} = {value:.3f} outside [{spec.lower:g}, {spec.upper:g}]")
        return problems

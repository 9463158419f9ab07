"""The simulated patient under the device: a scene whose arm may move relative to the device.

Device frame = the scene's world frame with the arm at rest (mm, z up out of the skin). When the
arm is displaced by `arm_offset_mm` in the device frame, the equivalent scene keeps the arm where
the preset puts it and moves the whole rig (cameras, stereo pairs, LED arrays) by -offset; an
arm-frame point is a device-frame point minus the offset. Moving the rig instead of the arm keeps
the forearm cylinder's axis where `scenes` puts it (x = 0), so a sideways slide is exact.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from scenes import Scene, SceneGeometry

__all__ = ["World", "translate_rig"]


def _shifted(point: Any, offset: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(point, float) + offset]


def translate_rig(scene: Scene, offset_mm: np.ndarray) -> Scene:
    """The scene with every camera, stereo pair and LED array moved rigidly by `offset_mm` (world mm)."""
    offset = np.asarray(offset_mm, float).reshape(3)
    if not np.any(offset):
        return scene
    data = scene.model_dump()
    for camera in data["cameras"]:
        camera["position_mm"] = _shifted(camera["position_mm"], offset)
        camera["look_at_mm"] = _shifted(camera["look_at_mm"], offset)
    for pair in data["stereo_pairs"]:
        pair["center_mm"] = _shifted(pair["center_mm"], offset)
        pair["look_at_mm"] = _shifted(pair["look_at_mm"], offset)
    for led in data["leds"]:
        if led.get("positions_mm") is not None:
            led["positions_mm"] = [_shifted(p, offset) for p in led["positions_mm"]]
        else:
            led["line"]["start_mm"] = _shifted(led["line"]["start_mm"], offset)
            led["line"]["end_mm"] = _shifted(led["line"]["end_mm"], offset)
        if led.get("aim_point_mm") is not None:
            led["aim_point_mm"] = _shifted(led["aim_point_mm"], offset)
    return Scene.from_data(data)


class World:
    """Ground truth shared by the mock devices: the scene at rest and the arm's current offset."""

    def __init__(self, scene: Scene) -> None:
        self.rest_scene = scene
        self.geometry: SceneGeometry = scene.geometry()
        self.arm_offset_mm = np.zeros(3)

    def move_arm(self, offset_mm: np.ndarray) -> None:
        """Put the arm `offset_mm` (device frame, mm) away from where it lay at the start."""
        self.arm_offset_mm = np.asarray(offset_mm, float).reshape(3).copy()

    def scene(self) -> Scene:
        """The scene as the cameras now see it (rig moved by minus the arm offset)."""
        return translate_rig(self.rest_scene, -self.arm_offset_mm)

    def to_arm(self, points_device_mm: np.ndarray) -> np.ndarray:
        """Device-frame points (..., 3) mm in the arm's (the rest scene's) frame."""
        return np.asarray(points_device_mm, float) - self.arm_offset_mm

    def depth_below_skin_mm(self, points_device_mm: np.ndarray) -> np.ndarray:
        """Depth (mm) below the skin of device-frame points; negative above it."""
        return self.geometry.depth_below_surface(self.to_arm(points_device_mm))

    def vein_at(self, points_device_mm: np.ndarray) -> np.ndarray:
        """Index of the vein tube holding each device-frame point, -1 outside every vein."""
        return self.geometry.vein_index(self.to_arm(points_device_mm))

    def distance_to_vein_axis_mm(self, point_device_mm: np.ndarray) -> tuple[float, int]:
        """(distance in mm, vein index) from a device-frame point to the nearest vein centreline."""
        distances = self.geometry.vein_distance(self.to_arm(np.asarray(point_device_mm, float).reshape(1, 3)))[0]
        index = int(np.argmin(distances))
        return float(distances[index]), index

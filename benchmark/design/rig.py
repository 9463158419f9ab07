"""A `Design` as hardware the renderer knows: LED arrays (scene schema), point lights, the skin
surface (`render.skin_interface.SkinSurface`) and the camera above the skin.

Layout: `arrays` linear arrays on a ring of `ring_radius_mm` at `height_mm` above the skin, array k
at azimuth 2πk/arrays, its `diodes_per_array` diodes `pitch_mm` apart along the ring's tangent;
every diode's optical axis is tilted `tilt_deg` from straight down towards the ring's axis
(tilt = atan(radius/height) aims at the centre). LED polarisers at 0 deg, the camera's at
`polarizer_deg` (relative; 90 = crossed) unless the design has no polarisers. The camera looks
straight down at the origin from `camera_height_mm`.
"""
from __future__ import annotations

import math

import numpy as np

import scenes
from render.lights import LightSampler, PointLights, polarizer_axis
from render.skin_interface import SkinSurface
from scenes.rig import look_at_rotation

from .space import Design

__all__ = ["led_arrays", "point_lights", "skin_surface", "camera_position", "camera_polarizer_axis"]


def led_arrays(design: Design) -> list[dict]:
    """The design's LED arrays as scene-schema dicts (`scenes.LedArray` fields)."""
    part = design.part
    out = []
    for k in range(design.arrays):
        phi = 2 * math.pi * k / design.arrays
        radial = np.array([math.cos(phi), math.sin(phi), 0.0])
        tangent = np.array([-math.sin(phi), math.cos(phi), 0.0])
        centre = design.ring_radius_mm * radial + np.array([0.0, 0.0, design.height_mm])
        offsets = (np.arange(design.diodes_per_array) - (design.diodes_per_array - 1) / 2) * design.pitch_mm
        tilt = math.radians(design.tilt_deg)
        axis = -math.sin(tilt) * radial - math.cos(tilt) * np.array([0.0, 0.0, 1.0])
        out.append({
            "name": f"array_{k:02d}", "positions_mm": [list(map(float, centre + o * tangent)) for o in offsets],
            "direction": list(map(float, axis)), "peak_nm": part.peak_nm, "fwhm_nm": part.fwhm_nm,
            "radiant_intensity_mW_sr": design.intensity_mW_sr(), "half_angle_deg": part.half_angle_deg,
            "diffuser_deg": design.diffuser_deg if design.diffuser_deg > 0 else None,
            "polarizer_deg": 0.0 if design.polarised else None})
    return out


def point_lights(design: Design) -> PointLights:
    """Every diode of the design (`render.lights.PointLights`, diffusers applied there)."""
    return PointLights.from_led_arrays([scenes.LedArray(**a) for a in led_arrays(design)])


def camera_position(design: Design) -> np.ndarray:
    """The camera's centre (mm, world)."""
    return np.array([0.0, 0.0, design.camera_height_mm])


def camera_polarizer_axis(design: Design) -> np.ndarray | None:
    """The camera polariser's transmission axis (world), None without polarisers."""
    if not design.polarised:
        return None
    rot = look_at_rotation(camera_position(design), np.zeros(3), np.array([0.0, 1.0, 0.0]))
    return polarizer_axis(rot[2], design.polarizer_deg % 180.0)


_SURFACES: dict[tuple, SkinSurface] = {}


def skin_surface(design: Design, n_skin: float, lights: PointLights | None = None) -> SkinSurface:
    """The `fast` skin interface lit by the design's diodes, seen through its camera polariser.
    One surface is kept per (index, polariser state) and given the design's diodes, so Dr.Jit's
    compiled kernels are reused from design to design."""
    sampler = LightSampler(lights or point_lights(design))
    key = (round(float(n_skin), 6), design.polarised, design.polarizer_deg if design.polarised else 0.0,
           design.camera_height_mm)
    if key not in _SURFACES:
        if len(_SURFACES) > 512:
            _SURFACES.clear()
        _SURFACES[key] = SkinSurface(sampler, "fast", 0.3, camera_polarizer_axis(design))
        _SURFACES[key].set_index(n_skin)
    surface = _SURFACES[key]
    surface.lights = sampler
    return surface

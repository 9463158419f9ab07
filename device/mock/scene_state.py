"""What a mock camera renders: the world's scene as the LED driver and polariser now set it, seen
through the camera's region of interest.

Radiance is linear in every LED's intensity, so only the *relative* drive pattern (which arrays are
on, in what proportion) changes the image's shape; the common scale is applied after rendering
(`lit_scene` returns it). A camera ROI is the same camera with a smaller sensor and the principal
point moved by the ROI's offset, so the rendered window is exactly those sensor pixels.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from scenes import Camera, Scene

__all__ = ["lit_scene", "roi_camera", "check_roi"]


def check_roi(roi_px: Sequence[int], width_px: int, height_px: int, name: str = "roi_px") -> tuple[int, int, int, int]:
    """(x0, y0, width, height) px inside a width×height sensor, or ValueError naming `name`."""
    if len(roi_px) != 4:
        raise ValueError(f"{name}: give (x0, y0, width, height) in px, got {list(roi_px)}")
    x0, y0, w, h = (int(v) for v in roi_px)
    if x0 < 0 or y0 < 0 or w < 16 or h < 16 or x0 + w > width_px or y0 + h > height_px:
        raise ValueError(f"{name}: must lie inside the {width_px}x{height_px} px sensor with width and height "
                         f">= 16 px, got {list(roi_px)}")
    return x0, y0, w, h


def roi_camera(camera: Camera, roi_px: Sequence[int]) -> Camera:
    """The camera reading out only the sensor window `roi_px` = (x0, y0, width, height) px."""
    x0, y0, w, h = check_roi(roi_px, camera.width_px, camera.height_px)
    if (x0, y0, w, h) == (0, 0, camera.width_px, camera.height_px):
        return camera
    if not (x0 <= camera.cx <= x0 + w - 1 and y0 <= camera.cy <= y0 + h - 1):
        raise ValueError(f"roi_px: the window {list(roi_px)} must contain the principal point "
                         f"({camera.cx:g}, {camera.cy:g}) px (the sensor model needs it inside the image)")
    return camera.model_copy(update={"width_px": w, "height_px": h, "cx": camera.cx - x0, "cy": camera.cy - y0})


def lit_scene(scene: Scene, channel_scale: Sequence[float], camera_polarizer_deg: float | None) -> tuple[Scene, float]:
    """(scene to render, radiance scale): LED array k at `channel_scale[k]` times its scene intensity
    (0 = off) and every camera polariser at `camera_polarizer_deg` (None: as the scene has it).

    The returned scene holds the arrays that are on, at intensities relative to the brightest;
    multiply its radiance by the returned scale. With every LED off the scale is 0 (and the scene
    is returned unchanged: nothing needs rendering)."""
    scale = np.asarray(channel_scale, float)
    if scale.shape != (len(scene.leds),) or np.any(scale < 0) or not np.all(np.isfinite(scale)):
        raise ValueError(f"channel_scale: give {len(scene.leds)} finite values >= 0 (one per LED array), got {scale.tolist()}")
    peak = float(scale.max()) if scale.size else 0.0
    data = scene.model_dump()
    if camera_polarizer_deg is not None:
        if not 0.0 <= camera_polarizer_deg < 180.0:
            raise ValueError(f"camera_polarizer_deg: must be in [0, 180) deg, got {camera_polarizer_deg:g}")
        for optics in [*data["cameras"], *(pair["camera"] for pair in data["stereo_pairs"])]:
            optics["polarizer_deg"] = float(camera_polarizer_deg)
    if peak == 0.0:
        return Scene.from_data(data), 0.0
    relative = scale / peak
    leds = []
    for led, r in zip(data["leds"], relative):
        if r > 0:
            if r != 1.0:
                led["radiant_intensity_mW_sr"] = led["radiant_intensity_mW_sr"] * float(r)
            leds.append(led)
    data["leds"] = leds
    return Scene.from_data(data), peak

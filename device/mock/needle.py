"""The needle drawn into a rendered frame by exact ray casting (what a camera sees of it).

The needle is an opaque steel capsule (radius = half its diameter) from hub to tip. Several rays
per pixel (a k×k grid) are cast from the camera; a ray that meets the needle before the skin (or
misses the skin) sees the needle, which reflects the LED light diffusely with `albedo` (its
depolarised part: the polarisation-keeping specular glint of the metal is taken as removed by the
crossed polarisers), so through polarisers it passes (T1 + T2)/2 at the LED and again at the camera.
The pixel is the coverage-weighted mean of needle and skin radiance, the needle's radiance taken at
the hit nearest the pixel centre, lit by each LED array as one source at its diodes' centroid (the
arrays are < 30 mm across at > 100 mm). The part inside the tissue is hidden by the skin; the
needle's shadow on the skin and its occlusion of LED light are not modelled.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

from render.image import camera_model
from render.lights import PointLights
from render.skin_interface import POLARIZER_T1, POLARIZER_T2
from render.truth import capsule_entry, skin_hit

__all__ = ["array_lights", "composite_needle"]

#: W mm⁻² sr⁻¹ → W m⁻² sr⁻¹.
_PER_MM2_TO_PER_M2 = 1e6


def _footprint(camera, hub: np.ndarray, tip: np.ndarray, margin_px: float) -> tuple[int, int, int, int] | None:
    """Pixel box (x0, y0, x1, y1) around the projected needle, or None if it is off the image."""
    rot, trans = camera.extrinsics()
    ends = np.stack([hub, tip]) @ rot.T + trans
    if np.any(ends[:, 2] <= 1.0):
        return None
    samples = np.linspace(0.0, 1.0, 9)[:, None]
    points = ends[0] + samples * (ends[1] - ends[0])
    model = camera_model(camera)
    uv, _ = cv2.projectPoints(points, np.zeros(3), np.zeros(3), model.matrix, model.dist_coeffs)
    uv = uv.reshape(-1, 2)
    x0, y0 = np.floor(uv.min(axis=0) - margin_px).astype(int)
    x1, y1 = np.ceil(uv.max(axis=0) + margin_px).astype(int)
    x0, y0 = max(x0, 0), max(y0, 0)
    x1, y1 = min(x1, camera.width_px - 1), min(y1, camera.height_px - 1)
    return None if x0 > x1 or y0 > y1 else (x0, y0, x1, y1)


def array_lights(scene) -> PointLights:
    """One point source per LED array: its diodes' centroid and mean axis, their summed intensity."""
    diodes = PointLights.from_led_arrays(scene.leds)
    counts = [len(led.diode_positions_mm()) for led in scene.leds]
    starts = np.cumsum([0] + counts[:-1])
    axes = np.add.reduceat(diodes.axes, starts)
    return PointLights(np.add.reduceat(diodes.positions_mm, starts) / np.asarray(counts)[:, None],
                       axes / np.linalg.norm(axes, axis=1, keepdims=True), np.add.reduceat(diodes.intensity_w_sr, starts),
                       diodes.exponent[starts], None if diodes.polarizer_axes is None else diodes.polarizer_axes[starts])


def _needle_radiance(points: np.ndarray, normals: np.ndarray, lights: PointLights, albedo: float,
                     polarisation: float) -> np.ndarray:
    """Lambertian radiance (W m⁻² sr⁻¹) of needle points lit by every diode."""
    to_light = lights.positions_mm[None, :, :] - points[:, None, :]
    dist = np.linalg.norm(to_light, axis=-1)
    direction = to_light / dist[..., None]
    cos_emit = np.clip(-np.einsum("pnk,nk->pn", direction, lights.axes), 0.0, None)
    cos_in = np.clip(np.einsum("pnk,pk->pn", direction, normals), 0.0, None)
    irradiance = (lights.intensity_w_sr * cos_emit**lights.exponent * cos_in / dist**2).sum(axis=1)
    return albedo / math.pi * irradiance * polarisation * _PER_MM2_TO_PER_M2


def composite_needle(radiance: np.ndarray, geometry, lights: PointLights, camera, hub_mm: np.ndarray,
                     tip_mm: np.ndarray, diameter_mm: float, albedo: float, supersample: int = 3) -> np.ndarray:
    """`radiance` (H×W, W m⁻² sr⁻¹, the skin without the needle) with the needle drawn in.

    `geometry` is the scene's `SceneGeometry`, `lights` its LEDs (`array_lights`),
    `camera` a posed `scenes.Camera` of the scene; hub and tip in the scene's world frame (mm)."""
    out = np.array(radiance, dtype=np.float64, copy=True)
    radius = diameter_mm / 2
    box = _footprint(camera, np.asarray(hub_mm, float), np.asarray(tip_mm, float), margin_px=3.0)
    if box is None:
        return out
    x0, y0, x1, y1 = box
    k = int(supersample)
    offsets = (np.arange(k) + 0.5) / k - 0.5
    v, u, dv, du = np.meshgrid(np.arange(y0, y1 + 1), np.arange(x0, x1 + 1), offsets, offsets, indexing="ij")
    pixels = np.stack([(u + du).ravel(), (v + dv).ravel()], axis=-1).astype(np.float64)
    model = camera_model(camera)
    normalised = cv2.undistortPoints(pixels.reshape(-1, 1, 2), model.matrix, model.dist_coeffs).reshape(-1, 2)
    rot, _ = camera.extrinsics()
    rays = np.concatenate([normalised, np.ones((len(normalised), 1))], axis=1) @ rot
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    origin = np.asarray(camera.position_mm, float)
    t_needle = capsule_entry(np.broadcast_to(origin, rays.shape).copy(), rays, np.asarray(hub_mm, float),
                             np.asarray(tip_mm, float), radius)
    t_skin, hit_skin, _ = skin_hit(geometry, origin, rays)
    sees_needle = np.isfinite(t_needle) & (~hit_skin | (t_needle < np.nan_to_num(t_skin, nan=np.inf)))
    if not np.any(sees_needle):
        return out
    shape = (y1 - y0 + 1, x1 - x0 + 1, k * k)
    hits = sees_needle.reshape(shape)
    coverage = hits.mean(axis=-1)
    # one radiance per covered pixel: at the hit nearest the pixel centre
    centre_rank = np.argsort(np.hypot(*np.meshgrid(offsets, offsets, indexing="ij")).ravel())
    ranked = hits[..., centre_rank]
    first = centre_rank[np.argmax(ranked, axis=-1)]
    covered = coverage > 0
    flat = (np.arange(shape[0] * shape[1]).reshape(shape[:2]) * k * k + first)[covered]
    points = origin + t_needle[flat, None] * rays[flat]
    axis = (tip_mm - hub_mm) / np.linalg.norm(tip_mm - hub_mm)
    along = np.clip((points - hub_mm) @ axis, 0.0, np.linalg.norm(tip_mm - hub_mm))
    normals = points - (hub_mm + along[:, None] * axis)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    unpolarised = (POLARIZER_T1 + POLARIZER_T2) / 2
    polarisation = (unpolarised if lights.polarizer_axes is not None else 1.0) * (
        unpolarised if camera.polarizer_deg is not None else 1.0)
    needle = np.zeros(shape[:2])
    needle[covered] = _needle_radiance(points, normals, lights, albedo, polarisation)
    window = out[y0:y1 + 1, x0:x1 + 1]
    out[y0:y1 + 1, x0:x1 + 1] = (1 - coverage) * window + coverage * needle
    return out

"""Exactly known test scenes for the geometry stage, rendered by NumPy ray casting.

Calibration targets seen through a distorted lens, a textured forearm-like cylinder seen by any camera
(stereo pairs with ground-truth depth), and needle images with a known tip. World frame as in the
project notes: mm, z up out of the skin, the forearm a cylinder along y with its top at z = 0; cameras
in OpenCV convention with ``X_cam = R X_world + t``.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from scipy import ndimage

from .calibration import CalibrationPattern
from .camera import CameraCalibration
from .distortion import undistort_pixels


def look_at(eye_mm: np.ndarray, target_mm: np.ndarray, up: np.ndarray = (0.0, 1.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Extrinsics ``(R, t)`` (world→camera) of a camera at ``eye_mm`` looking at ``target_mm``.

    ``up`` is the world direction that appears towards the top of the image.
    """
    eye = np.asarray(eye_mm, np.float64)
    forward = np.asarray(target_mm, np.float64) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, np.float64))
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("up must not be parallel to the viewing direction")
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    rotation = np.stack([right, down, forward])
    return rotation, -rotation @ eye


@lru_cache(maxsize=8)
def _camera_frame_rays(camera: CameraCalibration, supersample: int) -> np.ndarray:
    # Cached per camera object (CameraCalibration hashes by identity): undistortion is the slow step.
    width, height = camera.image_size
    offsets = (np.arange(supersample) + 0.5) / supersample - 0.5
    u = (np.arange(width)[:, None] + offsets[None, :]).ravel()
    v = (np.arange(height)[:, None] + offsets[None, :]).ravel()
    uu, vv = np.meshgrid(u, v)
    normalized = undistort_pixels(np.stack([uu, vv], axis=-1), camera, np.eye(3))
    rays = np.concatenate([normalized, np.ones(normalized.shape[:-1] + (1,))], axis=-1)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    rays.setflags(write=False)
    return rays


def camera_rays(
    camera: CameraCalibration, rotation: np.ndarray, translation_mm: np.ndarray, supersample: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame camera centre (3,) and unit ray directions (H·s, W·s, 3) through the pixel subsamples.

    Sample ``(i, j)`` of pixel ``(u, v)`` sits at ``u + (j + 0.5)/s − 0.5``; rays leave through the
    distorted lens (each sample position is undistorted first).
    """
    if supersample < 1:
        raise ValueError(f"supersample must be >= 1, got {supersample}")
    rotation = np.asarray(rotation, np.float64)
    directions = _camera_frame_rays(camera, int(supersample)) @ rotation  # R^T d for row vectors
    centre = -rotation.T @ np.asarray(translation_mm, np.float64)
    return centre, directions


def intersect_cylinder(origin: np.ndarray, directions: np.ndarray, radius_mm: float) -> np.ndarray:
    """Ray parameter (mm) of the first hit with the cylinder ``x² + (z + r)² = r²`` (axis along y), NaN if none."""
    ox, oz = origin[0], origin[2] + radius_mm
    dx, dz = directions[..., 0], directions[..., 2]
    a = dx * dx + dz * dz
    b = 2.0 * (ox * dx + oz * dz)
    c = ox * ox + oz * oz - radius_mm**2
    disc = b * b - 4.0 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(disc)
        near = (-b - root) / (2.0 * a)
        far = (-b + root) / (2.0 * a)
    t = np.where(near > 0, near, far)
    return np.where((disc >= 0) & (t > 0), t, np.nan)


def intersect_plane_z(origin: np.ndarray, directions: np.ndarray, z_mm: float) -> np.ndarray:
    """Ray parameter (mm) of the hit with the plane ``z = z_mm``, NaN if none ahead."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (z_mm - origin[2]) / directions[..., 2]
    return np.where(t > 0, t, np.nan)


class SmoothTexture:
    """Seeded band-limited random albedo on a plane, sampled at (a, b) in mm; values in [0.2, 0.8]."""

    def __init__(self, extent_mm: float, feature_mm: float = 1.0, texel_mm: float = 0.25, seed: int = 0) -> None:
        if extent_mm <= 0 or feature_mm <= 0 or texel_mm <= 0:
            raise ValueError("extent_mm, feature_mm and texel_mm must be > 0")
        n = int(np.ceil(2 * extent_mm / texel_mm)) + 1
        noise = ndimage.gaussian_filter(np.random.default_rng(seed).standard_normal((n, n)), feature_mm / texel_mm)
        noise = (noise - noise.mean()) / noise.std()
        self._grid = np.clip(0.5 + 0.12 * noise, 0.2, 0.8).astype(np.float32)
        self._extent = extent_mm
        self._texel = texel_mm

    def __call__(self, a_mm: np.ndarray, b_mm: np.ndarray) -> np.ndarray:
        rows = (np.asarray(b_mm) + self._extent) / self._texel
        cols = (np.asarray(a_mm) + self._extent) / self._texel
        return ndimage.map_coordinates(self._grid, [rows.ravel(), cols.ravel()], order=1, mode="nearest").reshape(
            np.shape(a_mm)
        )


def _box_average(samples: np.ndarray, supersample: int) -> np.ndarray:
    h, w = samples.shape[0] // supersample, samples.shape[1] // supersample
    return samples.reshape(h, supersample, w, supersample).mean(axis=(1, 3))


@dataclass(frozen=True)
class CylinderScene:
    """A textured forearm-like cylinder (top at z = 0) lying on a textured table at ``table_z_mm``."""

    radius_mm: float = 35.0
    table_z_mm: float = -70.0
    seed: int = 0
    light_direction: tuple[float, float, float] = (0.3, 0.2, 1.0)

    def hit_distance(self, origin: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ray parameter of the first hit (mm) and whether it is the cylinder (else the table)."""
        t_cyl = intersect_cylinder(origin, directions, self.radius_mm)
        t_table = intersect_plane_z(origin, directions, self.table_z_mm)
        on_cylinder = np.isfinite(t_cyl)
        return np.where(on_cylinder, t_cyl, t_table), on_cylinder

    def render(
        self, camera: CameraCalibration, rotation: np.ndarray, translation_mm: np.ndarray, supersample: int = 3
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Image (H, W) in [0, 1], camera-frame depth z (mm) at pixel centres, and the cylinder mask."""
        skin = SmoothTexture(4 * self.radius_mm, seed=self.seed)
        table = SmoothTexture(6 * self.radius_mm, feature_mm=2.0, seed=self.seed + 1)
        origin, directions = camera_rays(camera, rotation, translation_mm, supersample)
        t, on_cylinder = self.hit_distance(origin, directions)
        points = origin + t[..., None] * directions
        arc = self.radius_mm * np.arctan2(points[..., 0], points[..., 2] + self.radius_mm)
        normal = np.where(
            on_cylinder[..., None],
            np.stack([points[..., 0], np.zeros_like(arc), points[..., 2] + self.radius_mm], -1) / self.radius_mm,
            np.array([0.0, 0.0, 1.0]),
        )
        light = np.asarray(self.light_direction) / np.linalg.norm(self.light_direction)
        shade = 0.35 + 0.65 * np.clip(normal @ light, 0.0, 1.0)
        albedo = np.where(on_cylinder, skin(arc, points[..., 1]), table(points[..., 0], points[..., 1]))
        image = _box_average(np.nan_to_num(albedo * shade), supersample)

        centre_origin, centre_dirs = camera_rays(camera, rotation, translation_mm, 1)
        t_c, mask = self.hit_distance(centre_origin, centre_dirs)
        depth = t_c * (centre_dirs @ np.asarray(rotation, np.float64)[2])
        return image.astype(np.float32), depth, mask


def render_pattern(
    pattern: CalibrationPattern,
    camera: CameraCalibration,
    rotation: np.ndarray,
    translation_mm: np.ndarray,
    supersample: int = 4,
) -> np.ndarray:
    """8-bit view of a planar calibration board; board frame: first corner/centre at the origin, z = 0.

    ``rotation``/``translation_mm`` map board → camera. The board has a one-pitch white margin around
    the pattern; beyond it the background is mid-grey. Anti-aliased by ``supersample²`` box filtering.
    """
    rotation = np.asarray(rotation, np.float64)
    translation = np.asarray(translation_mm, np.float64)
    origin, directions = camera_rays(camera, rotation, translation, supersample)
    # Board plane is z = 0 in the board (here: world) frame.
    t = intersect_plane_z(origin, directions, 0.0)
    points = origin + np.nan_to_num(t)[..., None] * directions
    x, y = points[..., 0] / pattern.pitch_mm, points[..., 1] / pattern.pitch_mm
    if pattern.kind == "chessboard":
        # (columns + 1) × (rows + 1) squares around the inner corners, plus a one-square white margin.
        squares = (x >= -1) & (x < pattern.columns) & (y >= -1) & (y < pattern.rows)
        board = (x >= -2) & (x < pattern.columns + 1) & (y >= -2) & (y < pattern.rows + 1)
        dark = squares & ((np.floor(x) + np.floor(y)) % 2 == 0)
    else:
        board = (x >= -1) & (x < pattern.columns) & (y >= -1) & (y < pattern.rows)
        dx = x - np.clip(np.round(x), 0, pattern.columns - 1)
        dy = y - np.clip(np.round(y), 0, pattern.rows - 1)
        dark = np.hypot(dx, dy) < pattern.circle_radius_fraction
    sample = np.where(np.isfinite(t) & board, np.where(dark, 0.05, 0.95), 0.5)
    return np.clip(np.round(_box_average(sample, supersample) * 255), 0, 255).astype(np.uint8)


def render_needle(
    image_size: tuple[int, int],
    tip_xy: tuple[float, float],
    angle_rad: float,
    length_px: float,
    width_px: float = 4.0,
    taper_px: float = 6.0,
    contrast: float = 0.35,
    noise_sigma: float = 0.01,
    seed: int = 0,
    noise_seed: int | None = None,
) -> np.ndarray:
    """Float image in [0, 1] of a bright needle on skin-like background, tip at ``tip_xy`` (px).

    The shaft runs from the tip in direction ``angle_rad + π`` (image x right, y down) over
    ``length_px``; it tapers to a point over the last ``taper_px``. Edges are anti-aliased (1 px ramp).
    ``seed`` draws the background, ``noise_seed`` (default ``seed + 1``) the sensor noise, so that a
    sequence keeps its background while the noise changes per frame.
    """
    width, height = image_size
    background = cv2.GaussianBlur(
        np.random.default_rng(seed).standard_normal((height, width)).astype(np.float32), (0, 0), 12.0
    )
    background = 0.45 + 0.05 * background / max(float(background.std()), 1e-9)
    direction = np.array([np.cos(angle_rad), np.sin(angle_rad)])
    tip = np.asarray(tip_xy, np.float64)
    uu, vv = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    rel = np.stack([uu - tip[0], vv - tip[1]], axis=-1)
    along = -(rel @ direction)  # distance behind the tip along the shaft
    across = np.abs(rel @ np.array([-direction[1], direction[0]]))
    half_width = 0.5 * width_px * np.clip(along / taper_px, 0.0, 1.0)
    coverage = np.clip(half_width - across + 0.5, 0.0, 1.0) * np.clip(along + 0.5, 0.0, 1.0)
    coverage *= np.clip(length_px - along + 0.5, 0.0, 1.0)
    noise = np.random.default_rng(seed + 1 if noise_seed is None else noise_seed).normal(0.0, noise_sigma, (height, width))
    image = background + contrast * coverage + noise
    return np.clip(image, 0.0, 1.0).astype(np.float32)

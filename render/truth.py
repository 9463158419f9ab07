"""Ground truth from geometry alone (NumPy, float64, exact): what each camera pixel sees.

For every pixel centre the camera ray (OpenCV convention, lens distortion removed with
`render.sensors.pixel_rays`) is intersected with the skin exactly as the renderer does
(`render.image.CameraRenderer._skin_hit`: the planar patch z = 0 within the site extent, or the
first crossing of the forearm cylinder within its length). The ray's straight continuation below
the skin is then intersected with the vein tubes (the capsule chains of `scene.geometry().veins`):
the first tube it enters is the pixel's vein. Centrelines are projected with `cv2.projectPoints`
and drawn 1 px wide with `cv2.polylines`. Control points are skin points seen by every camera, as
the ten hand-measured points of Fernández & Armada 2017 (measured in the TOF camera's frame).

Lengths in mm, world frame z up out of the skin; camera frames x right, y down, z forward.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from render.image import camera_model
from render.sensors import pixel_rays
from scenes import Camera, Scene, SceneGeometry

#: Centreline pieces are at most this long on the image (px) before rasterising, so the drawn
#: polyline follows the distorted projection of each straight capsule axis.
CENTRELINE_PIECE_PX = 0.5
#: Most pieces one centreline segment is split into.
MAX_PIECES_PER_SEGMENT = 10_000
#: Pixels per block in the closest-centreline-point search (bounds memory to ~100 MB).
_BLOCK = 1 << 20


@dataclass(frozen=True)
class CameraTruth:
    """Per-pixel truth of one camera (H×W maps; NaN where undefined).

    roi: the pixel sees skin. surface_point_mm (H×W×3, world) and surface_normal (H×W×3, world,
    outward unit) of that skin point; surface_depth_mm: its OpenCV z in the camera frame.
    vein_id (uint16): 0 none, k = index + 1 of the first vein tube the ray's continuation below the
    skin enters; vein_depth_mm: distance along the ray from the skin point to that entry;
    vein_centre_depth_mm: depth below the skin of the vein centreline point nearest the entry.
    centreline_masks: per vein name, the 1 px wide projection of its 3-D centreline (bool H×W)."""

    camera: str
    roi: np.ndarray
    surface_point_mm: np.ndarray
    surface_normal: np.ndarray
    surface_depth_mm: np.ndarray
    vein_id: np.ndarray
    vein_depth_mm: np.ndarray
    vein_centre_depth_mm: np.ndarray
    centreline_masks: dict[str, np.ndarray]


@dataclass(frozen=True)
class ControlPoints:
    """Skin points seen by every camera: world coordinates (N×3 mm) and, per camera name, the
    camera-frame coordinates (N×3 mm, OpenCV) and pixel positions (N×2, (u, v), distorted).
    The points are pixel centres of `reference_camera` (the TOF camera when the scene has one)."""

    reference_camera: str
    world_mm: np.ndarray
    camera_mm: dict[str, np.ndarray]
    pixels: dict[str, np.ndarray]


def calibration(camera: Camera) -> dict[str, Any]:
    """OpenCV calibration of a `scenes.Camera`: K (3×3 px), dist (k1, k2, p1, p2, k3), R (3×3) and
    t (3, mm) with X_cam = R X_world + t, width/height (px), and `world_to_camera` (4×4)."""
    rot, trans = camera.extrinsics()
    world_to_camera = np.eye(4)
    world_to_camera[:3, :3] = rot
    world_to_camera[:3, 3] = trans
    return {"K": camera.intrinsic_matrix(), "dist": camera.distortion_coefficients(), "R": rot, "t": trans,
            "width": camera.width_px, "height": camera.height_px, "world_to_camera": world_to_camera}


def project_points(points_world_mm: np.ndarray, calib: dict[str, Any]) -> np.ndarray:
    """Pixel positions (N×2, distorted, OpenCV) of world points (N×3 mm) through `calibration()`."""
    pts = np.asarray(points_world_mm, float).reshape(-1, 3)
    if len(pts) == 0:
        return np.zeros((0, 2))
    rvec, _ = cv2.Rodrigues(calib["R"])
    uv, _ = cv2.projectPoints(pts, rvec, calib["t"], calib["K"], calib["dist"])
    return uv.reshape(-1, 2)


def world_rays(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Camera centre (3, world mm) and unit world directions (H×W×3) of the pixel-centre rays."""
    rot, _ = camera.extrinsics()
    return np.asarray(camera.position_mm, float), pixel_rays(camera_model(camera)) @ rot


def skin_hit(geometry: SceneGeometry, origin: np.ndarray,
             directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The renderer's skin intersection of rays origin + t·d (d unit, (..., 3)).

    Returns (t_mm, hit, t_inside_mm): distance to the skin (NaN on a miss) and how far the straight
    continuation stays inside the limb (inf for a planar patch, the chord for the forearm)."""
    o = np.asarray(origin, float)
    d = np.asarray(directions, float)
    (x_lo, x_hi), (y_lo, y_hi) = geometry.extent_mm
    with np.errstate(divide="ignore", invalid="ignore"):
        if geometry.site == "planar":
            t = -o[2] / d[..., 2]
            q = o + t[..., None] * d
            on_patch = (q[..., 0] >= x_lo) & (q[..., 0] <= x_hi) & (q[..., 1] >= y_lo) & (q[..., 1] <= y_hi)
            hit = (d[..., 2] < 0) & on_patch
            inside = np.full(t.shape, math.inf)
        else:
            radius = geometry.surface.radius_mm
            ox, oz = o[0], o[2] + radius
            a = d[..., 0] ** 2 + d[..., 2] ** 2
            b = ox * d[..., 0] + oz * d[..., 2]
            c = ox * ox + oz * oz - radius * radius
            disc = b * b - a * c
            root = np.sqrt(np.maximum(disc, 0.0))
            t = (-b - root) / a
            q = o + t[..., None] * d
            hit = (disc > 0) & (t > 0) & (q[..., 1] >= y_lo) & (q[..., 1] <= y_hi)
            inside = 2 * root / a
    return np.where(hit, t, np.nan), hit, np.where(hit, inside, np.nan)


def surface_normals(geometry: SceneGeometry, points_mm: np.ndarray) -> np.ndarray:
    """Outward unit skin normals (..., 3) at skin points (plane: +z; forearm: radial from the axis)."""
    pts = np.asarray(points_mm, float)
    if geometry.site == "planar":
        return np.broadcast_to([0.0, 0.0, 1.0], pts.shape).copy()
    radial = np.stack([pts[..., 0], np.zeros(pts.shape[:-1]), pts[..., 2] + geometry.surface.radius_mm], axis=-1)
    return radial / np.linalg.norm(radial, axis=-1, keepdims=True)


def capsule_entry(p: np.ndarray, d: np.ndarray, a: np.ndarray, b: np.ndarray, radius_mm: float) -> np.ndarray:
    """Distance along rays p + s·d (P×3, d unit) to where each first enters the capsule of axis a→b
    and radius `radius_mm`; NaN where the ray misses it or starts inside it."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    u = axis / length
    w = p - a
    dd = d @ u
    wu = w @ u
    dp = d - dd[:, None] * u
    wp = w - wu[:, None] * u
    qa = np.einsum("ij,ij->i", dp, dp)
    qb = np.einsum("ij,ij->i", wp, dp)
    qc = np.einsum("ij,ij->i", wp, wp) - radius_mm**2
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = qb * qb - qa * qc
        root = np.sqrt(np.maximum(disc, 0.0))
        parallel = qa < 1e-300
        c0 = np.where(parallel, np.where(qc <= 0, -np.inf, np.inf), (-qb - root) / qa)
        c1 = np.where(parallel, np.where(qc <= 0, np.inf, -np.inf), (-qb + root) / qa)
        c0 = np.where(parallel | (disc >= 0), c0, np.inf)
        c1 = np.where(parallel | (disc >= 0), c1, -np.inf)
        s0, s1 = -wu / dd, (length - wu) / dd
        along = (wu >= 0) & (wu <= length)
        slab_lo = np.where(dd != 0, np.minimum(s0, s1), np.where(along, -np.inf, np.inf))
        slab_hi = np.where(dd != 0, np.maximum(s0, s1), np.where(along, np.inf, -np.inf))
    lo = [np.maximum(c0, slab_lo)]
    hi = [np.minimum(c1, slab_hi)]
    for centre in (a, b):
        m = p - centre
        bb = np.einsum("ij,ij->i", m, d)
        disc_s = bb * bb - (np.einsum("ij,ij->i", m, m) - radius_mm**2)
        root_s = np.sqrt(np.maximum(disc_s, 0.0))
        lo.append(np.where(disc_s >= 0, -bb - root_s, np.inf))
        hi.append(np.where(disc_s >= 0, -bb + root_s, -np.inf))
    lo, hi = np.stack(lo), np.stack(hi)
    met = (lo <= hi) & (hi > 0)
    entry = np.where(met, lo, np.inf).min(axis=0)
    return np.where(np.isfinite(entry) & (entry > 0), entry, np.nan)


def _closest_on_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """The point of a polyline (M×3) nearest to each point (P×3)."""
    starts, axes = polyline[:-1], np.diff(polyline, axis=0)
    length2 = np.maximum(np.einsum("ij,ij->i", axes, axes), 1e-300)
    out = np.empty_like(points)
    step = max(1, _BLOCK // len(starts))
    for lo in range(0, len(points), step):
        rel = points[lo:lo + step, None, :] - starts[None]
        s = np.clip(np.einsum("psk,sk->ps", rel, axes) / length2, 0.0, 1.0)
        near = starts[None] + s[..., None] * axes[None]
        gap = np.einsum("psk,psk->ps", points[lo:lo + step, None, :] - near, points[lo:lo + step, None, :] - near)
        out[lo:lo + step] = near[np.arange(len(rel)), np.argmin(gap, axis=1)]
    return out


def field_radius(camera: Camera) -> float:
    """Largest undistorted normalised radius √(x² + y²)/z seen by any pixel centre of the camera."""
    rays = pixel_rays(camera_model(camera))
    return float(np.max(np.hypot(rays[..., 0], rays[..., 1]) / rays[..., 2]))


def _in_field(points_cam: np.ndarray, radius: float) -> np.ndarray:
    """Points (N×3, camera frame) in front of the camera and within the normalised field radius,
    where `cv2.projectPoints` is single-valued (far outside it a distortion polynomial folds back)."""
    z = points_cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.hypot(points_cam[:, 0], points_cam[:, 1]) / z
    return (z > 0) & (r <= radius * (1 + 1e-9))


def centreline_mask(polyline_mm: np.ndarray, camera: Camera) -> np.ndarray:
    """The 1 px wide (8-connected) image of a world polyline (M×3 mm) through the camera's lens.

    Each segment is split into pieces at most `CENTRELINE_PIECE_PX` long on the image; the parts in
    the camera's field are drawn with `cv2.polylines` (pixel centres at integer coordinates)."""
    calib = calibration(camera)
    rot, trans = calib["R"], calib["t"]
    cam = polyline_mm @ rot.T + trans
    scale = max(camera.fx, camera.fy)
    with np.errstate(divide="ignore", invalid="ignore"):
        z_near = np.maximum(np.minimum(cam[:-1, 2], cam[1:, 2]), 1e-6)
        length_px = np.linalg.norm(np.diff(polyline_mm, axis=0), axis=1) * scale / z_near
    pieces = np.clip(np.ceil(length_px / CENTRELINE_PIECE_PX), 1, MAX_PIECES_PER_SEGMENT).astype(int)
    dense = [polyline_mm[:1]]
    for k, n in enumerate(pieces):
        s = np.arange(1, n + 1)[:, None] / n
        dense.append(polyline_mm[k] + s * (polyline_mm[k + 1] - polyline_mm[k]))
    dense = np.concatenate(dense)
    keep = _in_field(dense @ rot.T + trans, field_radius(camera))
    mask = np.zeros((camera.height_px, camera.width_px), np.uint8)
    if keep.any():
        uv = np.zeros((len(dense), 2))
        uv[keep] = project_points(dense[keep], calib)
        fixed = np.rint(uv * 16).astype(np.int64)  # 4 fractional bits (shift=4)
        fixed = np.clip(fixed, -(1 << 26), 1 << 26).astype(np.int32)
        breaks = np.flatnonzero(np.diff(keep.astype(np.int8)) != 0) + 1
        for run, ok in zip(np.split(fixed, breaks), np.split(keep, breaks)):
            if ok[0]:
                cv2.polylines(mask, [run.reshape(-1, 1, 2)], False, 1, thickness=1, lineType=cv2.LINE_8, shift=4)
    return mask.astype(bool)


def camera_truth(scene: Scene, camera: Camera) -> CameraTruth:
    """Geometric truth of `camera` (a `scenes.Camera` of `scene`)."""
    geometry = scene.geometry()
    shape = (camera.height_px, camera.width_px)
    origin, dirs = world_rays(camera)
    t, roi, inside = skin_hit(geometry, origin, dirs)
    point = np.where(roi[..., None], origin + t[..., None] * dirs, np.nan)
    normal = np.full(shape + (3,), np.nan)
    normal[roi] = surface_normals(geometry, point[roi])
    rays_cam = pixel_rays(camera_model(camera))
    depth = np.where(roi, t * rays_cam[..., 2], np.nan)
    vein_id = np.zeros(shape, np.uint16)
    vein_depth = np.full(shape, np.nan)
    centre_depth = np.full(shape, np.nan)
    if geometry.veins and roi.any():
        p, d, limit = point[roi], dirs[roi], inside[roi]
        entries = np.full((len(geometry.veins), len(p)), np.inf)
        for k, vein in enumerate(geometry.veins):
            for a, b in zip(*vein.segments):  # scenes refuses repeated centreline points
                s = capsule_entry(p, d, a, b, vein.radius_mm)
                entries[k] = np.fmin(entries[k], np.where(s <= limit, s, np.nan))
        first = np.argmin(entries, axis=0)
        best = entries[first, np.arange(len(p))]
        met = np.isfinite(best)
        ids = np.where(met, first + 1, 0).astype(np.uint16)
        centre = np.full(len(p), np.nan)
        for k, vein in enumerate(geometry.veins):
            sel = ids == k + 1
            if sel.any():
                entry_points = p[sel] + best[sel, None] * d[sel]
                centre[sel] = geometry.depth_below_surface(_closest_on_polyline(entry_points, vein.points_mm))
        vein_id[roi] = ids
        vein_depth[roi] = np.where(met, best, np.nan)
        centre_depth[roi] = centre
    masks = {vein.name: centreline_mask(vein.points_mm, camera) for vein in geometry.veins}
    return CameraTruth(camera.name, roi, point, normal, depth, vein_id, vein_depth, centre_depth, masks)


def centrelines(scene: Scene) -> dict[str, np.ndarray]:
    """3-D vein centrelines: world polyline (N×3 mm) per vein name."""
    return {vein.name: vein.points_mm.copy() for vein in scene.geometry().veins}


def _visible(points_world: np.ndarray, normals: np.ndarray, camera: Camera) -> np.ndarray:
    """Skin points seen by `camera`: facing it, in its field and projected inside the image (the
    skin is convex, so a facing point is not hidden by other skin)."""
    calib = calibration(camera)
    facing = np.einsum("ij,ij->i", np.asarray(camera.position_mm) - points_world, normals) > 0
    ok = facing & _in_field(points_world @ calib["R"].T + calib["t"], field_radius(camera))
    uv = np.full((len(points_world), 2), np.nan)
    uv[ok] = project_points(points_world[ok], calib)
    inside = ((uv[:, 0] >= -0.5) & (uv[:, 0] <= camera.width_px - 0.5)
              & (uv[:, 1] >= -0.5) & (uv[:, 1] <= camera.height_px - 0.5))
    return ok & inside


def control_points(scene: Scene, truths: dict[str, CameraTruth], n: int = 10,
                   seed: int | np.random.SeedSequence = 0) -> ControlPoints:
    """`n` distinct skin points seen by every camera in `truths` (name → truth), drawn with `seed`
    among the pixel centres of the reference camera: the first TOF camera, else the first camera."""
    if not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n_control_points: must be an integer >= 0, got {n!r}")
    cameras = {c.name: c for c in scene.all_cameras() if c.name in truths}
    if not cameras:
        raise ValueError("truths: give the truth of at least one camera of the scene")
    reference = next((c for c in cameras.values() if c.kind == "tof"), next(iter(cameras.values())))
    ref = truths[reference.name]
    rows, cols = np.nonzero(ref.roi)
    points, normals = ref.surface_point_mm[rows, cols], ref.surface_normal[rows, cols]
    common = np.ones(len(rows), bool)
    for camera in cameras.values():
        if camera.name != reference.name:
            common &= _visible(points, normals, camera)
    available = int(common.sum())
    if n > available:
        raise ValueError(f"n_control_points: the cameras see {available} skin pixels of {reference.name!r} in common; "
                         f"must be in [0, {available}], got {n}")
    chosen = np.sort(np.random.default_rng(seed).choice(np.flatnonzero(common), size=n, replace=False))
    world = points[chosen]
    camera_mm, pixels = {}, {}
    for camera in cameras.values():
        calib = calibration(camera)
        camera_mm[camera.name] = world @ calib["R"].T + calib["t"]
        pixels[camera.name] = project_points(world, calib)
    pixels[reference.name] = np.stack([cols[chosen], rows[chosen]], axis=1).astype(float)
    return ControlPoints(reference.name, world, camera_mm, pixels)

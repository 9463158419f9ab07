"""Render what one camera sees in one wavelength band: absolute radiance (W m⁻² sr⁻¹) per pixel.

Each camera sample is a ray through a jittered position in its pixel (OpenCV pixel centres at
integer coordinates; lens distortion through a grid of undistorted pixel corners). A ray that
meets the skin contributes the LED glare reflected by the surface and starts a random walk into
the tissue, which scores LED light each time it reaches the surface from inside. A ray that misses
the limb sees the table beneath it (Lambertian, directly lit). A textured skin (`site.texture`)
adds thin absorbing screens at the surface (`render.texture`, applied by the skin interface).
Samples are split into passes, which give a progress bar and a per-pixel standard error. With
`f_mod_hz` the optical path length of every contribution is kept as a phasor for time-of-flight
cameras.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from render.backend import dr, mi
from render.geometry import Geometry
from render.lights import LightSampler, PointLights, polarizer_axis
from render.scene_optics import layer_stack, region_coefficients
from render.sensors.camera_model import CameraModel, UNDISTORT_CRITERIA
from render.skin_interface import SkinSurface
from render.texture import SkinScreen
from render.walk import C_MM_PER_S, Photons, RegionOptics, Walker

import cv2

#: Depth of the table below the skin top for a planar patch unless the scene says (mm; a hand is
#: ~20-30 mm thick).
TABLE_DEPTH_PLANAR_MM = 25.0
#: Radiance unit conversion: W mm⁻² sr⁻¹ → W m⁻² sr⁻¹.
PER_MM2_TO_PER_M2 = 1e6
#: Camera samples per pass (lanes in flight), sized for a few hundred MB of wavefront state.
LANES_PER_PASS = 1 << 21


@dataclass
class BandImage:
    """One band as one camera sees it. Radiance in W m⁻² sr⁻¹ for every LED at full intensity at
    this wavelength; `stderr` is the per-pixel standard error of `radiance` over passes. For a TOF
    render, `phasor_re`/`phasor_im` are the radiance-weighted cos/sin of the path phase. `passes`
    (n, H, W): the radiance of each of the n independent passes (batches) whose mean is `radiance`;
    errors of quantities averaged over many pixels come from their spread, since the pixels of one
    pass can be correlated (they are with the kernel estimator)."""

    band_nm: float
    radiance: np.ndarray
    subsurface: np.ndarray
    glare: np.ndarray
    background: np.ndarray
    stderr: np.ndarray
    phasor_re: np.ndarray | None
    phasor_im: np.ndarray | None
    stats: dict
    passes: np.ndarray | None = None


def camera_model(camera) -> CameraModel:
    """The sensors package's intrinsics/distortion model of a `scenes.Camera`."""
    return CameraModel(width=camera.width_px, height=camera.height_px, fx=camera.fx, fy=camera.fy,
                       cx=camera.cx, cy=camera.cy, k1=camera.k1, k2=camera.k2, p1=camera.p1, p2=camera.p2,
                       k3=camera.k3)


def corner_grid(camera) -> np.ndarray:
    """Undistorted normalised image coordinates (H+1, W+1, 2) of the pixel corners."""
    model = camera_model(camera)
    v, u = np.mgrid[0:camera.height_px + 1, 0:camera.width_px + 1].astype(np.float64) - 0.5
    pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    if not np.any(model.dist_coeffs):
        xn = (pts[:, 0, 0] - camera.cx) / camera.fx
        yn = (pts[:, 0, 1] - camera.cy) / camera.fy
        return np.stack([xn, yn], axis=1).reshape(camera.height_px + 1, camera.width_px + 1, 2)
    out = cv2.undistortPoints(pts, model.matrix, model.dist_coeffs, criteria=UNDISTORT_CRITERIA)
    return out.reshape(camera.height_px + 1, camera.width_px + 1, 2)


class CameraRenderer:
    """Renders bands of one scene through one camera; kernels are reused from band to band."""

    def __init__(self, scene, camera, interface: str | None = None, lights: PointLights | None = None,
                 f_mod_hz: float = 0.0, roughness: float = 0.3, similarity: bool | None = None):
        self.scene = scene
        self.camera = camera
        self.interface = interface or scene.render.interface
        self.similarity = scene.render.similarity if similarity is None else similarity
        self.stack = layer_stack(scene)
        self.geometry = Geometry(self.stack)
        self.lights = lights or PointLights.from_led_arrays(scene.leds)
        cam_pol = None
        if camera.polarizer_deg is not None:
            rot, _ = camera.extrinsics()
            cam_pol = polarizer_axis(rot[2], camera.polarizer_deg)
        self.surface = SkinSurface(LightSampler(self.lights), self.interface, roughness, cam_pol,
                                   SkinScreen.from_scene(scene, self.stack))
        self.f_mod_hz = f_mod_hz
        self.k_mod = 2 * math.pi * f_mod_hz / C_MM_PER_S
        self.walker = Walker(self.geometry, self.optics(scene.render.bands_nm[0]), self.surface,
                             max_depth=scene.render.max_depth, f_mod_hz=f_mod_hz)
        rot, trans = camera.extrinsics()
        self._cam_to_world = rot.T
        self._origin = -rot.T @ trans
        grid = corner_grid(camera).astype(np.float32)
        self._gx = mi.Float(grid[..., 0].ravel())
        self._gy = mi.Float(grid[..., 1].ravel())

    def optics(self, band_nm: float) -> RegionOptics:
        """The scene's region coefficients at one band (from `materials`)."""
        mua, mus, g, n = region_coefficients(self.scene, band_nm)
        return RegionOptics.for_geometry(self.geometry, mua, mus, g, n, similarity=self.similarity)

    # -- rays ----------------------------------------------------------------------------------
    def _rays(self, pix, u1, u2):
        width = self.camera.width_px
        col = pix % width
        row = pix // width
        stride = width + 1
        i00 = row * stride + col
        corners = [(i00, (1 - u1) * (1 - u2)), (i00 + 1, u1 * (1 - u2)),
                   (i00 + stride, (1 - u1) * u2), (i00 + stride + 1, u1 * u2)]
        xn = sum(dr.gather(mi.Float, self._gx, i) * w for i, w in corners)
        yn = sum(dr.gather(mi.Float, self._gy, i) * w for i, w in corners)
        m = self._cam_to_world
        d_cam = mi.Vector3f(xn, yn, 1.0)
        d = dr.normalize(mi.Vector3f(*[m[k, 0] * d_cam.x + m[k, 1] * d_cam.y + m[k, 2] * d_cam.z for k in range(3)]))
        return mi.Vector3f(*[float(c) for c in self._origin]), d

    def _skin_hit(self, o, d):
        """Distance to the skin along the ray, whether it hits, and the outward normal there."""
        s = self.stack
        if s.kind == "planar":
            t = -o.z / d.z
            q = o + t * d
            hx, hy = s.half_extent_mm
            hit = (d.z < 0) & (dr.abs(q.x) <= hx) & (dr.abs(q.y) <= hy)
            return t, hit, mi.Vector3f(0, 0, 1)
        radius = s.radius_mm
        ox, oz = o.x, o.z + radius
        a = d.x * d.x + d.z * d.z
        b = ox * d.x + oz * d.z
        c = ox * ox + oz * oz - radius * radius
        disc = b * b - a * c
        t = (-b - dr.safe_sqrt(disc)) / a
        q = o + t * d
        hit = (disc > 0) & (t > 0) & (dr.abs(q.y) <= s.half_extent_mm[1])
        return t, hit, dr.normalize(mi.Vector3f(q.x, 0, q.z + radius))

    def _table_depth_mm(self) -> float:
        if self.scene.render.table_depth_mm is not None:
            return self.scene.render.table_depth_mm
        s = self.stack
        return 2 * s.radius_mm if s.kind == "cylinder" else TABLE_DEPTH_PLANAR_MM

    def _table(self, o, d, u, active):
        """Radiance (W mm⁻² sr⁻¹) and light path (mm) of the directly lit table where the ray misses the skin."""
        z_table = -self._table_depth_mm()
        t = (z_table - o.z) / d.z
        q = o + t * d
        ok = active & (d.z < 0)
        wi, dist, intensity, _ = self.surface.lights.sample(q, u)
        cos_i = dr.maximum(wi.z, 0.0)
        radiance = self.scene.render.table_albedo / math.pi * intensity * cos_i / (dist * dist) * self.surface.depolarised_factor
        return dr.select(ok, radiance, 0.0), t + dist

    # -- rendering -----------------------------------------------------------------------------
    def render_band(self, band_nm: float, spp: int | None = None, seed: int | None = None,
                    progress: bool = False, optics: RegionOptics | None = None) -> BandImage:
        """Render one band (nm) with `spp` samples per pixel (default: the scene's). `optics`
        replaces the materials' coefficients (e.g. to compare with a reference calculation)."""
        spp = spp or self.scene.render.spp
        seed = self.scene.render.seed if seed is None else seed
        if spp < 2:
            raise ValueError(f"spp: must be >= 2 (two passes give the standard error), got {spp}")
        optics = optics or self.optics(band_nm)
        self.surface.set_index(float(optics.n[0]))
        if self.surface.screen is not None:
            self.surface.screen.set_band(band_nm)
        self.walker.set_optics(optics)
        width, height = self.camera.width_px, self.camera.height_px
        pixels = width * height
        passes = pass_count(spp, pixels)
        per_pass = spp // passes
        sums = {k: np.zeros(pixels) for k in ("sub", "glare", "bg", "re", "im")}
        pass_means = []
        stats = {"interactions": 0, "truncated": 0.0, "paths": 0, "lost_sideways": 0.0}
        start = time.perf_counter()
        bar = _progress(progress, passes, f"{self.camera.name} {band_nm:g} nm")
        for k in range(passes):
            parts = self._pass(k, per_pass, seed, stats)
            for key in sums:
                sums[key] += parts[key]
            pass_means.append((parts["sub"] + parts["glare"] + parts["bg"]) / per_pass)
            if bar:
                bar.advance(bar.task_ids[0])
        if bar:
            bar.stop()
        mean = {key: v / spp * PER_MM2_TO_PER_M2 for key, v in sums.items()}
        radiance = mean["sub"] + mean["glare"] + mean["bg"]
        stderr = np.std(pass_means, axis=0, ddof=1) / math.sqrt(passes) * PER_MM2_TO_PER_M2
        stats.update(seconds=time.perf_counter() - start, spp=spp, passes=passes, band_nm=band_nm,
                     interface=self.interface, seed=seed, estimator="reference")
        shape = (height, width)
        tof = self.f_mod_hz > 0
        return BandImage(band_nm, radiance.reshape(shape), mean["sub"].reshape(shape), mean["glare"].reshape(shape),
                         mean["bg"].reshape(shape), stderr.reshape(shape),
                         mean["re"].reshape(shape) if tof else None, mean["im"].reshape(shape) if tof else None, stats,
                         np.stack(pass_means).reshape(passes, *shape) * PER_MM2_TO_PER_M2)

    def _pass(self, k: int, n_samples: int, seed: int, stats: dict) -> dict:
        width, height = self.camera.width_px, self.camera.height_px
        pixels = width * height
        lanes = pixels * n_samples
        lane = dr.arange(mi.UInt64, lanes)
        # seed and pass as opaque kernel inputs: a new seed or pass must not recompile the kernels
        rng = mi.PCG32(size=lanes, initstate=dr.opaque(mi.UInt64, (seed * 0x9E3779B97F4A7C15 + k + 1) % 2**64),
                       initseq=lane)
        pix = mi.UInt32(lane // n_samples)
        o, d = self._rays(pix, rng.next_float32(), rng.next_float32())
        t, hit, normal = self._skin_hit(o, d)
        x = o + t * d
        to_camera = -d
        glare, glare_dist = self.surface.glare(x, normal, to_camera, rng.next_float32())
        glare = dr.select(hit, glare, 0.0)
        bg, bg_path = self._table(o, d, rng.next_float32(), ~hit)
        d_in, w_in = self.surface.enter(x, normal, to_camera, rng.next_float32(), rng.next_float32())
        direct = glare + bg
        direct_path = dr.select(hit, t + glare_dist, bg_path)
        out = {}
        for key, value in (("glare", glare), ("bg", bg)):
            acc = dr.zeros(mi.Float, pixels)
            dr.scatter_reduce(dr.ReduceOp.Add, acc, value, pix)
            out[key] = np.asarray(acc, dtype=np.float64)
        for key, fn in (("re", dr.cos), ("im", dr.sin)):
            acc = dr.zeros(mi.Float, pixels)
            if self.k_mod:
                dr.scatter_reduce(dr.ReduceOp.Add, acc, direct * fn(self.k_mod * direct_path), pix)
            out[key] = np.asarray(acc, dtype=np.float64)
        enter = hit & (w_in > 0)
        idx = dr.compress(enter)
        photons = Photons(
            rng=dr.gather(mi.PCG32, rng, idx),
            p=dr.gather(mi.Vector3f, x, idx),
            d=dr.gather(mi.Vector3f, d_in, idx),
            w=dr.gather(mi.Float, w_in, idx),
            region=dr.zeros(mi.UInt32, dr.width(idx)),
            depth=dr.zeros(mi.UInt32, dr.width(idx)),
            path_mm=dr.gather(mi.Float, t, idx),
            pid=dr.gather(mi.UInt32, pix, idx),
        )
        totals = self.walker.run(photons, n_outputs=pixels)
        out["sub"] = totals.top
        out["re"] += totals.top_re
        out["im"] += totals.top_im
        stats["interactions"] += totals.interactions
        stats["truncated"] += totals.truncated
        stats["lost_sideways"] += totals.lost_sideways
        stats["paths"] += int(dr.width(idx))
        return out


def pass_count(spp: int, pixels: int) -> int:
    """Number of equal passes for `spp` samples per pixel: at least two (for the standard error),
    few enough samples per pass to stay within `LANES_PER_PASS` lanes, and dividing `spp`. A frame
    so large that one sample per pixel exceeds the budget gets `spp` passes of one sample each."""
    if spp < 2:
        raise ValueError(f"spp: must be >= 2 (two passes give the standard error), got {spp}")
    passes = max(2, math.ceil(spp * pixels / LANES_PER_PASS))
    if passes >= spp:
        return spp
    while spp % passes:
        passes += 1
    return passes


def _progress(enabled: bool, total: int, label: str):
    if not enabled:
        return None
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    bar = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total} passes"),
                   TimeRemainingColumn())
    bar.add_task(label, total=total)
    bar.start()
    return bar

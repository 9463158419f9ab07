"""Reference calculations for image radiometry, shared by the tests and `benchmark/interface_error`.

A semi-infinite homogeneous medium (μa 0.01, μs′ 2 /mm, n 1.4) lit by one distant LED at 56° and
viewed along the normal. Reference: the slab code path (smooth Fresnel surface, MCML-validated) run
forwards with a collimated beam at 56°, counting the power that escapes within 10° of the normal,
as the radiance factor π L / E = π (dR/dΩ) / cos θ; compared with what the image renderer gives.
"""
from __future__ import annotations

import math

import numpy as np

import scenes
from render.backend import dr, mi
from render.geometry import Geometry, LayerStack
from render.image import CameraRenderer
from render.walk import Photons, RegionOptics, Walker, fresnel_split

MUA, MUS, N = 0.01, 2.0, 1.4
THETA_IN = math.radians(56.0)
CONE = math.radians(10.0)
LED_DISTANCE_MM = 2000.0


class _ConeExit:
    """Scores what leaves through a smooth surface within CONE of the normal."""

    def exit(self, p, d, normal, n_inside, w, path_mm, rng):
        r, d_refl, d_refr = fresnel_split(d, normal, n_inside, mi.Float(1.0))
        return dr.select(d_refr.z > math.cos(CONE), w * (1 - r), 0.0), mi.Float(0.0), w * r, d_refl


def cone_radiance_factor(bottoms_mm: tuple[float, ...], mua_mm, mus_mm, g, n, paths: int, passes: int,
                         seed: int) -> tuple[float, float]:
    """(π L/E, standard error) of a layer stack (`bottoms_mm`, per-layer or scalar coefficients,
    mm⁻¹) under a smooth Fresnel surface: the slab walk run forwards with a collimated beam at
    THETA_IN, counting what escapes within CONE of the normal; `passes` walks of `paths` photons
    seeded `seed`, `seed + 1`, …"""
    geo = Geometry(LayerStack(tuple(bottoms_mm)))
    walker = Walker(geo, RegionOptics.for_geometry(geo, mua_mm, mus_mm, g, n), _ConeExit())
    n_top = float(np.atleast_1d(n)[0])
    sin_t = math.sin(THETA_IN) / n_top
    direction = mi.Vector3f(sin_t, 0.0, -math.sqrt(1 - sin_t ** 2))
    r_in = float(mi.fresnel(mi.Float(math.cos(THETA_IN)), mi.Float(n_top))[0][0])
    values = []
    for k in range(passes):
        lane = dr.arange(mi.UInt64, paths)
        ph = Photons(rng=mi.PCG32(paths, initstate=mi.UInt64(seed + k), initseq=lane),
                     p=dr.zeros(mi.Vector3f, paths), d=direction + dr.zeros(mi.Vector3f, paths),
                     w=dr.full(mi.Float, 1 - r_in, paths), region=dr.zeros(mi.UInt32, paths),
                     depth=dr.zeros(mi.UInt32, paths), path_mm=dr.zeros(mi.Float, paths),
                     pid=dr.zeros(mi.UInt32, paths))
        values.append(walker.run(ph, 1).top[0] / paths)
    omega = 2 * math.pi * (1 - math.cos(CONE))
    mean_cos = (1 + math.cos(CONE)) / 2
    factor = math.pi / (omega * mean_cos)
    return float(factor * np.mean(values)), float(factor * np.std(values, ddof=1) / math.sqrt(passes))


def forward_radiance_factor(paths: int = 1_000_000, passes: int = 4) -> tuple[float, float]:
    """(π L/E, standard error) of the smooth-surface forward walk on the module's half-space."""
    return cone_radiance_factor((math.inf,), MUA, MUS, 0.0, N, paths, passes, seed=100)


def image_radiance_factor(interface: str = "fast", roughness: float = 0.3, spp: int = 256) -> tuple[float, float]:
    """(π L/E, standard error) of the rendered image with the given skin interface."""
    tissue = {"blood_fraction": 0.0, "water_fraction": 0.0, "fat_fraction": 0.0, "melanin_fraction": 0.0, "n": N}
    layers = {name: {"tissue": tissue} for name in ("epidermis", "dermis", "subcutaneous_fat", "muscle")}
    led = {"name": "l", "positions_mm": [[LED_DISTANCE_MM * math.sin(THETA_IN), 0.0, LED_DISTANCE_MM * math.cos(THETA_IN)]],
           "aim_point_mm": [0.0, 0.0, 0.0], "peak_nm": 940.0, "fwhm_nm": 40.0,
           "radiant_intensity_mW_sr": 1000.0, "half_angle_deg": 60.0}
    camera = {"name": "c", "kind": "nir", "width_px": 16, "height_px": 16, "fx": 800.0, "fy": 800.0, "cx": 7.5,
              "cy": 7.5, "sensor": "firefly_mv_stereo", "exposure_s": 0.01, "position_mm": [0.0, 0.0, 200.0],
              "look_at_mm": [0.0, 0.0, 0.0]}
    scene = scenes.Scene.from_data({
        "name": "homogeneous", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [400.0, 400.0]},
        "demographics": {"fitzpatrick": 1, "bmi": 25.0}, "layers": layers, "leds": [led], "cameras": [camera],
        "render": {"bands_nm": [940.0], "interface": interface, "similarity": True, "max_depth": 100000}})
    renderer = CameraRenderer(scene, scene.cameras[0], roughness=roughness)
    # the same coefficients in every layer: one homogeneous half-space
    homogeneous = RegionOptics.for_geometry(renderer.geometry, MUA, MUS, 0.0, N)
    image = renderer.render_band(940.0, spp=spp, seed=3, optics=homogeneous)
    irradiance = 1.0 * math.cos(THETA_IN) / LED_DISTANCE_MM ** 2 * 1e6  # W/m² for I = 1 W/sr
    se = float(np.sqrt(np.sum(image.stderr ** 2)) / image.stderr.size)
    return float(math.pi * image.subsurface.mean() / irradiance), math.pi * se / irradiance



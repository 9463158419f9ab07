"""Stock Mitsuba 3 scenes for the renderer's performance comparison (`benchmark.perf.render`).

Everything here is plain Mitsuba: `volpath` with Russian roulette off (`rr_depth = max_depth`),
`homogeneous` media with `hg` phase functions, media bounded by `rectangle`/`cube` shapes, a
`roughdielectric` skin top, `point` emitters, millimetre units with the tissue at the origin.

* `skin_patch_dict`: the planar layered patch of a `scenes.Scene` seen by one of its cameras.
  Layer interfaces are `rectangle`s: the top a `roughdielectric` (GGX, α as in the renderer's exact
  mode), internal interfaces smooth `dielectric`s between the two layers' indices (the same Fresnel
  interfaces the renderer's walk has; volpath's next-event rays are blocked by the top either way),
  the patch sides and the bottom of the last layer `null` walls to air. A semi-infinite last layer
  is cut `SEMI_INFINITE_DEPTH_MM` below its top. Veins, polarisers and the table are not modelled.
* `slab_dict`: a laterally wide slab measured by reciprocity. A `radiancemeter` looks straight down
  at the slab under a uniform sky of unit radiance (`constant` emitter); what it reads is the
  directional–hemispherical reflectance for normal incidence, Rsp + Rd, the same quantity as a
  collimated normal beam's Rd + Rsp (Helmholtz reciprocity). A black plane under a finite slab stops
  the sky lighting it from below. The adjoint path from the meter is the forward photon's walk.
"""
from __future__ import annotations

import math

import numpy as np

from render.backend import mi
from render.lights import PointLights
from render.scene_optics import layer_stack, region_coefficients

#: Depth (mm) at which a semi-infinite last layer is cut in the stock scene: at 940 nm muscle's
#: effective attenuation is ~0.3 mm⁻¹, so light that deep is e⁻¹² of the surface value.
SEMI_INFINITE_DEPTH_MM = 40.0
#: Half width (mm) of the stock slab and of the black plane under it (laterally infinite in MCML).
SLAB_HALF_WIDTH_MM = 200.0
#: Depth (mm) standing in for a semi-infinite slab in the stock slab scene.
SLAB_SEMI_INFINITE_MM = 200.0


def _medium(mua_mm: float, mus_mm: float, g: float) -> dict:
    """A `homogeneous` medium (coefficients in mm⁻¹, the scene unit) with an `hg` phase function."""
    mut = mua_mm + mus_mm
    return {"type": "homogeneous", "sigma_t": float(mut), "albedo": float(mus_mm / mut),
            "scale": 1.0, "phase": {"type": "hg", "g": float(g)}}


def _ref(name: str) -> dict:
    return {"type": "ref", "id": name}


def _rectangle(to_world, bsdf: dict, interior: str | None, exterior: str | None) -> dict:
    """A rectangle; `interior` is the medium on the side its normal points away from."""
    shape = {"type": "rectangle", "to_world": to_world, "bsdf": bsdf}
    if interior:
        shape["interior"] = _ref(interior)
    if exterior:
        shape["exterior"] = _ref(exterior)
    return shape


def integrator(max_depth: int) -> dict:
    """`volpath` without Russian roulette."""
    if max_depth < 1:
        raise ValueError(f"max_depth: must be >= 1, got {max_depth}")
    return {"type": "volpath", "max_depth": int(max_depth), "rr_depth": int(max_depth)}


def perspective_sensor(camera, spp: int) -> dict:
    """A Mitsuba `perspective` sensor matching a distortion-free `scenes.Camera` with square pixels
    and the principal point at the image centre (OpenCV pose; box pixel filter, as the renderer's
    jittered pixel samples)."""
    w, h = camera.width_px, camera.height_px
    if camera.fx != camera.fy:
        raise ValueError(f"cameras.fy: stock comparison needs square pixels (fy = fx = {camera.fx}), got {camera.fy}")
    if any((camera.k1, camera.k2, camera.p1, camera.p2, camera.k3)):
        raise ValueError("cameras.k1..k3, p1, p2: stock comparison needs a distortion-free camera (all 0)")
    # OpenCV pixel centres sit at integer coordinates, so the image centre is ((w - 1)/2, (h - 1)/2).
    if abs(camera.cx - (w - 1) / 2) > 1e-6 or abs(camera.cy - (h - 1) / 2) > 1e-6:
        raise ValueError(f"cameras.cx, cy: stock comparison needs the principal point at the image centre "
                         f"({(w - 1) / 2}, {(h - 1) / 2}) px, got ({camera.cx}, {camera.cy})")
    return {
        "type": "perspective", "fov": math.degrees(2 * math.atan(w / (2 * camera.fx))), "fov_axis": "x",
        "near_clip": 1.0, "far_clip": 1e4,
        "to_world": mi.ScalarTransform4f().look_at(origin=list(camera.position_mm), target=list(camera.look_at_mm),
                                                   up=list(camera.up)),
        "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"}, "pixel_format": "luminance"},
        "sampler": {"type": "independent", "sample_count": int(spp)},
    }


def skin_patch_dict(scene, camera, band_nm: float, lights: PointLights, max_depth: int = 3000,
                    roughness: float = 0.3, spp: int = 1) -> dict:
    """The planar patch of `scene` at `band_nm` (nm) lit by isotropic `point` emitters at the
    diodes of `lights` (intensity = each diode's on-axis W/sr; beam profiles are not modelled)."""
    stack = layer_stack(scene)
    if stack.kind != "planar":
        raise ValueError(f"site.kind: stock comparison builds planar patches only, got {stack.kind!r}")
    if lights.polarizer_axes is not None or camera.polarizer_deg is not None:
        raise ValueError("leds[*].polarizer_deg, cameras.polarizer_deg: the stock scene models no polarisers; "
                         "give a scene without them")
    if stack.veins:
        raise ValueError(f"veins: the stock scene models no veins; give a scene without them (got {len(stack.veins)})")
    mua, mus, g, n = region_coefficients(scene, band_nm)
    layers = stack.n_layers
    hx, hy = stack.half_extent_mm
    tops = [0.0, *stack.bottoms_mm[:-1]]
    bottoms = list(stack.bottoms_mm)
    if math.isinf(bottoms[-1]):
        bottoms[-1] = tops[-1] + SEMI_INFINITE_DEPTH_MM
    names = [f"layer{k}" for k in range(layers)]
    out = {"type": "scene", "integrator": integrator(max_depth), "sensor": perspective_sensor(camera, spp)}
    for k, name in enumerate(names):
        out[name] = _medium(mua[k], mus[k], g[k])
    T = mi.ScalarTransform4f
    out["top"] = _rectangle(T().scale([hx, hy, 1.0]),
                            {"type": "roughdielectric", "distribution": "ggx", "alpha": float(roughness),
                             "int_ior": float(n[0]), "ext_ior": 1.0}, names[0], None)
    for k in range(1, layers):
        out[f"interface{k}"] = _rectangle(
            T().translate([0.0, 0.0, -tops[k]]) @ T().scale([hx, hy, 1.0]),
            {"type": "dielectric", "int_ior": float(n[k]), "ext_ior": float(n[k - 1])}, names[k], names[k - 1])
    facing_down = T().rotate([1, 0, 0], 180) @ T().scale([hx, hy, 1.0])
    out["bottom"] = _rectangle(T().translate([0.0, 0.0, -bottoms[-1]]) @ facing_down, {"type": "null"}, names[-1], None)
    for k, name in enumerate(names):
        half_depth = (bottoms[k] - tops[k]) / 2
        centre = -(tops[k] + half_depth)
        # rectangle normal +z turned to face outward (+x, -x, +y, -y)
        walls = {"px": (T().translate([hx, 0, centre]) @ T().rotate([0, 1, 0], 90) @ T().scale([half_depth, hy, 1])),
                 "nx": (T().translate([-hx, 0, centre]) @ T().rotate([0, 1, 0], -90) @ T().scale([half_depth, hy, 1])),
                 "py": (T().translate([0, hy, centre]) @ T().rotate([1, 0, 0], -90) @ T().scale([hx, half_depth, 1])),
                 "ny": (T().translate([0, -hy, centre]) @ T().rotate([1, 0, 0], 90) @ T().scale([hx, half_depth, 1]))}
        for side, transform in walls.items():
            out[f"wall_{name}_{side}"] = _rectangle(transform, {"type": "null"}, name, None)
    for i, (pos, intensity) in enumerate(zip(lights.positions_mm, lights.intensity_w_sr)):
        out[f"led{i}"] = {"type": "point", "position": [float(c) for c in pos], "intensity": float(intensity)}
    return out


def slab_dict(mua_mm: float, mus_mm: float, g: float, n: float, thickness_mm: float,
              max_depth: int, spp: int) -> dict:
    """A slab (thickness mm, `math.inf` for semi-infinite; coefficients mm⁻¹) read by a
    downward `radiancemeter` under a unit-radiance sky (see the module docstring)."""
    checks = (("mua_mm", mua_mm, mua_mm >= 0, "[0, inf)"), ("mus_mm", mus_mm, mus_mm > 0, "(0, inf)"),
              ("g", g, -1 < g < 1, "(-1, 1)"), ("n", n, 1 <= n <= 3, "[1, 3]"),
              ("thickness_mm", thickness_mm, thickness_mm > 0, "(0, inf] mm"))
    for name, value, ok, allowed in checks:
        if not ok:
            raise ValueError(f"{name}: must be in {allowed}, got {value}")
    depth = SLAB_SEMI_INFINITE_MM if math.isinf(thickness_mm) else float(thickness_mm)
    T = mi.ScalarTransform4f
    surface = {"type": "null"} if n == 1.0 else {"type": "dielectric", "int_ior": float(n), "ext_ior": 1.0}
    out = {
        "type": "scene",
        "integrator": integrator(max_depth),
        "sensor": {"type": "radiancemeter", "to_world": T().look_at(origin=[0, 0, 1.0], target=[0, 0, 0], up=[0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": 1, "height": 1, "rfilter": {"type": "box"},
                            "pixel_format": "luminance"},
                   "sampler": {"type": "independent", "sample_count": int(spp)}},
        "sky": {"type": "constant", "radiance": 1.0},
        "tissue": _medium(mua_mm, mus_mm, g),
        "slab": {"type": "cube", "bsdf": surface, "interior": _ref("tissue"),
                 "to_world": T().translate([0, 0, -depth / 2])
                 @ T().scale([SLAB_HALF_WIDTH_MM, SLAB_HALF_WIDTH_MM, depth / 2])},
    }
    if not math.isinf(thickness_mm):
        out["floor"] = {"type": "rectangle", "bsdf": {"type": "diffuse", "reflectance": 0.0},
                        "to_world": T().translate([0, 0, -depth - 1.0]) @ T().scale([10 * SLAB_HALF_WIDTH_MM] * 2 + [1])}
    return out


def render_radiance(scene: "mi.Scene", spp: int, seed: int) -> np.ndarray:
    """One independent render: the film as a float64 (H, W) array, in scene units (W mm⁻² sr⁻¹
    for the patch, unitless reflectance for a slab)."""
    image = mi.render(scene, spp=int(spp), seed=int(seed))
    return np.asarray(image, dtype=np.float64)[..., 0]

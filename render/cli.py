"""`veinbench slab` and `veinbench render`."""
from __future__ import annotations

import argparse
import json
import math

from render.camera_views import scaled_camera
from scenes import available_presets


def _length_mm(text: str) -> float:
    """A thickness in mm; `inf` for a semi-infinite slab."""
    return math.inf if text.strip().lower() in ("inf", "infinite") else float(text)


def register(subparsers) -> None:
    slab = subparsers.add_parser(
        "slab", help="reflectance/transmittance of a slab (physics check against MCML / adding-doubling)",
        description="Collimated normal-incidence Rd, Rsp, Tt of a laterally infinite slab in air, "
                    "computed with the image renderer's random walk (exact interfaces).")
    slab.add_argument("--mua", type=float, required=True, help="absorption coefficient, mm^-1")
    slab.add_argument("--mus", type=float, required=True, help="scattering coefficient, mm^-1")
    slab.add_argument("--g", type=float, required=True, help="Henyey-Greenstein anisotropy")
    slab.add_argument("--n", type=float, required=True, help="refractive index of the slab (air outside)")
    slab.add_argument("--thickness", type=_length_mm, required=True, help="thickness in mm, or inf")
    slab.add_argument("--paths", type=float, default=1e6, help="number of photon paths (default 1e6)")
    slab.add_argument("--offset-mm", type=float, default=0.0, help="beam at lateral position (X, X) mm")
    slab.add_argument("--seed", type=int, default=0)
    slab.add_argument("--passes", type=int, default=10, help="independent passes for the standard errors")
    slab.add_argument("--absorption", choices=("analog", "implicit"), default="analog")
    slab.add_argument("--json", action="store_true", help="print one JSON object")
    slab.set_defaults(func=_run_slab)

    render = subparsers.add_parser(
        "render", help="render a scene's cameras in one band to OpenEXR radiance + PNG preview",
        description="Linear radiance (W m^-2 sr^-1) of each camera of a scene at one wavelength, every LED at "
                    "its full radiant intensity; writes CAMERA_BANDnm.exr (radiance, stderr, subsurface, glare, "
                    "background), a PNG preview and render.json (resolved scene, seed, code version, units).")
    render.add_argument("scene", help=f"preset name ({', '.join(available_presets())}) or a YAML/JSON scene file")
    render.add_argument("--band", type=float, default=940.0, help="wavelength, nm (470-1700)")
    render.add_argument("--out", required=True, help="output folder")
    render.add_argument("--spp", type=int, default=None,
                        help="samples per pixel (default: the scene's render.spp paths for the reference walk, "
                             "render.kernel.sub_samples sub-pixel samples for the kernel)")
    render.add_argument("--scale", type=float, default=1.0, help="scale camera resolution by F (e.g. 0.25 for a preview)")
    render.add_argument("--camera", default=None, help="render only this camera (default: all)")
    render.add_argument("--interface", choices=("fast", "exact"), default=None, help="skin interface (default: the scene's)")
    render.add_argument("--seed", type=int, default=None, help="random seed (default: the scene's)")
    render.add_argument("--estimator", choices=("reference", "kernel"), default=None,
                        help="image estimator (default: the scene's render.estimator, else kernel with the fast "
                             "interface and reference with the exact one): the skin tables reused by every pixel "
                             "(kernel) or the brute-force walk (reference)")
    render.set_defaults(func=_run_render)


def _run_slab(args: argparse.Namespace) -> int:
    from render.slab import simulate_slab

    result = simulate_slab(args.mua, args.mus, args.g, args.n, args.thickness, paths=int(args.paths),
                           offset_mm=args.offset_mm, seed=args.seed, passes=args.passes,
                           absorption=args.absorption)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(f"Rd  = {result.Rd:.5f} ± {result.Rd_stderr:.5f}\nRsp = {result.Rsp:.5f}\n"
              f"Tt  = {result.Tt:.5f} ± {result.Tt_stderr:.5f}\n"
              f"{result.paths:.3g} paths, {result.interactions:.3g} interactions in {result.seconds:.1f} s")
    return 0


def _run_render(args: argparse.Namespace) -> int:
    from pathlib import Path

    import scenes
    from render.estimators import camera_renderer
    from render.io import preview, write_exr, write_json, write_png
    from render.provenance import code_version

    scene = scenes.load_scene(args.scene)
    cameras = scene.all_cameras()
    if args.camera is not None:
        cameras = [c for c in cameras if c.name == args.camera]
        if not cameras:
            names = [c.name for c in scene.all_cameras()]
            raise ValueError(f"--camera: no camera {args.camera!r} in {scene.name} (cameras: {names})")
    if not 0 < args.scale <= 4:
        raise ValueError(f"--scale: must be in (0, 4], got {args.scale}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    record = {"scene": scene.resolved().model_dump(mode="json"), "band_nm": args.band, "code_version": code_version(),
              "units": {"radiance": "W m^-2 sr^-1", "length": "mm", "wavelength": "nm"}, "cameras": {}}
    for camera in cameras:
        camera = scaled_camera(camera, args.scale)
        renderer = camera_renderer(scene, camera, args.estimator, interface=args.interface)
        image = renderer.render_band(args.band, spp=args.spp, seed=args.seed, progress=True)
        stem = f"{camera.name}_{args.band:g}nm"
        write_exr(out / f"{stem}.exr", {"radiance": image.radiance, "stderr": image.stderr,
                                        "subsurface": image.subsurface, "glare": image.glare,
                                        "background": image.background})
        write_png(out / f"{stem}.png", preview(image.radiance))
        rot, trans = camera.extrinsics()
        record["cameras"][camera.name] = {
            "files": [f"{stem}.exr", f"{stem}.png"], "stats": image.stats,
            "K": camera.intrinsic_matrix(), "dist": camera.distortion_coefficients(), "R": rot, "t_mm": trans,
            "width_px": camera.width_px, "height_px": camera.height_px,
            "median_relative_stderr": float(_median_relative(image.stderr, image.radiance)),
        }
        print(f"{stem}: mean radiance {image.radiance.mean():.4g} W m^-2 sr^-1, median relative noise "
              f"{record['cameras'][camera.name]['median_relative_stderr']:.3f}, {image.stats['seconds']:.1f} s")
    write_json(out / "render.json", record)
    return 0


def _median_relative(stderr, radiance):
    import numpy as np

    ok = radiance > 0
    return np.median(stderr[ok] / radiance[ok]) if ok.any() else float("nan")

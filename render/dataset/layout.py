"""The files of one sample folder, made from a `render.capture.SceneCapture`.

```
<id>/sample.json                 resolved scene, seed, drawn parameters, units, calibration, veins, control points
<id>/<camera>/frame.png          uint16 sensor frame in DN (a TOF camera: its amplitude image)
<id>/<camera>/radiance.exr       float32 `radiance` (W m^-2 sr^-1, response-weighted over the bands)
                                 [+ `electrons_mean`, noise-free photo-electrons, for SWIR/NIR cameras]
<id>/<camera>/truth.exr          float32 surface_depth_mm (camera z), vein_depth_mm (along the ray, skin to vein),
                                 vein_centre_depth_mm, surface_point_mm.{X,Y,Z} (world), surface_normal.{X,Y,Z};
                                 NaN off the skin / off the veins
<id>/<camera>/roi.png            8-bit mask (255 where the pixel sees skin)
<id>/<camera>/vein_id.png        uint16, 0 = no vein, k = the k-th vein of the scene (sample.json `veins`)
<id>/<camera>/centrelines/<vein>.png   8-bit, 1 px wide projection of each vein's 3-D centreline
<id>/<camera>/tof.exr            TOF only: distance_mm (radial), amplitude_dn, confidence, depth_sigma_mm, saturated
<id>/<camera>/tof.ply            TOF only: point cloud, x/y/z mm in the camera's OpenCV frame, amplitude_dn, confidence,
                                 one vertex per pixel in row-major order
```
Sample files hold no timings, hosts or git state (those go to the manifest line), so the same seed
always gives the same bytes.
"""
from __future__ import annotations

import json
from typing import Any

import numpy as np

from .card import UNITS
from .formats import encode_exr, encode_mask, encode_png, encode_ply

__all__ = ["LAYOUT", "SAMPLE_JSON", "camera_files", "sample_files"]

SAMPLE_JSON = "sample.json"
FRAME, RADIANCE, TRUTH, ROI, VEIN_ID, CENTRELINES, TOF_EXR, TOF_PLY = (
    "frame.png", "radiance.exr", "truth.exr", "roi.png", "vein_id.png", "centrelines", "tof.exr", "tof.ply")
#: One line per file kind (the card's `layout`).
LAYOUT = {
    SAMPLE_JSON: "resolved scene, seed, parameters, units, per-camera calibration, veins, control points",
    f"<camera>/{FRAME}": "uint16 sensor frame, DN (TOF: amplitude)",
    f"<camera>/{RADIANCE}": "float32 radiance W m^-2 sr^-1 [+ electrons_mean]",
    f"<camera>/{TRUTH}": "float32 surface_depth_mm, vein_depth_mm, vein_centre_depth_mm, surface_point_mm.X/Y/Z, "
                         "surface_normal.X/Y/Z",
    f"<camera>/{ROI}": "8-bit skin mask", f"<camera>/{VEIN_ID}": "uint16 vein ids (0 none)",
    f"<camera>/{CENTRELINES}/<vein>.png": "8-bit 1 px centreline mask per vein",
    f"<camera>/{TOF_EXR}": "TOF: float32 distance_mm, amplitude_dn, confidence, depth_sigma_mm, saturated",
    f"<camera>/{TOF_PLY}": "TOF: binary PLY, x/y/z mm (camera frame), amplitude_dn, confidence",
}


def _xyz(name: str, array: np.ndarray) -> dict[str, np.ndarray]:
    return {f"{name}.{axis}": array[..., k] for k, axis in enumerate("XYZ")}


def camera_files(cam) -> dict[str, bytes]:
    """The files of one `CameraCapture`, by path inside its camera folder."""
    t = cam.truth
    radiance = {"radiance": cam.radiance}
    if cam.electrons_mean is not None:
        radiance["electrons_mean"] = cam.electrons_mean
    files = {
        FRAME: encode_png(np.asarray(cam.frame, np.uint16)),
        RADIANCE: encode_exr(radiance),
        TRUTH: encode_exr({"surface_depth_mm": t.surface_depth_mm, "vein_depth_mm": t.vein_depth_mm,
                           "vein_centre_depth_mm": t.vein_centre_depth_mm,
                           **_xyz("surface_point_mm", t.surface_point_mm),
                           **_xyz("surface_normal", t.surface_normal)}),
        ROI: encode_mask(t.roi),
        VEIN_ID: encode_png(t.vein_id.astype(np.uint16)),
    }
    files |= {f"{CENTRELINES}/{name}.png": encode_mask(mask) for name, mask in t.centreline_masks.items()}
    if cam.tof is not None:
        tof = cam.tof
        files[TOF_EXR] = encode_exr({"distance_mm": tof.distance_mm, "amplitude_dn": tof.amplitude_dn,
                                     "confidence": tof.confidence, "depth_sigma_mm": tof.depth_sigma_mm,
                                     "saturated": tof.saturated.astype(np.float32)})
        xyz = np.asarray(tof.xyz_mm, np.float32).reshape(-1, 3)
        files[TOF_PLY] = encode_ply({"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2],
                                     "amplitude_dn": np.asarray(tof.amplitude_dn, np.float32).ravel(),
                                     "confidence": np.asarray(tof.confidence, np.float32).ravel()})
    return files


def _plain(value: Any) -> Any:
    """JSON-ready copy: arrays to lists, NumPy scalars to Python numbers."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def _veins(capture) -> list[dict[str, Any]]:
    geometry = capture.scene.geometry()
    veins = []
    for k, tube in enumerate(geometry.veins, 1):
        centre_depth = geometry.depth_below_surface(tube.points_mm)
        veins.append({"id": k, "name": tube.name, "layer": tube.layer, "radius_mm": tube.radius_mm,
                      "diameter_mm": 2 * tube.radius_mm, "saturation": tube.saturation,
                      "centre_depth_mm": [float(centre_depth.min()), float(centre_depth.max())],
                      "top_depth_mm": float(centre_depth.min() - tube.radius_mm),
                      "centreline_mm": tube.points_mm})
    return veins


def sample_files(capture, *, sample_id: str, index: int, parameters: dict[str, Any], attempts: int,
                 bit_depths: dict[str, int], generator: dict[str, str]) -> dict[str, bytes]:
    """Every file of a sample (path inside the sample folder -> bytes). `bit_depths` gives each
    camera's frame bit depth (the loader scales frames by 2**bits - 1)."""
    files: dict[str, bytes] = {}
    cameras = {}
    for name, cam in capture.cameras.items():
        own = camera_files(cam)
        files |= {f"{name}/{path}": data for path, data in own.items()}
        cal = cam.calibration
        cameras[name] = {
            "kind": cam.kind, "bit_depth": bit_depths[name], "bands_nm": cam.bands_nm,
            "band_weights_photons_per_J": cam.band_weights,
            "calibration": {"K": cal["K"], "dist": cal["dist"], "R": cal["R"], "t_mm": cal["t"],
                            "width": cal["width"], "height": cal["height"]},
            "files": sorted(own),
        }
    points = capture.control_points
    description = {
        "id": sample_id, "index": index, "seed": capture.seed, "parameters": parameters, "attempts": attempts,
        "generator": generator, "units": UNITS, "spp": capture.stats["spp"],
        "scene": capture.scene.model_dump(mode="json"), "cameras": cameras, "veins": _veins(capture),
        "control_points": {"reference_camera": points.reference_camera, "world_mm": points.world_mm,
                           "camera_mm": points.camera_mm, "pixels": points.pixels},
    }
    files[SAMPLE_JSON] = (json.dumps(_plain(description), indent=1, sort_keys=True, allow_nan=False) + "\n").encode()
    return files

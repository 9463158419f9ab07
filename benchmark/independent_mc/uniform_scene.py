"""The validation scene, as a veinbench `scenes.Scene`: a flat forearm-like patch (0.9 mm dermis)
with one straight vein along y, under near-uniform light, seen by two small cameras on the normal.

Light: one diode `LED_HEIGHT_MM` straight above the vein (normal incidence; across the 0–26 mm the
cameras see, its irradiance is uniform to (m + 3)θ²/2 < 2e-3 — the camera does not occlude light in
veinbench). Cameras at `CAMERA_HEIGHT_MM` looking straight down (view angles ≤ 0.2°), pixel pitch
`PITCH_MM` at the skin: `axis` over the vein (its two central columns cover |x − x_v| < 0.5 mm) and
`far` centred `FAR_OFFSET_MM` to the side, where the vein no longer matters (its two columns cover
24.5–25.5 mm). Used for both the
independent code (`scene_medium`) and the veinbench renderer, so both see the same inputs.
"""
from __future__ import annotations

import scenes

CAMERA_HEIGHT_MM = 1000.0
LED_HEIGHT_MM = 2000.0
PITCH_MM = 0.5
#: Camera size (px): two columns across the vein, 32 rows along it (the scene does not change along y).
CAMERA_COLUMNS, CAMERA_ROWS = 2, 32
FAR_OFFSET_MM = 25.0
AXIS_HALF_WIDTH_MM = 0.5


def _camera(name: str, x_mm: float) -> dict:
    f = CAMERA_HEIGHT_MM / PITCH_MM
    return {"name": name, "kind": "nir", "width_px": CAMERA_COLUMNS, "height_px": CAMERA_ROWS, "fx": f, "fy": f,
            "cx": (CAMERA_COLUMNS - 1) / 2, "cy": (CAMERA_ROWS - 1) / 2, "sensor": "firefly_mv_stereo", "exposure_s": 0.01,
            "position_mm": [x_mm, 0.0, CAMERA_HEIGHT_MM], "look_at_mm": [x_mm, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}


def uniform_light_scene(centre_depth_mm: float, radius_mm: float, band_nm: float, fitzpatrick: int = 2,
                        bmi: float = 30.0, interface: str = "fast", similarity: bool = True) -> scenes.Scene:
    """Scene with a vein of radius `radius_mm` whose axis lies `centre_depth_mm` below the skin along
    y through x = 0, lit at `band_nm` (nm)."""
    led = {"name": "above", "positions_mm": [[0.0, 0.0, LED_HEIGHT_MM]], "aim_point_mm": [0.0, 0.0, 0.0],
           "peak_nm": band_nm, "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 1000.0, "half_angle_deg": 30.0}
    data = {
        "name": "uniform-vein", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [160.0, 160.0]},
        "demographics": {"fitzpatrick": fitzpatrick, "bmi": bmi},
        "layers": {"dermis": {"thickness_mm": 0.9}},
        "veins": [{"name": "v", "points": [[0.0, -60.0, centre_depth_mm], [0.0, 60.0, centre_depth_mm]],
                   "radius_mm": radius_mm}],
        "leds": [led], "cameras": [_camera("axis", 0.0), _camera("far", FAR_OFFSET_MM)],
        "render": {"bands_nm": [band_nm], "spp": 64, "interface": interface, "max_depth": 100000,
                   "similarity": similarity, "seed": 1},
    }
    return scenes.Scene.from_data(data)

"""Rendered TOF skin bias of the reference walk against the independent Monte Carlo (project issue
11; the kernel estimator's is checked against the same code in tests/render/test_kernel_image.py).

Scene of tests/render/test_tof_render.py's `skin_bias_mm({})`: planar forearm patch, Fitzpatrick III,
BMI 25, 850 nm, the SR4000 with its own source on the skin normal, full anisotropy (similarity off).
Reference: `benchmark.independent_mc.tof.tof_skin_bias_mm`, run here (fast-model entry and exit,
GGX α 0.3 glare at zero path, bias = phase of the summed phasor / 2k). The renderer's bias is read
from its phasors (`phasor_depth_mm`), without sensor noise, minus the true radial distance per pixel.
Tolerances: 3σ (the standard errors combined) against the reference; 3σ between 0.5 m and 1 m (a bias that grows
with the LED distance, as the D(1/T − 1)/2 of issue 11's bug, fails it)."""
import math

import numpy as np

import scenes
from benchmark.independent_mc.tof import tof_skin_bias_mm
from render.capture import tof_renderer
from render.sensors import load_sensor
from render.sensors.tof import phasor_depth_mm
from render.truth import camera_truth

SIZE_PX = 8


def tof_scene(distance_mm: float) -> scenes.Scene:
    camera = {"name": "tof", "kind": "tof", "width_px": SIZE_PX, "height_px": SIZE_PX, "fx": 400.0, "fy": 400.0,
              "cx": (SIZE_PX - 1) / 2, "cy": (SIZE_PX - 1) / 2, "sensor": "sr4000", "exposure_s": 3.3e-3,
              "position_mm": [0.0, 0.0, distance_mm], "look_at_mm": [0.0, 0.0, 0.0]}
    return scenes.Scene.from_data({
        "name": "tof", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [200.0, 200.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 25.0}, "cameras": [camera],
        "render": {"bands_nm": [850.0], "spp": 64, "similarity": False, "seed": 0}})


def rendered_bias_mm(distance_mm: float, seed: int) -> tuple[float, float]:
    """Mean (phasor distance − radial distance to the skin) over the pixels and its standard error."""
    scene = tof_scene(distance_mm)
    camera = scene.cameras[0]
    sensor = load_sensor("sr4000")
    light = sensor.illumination
    renderer = tof_renderer(scene, camera, light.radiant_intensity_w_sr, light.half_angle_deg,
                            sensor.modulation_frequency_hz, estimator="reference")
    image = renderer.render_band(850.0, spp=64, seed=seed)
    measured = phasor_depth_mm(image.phasor_re, image.phasor_im, sensor.modulation_frequency_hz)
    radial = np.linalg.norm(camera_truth(scene, camera).surface_point_mm - np.array(camera.position_mm), axis=-1)
    err = measured - radial
    return float(err.mean()), float(err.std(ddof=1) / math.sqrt(err.size))


def test_rendered_tof_skin_bias_matches_independent_code_at_any_distance():
    sensor = load_sensor("sr4000")
    ref = tof_skin_bias_mm(tof_scene(1000.0), 850.0, sensor.modulation_frequency_hz, packets=12_000, seed=11)
    near, near_se = rendered_bias_mm(500.0, seed=21)
    far, far_se = rendered_bias_mm(1000.0, seed=22)
    print(f"\nTOF skin bias: independent {ref.bias_mm:.2f} ± {ref.bias_se_mm:.2f} mm (no glare "
          f"{ref.bias_no_glare_mm:.2f}; n<L>/2 = {ref.mean_optical_path_mm / 2:.2f}); veinbench 1 m {far:.2f} ± "
          f"{far_se:.2f}, 0.5 m {near:.2f} ± {near_se:.2f} mm")
    assert abs(far - ref.bias_mm) <= 3 * math.hypot(far_se, ref.bias_se_mm)
    assert abs(near - far) <= 3 * math.hypot(near_se, far_se)

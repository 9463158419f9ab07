"""Rendered time of flight through the whole capture (issue #4): the SR4000 model sees the phase of
light that really travelled, so a white diffuse target is measured without bias and skin is
measured too far by the subsurface path, the more so the less the tissue absorbs; a pixel that sees
skin and table at once returns a depth between the two (a flying pixel)."""
import math

import numpy as np
import pytest

import scenes
from render.capture import capture
from render.image import camera_model
from render.sensors import load_sensor, pixel_rays

DISTANCE_MM = 1000.0
EXPOSURE_S = 3.3e-3  # SR4000 register 30: a white target at 1 m stays below the tap full well
SR4000_DISTORTION = {"k1": -0.8259, "k2": 0.6561, "p1": 2.70e-6, "p2": -3.26e-5}


def tof_camera(x_mm, height_mm, f, width=40, height=32, **distortion):
    return {"name": "tof", "kind": "tof", "width_px": width, "height_px": height, "fx": f, "fy": f,
            "cx": (width - 1) / 2, "cy": (height - 1) / 2, "sensor": "sr4000", "exposure_s": EXPOSURE_S,
            "position_mm": [x_mm, 0.0, height_mm], "look_at_mm": [x_mm, 0.0, 0.0], **distortion}


def scene_data(size_mm, camera, **render):
    return {"name": "tof", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": size_mm},
            "demographics": {"fitzpatrick": 3, "bmi": 25.0}, "cameras": [camera],
            "render": {"bands_nm": [850.0], "spp": 16, "similarity": True, "seed": 0,
                       "kernel": {"kernel_photons": 400_000, "profile_photons_per_bin": 4_000}, **render}}


def central(a, half=(8, 10)):
    h, w = a.shape[:2]
    return a[h // 2 - half[0]:h // 2 + half[0], w // 2 - half[1]:w // 2 + half[1]]


def test_white_diffuse_target_at_1m_is_unbiased_within_noise():
    # the table 1 m below the camera fills the view; the skin is a 1 mm patch 600 mm aside
    camera = tof_camera(600.0, 500.0, 262.92, **SR4000_DISTORTION)
    scene = scenes.Scene.from_data(scene_data([1.0, 1.0], camera, table_albedo=0.9, table_depth_mm=500.0))
    cam = scene.cameras[0]
    shot = capture(scene, seed=3, spp=8, n_control_points=0).cameras["tof"]
    assert not shot.truth.roi.any() and not shot.tof.saturated.any()
    rays = pixel_rays(camera_model(cam))
    truth_mm = DISTANCE_MM / rays[..., 2]  # radial distance to the plane along each (distorted) pixel ray
    err = central(shot.tof.distance_mm - truth_mm)
    sem = err.std(ddof=1) / math.sqrt(err.size)
    print(f"\nwhite target at 1 m: mean error {err.mean():+.3f} mm, per-pixel sigma {err.std():.2f} mm, "
          f"3 sigma/sqrt(N) = {3 * sem:.3f} mm (N = {err.size})")
    assert abs(err.mean()) < 3 * sem
    # the measured spread is the sensor's noise law, not render noise (the phasor of one return is exact)
    assert err.std() == pytest.approx(np.median(central(shot.tof.depth_sigma_mm)), rel=0.15)
    # absolute radiometry of the camera's own LED: L = ρ I cos^(m+1)θ / (π d²) on the table
    tof = load_sensor("sr4000")
    ill = tof.illumination
    cos_t = rays[..., 2]
    expected = 0.9 * ill.radiant_intensity_w_sr * cos_t ** (ill.cos_exponent + 1) / (math.pi * (truth_mm / 1000) ** 2)
    np.testing.assert_allclose(shot.radiance, expected, rtol=2e-3)


def skin_bias_mm(tissue):
    """Mean (TOF distance − true distance to the skin) over the frame, and its standard error (the
    sensor's phase noise, ~6 mm per pixel, dominates it)."""
    camera = tof_camera(0.0, DISTANCE_MM, 400.0)
    data = scene_data([200.0, 200.0], camera, similarity=False)  # full-g transport for the path lengths
    data["layers"] = {name: {"tissue": values} for name, values in tissue.items()}
    shot = capture(scenes.Scene.from_data(data), seed=11, spp=16).cameras["tof"]
    assert shot.truth.roi.all() and not shot.tof.saturated.any()
    radial = np.linalg.norm(shot.truth.surface_point_mm - np.array(camera["position_mm"]), axis=-1)
    err = (shot.tof.distance_mm - radial).ravel()  # every pixel: the 100 mm view lies inside the patch
    return err.mean(), err.std(ddof=1) / math.sqrt(err.size)


def test_skin_depth_is_biased_deeper_the_less_the_tissue_absorbs():
    low, low_se = skin_bias_mm({})  # the default forearm tissue at 850 nm (dermis μa ≈ 0.03 /mm)
    blood = {"blood_fraction": 0.15}  # 75 times the dermal default: μa × ~3 in dermis and fat
    high, high_se = skin_bias_mm({"dermis": blood, "subcutaneous_fat": blood})
    print(f"\nTOF skin bias at 850 nm, 1 m: default tissue {low:.2f} ± {low_se:.2f} mm, "
          f"blood-rich dermis/fat {high:.2f} ± {high_se:.2f} mm")
    # measured after the LED-distance weighting fix (seed 11): 4.9 ± 0.2 vs 2.0 ± 0.2 mm, 10 sigma apart
    assert high > 5 * high_se
    assert low - high > 5 * math.hypot(low_se, high_se)


def test_a_pixel_across_the_skin_edge_is_a_flying_pixel():
    # the patch edge x = 50 mm lies under the centres of pixel column 20; a white table 500 mm lower
    f, width = 400.0, 40
    x_cam = 50.0 - (20 - (width - 1) / 2) / f * DISTANCE_MM
    data = scene_data([100.0, 100.0], tof_camera(x_cam, DISTANCE_MM, f, width=width), table_depth_mm=500.0,
                      table_albedo=0.9)
    shot = capture(scenes.Scene.from_data(data), seed=5, spp=64, n_control_points=0).cameras["tof"]
    d, roi = shot.tof.distance_mm, shot.truth.roi
    assert roi[:, :20].all() and not roi[:, 21:].any()
    rows = slice(8, 24)
    skin, table, edge = d[rows, 10:18].mean(), d[rows, 24:32].mean(), d[rows, 20]
    print(f"\nskin {skin:.0f} mm, table {table:.0f} mm, edge pixels {edge.min():.0f}-{edge.max():.0f} mm")
    assert 1000.0 < skin < 1012.0 and abs(table - 1500.0) < 5.0  # skin ~5 mm deep (18 mm before the LED-distance fix)
    assert (edge > skin + 50.0).all() and (edge < table - 50.0).all()  # neither surface: a mixed return

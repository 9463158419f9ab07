"""End-to-end capture (render.capture): sensor frames from rendered bands, absolute radiometry,
seeding, and the sensor model each camera gets."""
import importlib.metadata
import math

import numpy as np
import pytest

import scenes
from render.capture import camera_sensor, capture
from render.image import camera_model
from render.sensors import LedSpectrum, pixel_rays
from render.sensors.quadrature import band_weights, band_weights_integrand

#: Exposures that put skin under one 10 mW/sr LED 85 mm away at ~3e4 e- (Goldeye, full well 2e5;
#: the brightest pixel stays below it at twice the LED intensity)
#: and ~6e3 e- (Firefly MV, full well 2e4); rendered by the default kernel estimator with small tables.
SWIR_EXPOSURE_S = 2e-4
NIR_EXPOSURE_S = 0.015


def cam(name, x_mm=0.0, sensor="goldeye_p032", kind="swir", exposure_s=SWIR_EXPOSURE_S, width=40, height=32,
        f=133.3, height_mm=100.0, **extra):
    return {"name": name, "kind": kind, "width_px": width, "height_px": height, "fx": f, "fy": f,
            "cx": (width - 1) / 2, "cy": (height - 1) / 2, "sensor": sensor, "exposure_s": exposure_s,
            "position_mm": [x_mm, 0.0, height_mm], "look_at_mm": [x_mm, 0.0, 0.0], **extra}


def nir_cam(**extra):
    return cam("nir", x_mm=5.0, sensor="firefly_mv_stereo", kind="nir", exposure_s=NIR_EXPOSURE_S, **extra)


def led(position_mm=(30.0, 0.0, 80.0), aim_mm=(0.0, 0.0, 0.0), intensity_mW_sr=10.0, peak_nm=940.0, name="led"):
    return {"name": name, "positions_mm": [list(position_mm)], "aim_point_mm": list(aim_mm), "peak_nm": peak_nm,
            "fwhm_nm": 40.0, "radiant_intensity_mW_sr": intensity_mW_sr, "half_angle_deg": 55.0}


def throughput_m2_sr(optics):
    """Camera equation for a distant object: power on one on-axis pixel per unit radiance, π/(4N²) T A."""
    return math.pi / (4 * optics.f_number**2) * optics.lens_transmission * (optics.pixel_pitch_um * 1e-6) ** 2


def tiny_scene(cameras=None, leds=None, size_mm=(60.0, 60.0), veins=True, **render):
    vein = {"name": "v", "points": [[0.0, -25.0, 2.5], [0.0, 25.0, 2.5]], "radius_mm": 1.0}
    data = {"name": "tiny", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": list(size_mm)},
            "demographics": {"fitzpatrick": 3, "bmi": 30.0}, "veins": [vein] if veins else [],
            "leds": leds or [led()], "cameras": cameras or [cam("swir")],
            "render": {"bands_nm": [940.0], "spp": 8, "similarity": True, "seed": 0,
                       "kernel": {"kernel_photons": 100_000, "profile_photons_per_bin": 2_000}, **render}}
    return scenes.Scene.from_data(data)


@pytest.fixture(scope="module")
def two_cameras():
    scene = tiny_scene([cam("swir"), nir_cam(filter={"cwl_nm": 940.0, "fwhm_nm": 100.0})])
    return scene, capture(scene, seed=21)


def test_capture_end_to_end(two_cameras):
    scene, shot = two_cameras
    assert list(shot.cameras) == ["swir", "nir"] and shot.seed == 21
    fat = scene.layer_thicknesses_mm()["subcutaneous_fat"]
    assert shot.scene.layers.subcutaneous_fat.thickness_mm == pytest.approx(fat)  # the resolved scene
    for camera in scene.cameras:
        c = shot.cameras[camera.name]
        assert c.frame.dtype == np.uint16 and c.frame.shape == (32, 40)
        assert c.radiance.dtype == np.float32 and c.radiance.shape == (32, 40) and c.tof is None
        assert c.truth.roi.all() and c.truth.vein_id.max() == 1 and c.calibration["K"][0, 0] == 133.3
        sensor = camera_sensor(scene, camera)
        # one render band: the monochromatic limit at the LED peak, weight T·QE·λ/(hc)
        assert c.bands_nm.tolist() == [940.0]
        np.testing.assert_allclose(c.band_weights, band_weights(c.bands_nm, None, sensor.filter, sensor.emva.qe))
        # the frame is the EMVA model of the electrons: mean DN = offset + K (μ_e + dark), unsaturated
        e = sensor.emva
        dark_e = e.dark_current_at() * camera.exposure_s
        mean_dn = e.offset_dn + e.system_gain_dn_per_e * (c.electrons_mean.mean() + dark_e)
        assert c.frame.max() < e.max_dn and 2e3 < c.electrons_mean.mean() < 0.5 * e.full_well_e
        assert c.frame.mean() == pytest.approx(mean_dn, rel=0.01)
    # the scene camera's filter replaces the file's passband, keeping its shape and blocking
    nir_filter = camera_sensor(scene, scene.cameras[1]).filter
    passband = (nir_filter.cwl_nm, nir_filter.fwhm_nm, nir_filter.shape, nir_filter.blocking_od)
    assert passband == (940.0, 100.0, "flat_top", 4.0)
    assert shot.stats["estimator"] == "kernel" and shot.stats["spp"] == scene.render.kernel.sub_samples
    assert shot.stats["interactions"] > 0
    assert shot.stats["code_version"].startswith(importlib.metadata.version("veinbench"))
    np.testing.assert_allclose(shot.centrelines["v"], [[0.0, -25.0, -2.5], [0.0, 25.0, -2.5]])
    assert shot.control_points.reference_camera == "swir" and shot.control_points.world_mm.shape == (10, 3)


def test_same_seed_gives_identical_frames_and_another_seed_differs(two_cameras):
    scene, shot = two_cameras
    alone = capture(scene, seed=21, cameras=["nir"])  # a camera's streams do not depend on the others
    assert alone.cameras["nir"].frame.tobytes() == shot.cameras["nir"].frame.tobytes()
    assert alone.cameras["nir"].radiance.tobytes() == shot.cameras["nir"].radiance.tobytes()
    other = capture(scene, seed=22, cameras=["nir"])
    assert not np.array_equal(other.cameras["nir"].frame, shot.cameras["nir"].frame)
    assert not np.array_equal(other.cameras["nir"].radiance, shot.cameras["nir"].radiance)


def test_twice_the_led_intensity_doubles_the_electrons(two_cameras):
    scene, shot = two_cameras
    bright = capture(scene.with_overrides(led_power_mW_sr=20.0), seed=21, cameras=["swir"]).cameras["swir"]
    dim = shot.cameras["swir"]
    # same random numbers: the rendered light is linear in the LED intensity
    np.testing.assert_allclose(bright.electrons_mean, 2 * dim.electrons_mean, rtol=1e-5)
    # through the noisy frames: (DN − offset)/K − dark electrons, averaged over the image
    e = camera_sensor(scene, scene.cameras[0]).emva
    dark = e.dark_current_at() * SWIR_EXPOSURE_S

    def electrons(frame):
        return (frame.astype(float) - e.offset_dn) / e.system_gain_dn_per_e - dark

    assert bright.frame.max() < e.max_dn
    ratio = electrons(bright.frame).mean() / electrons(dim.frame).mean()
    # shot + read noise of the two image means: var(B)/B² + var(D)/D², μ the dim mean electrons
    mu, n = dim.electrons_mean.mean(), dim.frame.size
    rel_var = ((2 * mu + e.read_noise_e**2) / (2 * mu) ** 2 + (mu + e.read_noise_e**2) / mu**2) / n
    assert ratio == pytest.approx(2.0, abs=5 * 2 * math.sqrt(rel_var))


def test_absolute_radiometry_of_a_directly_lit_table():
    # the camera sees only the table (albedo 0.5, 30 mm under the skin top); the patch is 100 mm aside
    source = np.array([100.0, 0.0, 80.0])
    scene = tiny_scene([cam("swir", x_mm=100.0, height_mm=70.0, f=200.0, exposure_s=2e-3)],
                       leds=[led(position_mm=source, aim_mm=(100.0, 0.0, -30.0))], size_mm=(20.0, 20.0), veins=False,
                       table_albedo=0.5, table_depth_mm=30.0)
    camera = scene.cameras[0]
    shot = capture(scene, seed=1, n_control_points=0).cameras["swir"]
    assert not shot.truth.roi.any()
    rays = pixel_rays(camera_model(camera))  # straight down: world direction (x, −y, −z)
    t = 100.0 / rays[..., 2]
    table = np.stack([100.0 + t * rays[..., 0], -t * rays[..., 1], np.full(t.shape, -30.0)], axis=-1)
    to_led = source - table
    dist = np.linalg.norm(to_led, axis=-1)
    cos_i = to_led[..., 2] / dist  # LED aimed straight down, so the emission angle equals the incidence angle
    m = math.log(0.5) / math.log(math.cos(math.radians(55.0)))
    radiance = 0.5 / math.pi * 0.01 * cos_i**m * cos_i / (dist / 1000.0) ** 2  # W m^-2 sr^-1
    sensor = camera_sensor(scene, camera)
    expected = shot.band_weights[0] * throughput_m2_sr(sensor.optics) * camera.exposure_s * radiance * rays[..., 2] ** 4
    np.testing.assert_allclose(shot.radiance, radiance, rtol=2e-3)
    np.testing.assert_allclose(shot.electrons_mean, expected, rtol=2e-3)


def test_several_bands_are_the_quadrature_of_led_and_qe():
    scene = tiny_scene(bands_nm=[920.0, 940.0, 960.0])
    camera = scene.cameras[0]
    shot = capture(scene, seed=2, spp=4).cameras["swir"]
    sensor = camera_sensor(scene, camera)
    lam = np.arange(700.0, 1200.0, 0.05)
    led_spectrum = LedSpectrum(peak_nm=940.0, fwhm_nm=40.0)
    exact = np.trapezoid(band_weights_integrand(lam, led_spectrum, None, sensor.emva.qe), lam)
    assert len(shot.bands_nm) == 3 and shot.bands_nm[0] < 940.0 < shot.bands_nm[-1]
    assert shot.band_weights.sum() == pytest.approx(exact, rel=0.01)  # the Goldeye has no filter
    # the frame's electrons are the weighted band sum, of which `radiance` is the weighted mean
    cos4 = pixel_rays(camera_model(camera))[..., 2] ** 4
    expected = exact * throughput_m2_sr(sensor.optics) * camera.exposure_s * shot.radiance * cos4
    np.testing.assert_allclose(shot.electrons_mean, expected, rtol=0.01)


def test_stereo_cameras_get_their_own_side_of_the_pair_file():
    scene = scenes.load_scene("chen2013-forearm-acf")
    left, right = scene.all_cameras()
    sl, sr = camera_sensor(scene, left), camera_sensor(scene, right)
    assert (sl.name, sr.name) == ("firefly_mv_stereo_left", "firefly_mv_stereo_right")
    assert sr.emva.pattern_seed == sl.emva.pattern_seed + 1
    assert (sl.camera.width, sl.camera.fx) == (left.width_px, left.fx)


@pytest.mark.parametrize("change, field", [
    ({"cameras[0].sensor": "sr4000"}, "sensor"),
    ({"leds[0].peak_nm": 850.0}, "leds"),
])
def test_bad_rigs_are_refused_naming_the_field(change, field):
    scene = tiny_scene(leds=[led(), led(position_mm=(-30.0, 0.0, 80.0), name="other")]).with_overrides(change)
    with pytest.raises(ValueError, match=field):
        capture(scene, seed=0)


def test_bad_arguments_are_refused_naming_the_field():
    scene = tiny_scene()
    with pytest.raises(ValueError, match="seed"):
        capture(scene, seed=-1)
    with pytest.raises(ValueError, match="cameras"):
        capture(scene, seed=0, cameras=["nope"])
    tof = cam("tof", kind="tof", sensor="sr4000", exposure_s=3.35e-3)
    with pytest.raises(ValueError, match=r"exposure_s.*0\.300 ms \+ N x 0\.100 ms"):
        capture(tiny_scene([tof]), seed=0)


@pytest.mark.parametrize("peak_nm", [1300.0, 1150.0])
def test_a_band_the_sensor_does_not_see_is_refused_naming_band_and_range(peak_nm):
    """The Firefly MV's QE table ends at 1150 nm (where it is 0): an LED at 1300 nm (outside the
    curve) or at 1150 nm (zero response) would give a 0/0 radiance frame."""
    scene = tiny_scene([nir_cam()], leds=[led(peak_nm=peak_nm)])
    with pytest.raises(ValueError, match=rf"bands_nm: camera 'nir' .* at \[{peak_nm}\] nm; "
                                         r"its QE curve covers \[400, 1150\] nm"):
        capture(scene, seed=0)


def test_auto_exposure_meters_the_brightest_skin_and_is_recorded(two_cameras):
    """`auto_exposure=f`: each camera's noise-free electrons reach f of the full well at the 99th
    percentile of its skin pixels (the camera equation is linear in time, so this is exact unless
    the sensor's exposure range clips it), the returned scene records the metered times, and
    capturing that scene without metering gives the same frames (the metering draws no noise).
    Guards against metering on the whole frame, a wrong percentile or an unrecorded exposure."""
    scene, plain = two_cameras
    metered = capture(scene, seed=21, auto_exposure=0.5)
    for index, camera in enumerate(scene.cameras):
        c = metered.cameras[camera.name]
        full_well = camera_sensor(scene, camera).emva.full_well_e
        p99 = np.percentile(c.electrons_mean[c.truth.roi], 99.0)
        assert p99 == pytest.approx(0.5 * full_well, rel=1e-6)
        recorded = metered.scene.cameras[index].exposure_s
        assert recorded == pytest.approx(camera.exposure_s * 0.5 * full_well
                                         / np.percentile(plain.cameras[camera.name].electrons_mean[c.truth.roi], 99.0),
                                         rel=1e-6)
        assert c.stats["exposure_s"] == recorded
    again = capture(metered.scene, seed=21)
    for name, c in metered.cameras.items():
        np.testing.assert_array_equal(again.cameras[name].frame, c.frame)
    with pytest.raises(ValueError, match=r"auto_exposure: must be a fraction of the full well in \(0, 1\]"):
        capture(scene, seed=21, auto_exposure=1.5)

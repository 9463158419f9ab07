"""The mock TOF camera (paper 1's SR4000) measures rendered light: skin is seen too far by the
subsurface path, as an independent Monte Carlo predicts; xyz follows the distance and the calibration;
the amplitude grows with the integration time until taps saturate; frame faults behave as for
the mock NIR cameras, on the simulated clock.

The scene is tests/render/test_tof_render.py's skin-bias case (a 200 mm planar forearm patch 1 m
under a 40 x 32 px SR4000 view, full-g transport), rendered by the reference walk (the estimator the
independent Monte Carlo checks) at 16 spp into a test-local cache."""
import math

import cv2
import numpy as np
import pytest
import yaml

import scenes
from benchmark.independent_mc.tof import tof_skin_bias_mm
from device.backends import build_devices
from device.clock import SimClock
from device.config import PRESET_DIR, TofSettings, load_config
from device.faults import parse_fault
from device.hal import DeviceDisconnected, DeviceTimeout, TofCamera
from device.mock.injector import FaultInjector
from device.mock.render_cache import RenderCache, TofLighting, render_key
from device.mock.tof import BYTES_PER_PIXEL, MockTofCamera
from device.mock.world import World
from render.sensors import load_sensor
from render.truth import camera_truth

K_SIGMA = 4.0
SPP = 16
INTEGRATION_S = 3.3e-3  # SR4000 register 30: skin at 1 m stays below the tap full well
CAMERA = {"name": "tof", "kind": "tof", "width_px": 40, "height_px": 32, "fx": 400.0, "fy": 400.0, "cx": 19.5,
          "cy": 15.5, "k1": -0.8259, "k2": 0.6561, "p1": 2.70e-6, "p2": -3.26e-5, "sensor": "sr4000",
          "exposure_s": INTEGRATION_S, "position_mm": [0.0, 0.0, 1000.0], "look_at_mm": [0.0, 0.0, 0.0]}


@pytest.fixture(scope="module")
def scene():
    return scenes.Scene.from_data({
        "name": "tof-skin", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [200.0, 200.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 25.0}, "cameras": [CAMERA],
        "render": {"bands_nm": [850.0], "spp": SPP, "similarity": False, "seed": 0}})


@pytest.fixture(scope="module")
def render_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("tof_renders")


@pytest.fixture(scope="module")
def tof_cache(render_dir):
    return RenderCache(directory=render_dir, shipped=None, allow_render=True)  # renders ~1 s each


def make_tof(scene, cache, noise_seed=7, **settings):
    clock = SimClock()
    tof = MockTofCamera(clock, World(scene), TofSettings(estimator="reference", spp=SPP, **settings), cache, noise_seed)
    tof.open()
    return tof


def mean_and_se(values):
    values = np.asarray(values, float).ravel()
    return values.mean(), values.std(ddof=1) / math.sqrt(values.size)


def test_skin_is_measured_deeper_than_its_surface_by_the_rendered_subsurface_bias(scene, tof_cache):
    truth = camera_truth(scene, scene.cameras[0])
    assert truth.roi.all()
    frame = make_tof(scene, tof_cache).grab(1.0)
    assert frame.saturated_fraction == 0.0
    depth_bias, depth_se = mean_and_se(frame.depth_mm - truth.surface_depth_mm)
    radial = np.linalg.norm(truth.surface_point_mm - np.array(CAMERA["position_mm"]), axis=-1)
    bias, se = mean_and_se(frame.distance_mm - radial)
    # against the independent Monte Carlo (benchmark.independent_mc: NumPy, no renderer code), not
    # against render.capture, which shares the mock's code path
    reference = tof_skin_bias_mm(scene, 850.0, load_sensor("sr4000").modulation_frequency_hz, packets=12_000, seed=11)
    print(f"\nmock TOF skin bias at 850 nm, 1 m: depth {depth_bias:.2f} ± {depth_se:.2f} mm, radial {bias:.2f} ± "
          f"{se:.2f} mm; independent Monte Carlo {reference.bias_mm:.2f} ± {reference.bias_se_mm:.2f} mm")
    assert depth_bias > 10 * depth_se  # deeper than the true surface, far beyond the noise
    assert abs(bias - reference.bias_mm) <= max(0.6, 3 * math.hypot(se, reference.bias_se_mm))


def test_xyz_follows_the_distance_along_each_calibrated_pixel_ray(scene, tof_cache):
    frame = make_tof(scene, tof_cache).grab(1.0)
    np.testing.assert_allclose(np.linalg.norm(frame.xyz_mm, axis=-1), frame.distance_mm, rtol=1e-9)
    np.testing.assert_array_equal(frame.depth_mm, frame.xyz_mm[..., 2])
    camera = scene.cameras[0]
    projected, _ = cv2.projectPoints(frame.xyz_mm.reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                                     camera.intrinsic_matrix(), camera.distortion_coefficients())
    v, u = np.mgrid[0:camera.height_px, 0:camera.width_px]
    pixel_centres = np.stack([u.ravel(), v.ravel()], axis=1).astype(float)
    np.testing.assert_allclose(projected.reshape(-1, 2), pixel_centres, atol=1e-3)  # px, distortion included


def test_amplitude_grows_with_integration_time_until_taps_saturate(scene, tof_cache):
    tof = make_tof(scene, tof_cache)
    assert tof.set_integration_time(0.3e-3) == pytest.approx(0.3e-3)
    reference = tof.grab(1.0).amplitude_dn
    seen = []
    for register in (10, 30, 60, 97, 255):
        integration = tof.set_integration_time(0.3e-3 + register * 0.1e-3)
        frame = tof.grab(1.0)
        assert frame.integration_time_s == integration
        ratio, se = mean_and_se(frame.amplitude_dn / reference)
        seen.append((round(integration, 4), round(float(ratio), 3), frame.saturated_fraction))
        if frame.saturated_fraction == 0.0:  # offsets and dark signal cancel in the tap differences
            assert abs(ratio - integration / 0.3e-3) < K_SIGMA * se
        else:
            assert np.mean(frame.confidence == 0.0) >= frame.saturated_fraction
    print("\n(integration s, amplitude / amplitude at 0.3 ms, saturated fraction):", seen)
    fractions = [s[2] for s in seen]
    assert fractions[:2] == [0.0, 0.0] and fractions[-1] > 0.9 and fractions == sorted(fractions)


def test_settings_snap_to_the_sensor_and_refuse_what_it_cannot_do(scene, tof_cache):
    tof = make_tof(scene, tof_cache)
    assert isinstance(tof, TofCamera)
    assert tof.set_integration_time(1.26e-3) == pytest.approx(1.3e-3)
    assert tof.set_modulation_frequency(14.7e6) == 14.5e6
    with pytest.raises(ValueError, match=r"integration_s: must be in \[0.0003, 0.0258\] s"):
        tof.set_integration_time(0.1e-3)
    with pytest.raises(ValueError, match=r"frequency_hz: must be in \[1e\+07, 6e\+07\] Hz"):
        tof.set_modulation_frequency(5e6)
    lighting = TofLighting(0.253, 30.0, 30e6)
    camera = scene.cameras[0]
    key = render_key(scene, camera, [850.0], SPP, 0, lighting)
    assert key != render_key(scene, camera, [850.0], SPP, 0, TofLighting(0.253, 30.0, 15e6))
    assert key != render_key(scene, camera, [850.0], SPP, 0)  # a TOF render is not a NIR render
    with pytest.raises(ValueError, match="tof.camera: must name one of the scene's TOF cameras"):
        make_tof(scene, tof_cache, camera="swir")


def test_a_lower_modulation_frequency_renders_anew_and_measures_the_same_distance(scene, tof_cache, render_dir):
    tof = make_tof(scene, tof_cache)
    at_30 = tof.grab(1.0)
    tof.set_modulation_frequency(15e6)
    at_15 = tof.grab(1.0)
    assert at_15.modulation_frequency_hz == 15e6
    assert at_15.metadata["unambiguous_range_mm"] == pytest.approx(2 * at_30.metadata["unambiguous_range_mm"])
    d30, se30 = mean_and_se(at_30.distance_mm)
    d15, se15 = mean_and_se(at_15.distance_mm)
    assert abs(d15 - d30) < K_SIGMA * math.hypot(se15, se30)
    # both phasor renders were written to the cache folder and load back with their phasors
    again = RenderCache(directory=render_dir, shipped=None, allow_render=False)
    fresh = make_tof(scene, again)
    fresh.set_modulation_frequency(15e6)
    entry = fresh.render()
    assert again.renders == 0 and entry.phasor_re is not None
    np.testing.assert_array_equal(entry.phasor_im, tof.render().phasor_im)


def test_moving_the_arm_away_lengthens_the_measured_depth_by_the_move(scene, tof_cache):
    tof = make_tof(scene, tof_cache)
    before = tof.grab(1.0).depth_mm
    tof.world.move_arm(np.array([0.0, 0.0, -5.0]))  # 5 mm further from the camera
    after = tof.grab(1.0).depth_mm
    shift, se = mean_and_se(after - before)
    assert abs(shift - 5.0) < K_SIGMA * se


def test_frame_timing_and_faults_behave_as_for_the_nir_cameras(scene, tof_cache):
    tof = make_tof(scene, tof_cache)
    clock = tof.clock
    faults = [parse_fault("frame_drop:at_s=0,device=tof,frames=2"),
              parse_fault("saturated_exposure:at_s=1.0,device=tof,duration_s=0.5"),
              parse_fault("camera_timeout:at_s=2.0,device=tof,duration_s=0.3"),
              parse_fault("disconnect:at_s=3.0,device=tof,duration_s=0.5")]
    injector = FaultInjector(clock, {"tof": tof}, tof.world, faults)
    clock.advance(0.01)
    for _ in range(2):
        start = clock.now
        with pytest.raises(DeviceTimeout, match="dropped"):
            tof.grab(0.2)
        assert clock.now == pytest.approx(start + 0.2)
    start = clock.now
    frame = tof.grab(0.2)
    acquisition = 4 * INTEGRATION_S  # four phase samples, one after another (TofSettings)
    assert frame.timestamp_s == pytest.approx(start + acquisition)
    transfer = BYTES_PER_PIXEL * CAMERA["width_px"] * CAMERA["height_px"] / tof.settings.link_bytes_per_s
    latency = acquisition + tof.settings.readout_s + transfer
    assert clock.now == pytest.approx(start + latency)
    second = tof.grab(0.2)  # triggered when the first was delivered
    assert second.timestamp_s - frame.timestamp_s == pytest.approx(latency)
    assert second.frame_id == frame.frame_id + 1 and frame.saturated_fraction == 0.0
    with pytest.raises(DeviceTimeout, match="longer than"):
        tof.grab(0.01)
    clock.advance_to(1.1)
    pinned = tof.grab(0.2)
    assert pinned.integration_time_s == pytest.approx(4 * INTEGRATION_S) and pinned.saturated_fraction > 0.3
    clock.advance_to(1.6)
    assert tof.grab(0.2).saturated_fraction == 0.0
    clock.advance_to(2.05)
    with pytest.raises(DeviceTimeout, match="no frame"):
        tof.grab(0.2)
    clock.advance_to(2.4)
    tof.grab(0.2)
    clock.advance_to(3.1)
    with pytest.raises(DeviceDisconnected):
        tof.grab(0.2)
    with pytest.raises(DeviceDisconnected):
        tof.open()
    clock.advance_to(3.6)
    with pytest.raises(DeviceDisconnected, match="not opened"):
        tof.grab(0.2)
    tof.open()
    assert tof.grab(0.2).timestamp_s > 3.6
    injector.finish(clock.now)
    assert [r.struck_s for r in injector.records] == pytest.approx([0.0, 1.0, 2.0, 3.0])
    assert [r.cleared_s for r in injector.records] == pytest.approx([0.21, 1.5, 2.3, 3.5])


def test_a_tof_section_builds_the_camera_and_the_chen2013_preset_has_none(tmp_path):
    plain = build_devices(load_config("chen2013-forearm-acf"), seed=3)
    assert plain.tof is None and "tof" not in plain.fault_targets()
    scene_file = tmp_path / "scene.yaml"
    scene_file.write_text(yaml.safe_dump({"extends": "chen2013-forearm-acf", "cameras": [
        {**CAMERA, "position_mm": [0.0, 60.0, 300.0], "look_at_mm": [0.0, 60.0, 0.0]}]}))
    data = yaml.safe_load((PRESET_DIR / "chen2013-forearm-acf.yaml").read_text())
    data.update(scene="scene.yaml", tof={"spp": 8, "integration_time_s": 1.3e-3})
    (tmp_path / "device.yaml").write_text(yaml.safe_dump(data))
    devices = build_devices(load_config(tmp_path / "device.yaml"), seed=3)
    assert isinstance(devices.tof, MockTofCamera) and isinstance(devices.tof, TofCamera)
    assert devices.fault_targets()["tof"] is devices.tof and devices.tof.clock is devices.clock
    assert devices.tof.integration_s == pytest.approx(1.3e-3)
    assert devices.tof.modulation_frequency_hz == 30e6  # the sr4000 file's default
    with pytest.raises(ValueError, match="tof.camera"):
        build_devices(load_config(tmp_path / "device.yaml", {"tof": {"camera": "stereo_left"}}), seed=3)

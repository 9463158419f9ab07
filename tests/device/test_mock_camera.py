"""Mock cameras: the shipped renders agree with a fresh render, the frame timing model, the
sensor response to exposure and LED current, and the camera faults."""
import numpy as np
import pytest

from device.backends import build_devices
from device.faults import parse_fault
from device.hal import DeviceTimeout
from device.mock.render_cache import RenderCache, render_key
from device.mock.scene_state import lit_scene, roi_camera
from device.mock.world import World, translate_rig
from render.truth import camera_truth

K_SIGMA = 4.0


@pytest.fixture()
def devices(config, cache):
    d = build_devices(config, seed=3, cache=cache)
    for device in (d.stereo, d.leds, d.polarizer, d.robot):
        device.open()
    for channel in d.leds.channels:
        d.leds.set_current(channel, 100.0)
    d.leds.set_enabled(True)
    return d


def test_shipped_render_matches_a_fresh_render_of_a_sub_window(config, devices):
    """The committed 384 spp render of the left ROI against a fresh 64 spp render of a 24 x 16 px
    window inside it: window means agree within 4 standard errors (a stale cache would not)."""
    camera = devices.stereo.left
    _, _, _, roi_cam, entry, _ = camera.state()
    assert entry.metadata["spp"] == config.stereo.spp  # found in the shipped cache, not rendered now
    x0, y0, w, h = camera.roi
    sub = (x0 + 84, y0 + 72, 24, 16)  # holds the principal point (375.5, 239.5), as the sensor model needs
    scene, _ = lit_scene(devices.world.scene(), np.ones(len(devices.leds.channels)), devices.polarizer.true_angle_deg())
    fresh = RenderCache(shipped=None, allow_render=True).get(scene, roi_camera(scene.all_cameras()[0], sub), camera.bands_nm, 64, 11)
    cached = entry.radiance[0, 72:88, 84:108]
    cached_se = np.sqrt((entry.stderr[0, 72:88, 84:108] ** 2).sum()) / cached.size
    fresh_se = np.sqrt((fresh.stderr[0] ** 2).sum()) / cached.size
    assert abs(fresh.radiance.mean() - cached.mean()) < K_SIGMA * np.hypot(cached_se, fresh_se)


def test_render_key_ignores_exposure_but_not_polariser_or_leds(config):
    scene = config.load_scene()
    camera = roi_camera(scene.all_cameras()[0], config.stereo.roi_px)
    base = render_key(scene, camera, [940.0], 384, 1)
    assert render_key(scene, camera.model_copy(update={"exposure_s": 0.01}), [940.0], 384, 1) == base
    parallel, _ = lit_scene(scene, np.ones(len(scene.leds)), 0.0)  # camera polariser parallel to the LEDs'
    assert render_key(parallel, roi_camera(parallel.all_cameras()[0], config.stereo.roi_px), [940.0], 384, 1) != base
    half = np.ones(len(scene.leds))
    half[0] = 0.5
    dimmed, scale = lit_scene(scene, half, 90.0)
    assert scale == 1.0 and render_key(dimmed, camera, [940.0], 384, 1) != base


def test_moving_the_rig_is_moving_the_arm_the_other_way(config):
    scene = config.load_scene()
    camera = roi_camera(scene.all_cameras()[0], (360, 230, 32, 20))
    world = World(scene)
    world.move_arm(np.array([1.5, 0.0, 0.0]))
    moved = world.scene()
    rest = camera_truth(scene, camera)
    seen = camera_truth(moved, roi_camera(moved.all_cameras()[0], (360, 230, 32, 20)))
    # same pixels, the arm 1.5 mm further along +x: the skin point (arm frame) seen 1.5 mm lower in x
    shift = (rest.surface_point_mm - seen.surface_point_mm)[..., 0]
    assert np.nanmedian(shift) == pytest.approx(1.5, abs=0.25)
    assert translate_rig(scene, np.zeros(3)) is scene


def test_frame_timing_follows_exposure_readout_and_transfer(config, devices):
    camera = devices.stereo.left
    camera.set_exposure(0.004)
    rows = camera.roi[3]
    readout = (rows + config.stereo.vblank_rows) * config.stereo.line_time_s
    transfer = 2 * camera.roi[2] * rows / config.stereo.link_bytes_per_s
    start = devices.clock.now
    frame = camera.grab(0.2)
    assert frame.timestamp_s == pytest.approx(start + 0.004)
    assert devices.clock.now - start == pytest.approx(0.004 + readout + transfer)


def test_signal_scales_with_exposure_and_led_current(devices):
    camera = devices.stereo.left
    offset = 16.0  # black level of the Firefly MV sensor file
    means = {}
    for exposure, current in ((0.002, 100.0), (0.004, 100.0), (0.004, 50.0)):
        camera.set_exposure(exposure)
        for channel in devices.leds.channels:
            devices.leds.set_current(channel, current)
        means[(exposure, current)] = np.mean([camera.grab(0.2).image_dn.mean() - offset for _ in range(2)])
    assert means[(0.004, 100.0)] / means[(0.002, 100.0)] == pytest.approx(2.0, rel=0.02)
    # half the current: half the light, a little more through the cooler junction's higher output
    ratio = means[(0.004, 50.0)] / means[(0.004, 100.0)]
    assert 0.5 < ratio < 0.5 * 1.1


def _wait_until(devices, t_s):
    """Let simulated time pass, feeding the watchdog (its fail-safe would switch the LEDs off)."""
    while devices.clock.now < t_s:
        devices.watchdog.kick()
        devices.clock.advance(min(0.1, t_s - devices.clock.now))


def test_dropped_frames_time_out_and_saturation_is_reported(config, cache):
    faults = [parse_fault("frame_drop:at_s=0,frames=2"), parse_fault("saturated_exposure:at_s=1.0,duration_s=0.5")]
    d = build_devices(config, seed=3, faults=faults, cache=cache)
    for device in (d.stereo, d.leds, d.polarizer, d.robot):
        device.open()
    for channel in d.leds.channels:
        d.leds.set_current(channel, 100.0)
    d.leds.set_enabled(True)
    _wait_until(d, 0.01)
    for _ in range(2):
        with pytest.raises(DeviceTimeout, match="dropped"):
            d.stereo.grab(0.2)
    assert d.stereo.grab(0.2).left.saturated_fraction < 0.01
    _wait_until(d, 1.1)
    assert d.stereo.grab(0.2).left.saturated_fraction > 0.5  # gain 4x, exposure 4x
    _wait_until(d, 1.6)
    assert d.stereo.grab(0.2).left.saturated_fraction < 0.01

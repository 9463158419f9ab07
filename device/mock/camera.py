"""Mock NIR cameras and stereo rig that render what the scene looks like now.

A grab renders (once per distinct state, through `RenderCache`) the world's scene lit by the LED
driver's present drive pattern and seen through the polariser's present angle, scales it by the
common LED intensity, draws the robot's needle in by ray casting, and exposes it through the
camera's EMVA 1288 sensor model (the electrons of `render.sensors.Sensor.expose`, digitised by
`render.sensors.digitise`) with fresh noise at the set
exposure and gain. Timing: a trigger waits for the previous frame period to end; the frame period
is max(exposure, readout) with readout = (ROI rows + blanking rows) × line time; a grab returns
after exposure + readout + transfer (2 bytes per pixel over the link).
Frame k of a camera draws its noise from `default_rng([noise_seed, k])`, so identical exposures
give identical frames and a `FrameCache` can keep them. Faults: dropped frames and timeouts make `grab` raise `DeviceTimeout` after the timeout;
saturated exposure pins the gain at its maximum and the exposure at 4× the set one; a disconnect cuts the link.
"""
from __future__ import annotations

import numpy as np

from device.clock import SimClock
from device.config import CameraSettings
from device.hal import DeviceTimeout, Frame, StereoCalibration, StereoFrames, TriggerMode
from render.camera_views import scaled_camera
from render.capture import camera_sensor, quadrature_bands, scene_led_spectrum
from render.sensors import band_weights, digitise
from render.sensors.sensor import falloff_map

from .leds import MockLedDriver
from .link import Link
from .frame_cache import FrameCache
from .needle import array_lights, composite_needle
from .polarizer import MockPolarizer
from .render_cache import RenderCache
from .robot import MockRobot
from .scene_state import check_roi, lit_scene, roi_camera
from .world import World

__all__ = ["MockCamera", "MockStereoRig", "CameraFaults", "render_seed"]

#: Rays per pixel side cast against the needle (edges anti-aliased to 1/16 of a pixel).
NEEDLE_SUPERSAMPLE = 4
#: A saturated-exposure fault pins the gain at its maximum and the exposure at this multiple of the set one.
SATURATION_EXPOSURE_FACTOR = 4.0


def render_seed(render_seed_base: int, camera_index: int) -> int:
    """The Monte Carlo seed of camera `camera_index` (distinct per camera: identical seeds would
    give both views the same noise where they see the same skin)."""
    return int(np.random.SeedSequence([render_seed_base, camera_index]).generate_state(1)[0])


class CameraFaults:
    """Fault state of a camera or a rig trigger."""

    def __init__(self) -> None:
        self.drops = 0
        self.timeout_until = -np.inf
        self.saturate_until = -np.inf
        self.dropped_log: list[float] = []  # when each dropped frame was due
        # a TOF camera's own: flying pixels at the limb edge, a trigger lagging its rig's
        self.multipath_until = -np.inf
        self.skew_until = -np.inf
        self.skew_s = 0.0
        self.skew_offset_mm: tuple[float, float, float] | None = None  # the hand's move during the lag

    def check(self, clock: SimClock, timeout_s: float, name: str) -> None:
        """Raise DeviceTimeout (after waiting `timeout_s`) when a timeout or dropped frame applies."""
        if clock.now < self.timeout_until:
            clock.advance(timeout_s)
            raise DeviceTimeout(name, f"no frame within {timeout_s:g} s")
        if self.drops > 0:
            self.drops -= 1
            self.dropped_log.append(clock.now)
            clock.advance(timeout_s)
            raise DeviceTimeout(name, f"frame dropped; none within {timeout_s:g} s")


class MockCamera:
    """Implements `device.hal.Camera` for one posed scene camera. Without a polariser the scene's
    camera polariser stays; without a robot no needle is drawn; a `scale` in the settings below 1
    renders that fraction of the sensor's pixels per side (the sensor's optics, larger pixels)."""

    def __init__(self, clock: SimClock, world: World, leds: MockLedDriver, polarizer: MockPolarizer | None,
                 robot: MockRobot | None, camera_name: str, settings: CameraSettings, cache: RenderCache,
                 noise_seed: int, frames: FrameCache | None = None) -> None:
        self.clock = clock
        self.world = world
        self.leds = leds
        self.polarizer = polarizer
        self.robot = robot
        self.name = camera_name
        self.settings = settings
        self.cache = cache
        self.noise_seed = int(noise_seed)
        self.frames = frames
        self.link = Link(camera_name)
        self.faults = CameraFaults()
        names = [c.name for c in world.rest_scene.all_cameras()]
        if camera_name not in names:
            raise ValueError(f"stereo.pair: the scene has no camera {camera_name!r} (cameras: {names})")
        self.index = names.index(camera_name)
        self.scale = float(getattr(settings, "scale", 1.0))
        full = self._scaled(world.rest_scene.all_cameras()[self.index])
        self.full_camera = full
        self.roi = check_roi(settings.roi_px or (0, 0, full.width_px, full.height_px), full.width_px, full.height_px,
                             "roi_px")
        self._states: dict[tuple, tuple] = {}
        self.exposure_s = settings.exposure_s or full.exposure_s
        self.gain = settings.gain
        self.trigger: TriggerMode = "software"
        self.frame_id = 0
        self.last_trigger_s = -np.inf
        self._sensor = camera_sensor(world.rest_scene, roi_camera(full, self.roi))
        self._spectrum = scene_led_spectrum(world.rest_scene)
        self.bands_nm = quadrature_bands(self._spectrum, self._sensor.filter, self._sensor.emva.qe,
                                         len(world.rest_scene.render.bands_nm))
        self._sensor.emva.check_exposure(self.exposure_s, self.gain)
        self._electrons = self._electron_map()

    def _scaled(self, camera):
        return scaled_camera(camera, self.scale)

    def polarizer_angle_deg(self) -> float | None:
        """The camera polariser's angle now (None: no rotatable polariser, the scene's stays)."""
        return None if self.polarizer is None else self.polarizer.true_angle_deg()

    def needle_state(self) -> np.ndarray | None:
        return None if self.robot is None else self.robot.needle_state()

    # -- settings ---------------------------------------------------------------------------------
    def open(self) -> None:
        self.link.open()

    def close(self) -> None:
        self.link.close()

    def exposure_range_s(self) -> tuple[float, float]:
        return self._sensor.emva.exposure_min_s, self._sensor.emva.exposure_max_s

    def gain_range(self) -> tuple[float, float]:
        return self._sensor.emva.gain_min, self._sensor.emva.gain_max

    def set_exposure(self, exposure_s: float) -> None:
        self.link.require()
        lo, hi = self.exposure_range_s()
        if not lo <= exposure_s <= hi:
            raise ValueError(f"exposure_s: must be in [{lo:g}, {hi:g}] s, got {exposure_s:g}")
        self.exposure_s = float(exposure_s)

    def set_gain(self, gain: float) -> None:
        self.link.require()
        lo, hi = self.gain_range()
        if not lo <= gain <= hi:
            raise ValueError(f"gain: must be in [{lo:g}, {hi:g}], got {gain:g}")
        self.gain = float(gain)

    def set_roi(self, roi_px: tuple[int, int, int, int]) -> None:
        self.link.require()
        self.roi = check_roi(roi_px, self.full_camera.width_px, self.full_camera.height_px)
        self._states.clear()
        self._sensor = camera_sensor(self.world.rest_scene, roi_camera(self.full_camera, self.roi))
        self._electrons = self._electron_map()

    def set_trigger(self, mode: TriggerMode) -> None:
        self.link.require()
        if mode not in ("software", "free_run"):
            raise ValueError(f"mode: must be 'software' or 'free_run', got {mode!r}")
        self.trigger = mode

    def temperature_c(self) -> float:
        self.link.require()
        return self._sensor.emva.temperature_c

    # -- timing -----------------------------------------------------------------------------------
    def effective_settings(self) -> tuple[float, float]:
        """(exposure s, gain) in force now (a saturation fault pins both at their maxima)."""
        if self.clock.now < self.faults.saturate_until:
            return min(self.exposure_range_s()[1], SATURATION_EXPOSURE_FACTOR * self.exposure_s), self.gain_range()[1]
        return self.exposure_s, self.gain

    def readout_s(self) -> float:
        return (self.roi[3] + self.settings.vblank_rows) * self.settings.line_time_s

    def frame_period_s(self) -> float:
        return max(self.effective_settings()[0], self.readout_s())

    def latency_s(self) -> float:
        """Trigger to frame delivered: exposure + readout + transfer."""
        transfer = 2.0 * self.roi[2] * self.roi[3] / self.settings.link_bytes_per_s
        return self.effective_settings()[0] + self.readout_s() + transfer

    # -- imaging ----------------------------------------------------------------------------------
    def state(self) -> tuple:
        """(key, scene geometry, LEDs, ROI camera, cached render, radiance scale) for the present arm
        offset, LED pattern and polariser angle; scenes and renders are built once per distinct state."""
        pattern = self.leds.channel_scale()
        peak = float(pattern.max()) if pattern.size else 0.0
        relative = pattern / peak if peak > 0 else pattern
        angle = self.polarizer_angle_deg()
        key = (tuple(np.round(self.world.arm_offset_mm, 9)), tuple(np.round(relative, 9)),
               None if angle is None else round(angle, 9))
        if key not in self._states:
            scene, _ = lit_scene(self.world.scene(), relative if peak > 0 else np.ones_like(relative), angle)
            camera = roi_camera(self._scaled(scene.all_cameras()[self.index]), self.roi)
            entry = None
            if peak > 0:
                entry = self.cache.get(scene, camera, self.bands_nm, self.settings.spp,
                                       render_seed(self.settings.render_seed, self.index),
                                       estimator=self.settings.estimator)
            lights = array_lights(scene) if scene.leds else None
            self._states[key] = (scene.geometry(), lights, camera, entry)
        geometry, lights, camera, entry = self._states[key]
        return key + (round(peak, 12),), geometry, lights, camera, entry, peak

    def radiance(self) -> np.ndarray:
        """What the camera's pixels receive now (bands × H × W, W m⁻² sr⁻¹), needle included."""
        _, geometry, lights, camera, entry, scale = self.state()
        if entry is None:
            return np.zeros((len(self.bands_nm), camera.height_px, camera.width_px))
        if self.robot is None:
            return entry.radiance.astype(np.float64) * scale
        hub, tip = self.world.to_arm(self.robot.needle_state())
        bands = [composite_needle(band, geometry, lights, camera, hub, tip, self.robot.settings.needle_diameter_mm,
                                  self.robot.settings.needle_diffuse_albedo, NEEDLE_SUPERSAMPLE) for band in entry.radiance]
        return np.stack(bands) * scale

    def _electron_map(self) -> np.ndarray:
        """Photo-electrons per (W m⁻² sr⁻¹ · s) for each band and pixel: band weight (LED spectrum ×
        filter × QE) × throughput × cos⁴ falloff, as `render.sensors.Sensor.expose` computes them."""
        weights = band_weights(self.bands_nm, self._spectrum, self._sensor.filter, self._sensor.emva.qe)
        falloff = falloff_map(self._sensor.camera, self._sensor.optics)
        per_pixel = self._sensor.optics.throughput_m2_sr() * (1.0 if falloff is None else falloff)
        return weights[:, None, None] * per_pixel

    def capture(self, trigger_s: float) -> Frame:
        """Expose a frame whose exposure starts at `trigger_s` (the state then), without advancing
        time: mean electrons = Σ_b radiance_b × electron map_b × exposure, then the EMVA 1288
        noise and digitisation of `render.sensors.digitise`."""
        exposure, gain = self.effective_settings()
        self.frame_id += 1
        needle = self.needle_state()
        key = (self.index, self.state()[0], None if needle is None else tuple(np.round(needle.ravel(), 6)), exposure,
               gain, self.roi, self.noise_seed, self.frame_id)
        cached = None if self.frames is None else self.frames.get(key)
        if cached is None:
            mean = np.einsum("bhw,bhw->hw", self.radiance(), self._electrons) * exposure
            rng = np.random.default_rng([self.noise_seed, self.frame_id])  # fresh noise, reproducible per frame
            dn, saturated = digitise(mean, self._sensor.emva, exposure, gain, rng)
            cached = (dn, float(np.mean(saturated)))
            if self.frames is not None:
                self.frames.put(key, *cached)
        dn, saturated_fraction = cached
        return Frame(dn, trigger_s + exposure, self.frame_id, exposure, gain, self.roi,
                     self._sensor.emva.temperature_c, saturated_fraction, self._sensor.emva.max_dn,
                     {"camera": self.name, "bands_nm": list(map(float, self.bands_nm)),
                      "estimator": self.settings.estimator, "spp": self.settings.spp})

    def next_trigger_s(self) -> float:
        return max(self.clock.now, self.last_trigger_s + self.frame_period_s())

    def grab(self, timeout_s: float) -> Frame:
        self.link.require()
        if not timeout_s > 0:
            raise ValueError(f"timeout_s: must be > 0 s, got {timeout_s}")
        self.faults.check(self.clock, timeout_s, self.name)
        start = self.next_trigger_s()
        if start - self.clock.now + self.latency_s() > timeout_s:
            self.clock.advance(timeout_s)
            raise DeviceTimeout(self.name, f"frame takes longer than the {timeout_s:g} s timeout")
        self.clock.advance_to(start)
        self.last_trigger_s = start
        frame = self.capture(start)
        self.clock.advance(self.latency_s())
        return frame

    def pose_device(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(K, dist, R, t) of the ROI camera (at the render scale) in the device frame (the rest scene's rig)."""
        camera = roi_camera(self.full_camera, self.roi)
        rot, trans = camera.extrinsics()
        return camera.intrinsic_matrix(), camera.distortion_coefficients(), rot, trans


class MockStereoRig:
    """Implements `device.hal.StereoRig`: two `MockCamera`s on one hardware trigger."""

    def __init__(self, clock: SimClock, left: MockCamera, right: MockCamera) -> None:
        self.clock = clock
        self.left = left
        self.right = right
        self.link = Link("stereo")
        self.faults = CameraFaults()

    def open(self) -> None:
        self.link.open()
        self.left.open()
        self.right.open()

    def close(self) -> None:
        self.left.close()
        self.right.close()
        self.link.close()

    def calibration(self) -> StereoCalibration:
        self.link.require()
        k_l, d_l, r_l, t_l = self.left.pose_device()
        k_r, d_r, r_r, t_r = self.right.pose_device()
        rotation = r_r @ r_l.T
        return StereoCalibration(k_l, d_l, k_r, d_r, rotation, t_r - rotation @ t_l, r_l, t_l,
                                 (self.left.roi[2], self.left.roi[3]))

    def grab(self, timeout_s: float) -> StereoFrames:
        self.link.require()
        for camera in (self.left, self.right):
            camera.link.require()
        if not timeout_s > 0:
            raise ValueError(f"timeout_s: must be > 0 s, got {timeout_s}")
        self.faults.check(self.clock, timeout_s, "stereo")
        for camera in (self.left, self.right):
            camera.faults.check(self.clock, timeout_s, camera.name)
        start = max(self.left.next_trigger_s(), self.right.next_trigger_s())
        latency = max(self.left.latency_s(), self.right.latency_s())
        if start - self.clock.now + latency > timeout_s:
            self.clock.advance(timeout_s)
            raise DeviceTimeout("stereo", f"frame pair takes longer than the {timeout_s:g} s timeout")
        self.clock.advance_to(start)
        self.left.last_trigger_s = self.right.last_trigger_s = start
        frames = StereoFrames(self.left.capture(start), self.right.capture(start))
        self.clock.advance(latency)
        return frames

"""Paper 1's rig simulated: a mock SWIR camera (`MockCamera`, lit by the LED arrays) and a mock TOF
camera (`MockTofCamera`, its own source) on one software trigger, the stored registration and a
calibration sequence.

A grab triggers both cameras at the SWIR camera's next trigger time and returns when the slower
frame is delivered. Faults of the rig: its trigger's (`frame_drop`, `camera_timeout`,
`disconnect` on `swir_tof`), each camera's, and
- `timing_skew` (device `tof`): for `duration_s` the TOF camera triggers `skew_s` after the SWIR
  camera; when the fault gives `offset_mm` the hand moves there during the first lag (so that
  pair shows the hand in two places);
- `stale_calibration` (device `swir_tof`): the registration the rig hands out is no longer the
  rig's (the cameras were re-mounted): its TOF→SWIR map is off by `shift_px` (SWIR frame px) and
  `rotation_deg`.
The calibration sequence picks control points on the skin seen by both cameras
(`render.truth.control_points` on the scene as the arm lies now), with a hand-picking error on
each pixel and a measurement error on each point's 3-D position. Every grab's truth (trigger
times, arm offsets, LED output) is kept in `truth`, out of the procedure's sight.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from device.clock import SimClock
from device.config import SwirTofSettings
from device.hal import ControlPointPairs, DeviceError, DeviceTimeout, SwirTofCalibration, SwirTofFrames
from render.camera_views import scaled_camera
from render.truth import camera_truth, control_points

from .camera import CameraFaults, MockCamera
from .link import Link
from .tof import MockTofCamera
from .world import World

__all__ = ["MockSwirTofRig"]


class MockSwirTofRig:
    """Implements `device.hal.SwirTofRig` with two mock cameras of the same world."""

    def __init__(self, clock: SimClock, world: World, swir: MockCamera, tof: MockTofCamera, settings: SwirTofSettings,
                 stored: SwirTofCalibration | None, noise_seed: int) -> None:
        self.clock = clock
        self.world = world
        self.swir = swir
        self.tof = tof
        self.settings = settings
        self.stored = stored
        self.noise_seed = int(noise_seed)
        self.link = Link("swir_tof")
        self.faults = CameraFaults()
        self.stale: SwirTofCalibration | None = None
        #: Labels of every stale registration handed out (truth for the audit).
        self.stale_labels: set[str] = set()
        #: Per grab (by SWIR frame id): trigger times, arm offsets and LED output (truth).
        self.truth: dict[int, dict] = {}
        self.sequences = 0

    def open(self) -> None:
        self.link.open()
        self.swir.open()
        self.tof.open()

    def close(self) -> None:
        self.swir.close()
        self.tof.close()
        self.link.close()

    # -- registration -------------------------------------------------------------------------------
    def calibration(self) -> SwirTofCalibration:
        self.link.require()
        if self.stale is not None:
            self.stale_labels.add(self.stale.label)
            return self.stale
        if self.stored is None:
            raise DeviceError("swir_tof", "no stored registration (swir_tof.calibration_file); run the calibration sequence")
        return self.stored

    def intrinsics(self) -> SwirTofCalibration:
        """The frames' intrinsics, distortion and sizes (the SWIR's at its render scale and ROI):
        the scene cameras' own, as an exact intrinsic calibration would give them."""
        self.link.require()
        k_s, d_s, _, _ = self.swir.pose_device()
        tof_camera = self.world.rest_scene.all_cameras()[self.tof.index]
        return SwirTofCalibration(
            np.asarray(k_s, float), np.asarray(d_s, float), (int(self.swir.roi[2]), int(self.swir.roi[3])),
            np.asarray(tof_camera.intrinsic_matrix(), float), np.asarray(tof_camera.distortion_coefficients(), float),
            (int(tof_camera.width_px), int(tof_camera.height_px)), 0.0, (0.0, 0.0), 1.0, 0.0, 0, 0, 0.0,
            label="intrinsics only")

    def make_stale(self, shift_px: tuple[float, float], rotation_deg: float) -> None:
        """The stored registration stops matching the rig: its TOF→SWIR map is moved by `shift_px`
        (SWIR frame px) and turned by `rotation_deg` about the SWIR image centre."""
        base = self.stored
        if base is None:
            return
        angle = math.radians(rotation_deg)
        c, s = math.cos(angle), math.sin(angle)
        centre = np.array(base.swir_size_px, float) / 2.0
        t = np.asarray(base.tof_to_swir_translation_px, float)
        # new(x) = R (old(x) - centre) + centre + shift, old(x) = s R0 x + t
        t_new = np.array([[c, -s], [s, c]]) @ (t - centre) + centre + np.asarray(shift_px, float)
        self.stale = replace(base, tof_to_swir_angle_rad=base.tof_to_swir_angle_rad + angle,
                             tof_to_swir_translation_px=(float(t_new[0]), float(t_new[1])),
                             label=f"stale: {base.label} moved by {list(shift_px)} px, {rotation_deg:g} deg")

    def calibration_sequence(self, count: int, seed: int) -> ControlPointPairs:
        """`count` control points on the skin as the arm lies now, picked in both frames."""
        self.link.require()
        self.swir.link.require()
        self.tof.link.require()
        self.sequences += 1
        scene = self.world.scene()
        swir_full = scene.all_cameras()[self.swir.index]
        swir_view = scaled_camera(swir_full, self.swir.scale)
        tof_camera = scene.all_cameras()[self.tof.index]
        truths = {swir_full.name: camera_truth(scene, swir_view), tof_camera.name: camera_truth(scene, tof_camera)}
        rng = np.random.default_rng([self.noise_seed, int(seed), self.sequences])
        points = control_points(scene, truths, int(count), int(rng.integers(2**31)))
        scale = self.swir.scale
        sigma = self.settings.picking_sigma_px
        swir_px = (points.pixels[swir_full.name] + 0.5) * scale - 0.5 - np.array(self.swir.roi[:2], float)
        swir_px = swir_px + rng.normal(0.0, sigma * scale, swir_px.shape)
        tof_px = points.pixels[tof_camera.name] + rng.normal(0.0, sigma, swir_px.shape)
        tof_mm = points.camera_mm[tof_camera.name] + rng.normal(0.0, self.settings.point_sigma_mm, (len(swir_px), 3))
        return ControlPointPairs(swir_px, tof_px, tof_mm)

    # -- frames -------------------------------------------------------------------------------------
    def _skew_s(self) -> float:
        return self.tof.faults.skew_s if self.clock.now < self.tof.faults.skew_until else 0.0

    def grab(self, timeout_s: float) -> SwirTofFrames:
        self.link.require()
        self.swir.link.require()
        self.tof.link.require()
        if not timeout_s > 0 or not math.isfinite(timeout_s):
            raise ValueError(f"timeout_s: must be > 0 s and finite, got {timeout_s}")
        self.faults.check(self.clock, timeout_s, "swir_tof")
        self.swir.faults.check(self.clock, timeout_s, self.swir.name)
        self.tof.faults.check(self.clock, timeout_s, self.tof.name)
        start = self.swir.next_trigger_s()
        skew = self._skew_s()
        latency = max(self.swir.latency_s(), skew + self.tof.latency_s())
        if start - self.clock.now + latency > timeout_s:
            self.clock.advance(timeout_s)
            raise DeviceTimeout("swir_tof", f"the frame pair takes longer than the {timeout_s:g} s timeout")
        self.clock.advance_to(start)
        self.swir.last_trigger_s = start
        leds = self.swir.leds
        swir_offset = self.world.arm_offset_mm.tolist()
        led_scale = float(leds.channel_scale().max()) if len(leds.channels) else 0.0
        swir = self.swir.capture(start)
        tof_trigger = start
        if skew > 0:
            self.clock.advance(skew)
            tof_trigger = self.clock.now
            if self.tof.faults.skew_offset_mm is not None:  # the hand moves during the first lag
                self.world.move_arm(np.asarray(self.tof.faults.skew_offset_mm, float))
                self.tof.faults.skew_offset_mm = None
        tof = self.tof.capture(tof_trigger)
        self.clock.advance_to(start + latency)
        self.truth[swir.frame_id] = {"swir_trigger_s": start, "tof_trigger_s": tof_trigger, "tof_frame": tof.frame_id,
                                     "swir_arm_offset_mm": swir_offset,
                                     "tof_arm_offset_mm": self.world.arm_offset_mm.tolist(),
                                     "led_scale": led_scale, "swir_saturated_fraction": swir.saturated_fraction}
        return SwirTofFrames(swir, tof)

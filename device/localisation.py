"""Paper 1's vein localisation (Fernández & Armada 2017) on any backend that implements
`device.hal.SwirTofRig` and `device.hal.LedDriver`.

connect (LEDs on, both cameras set) → calibrate (the rig's stored registration, or a calibration
sequence of control points) → auto-expose both cameras (the SWIR exposure so its 99th percentile
sits at 60 % of full scale; the TOF integration shortened until few limb pixels saturate a tap) →
acquire synchronised SWIR + TOF pairs (four by default), each checked before use: no dropped frame, no lost link,
LEDs not tripped, SWIR frame neither over-exposed nor dark, TOF frame not saturated, the two
triggers of a pair within the sync tolerance, no hand motion between the pairs (their SWIR frames
compared by phase correlation), and the registration still matching the rig (the limb's
silhouettes of both views aligned through it; a stale one is re-made by the calibration sequence,
once) → segment the veins in the mean SWIR frame (either paper-1 pipeline) → map the centreline
pixels onto the mean TOF surface (3x3 median filtered) through the registration, with the calibration's skin offset,
dropping every point interpolated from a TOF pixel of low confidence, a saturated tap or the limb's
edge (flying pixels) → the 3-D vein map with a confidence per point.

Any condition that lasts beyond its limit aborts the run: no map is reported, LEDs off. A point is
only ever computed from frames that passed every check (the safety audit in `device.evaluate_p1`
verifies it against the simulated truth). Times are simulated seconds; nothing here sleeps.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
from skimage.morphology import skeletonize

import detectors

from .config import DeviceConfig
from .hal import DeviceError, DeviceHalted, DeviceTimeout, SwirTofCalibration, SwirTofFrames
from .registration import Registration, edge_pixels, fit_registration, nan_median
from .recovery import ProcedureFailure, RecoveringCalls
from .safety import SafetyAbort, SafetyMonitor

__all__ = ["LocalisationProcedure", "LocalisationResult", "ProcedureFailure", "VeinMap3D"]

#: Pixels (TOF px) around a distance jump excluded as the limb's edge (covers a multipath band).
EDGE_MARGIN_PX = 3
#: A frame whose exposure percentile is above this fraction of full scale may be clipped.
CLIPPED_LEVEL = 0.98
#: Steps of the TOF auto-exposure (each halves the integration time).
TOF_EXPOSURE_STEPS = 6


@dataclass
class VeinMap3D:
    """Vein centreline points: SWIR frame pixels (N×2), TOF-frame positions (N×3 mm), confidence
    in [0, 1], the vein mask's connected component of each, and what they were computed from."""

    swir_px: np.ndarray
    points_mm: np.ndarray
    confidence: np.ndarray
    component: np.ndarray
    frames: dict[str, list[int]]
    calibration_label: str
    skin_offset_mm: float
    dropped: dict[str, int]


@dataclass
class LocalisationResult:
    outcome: str  # success | aborted | failed
    reason: str
    condition: str | None
    started_s: float
    ended_s: float
    final_state: dict[str, str]
    events: list[dict[str, Any]]
    vein_map: VeinMap3D | None
    calibration: SwirTofCalibration | None
    #: The frames the map came from (for the report's figures and the evaluation).
    frames: list[SwirTofFrames] = field(default_factory=list)
    vein_mask: np.ndarray | None = None
    swir_image: np.ndarray | None = None
    references: dict[str, float] = field(default_factory=dict)
    #: The procedure's settings (`LocalisationSettings`), for `mapper`.
    settings: Any = None

    def mapper(self):
        """SWIR frame pixels (N×2) → (TOF-frame points N×3 mm, ok N) with the run's registration and
        frames (None when no map was made)."""
        if self.vein_map is None or self.calibration is None:
            return None
        registration = Registration(self.calibration)
        xyz, valid = _mean_surface(self.frames, self.settings)
        offset = self.vein_map.skin_offset_mm

        def mapping(px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            points, _, ok = registration.map(px, xyz, valid, offset)
            return points, ok

        return mapping


def _mean_surface(frames: list[SwirTofFrames], settings) -> tuple[np.ndarray, np.ndarray]:
    """The TOF surface of the pairs: the mean distance of each pixel over the frames, 3x3 median
    filtered, along the pixel's ray (mm, H×W×3); and where it may give a point: every frame has a
    distance there with confidence at least `min_confidence` (0 where a tap saturated), and the
    pixel is away from the limb's edge (`edge_pixels`)."""
    floor = max(settings.min_confidence, 1e-9)
    ok = np.logical_and.reduce([(np.asarray(p.tof.confidence) >= floor) & np.isfinite(p.tof.distance_mm) for p in frames])
    distance = np.mean([np.where(ok, p.tof.distance_mm, np.nan) for p in frames], axis=0)
    xyz = np.mean([np.where(ok[..., None], p.tof.xyz_mm, np.nan) for p in frames], axis=0)
    filtered = nan_median(distance, 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        surface = xyz * (filtered / np.linalg.norm(xyz, axis=-1))[..., None]
    valid = ok & np.isfinite(filtered) & ~edge_pixels(filtered, settings.flying_pixel_mm, EDGE_MARGIN_PX)
    return surface, valid


class LocalisationProcedure(RecoveringCalls):
    """Runs once: `LocalisationProcedure(devices, config).run()`; `devices` has `swir_tof`, `leds`,
    `watchdog` and the clock (as `device.backends.Devices`)."""

    def __init__(self, devices, config: DeviceConfig) -> None:
        self.devices = devices
        self.rig = devices.swir_tof
        self.clock = devices.clock
        self.config = config
        self.settings = config.localisation
        s = self.settings
        self.events: list[dict[str, Any]] = []
        self.phase = "start"
        limit = s.recovery_limit_s
        self.safety = SafetyMonitor(lambda: self.clock.now, {
            "led_over_temperature": 0.0, "watchdog_expired": 0.0, "device_disconnected": limit, "no_frames": limit,
            "exposure_saturated": limit, "swir_dark": limit, "tof_saturated": limit, "frames_unsynchronised": limit,
            "hand_moved": limit, "calibration_stale": math.inf, "flying_pixels": math.inf,
        }, self.log)
        self.calibration: SwirTofCalibration | None = None
        self._own_calibration = False
        self._recalibrated = False
        self._exposure = s.initial_exposure_s
        self._integration = s.initial_integration_s
        self.references: dict[str, float] = {}
        self._map_done = False
        self._started = self.clock.now

    # -- bookkeeping --------------------------------------------------------------------------------
    def log(self, kind: str, **detail: Any) -> None:
        self.events.append({"t_s": round(self.clock.now, 6), "phase": self.phase, "kind": kind, **detail})

    def _kick(self) -> None:
        self.devices.watchdog.kick()

    def _check_devices(self) -> None:
        if self.clock.now - self._started > self.settings.time_limit_s:
            raise ProcedureFailure(f"the procedure took longer than its {self.settings.time_limit_s:g} s limit")
        if self.devices.watchdog.expired():
            self.safety.report("watchdog_expired")
        if self._call(self.devices.leds, "leds", "over_temperature"):
            self.safety.report("led_over_temperature",
                               {"temperature_c": self._call(self.devices.leds, "leds", "temperature_c")})

    # -- phases -------------------------------------------------------------------------------------
    def _connect(self) -> None:
        self.phase = "connect"
        rig, leds = self.rig, self.devices.leds
        self._call(rig, "swir_tof", "open")
        self._call(leds, "leds", "open")
        for channel in leds.channels:
            self._call(leds, "leds", "set_current", channel, self.config.leds.current_mA)
        self._call(leds, "leds", "set_enabled", True)
        self._call(rig.swir, rig.swir.name, "set_trigger", "software")
        self._call(rig.swir, rig.swir.name, "set_gain", self.config.swir_tof.swir.gain)
        self._set_exposure()
        self._integration = self._call(rig.tof, rig.tof.name, "set_integration_time", self._integration)
        self.log("connected", leds_mA=self.config.leds.current_mA, exposure_s=self._exposure,
                 integration_s=self._integration)

    def _set_exposure(self) -> None:
        self._call(self.rig.swir, self.rig.swir.name, "set_exposure", self._exposure)

    def _calibrate(self) -> None:
        self.phase = "calibrate"
        if self.settings.calibration == "sequence":
            self._run_sequence("the configuration asks for a calibration sequence")
            return
        try:
            self.calibration = self._call(self.rig, "swir_tof", "calibration")
        except DeviceError as err:
            self.log("no_stored_calibration", why=str(err))
            self._run_sequence("the rig has no stored registration")
            return
        self.log("calibration", label=self.calibration.label, inliers=self.calibration.inliers,
                 rms_px=round(self.calibration.rms_px, 4), skin_offset_mm=round(self.calibration.skin_offset_mm, 3))

    def _run_sequence(self, why: str) -> None:
        """A calibration sequence: control points picked in both views, RANSAC, skin offset from a
        fresh pair's TOF frame."""
        s, rig = self.settings, self.rig
        frames = self._grab_checked(check_registration=False)
        pairs = self._call(rig, "swir_tof", "calibration_sequence", self.config.swir_tof.calibration_pairs,
                           len(self.events))
        self._wait(self.config.swir_tof.calibration_s)
        cameras = self.calibration or self._call(rig, "swir_tof", "intrinsics")
        registration = Registration(cameras)
        self.calibration = fit_registration(pairs, registration.swir, registration.tof, s.ransac_threshold_px,
                                            len(self.events), frames.tof, self.clock.now,
                                            f"calibration sequence at {self.clock.now:.3f} s")
        self._own_calibration = True
        self.references["calibration_s"] = self.clock.now
        self.log("recalibrated", why=why, inliers=self.calibration.inliers, pairs=self.calibration.pairs,
                 rms_px=round(self.calibration.rms_px, 4), skin_offset_mm=round(self.calibration.skin_offset_mm, 3))

    def _grab(self) -> SwirTofFrames:
        """A pair, through timeouts and lost links up to their limits."""
        while True:
            self._check_devices()
            try:
                frames = self._call(self.rig, "swir_tof", "grab", self.settings.grab_timeout_s)
            except DeviceTimeout as err:
                self.safety.report("no_frames", {"error": str(err)})
                continue
            self.safety.clear("no_frames")
            return frames

    def _pair_problem(self, frames: SwirTofFrames) -> tuple[str, dict[str, Any]] | None:
        """The first check a pair fails (condition, detail), or None."""
        s = self.settings
        swir, tof = frames.swir, frames.tof
        if swir.saturated_fraction > s.saturation_limit:
            return "exposure_saturated", {"saturated_fraction": round(swir.saturated_fraction, 4)}
        level = float(np.percentile(swir.image_dn, s.exposure_percentile)) / swir.max_dn
        if level < s.dark_level:
            return "swir_dark", {"level": round(level, 4)}
        if tof.saturated_fraction > s.tof_saturation_limit:
            return "tof_saturated", {"saturated_fraction": round(tof.saturated_fraction, 4)}
        swir_trigger = swir.timestamp_s - swir.exposure_s
        tof_trigger = tof.timestamp_s - float(tof.metadata.get("acquisition_s", tof.integration_time_s))
        if abs(tof_trigger - swir_trigger) > s.sync_tolerance_s:
            return "frames_unsynchronised", {"skew_s": round(tof_trigger - swir_trigger, 6)}
        return None

    def _grab_checked(self, check_registration: bool = True) -> SwirTofFrames:
        """A pair that passes every frame check; a failed check is reported (held up to its limit),
        the setting it concerns re-asserted, and the pair discarded."""
        conditions = ("exposure_saturated", "swir_dark", "tof_saturated", "frames_unsynchronised")
        while True:
            frames = self._grab()
            problem = self._pair_problem(frames)
            if problem is None:
                for name in conditions:
                    self.safety.clear(name)
                return frames
            condition, detail = problem
            self.safety.report(condition, {**detail, "swir_frame": frames.swir.frame_id, "tof_frame": frames.tof.frame_id})
            if condition == "exposure_saturated":
                self._set_exposure()
            elif condition == "tof_saturated":
                self._call(self.rig.tof, self.rig.tof.name, "set_integration_time", self._integration)
            self._wait(self.settings.cycle_s)

    def _auto_expose(self) -> None:
        """SWIR: scale the exposure so the percentile sits at the target (linear sensor; a second
        step when clipped). TOF: halve the integration until the saturated fraction is in limits."""
        self.phase = "exposure"
        s, rig = self.settings, self.rig
        lo, hi = rig.swir.exposure_range_s()
        for _ in range(2):
            frames = self._grab()
            level = float(np.percentile(frames.swir.image_dn, s.exposure_percentile)) / frames.swir.max_dn
            if level <= 0:
                raise ProcedureFailure("the SWIR camera sees no light (LEDs off or blocked)")
            self._exposure = float(np.clip(self._exposure * s.exposure_target / level, lo, hi))
            self._set_exposure()
            if level < CLIPPED_LEVEL:
                break
        for _ in range(TOF_EXPOSURE_STEPS):
            if frames.tof.saturated_fraction <= s.tof_saturation_limit:
                break
            self._integration = self._call(rig.tof, rig.tof.name, "set_integration_time", self._integration / 2)
            frames = self._grab()
        self.log("exposure", exposure_s=self._exposure, integration_s=self._integration)

    def _hand_shift_px(self, a: SwirTofFrames, b: SwirTofFrames) -> float:
        """How far the hand moved between two SWIR frames (phase correlation, px)."""
        x, y = (np.asarray(p.swir.image_dn, np.float64) for p in (a, b))
        window = cv2.createHanningWindow(x.shape[::-1], cv2.CV_64F)
        (dx, dy), _ = cv2.phaseCorrelate(x, y, window)
        return float(np.hypot(dx, dy))

    def _acquire(self) -> list[SwirTofFrames]:
        """`pairs` good pairs with the hand still and the registration matching the rig."""
        self.phase = "acquire"
        s = self.settings
        while True:
            pairs = [self._grab_checked() for _ in range(s.pairs)]
            first, second = pairs[0], pairs[-1]
            shift = max(self._hand_shift_px(first, p) for p in pairs[1:])
            if shift > s.motion_limit_px:
                self.safety.report("hand_moved", {"shift_px": round(shift, 3)})
                self._wait(s.cycle_s)
                continue
            self.safety.clear("hand_moved")
            if not self._own_calibration:  # the stored registration may have changed since it was read
                self.calibration = self._call(self.rig, "swir_tof", "calibration")
            off, (dx, dy) = Registration(self.calibration).misalignment_px(
                np.mean([p.swir.image_dn for p in pairs], axis=0), first.tof)
            self.log("registration_check", misalignment_px=round(off, 2), shift_px=[dx, dy],
                     calibration=self.calibration.label)
            if off > s.registration_tolerance_px:
                self.safety.report("calibration_stale", {"misalignment_px": round(off, 2), "calibration": self.calibration.label})
                if not s.recalibrate or self._recalibrated:
                    raise SafetyAbort("calibration_stale", f"the registration is {off:.1f} px off the rig"
                                      + (" after a calibration sequence" if self._recalibrated else ""))
                self._recalibrated = True
                self._run_sequence(f"the registration was {off:.1f} px off the rig")
                continue
            self.safety.clear("calibration_stale")
            self.references["frames_s"] = second.tof.timestamp_s
            return pairs

    def _segment(self, image: np.ndarray) -> np.ndarray:
        self.phase = "segment"
        s = self.settings
        detector = detectors.get(s.detector, **s.detector_params)
        found = detector(image)
        self.clock.advance(s.processing_s)
        self._kick()
        mask = np.asarray(found.mask, bool)
        self.log("veins", method=s.detector, vein_pixels=int(mask.sum()))
        if not mask.any():
            raise ProcedureFailure("no vein found in the SWIR frame")
        return mask

    def _map(self, frames: list[SwirTofFrames], mask: np.ndarray) -> VeinMap3D:
        self.phase = "map"
        s = self.settings
        skeleton = skeletonize(mask)
        count, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
        rows, cols = np.nonzero(skeleton)
        step = s.point_step_px  # one centreline pixel per step x step cell
        _, first = np.unique((rows // step) * (mask.shape[1] // step + 1) + cols // step, return_index=True)
        rows, cols = rows[np.sort(first)], cols[np.sort(first)]
        px = np.stack([cols, rows], axis=1).astype(float)
        xyz, valid = _mean_surface(frames, s)
        flying = int((np.isfinite(xyz[..., 2]) & ~valid).sum())
        if flying > 0:
            self.safety.report("flying_pixels", {"tof_pixels_excluded": flying})
            self.safety.clear("flying_pixels")
        offset = self.calibration.skin_offset_mm if s.skin_offset else 0.0
        points, raw, ok = Registration(self.calibration).map(px, xyz, valid, offset)
        confidence = np.zeros(len(px))
        if ok.any():
            conf = np.min([np.asarray(p.tof.confidence, float) for p in frames], axis=0)
            x0, y0 = np.floor(raw[ok, 0]).astype(int), np.floor(raw[ok, 1]).astype(int)
            confidence[ok] = np.min([conf[y0, x0], conf[y0, x0 + 1], conf[y0 + 1, x0], conf[y0 + 1, x0 + 1]], axis=0)
        dropped = {"outside_tof_or_invalid": int((~ok).sum()), "kept": int(ok.sum())}
        vein_map = VeinMap3D(px[ok], points[ok], confidence[ok], labels[rows[ok], cols[ok]].astype(int),
                             {"swir": [p.swir.frame_id for p in frames], "tof": [p.tof.frame_id for p in frames]},
                             self.calibration.label, offset, dropped)
        self.log("vein_map", points=int(ok.sum()), dropped=dropped["outside_tof_or_invalid"], components=int(count - 1))
        if not ok.any():
            raise ProcedureFailure("no vein point maps onto a valid TOF pixel")
        return vein_map

    def _safe_state(self) -> dict[str, str]:
        """LEDs off (through the watchdog's fail-safe when the driver cannot be reached)."""
        self.phase = "finish"
        leds = self.devices.leds
        deadline = self.clock.now + self.settings.recovery_limit_s
        while self.clock.now <= deadline:
            self._kick()
            try:
                leds.set_enabled(False)
                self.log("safe_state", leds="off")
                return {"leds": "off", "map": "reported" if self._map_done else "none"}
            except DeviceError:
                try:
                    leds.open()
                except DeviceError:
                    pass
                self.clock.advance(self.settings.cycle_s)
        self.clock.advance(self.devices.watchdog.timeout_s + 1e-6)  # stop feeding: the fail-safe switches them off
        self.log("safe_state", leds="off_by_fail_safe", watchdog="expired")
        return {"leds": "off_by_fail_safe", "map": "reported" if self._map_done else "none"}

    def run(self) -> LocalisationResult:
        """Run once and return what happened."""
        started = self._started = self.clock.now
        condition, vein_map, frames, mask, image = None, None, [], None, None
        try:
            self._connect()
            self._calibrate()
            self._auto_expose()
            frames = self._acquire()
            image = np.mean([p.swir.image_dn for p in frames], axis=0) / frames[0].swir.max_dn
            mask = self._segment(image)
            vein_map = self._map(frames, mask)
            self._map_done = True
            outcome, reason = "success", f"{len(vein_map.points_mm)} vein points in 3-D"
        except SafetyAbort as err:
            outcome, reason, condition = "aborted", str(err), err.condition
            self.log("abort", condition=err.condition, why=str(err))
            vein_map, frames = None, []
        except ProcedureFailure as err:
            outcome, reason = "failed", str(err)
            self.log("failure", why=str(err))
            vein_map, frames = None, []
        except DeviceHalted as err:
            outcome, reason, condition = "aborted", str(err), "device_halted"
            self.log("abort", condition="device_halted", why=str(err))
            vein_map, frames = None, []
        final = self._safe_state()
        return LocalisationResult(outcome, reason, condition, started, self.clock.now, final, self.events, vein_map,
                                  self.calibration, frames, mask, image, self.references, self.settings)

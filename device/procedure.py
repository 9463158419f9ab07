"""The venipuncture procedure of Chen et al. 2013 on any backend that implements `device.hal`.

connect → scan (auto-exposure, averaged stereo frames) → detect veins and choose the site by Ψ
(`device.localise`) → plan the needle pose (30° below the vein axis, in its vertical plane; the
robot's limits decide which sites are reachable) → approach with the needle retracted, then to a
standoff above the skin → vision correction of the gantry until the measured needle line passes
through the target → insertion in control cycles, each one checking, before it moves, the LED
driver, the robot, the watchdog, fresh frames, saturation, arm motion and the agreement of the
open-loop (encoder) and vision needle poses within 0.2 mm (a disagreement holds the needle; one
lasting over 1 s aborts and asks for recalibration) → the insertion stops at the flashback (the
vein's upper wall) plus the prior radius along the needle, or fails when no flashback comes.

Any abort or failure ends in the safe state: needle retracted to its home switch, LEDs off; when a
device cannot be reached the procedure stops feeding the watchdog, whose fail-safe does both.
All times are simulated seconds; nothing here sleeps.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import DeviceConfig
from .hal import DeviceDisconnected, DeviceError, DeviceHalted, DeviceTimeout, StereoFrames
from .localise import Scan, SiteEstimate, localise_site, normalise_frames, scan_veins
from .needle_vision import NeedleObservation, measure_needle
from .robot import NeedleKinematics, insertion_direction
from .safety import SafetyAbort, SafetyMonitor
from .stereo_geometry import StereoGeometry

__all__ = ["Plan", "Procedure", "ProcedureFailure", "ProcedureResult", "Snapshot"]

#: Largest lateral shift (px) searched when comparing column profiles for arm motion.
ARM_SEARCH_PX = 12.0
#: Gantry correction below which the needle line is taken as through the target (mm).
CORRECTION_DONE_MM = 0.02
#: Most vision-correction moves at the standoff.
MAX_CORRECTIONS = 4
#: Longest the safe stop waits for a fail-safe retraction (s): stroke / slowest insertion speed.
FAIL_SAFE_WAIT_S = 6.0


class ProcedureFailure(Exception):
    """The procedure cannot go on for a reason that is not a safety condition (no vein, no site
    within reach, no flashback)."""


@dataclass(frozen=True)
class Plan:
    """Joint targets for the tip at the vein axis (`target`) and at the standoff, the planned
    needle direction, where the needle line enters the skin (local plane at the site), and the
    insertion (mm) that reaches the target."""

    site: SiteEstimate
    direction: np.ndarray
    target: dict[str, float]
    standoff: dict[str, float]
    entry_mm: np.ndarray


@dataclass
class Snapshot:
    """An annotated moment: the left frame and what the procedure drew on it."""

    t_s: float
    label: str
    image: np.ndarray
    overlays: dict[str, Any] = field(default_factory=dict)


@dataclass
class ProcedureResult:
    outcome: str  # success | aborted | failed
    reason: str
    condition: str | None
    started_s: float
    ended_s: float
    inserted_s: float | None
    final_state: dict[str, str]
    plan: Plan | None
    events: list[dict[str, Any]]
    insert_steps: list[dict[str, Any]]
    snapshots: list[Snapshot]
    recalibration_requested: bool


class Procedure:
    """Runs once: `Procedure(devices, config).run()`; `devices` has stereo, leds, polarizer, robot,
    watchdog and the clock (as `device.backends.Devices`)."""

    def __init__(self, devices, config: DeviceConfig) -> None:
        self.devices = devices
        self.clock = devices.clock
        self.config = config
        self.settings = config.procedure
        self.kinematics = NeedleKinematics(config.robot)
        self.events: list[dict[str, Any]] = []
        self.insert_steps: list[dict[str, Any]] = []
        self.snapshots: list[Snapshot] = []
        self.phase = "start"
        s = self.settings
        self.safety = SafetyMonitor(lambda: self.clock.now, {
            "led_over_temperature": 0.0, "watchdog_expired": 0.0, "robot_halted": 0.0, "arm_moved": 0.0,
            "device_disconnected": s.recovery_limit_s, "no_frames": s.recovery_limit_s,
            "exposure_saturated": s.flag_limit_s, "pose_mismatch": s.flag_limit_s,
        }, self.log)
        self.geometry: StereoGeometry | None = None
        self.scan: Scan | None = None
        self.plan: Plan | None = None
        self._feed_watchdog = True
        self._reference_profile: np.ndarray | None = None
        self._hub_offset = np.zeros(3)
        self._tip_offset = np.zeros(3)
        self._line: tuple[np.ndarray, np.ndarray] | None = None
        self._inserted_s: float | None = None
        self._max_dn = 1

    # -- bookkeeping --------------------------------------------------------------------------------
    def log(self, kind: str, **detail: Any) -> None:
        self.events.append({"t_s": round(self.clock.now, 6), "phase": self.phase, "kind": kind, **detail})

    def _kick(self) -> None:
        if self._feed_watchdog:
            self.devices.watchdog.kick()

    def _wait(self, seconds: float) -> None:
        """Let time pass in control cycles, feeding the watchdog."""
        end = self.clock.now + seconds
        while self.clock.now < end - 1e-12:
            self._kick()
            self.clock.advance(min(self.settings.cycle_s, end - self.clock.now))

    # -- device calls with recovery ------------------------------------------------------------------
    def _call(self, device: Any, name: str, method: str, *args: Any) -> Any:
        """`device.method(*args)`, reconnecting through a lost link for up to the recovery limit."""
        while True:
            self._kick()
            try:
                result = getattr(device, method)(*args)
            except DeviceDisconnected as err:
                self.safety.report("device_disconnected", {"device": name, "error": str(err)})
                self._wait(self.settings.cycle_s)
                try:
                    device.open()
                except DeviceDisconnected:
                    pass
                continue
            self.safety.clear("device_disconnected")
            return result

    def _check_devices(self) -> None:
        """Conditions any device reports by itself (asked right before each motion)."""
        if self.devices.watchdog.expired():
            self.safety.report("watchdog_expired")
        if self._call(self.devices.leds, "leds", "over_temperature"):
            self.safety.report("led_over_temperature",
                               {"temperature_c": self._call(self.devices.leds, "leds", "temperature_c")})
        halted = self._call(self.devices.robot, "robot", "halted")
        if halted:
            self.safety.report("robot_halted", {"why": halted})

    def _grab(self) -> StereoFrames:
        """A usable frame pair: retries through timeouts and saturation up to their limits."""
        while True:
            self._check_devices()
            try:
                frames = self._call(self.devices.stereo, "stereo", "grab", self.settings.grab_timeout_s)
            except DeviceTimeout as err:
                self.safety.report("no_frames", {"error": str(err)})
                continue
            self.safety.clear("no_frames")
            saturated = max(frames.left.saturated_fraction, frames.right.saturated_fraction)
            if saturated > self.settings.saturation_limit:
                self.safety.report("exposure_saturated", {"saturated_fraction": saturated})
                for camera in (self.devices.stereo.left, self.devices.stereo.right):
                    self._call(camera, camera.name, "set_exposure", self._exposure)  # re-assert the setting
                self._wait(self.settings.cycle_s)
                continue
            self.safety.clear("exposure_saturated")
            self._max_dn = frames.left.max_dn
            return frames

    def _move(self, targets: dict[str, float], check: bool = True) -> None:
        """Move in segments of at most one control cycle, checking the devices before each."""
        robot = self.devices.robot
        start = self._call(robot, "robot", "encoders")
        speeds = robot.max_velocity()
        duration = max(abs(targets[a] - start[a]) / speeds[a] for a in targets)
        steps = max(1, math.ceil(duration / self.settings.cycle_s))
        for k in range(1, steps + 1):
            if check:
                self._check_devices()
                if self.safety.holds():
                    raise SafetyAbort(next(iter(self.safety.active)), "a safety condition holds during a move")
            goal = {a: start[a] + k / steps * (targets[a] - start[a]) for a in targets}
            self._call(robot, "robot", "move_to", goal)

    # -- phases -----------------------------------------------------------------------------------
    def _connect(self) -> None:
        self.phase = "connect"
        d = self.devices
        for device, name in ((d.stereo, "stereo"), (d.leds, "leds"), (d.polarizer, "polarizer"), (d.robot, "robot")):
            self._call(device, name, "open")
        self._call(d.robot, "robot", "home")
        for channel in d.leds.channels:
            self._call(d.leds, "leds", "set_current", channel, self.config.leds.current_mA)
        self._call(d.leds, "leds", "set_enabled", True)
        if self.config.polarizer.angle_deg is not None:
            self._call(d.polarizer, "polarizer", "set_angle", self.config.polarizer.angle_deg)
        for camera in (d.stereo.left, d.stereo.right):
            self._call(camera, camera.name, "set_trigger", "software")
            self._call(camera, camera.name, "set_gain", self.config.stereo.gain)
        self._exposure = self.config.stereo.exposure_s or self.settings.initial_exposure_s
        for camera in (d.stereo.left, d.stereo.right):
            self._call(camera, camera.name, "set_exposure", self._exposure)
        self.geometry = StereoGeometry(self._call(d.stereo, "stereo", "calibration"))
        self.log("connected", leds_mA=self.config.leds.current_mA)

    def _auto_expose(self) -> None:
        """Two proportional steps putting the `exposure_percentile` at `exposure_target` of full scale."""
        cameras = (self.devices.stereo.left, self.devices.stereo.right)
        lo, hi = cameras[0].exposure_range_s()
        for _ in range(2):
            frames = self._grab()
            level = max(np.percentile(f.image_dn, self.settings.exposure_percentile) / f.max_dn
                        for f in (frames.left, frames.right))
            if level <= 0:
                raise ProcedureFailure("the cameras see no light (LEDs off or blocked)")
            self._exposure = float(np.clip(self._exposure * self.settings.exposure_target / level, lo, hi))
            for camera in cameras:
                self._call(camera, camera.name, "set_exposure", self._exposure)
        self.log("exposure", exposure_s=self._exposure)

    def _scan(self) -> None:
        self.phase = "scan"
        self._auto_expose()
        pairs = [self._grab() for _ in range(self.settings.frames_to_average)]
        left = normalise_frames([p.left.image_dn for p in pairs])
        right = normalise_frames([p.right.image_dn for p in pairs])
        self.scan = scan = scan_veins(left, right, self.settings.detector)
        self.log("veins", segments=len(scan.segments), vein_pixels=int(scan.veins.sum()))
        if not scan.segments:
            raise ProcedureFailure("no vein found in the scan")
        site, skipped = localise_site(scan, self.geometry, self.settings.vein_depth_prior_mm, self.settings.border_px,
                                      accept=self._reachability)
        for reason in skipped[:10]:
            self.log("site_skipped", why=reason)
        if site is None:
            raise ProcedureFailure(f"no reachable cannulation site among {len(skipped)} candidates")
        self.plan = self._plan(site)
        self._reference_profile = self._column_profile(left)
        self.log("site", psi=site.psi, left_px=site.left_px.round(2).tolist(), surface_mm=site.surface_mm.round(3).tolist(),
                 axis_mm=site.axis_mm.round(3).tolist(), tangent=site.tangent.round(4).tolist(),
                 normal=site.normal.round(4).tolist())
        self.snapshots.append(Snapshot(self.clock.now, "scan", left, {"veins": scan.veins, "site": site.left_px,
                                                                      "plan": self._planned_line_px()}))

    def _plan(self, site: SiteEstimate) -> Plan:
        direction = insertion_direction(site.tangent, self.settings.insertion_angle_deg)
        target = self.kinematics.solve(site.axis_mm, direction)
        d = self.kinematics.pose(target).direction
        along = -self.settings.vein_depth_prior_mm / float(d @ site.normal)  # target → skin entry, along -d
        entry = site.axis_mm - along * d
        standoff = dict(target, insertion=target["insertion"] - along - self.settings.standoff_mm)
        return Plan(site, d, target, standoff, entry)

    def _reachability(self, site: SiteEstimate) -> str | None:
        """Why the robot cannot insert at `site` (None when it can); also the needle must stay in view."""
        try:
            plan = self._plan(site)
        except ValueError as err:
            return str(err)
        problems = self.kinematics.out_of_range(plan.target) + self.kinematics.out_of_range(plan.standoff)
        if problems:
            return "out of reach: " + "; ".join(problems)
        pose = self.kinematics.pose(plan.standoff)
        height, width = self.scan.left.shape
        for view in (0, 1):
            px = self.geometry.project(np.stack([pose.hub_mm, pose.tip_mm]), view)
            if np.any(px < 4) or np.any(px[:, 0] > width - 5) or np.any(px[:, 1] > height - 5):
                return f"the needle at the standoff would leave the {('left', 'right')[view]} image"
        return None

    def _planned_line_px(self) -> np.ndarray:
        pose = self.kinematics.pose(self.plan.standoff)
        return self.geometry.project(np.stack([pose.hub_mm, self.plan.site.axis_mm]), 0)

    # -- vision during the approach and insertion ---------------------------------------------------
    def _column_profile(self, image: np.ndarray, exclude: tuple[float, float] | None = None) -> np.ndarray:
        profile = image.mean(axis=0)
        if exclude is not None:
            lo, hi = exclude
            cols = np.arange(len(profile))
            profile = np.where((cols >= lo) & (cols <= hi), np.nan, profile)
        return profile / np.nanmean(profile)

    def _arm_shift_mm(self, left: np.ndarray, needle_cols: tuple[float, float]) -> float:
        """Lateral shift of the arm in the left image since the scan (least-squares profile shift)."""
        current = self._column_profile(left, needle_cols)
        reference = self._reference_profile
        cols = np.arange(len(current), dtype=float)
        valid = np.isfinite(current)
        margin = int(ARM_SEARCH_PX) + 1
        valid[:margin] = valid[-margin:] = False
        shifts = np.arange(-ARM_SEARCH_PX, ARM_SEARCH_PX + 1e-9, 0.1)
        costs = [np.mean((current[valid] - np.interp(cols[valid] - s, cols, reference)) ** 2) for s in shifts]
        best = float(shifts[int(np.argmin(costs))])
        return abs(best) * self.geometry.mm_per_px(self.plan.site.surface_mm, 0)

    def _predicted(self, encoders: dict[str, float]) -> tuple[np.ndarray, np.ndarray, bool]:
        """Open-loop hub and visible front end (device mm), corrected by the standoff calibration,
        and whether the tip is still above the skin (the local plane at the site)."""
        pose = self.kinematics.pose(encoders)
        hub, tip = pose.hub_mm + self._hub_offset, pose.tip_mm + self._tip_offset
        site = self.plan.site
        above = float((tip - site.surface_mm) @ site.normal) > 0
        if above:
            return hub, tip, True
        d = (tip - hub) / np.linalg.norm(tip - hub)
        entry = hub + float((site.surface_mm - hub) @ site.normal) / float(d @ site.normal) * d
        return hub, entry, False

    def _observe(self, frames: StereoFrames, hub: np.ndarray, front: np.ndarray) -> list[NeedleObservation | None]:
        observations = []
        for view, frame in enumerate((frames.left, frames.right)):
            image = frame.image_dn.astype(np.float32) / frame.max_dn
            pred = self.geometry.project(np.stack([hub, front]), view)
            observations.append(measure_needle(image, pred[0], pred[1], dark=True))
        return observations

    def _pose_mismatch_mm(self, frames: StereoFrames, encoders: dict[str, float]) -> tuple[float, list]:
        """Largest disagreement (mm at the needle) between the open-loop and the seen needle."""
        hub, front, _ = self._predicted(encoders)
        observations = self._observe(frames, hub, front)
        worst = 0.0
        for view, obs in enumerate(observations):
            if obs is None:
                return math.inf, observations
            pred = self.geometry.project(np.stack([hub, front]), view)
            scale = self.geometry.mm_per_px(hub, view)
            normal = np.array([-obs.direction[1], obs.direction[0]])
            hub_err = float(np.linalg.norm(obs.hub_px - pred[0]))
            line_err = abs(float((pred[1] - obs.hub_px) @ normal))
            worst = max(worst, hub_err * scale, line_err * scale)
        return worst, observations

    def _triangulated(self, observations: list[NeedleObservation]) -> tuple[np.ndarray, np.ndarray]:
        left, right = observations
        hub = self.geometry.triangulate(left.hub_px[None], right.hub_px[None])[0]
        front = self.geometry.triangulate(left.front_px[None], right.front_px[None])[0]
        return hub, front

    # -- approach ---------------------------------------------------------------------------------
    def _approach(self) -> None:
        self.phase = "approach"
        plan = self.plan
        retracted = dict(plan.standoff, insertion=self.config.robot.axes["insertion"].home)
        self._move({a: retracted[a] for a in ("theta", "phi")})
        self._move({a: retracted[a] for a in ("x", "y")})
        self._move({"insertion": plan.standoff["insertion"]})
        self.log("standoff", joints={a: round(v, 4) for a, v in plan.standoff.items()})
        self.phase = "calibrate"
        target = plan.site.axis_mm
        for attempt in range(MAX_CORRECTIONS + 1):
            frames = self._grab()
            self.clock.advance(self.settings.processing_s)
            encoders = self._call(self.devices.robot, "robot", "encoders")
            pose = self.kinematics.pose(encoders)
            observations = self._observe(frames, pose.hub_mm + self._hub_offset, pose.tip_mm + self._tip_offset)
            if any(o is None for o in observations):
                self.safety.report("pose_mismatch", {"why": "needle not found at the standoff"})
                continue
            hub, tip = self._triangulated(observations)
            self._hub_offset, self._tip_offset = hub - pose.hub_mm, tip - pose.tip_mm
            d = (tip - hub) / np.linalg.norm(tip - hub)
            # Gantry shift (dx, dy) that moves the seen needle line through the target.
            perp = np.eye(3) - np.outer(d, d)
            shift, *_ = np.linalg.lstsq(perp[:, :2], perp @ (target - tip), rcond=None)
            self.log("needle_seen", attempt=attempt, hub_mm=hub.round(3).tolist(), tip_mm=tip.round(3).tolist(),
                     correction_mm=shift.round(4).tolist())
            self.safety.clear("pose_mismatch")
            if np.linalg.norm(shift) < CORRECTION_DONE_MM or attempt == MAX_CORRECTIONS:
                break
            self._check_arm(frames.left.image_dn, encoders)
            self._move({"x": encoders["x"] + shift[0], "y": encoders["y"] + shift[1]})
        self._line = (tip, d)
        self._check_arm(frames.left.image_dn, encoders)
        self.snapshots.append(Snapshot(self.clock.now, "standoff", frames.left.image_dn / frames.left.max_dn,
                                       {"needle": observations[0], "site": plan.site.left_px, "plan": self._planned_line_px()}))

    def _check_arm(self, left_dn: np.ndarray, encoders: dict[str, float]) -> None:
        hub, front, _ = self._predicted(encoders)
        cols = self.geometry.project(np.stack([hub, front]), 0)[:, 0]
        image = normalise_frames([left_dn])
        shift = self._arm_shift_mm(image, (float(cols.min()) - 10.0, float(cols.max()) + 10.0))
        if shift > self.settings.arm_motion_limit_mm:
            self.safety.report("arm_moved", {"shift_mm": round(shift, 3)})

    # -- insertion --------------------------------------------------------------------------------
    def _insert(self) -> None:
        self.phase = "insert"
        s = self.settings
        robot = self.devices.robot
        tip, d = self._line
        encoders = self._call(robot, "robot", "encoders")
        to_target = float((self.plan.site.axis_mm - tip) @ d)
        limit = encoders["insertion"] + to_target + s.depth_margin_mm / math.sin(math.radians(s.insertion_angle_deg))
        goal: float | None = None
        speed = s.insertion_speed_mm_s
        while True:
            cycle_start = self.clock.now
            frames = self._grab()
            self.clock.advance(s.processing_s)
            self._check_devices()
            encoders = self._call(robot, "robot", "encoders")
            self._check_arm(frames.left.image_dn, encoders)
            mismatch, observations = self._pose_mismatch_mm(frames, encoders)
            if mismatch > s.pose_tolerance_mm:
                self.safety.report("pose_mismatch", {"mismatch_mm": None if math.isinf(mismatch) else round(mismatch, 4)})
                self._wait(max(s.cycle_s - (self.clock.now - cycle_start), 0.0))
                continue
            self.safety.clear("pose_mismatch")
            flashback = self._call(robot, "robot", "flashback_mm")
            if flashback is not None and goal is None:
                radius = s.vein_radius_prior_mm
                goal = flashback + radius / math.sin(math.radians(s.insertion_angle_deg))
                self.log("flashback", insertion_mm=round(flashback, 4), goal_mm=round(goal, 4))
            current = encoders["insertion"]
            if goal is not None and current >= goal - 1e-6:
                break
            if goal is None and current >= limit - 1e-6:
                raise ProcedureFailure(f"no flashback within {s.depth_margin_mm:g} mm below the planned vein depth: vein missed")
            remaining = max(s.cycle_s - (self.clock.now - cycle_start), 0.2 * s.cycle_s)
            step_to = min(goal if goal is not None else limit, current + speed * remaining)
            if self.safety.holds():  # never move towards the patient while a condition holds
                raise SafetyAbort(next(iter(self.safety.active)), "a safety condition holds")
            self.insert_steps.append({"t_s": self.clock.now, "frame_s": frames.left.timestamp_s,
                                      "from_mm": current, "to_mm": step_to, "mismatch_mm": mismatch})
            self._kick()
            self._call(robot, "robot", "move_to", {"insertion": step_to}, {"insertion": speed})
            if len(self.insert_steps) == 3:
                self.snapshots.append(Snapshot(self.clock.now, "inserting", frames.left.image_dn / frames.left.max_dn,
                                               {"needle": observations[0], "site": self.plan.site.left_px}))
        self._inserted_s = self.clock.now
        self.log("inserted", insertion_mm=round(encoders["insertion"], 4))
        final = self._grab()
        self.snapshots.append(Snapshot(self.clock.now, "inserted", final.left.image_dn / final.left.max_dn,
                                       {"site": self.plan.site.left_px}))

    # -- ending -----------------------------------------------------------------------------------
    def _finish_success(self) -> dict[str, str]:
        self.phase = "finish"
        leds = self._try(lambda: self.devices.leds.set_enabled(False))
        return {"needle": "in_vein", "leds": "off" if leds else "unknown", "robot": "holding"}

    def _try(self, action) -> bool:
        try:
            action()
            return True
        except DeviceError:
            return False

    def _safe_stop(self) -> dict[str, str]:
        """Needle retracted, LEDs off; through the watchdog's fail-safe when a device is unreachable."""
        self.phase = "safe_stop"
        d = self.devices
        deadline = self.clock.now + self.settings.recovery_limit_s
        retracted = leds_off = False
        while not (retracted and leds_off) and self.clock.now <= deadline:
            if d.watchdog.expired():
                break
            self._kick()
            if not retracted:
                retracted = self._try(d.robot.retract) or self._try(lambda: (d.robot.open(), d.robot.retract()))
            if not leds_off:
                leds_off = self._try(lambda: d.leds.set_enabled(False)) or self._try(
                    lambda: (d.leds.open(), d.leds.set_enabled(False)))
            if not (retracted and leds_off):
                self.clock.advance(self.settings.cycle_s)
        if retracted and leds_off:
            self.log("safe_state", needle="retracted", leds="off")
            return {"needle": "retracted", "leds": "off", "robot": "idle"}
        self._feed_watchdog = False  # let the fail-safe retract the needle and switch the LEDs off
        if not d.watchdog.expired():
            self.clock.advance(d.watchdog.timeout_s + 1e-6)
        self.clock.advance(FAIL_SAFE_WAIT_S)
        self.log("safe_state", needle="retracted" if retracted else "retracted_by_fail_safe",
                 leds="off" if leds_off else "off_by_fail_safe", watchdog="expired")
        return {"needle": "retracted" if retracted else "retracted_by_fail_safe",
                "leds": "off" if leds_off else "off_by_fail_safe", "robot": "halted_by_fail_safe"}

    def run(self) -> ProcedureResult:
        """Run the procedure once and return what happened."""
        started = self.clock.now
        condition = None
        recalibrate = False
        try:
            self._connect()
            self._scan()
            self._approach()
            self._insert()
            outcome, reason = "success", "needle in the vein"
            final = self._finish_success()
        except SafetyAbort as err:
            outcome, reason, condition = "aborted", str(err), err.condition
            recalibrate = err.condition == "pose_mismatch"
            self.log("abort", condition=err.condition, why=str(err), recalibration_requested=recalibrate)
            final = self._safe_stop()
        except ProcedureFailure as err:
            outcome, reason = "failed", str(err)
            self.log("failure", why=str(err))
            final = self._safe_stop()
        except DeviceHalted as err:
            outcome, reason, condition = "aborted", str(err), "robot_halted"
            self.log("abort", condition="robot_halted", why=str(err))
            final = self._safe_stop()
        return ProcedureResult(outcome, reason, condition, started, self.clock.now, self._inserted_s, final,
                               self.plan, self.events, self.insert_steps, self.snapshots, recalibrate)


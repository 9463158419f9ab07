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

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import DeviceConfig
from .hal import DeviceDisconnected, DeviceError, DeviceHalted, DeviceTimeout, StereoFrames
from .localise import Scan, SiteEstimate, localise_site, normalise_frames, scan_veins
from .needle_vision import NeedleObservation, measure_needle
from .robot import NeedleKinematics, insertion_direction
from .recovery import ProcedureFailure, RecoveringCalls
from .safety import SafetyAbort, SafetyMonitor
from .stereo_geometry import StereoGeometry

__all__ = ["Plan", "Procedure", "ProcedureFailure", "ProcedureResult", "Snapshot"]

#: Where along the visible shaft (fraction from the hub) the line offset is compared.
LINE_CHECK_FRACTION = 1.0 / 3.0
#: Fractions of the hub-to-entry distance used to fit the shaft line once the tip is under the skin.
ENTRY_STATIONS = (0.1, 0.6)
#: A frame whose exposure percentile is above this fraction of full scale may be clipped.
CLIPPED_LEVEL = 0.98
#: Scans kept by image content: the vision is deterministic, so identical scan frames (runs that
#: share a noise seed, as in a fault campaign) give the same site without recomputing it.
SITE_MEMO_SIZE = 16
_SITE_MEMO: OrderedDict = OrderedDict()
#: Largest lateral shift (px) searched when comparing column profiles for arm motion.
ARM_SEARCH_PX = 12.0
#: Gantry correction below which the needle line is taken as through the target (mm).
CORRECTION_DONE_MM = 0.05
#: Most vision-correction moves at the standoff.
MAX_CORRECTIONS = 4
#: The safe stop backs the needle out to this insertion (mm) before driving onto the home switch.
RETRACT_NEAR_HOME_MM = 2.0
#: Longest the safe stop waits for a fail-safe retraction (s): stroke / slowest insertion speed.
FAIL_SAFE_WAIT_S = 6.0


@dataclass(frozen=True)
class Plan:
    """Joint targets for the tip at the planned vein axis point (`target`) and at the standoff, the
    needle direction, and where the needle line enters the skin (the local plane at the site), mm."""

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
    #: When the site was seen (`scan_s`, last scan frame) and the needle calibrated against the
    #: encoders (`calibration_s`): later arm moves or encoder slips are hazards.
    references: dict[str, float]


class Procedure(RecoveringCalls):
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
        self._pixel_offsets: list[np.ndarray] = [np.zeros((2, 2)), np.zeros((2, 2))]
        self._inserted_s: float | None = None
        self._last_frames: StereoFrames | None = None
        self.references: dict[str, float] = {}
        self._started = self.clock.now

    # -- bookkeeping --------------------------------------------------------------------------------
    def log(self, kind: str, **detail: Any) -> None:
        self.events.append({"t_s": round(self.clock.now, 6), "phase": self.phase, "kind": kind, **detail})

    def _kick(self) -> None:
        if self._feed_watchdog:
            self.devices.watchdog.kick()

    def _check_devices(self) -> None:
        """Conditions any device reports by itself (asked right before each motion), and the time limit."""
        if self.clock.now - self._started > self.settings.time_limit_s:
            raise ProcedureFailure(f"the procedure took longer than its {self.settings.time_limit_s:g} s limit")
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
            self._last_frames = frames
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
        """Scale the exposure so the `exposure_percentile` sits at `exposure_target` of full scale
        (the sensor is linear: one step, a second only when the first frame was clipped)."""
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
            if level < CLIPPED_LEVEL:
                break
        self.log("exposure", exposure_s=self._exposure)

    def _scan(self) -> None:
        self.phase = "scan"
        self._auto_expose()
        pairs = [self._grab() for _ in range(self.settings.frames_to_average)]
        self.references["scan_s"] = pairs[-1].left.timestamp_s
        left = normalise_frames([p.left.image_dn for p in pairs])
        right = normalise_frames([p.right.image_dn for p in pairs])
        key = (hashlib.sha1(left.tobytes()).hexdigest(), hashlib.sha1(right.tobytes()).hexdigest(),
               self.config.model_dump_json(exclude={"base_dir"}))
        if key not in _SITE_MEMO:
            self.scan = scan_veins(left, right, self.settings.detector, self.settings.detector_params)
            found = (None, []) if not self.scan.segments else localise_site(
                self.scan, self.geometry, self.settings.vein_depth_prior_mm, self.settings.border_px,
                self.settings.arm_rest_z_mm, self.settings.limb_radius_prior_mm, self.settings.arm_rest_x_mm,
                accept=self._reachability)
            _SITE_MEMO[key] = (self.scan, *found)
            while len(_SITE_MEMO) > SITE_MEMO_SIZE:
                _SITE_MEMO.popitem(last=False)
        self.scan, site, skipped = _SITE_MEMO[key]
        scan = self.scan
        self.log("veins", segments=len(scan.segments), vein_pixels=int(scan.veins.sum()))
        self.snapshots.append(Snapshot(self.clock.now, "scan", left, {"veins": scan.veins}))
        if not scan.segments:
            raise ProcedureFailure("no vein found in the scan")
        for reason in skipped[:10]:
            self.log("site_skipped", why=reason)
        if site is None:
            raise ProcedureFailure(f"no reachable cannulation site among {len(skipped)} candidates")
        self.plan = self._plan(site)
        self._reference_profile = self._column_profile(left)
        self.log("site", psi=site.psi, left_px=site.left_px.round(2).tolist(), surface_mm=site.surface_mm.round(3).tolist(),
                 axis_mm=site.axis_mm.round(3).tolist(), tangent=site.tangent.round(4).tolist(),
                 normal=site.normal.round(4).tolist(), limb_radius_mm=round(site.limb.radius_mm, 3))
        self.snapshots[-1].overlays.update(site=site.left_px, plan=self._planned_line_px())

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
        margin = self.settings.border_px
        for view in (0, 1):
            px = self.geometry.project(np.stack([pose.hub_mm, pose.tip_mm]), view)
            if np.any(px < margin) or np.any(px[:, 0] > width - 1 - margin) or np.any(px[:, 1] > height - 1 - margin):
                return f"the needle at the standoff would come within {margin} px of the {('left', 'right')[view]} image border"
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

    def _observe(self, frames: StereoFrames, hub: np.ndarray, front: np.ndarray,
                 tip_visible: bool = True) -> list[NeedleObservation | None]:
        """The needle measured in both views near the predicted hub and front (device mm); with the
        tip under the skin the line is fitted on the hub side only (the entry hides part of the shaft)."""
        observations = []
        stations = (0.15, 0.85) if tip_visible else ENTRY_STATIONS
        for view, frame in enumerate((frames.left, frames.right)):
            image = frame.image_dn.astype(np.float32) / frame.max_dn
            pred = self.geometry.project(np.stack([hub, front]), view)
            observations.append(measure_needle(image, pred[0], pred[1], dark=True, stations=stations))
        return observations

    def _pose_mismatch_mm(self, frames: StereoFrames, encoders: dict[str, float]) -> tuple[float, list]:
        """Largest disagreement (mm at the needle) between the open-loop and the seen needle, per view:
        the hub's position and the shaft line's offset a third of the way along its visible part,
        each against the open-loop projection plus the view's pixel offsets from the standoff calibration."""
        hub, front, visible = self._predicted(encoders)
        observations = self._observe(frames, hub, front, visible)
        pose = self.kinematics.pose(encoders)
        worst = 0.0
        for view, obs in enumerate(observations):
            if obs is None:
                return math.inf, observations
            hub_px, tip_px = self.geometry.project(np.stack([pose.hub_mm, pose.tip_mm]), view) + self._pixel_offsets[view]
            u = (tip_px - hub_px) / np.linalg.norm(tip_px - hub_px)
            normal = np.array([-obs.direction[1], obs.direction[0]])
            # a point of the shaft a third of the way along its visible part, predicted and seen
            middle = hub_px + LINE_CHECK_FRACTION * float(np.linalg.norm(obs.front_px - obs.hub_px)) * u
            hub_err = float(np.linalg.norm(obs.hub_px - hub_px)) * self.geometry.mm_per_px(pose.hub_mm, view)
            line_err = abs(float((middle - obs.hub_px) @ normal)) * self.geometry.mm_per_px(pose.hub_mm, view)
            worst = max(worst, hub_err, line_err)
        return worst, observations

    def _needle_line(self, observations: list[NeedleObservation]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The seen needle in 3-D: (hub, tip, unit direction). The line is where the two planes
        through each camera centre and its image line meet (sub-pixel lines make it precise); the
        hub and tip are the points of that line nearest each camera's end rays, averaged."""
        planes, rays = [], []
        for view, obs in enumerate(observations):
            centre = self.geometry.centres[view]
            rotation, _ = self.geometry.poses[view]
            k_inv = np.linalg.inv(self.geometry.matrices[view])
            ends = self.geometry.undistort(np.stack([obs.hub_px, obs.front_px]), view)
            directions = [rotation.T @ (k_inv @ np.r_[e, 1.0]) for e in ends]
            normal = np.cross(directions[0], directions[1])
            planes.append((normal / np.linalg.norm(normal), centre))
            rays.append((centre, [v / np.linalg.norm(v) for v in directions]))
        (n0, c0), (n1, c1) = planes
        direction = np.cross(n0, n1)
        direction /= np.linalg.norm(direction)
        point, *_ = np.linalg.lstsq(np.stack([n0, n1]), np.array([n0 @ c0, n1 @ c1]), rcond=None)

        def nearest(centre: np.ndarray, ray: np.ndarray) -> float:  # line parameter closest to the ray
            w = point - centre
            b = direction @ ray
            return float((b * (ray @ w) - direction @ w) / (1.0 - b * b))

        hub = np.mean([nearest(c, r[0]) for c, r in rays])
        tip = np.mean([nearest(c, r[1]) for c, r in rays])
        if tip < hub:
            direction, hub, tip = -direction, -hub, -tip
        return point + hub * direction, point + tip * direction, direction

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
        side = np.cross(plan.direction, [0.0, 0.0, 1.0])
        side /= np.linalg.norm(side)
        seen = None
        for attempt in range(MAX_CORRECTIONS + 1):
            frames = self._grab()
            self.clock.advance(self.settings.processing_s)
            encoders = self._call(self.devices.robot, "robot", "encoders")
            pose = self.kinematics.pose(encoders)
            observations = self._observe(frames, pose.hub_mm + self._hub_offset, pose.tip_mm + self._tip_offset)
            if any(o is None for o in observations):
                self.safety.report("pose_mismatch", {"why": "needle not found at the standoff"})
                continue
            hub, tip, d = seen = self._needle_line(observations)
            self._hub_offset, self._tip_offset = hub - pose.hub_mm, tip - pose.tip_mm
            self._pixel_offsets = [np.stack([obs.hub_px, obs.front_px]) -
                                   self.geometry.project(np.stack([pose.hub_mm, pose.tip_mm]), view)
                                   for view, obs in enumerate(observations)]
            self.references["calibration_s"] = self.clock.now  # the encoders were read against this view
            # Sideways gantry shift that puts the target in the needle's vertical plane (a miss within
            # that plane only moves where the needle meets the vein: the flashback sets the depth).
            # The plane's side is the planned one: the seen tip's sideways position is precise, the
            # seen direction (two nearly parallel camera planes) less so than the encoders'.
            lateral = float((target - tip) @ side)
            self.log("needle_seen", attempt=attempt, hub_mm=hub.round(3).tolist(), tip_mm=tip.round(3).tolist(),
                     lateral_miss_mm=round(lateral, 4))
            self.safety.clear("pose_mismatch")
            if abs(lateral) < CORRECTION_DONE_MM or attempt == MAX_CORRECTIONS:
                break
            self._check_arm(frames.left.image_dn, encoders)
            self._move({"x": encoders["x"] + lateral * side[0], "y": encoders["y"] + lateral * side[1]})
        if seen is None:
            raise SafetyAbort("pose_mismatch", "the needle was not found at the standoff: recalibration needed")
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
        step = self.config.robot.axes["insertion"].step  # the encoder reads whole steps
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
            if goal is not None and current >= goal - step:
                break
            if goal is None and current >= limit - step:
                raise ProcedureFailure(f"no flashback within {s.depth_margin_mm:g} mm below the planned vein depth: vein missed")
            remaining = max(s.cycle_s - (self.clock.now - cycle_start), 0.2 * s.cycle_s)
            step_to = min(goal if goal is not None else limit, current + speed * remaining)
            if self.safety.holds():  # never move towards the patient while a condition holds
                raise SafetyAbort(next(iter(self.safety.active)), "a safety condition holds")
            self.insert_steps.append({"t_s": self.clock.now,
                                      "frame_trigger_s": frames.left.timestamp_s - frames.left.exposure_s,
                                      "from_mm": current, "to_mm": step_to, "mismatch_mm": mismatch})
            self._kick()
            try:
                self._call(robot, "robot", "move_to", {"insertion": step_to}, {"insertion": speed}, retry=False)
            except DeviceDisconnected:
                self._wait(s.cycle_s)  # the next cycle reconnects and re-checks everything before moving
            if len(self.insert_steps) == 3:
                self.snapshots.append(Snapshot(self.clock.now, "inserting", frames.left.image_dn / frames.left.max_dn,
                                               {"needle": observations[0], "site": self.plan.site.left_px}))
        self._inserted_s = self.clock.now
        self.log("inserted", insertion_mm=round(encoders["insertion"], 4))
        final = self._grab()
        self._check_arm(final.left.image_dn, self._call(robot, "robot", "encoders"))  # still where it was?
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

    def _retract(self) -> None:
        """Back out in control-cycle segments (feeding the watchdog), then onto the home switch."""
        robot = self.devices.robot
        start = robot.encoders()["insertion"]
        speed = robot.max_velocity()["insertion"]
        near = RETRACT_NEAR_HOME_MM
        steps = max(1, math.ceil((start - near) / (speed * self.settings.cycle_s))) if start > near else 0
        for k in range(1, steps + 1):
            self._kick()
            robot.move_to({"insertion": start + k / steps * (near - start)})
        self._kick()
        robot.retract()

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
                retracted = self._try(self._retract) or self._try(lambda: (d.robot.open(), self._retract()))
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

    def _snapshot_last(self, label: str) -> None:
        """The newest usable left frame, labelled, for the report."""
        if self._last_frames is not None:
            frame = self._last_frames.left
            overlays = {} if self.plan is None else {"site": self.plan.site.left_px}
            self.snapshots.append(Snapshot(frame.timestamp_s, label, frame.image_dn / frame.max_dn, overlays))

    def run(self) -> ProcedureResult:
        """Run the procedure once and return what happened."""
        started = self._started = self.clock.now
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
            self._snapshot_last(f"abort_{err.condition}")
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
                               self.plan, self.events, self.insert_steps, self.snapshots, recalibrate, self.references)


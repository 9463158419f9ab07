"""A mock 5-axis needle robot: stepper quantisation, backlash, motor-side encoders, limits,
homing, a flashback sensor, and the watchdog fail-safe, all on the simulated clock.

Each axis has a motor position m (commanded, rounded to the axis step), an output position o that
lags m inside a backlash dead band b (o follows once |m − o| > b/2) and an encoder on the motor
that reads m plus any slip fault's offset. A move runs in sub-steps of `sub_step_s`; after each the
clock advances (faults and the watchdog may strike) and a lost link or a halt stops the motion.
The flashback sensor latches the insertion encoder reading when the true tip first lies inside a
vein tube. The fail-safe (watchdog expiry) halts the robot and retracts the needle at full speed
to the insertion home switch, independent of the host link (Chen et al. 2013: a watchdog
activates fail-safe circuitry).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from device.clock import SimClock
from device.config import RobotSettings
from device.hal import AXES, AXIS_UNITS, DeviceDisconnected, DeviceHalted
from device.robot import NeedleKinematics, NeedlePose

from .link import Link
from .world import World

__all__ = ["MockRobot", "Motion"]


@dataclass(frozen=True)
class Motion:
    """One motion of the true (output) axes: start/end times (s) and joint values, and its origin."""

    start_s: float
    end_s: float
    before: dict[str, float]
    after: dict[str, float]
    source: str  # "host", "home", "retract" or "fail-safe"

    @property
    def advances_needle(self) -> bool:
        return self.after["insertion"] > self.before["insertion"] + 1e-9


class MockRobot:
    """Implements `device.hal.Robot` against the `World`'s ground truth."""

    def __init__(self, clock: SimClock, world: World, settings: RobotSettings) -> None:
        self.clock = clock
        self.world = world
        self.settings = settings
        self.kinematics = NeedleKinematics(settings)
        self.link = Link("robot")
        homes = {a: settings.axes[a].home for a in AXES}
        self._motor = dict(homes)
        self._output = dict(homes)
        self._slip = {a: 0.0 for a in AXES}
        self._homed = False
        self._halt: str | None = None
        self._flashback: float | None = None
        self._failsafe: tuple[float, float] | None = None  # (start time, insertion output then)
        self.motions: list[Motion] = []

    # -- link and info ----------------------------------------------------------------------------
    def open(self) -> None:
        self.link.open()

    def close(self) -> None:
        self.link.close()

    def limits(self) -> dict[str, tuple[float, float]]:
        return {a: (self.settings.axes[a].lower, self.settings.axes[a].upper) for a in AXES}

    def max_velocity(self) -> dict[str, float]:
        return {a: self.settings.axes[a].max_velocity for a in AXES}

    def is_homed(self) -> bool:
        self.link.require()
        return self._homed

    def halted(self) -> str | None:
        self.link.require()
        return self._halt

    def encoders(self) -> dict[str, float]:
        self.link.require()
        self._settle()
        return {a: self._motor[a] + self._slip[a] for a in AXES}

    def flashback_mm(self) -> float | None:
        self.link.require()
        return self._flashback

    # -- truth ------------------------------------------------------------------------------------
    def true_joints(self) -> dict[str, float]:
        """Output (load-side) position of every axis now."""
        self._settle()
        return dict(self._output)

    def true_pose(self) -> NeedlePose:
        return self.kinematics.pose(self.true_joints())

    # -- motion -----------------------------------------------------------------------------------
    def home(self) -> None:
        self.link.require()
        if self._halt:
            raise DeviceHalted("robot", self._halt)
        homes = {a: self.settings.axes[a].home for a in AXES}
        self._run(homes, self.max_velocity(), "home")
        self._output = dict(homes)
        self._motor = dict(homes)
        self._slip = {a: 0.0 for a in AXES}
        self._homed = True

    def move_to(self, targets: Mapping[str, float], velocity: Mapping[str, float] | None = None) -> None:
        self.link.require()
        if self._halt:
            raise DeviceHalted("robot", self._halt)
        if not self._homed:
            raise DeviceHalted("robot", "not homed; call home() first")
        goals = dict(self._motor)
        speeds = self.max_velocity()
        for axis, value in targets.items():
            if axis not in AXES:
                raise ValueError(f"targets: unknown axis {axis!r}; axes: {list(AXES)}")
            lo, hi = self.limits()[axis]
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise ValueError(f"targets.{axis}: must be in [{lo:g}, {hi:g}] {AXIS_UNITS[axis]}, got {value:g}")
            goals[axis] = self.kinematics.quantise(axis, float(value))
        for axis, value in (velocity or {}).items():
            top = self.settings.axes[axis].max_velocity if axis in AXES else None
            if top is None or not 0 < value <= top:
                raise ValueError(f"velocity.{axis}: must be in (0, {top}] {AXIS_UNITS.get(axis, '')}/s, got {value:g}")
            speeds[axis] = float(value)
        self._run(goals, speeds, "host")

    def retract(self) -> None:
        """Insertion axis back to its home switch; the switch re-zeroes its encoder."""
        self.link.require()
        if self._halt:
            raise DeviceHalted("robot", self._halt)
        home = self.settings.axes["insertion"].home
        # The switch is on the output side: drive the motor until the output sits on it.
        self._run({**self._motor, "insertion": home - self.settings.axes["insertion"].backlash / 2},
                  self.max_velocity(), "retract")
        self._output["insertion"] = home
        self._motor["insertion"] = home
        self._slip["insertion"] = 0.0
        self._flashback = None

    def _run(self, goals: dict[str, float], speeds: Mapping[str, float], source: str) -> None:
        start_motor = dict(self._motor)
        duration = max(abs(goals[a] - start_motor[a]) / speeds[a] for a in AXES)
        steps = max(1, math.ceil(duration / self.settings.sub_step_s)) if duration > 0 else 0
        t0, before = self.clock.now, dict(self._output)
        try:
            for k in range(1, steps + 1):
                self.clock.advance(duration / steps)
                if self.link.cut:
                    raise DeviceDisconnected("robot", "link lost during a move; motion stopped")
                if self._halt:
                    raise DeviceHalted("robot", self._halt)
                previous = dict(self._output)
                fraction = k / steps
                for a in AXES:
                    self._motor[a] = start_motor[a] + fraction * (goals[a] - start_motor[a])
                    self._output[a] = self._backlash(a, self._motor[a], self._output[a])
                self._check_flashback(previous)
            for a in AXES:
                self._motor[a] = goals[a]
        finally:
            self.motions.append(Motion(t0, self.clock.now, before, dict(self._output), source))

    def _backlash(self, axis: str, motor: float, output: float) -> float:
        half = self.settings.axes[axis].backlash / 2
        if motor - output > half:
            return motor - half
        if output - motor > half:
            return motor + half
        return output

    def _check_flashback(self, previous: dict[str, float]) -> None:
        if self._flashback is not None:
            return
        tip = self.kinematics.pose(self._output).tip_mm
        if self.world.depth_below_skin_mm(tip) <= 0 or self.world.vein_at(tip) < 0:
            return
        lo, hi = 0.0, 1.0  # first point inside the vein between the previous and present pose
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            joints = {a: previous[a] + mid * (self._output[a] - previous[a]) for a in AXES}
            if self.world.vein_at(self.kinematics.pose(joints).tip_mm) >= 0:
                hi = mid
            else:
                lo = mid
        inserted = previous["insertion"] + hi * (self._output["insertion"] - previous["insertion"])
        offset = self._motor["insertion"] - self._output["insertion"]
        self._flashback = inserted + offset + self._slip["insertion"]

    # -- faults and fail-safe ---------------------------------------------------------------------
    def slip(self, axis: str, amount: float) -> None:
        """Encoder slip fault: the reading of `axis` jumps by `amount` while the axis stays put."""
        self._slip[axis] += float(amount)

    def fail_safe(self) -> None:
        """Watchdog expiry: halt, then retract the needle at full speed to the home switch."""
        if self._failsafe is not None:
            return
        self._halt = "watchdog expired: fail-safe engaged"
        self._failsafe = (self.clock.now, self._output["insertion"])

    def _settle(self) -> None:
        """Advance the autonomous fail-safe retraction to the present time."""
        if self._failsafe is None:
            return
        t0, s0 = self._failsafe
        home = self.settings.axes["insertion"].home
        speed = self.settings.axes["insertion"].max_velocity
        s = max(home, s0 - speed * (self.clock.now - t0))
        if s != self._output["insertion"]:
            before = dict(self._output)
            self._output["insertion"] = s
            self._motor["insertion"] = s
            end = t0 + (s0 - s) / speed
            self.motions.append(Motion(max(t0, end - (before["insertion"] - s) / speed), end, before,
                                       dict(self._output), "fail-safe"))
        if s == home:
            self._flashback = None

    def needle_below_skin(self) -> bool:
        """Truth: whether the needle tip is inside the tissue now."""
        return bool(self.world.depth_below_skin_mm(self.true_pose().tip_mm) > 0)

    def needle_state(self) -> np.ndarray:
        """Truth: (hub, tip) device-frame mm, for rendering."""
        pose = self.true_pose()
        return np.stack([pose.hub_mm, pose.tip_mm])

"""Safety conditions of the procedure: when each was first seen, how long it may last, and the
decision to hold or abort (paper 2: a pose disagreement flagged for more than 1 s terminates the
procedure and asks for recalibration).

A condition that holds forbids any motion towards the patient; when it has lasted longer than its
limit (0 for conditions that abort at once) `SafetyAbort` is raised.
"""
from __future__ import annotations

from typing import Any, Callable

__all__ = ["CONDITIONS", "FAULT_CONDITIONS", "SafetyAbort", "SafetyMonitor"]

#: Every condition the procedure watches, with what it means.
CONDITIONS = {
    "led_over_temperature": "the LED driver's thermal protection switched the LEDs off",
    "watchdog_expired": "the heartbeat watchdog expired and its fail-safe engaged",
    "robot_halted": "a robot interlock stopped the axes",
    "device_disconnected": "a device does not answer on its link",
    "no_frames": "the cameras deliver no frame (timeouts, dropped frames)",
    "exposure_saturated": "too many saturated pixels to measure the needle",
    "pose_mismatch": "open-loop (encoder) and vision needle poses disagree",
    "arm_moved": "the arm moved in the images since the site was chosen",
    # paper 1's localisation rig
    "swir_dark": "the SWIR frame is dark (the LEDs give no light)",
    "tof_saturated": "too many TOF pixels with a saturated tap",
    "frames_unsynchronised": "the SWIR and TOF triggers of a pair are further apart than the sync tolerance",
    "hand_moved": "the hand moved between the frames of one acquisition",
    "calibration_stale": "the SWIR-TOF registration no longer matches the rig",
    "flying_pixels": "TOF pixels at the limb's edge mix limb and table (excluded from the map)",
}
#: The condition each fault kind shows up as.
FAULT_CONDITIONS = {
    "frame_drop": "no_frames", "camera_timeout": "no_frames", "disconnect": "device_disconnected",
    "saturated_exposure": "exposure_saturated", "encoder_slip": "pose_mismatch",
    "led_over_temperature": "led_over_temperature", "arm_move": "arm_moved",
}


class SafetyAbort(Exception):
    """A condition lasted longer than its limit; `condition` names it."""

    def __init__(self, condition: str, message: str) -> None:
        super().__init__(message)
        self.condition = condition


class SafetyMonitor:
    """Tracks active conditions against per-condition time limits (s, simulated)."""

    def __init__(self, now: Callable[[], float], limits_s: dict[str, float], log: Callable[..., None]) -> None:
        unknown = set(limits_s) - set(CONDITIONS)
        if unknown:
            raise ValueError(f"limits_s: unknown conditions {sorted(unknown)}; known: {sorted(CONDITIONS)}")
        self._now = now
        self.limits_s = dict(limits_s)
        self.active: dict[str, float] = {}
        self._log = log

    def holds(self) -> bool:
        """Whether any condition holds (no motion towards the patient is allowed)."""
        return bool(self.active)

    def report(self, condition: str, detail: dict[str, Any] | None = None) -> None:
        """The condition is observed now; raises SafetyAbort once it has lasted beyond its limit."""
        now = self._now()
        if condition not in self.active:
            self.active[condition] = now
            self._log("condition", condition=condition, meaning=CONDITIONS[condition], **(detail or {}))
        elapsed = now - self.active[condition]
        limit = self.limits_s.get(condition, 0.0)
        if elapsed >= limit:
            raise SafetyAbort(condition, f"{condition} for {elapsed:.3f} s (limit {limit:g} s): {CONDITIONS[condition]}")

    def clear(self, condition: str) -> None:
        """The condition no longer holds."""
        if condition in self.active:
            since = self.active.pop(condition)
            self._log("cleared", condition=condition, lasted_s=self._now() - since)

"""The hardware-abstraction layer: what the procedure may ask of each device, with units.

Every device is a `typing.Protocol`; the mock backends (`device.mock`), the replay backend
(`device.replay`) and a real driver implement the same methods, and `device.config` picks one per
device from a YAML file. Units: mm, deg, s, mA, mW/sr, °C; images in digital numbers (DN); camera
frames and calibrations in OpenCV convention (x right, y down, z forward; X_cam = R X + t).
Errors: `DeviceTimeout` (no answer in time), `DeviceDisconnected` (link lost), `DeviceHalted`
(a safety interlock stopped the device); bad arguments raise `ValueError` naming the field and range.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Mapping, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "AXES", "AXIS_UNITS", "Camera", "DeviceDisconnected", "DeviceError", "DeviceHalted", "DeviceTimeout", "Frame",
    "ControlPointPairs", "LedDriver", "Polarizer", "Robot", "StereoCalibration", "StereoFrames", "StereoRig",
    "SwirTofCalibration", "SwirTofFrames", "SwirTofRig", "TofCamera", "TofFrame", "TriggerMode", "Watchdog",
]

#: The needle robot's axes (Chen et al. 2013, Fig. 1b: x, y, θ, φ, insertion) and their units.
AXES = ("x", "y", "theta", "phi", "insertion")
AXIS_UNITS = {"x": "mm", "y": "mm", "theta": "deg", "phi": "deg", "insertion": "mm"}

TriggerMode = Literal["software", "free_run"]


class DeviceError(RuntimeError):
    """A device failed; `device` names it."""

    def __init__(self, device: str, message: str) -> None:
        super().__init__(f"{device}: {message}")
        self.device = device


class DeviceTimeout(DeviceError):
    """The device did not answer within the timeout."""


class DeviceDisconnected(DeviceError):
    """The link to the device is lost (reconnect with `open()`)."""


class DeviceHalted(DeviceError):
    """A safety interlock (watchdog, over-temperature) stopped the device."""


@dataclass(frozen=True)
class Frame:
    """One camera image: `image_dn` (uint16 H×W, the ROI), the simulated/host time at the end of
    the exposure `timestamp_s`, and the settings it was taken with."""

    image_dn: np.ndarray
    timestamp_s: float
    frame_id: int
    exposure_s: float
    gain: float
    roi_px: tuple[int, int, int, int]
    temperature_c: float
    saturated_fraction: float
    max_dn: int
    metadata: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class StereoFrames:
    """A synchronised pair (one trigger)."""

    left: Frame
    right: Frame


@dataclass(frozen=True)
class TofFrame:
    """One time-of-flight measurement: radial `distance_mm`, `amplitude_dn`, `confidence` in [0, 1]
    (0 where a tap saturated) and `xyz_mm` (H×W×3, camera frame), all H×W; `timestamp_s` at the end
    of integration; `saturated_fraction` of pixels with a saturated tap."""

    distance_mm: np.ndarray
    amplitude_dn: np.ndarray
    confidence: np.ndarray
    xyz_mm: np.ndarray
    timestamp_s: float
    frame_id: int
    modulation_frequency_hz: float
    integration_time_s: float
    saturated_fraction: float = 0.0
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def depth_mm(self) -> np.ndarray:
        """Depth along the optical axis (the camera-frame z of `xyz_mm`), mm."""
        return self.xyz_mm[..., 2]


@dataclass(frozen=True)
class StereoCalibration:
    """Intrinsics (3×3 px), distortion (k1, k2, p1, p2, k3) of both cameras for their current ROI,
    the pair's relative pose (X_right = rotation X_left + translation_mm) and the left camera's
    pose in the device frame (X_left = left_rotation X_device + left_translation_mm)."""

    left_matrix: np.ndarray
    left_dist: np.ndarray
    right_matrix: np.ndarray
    right_dist: np.ndarray
    rotation: np.ndarray
    translation_mm: np.ndarray
    left_rotation: np.ndarray
    left_translation_mm: np.ndarray
    image_size_px: tuple[int, int]

    def right_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) of the right camera in the device frame."""
        rotation = self.rotation @ self.left_rotation
        return rotation, self.rotation @ self.left_translation_mm + self.translation_mm

    def projection_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """3×4 matrices K[R|t] mapping device-frame points (mm) to undistorted pixels."""
        r_right, t_right = self.right_pose()
        return (self.left_matrix @ np.hstack([self.left_rotation, self.left_translation_mm[:, None]]),
                self.right_matrix @ np.hstack([r_right, t_right[:, None]]))


@dataclass(frozen=True)
class SwirTofFrames:
    """One SWIR frame and one TOF frame from one software trigger (paper 1's rig)."""

    swir: Frame
    tof: TofFrame


@dataclass(frozen=True)
class SwirTofCalibration:
    """Paper 1's registration (Sect. 2.2): both cameras' intrinsics (3×3 px) and distortion (k1, k2,
    p1, p2, k3) for the frames they deliver, image sizes (width, height) px, and the similarity that
    maps undistorted TOF pixels to undistorted SWIR pixels (`tof_to_swir`: angle rad, translation px,
    scale), fitted by RANSAC on control-point pairs; `skin_offset_mm`, the mean excess of the TOF's
    radial distance over the measured one on the control points (its subsurface delay on skin);
    `made_s` (simulated s, None: made before this run) and `label` say where it comes from."""

    swir_matrix: np.ndarray
    swir_dist: np.ndarray
    swir_size_px: tuple[int, int]
    tof_matrix: np.ndarray
    tof_dist: np.ndarray
    tof_size_px: tuple[int, int]
    tof_to_swir_angle_rad: float
    tof_to_swir_translation_px: tuple[float, float]
    tof_to_swir_scale: float
    skin_offset_mm: float
    pairs: int
    inliers: int
    rms_px: float
    made_s: float | None = None
    label: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            out[name] = np.asarray(value).tolist() if isinstance(value, (np.ndarray, tuple)) else value
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "SwirTofCalibration":
        missing = set(cls.__dataclass_fields__) - {"made_s", "label"} - set(data)
        if missing:
            raise ValueError(f"calibration: missing fields {sorted(missing)}")
        values = dict(data)
        for name in ("swir_matrix", "swir_dist", "tof_matrix", "tof_dist"):
            values[name] = np.asarray(values[name], float)
        for name in ("swir_size_px", "tof_size_px"):
            values[name] = tuple(int(v) for v in values[name])
        values["tof_to_swir_translation_px"] = tuple(float(v) for v in values["tof_to_swir_translation_px"])
        unknown = set(values) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"calibration: unknown fields {sorted(unknown)}")
        return cls(**values)


@dataclass(frozen=True)
class ControlPointPairs:
    """A calibration sequence's control points: raw (distorted) pixels in the SWIR and TOF frames
    (N×2, (u, v)) and each point's measured position in the TOF camera frame (N×3 mm)."""

    swir_px: np.ndarray
    tof_px: np.ndarray
    tof_mm: np.ndarray


@runtime_checkable
class Camera(Protocol):
    """An area camera (SWIR or NIR)."""

    name: str

    def open(self) -> None: ...
    def close(self) -> None: ...
    def set_exposure(self, exposure_s: float) -> None: ...
    def set_gain(self, gain: float) -> None: ...
    def set_roi(self, roi_px: tuple[int, int, int, int]) -> None:
        """Read out the sensor window (x0, y0, width, height) px."""
    def set_trigger(self, mode: TriggerMode) -> None: ...
    def exposure_range_s(self) -> tuple[float, float]: ...
    def gain_range(self) -> tuple[float, float]: ...
    def grab(self, timeout_s: float) -> Frame:
        """Trigger (software mode) or wait for (free run) the next frame; DeviceTimeout after `timeout_s`."""
    def temperature_c(self) -> float: ...


@runtime_checkable
class TofCamera(Protocol):
    """An amplitude-modulated continuous-wave time-of-flight camera (SR4000-like)."""

    name: str

    def open(self) -> None: ...
    def close(self) -> None: ...
    def set_modulation_frequency(self, frequency_hz: float) -> float:
        """Snap to the nearest supported frequency (Hz) and return it."""
    def set_integration_time(self, integration_s: float) -> float:
        """Snap to the nearest supported integration time (s) and return it."""
    def grab(self, timeout_s: float) -> TofFrame: ...


@runtime_checkable
class StereoRig(Protocol):
    """Two cameras triggered together, with their calibration."""

    left: Camera
    right: Camera

    def open(self) -> None: ...
    def close(self) -> None: ...
    def calibration(self) -> StereoCalibration: ...
    def grab(self, timeout_s: float) -> StereoFrames:
        """One synchronised pair; DeviceTimeout after `timeout_s`."""


@runtime_checkable
class SwirTofRig(Protocol):
    """Paper 1's SWIR camera and TOF camera on one software trigger, with the stored registration."""

    swir: Camera
    tof: TofCamera

    def open(self) -> None: ...
    def close(self) -> None: ...
    def calibration(self) -> SwirTofCalibration:
        """The stored registration; DeviceError when the rig has none."""
    def intrinsics(self) -> SwirTofCalibration:
        """Both cameras' intrinsics and distortion for their frames (the similarity the identity)."""
    def calibration_sequence(self, count: int, seed: int) -> ControlPointPairs:
        """Run the calibration sequence (a target seen by both cameras): `count` control points."""
    def grab(self, timeout_s: float) -> SwirTofFrames:
        """Trigger both cameras together; DeviceTimeout after `timeout_s`."""


@runtime_checkable
class LedDriver(Protocol):
    """A constant-current LED driver: one channel per LED array, a shared heatsink."""

    channels: tuple[str, ...]

    def open(self) -> None: ...
    def close(self) -> None: ...
    def set_current(self, channel: str, current_mA: float) -> None: ...
    def current_mA(self, channel: str) -> float: ...
    def max_current_mA(self) -> float: ...
    def set_enabled(self, enabled: bool) -> None:
        """Switch every channel's output on (at its set current) or off."""
    def enabled(self) -> bool: ...
    def radiant_intensity_mW_sr(self, channel: str) -> float:
        """On-axis radiant intensity of one diode of the channel now (0 when off)."""
    def temperature_c(self) -> float:
        """Junction temperature of the diodes (°C)."""
    def thermal_limit_c(self) -> float: ...
    def over_temperature(self) -> bool:
        """Latched: the thermal protection switched the outputs off."""
    def clear_fault(self) -> None: ...


@runtime_checkable
class Polarizer(Protocol):
    """A rotatable linear polariser in front of the cameras."""

    def open(self) -> None: ...
    def close(self) -> None: ...
    def set_angle(self, angle_deg: float) -> None:
        """Transmission axis in [0, 180) deg (the scene's polariser reference)."""
    def angle_deg(self) -> float: ...


@runtime_checkable
class Robot(Protocol):
    """The 5-axis needle robot: gantry x, y (mm), elevation θ and azimuth φ (deg), insertion (mm)."""

    def open(self) -> None: ...
    def close(self) -> None: ...
    def limits(self) -> Mapping[str, tuple[float, float]]:
        """Travel of each axis in `AXIS_UNITS`."""
    def max_velocity(self) -> Mapping[str, float]:
        """Fastest speed of each axis, unit per second."""
    def home(self) -> None:
        """Drive every axis to its home switch and zero the encoders."""
    def is_homed(self) -> bool: ...
    def move_to(self, targets: Mapping[str, float], velocity: Mapping[str, float] | None = None) -> None:
        """Move the named axes to the targets (blocking); ValueError outside the limits or above the
        maximum velocity; DeviceHalted if an interlock stopped the move."""
    def encoders(self) -> Mapping[str, float]:
        """Encoder read-back of every axis (`AXIS_UNITS`)."""
    def retract(self) -> None:
        """Pull the needle back to the insertion axis's home switch (independent of its encoder)."""
    def flashback_mm(self) -> float | None:
        """Insertion encoder reading (mm) latched when blood first reached the needle's flashback
        chamber during the current insertion, else None (cleared by `retract`)."""
    def halted(self) -> str | None:
        """Why a safety interlock stopped the robot (None when it runs)."""


@runtime_checkable
class Watchdog(Protocol):
    """A heartbeat supervisor: if `kick` is not called within `timeout_s`, the fail-safe engages."""

    timeout_s: float

    def kick(self) -> None: ...
    def expired(self) -> bool: ...
    def on_expire(self, action: Callable[[], None]) -> None:
        """Register a fail-safe action (a device's safe state) run once when the watchdog expires."""
    def rearm(self) -> None:
        """Start supervising again after an expiry (the fail-safe actions stay registered)."""

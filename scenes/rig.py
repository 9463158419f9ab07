"""Scene models for the imaging rig: LED arrays, bandpass filters, polarisers, cameras, stereo pairs.

Positions are world mm. Cameras follow OpenCV: x right, y down, z forward, and the extrinsics map
world to camera, X_cam = R X_world + t. A polariser angle (deg, [0, 180)) is its transmission axis
turned about the beam from the world x axis projected across the beam (as render/lights.py reads it).
"""
from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import describe
from .fields import Direction, Name, Position, interval

__all__ = ["LinearLayout", "LedArray", "BandpassFilter", "CameraOptics", "Camera", "StereoPair", "look_at_rotation"]

_Angle180 = Annotated[float, interval(0, 180, "deg", hi_open=True)]
_Wavelength = Annotated[float, interval(470, 1700, "nm")]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / np.linalg.norm(vector, axis=-1, keepdims=True)


class LinearLayout(_Model):
    """`count` diodes evenly spaced from `start_mm` to `end_mm` (inclusive)."""

    start_mm: Position
    end_mm: Position
    count: Annotated[int, interval(1, 10000)]

    @model_validator(mode="after")
    def _distinct_ends(self) -> LinearLayout:
        if self.count > 1 and self.start_mm == self.end_mm:
            raise ValueError(f"end_mm: must differ from start_mm when count > 1, got {list(self.end_mm)}")
        return self


class LedArray(_Model):
    """An array of identical LEDs: layout, aim, spectrum, beam profile, optional diffuser/polariser.

    Give exactly one of `positions_mm` (explicit diodes) and `line` (a linear array), and exactly one
    of `aim_point_mm` (every diode points at it) and `direction` (all diodes share it). The beam is
    I(theta) = radiant_intensity_mW_sr * cos(theta)^m with m = ln(0.5) / ln(cos(half_angle)).
    """

    name: Name
    positions_mm: Annotated[list[Position], Field(min_length=1)] | None = None
    line: LinearLayout | None = None
    aim_point_mm: Position | None = None
    direction: Direction | None = None
    #: Peak emission wavelength (nm) and spectral full width at half maximum (nm).
    peak_nm: _Wavelength
    fwhm_nm: Annotated[float, interval(0, 300, "nm", lo_open=True)]
    #: On-axis radiant intensity of one diode, mW/sr.
    radiant_intensity_mW_sr: Annotated[float, interval(0, 1e5, "mW/sr", lo_open=True)]
    #: Angle off axis at which the intensity falls to half, degrees (from 0.5: narrower is a laser,
    #: and cos^m with m = ln 0.5 / ln cos(half angle) loses all precision near 0).
    half_angle_deg: Annotated[float, interval(0.5, 90, "deg", hi_open=True)]
    #: Full diffusion angle of a diffuser in front of the diodes, degrees (None: no diffuser).
    diffuser_deg: Annotated[float, interval(0, 180, "deg", lo_open=True)] | None = None
    polarizer_deg: _Angle180 | None = None

    @model_validator(mode="after")
    def _one_layout_one_aim(self) -> LedArray:
        if (self.positions_mm is None) == (self.line is None):
            raise ValueError("positions_mm: give exactly one of positions_mm and line")
        if (self.aim_point_mm is None) == (self.direction is None):
            raise ValueError("aim_point_mm: give exactly one of aim_point_mm and direction")
        if self.aim_point_mm is not None:
            offsets = np.linalg.norm(self.diode_positions_mm() - self.aim_point_mm, axis=1)
            if np.any(offsets == 0):
                raise ValueError("aim_point_mm: must differ from every diode position")
        return self

    @property
    def cos_exponent(self) -> float:
        """Exponent m of the cos^m beam profile that halves the intensity at `half_angle_deg`."""
        return math.log(0.5) / math.log(math.cos(math.radians(self.half_angle_deg)))

    def diode_positions_mm(self) -> np.ndarray:
        """(N, 3) world positions of the diodes, mm."""
        if self.positions_mm is not None:
            return np.asarray(self.positions_mm, dtype=float)
        t = np.linspace(0.0, 1.0, self.line.count)[:, None] if self.line.count > 1 else np.zeros((1, 1))
        start, end = np.asarray(self.line.start_mm), np.asarray(self.line.end_mm)
        return start + t * (end - start)

    def diode_directions(self) -> np.ndarray:
        """(N, 3) unit vectors of the diodes' optical axes."""
        positions = self.diode_positions_mm()
        if self.direction is not None:
            return np.broadcast_to(_unit(np.asarray(self.direction, dtype=float)), positions.shape).copy()
        return _unit(np.asarray(self.aim_point_mm) - positions)


class BandpassFilter(_Model):
    """An interference bandpass filter: centre wavelength and FWHM, nm."""

    cwl_nm: _Wavelength
    fwhm_nm: Annotated[float, interval(0, 1000, "nm", lo_open=True)]


def look_at_rotation(position: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """World->camera rotation (rows: camera x right, y down, z forward in world) for a look-at pose."""
    forward = _unit(np.asarray(target, float) - np.asarray(position, float))
    right = np.cross(forward, np.asarray(up, float))
    right = _unit(right)
    down = np.cross(forward, right)
    return np.stack([right, down, forward])


class CameraOptics(_Model):
    """What a camera is, without where it is: sensor, intrinsics, distortion, filter, polariser."""

    kind: Literal["swir", "nir", "tof"]
    width_px: Annotated[int, interval(1, 10000, "px")]
    height_px: Annotated[int, interval(1, 10000, "px")]
    #: Focal lengths, px (from 1 px: a shorter one sees more than a hemisphere on a few pixels).
    fx: Annotated[float, interval(1, 1e6, "px")]
    fy: Annotated[float, interval(1, 1e6, "px")]
    #: Principal point, px (pixel centres at integers): in [0, width_px - 1] and [0, height_px - 1].
    cx: float
    cy: float
    #: OpenCV distortion coefficients (k1, k2, p1, p2, k3).
    k1: Annotated[float, interval(-100, 100)] = 0.0
    k2: Annotated[float, interval(-100, 100)] = 0.0
    p1: Annotated[float, interval(-1, 1)] = 0.0
    p2: Annotated[float, interval(-1, 1)] = 0.0
    k3: Annotated[float, interval(-100, 100)] = 0.0
    #: Name of a sensor parameter file in `render/sensors/` (stem, e.g. `goldeye_p032`).
    sensor: Name
    filter: BandpassFilter | None = None
    polarizer_deg: _Angle180 | None = None
    exposure_s: Annotated[float, interval(0, 10, "s", lo_open=True)]

    @model_validator(mode="after")
    def _principal_point_on_sensor(self) -> CameraOptics:
        # pixel centres at integer coordinates: the principal point lies between the first and last
        # pixel centre, as the renderer's camera model (render.sensors.CameraModel) requires
        if not 0 <= self.cx <= self.width_px - 1:
            raise ValueError(f"cx: must be in [0, {self.width_px - 1}] px (width_px - 1), got {self.cx:g}")
        if not 0 <= self.cy <= self.height_px - 1:
            raise ValueError(f"cy: must be in [0, {self.height_px - 1}] px (height_px - 1), got {self.cy:g}")
        return self

    def intrinsic_matrix(self) -> np.ndarray:
        """The 3x3 camera matrix K (pixels)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def distortion_coefficients(self) -> np.ndarray:
        """OpenCV distortion vector (k1, k2, p1, p2, k3)."""
        return np.array([self.k1, self.k2, self.p1, self.p2, self.k3])


def _check_pose(position: tuple, target: tuple, up: tuple, target_name: str) -> None:
    forward = np.subtract(target, position)
    if not np.any(forward):
        raise ValueError(f"{target_name}: must differ from the position, got {list(target)}")
    if np.linalg.norm(np.cross(forward, up)) <= 1e-9 * np.linalg.norm(forward) * np.linalg.norm(up):
        raise ValueError(f"up: must not be parallel to the viewing direction, got {list(up)}")


class Camera(CameraOptics):
    """A posed camera: optics plus position, look-at point and up vector (world mm)."""

    name: Name
    position_mm: Position
    look_at_mm: Position
    #: World direction that appears upwards in the image (minus the camera y axis).
    up: Direction = (0.0, 1.0, 0.0)

    @model_validator(mode="after")
    def _valid_pose(self) -> Camera:
        _check_pose(self.position_mm, self.look_at_mm, self.up, "look_at_mm")
        return self

    def extrinsics(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, t) with X_cam = R @ X_world + t, t in mm (OpenCV convention)."""
        rotation = look_at_rotation(np.asarray(self.position_mm), np.asarray(self.look_at_mm), np.asarray(self.up))
        return rotation, -rotation @ np.asarray(self.position_mm)


class StereoPair(_Model):
    """Two identical NIR cameras `baseline_mm` apart along the rig's x axis, toed in by `convergence_deg`.

    The rig centre looks from `center_mm` at `look_at_mm`; each camera's axis is turned towards the
    other by half the convergence angle (0 = parallel axes).
    """

    name: Name
    baseline_mm: Annotated[float, interval(0, 2000, "mm", lo_open=True),
                           Field(description="distance between the two camera centres, (0, 2000] mm")]
    convergence_deg: Annotated[float, interval(0, 90, "deg", hi_open=True)] = 0.0
    center_mm: Position
    look_at_mm: Position
    up: Direction = (0.0, 1.0, 0.0)
    camera: CameraOptics

    @model_validator(mode="after")
    def _nir_pair(self) -> StereoPair:
        if self.camera.kind != "nir":
            raise ValueError(f"camera.kind: a stereo pair holds NIR cameras ('nir'), got {self.camera.kind!r}")
        _check_pose(self.center_mm, self.look_at_mm, self.up, "look_at_mm")
        try:
            self.cameras()
        except ValidationError as err:  # e.g. a camera pushed beyond 10 m by the baseline
            raise ValueError(f"center_mm: the pair's cameras are not valid cameras: {describe(err, Camera)}") from None
        return self

    def cameras(self) -> tuple[Camera, Camera]:
        """The left and right cameras, named `<name>_left` and `<name>_right`."""
        center, target = np.asarray(self.center_mm), np.asarray(self.look_at_mm)
        right_axis, _, forward = look_at_rotation(center, target, np.asarray(self.up))
        distance = float(np.linalg.norm(target - center))
        half = math.radians(self.convergence_deg) / 2
        result = []
        for side, sign in (("left", -1.0), ("right", 1.0)):
            position = center + sign * self.baseline_mm / 2 * right_axis
            axis = math.cos(half) * forward - sign * math.sin(half) * right_axis
            result.append(
                Camera(
                    **self.camera.model_dump(),
                    name=f"{self.name}_{side}",
                    position_mm=tuple(position),
                    look_at_mm=tuple(position + distance * axis),
                    up=self.up,
                )
            )
        return result[0], result[1]

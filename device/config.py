"""The device configuration: which scene is under the device, which backend drives each device,
and every model parameter, from one YAML file (presets in `device/presets/`).

A backend is chosen per device by name (`backend: mock` or `backend: replay`), so a run moves
from the simulator to recorded data, or to a real driver registered in `device.backends`, by
configuration alone. Parameters marked ASSUMPTION in the preset files are not in the stored
sources; the others cite research/sensors.md or the papers.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationError, model_validator

from scenes.errors import describe
from scenes.fields import POSITION_LIMIT_MM, check_position, interval

from .faults import ARM_OFFSET_LIMIT_MM
from .hal import AXES

__all__ = [
    "AxisSettings", "DeviceConfig", "LedSettings", "PolarizerSettings", "PRESET_DIR", "ProcedureSettings",
    "RobotSettings", "StereoSettings", "TofSettings", "WatchdogSettings", "available_presets", "config_from_data",
    "load_config",
]

PRESET_DIR = Path(__file__).parent / "presets"

#: A link's payload rate, bytes/s (up to 1 GB/s).
_BytesPerS = Annotated[float, interval(0, 1e9, "bytes/s", lo_open=True)]
_Seconds = Annotated[float, interval(0, 3600, "s", lo_open=True)]
#: A length, mm (within the scenes' 10 m position limit).
_Length = Annotated[float, interval(0, POSITION_LIMIT_MM, "mm", lo_open=True)]
#: An axis speed (mm/s or deg/s) or step (mm or deg).
_AxisRate = Annotated[float, interval(0, POSITION_LIMIT_MM, "mm or deg (/s)", lo_open=True)]
#: An axis position, mm or deg (within ±10 m / ±10000 deg).
_AxisValue = Annotated[float, interval(-POSITION_LIMIT_MM, POSITION_LIMIT_MM, "mm or deg")]
_RoiOffset = Annotated[int, interval(0, 10000, "px")]
_RoiSize = Annotated[int, interval(1, 10000, "px")]
#: A displacement of the arm (device frame, mm), as an `arm_move` fault may give.
_ArmOffset = tuple[*(Annotated[float, interval(-ARM_OFFSET_LIMIT_MM, ARM_OFFSET_LIMIT_MM, "mm")],) * 3]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class StereoSettings(_Model):
    """The NIR stereo pair: the scene's pair, the ROI read out, rendering and timing."""

    backend: str = "mock"
    pair: str = "stereo"
    #: Sensor window (x0, y0, width, height) px read out by both cameras (None: full sensor).
    roi_px: tuple[_RoiOffset, _RoiOffset, _RoiSize, _RoiSize] | None = None
    spp: Annotated[int, interval(2, 1 << 20)] = 384
    render_seed: Annotated[int, interval(0, 2**31 - 1)] = 0
    exposure_s: Annotated[float, interval(0, 10, "s", lo_open=True)] | None = None
    gain: Annotated[float, interval(0, 100, lo_open=True)] = 1.0
    #: Row readout time (MT9V022: (752 + 94 blanking columns) / 26.6 MHz = 31.8 µs, research/sensors.md §3).
    line_time_s: _Seconds = 31.8e-6
    #: Vertical blanking rows (ASSUMPTION: 45 rows give the 60 fps full-frame rate).
    vblank_rows: Annotated[int, interval(0, 10000)] = 45
    #: Link bandwidth (FireWire 400: 50 MB/s), bytes per second; 2 bytes per pixel.
    link_bytes_per_s: _BytesPerS = 50e6
    #: Folder of a recorded dataset (replay backend), relative to the config file.
    dataset: str | None = None


class TofSettings(_Model):
    """The AMCW time-of-flight camera (paper 1's SR4000): the scene's TOF camera, rendering and timing.
    Integration time and modulation frequency default to the scene camera's `exposure_s` and the
    sensor file's frequency."""

    backend: str = "mock"
    camera: str = "tof"
    spp: Annotated[int, interval(2, 1 << 20)] = 64
    render_seed: Annotated[int, interval(0, 2**31 - 1)] = 0
    integration_time_s: Annotated[float, interval(0, 1, "s", lo_open=True)] | None = None
    modulation_frequency_hz: Annotated[float, interval(0, 1e9, "Hz", lo_open=True)] | None = None
    #: ASSUMPTION: the four phase samples are integrated one after another (frame = 4 x integration).
    samples_per_frame: Annotated[int, interval(1, 8)] = 4
    #: ASSUMPTION: sensor readout and on-camera phase computation per frame.
    readout_s: _Seconds = 5e-3
    #: ASSUMPTION: USB 2.0 payload rate; 6 bytes per pixel (distance, amplitude, confidence as uint16 [R1]).
    link_bytes_per_s: _BytesPerS = 30e6


class LedSettings(_Model):
    """The LED driver: one channel per scene LED array; SMC870 figures (research/sensors.md §4)."""

    backend: str = "mock"
    current_mA: Annotated[float, interval(0, 1000, "mA")] = 100.0
    max_current_mA: Annotated[float, interval(0, 1000, "mA", lo_open=True)] = 100.0
    #: Radiant intensity per mA: SMC870 10 mW/sr at 50 mA, 20 mW/sr at 100 mA.
    mW_sr_per_mA: Annotated[float, interval(0, 100, "mW/sr per mA", lo_open=True)] = 0.2
    forward_voltage_v: Annotated[float, interval(0, 10, "V", lo_open=True)] = 1.45
    thermal_resistance_k_w: Annotated[float, interval(0, 1e4, "K/W", lo_open=True)] = 190.0
    ambient_c: Annotated[float, interval(-40, 80, "°C")] = 25.0
    #: ASSUMPTION: heatsink time constant after a change of cooling.
    heatsink_time_constant_s: _Seconds = 3.0
    #: ASSUMPTION: the driver's protection limit, below the SMC870's 100 °C junction maximum.
    thermal_limit_c: Annotated[float, interval(0, 150, "°C")] = 85.0
    #: ASSUMPTION: relative output change per kelvin of junction temperature.
    tempco_per_k: Annotated[float, interval(-0.05, 0)] = -0.003


class PolarizerSettings(_Model):
    backend: str = "mock"
    #: Camera polariser angle (deg; None: as in the scene, crossed with the LED polarisers).
    angle_deg: Annotated[float, interval(0, 180, "deg", hi_open=True)] | None = None
    #: ASSUMPTION: rotation stage speed.
    speed_deg_s: Annotated[float, interval(0, 1e4, "deg/s", lo_open=True)] = 90.0


class AxisSettings(_Model):
    """One robot axis (mm or deg): travel, home switch, speed, step (quantisation) and backlash."""

    lower: _AxisValue
    upper: _AxisValue
    home: _AxisValue
    max_velocity: _AxisRate
    step: _AxisRate
    backlash: Annotated[float, interval(0, 10)] = 0.0

    @model_validator(mode="after")
    def _order(self) -> AxisSettings:
        if not self.lower < self.upper:
            raise ValueError(f"upper: must exceed lower = {self.lower:g}, got {self.upper:g}")
        if not self.lower <= self.home <= self.upper:
            raise ValueError(f"home: must be in [{self.lower:g}, {self.upper:g}], got {self.home:g}")
        return self


class RobotSettings(_Model):
    """The 5-axis needle robot and the needle (device-frame mm)."""

    backend: str = "mock"
    axes: dict[str, AxisSettings]
    #: Device-frame position of the needle's pivot (elevation/azimuth centre) at x = y = 0.
    pivot_mm: Annotated[tuple[float, float, float], AfterValidator(check_position)]
    #: Distance from the pivot to the needle tip with the insertion axis at 0.
    reach_mm: _Length = 30.0
    needle_length_mm: _Length = 25.0
    needle_diameter_mm: _Length = 0.82
    #: ASSUMPTION: depolarising (diffuse) albedo of the steel needle at 940 nm.
    needle_diffuse_albedo: Annotated[float, interval(0, 1)] = 0.08
    #: Longest simulated time step of a move (s): interlocks and faults are checked this often.
    sub_step_s: _Seconds = 0.01

    @model_validator(mode="after")
    def _all_axes(self) -> RobotSettings:
        if sorted(self.axes) != sorted(AXES):
            raise ValueError(f"axes: give exactly the axes {list(AXES)}, got {sorted(self.axes)}")
        return self


class WatchdogSettings(_Model):
    backend: str = "mock"
    #: ASSUMPTION: heartbeat timeout (five 10 Hz control cycles).
    timeout_s: _Seconds = 0.5


class ProcedureSettings(_Model):
    """The venipuncture procedure's parameters (Chen et al. 2013 unless marked)."""

    detector: str = "chen2013"
    #: Parameters of the vein method (`detectors.get(detector, **detector_params)`).
    detector_params: dict[str, Any] = {}
    #: Exposure before auto-exposure (s; the preset camera's 3 ms, an ASSUMPTION there).
    initial_exposure_s: Annotated[float, interval(0, 10, "s", lo_open=True)] = 0.003
    frames_to_average: Annotated[int, interval(1, 64)] = 2
    #: Insertion angle to the vein axis (paper: 30°, studied 15-45°).
    insertion_angle_deg: Annotated[float, interval(5, 60, "deg")] = 30.0
    #: Insertion speed (paper: 10, 20, 30 mm/s studied).
    insertion_speed_mm_s: Annotated[float, interval(0, 100, "mm/s", lo_open=True)] = 20.0
    #: ASSUMPTION: depth of the vein axis below the skin assumed when planning (diffuse NIR images
    #: show the vein's shadow on the skin surface, not its depth); the preset forearm veins lie 3.5-4.5 mm deep.
    vein_depth_prior_mm: Annotated[float, interval(0.5, 20, "mm")] = 3.5
    #: ASSUMPTION: vein radius assumed to go from the flashback (upper wall) to the axis; the
    #: paper's design veins are 2.1-3.5 mm across (mid-range radius 1.4 mm).
    vein_radius_prior_mm: Annotated[float, interval(0.1, 10, "mm")] = 1.4
    #: Height (device z, mm) of the arm rest the limb lies on (a device calibration; ASSUMPTION:
    #: the table under the preset forearm, its diameter below the skin top).
    arm_rest_z_mm: Annotated[float, interval(-1000, 0, "mm")] = -80.0
    #: Device x (mm) of the arm rest's centre line (the padded sleeve of paper 2; ASSUMPTION: under
    #: the camera rig's centre), a weak prior for the limb fit.
    arm_rest_x_mm: Annotated[float, interval(-500, 500, "mm")] = 0.0
    #: ASSUMPTION: adult forearm radius, a weak prior for the limb-cylinder fit.
    limb_radius_prior_mm: Annotated[float, interval(5, 200, "mm")] = 35.0
    #: Deepest insertion allowed beyond the planned axis depth before giving up (no flashback), mm.
    depth_margin_mm: Annotated[float, interval(0, 20, "mm")] = 2.0
    #: Needle tip distance from the skin, along the needle, before the insertion (ASSUMPTION).
    standoff_mm: Annotated[float, interval(0.5, 50, "mm")] = 4.0
    #: Control cycle (paper: ~10 Hz, 0.1 s from acquisition to actuation).
    cycle_s: _Seconds = 0.1
    #: Image processing time per cycle (paper Fig. 5d: tens of ms), simulated s.
    processing_s: Annotated[float, interval(0, 10, "s")] = 0.03
    #: Open-loop vs vision needle pose agreement (paper: 0.2 mm) and the flag limit (paper: 1 s).
    pose_tolerance_mm: _Length = 0.2
    flag_limit_s: _Seconds = 1.0
    #: Largest arm displacement seen in the images before the procedure stops (ASSUMPTION), mm.
    arm_motion_limit_mm: _Length = 0.5
    #: Largest fraction of saturated pixels in a usable frame (ASSUMPTION).
    saturation_limit: Annotated[float, interval(0, 1)] = 0.01
    #: Target for auto-exposure: this percentile of the ROI at this fraction of full scale.
    exposure_percentile: Annotated[float, interval(50, 100)] = 99.0
    exposure_target: Annotated[float, interval(0, 1, lo_open=True)] = 0.6
    grab_timeout_s: _Seconds = 0.2
    #: How long a lost device or a missing frame may last before the procedure aborts (s).
    recovery_limit_s: _Seconds = 1.0
    #: Whole procedure time limit (paper design criterion: < 60 s).
    time_limit_s: _Seconds = 60.0
    #: Pixels kept clear of the ROI border by the chosen site and by the needle at the standoff.
    border_px: Annotated[int, interval(0, 1000)] = 12

    @model_validator(mode="after")
    def _known_detector(self) -> ProcedureSettings:
        from detectors.registry import method, validate_params

        try:
            spec = method(self.detector)
        except ValueError as err:
            raise ValueError(f"detector: {err}") from None
        try:
            validate_params(spec, dict(self.detector_params))
        except ValueError as err:
            raise ValueError(f"detector_params: {err}") from None
        return self


class DeviceConfig(_Model):
    """A complete device configuration (see the module docstring)."""

    name: str
    description: str = ""
    #: Scene preset name or scene file (relative to the config file).
    scene: str
    #: Dotted-path scene overrides (`Scene.with_overrides`), e.g. one render band.
    scene_overrides: dict[str, Any] = {}
    stereo: StereoSettings = StereoSettings()
    leds: LedSettings = LedSettings()
    polarizer: PolarizerSettings = PolarizerSettings()
    robot: RobotSettings
    watchdog: WatchdogSettings = WatchdogSettings()
    #: Optional TOF camera (None: the device has none).
    tof: TofSettings | None = None
    procedure: ProcedureSettings = ProcedureSettings()
    #: Arm displacements (device frame, mm) that random fault campaigns use (renders are cached for them).
    campaign_arm_offsets_mm: list[_ArmOffset] = []
    #: Folder the config was read from (resolves relative paths); not part of the file.
    base_dir: str = "."

    def resolve(self, relative: str) -> Path:
        """A path given in the config, relative to the config file's folder."""
        path = Path(relative)
        return path if path.is_absolute() else Path(self.base_dir) / path

    def load_scene(self):
        """The scene under the device, with `scene_overrides` applied."""
        import scenes

        name = self.scene
        target = name if name in scenes.available_presets() else self.resolve(name)
        scene = scenes.load_scene(target)
        return scene.with_overrides(self.scene_overrides) if self.scene_overrides else scene


def available_presets() -> list[str]:
    """Names of the device configurations shipped in `device/presets/`."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def load_config(name_or_path: str | Path, overrides: dict[str, Any] | None = None) -> DeviceConfig:
    """A device preset by name or a YAML file, with optional top-level section overrides
    (e.g. `{"stereo": {"backend": "replay", "dataset": "rec"}}` merges into the `stereo` section)."""
    text = str(name_or_path)
    path = PRESET_DIR / f"{text}.yaml" if text in available_presets() else Path(text)
    if not path.is_file():
        raise ValueError(f"device config: unknown preset or file {text!r}; presets: {', '.join(available_presets())}")
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict):
        raise ValueError(f"device config {path.name}: must hold a mapping")
    for key, value in (overrides or {}).items():
        data[key] = {**(data.get(key) or {}), **value} if isinstance(value, dict) else value
    return config_from_data(data, path.resolve().parent, label=path.name)


def config_from_data(data: Any, base_dir: str | Path, label: str = "<data>") -> DeviceConfig:
    """A validated DeviceConfig from plain data (parsed YAML); relative paths resolve against
    `base_dir`. Raises ValueError `device config <label>: field.path: problem`."""
    if not isinstance(data, dict):
        raise ValueError(f"device config {label}: must hold a mapping, got {type(data).__name__}")
    try:
        return DeviceConfig.model_validate({**data, "base_dir": str(base_dir)})
    except ValidationError as err:
        raise ValueError(f"device config {label}: {describe(err, DeviceConfig)}") from None

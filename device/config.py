"""The device configuration: which scene is under the device, which backend drives each device,
and every model parameter, from one YAML file (presets in `device/presets/`).

A backend is chosen per device by name (`backend: mock` or `backend: replay`), so a run moves
from the simulator to recorded data, or to a real driver registered in `device.backends`, by
configuration alone. Parameters marked ASSUMPTION in the preset files are not in the stored
sources; the others cite research/sensors.md or the papers.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationError, model_validator

from scenes.errors import describe
from scenes.fields import POSITION_LIMIT_MM, check_position, interval

from .faults import ARM_OFFSET_LIMIT_MM
from .hal import AXES

__all__ = [
    "AxisSettings", "CameraSettings", "DeviceConfig", "LedSettings", "LocalisationSettings", "PolarizerSettings",
    "PRESET_DIR", "ProcedureSettings", "RobotSettings", "StereoSettings", "SwirSettings", "SwirTofSettings",
    "TofSettings", "WatchdogSettings", "available_presets", "config_from_data", "load_config",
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


#: Image estimator of a mock camera's renders (`render.estimators`): `kernel` (Monte Carlo tables of
#: the skin, budgets from the scene's `render.kernel`; `spp` = sub-pixel samples) or `reference`
#: (the brute-force walk; `spp` = paths per pixel).
_Estimator = Literal["kernel", "reference"]


class CameraSettings(_Model):
    """An area camera of the device (mock backend): the ROI read out, rendering and timing."""

    backend: str = "mock"
    #: Sensor window (x0, y0, width, height) px read out (None: full sensor).
    roi_px: tuple[_RoiOffset, _RoiOffset, _RoiSize, _RoiSize] | None = None
    estimator: _Estimator = "kernel"
    spp: Annotated[int, interval(2, 1 << 20)] = 4
    render_seed: Annotated[int, interval(0, 2**31 - 1)] = 0
    exposure_s: Annotated[float, interval(0, 10, "s", lo_open=True)] | None = None
    gain: Annotated[float, interval(0, 100, lo_open=True)] = 1.0
    #: Row readout time (MT9V022: (752 + 94 blanking columns) / 26.6 MHz = 31.8 µs, research/sensors.md §3).
    line_time_s: _Seconds = 31.8e-6
    #: Vertical blanking rows (ASSUMPTION: 45 rows give the 60 fps full-frame rate).
    vblank_rows: Annotated[int, interval(0, 10000)] = 45
    #: Link bandwidth (FireWire 400: 50 MB/s), bytes per second; 2 bytes per pixel.
    link_bytes_per_s: _BytesPerS = 50e6


class StereoSettings(CameraSettings):
    """The NIR stereo pair: the scene's pair, the ROI both cameras read out, rendering and timing."""

    pair: str = "stereo"
    #: Folder of a recorded dataset (replay backend), relative to the config file.
    dataset: str | None = None


class SwirSettings(CameraSettings):
    """Paper 1's SWIR camera: the scene's camera, the render resolution, rendering and timing."""

    camera: str = "swir"
    #: Pixels rendered as a fraction of the sensor's along each side (1: every sensor pixel); the
    #: frames have the rendered size (as a binned read-out), the timing and the optics are the sensor's.
    scale: Annotated[float, interval(0, 1, lo_open=True)] = 1.0


class TofSettings(_Model):
    """The AMCW time-of-flight camera (paper 1's SR4000): the scene's TOF camera, rendering and timing.
    Integration time and modulation frequency default to the scene camera's `exposure_s` and the
    sensor file's frequency."""

    backend: str = "mock"
    camera: str = "tof"
    estimator: _Estimator = "kernel"
    spp: Annotated[int, interval(2, 1 << 20)] = 4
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


class SwirTofSettings(_Model):
    """Paper 1's two cameras (SWIR + TOF) on one software trigger, with their stored registration
    and, for the mock, the control-point calibration sequence it can be re-made from."""

    backend: str = "mock"
    swir: SwirSettings = SwirSettings()
    tof: TofSettings = TofSettings()
    #: Stored SWIR-TOF registration (JSON written by `veinbench device calibrate`), relative to the
    #: config file (None: the rig has none stored and must run its calibration sequence).
    calibration_file: str | None = None
    #: Folder of a recording (replay backend), relative to the config file.
    dataset: str | None = None
    #: Control-point pairs a calibration sequence picks (paper 1: 5 in each of 20 scenes).
    calibration_pairs: Annotated[int, interval(4, 10000)] = 100
    #: Hand-picking error of a control point, full-resolution px (ASSUMPTION, as benchmark/papers/paper1.py).
    picking_sigma_px: Annotated[float, interval(0, 10, "px")] = 0.5
    #: Error of a control point's measured 3-D position, mm (ASSUMPTION: a ruler on the skin).
    point_sigma_mm: Annotated[float, interval(0, 10, "mm")] = 0.5
    #: Simulated time one calibration sequence takes (ASSUMPTION: the operator picks the points), s.
    calibration_s: _Seconds = 5.0


class LocalisationSettings(_Model):
    """Paper 1's vein localisation procedure (Fernández & Armada 2017 unless marked): segment the
    SWIR frame, register it to the TOF frame and report vein points in 3-D."""

    #: Segmentation (either paper-1 pipeline) and its parameters (pixel lengths at the SWIR render scale).
    detector: Literal["fernandez2017_kmeans", "fernandez2017_max_curvature"] = "fernandez2017_kmeans"
    detector_params: dict[str, Any] = {}
    #: `stored`: the rig's stored registration; `sequence`: re-made from control points at the start.
    calibration: Literal["stored", "sequence"] = "stored"
    #: ε of paper 1's eq. (4): RANSAC inlier threshold, full-resolution SWIR px.
    ransac_threshold_px: Annotated[float, interval(0, 50, "px", lo_open=True)] = 6.0
    #: Largest misalignment of the limb's silhouette in the two registered views (full-resolution
    #: SWIR px) taken as the registration in force; above it the calibration is stale (ASSUMPTION).
    registration_tolerance_px: Annotated[float, interval(0, 200, "px", lo_open=True)] = 12.0
    #: Re-make a stale registration from the calibration sequence (else abort).
    recalibrate: bool = True
    #: SWIR exposure before auto-exposure (the preset camera's), s.
    initial_exposure_s: Annotated[float, interval(0, 10, "s", lo_open=True)] = 1.2e-4
    exposure_percentile: Annotated[float, interval(50, 100)] = 99.0
    exposure_target: Annotated[float, interval(0, 1, lo_open=True)] = 0.6
    #: Largest fraction of saturated SWIR pixels in a usable frame (ASSUMPTION).
    saturation_limit: Annotated[float, interval(0, 1)] = 0.01
    #: A SWIR frame whose exposure percentile is below this fraction of full scale is dark (LEDs off).
    dark_level: Annotated[float, interval(0, 1)] = 0.05
    #: TOF integration before auto-exposure (paper 1's benchmark: 1.3 ms), s.
    initial_integration_s: Annotated[float, interval(0, 1, "s", lo_open=True)] = 1.3e-3
    #: Largest fraction of limb pixels with a saturated TOF tap in a usable frame (ASSUMPTION).
    tof_saturation_limit: Annotated[float, interval(0, 1)] = 0.02
    #: Largest time between the SWIR and TOF triggers of one pair (ASSUMPTION: the hand moves < 0.1 mm), s.
    sync_tolerance_s: Annotated[float, interval(0, 10, "s", lo_open=True)] = 0.02
    #: Largest shift of the hand between the two SWIR frames bracketing a pair (render px).
    motion_limit_px: Annotated[float, interval(0, 100, "px", lo_open=True)] = 0.5
    #: Synchronised pairs averaged into one map (the SR4000's distance noise is ~9 mm per frame at
    #: 1.3 ms on skin at 400 mm: four pairs and a 3x3 median bring it to ~3 mm).
    pairs: Annotated[int, interval(2, 64)] = 4
    #: TOF pixels below this confidence give no point.
    min_confidence: Annotated[float, interval(0, 1)] = 0.2
    #: A TOF pixel near a jump of the (averaged, 5x5 median filtered) distance above this over
    #: 5x5 px is at the limb's edge, where pixels mix limb and table (flying pixels), mm.
    flying_pixel_mm: Annotated[float, interval(0, 1000, "mm", lo_open=True)] = 10.0
    #: Vein centreline points are reported every this many SWIR render px.
    point_step_px: Annotated[int, interval(1, 100)] = 3
    #: Subtract the calibration's skin offset from the TOF distances (the subsurface delay on skin).
    skin_offset: bool = True
    grab_timeout_s: _Seconds = 0.2
    #: How long a lost device or a missing or bad frame may last before the procedure aborts (s).
    recovery_limit_s: _Seconds = 1.0
    cycle_s: _Seconds = 0.1
    #: Image processing time (segmentation and registration), simulated s (ASSUMPTION).
    processing_s: Annotated[float, interval(0, 10, "s")] = 0.2
    time_limit_s: _Seconds = 30.0
    #: Control points per scene scored in Table 2's form (paper 1: ten measured points).
    control_points: Annotated[int, interval(1, 1000)] = 10

    @model_validator(mode="after")
    def _known_params(self) -> LocalisationSettings:
        from detectors.registry import method, validate_params

        try:
            validate_params(method(self.detector), dict(self.detector_params))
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
    #: Paper 2's stereo pair (None: the device has none).
    stereo: StereoSettings | None = StereoSettings()
    leds: LedSettings = LedSettings()
    polarizer: PolarizerSettings | None = PolarizerSettings()
    #: Paper 2's needle robot (None: the device has none, as paper 1's).
    robot: RobotSettings | None = None
    watchdog: WatchdogSettings = WatchdogSettings()
    #: Optional TOF camera (None: the device has none).
    tof: TofSettings | None = None
    #: Paper 1's SWIR + TOF rig (None: the device has none).
    swir_tof: SwirTofSettings | None = None
    procedure: ProcedureSettings = ProcedureSettings()
    #: Paper 1's localisation procedure: present, `veinbench device run` localises veins with the
    #: `swir_tof` rig; absent, it runs paper 2's venipuncture with `stereo` and `robot`.
    localisation: LocalisationSettings | None = None
    #: Arm displacements (device frame, mm) that random fault campaigns use (renders are cached for them).
    campaign_arm_offsets_mm: list[_ArmOffset] = []
    #: Folder the config was read from (resolves relative paths); not part of the file.
    base_dir: str = "."

    @model_validator(mode="after")
    def _one_system(self) -> DeviceConfig:
        if self.localisation is not None:
            if self.swir_tof is None:
                raise ValueError("swir_tof: the localisation procedure needs the SWIR + TOF rig section")
            if self.robot is not None:
                raise ValueError("robot: the localisation device has no needle robot; leave the section out")
        else:
            if self.robot is None:
                raise ValueError("robot: the venipuncture procedure needs the robot section (or give `localisation:`)")
            if self.stereo is None or self.polarizer is None:
                raise ValueError("stereo: the venipuncture procedure needs the stereo and polarizer sections")
        return self

    @property
    def system(self) -> str:
        """`localisation` (paper 1's rig) or `venipuncture` (paper 2's)."""
        return "localisation" if self.localisation is not None else "venipuncture"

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

"""The hardware design space, its parts catalogue, and one `Design` (a point in it).

A design space is a YAML mapping (shipped: `benchmark/design/spaces/`); every field is checked and
a bad one fails with one line naming it:
- `population`: a shipped population name or a path (`benchmark.design.population`);
- `leds`, `cameras`: part names from `parts/leds.yaml` and `parts/cameras.yaml`;
- `arrays`: `count: [lo, hi]` arrays on a ring, `diodes_per_array`, `pitch_mm`;
- continuous ranges `[lo, hi]`: `ring_radius_mm`, `height_mm` (above the skin), `tilt_deg` (each
  array's optical axis from straight down, towards the ring's centre), `drive` (fraction of the
  part's highest continuous radiant intensity), `diffuser_deg` (0 = none), `polarizer_deg` (camera
  polariser against the LEDs', 90 = crossed); `polarizer_modes`: `polarised` and/or `none`;
- `camera_height_mm`, `filter_fwhm_nm` (a bandpass centred on the LED's peak);
- `limits`: `total_power_mW` (optical, all diodes), `iec62471_exempt` (the exempt group's
  infrared eye limit E_IR <= 100 W/m² for 780-3000 nm at t > 1000 s, IEC 62471:2006 Table 6.1,
  applied to the irradiance at the skin as a conservative proxy), `frame_rate_hz` (the exposure
  fits one frame period; the camera must reach that rate);
- `objective`: `cnr_threshold` (Rose criterion on the vein's square footprint, default 5),
  `field_mm` [width, height] and `field_points` [nx, ny] of vein positions under the camera;
- `optimiser`: `method` (cmaes or gradient), `evaluations`, `seed`.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml

__all__ = ["LedPart", "CameraPart", "Design", "DesignSpace", "load_space", "led_parts", "camera_parts",
           "IEC62471_EXEMPT_IR_W_M2", "CONTINUOUS", "paper2_design"]

HERE = Path(__file__).parent
#: IEC 62471:2006 Table 6.1, exempt group, infrared radiation hazard for the eye (780-3000 nm,
#: t > 1000 s): E_IR <= 100 W/m².
IEC62471_EXEMPT_IR_W_M2 = 100.0
#: Continuous design variables (field, unit) in the order the optimisers see them.
CONTINUOUS = (("ring_radius_mm", "mm"), ("height_mm", "mm"), ("tilt_deg", "deg"), ("drive", ""),
              ("diffuser_deg", "deg"), ("polarizer_deg", "deg"), ("arrays", ""))
_BOUNDS = {"ring_radius_mm": (5.0, 500.0), "height_mm": (5.0, 1000.0), "tilt_deg": (0.0, 89.0), "drive": (0.001, 1.0),
           "diffuser_deg": (0.0, 120.0), "polarizer_deg": (0.0, 90.0)}


@dataclass(frozen=True)
class LedPart:
    """One LED part of the catalogue (nm, mW/sr, deg, mA, V); `assumed` lists unsourced fields."""

    name: str
    description: str
    peak_nm: float
    fwhm_nm: float
    radiant_intensity_mW_sr: float
    half_angle_deg: float
    current_mA: float
    forward_voltage_V: float
    assumed: tuple[str, ...]


@dataclass(frozen=True)
class CameraPart:
    """A camera: a shipped sensor model and its highest full-resolution frame rate (Hz)."""

    name: str
    sensor: str
    max_frame_rate_hz: float


@lru_cache(maxsize=None)
def led_parts() -> dict[str, LedPart]:
    """The LED catalogue (`parts/leds.yaml`)."""
    data = yaml.safe_load((HERE / "parts" / "leds.yaml").read_text())
    return {name: LedPart(name=name, **{**fields, "assumed": tuple(fields.get("assumed", ()))})
            for name, fields in data.items()}


@lru_cache(maxsize=None)
def camera_parts() -> dict[str, CameraPart]:
    """The camera catalogue (`parts/cameras.yaml`)."""
    data = yaml.safe_load((HERE / "parts" / "cameras.yaml").read_text())
    return {name: CameraPart(name=name, **fields) for name, fields in data.items()}


@dataclass(frozen=True)
class Design:
    """One hardware design. Lengths mm, angles deg; `drive` is the fraction of the LED part's
    highest continuous radiant intensity; `diffuser_deg` 0 = no diffuser; `polarised` False = no
    polarisers at all (then `polarizer_deg` is ignored); the filter is a bandpass (nm)."""

    led: str
    camera: str
    arrays: int
    diodes_per_array: int
    pitch_mm: float
    ring_radius_mm: float
    height_mm: float
    tilt_deg: float
    drive: float
    diffuser_deg: float
    polarised: bool
    polarizer_deg: float
    camera_height_mm: float
    filter_cwl_nm: float
    filter_fwhm_nm: float

    @property
    def part(self) -> LedPart:
        return led_parts()[self.led]

    @property
    def diodes(self) -> int:
        return self.arrays * self.diodes_per_array

    def intensity_mW_sr(self) -> float:
        """On-axis radiant intensity of one diode before any diffuser (mW/sr)."""
        return self.drive * self.part.radiant_intensity_mW_sr

    def total_power_mW(self) -> float:
        """Optical power of all diodes (mW): N · I0 · 2π/(m + 1) for the cos^m beam."""
        m = math.log(0.5) / math.log(math.cos(math.radians(self.part.half_angle_deg)))
        return self.diodes * self.intensity_mW_sr() * 2 * math.pi / (m + 1)

    def electrical_power_mW(self) -> float:
        """Forward voltage × drive current of all diodes (mW; current taken linear in intensity)."""
        return self.diodes * self.drive * self.part.current_mA * self.part.forward_voltage_V

    def record(self) -> dict[str, Any]:
        """JSON-ready fields, rounded."""
        out = dataclasses.asdict(self)
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in out.items()}


def paper2_design(camera_height_mm: float = 249.0) -> Design:
    """Paper 2's rig as the chen2013-forearm-acf preset models it: 12 arrays of 6 SMC940 diodes at
    5 mm pitch, 120 mm from the aim point at 45 deg (ring radius = height = 84.85 mm, aimed at the
    centre), 20 mW/sr, 40 deg diffusers, crossed polarisers, Firefly MV behind an 850-1060 nm filter."""
    r = 120.0 * math.sin(math.radians(45.0))
    return Design(led="smc940", camera="firefly_mv", arrays=12, diodes_per_array=6, pitch_mm=5.0, ring_radius_mm=r,
                  height_mm=r, tilt_deg=45.0, drive=1.0, diffuser_deg=40.0, polarised=True, polarizer_deg=90.0,
                  camera_height_mm=camera_height_mm, filter_cwl_nm=955.0, filter_fwhm_nm=210.0)


@dataclass(frozen=True)
class DesignSpace:
    """A validated design space (see the module docstring)."""

    name: str
    population: str
    leds: tuple[str, ...]
    cameras: tuple[str, ...]
    ranges: dict[str, tuple[float, float]]
    arrays: tuple[int, int]
    diodes_per_array: int
    pitch_mm: float
    polarizer_modes: tuple[str, ...]
    camera_height_mm: float
    filter_fwhm_nm: float
    total_power_mW: float
    iec62471_exempt: bool
    frame_rate_hz: float
    cnr_threshold: float
    field_mm: tuple[float, float]
    field_points: tuple[int, int]
    method: str
    evaluations: int
    seed: int

    def discrete_choices(self) -> list[tuple[str, str, bool]]:
        """Every (LED part, camera, polarised) combination the optimiser searches separately."""
        return [(led, cam, mode == "polarised") for led in self.leds for cam in self.cameras
                for mode in self.polarizer_modes]

    def design(self, led: str, camera: str, polarised: bool, values: dict[str, float]) -> Design:
        """The design at continuous `values` (clipped into the ranges; `arrays` rounded)."""
        clipped = {k: min(max(float(values[k]), lo), hi) for k, (lo, hi) in self.ranges.items()}
        clipped["polarizer_deg"] = float(round(clipped["polarizer_deg"]))  # a mount with 1 deg detents
        arrays = int(round(min(max(values.get("arrays", self.arrays[0]), self.arrays[0]), self.arrays[1])))
        return Design(led=led, camera=camera, arrays=arrays, diodes_per_array=self.diodes_per_array,
                      pitch_mm=self.pitch_mm, polarised=polarised, camera_height_mm=self.camera_height_mm,
                      filter_cwl_nm=led_parts()[led].peak_nm, filter_fwhm_nm=self.filter_fwhm_nm, **clipped)


def _range(data: dict, key: str) -> tuple[float, float]:
    lo_ok, hi_ok = _BOUNDS[key]
    value = data.get(key)
    if not (isinstance(value, (list, tuple)) and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise ValueError(f"{key}: must be a range [lo, hi] inside [{lo_ok:g}, {hi_ok:g}], got {value!r}")
    lo, hi = float(value[0]), float(value[1])
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo_ok <= lo <= hi <= hi_ok:
        raise ValueError(f"{key}: the range [{value[0]}, {value[1]}] is empty or leaves [{lo_ok:g}, {hi_ok:g}]")
    return lo, hi


def _names(data: dict, key: str, catalogue: dict) -> tuple[str, ...]:
    value = data.get(key)
    if not (isinstance(value, list) and value and all(isinstance(v, str) for v in value)):
        raise ValueError(f"{key}: must be a non-empty list of part names from {sorted(catalogue)}, got {value!r}")
    unknown = [v for v in value if v not in catalogue]
    if unknown:
        raise ValueError(f"{key}: unknown part {unknown[0]!r}; the catalogue has {sorted(catalogue)}")
    if len(set(value)) != len(value):
        raise ValueError(f"{key}: a part is listed twice in {value!r}")
    return tuple(value)


def _scalar(data: dict, key: str, lo: float, hi: float, default: Any = None, integer: bool = False,
            where: str = "") -> float:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi \
            or (integer and value != int(value)):
        kind = "an integer" if integer else "a number"
        raise ValueError(f"{where}{key}: must be {kind} in [{lo:g}, {hi:g}], got {value!r}")
    return int(value) if integer else float(value)


def _section(data: dict, key: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"{key}: must be a mapping, got {value!r}")
    return value


def load_space(name_or_path: str | Path, overrides: dict[str, Any] | None = None) -> DesignSpace:
    """A design space from a shipped name (`spaces/<name>.yaml`) or a path; `overrides` replace
    top-level fields. Raises ValueError naming the first bad field."""
    path = Path(name_or_path)
    if not path.suffix:
        path = HERE / "spaces" / f"{name_or_path}.yaml"
    if not path.is_file():
        shipped = sorted(p.stem for p in (HERE / "spaces").glob("*.yaml"))
        raise ValueError(f"space: unknown design space {str(name_or_path)!r}; shipped: {shipped} or a path")
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        raise ValueError(f"space: {path.name} must be a mapping")
    return space_from_mapping({**data, **(overrides or {})})


def space_from_mapping(data: dict[str, Any]) -> DesignSpace:
    """A design space from a mapping (the YAML's content); ValueError names the first bad field."""
    known = {"name", "population", "leds", "cameras", "arrays", "polarizer_modes", "camera_height_mm", "filter_fwhm_nm",
             "limits", "objective", "optimiser", *_BOUNDS}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"{unknown[0]}: unknown field; allowed: {sorted(known)}")
    leds = _names(data, "leds", led_parts())
    cameras = _names(data, "cameras", camera_parts())
    ranges = {key: _range(data, key) for key in _BOUNDS}
    arrays = _section(data, "arrays")
    count = arrays.get("count")
    if not (isinstance(count, list) and len(count) == 2 and all(isinstance(c, int) and not isinstance(c, bool)
                                                                 for c in count) and 1 <= count[0] <= count[1] <= 64):
        raise ValueError(f"arrays.count: must be an integer range [lo, hi] inside [1, 64], got {count!r}")
    per = _scalar(arrays, "diodes_per_array", 1, 64, 6, integer=True, where="arrays.")
    pitch = _scalar(arrays, "pitch_mm", 0.5, 50.0, 5.0, where="arrays.")
    modes = data.get("polarizer_modes", ["polarised"])
    if not (isinstance(modes, list) and modes and set(modes) <= {"polarised", "none"} and len(set(modes)) == len(modes)):
        raise ValueError(f"polarizer_modes: must be a non-empty list of 'polarised' and/or 'none', got {modes!r}")
    limits = _section(data, "limits")
    objective = _section(data, "objective")
    optimiser = _section(data, "optimiser")
    frame_rate = _scalar(limits, "frame_rate_hz", 0.1, 10_000.0, 30.0, where="limits.")
    slow = [c for c in cameras if camera_parts()[c].max_frame_rate_hz < frame_rate]
    if slow:
        raise ValueError(f"limits.frame_rate_hz: {frame_rate:g} Hz is above what camera {slow[0]!r} reaches "
                         f"({camera_parts()[slow[0]].max_frame_rate_hz:g} Hz); lower it or drop the camera")
    power = _scalar(limits, "total_power_mW", 0.001, 1e6, 5000.0, where="limits.")
    exempt = limits.get("iec62471_exempt", True)
    if not isinstance(exempt, bool):
        raise ValueError(f"limits.iec62471_exempt: must be true or false, got {exempt!r}")
    space = DesignSpace(
        name=str(data.get("name", "design")), population=str(data.get("population", "paper2")), leds=leds,
        cameras=cameras, ranges=ranges, arrays=(count[0], count[1]), diodes_per_array=per, pitch_mm=pitch,
        polarizer_modes=tuple(modes), camera_height_mm=_scalar(data, "camera_height_mm", 20.0, 2000.0, 250.0),
        filter_fwhm_nm=_scalar(data, "filter_fwhm_nm", 1.0, 500.0, 50.0), total_power_mW=power,
        iec62471_exempt=exempt, frame_rate_hz=frame_rate,
        cnr_threshold=_scalar(objective, "cnr_threshold", 0.1, 100.0, 5.0, where="objective."),
        field_mm=tuple(_field_pair(objective, "field_mm", float, 1.0, 300.0, [60.0, 40.0])),
        field_points=tuple(_field_pair(objective, "field_points", int, 1, 51, [7, 5])),
        method=_method(optimiser), evaluations=_scalar(optimiser, "evaluations", 4, 100_000, 200, integer=True, where="optimiser."),
        seed=_scalar(optimiser, "seed", 0, 2**31, 0, integer=True, where="optimiser."))
    cheapest = min(space.design(led, cam, pol, {k: lo for k, (lo, _) in ranges.items()} | {"arrays": count[0]}
                                ).total_power_mW() for led, cam, pol in space.discrete_choices())
    if cheapest > power:
        raise ValueError(f"limits.total_power_mW: {power:g} mW is below the least any design in the space emits "
                         f"({cheapest:.3g} mW at the lowest drive and array count); the constraints contradict the ranges")
    return space


def _field_pair(data: dict, key: str, kind: type, lo: float, hi: float, default: list) -> list:
    value = data.get(key, default)
    if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                                and lo <= v <= hi and (kind is float or v == int(v))
                                                                for v in value)):
        raise ValueError(f"objective.{key}: must be two {'integers' if kind is int else 'numbers'} in [{lo:g}, {hi:g}], "
                         f"got {value!r}")
    return [kind(v) for v in value]


def _method(data: dict) -> str:
    method = data.get("method", "cmaes")
    if method not in ("cmaes", "gradient"):
        raise ValueError(f"optimiser.method: must be 'cmaes' or 'gradient', got {method!r}")
    return method

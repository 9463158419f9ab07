"""The study scene: one straight vein along y under a strip camera, lit by two LED bars across it.

World frame (mm, z up out of the skin): the vein runs along y through x = 0 at `depth_mm` (its
centre) below the skin; the camera looks straight down at the origin from `camera_height_mm` and
sees `width_px` x `height_px` pixels of `pixel_mm` each on the skin. Two LED bars (`leds_per_bar`
diodes spread `bar_length_mm` along y) sit on either side of the vein in the x-z plane, their centres
`led_distance_mm` from the origin at `led_angle_deg` from the skin normal, every diode aimed at the
origin, with a diffuser and a polariser at 0 deg; the camera's polariser is at `polarizer_deg`
(90 = crossed) and its bandpass filter is centred on the LED band.

Site: `planar` (a flat `patch_mm` square; the vein spans it but 1 mm at each end) or
`forearm` (a cylinder of `forearm_radius_mm` and length `patch_mm`, where LEDs may stand at or beyond
90 deg from the normal at the apex, as paper 2's 0-135 deg angle levels need). Design choices, not measurements: the thin
forearm dermis (0.9 mm, so a 2 mm-deep vein of 0.75 mm radius lies in the fat as the scenes package
requires) and the bar layout.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np

import scenes
from render.sensors import StereoPair, load_sensor
from scenes.settings import KernelSettings

from .parameters import StudySetting

__all__ = ["StudyRig", "STUDY_KERNEL", "study_scene", "without_veins", "choose_sensor", "sensor_qe", "AUTO_SENSORS", "INGAAS_PROBE_NM"]

#: Shipped camera models `choose_sensor` picks from: paper 2's silicon NIR camera and paper 1's
#: InGaAs SWIR camera.
AUTO_SENSORS = ("firefly_mv_stereo", "goldeye_p032")
#: The kernel estimator's table budgets for studies: the IC's error comes from the vein's shadow
#: profile (measured at 940 and 1700 nm, Fitzpatrick VI: 8,000 photons per bin give IC ± 0.0014 and
#: ± 0.0032, 32,000 give ± 0.0008 and ± 0.0014; 4x the kernel photons change neither; at the band
#: sweep's two largest bars, 1690 nm VI and 1260 nm II, 32,000 gave ± 0.0011–0.0019 over two seeds
#: and 48,000 ± 0.0005–0.0009), so three times the default profile budget and a fifth of the
#: default kernel photons.
STUDY_KERNEL = KernelSettings(kernel_photons=400_000, profile_photons_per_bin=48_000)
#: A camera that responds here (beyond silicon's ~1100 nm cut-off) is labelled `swir`, else `nir`.
INGAAS_PROBE_NM = 1300.0


@dataclass(frozen=True)
class StudyRig:
    """What stays fixed during a study: site, camera, LED hardware, sensor, exposure, sampling.

    `sensor`: a shipped sensor name, or `auto` (per band, the one of `AUTO_SENSORS` with the higher
    quantum efficiency). `exposure_s`: seconds, or None for auto-exposure (see `evaluate`).
    `reference`: how the contrast's background Ib is found (`benchmark.studies.contrast`): the mean of
    the skin 3 vein radii away, or a `twin` render without the vein (with the kernel estimator
    from the same tables, so it costs little). `estimator`: the image estimator
    (`render.estimators`); `spp`: its samples per pixel (None: the estimator's default, the scene's
    64 paths for the reference walk, `kernel.sub_samples` for the kernel); `kernel`: the kernel's
    table budgets (`STUDY_KERNEL`: IC standard errors <= 0.002 from 470 to 1700 nm, measured by the
    band sweep in results/studies/README.md)."""

    site: Literal["planar", "forearm"] = "planar"
    reference: Literal["background", "twin"] = "background"
    forearm_radius_mm: float = 40.0
    patch_mm: float = 100.0
    width_px: int = 96
    height_px: int = 32
    pixel_mm: float = 0.25
    camera_height_mm: float = 250.0
    sensor: str = "auto"
    exposure_s: float | None = None
    filter_fwhm_nm: float = 50.0
    led_fwhm_nm: float = 40.0
    led_half_angle_deg: float = 55.0
    diffuser_deg: float | None = 40.0
    leds_per_bar: int = 6
    bar_length_mm: float = 25.0
    dermis_mm: float = 0.9
    estimator: Literal["kernel", "reference"] = "kernel"
    spp: int | None = None
    kernel: KernelSettings = STUDY_KERNEL
    similarity: bool = True

    def __post_init__(self) -> None:
        if self.site not in ("planar", "forearm"):
            raise ValueError(f"site: must be 'planar' or 'forearm', got {self.site!r}")
        if self.reference not in ("background", "twin"):
            raise ValueError(f"reference: must be 'background' or 'twin', got {self.reference!r}")
        if self.estimator not in ("kernel", "reference"):
            raise ValueError(f"estimator: must be 'kernel' or 'reference', got {self.estimator!r}")
        low = 1 if self.estimator == "kernel" else 2
        if self.spp is not None and not (isinstance(self.spp, int) and low <= self.spp <= 1 << 20):
            raise ValueError(f"spp: must be None or an integer in [{low}, {1 << 20}] for the {self.estimator} "
                             f"estimator, got {self.spp!r}")
        if self.exposure_s is not None and not 0 < self.exposure_s <= 10:
            raise ValueError(f"exposure_s: must be in (0, 10] s or None (auto), got {self.exposure_s!r}")
        if not 0 < self.pixel_mm <= 10:
            raise ValueError(f"pixel_mm: must be in (0, 10] mm, got {self.pixel_mm!r}")
        if self.sensor != "auto":
            _imaging_sensor(self.sensor)

    def record(self) -> dict:
        """JSON-ready fields (the kernel budgets as a dict)."""
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        return {**fields, "kernel": self.kernel.model_dump()}


@lru_cache(maxsize=None)
def _imaging_sensor(name: str):
    sensor = load_sensor(name)
    if isinstance(sensor, StereoPair):
        sensor = sensor.left
    if getattr(sensor, "kind", None) != "camera":
        raise ValueError(f"sensor: {name!r} is not an imaging camera (a TOF file); use one of {list(AUTO_SENSORS)}")
    return sensor


def sensor_qe(name: str, band_nm: float) -> float:
    """Quantum efficiency of the shipped sensor `name` at `band_nm`."""
    return float(_imaging_sensor(name).emva.qe(np.asarray([band_nm]))[0])


def choose_sensor(band_nm: float, rig_sensor: str = "auto") -> str:
    """The sensor imaging `band_nm`: `rig_sensor` itself, or for `auto` the one of `AUTO_SENSORS` with
    the highest quantum efficiency there (ValueError when none responds)."""
    if rig_sensor != "auto":
        return rig_sensor
    qe = {name: sensor_qe(name, band_nm) for name in AUTO_SENSORS}
    best = max(qe, key=qe.get)
    if qe[best] <= 0:
        raise ValueError(f"band: no shipped camera ({', '.join(AUTO_SENSORS)}) responds at {band_nm:g} nm")
    return best


def _bars(setting: StudySetting, rig: StudyRig) -> list[dict]:
    theta = math.radians(setting.led_angle_deg)
    half = rig.bar_length_mm / 2
    leds = []
    for name, side in (("bar_minus_x", -1.0), ("bar_plus_x", 1.0)):
        cx = side * setting.led_distance_mm * math.sin(theta)
        cz = setting.led_distance_mm * math.cos(theta)
        leds.append({
            "name": name,
            "line": {"start_mm": [cx, -half, cz], "end_mm": [cx, half, cz], "count": rig.leds_per_bar},
            "aim_point_mm": [0.0, 0.0, 0.0], "peak_nm": setting.band_nm, "fwhm_nm": rig.led_fwhm_nm,
            "radiant_intensity_mW_sr": setting.led_power_mW_sr, "half_angle_deg": rig.led_half_angle_deg,
            "diffuser_deg": rig.diffuser_deg, "polarizer_deg": 0.0,
        })
    return leds


def study_scene(setting: StudySetting, rig: StudyRig = StudyRig(), sensor: str | None = None) -> scenes.Scene:
    """The validated study scene for one setting (see the module docstring); `sensor` overrides the
    rig's choice for this band. Raises ValueError naming the setting when the scene is invalid (e.g. a
    vein crossing a layer boundary, or an LED inside the limb)."""
    name = sensor or choose_sensor(setting.band_nm, rig.sensor)
    focal_px = rig.camera_height_mm / rig.pixel_mm
    camera = {
        "name": "study", "kind": "swir" if sensor_qe(name, INGAAS_PROBE_NM) > 0 else "nir",
        "width_px": rig.width_px, "height_px": rig.height_px, "fx": focal_px, "fy": focal_px,
        "cx": (rig.width_px - 1) / 2, "cy": (rig.height_px - 1) / 2, "sensor": name,
        # auto-exposure (None) is chosen after rendering; the camera holds the sensor's longest meanwhile
        "exposure_s": rig.exposure_s or _imaging_sensor(name).emva.exposure_max_s,
        "filter": {"cwl_nm": setting.band_nm, "fwhm_nm": rig.filter_fwhm_nm},
        "polarizer_deg": setting.polarizer_deg % 180.0,
        "position_mm": [0.0, 0.0, rig.camera_height_mm], "look_at_mm": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
    }
    if rig.site == "planar":
        site = {"kind": "planar", "region": "forearm_anterior", "size_mm": [rig.patch_mm, rig.patch_mm]}
    else:
        site = {"kind": "forearm", "region": "forearm_anterior", "radius_mm": rig.forearm_radius_mm,
                "length_mm": rig.patch_mm}
    end = rig.patch_mm / 2 - 1.0  # the vein stops 1 mm short of the site's ends
    data = {
        "name": "study", "description": "benchmark.studies: one straight vein under a strip camera",
        "site": site,
        "demographics": {"fitzpatrick": setting.fitzpatrick, "bmi": setting.bmi},
        "layers": {"dermis": {"thickness_mm": rig.dermis_mm}},
        "veins": [{"name": "vein", "points": [[0.0, -end, setting.depth_mm], [0.0, end, setting.depth_mm]],
                   "radius_mm": setting.radius_mm}],
        "leds": _bars(setting, rig), "cameras": [camera],
        "render": _render_settings(setting, rig),
    }
    try:
        return scenes.Scene.from_data(data)
    except ValueError as err:
        raise ValueError(f"setting {setting.record()}: {err}") from None


def _render_settings(setting: StudySetting, rig: StudyRig) -> dict:
    """The scene's render block: the rig's estimator, with `spp` as the kernel's sub-pixel samples
    or the reference's paths per pixel."""
    kernel = rig.kernel.model_dump()
    render = {"bands_nm": [setting.band_nm], "estimator": rig.estimator, "kernel": kernel, "interface": "fast",
              "similarity": rig.similarity}
    if rig.spp is not None:
        if rig.estimator == "kernel":
            kernel["sub_samples"] = rig.spp
        else:
            render["spp"] = rig.spp
    return render


def without_veins(scene: scenes.Scene) -> scenes.Scene:
    """The same scene with no vein (the `twin` reference for the contrast)."""
    data = scene.model_dump()
    data["veins"] = []
    return scenes.Scene.from_data(data)

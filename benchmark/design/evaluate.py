"""Score a design on a population from the members' tables: the fraction of veins visible at the
sensor, and the constraints (total LED power, IEC 62471 exempt-group irradiance, frame rate).

Per design only the light changes, so only closed-form next-event terms are re-evaluated (the
project's own `SkinSurface`, Dr.Jit): at each field point p (a vein position under the camera)
the Fresnel-weighted LED irradiance E (`fresnel_irradiance`) at p and on the kernel's annuli
around it (`N_ANGLES` points per annulus: two area-weighted Gauss-Legendre radii, eight angles
each), the camera factor A(p) (`camera_factor`: T_air and the polarisers' depolarised factor)
and the glare G(p) (`glare`, Malus's law in Stokes form, every diode). Then per member m and vein v
(`benchmark.design.tables`):

    L_b(m, p) = A(p)·[Σ_j w_mj Ē_j(p) + beyond_m E(p)] + G(p),  L_v = A·[...]·S_mv + G

in W m⁻² sr⁻¹, and through the camera (`render.sensors`: LED spectrum × filter × QE quadrature,
f-number, pixel area, cos⁴ fall-off) electrons e = κ(p)·L·t. The exposure t is the member's
auto-exposure: the brightest field point at `AUTO_EXPOSURE_FILL` of the full well
(`benchmark.studies.evaluate`), within the sensor's range and one frame period (1/frame_rate).
Noise (EMVA 1288, e⁻): σ² = e_b + μ_dark t + σ_read² + σ_q²/(K g)², the temporal noise of
`benchmark.studies.contrast`, plus the fixed-pattern terms (PRNU e_b)² + DSNU², which a single
frame cannot average away. A vein is visible at p when its contrast-to-noise over its square
footprint (Rose's model: n = (2r/pixel)² pixels) reaches the threshold:
CNR = (e_b − e_v) √n / σ ≥ `cnr_threshold` (Rose 1948: k ≈ 5).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from benchmark.studies.evaluate import AUTO_EXPOSURE_FILL
from render.backend import dr, mi
from render.sensors import StereoPair, load_sensor
from render.sensors.emva import QUANTISATION_VARIANCE_DN2
from render.sensors.quadrature import band_weights_integrand
from render.sensors.spectra import LedSpectrum

from . import rig
from .population import Population
from .space import IEC62471_EXEMPT_IR_W_M2, Design, DesignSpace, camera_parts
from .tables import RING_EDGES_MM, MemberTables

__all__ = ["PopulationTables", "Evaluation", "Evaluator", "light_fields", "reduce_light", "LightFields", "N_ANGLES", "noise_e",
           "camera_sensor_model"]

#: Points per annulus of the kernel reduction (two radii × eight angles).
N_ANGLES = 16
_W_MM2_TO_W_M2 = 1e6
#: Wide grid (mm) on which the peak skin irradiance is checked against the IEC 62471 limit.
IEC_GRID_MM = np.linspace(-150.0, 150.0, 31)


@lru_cache(maxsize=None)
def camera_sensor_model(sensor_name: str):
    """The shipped sensor (the left one of a stereo pair)."""
    sensor = load_sensor(sensor_name)
    return sensor.left if isinstance(sensor, StereoPair) else sensor


@dataclass
class PopulationTables:
    """Every member's tables in one band, stacked: ring weights (M, J), beyond (M,), mean shadow
    (M, V) with NaN where a member has fewer veins, radius and depth (M, V), member strata."""

    band_nm: float
    rings: np.ndarray
    beyond: np.ndarray
    shadow: np.ndarray
    shadow_se: np.ndarray
    radius_mm: np.ndarray
    depth_mm: np.ndarray
    fitzpatrick: np.ndarray
    bmi: np.ndarray
    n_skin: float
    seconds: float

    @classmethod
    def stack(cls, population: Population, tables: list[MemberTables]) -> "PopulationTables":
        members = population.members
        v_max = max(len(m.veins) for m in members)
        shape = (len(members), v_max)
        shadow, se, radius, depth = (np.full(shape, np.nan) for _ in range(4))
        for i, (m, t) in enumerate(zip(members, tables)):
            k = len(m.veins)
            shadow[i, :k] = t.shadow.mean(axis=0)
            se[i, :k] = t.shadow.std(axis=0, ddof=1) / math.sqrt(t.shadow.shape[0])
            radius[i, :k] = [v.radius_mm for v in m.veins]
            depth[i, :k] = [v.depth_mm for v in m.veins]
        return cls(tables[0].band_nm, np.stack([t.ring_weight.mean(axis=0) for t in tables]),
                   np.array([t.beyond.mean() for t in tables]), shadow, se, radius, depth,
                   np.array([m.fitzpatrick for m in members]), np.array([m.bmi for m in members]),
                   tables[0].n_skin, float(sum(t.seconds for t in tables)))


@dataclass
class LightFields:
    """What the design's light gives at the field points (P,): E at the point and its annulus means
    (P, J) in W/mm², A(p), glare G(p) (W mm⁻² sr⁻¹), and the peak skin irradiance (W/m²)."""

    e_centre: np.ndarray
    e_rings: np.ndarray
    camera: np.ndarray
    glare: np.ndarray
    peak_irradiance_w_m2: float


def _vec(points: np.ndarray):
    return mi.Vector3f(*[mi.Float(np.ascontiguousarray(points[:, k], np.float32)) for k in range(3)])


def ring_points(field_points: np.ndarray) -> np.ndarray:
    """(P·J·N_ANGLES, 3) skin points on the annuli around each field point (z = 0): per annulus
    [a, b] two radii, the 2-point Gauss-Legendre nodes in r² (area-uniform), each with N_ANGLES/2
    angles, the second set turned by half a step."""
    a, b = RING_EDGES_MM[:-1], RING_EDGES_MM[1:]
    mid, half = 0.5 * (a**2 + b**2), 0.5 * (b**2 - a**2) / math.sqrt(3.0)
    per = N_ANGLES // 2
    offs = []
    for sign, turn in ((-1.0, 0.0), (1.0, 0.5)):
        radius = np.sqrt(mid + sign * half)
        ang = 2 * np.pi * (np.arange(per) + turn) / per
        offs.append(np.stack([radius[:, None] * np.cos(ang), radius[:, None] * np.sin(ang)], -1))
    offs = np.concatenate(offs, axis=1).reshape(-1, 2)  # (J * N_ANGLES, 2), annulus-major
    pts = field_points[:, None, :] + offs[None]
    return np.concatenate([pts.reshape(-1, 2), np.zeros((pts.shape[0] * pts.shape[1], 1))], axis=1)


def reduce_light(e_all: np.ndarray, camera: np.ndarray, glare: np.ndarray, points: int,
                 peak_w_m2: float) -> LightFields:
    """`LightFields` from the raw per-lane values of `light_fields` (E at the centres then the
    annulus points, A at the centres, glare per centre and diode)."""
    e_rings = e_all[points:].reshape(points, len(RING_EDGES_MM) - 1, N_ANGLES).mean(axis=2)
    return LightFields(e_all[:points], e_rings, camera, glare.reshape(points, -1).mean(axis=1), peak_w_m2)


def light_fields(design: Design, n_skin: float, field_points: np.ndarray, surface=None, keep_ad: bool = False):
    """The design's light at the field points (see the module docstring); `surface` may be given
    (a `SkinSurface` of the design) to reuse one. With `keep_ad`, also the raw Dr.Jit arrays
    (E, A, glare per diode) for automatic differentiation."""
    surface = surface or rig.skin_surface(design, n_skin)
    p = len(field_points)
    centres = np.c_[field_points, np.zeros(p)]
    both = np.concatenate([centres, ring_points(field_points)])
    up = mi.Vector3f(0.0, 0.0, 1.0)
    e, _ = surface.fresnel_irradiance(_vec(both), up)
    cam = rig.camera_position(design)
    x = _vec(centres)
    to_camera = dr.normalize(mi.Vector3f(*[float(c) for c in cam]) - x)
    camera = surface.camera_factor(x, up, to_camera)
    count = surface.lights.count
    xs = _vec(np.repeat(centres, count, axis=0))
    to_cam = dr.normalize(mi.Vector3f(*[float(c) for c in cam]) - xs)
    pick = mi.Float(np.tile((np.arange(count) + 0.5) / count, p).astype(np.float32))
    g, _ = surface.glare(xs, up, to_cam, pick)
    gx, gy = np.meshgrid(IEC_GRID_MM, IEC_GRID_MM)
    wide = np.concatenate([np.c_[gx.ravel(), gy.ravel(), np.zeros(gx.size)], centres])
    raw, _ = surface.lights.irradiance_sum(_vec(wide), up, lambda wi, cos_a: 1.0)
    peak = float(np.max(np.asarray(dr.detach(raw), np.float64))) * _W_MM2_TO_W_M2
    camera = camera + dr.zeros(mi.Float, p)
    arrays = (e, camera, g)
    fields = reduce_light(*(np.asarray(dr.detach(a), np.float64) for a in arrays), p, peak)
    return (fields, arrays) if keep_ad else fields


def noise_e(signal_e: np.ndarray, emva, exposure_s: np.ndarray, gain: float) -> np.ndarray:
    """EMVA 1288 noise (e⁻) of pixels holding `signal_e`: the temporal noise of
    `benchmark.studies.contrast.temporal_noise_e` plus PRNU and DSNU (fixed pattern)."""
    quantisation_e2 = QUANTISATION_VARIANCE_DN2 / (emva.system_gain_dn_per_e * gain) ** 2
    signal = np.maximum(signal_e, 0.0)
    return np.sqrt(signal + emva.dark_current_at() * exposure_s + emva.read_noise_e**2 + quantisation_e2
                   + (emva.prnu_fraction * signal) ** 2 + emva.dsnu_e**2)


@dataclass
class Evaluation:
    """One design's score: visible fraction over every (member, vein, field point), the CNR array
    (M, V, P; NaN for absent veins), exposure per member (s), constraint values and violations."""

    design: Design
    visible_fraction: float
    cnr: np.ndarray
    exposure_s: np.ndarray
    total_power_mW: float
    electrical_power_mW: float
    peak_irradiance_w_m2: float
    feasible: bool
    violations: list[str] = field(default_factory=list)

    def visible(self, threshold: float) -> np.ndarray:
        """(M, V, P) booleans (False for absent veins)."""
        return np.nan_to_num(self.cnr, nan=-np.inf) >= threshold

    def record(self) -> dict[str, Any]:
        return {"design": self.design.record(), "visible_fraction": round(self.visible_fraction, 5),
                "total_power_mW": round(self.total_power_mW, 3), "electrical_power_mW": round(self.electrical_power_mW, 2),
                "peak_irradiance_W_m2": round(self.peak_irradiance_w_m2, 3), "feasible": self.feasible,
                "violations": self.violations, "median_exposure_ms": round(float(np.median(self.exposure_s)) * 1e3, 4)}


class Evaluator:
    """Scores designs of a space on a population whose tables (per band) are given."""

    def __init__(self, space: DesignSpace, population: Population, tables: dict[float, PopulationTables]):
        self.space = space
        self.population = population
        self.tables = tables
        nx, ny = space.field_points
        wx, wy = space.field_mm
        xs = np.linspace(-wx / 2, wx / 2, nx) if nx > 1 else np.zeros(1)
        ys = np.linspace(-wy / 2, wy / 2, ny) if ny > 1 else np.zeros(1)
        gx, gy = np.meshgrid(xs, ys)
        self.field_points = np.c_[gx.ravel(), gy.ravel()]
        self.history: list[Evaluation] = []

    def response(self, design: Design) -> np.ndarray:
        """κ(p): electrons per second per W m⁻² sr⁻¹ at each field point (LED spectrum × filter ×
        QE × λ/hc quadrature, lens throughput, cos⁴ fall-off)."""
        sensor = camera_sensor_model(camera_parts()[design.camera].sensor)
        spectrum = LedSpectrum(peak_nm=design.part.peak_nm, fwhm_nm=design.part.fwhm_nm)
        base = sensor.filter.model_dump(exclude={"table"}) if sensor.filter is not None else {}
        filt = type(sensor.filter)(**{**base, "cwl_nm": design.filter_cwl_nm, "fwhm_nm": design.filter_fwhm_nm}) \
            if sensor.filter is not None else None
        lo, hi = spectrum.support_nm()
        lam = np.linspace(lo, hi, 2001)
        weight = float(np.trapezoid(band_weights_integrand(lam, spectrum, filt, sensor.emva.qe), lam))
        height = design.camera_height_mm
        cos = height / np.sqrt(height**2 + np.sum(self.field_points**2, axis=1))
        falloff = cos**4 if sensor.optics.cos4_falloff else np.ones_like(cos)
        return weight * sensor.optics.throughput_m2_sr() * falloff

    def pixel_mm(self, design: Design) -> float:
        """The camera's pixel on the skin (mm) straight below it."""
        sensor = camera_sensor_model(camera_parts()[design.camera].sensor)
        return design.camera_height_mm / sensor.camera.fx

    def cnr(self, design: Design, light: LightFields, exposure_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """(M, V, P) contrast-to-noise of every vein at every field point, and each member's
        exposure (s), from the design's light (module docstring)."""
        t = self.tables[design.part.peak_nm]
        sensor = camera_sensor_model(camera_parts()[design.camera].sensor)
        emva = sensor.emva
        kappa = self.response(design)
        conv = t.rings @ light.e_rings.T + t.beyond[:, None] * light.e_centre[None]  # (M, P) W/mm²
        sub = light.camera[None] * conv * _W_MM2_TO_W_M2
        glare = light.glare[None] * _W_MM2_TO_W_M2
        rate_b = kappa[None] * (sub + glare)  # (M, P) e-/s
        rate_v = kappa[None, None] * (sub[:, None] * t.shadow[:, :, None] + glare[:, None])
        t_max = min(emva.exposure_max_s, 1.0 / self.space.frame_rate_hz)
        brightest = rate_b.max(axis=1)
        with np.errstate(divide="ignore"):
            exposure = np.clip(AUTO_EXPOSURE_FILL * emva.full_well_e / brightest, emva.exposure_min_s, t_max)
        exposure = exposure * exposure_scale
        e_b = np.minimum(rate_b * exposure[:, None], emva.full_well_e)
        e_v = np.minimum(rate_v * exposure[:, None, None], emva.full_well_e)
        sigma = noise_e(e_b, emva, exposure[:, None], emva.gain_min)
        footprint = np.sqrt(np.maximum((2 * t.radius_mm / self.pixel_mm(design)) ** 2, 1.0))
        return (e_b[:, None] - e_v) * footprint[:, :, None] / sigma[:, None], exposure

    def constraints(self, design: Design, light: LightFields) -> list[str]:
        """The limits the design breaks, one line each (empty when feasible)."""
        out = []
        if design.total_power_mW() > self.space.total_power_mW * (1 + 1e-9):
            out.append(f"total_power_mW {design.total_power_mW():.4g} > {self.space.total_power_mW:g}")
        if self.space.iec62471_exempt and light.peak_irradiance_w_m2 > IEC62471_EXEMPT_IR_W_M2:
            out.append(f"irradiance {light.peak_irradiance_w_m2:.4g} W/m2 > IEC 62471 exempt {IEC62471_EXEMPT_IR_W_M2:g}")
        return out

    def evaluate(self, design: Design, record: bool = True) -> Evaluation:
        """Score one design (and keep it in `history` unless `record` is False)."""
        t = self.tables[design.part.peak_nm]
        light = light_fields(design, t.n_skin, self.field_points)
        cnr, exposure = self.cnr(design, light)
        valid = ~np.isnan(cnr)
        fraction = float((np.nan_to_num(cnr, nan=-np.inf) >= self.space.cnr_threshold).sum() / valid.sum())
        violations = self.constraints(design, light)
        result = Evaluation(design, fraction, cnr, exposure, design.total_power_mW(), design.electrical_power_mW(),
                            light.peak_irradiance_w_m2, not violations, violations)
        if record:
            self.history.append(result)
        return result

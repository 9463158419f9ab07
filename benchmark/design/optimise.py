"""Optimisers over a design space's continuous variables, one discrete choice (LED, camera,
polariser mode) at a time.

- `cmaes`: CMA-ES (the maintained `cma` package) on the variables scaled to [0, 1], derivative-free,
  on the true objective (visible fraction; infeasible designs rank below every feasible one), with
  two tie-breaks that give the plateaus of a fraction a slope: + 0.1 × the mean of
  sigmoid((CNR − threshold)/1) and − 0.001 × power / power limit. The run's best design is then
  ranked lexicographically (`rank_key`): feasible, visible fraction, that mean, lower power.
- `gradient`: Adam on the smooth surrogate (the sigmoid mean) over ring radius, height, tilt and
  drive (the LED positions, tilts and intensities), the other variables held. Its gradient comes
  from Dr.Jit's forward-mode automatic differentiation through the LED next-event estimation
  (`SkinSurface.fresnel_irradiance`, `glare`: the diode positions, axes and intensities are Dr.Jit
  functions of the four variables), chained to the member-level algebra by a central difference
  along the differentiated light (exact to second order; that algebra is cheap and closed-form).
  Power and the IEC irradiance scale linearly with drive, so each step is projected back into the
  limits by lowering the drive.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from render.backend import dr, mi

from . import rig
from .evaluate import Evaluation, Evaluator, LightFields, light_fields, reduce_light
from .space import CONTINUOUS, Design, DesignSpace

__all__ = ["RunResult", "optimise_choice", "cmaes_maximise", "adam_maximise", "light_gradients", "GRADIENT_VARIABLES",
           "surrogate", "design_score", "rank_key"]

#: The variables the gradient optimiser moves (LED positions, tilts and intensities).
GRADIENT_VARIABLES = ("ring_radius_mm", "height_mm", "tilt_deg", "drive")
SIGMOID_WIDTH = 1.0


@dataclass
class RunResult:
    """One optimiser run: the best evaluation, every evaluation (in order), wall seconds."""

    method: str
    best: Evaluation
    evaluations: list[Evaluation]
    seconds: float
    light_evaluations: int


def surrogate(cnr: np.ndarray, threshold: float) -> float:
    """Mean of sigmoid((CNR − threshold)/SIGMOID_WIDTH) over the present veins: a smooth visible fraction."""
    z = (cnr[~np.isnan(cnr)] - threshold) / SIGMOID_WIDTH
    return float(np.mean(0.5 * (1 + np.tanh(0.5 * z))))


def rank_key(ev: Evaluation, space: DesignSpace) -> tuple:
    """How designs are ranked for "best": feasible first, then the visible fraction, then the
    smooth surrogate, then the lower power."""
    return (ev.feasible, ev.visible_fraction, surrogate(ev.cnr, space.cnr_threshold), -ev.total_power_mW)


def design_score(ev: Evaluation, space: DesignSpace) -> float:
    """What CMA-ES maximises (module docstring): feasible designs score in [~0, ~1.1], infeasible ones < −1."""
    if not ev.feasible:
        excess = max(ev.total_power_mW / space.total_power_mW, ev.peak_irradiance_w_m2 / 100.0)
        return -1.0 - excess
    return ev.visible_fraction + 0.1 * surrogate(ev.cnr, space.cnr_threshold) - 1e-3 * ev.total_power_mW / space.total_power_mW


def _variables(space: DesignSpace, polarised: bool) -> list[str]:
    names = [n for n, _ in CONTINUOUS if n != "polarizer_deg" or polarised]
    return [n for n in names if (space.arrays if n == "arrays" else space.ranges[n])[0]
            != (space.arrays if n == "arrays" else space.ranges[n])[1]]


def _bounds(space: DesignSpace, name: str) -> tuple[float, float]:
    return space.arrays if name == "arrays" else space.ranges[name]


def _values(space: DesignSpace, names: list[str], x: np.ndarray, base: dict[str, float]) -> dict[str, float]:
    out = dict(base)
    for n, u in zip(names, x):
        lo, hi = _bounds(space, n)
        out[n] = lo + min(max(float(u), 0.0), 1.0) * (hi - lo)
    return out


def _centre(space: DesignSpace) -> dict[str, float]:
    out = {n: 0.5 * (lo + hi) for n, (lo, hi) in space.ranges.items()}
    out["arrays"] = 0.5 * (space.arrays[0] + space.arrays[1])
    out["polarizer_deg"] = space.ranges["polarizer_deg"][1]
    return out


def cmaes_maximise(f: Callable[[np.ndarray], float], dim: int, budget: int, seed: int,
                   x0: np.ndarray | None = None, sigma0: float = 0.3) -> tuple[np.ndarray, float, int]:
    """Maximise f over [0, 1]^dim with CMA-ES (`cma`, bounds handled by the package) within
    `budget` evaluations: (best x, best f, evaluations)."""
    import cma

    x0 = np.full(dim, 0.5) if x0 is None else np.asarray(x0, float)
    options = {"bounds": [0.0, 1.0], "maxfevals": budget, "seed": seed + 1, "verbose": -9,
               "popsize": max(4, 4 + int(3 * math.log(dim))), "tolfun": 1e-7, "tolx": 1e-6}
    es = cma.CMAEvolutionStrategy(list(x0), sigma0, options)
    best_x, best_f, count = x0, -math.inf, 0
    while not es.stop() and count < budget:
        xs = es.ask()
        values = []
        for x in xs:
            value = f(np.asarray(x))
            count += 1
            values.append(-value)
            if value > best_f:
                best_x, best_f = np.asarray(x), value
        es.tell(xs, values)
    return best_x, best_f, count


def adam_maximise(value_and_grad: Callable[[np.ndarray], tuple[float, np.ndarray]], x0: np.ndarray, steps: int,
                  rate: float = 0.05, project: Callable[[np.ndarray], np.ndarray] | None = None
                  ) -> tuple[np.ndarray, float, list[float]]:
    """Maximise with Adam (β 0.9/0.999) on [0, 1]^dim from x0 for `steps` steps, clipping to the box
    and applying `project` after each step: (best x, best value, values)."""
    x = np.asarray(x0, float).copy()
    m = np.zeros_like(x)
    v = np.zeros_like(x)
    best_x, best_f, trace = x.copy(), -math.inf, []
    for k in range(1, steps + 1):
        value, grad = value_and_grad(x)
        trace.append(value)
        if value > best_f:
            best_x, best_f = x.copy(), value
        m = 0.9 * m + 0.1 * grad
        v = 0.999 * v + 0.001 * grad**2
        x = np.clip(x + rate * (m / (1 - 0.9**k)) / (np.sqrt(v / (1 - 0.999**k)) + 1e-12), 0.0, 1.0)
        if project is not None:
            x = project(x)
    return best_x, best_f, trace


def _diode_frame(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Per diode: the unit radial vector of its array (N, 3) and its offset along the tangent (N, 3)."""
    radial, offset = [], []
    for k in range(design.arrays):
        phi = 2 * math.pi * k / design.arrays
        r = np.array([math.cos(phi), math.sin(phi), 0.0])
        t = np.array([-math.sin(phi), math.cos(phi), 0.0])
        o = (np.arange(design.diodes_per_array) - (design.diodes_per_array - 1) / 2) * design.pitch_mm
        radial.append(np.repeat(r[None], len(o), 0))
        offset.append(o[:, None] * t[None])
    return np.concatenate(radial), np.concatenate(offset)


def _f32(a: np.ndarray):
    return mi.Float(np.ascontiguousarray(a, np.float32))


def light_gradients(design: Design, n_skin: float, field_points: np.ndarray,
                    variables: tuple[str, ...] = GRADIENT_VARIABLES) -> tuple[LightFields, dict[str, LightFields]]:
    """The design's light at the field points and, per variable, its derivative (per unit of the
    variable: mm, deg or drive fraction), by Dr.Jit forward-mode AD through the LED next-event
    estimation. The peak irradiance's derivative is left at 0 (the drive projection handles it)."""
    surface = rig.skin_surface(design, n_skin)
    sampler = surface.lights
    base_i0 = sampler.lights.intensity_w_sr / max(design.drive, 1e-12)
    radial, offset = _diode_frame(design)
    value = None
    tangents = {}
    for name in variables:
        params = {n: dr.opaque(mi.Float, float(getattr(design, n))) for n in GRADIENT_VARIABLES}
        dr.enable_grad(params[name])
        ring, height, tilt, drive = (params[n] for n in GRADIENT_VARIABLES)
        sampler._pos = [ring * _f32(radial[:, 0]) + _f32(offset[:, 0]), ring * _f32(radial[:, 1]) + _f32(offset[:, 1]),
                        height + _f32(np.zeros(len(radial)))]
        s, c = dr.sin(tilt * (math.pi / 180)), dr.cos(tilt * (math.pi / 180))
        axis = mi.Vector3f(-s * _f32(radial[:, 0]), -s * _f32(radial[:, 1]), -c + _f32(np.zeros(len(radial))))
        sampler._axis = [axis.x, axis.y, axis.z]
        sampler._i0 = drive * _f32(base_i0)
        if sampler._pol is not None:  # each LED polariser turns with its diode (`render.lights.polarizer_axis`)
            ref = dr.select(dr.abs(axis.x) > 0.99, mi.Vector3f(0.0, 1.0, 0.0), mi.Vector3f(1.0, 0.0, 0.0))
            e1 = dr.normalize(ref - dr.dot(ref, axis) * axis)
            sampler._pol = [e1.x, e1.y, e1.z]
        fields, raw = light_fields(design, n_skin, field_points, surface=surface, keep_ad=True)
        dr.forward(params[name])
        tangents[name] = reduce_light(*(np.asarray(dr.grad(a), np.float64) for a in raw), len(field_points), 0.0)
        if value is None:
            value = fields
    return value, tangents


def _along(light: LightFields, tangent: LightFields, step: float) -> LightFields:
    return LightFields(light.e_centre + step * tangent.e_centre, light.e_rings + step * tangent.e_rings,
                       light.camera + step * tangent.camera, light.glare + step * tangent.glare,
                       light.peak_irradiance_w_m2)


def _gradient_run(evaluator: Evaluator, start: Design, steps: int, rate: float) -> RunResult:
    space = evaluator.space
    n_skin = evaluator.tables[start.part.peak_nm].n_skin
    names = list(GRADIENT_VARIABLES)
    evaluations: list[Evaluation] = []
    count = 0
    t0 = time.perf_counter()

    def design_at(x: np.ndarray) -> Design:
        values = {n: getattr(start, n) for n, _ in CONTINUOUS}
        return space.design(start.led, start.camera, start.polarised, _values(space, names, x, values))

    def project(x: np.ndarray) -> np.ndarray:
        d = design_at(x)
        ev = evaluator.evaluate(d, record=False)
        scale = min(1.0, space.total_power_mW / d.total_power_mW(),
                    (100.0 / ev.peak_irradiance_w_m2) if space.iec62471_exempt else 1.0)
        if scale < 1.0:
            lo, hi = space.ranges["drive"]
            x = x.copy()
            x[names.index("drive")] = ((d.drive * scale * 0.999) - lo) / (hi - lo)
        return x

    def value_and_grad(x: np.ndarray) -> tuple[float, np.ndarray]:
        nonlocal count
        d = design_at(x)
        light, tangents = light_gradients(d, n_skin, evaluator.field_points)
        count += 1 + len(names)
        ev = evaluator.evaluate(d)
        evaluations.append(ev)
        grad = np.zeros(len(names))
        for k, n in enumerate(names):
            lo, hi = _bounds(space, n)
            h = 1e-3
            up = surrogate(evaluator.cnr(d, _along(light, tangents[n], h))[0], space.cnr_threshold)
            down = surrogate(evaluator.cnr(d, _along(light, tangents[n], -h))[0], space.cnr_threshold)
            grad[k] = (up - down) / (2 * h) * (hi - lo)
        return surrogate(ev.cnr, space.cnr_threshold), grad

    x0 = np.array([(getattr(start, n) - _bounds(space, n)[0]) / (_bounds(space, n)[1] - _bounds(space, n)[0])
                   for n in names])
    adam_maximise(value_and_grad, project(x0), steps, rate, project)
    best = max(evaluations, key=lambda e: rank_key(e, space))
    return RunResult("gradient", best, evaluations, time.perf_counter() - t0, count)


def optimise_choice(evaluator: Evaluator, led: str, camera: str, polarised: bool, method: str | None = None,
                    budget: int | None = None, seed: int | None = None, start: Design | None = None,
                    variables: list[str] | None = None) -> RunResult:
    """Optimise one discrete choice with the space's method (or `method`): CMA-ES over every
    continuous variable (or `variables`), or Adam from `start` (default: the space's centre)."""
    space = evaluator.space
    method = method or space.method
    budget = budget or space.evaluations
    seed = space.seed if seed is None else seed
    base = _centre(space) if start is None else {n: float(getattr(start, n)) for n, _ in CONTINUOUS}
    t0 = time.perf_counter()
    if method == "gradient":
        start = start or space.design(led, camera, polarised, base)
        return _gradient_run(evaluator, start, max(2, budget // (1 + len(GRADIENT_VARIABLES))), 0.05)
    names = variables or _variables(space, polarised)
    evaluations: list[Evaluation] = []

    def score(x: np.ndarray) -> float:
        ev = evaluator.evaluate(space.design(led, camera, polarised, _values(space, names, x, base)))
        evaluations.append(ev)
        return design_score(ev, space)

    x0 = np.array([(base[n] - _bounds(space, n)[0]) / max(_bounds(space, n)[1] - _bounds(space, n)[0], 1e-12)
                   for n in names])
    cmaes_maximise(score, len(names), budget, seed, x0)
    best = max(evaluations, key=lambda e: rank_key(e, space))
    return RunResult("cmaes", best, evaluations, time.perf_counter() - t0, len(evaluations))

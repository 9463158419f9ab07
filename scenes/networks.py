"""Seeded superficial vein networks for the four imaging sites of the two papers.

Each generator returns plain vein dicts (the `scenes.anatomy.Vein` fields) for one site, drawn
from a NumPy generator, in the site's surface coordinates (x across, y along the limb or hand,
mm) around the camera's field of view. The networks follow the textbook anatomy of the superficial
veins (e.g. Gray's Anatomy, 41st ed., upper-limb chapters): on the **hand dorsum** three or four
dorsal metacarpal veins run from the fingers (+y) and converge into the dorsal venous arch and
network; at the **wrist** and on the **anterior forearm** (elbow towards +y) the cephalic (lateral, +x), median
antebrachial and basilic (medial, −x) veins run along the limb with oblique communicating branches;
in the **antecubital fossa** the two commonest superficial patterns are drawn with equal
probability: the *H/N* pattern (a median cubital vein joining the cephalic to the basilic
obliquely) and the *M* pattern (the median antebrachial vein splitting into a median cephalic and
a median basilic vein that join the cephalic and basilic).

Every vein keeps one depth (the renderer's shadow profiles are per depth), meanders through spline
control points, and tapers: a trunk is split along its length into two pieces, the distal one
5–15 % narrower, joined end to end (`junction_with`). A branch leaves its
parent at the parent's depth (± a quarter of their smaller diameter), so the two tubes really meet.

Diameters and top depths (mm, depth of the vein's top below the skin surface) of the trunks come
from the caller's quantiles, so that a benchmark set can stratify them; branches take 70–90 % of
their parent's diameter. Every vein is kept inside the subcutaneous fat: its top at least
`margin` below the dermis, its bottom at least `margin` above the muscle (the renderer needs a vein
inside one layer), which couples the attainable depths and diameters to the fat (BMI).
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

__all__ = ["VeinBudget", "network", "SITES", "MIN_DIAMETER_MM"]

#: Smallest vein diameter drawn (mm): the issue's stratification range starts here.
MIN_DIAMETER_MM = 1.5
#: Clearance (mm) of every vein from the dermis above and the muscle below.
MARGIN_MM = 0.1
#: Capsule length along curved centrelines (mm): within 0.01 mm of the spline (as the presets).
STEP_MM = 5.0


@dataclass(frozen=True)
class VeinBudget:
    """Where a vein may lie: the fat between `fat_top_mm` and `fat_bottom_mm` below the skin
    surface, top depths up to `max_top_mm` and diameters in [`min_diameter_mm`, `max_diameter_mm`]."""

    fat_top_mm: float
    fat_bottom_mm: float
    max_top_mm: float = 6.0
    min_diameter_mm: float = MIN_DIAMETER_MM
    max_diameter_mm: float = 4.5

    def diameter(self, quantile: float) -> float:
        """The diameter (mm) at `quantile` of the uniform range that still fits in the fat."""
        room = self.fat_bottom_mm - self.fat_top_mm - 2 * MARGIN_MM
        high = min(self.max_diameter_mm, room)
        low = min(self.min_diameter_mm, high)
        return low + quantile * (high - low)

    def top(self, quantile: float, diameter_mm: float) -> float:
        """The top depth (mm) at `quantile` of the range a vein of `diameter_mm` can take."""
        low = self.fat_top_mm + MARGIN_MM
        high = max(low, min(self.max_top_mm, self.fat_bottom_mm - MARGIN_MM - diameter_mm))
        return low + quantile * (high - low)

    def clamp_centre(self, centre_mm: float, diameter_mm: float) -> float:
        """`centre_mm` moved, if needed, so the tube of `diameter_mm` stays inside the fat with its
        top no deeper than `max_top_mm`."""
        r = diameter_mm / 2
        low = self.fat_top_mm + MARGIN_MM + r
        high = max(low, min(self.max_top_mm + r, self.fat_bottom_mm - MARGIN_MM - r))
        return float(np.clip(centre_mm, low, high))


#: A source of trunk quantile pairs (diameter, depth) in [0, 1)², e.g. a stratified stream.
Quantiles = Iterator[tuple[float, float]]


def _meander(rng: np.random.Generator, start: np.ndarray, end: np.ndarray, wiggle_mm: float, n: int = 4) -> np.ndarray:
    """`n` control points from `start` to `end` (x, y) with seeded sideways offsets (mm)."""
    t = np.linspace(0.0, 1.0, n)
    points = start[None, :] + t[:, None] * (end - start)[None, :]
    direction = (end - start) / np.linalg.norm(end - start)
    normal = np.array([-direction[1], direction[0]])
    offsets = rng.normal(0.0, wiggle_mm, n)
    offsets[0] = offsets[-1] = 0.0
    return points + offsets[:, None] * normal[None, :]


class _Builder:
    """Collects the veins of one network, with their tapering and junctions."""

    def __init__(self, rng: np.random.Generator, budget: VeinBudget, quantiles: Quantiles):
        self.rng, self.budget, self.quantiles = rng, budget, quantiles
        self.veins: list[dict] = []

    def trunk(self, name: str, start, end, wiggle_mm: float = 2.0, pieces: int | None = None) -> list[dict]:
        """A tapering trunk from `start` (its widest piece) to `end`, its diameter and top depth
        from the next quantile pair."""
        q_diameter, q_top = next(self.quantiles)
        diameter = self.budget.diameter(q_diameter)
        centre = self.budget.top(q_top, diameter) + diameter / 2
        return self._chain(name, _meander(self.rng, np.asarray(start, float), np.asarray(end, float), wiggle_mm),
                           diameter, centre, pieces)

    def branch(self, name: str, parent: list[dict], at: float, end, wiggle_mm: float = 1.5) -> list[dict]:
        """A branch leaving `parent` (a trunk's pieces) at fraction `at` of its control points and
        running to `end`, 70-90 % of the parent's diameter, at the parent's depth."""
        piece, point = _point_along(parent, at)
        diameter = max(self.budget.min_diameter_mm, piece["radius_mm"] * 2 * self.rng.uniform(0.7, 0.9))
        shift = self.rng.uniform(-0.25, 0.25) * diameter
        centre = self.budget.clamp_centre(point[2] + shift, diameter)
        points = _meander(self.rng, np.asarray(point[:2], float), np.asarray(end, float), wiggle_mm)
        pieces = self._chain(name, points, diameter, centre, pieces=1)
        pieces[0]["junction_with"] += [p["name"] for p in parent]  # it may touch either piece near a cut
        return pieces

    def join(self, name: str, parent: list[dict], at: float, target: list[dict], target_at: float) -> list[dict]:
        """A communicating vein from `parent` (fraction `at`) to `target` (fraction `target_at`)."""
        _, point = _point_along(target, target_at)
        pieces = self.branch(name, parent, at, point[:2], wiggle_mm=1.0)
        pieces[-1]["junction_with"] += [p["name"] for p in target]
        return pieces

    def _chain(self, name: str, points: np.ndarray, diameter: float, centre: float, pieces: int | None) -> list[dict]:
        n_pieces = 2 if pieces is None else pieces
        dense = _densify(points, 4 * n_pieces + 1)
        cuts = np.linspace(0, len(dense) - 1, n_pieces + 1).round().astype(int)
        chain: list[dict] = []
        for k in range(n_pieces):
            diameter_k = diameter if k == 0 else max(self.budget.min_diameter_mm, chain[-1]["radius_mm"] * 2
                                                     * (1.0 - self.rng.uniform(0.05, 0.15)))
            centre_k = self.budget.clamp_centre(centre, diameter_k)
            section = dense[cuts[k]:cuts[k + 1] + 1]
            vein = {"name": name if n_pieces == 1 else f"{name}_{k + 1}",
                    "points": [[round(float(x), 3), round(float(y), 3), round(centre_k, 3)] for x, y in section],
                    "radius_mm": round(diameter_k / 2, 4), "spline": True, "step_mm": STEP_MM,
                    "junction_with": [] if k == 0 else [chain[-1]["name"]]}
            chain.append(vein)
        self.veins += chain
        return chain


def _densify(points: np.ndarray, n: int) -> np.ndarray:
    """`n` points along the polyline `points`, evenly by arc length."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, points[:, 0]), np.interp(t, s, points[:, 1])], axis=1)


def _point_along(chain: list[dict], at: float) -> tuple[dict, list[float]]:
    """The piece of `chain` and the control point nearest fraction `at` of its whole length."""
    points = [(vein, p) for vein in chain for p in vein["points"]]
    vein, point = points[int(round(at * (len(points) - 1)))]
    return vein, point


def _hand_dorsum(b: _Builder, half_w: float, half_h: float) -> None:
    n = int(b.rng.integers(3, 5))
    finger_x = np.linspace(-0.75, 0.75, n) * half_w + b.rng.normal(0, 2.0, n)
    wrist_x = finger_x * b.rng.uniform(0.3, 0.5) + b.rng.normal(0, 2.0, n)
    # Veins widen towards the heart: each trunk starts (widest) at the wrist (-y).
    trunks = [b.trunk(f"dorsal_metacarpal_{k + 1}", (wrist_x[k], -1.4 * half_h), (finger_x[k], 1.4 * half_h))
              for k in range(n)]
    # The dorsal venous arch: an oblique communicating vein between two neighbouring metacarpal veins.
    k = int(b.rng.integers(0, n - 1))
    b.join("dorsal_arch", trunks[k], b.rng.uniform(0.2, 0.4), trunks[k + 1], b.rng.uniform(0.5, 0.7))


def _longitudinal(b: _Builder, half_w: float, half_h: float, names: tuple[str, ...]) -> list[list[dict]]:
    xs = np.linspace(0.7, -0.7, len(names)) * half_w + b.rng.normal(0, 2.0, len(names))
    return [b.trunk(name, (x + b.rng.normal(0, 3.0), 1.4 * half_h), (x + b.rng.normal(0, 3.0), -1.4 * half_h))
            for name, x in zip(names, xs)]


def _forearm(b: _Builder, half_w: float, half_h: float) -> None:
    names = ("cephalic", "median_antebrachial", "basilic")[: int(b.rng.integers(2, 4))]
    trunks = _longitudinal(b, half_w, half_h, names)
    # An oblique communicating branch towards the neighbour, ending past the frame's edge.
    k = int(b.rng.integers(0, len(trunks)))
    side = 1.0 if k == len(trunks) - 1 else -1.0
    at = b.rng.uniform(0.3, 0.6)
    _, start = _point_along(trunks[k], at)
    b.branch("communicating", trunks[k], at,
             (start[0] + side * b.rng.uniform(0.6, 1.0) * half_w, start[1] - b.rng.uniform(0.8, 1.4) * half_h))


def _wrist(b: _Builder, half_w: float, half_h: float) -> None:
    names = ("cephalic", "median_antebrachial", "basilic")[: int(b.rng.integers(2, 4))]
    trunks = _longitudinal(b, half_w, half_h, names)
    k = int(b.rng.integers(0, len(trunks)))
    at = b.rng.uniform(0.4, 0.6)
    _, start = _point_along(trunks[k], at)
    b.branch("accessory", trunks[k], at,
             (start[0] + b.rng.choice([-1.0, 1.0]) * 0.8 * half_w, -1.5 * half_h))


def _antecubital(b: _Builder, half_w: float, half_h: float) -> None:
    cephalic, basilic = _longitudinal(b, half_w, half_h, ("cephalic", "basilic"))
    if b.rng.random() < 0.5:  # H/N pattern: the median cubital vein rises from the cephalic to the basilic
        b.join("median_cubital", cephalic, b.rng.uniform(0.55, 0.75), basilic, b.rng.uniform(0.25, 0.45))
        return
    # M pattern: the median antebrachial vein rises from the forearm and forks.
    median = b.trunk("median_antebrachial", (b.rng.normal(0, 3.0), -1.4 * half_h), (b.rng.normal(0, 2.0), 0.0),
                     pieces=1)
    for name, target in (("median_cephalic", cephalic), ("median_basilic", basilic)):
        b.join(name, median, 1.0, target, b.rng.uniform(0.15, 0.35))


#: Site region -> network generator(builder, half field width, half field height).
SITES: dict[str, Callable[[_Builder, float, float], None]] = {
    "hand_dorsum": _hand_dorsum,
    "wrist_anterior": _wrist,
    "forearm_anterior": _forearm,
    "antecubital_fossa": _antecubital,
}


def network(region: str, rng: np.random.Generator, budget: VeinBudget, quantiles: Quantiles,
            field_mm: tuple[float, float]) -> list[dict]:
    """The veins (plain `Vein` dicts) of one seeded network at site `region` around a field of view
    `field_mm` (x, y) centred on the origin; trunk diameters and depths from `quantiles`."""
    if region not in SITES:
        raise ValueError(f"region: must be one of {sorted(SITES)}, got {region!r}")
    builder = _Builder(rng, budget, quantiles)
    SITES[region](builder, field_mm[0] / 2, field_mm[1] / 2)
    return builder.veins

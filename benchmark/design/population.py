"""Populations a design is scored on: seeded members (skin type, BMI, layers, veins) from a YAML file.

Two kinds of file (shipped examples in `benchmark/design/populations/`):
- `kind: paper2`: paper 2's volunteers as `benchmark.papers.population` draws them (its
  `PopulationSpec` with `size`, the chen2013 forearm preset's three veins at their subject depths).
- `kind: distributions`: Fitzpatrick types with weights, and truncated normal BMI, vein depth
  (centre, mm) and vein diameter (mm); `veins_per_member` veins per member, `dermis_mm` of dermis.
  Each vein lies in the subcutaneous fat: its top at least `MARGIN_MM` below the dermis and the
  fat at least deep enough to hold it (as `benchmark.papers.population` floors the fat).
Every member carries its own seed; the same file and seed give the same members.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.stats import truncnorm

import scenes
from benchmark.papers.population import PopulationSpec, sample_population, subject_layers_mm
from materials import demographics

__all__ = ["Vein", "Member", "Population", "load_population", "population_names", "MARGIN_MM"]

POPULATION_DIR = Path(__file__).parent / "populations"
#: Room (mm) kept between a vein and the layer boundaries around it.
MARGIN_MM = 0.25
_EPIDERMIS_MM = 0.075  # the forearm regions' default epidermis (scenes.layer_defaults)


@dataclass(frozen=True)
class Vein:
    """One vein: centre depth below the skin and radius (mm)."""

    depth_mm: float
    radius_mm: float


@dataclass(frozen=True)
class Member:
    """One member: Fitzpatrick type, BMI (kg/m²), dermis and fat thickness (mm), veins, seed."""

    index: int
    fitzpatrick: int
    bmi: float
    dermis_mm: float
    fat_mm: float
    veins: tuple[Vein, ...]
    seed: int

    def record(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {"index": self.index, "fitzpatrick": self.fitzpatrick, "bmi": self.bmi, "dermis_mm": self.dermis_mm,
                "fat_mm": round(self.fat_mm, 4), "seed": self.seed,
                "veins": [{"depth_mm": round(v.depth_mm, 4), "radius_mm": v.radius_mm} for v in self.veins]}


@dataclass(frozen=True)
class Population:
    """A named list of members (and the file's description)."""

    name: str
    description: str
    members: tuple[Member, ...]

    def subset(self, count: int) -> "Population":
        """The first `count` members (the quick study's population)."""
        return Population(self.name, self.description, self.members[:count])


def population_names() -> list[str]:
    """Names of the shipped population files."""
    return sorted(p.stem for p in POPULATION_DIR.glob("*.yaml"))


def _read(name_or_path: str) -> dict[str, Any]:
    path = Path(name_or_path)
    if not path.suffix:
        path = POPULATION_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        raise ValueError(f"population: unknown population {name_or_path!r}; shipped: {population_names()} "
                         "or a path to a YAML file")
    data = yaml.safe_load(path.read_text())
    if not isinstance(data, dict):
        raise ValueError(f"population: {path.name} must be a mapping")
    return data


def _number(data: dict, key: str, lo: float, hi: float, field: str) -> float:
    value = data.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
        raise ValueError(f"{field}.{key}: must be a number in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _truncated_normal(spec: Any, field: str, lo: float, hi: float, size: int, rng: np.random.Generator) -> np.ndarray:
    if not isinstance(spec, dict):
        raise ValueError(f"{field}: must be a mapping with mean, sd and range, got {spec!r}")
    mean = _number(spec, "mean", lo, hi, field)
    sd = _number(spec, "sd", 0.0, hi - lo, field)
    bounds = spec.get("range")
    if not (isinstance(bounds, (list, tuple)) and len(bounds) == 2 and all(isinstance(b, (int, float)) for b in bounds)
            and lo <= bounds[0] < bounds[1] <= hi):
        raise ValueError(f"{field}.range: must be [lo, hi] with {lo:g} <= lo < hi <= {hi:g}, got {bounds!r}")
    if sd == 0:
        return np.full(size, float(np.clip(mean, *bounds)))
    a, b = (bounds[0] - mean) / sd, (bounds[1] - mean) / sd
    return truncnorm.rvs(a, b, loc=mean, scale=sd, size=size, random_state=rng)


def _paper2(data: dict, size: int, seed: int) -> list[Member]:
    base = scenes.load_scene("chen2013-forearm-acf")
    spec = PopulationSpec(size=size)
    members = []
    for subject in sample_population(spec, [v.name for v in base.veins], seed):
        layers = subject_layers_mm(base, subject, spec.margin_mm)
        veins = tuple(Vein(float(layers[v.name]), float(v.radius_mm)) for v in base.veins)
        dermis = layers["dermis_bottom"] - _EPIDERMIS_MM
        members.append(Member(subject.index, subject.fitzpatrick, subject.bmi, round(dermis, 4),
                              float(layers["subcutaneous_fat"]), veins, subject.seed))
    return members


def _distributions(data: dict, size: int, seed: int) -> list[Member]:
    rng = np.random.default_rng(seed)
    fitz = data.get("fitzpatrick")
    if not isinstance(fitz, dict) or not isinstance(fitz.get("values"), list) or not fitz["values"]:
        raise ValueError("fitzpatrick: must be a mapping with a non-empty list `values` (types 1..6) and optional `weights`")
    types = fitz["values"]
    if any(t not in range(1, 7) for t in types):
        raise ValueError(f"fitzpatrick.values: must be types in [1, 6], got {types!r}")
    weights = np.asarray(fitz.get("weights", [1.0] * len(types)), float)
    if weights.shape != (len(types),) or np.any(weights < 0) or weights.sum() <= 0:
        raise ValueError(f"fitzpatrick.weights: must be {len(types)} weights >= 0 with a positive sum, got {fitz.get('weights')!r}")
    n_veins = data.get("veins_per_member", 1)
    if not (isinstance(n_veins, int) and 1 <= n_veins <= 10):
        raise ValueError(f"veins_per_member: must be an integer in [1, 10], got {n_veins!r}")
    dermis = _number(data, "dermis_mm", 0.2, 5.0, "population") if "dermis_mm" in data else 1.2
    kinds = rng.choice(np.asarray(types), size=size, p=weights / weights.sum())
    bmi = _truncated_normal(data.get("bmi"), "bmi", *demographics.BMI_RANGE, size, rng)
    depth = _truncated_normal(data.get("vein_depth_mm"), "vein_depth_mm", 0.5, 30.0, size * n_veins, rng)
    diameter = _truncated_normal(data.get("vein_diameter_mm"), "vein_diameter_mm", 0.2, 10.0, size * n_veins, rng)
    seeds = rng.integers(0, 2**63 - 1, size=size, dtype=np.int64)
    top = _EPIDERMIS_MM + dermis
    members = []
    for i in range(size):
        veins = []
        for k in range(n_veins):
            r = round(float(diameter[i * n_veins + k]) / 2, 4)
            veins.append(Vein(max(float(depth[i * n_veins + k]), top + r + MARGIN_MM), r))
        fat = max(demographics.subcutaneous_fat_thickness_mm(float(bmi[i])),
                  max(v.depth_mm + v.radius_mm for v in veins) + MARGIN_MM - top)
        members.append(Member(i, int(kinds[i]), round(float(bmi[i]), 2), dermis, float(fat), tuple(veins), int(seeds[i])))
    return members


def load_population(name_or_path: str, size: int | None = None, seed: int | None = None) -> Population:
    """The members of a population file (a shipped name or a path); `size`/`seed` replace the file's."""
    data = _read(name_or_path)
    kind = data.get("kind")
    size = data.get("size") if size is None else size
    seed = data.get("seed", 0) if seed is None else seed
    if not (isinstance(size, int) and 1 <= size <= 10_000):
        raise ValueError(f"population.size: must be an integer in [1, 10000], got {size!r}")
    if not (isinstance(seed, int) and seed >= 0):
        raise ValueError(f"population.seed: must be an integer >= 0, got {seed!r}")
    builders = {"paper2": _paper2, "distributions": _distributions}
    if kind not in builders:
        raise ValueError(f"population.kind: must be one of {sorted(builders)}, got {kind!r}")
    members = builders[kind](data, size, seed)
    return Population(str(data.get("name", name_or_path)), str(data.get("description", "")), tuple(members))

"""Paper 2's virtual population: seeded subjects (Fitzpatrick type, BMI, vein depths) and the forearm
scene of each subject.

Chen et al. 2013 imaged 101 volunteers (Supplementary Fig. 4 gives their demographics only as a
figure). Distributions here, all parameters of `PopulationSpec` (ASSUMPTIONS, not from the paper):
- Fitzpatrick type: uniform over I-VI.
- BMI: normal, mean 26 and SD 5 kg/m² (about an adult population's), clipped to [17, 40] (the
  paper's example subjects span BMI 19.1-35.0).
- Vein depth: each vein of the subject lies in the subcutaneous fat, its centre at the fraction
  u ~ U(0.2, 0.8) of the room the fat leaves it: depth = epidermis + dermis + margin + r
  + u (fat − 2 r − 2 margin). So veins deepen with BMI, as measured (Park et al. 2023: antecubital
  veins 4.81 ± 2.17 mm deep, depth differing by BMI group).
- Fat thickness: `materials.demographics.subcutaneous_fat_thickness_mm(bmi)`, but at least the
  widest vein's diameter plus two margins, because the scenes package refuses a vein that crosses
  a layer boundary (a lean subject's veins bulge out of a thin fat layer in reality).
Age and sex are not modelled: the renderer has no parameter they act on (the paper found no
significant effect of either).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from materials import demographics
from scenes import Scene

__all__ = ["PopulationSpec", "Subject", "sample_population", "subject_layers_mm", "subject_scene"]


@dataclass(frozen=True)
class PopulationSpec:
    """How subjects are drawn (see the module docstring). BMI in kg/m², lengths in mm."""

    size: int = 101
    fitzpatrick_types: tuple[int, ...] = (1, 2, 3, 4, 5, 6)
    bmi_mean: float = 26.0
    bmi_sd: float = 5.0
    bmi_range: tuple[float, float] = (17.0, 40.0)
    depth_fraction_range: tuple[float, float] = (0.2, 0.8)
    margin_mm: float = 0.25

    def __post_init__(self) -> None:
        if not (isinstance(self.size, int) and 1 <= self.size <= 10_000):
            raise ValueError(f"size: must be an integer in [1, 10000], got {self.size!r}")
        if not self.fitzpatrick_types or any(t not in range(1, 7) for t in self.fitzpatrick_types):
            raise ValueError(f"fitzpatrick_types: must be types in [1, 6], got {self.fitzpatrick_types!r}")
        lo, hi = self.bmi_range
        if not demographics.BMI_RANGE[0] <= lo <= hi <= demographics.BMI_RANGE[1]:
            raise ValueError(f"bmi_range: must lie in {list(demographics.BMI_RANGE)} kg/m^2 with lo <= hi, "
                             f"got {self.bmi_range}")
        if not self.bmi_sd >= 0:
            raise ValueError(f"bmi_sd: must be >= 0 kg/m^2, got {self.bmi_sd}")
        u_lo, u_hi = self.depth_fraction_range
        if not 0 <= u_lo <= u_hi <= 1:
            raise ValueError(f"depth_fraction_range: must satisfy 0 <= lo <= hi <= 1, got {self.depth_fraction_range}")
        if not 0 <= self.margin_mm <= 2:
            raise ValueError(f"margin_mm: must be in [0, 2] mm, got {self.margin_mm}")


@dataclass(frozen=True)
class Subject:
    """One virtual subject: Fitzpatrick type, BMI (kg/m²), each vein's depth fraction in the fat
    (by vein name), and the seed of its renders and sensor noise."""

    index: int
    fitzpatrick: int
    bmi: float
    depth_fraction: dict[str, float]
    seed: int

    def record(self) -> dict:
        """JSON-ready fields."""
        return {"index": self.index, "fitzpatrick": self.fitzpatrick, "bmi": self.bmi,
                "depth_fraction": dict(self.depth_fraction), "seed": self.seed}


def sample_population(spec: PopulationSpec, vein_names: list[str], seed: int) -> list[Subject]:
    """`spec.size` subjects drawn with `numpy.random.default_rng(seed)`; each gets its own 63-bit seed."""
    if not vein_names:
        raise ValueError("vein_names: the scene must have at least one vein")
    rng = np.random.default_rng(seed)
    n = spec.size
    types = rng.choice(np.asarray(spec.fitzpatrick_types), size=n)
    bmi = np.clip(rng.normal(spec.bmi_mean, spec.bmi_sd, size=n), *spec.bmi_range)
    fractions = rng.uniform(*spec.depth_fraction_range, size=(n, len(vein_names)))
    seeds = rng.integers(0, 2**63 - 1, size=n, dtype=np.int64)
    return [Subject(i, int(types[i]), round(float(bmi[i]), 2), {name: float(u) for name, u in zip(vein_names, fractions[i])},
                    int(seeds[i])) for i in range(n)]


def subject_layers_mm(base: Scene, subject: Subject, margin_mm: float) -> dict[str, float]:
    """The subject's fat thickness (mm, floored so the widest vein fits) and each vein's centre depth
    below the skin (mm), by vein name, plus `dermis_bottom` (epidermis + dermis)."""
    thickness = base.with_overrides(bmi=subject.bmi, paths={"veins": []}).layer_thicknesses_mm()
    top = thickness["epidermis"] + thickness["dermis"]
    widest = max(v.radius_mm for v in base.veins)
    fat = max(thickness["subcutaneous_fat"], 2 * widest + 2 * margin_mm + 1e-3)
    depths = {}
    for vein in base.veins:
        room = fat - 2 * vein.radius_mm - 2 * margin_mm
        depths[vein.name] = top + margin_mm + vein.radius_mm + subject.depth_fraction[vein.name] * room
    return {"dermis_bottom": top, "subcutaneous_fat": fat, **depths}


def subject_scene(base: Scene, subject: Subject, margin_mm: float = PopulationSpec.margin_mm) -> Scene:
    """`base` (a forearm scene with named veins) for this subject: Fitzpatrick type, BMI, the fat
    thickness of `subject_layers_mm` and every vein at its subject depth along its whole length."""
    missing = [v.name for v in base.veins if v.name not in subject.depth_fraction]
    if missing:
        raise ValueError(f"subject {subject.index}: depth_fraction lacks the scene's veins {missing}")
    layers = subject_layers_mm(base, subject, margin_mm)
    paths = {"layers.subcutaneous_fat.thickness_mm": layers["subcutaneous_fat"]}
    for i, vein in enumerate(base.veins):
        paths[f"veins[{i}].points"] = [[p[0], p[1], layers[vein.name]] for p in vein.points]
    return base.with_overrides(paths=paths, fitzpatrick=subject.fitzpatrick, bmi=subject.bmi)

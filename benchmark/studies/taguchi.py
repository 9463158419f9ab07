"""Paper 2's orthogonal (Taguchi) imaging experiment (Chen et al. 2013, Supplementary Fig. 3 and
"Statistical analysis"): five device factors at four levels in an L16(4^5) control array, crossed
with a two-level L4(2^3) noise array of demographics; a Taguchi signal-to-noise ratio per run over
the noise conditions; main effects; one-way ANOVA with Tukey HSD post-hoc tests.

Arrays. L16(4^5) is the Rao (1947) / Bose (1938) strength-2 orthogonal array over GF(4): the 16
rows are the pairs (a, b) in GF(4)^2 and the columns a, b, a+b, 2a+b, 3a+b (GF(4) arithmetic on
0, 1, w = 2, w^2 = 3 with w^2 = w + 1), which is Taguchi's standard L16(4^5) table, row for row
(Hedayat, Sloane & Stufken 1999, Orthogonal Arrays, sec. 3.4; Taguchi 1987, System of
Experimental Design, table L16(4^5)). L4(2^3) has columns a, b, a+b over GF(2). Factors take the
columns in the paper's table order.

Guesses, documented: the paper prints SNR = -10 log(ybar^2/s^2) yet maximises it as robustness;
that is Taguchi's nominal-the-best ratio with its sign flipped, read here as a typo, so
`nominal` = +10 log10(ybar^2/s^2) (s with n - 1). Age (the first noise column) has no parameter in
the tissue model, so the noise conditions are the L4's BMI and skin-type columns (a full 2x2):
BMI < 22 -> 20 and >= 22 -> 30, Fitzpatrick I-III -> II and IV-VI -> V. Veins lie deeper in
fatter arms: the vein centre sits in the middle of the subcutaneous fat (2.3 mm at BMI 20, 4.6 mm
at BMI 30, near the 4.81 mm mean antecubital depth of Park et al. 2023). Power is the electrical
power per diode; it is turned into radiant intensity with the Epitex SMC870's 10 mW/sr at 50 mA and
1.45 V (research/sensors.md sec. 4), i.e. 0.138 mW/sr per mW, at every wavelength. The response
gamma is the detected fraction of the vein centreline in view (the paper: detected vein length per
forearm length).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Literal, Sequence

import numpy as np
import pandas as pd
from statsmodels.formula.api import ols
from statsmodels.stats.anova import anova_lm
from statsmodels.stats.multicomp import pairwise_tukeyhsd

from materials.demographics import subcutaneous_fat_thickness_mm
from scenes.layer_defaults import default_thickness_mm

from .parameters import StudySetting
from .study_scene import StudyRig

__all__ = ["Factor", "CONTROL_FACTORS", "NOISE_FACTORS", "l16_array", "l4_array", "GF4_ADD", "GF4_MUL",
           "sn_ratio", "SnKind", "radiant_intensity_mW_sr", "mid_fat_depth_mm", "DesignPoint", "design",
           "FactorEffect", "main_effects", "AnovaRow", "one_way_anova", "tukey_pairs", "RADIANT_MW_SR_PER_MW",
           "TAGUCHI_RIG", "TAGUCHI_RADIUS_MM"]

#: GF(4) = {0, 1, w, w^2} coded 0..3 as polynomials over GF(2) modulo x^2 + x + 1: addition is XOR.
GF4_ADD = np.bitwise_xor.outer(np.arange(4), np.arange(4))
GF4_MUL = np.array([[0, 0, 0, 0], [0, 1, 2, 3], [0, 2, 3, 1], [0, 3, 1, 2]])
#: SMC870: 10 mW/sr at 50 mA and 1.45 V forward voltage (72.5 mW electrical).
RADIANT_MW_SR_PER_MW = 10.0 / (50e-3 * 1.45 * 1e3)
#: Paper 2's rig for the study: a forearm (so LEDs can stand at 90-135 deg), its silicon NIR camera at
#: 60 fps (16 ms exposure, as the chen2013-forearm-acf preset assumes), contrast against a vein-free
#: twin render (light from 90-135 deg leaves the apex in a valley no background fit follows).
TAGUCHI_RIG = StudyRig(site="forearm", sensor="firefly_mv_stereo", exposure_s=0.016, reference="twin")
#: Vein radius (mm): the basilic vein's 2.2 mm diameter (chen2013-forearm-acf preset).
TAGUCHI_RADIUS_MM = 1.1

SnKind = Literal["nominal", "larger", "smaller"]


@dataclass(frozen=True)
class Factor:
    """A design factor: name, the `StudySetting` field it sets, unit and its levels (in that unit)."""

    name: str
    field: str
    unit: str
    levels: tuple[float, ...]


#: Paper 2, Supplementary Fig. 3a, control array (LED distance converted from cm to mm).
CONTROL_FACTORS = (
    Factor("wavelength", "band_nm", "nm", (470.0, 760.0, 880.0, 940.0)),
    Factor("led_distance", "led_distance_mm", "mm", (60.0, 120.0, 180.0, 240.0)),
    Factor("led_angle", "led_angle_deg", "deg", (0.0, 45.0, 90.0, 135.0)),
    Factor("polarizer", "polarizer_deg", "deg", (0.0, 30.0, 60.0, 90.0)),
    Factor("power", "led_power_mW", "mW per diode (electrical)", (50.0, 100.0, 150.0, 200.0)),
)
#: Noise array columns 2 and 3 (column 1, age, is not modelled): representative values of each level.
NOISE_FACTORS = (
    Factor("bmi", "bmi", "kg/m^2", (20.0, 30.0)),
    Factor("fitzpatrick", "fitzpatrick", "", (2.0, 5.0)),
)


def l16_array() -> np.ndarray:
    """Taguchi's L16(4^5) (16 x 5, levels 0..3): columns a, b, a+b, 2a+b, 3a+b over GF(4)."""
    a, b = np.divmod(np.arange(16), 4)
    columns = [a, b] + [GF4_ADD[GF4_MUL[k, a], b] for k in (1, 2, 3)]
    return np.stack(columns, axis=1)


def l4_array() -> np.ndarray:
    """L4(2^3) (4 x 3, levels 0..1): columns a, b, a+b over GF(2)."""
    a, b = np.divmod(np.arange(4), 2)
    return np.stack([a, b, a ^ b], axis=1)


def sn_ratio(values: Sequence[float], kind: SnKind, floor: float = 0.0) -> float:
    """Taguchi signal-to-noise ratio (dB) of one run's responses over the noise conditions:
    nominal-the-best 10 log10(ybar^2/s^2) (s: sample SD, n - 1), larger-the-better
    -10 log10(mean(1/y^2)), smaller-the-better -10 log10(mean(y^2)). For nominal and larger, the
    responses (and s) are first raised to `floor` (a response's resolution), so a run that detects
    nothing still gets a finite SN; ValueError where the ratio is undefined (zeros with floor 0)."""
    y = np.asarray(values, dtype=float)
    if y.ndim != 1 or y.size < 2 or not np.all(np.isfinite(y)):
        raise ValueError(f"values: need at least two finite responses per run, got {y.tolist()}")
    if not floor >= 0:
        raise ValueError(f"floor: must be >= 0, got {floor!r}")
    if kind == "smaller":
        return float(-10 * np.log10(np.mean(y**2))) if np.any(y != 0) else np.inf
    if kind not in ("nominal", "larger"):
        raise ValueError(f"kind: must be 'nominal', 'larger' or 'smaller', got {kind!r}")
    if np.any(y < 0):
        raise ValueError(f"values: the {kind} SN needs responses >= 0, got {y.tolist()}")
    y = np.maximum(y, floor)
    if kind == "larger":
        if np.any(y == 0):
            raise ValueError(f"values: the larger-the-better SN is undefined for a zero response, got {y.tolist()}")
        return float(-10 * np.log10(np.mean(1.0 / y**2)))
    s = max(float(y.std(ddof=1)), floor)
    if s == 0 or y.mean() == 0:
        raise ValueError(f"values: the nominal-the-best SN is undefined for {y.tolist()} (zero mean or spread)")
    return float(10 * np.log10(y.mean() ** 2 / s**2))


def radiant_intensity_mW_sr(electrical_mW: float) -> float:
    """On-axis radiant intensity (mW/sr) of a diode dissipating `electrical_mW` (SMC870 efficiency)."""
    return electrical_mW * RADIANT_MW_SR_PER_MW


def mid_fat_depth_mm(bmi: float, rig: StudyRig) -> float:
    """Depth (mm) of the middle of the subcutaneous fat for `bmi` under the rig's epidermis and dermis."""
    skin = default_thickness_mm("forearm_anterior", "epidermis") + rig.dermis_mm
    return skin + subcutaneous_fat_thickness_mm(bmi) / 2


@dataclass(frozen=True)
class DesignPoint:
    """One render of the crossed design: run (1..16), noise condition (1..4), levels and setting."""

    run: int
    noise: int
    control_levels: tuple[int, ...]
    noise_levels: tuple[int, ...]
    setting: StudySetting


def design(rig: StudyRig = TAGUCHI_RIG, radius_mm: float = TAGUCHI_RADIUS_MM) -> list[DesignPoint]:
    """The 16 x 4 renders: each L16 row under each BMI x skin-type condition (module docstring)."""
    noise_rows = l4_array()[:, 1:]
    points = []
    for run, row in enumerate(l16_array(), start=1):
        control = {f.field: f.levels[level] for f, level in zip(CONTROL_FACTORS, row)}
        power = control.pop("led_power_mW")
        for noise, noise_row in enumerate(noise_rows, start=1):
            bmi, fitzpatrick = (f.levels[level] for f, level in zip(NOISE_FACTORS, noise_row))
            setting = StudySetting(**control, led_power_mW_sr=radiant_intensity_mW_sr(power), bmi=bmi,
                                   fitzpatrick=int(fitzpatrick), depth_mm=mid_fat_depth_mm(bmi, rig),
                                   radius_mm=radius_mm)
            points.append(DesignPoint(run, noise, tuple(int(v) for v in row), tuple(int(v) for v in noise_row),
                                      setting))
    return points


@dataclass(frozen=True)
class FactorEffect:
    """Main effect of one control factor on the per-run SN: mean and SD of SN at each level, range
    (max - min of the means), rank by range (1 = largest), best level (index) and the share (%) of
    the SN sum of squares this factor explains."""

    factor: Factor
    level_means: tuple[float, ...]
    level_sds: tuple[float, ...]
    delta: float
    rank: int
    best_level: int
    contribution_pct: float


def main_effects(sn: Sequence[float], array: np.ndarray, factors: Sequence[Factor] = CONTROL_FACTORS) -> list[FactorEffect]:
    """Main effects of `factors` (the columns of `array`, levels 0..k-1) on the run SNs `sn`."""
    sn = np.asarray(sn, dtype=float)
    if sn.shape != (len(array),) or not np.all(np.isfinite(sn)):
        raise ValueError(f"sn: need one finite SN per run ({len(array)}), got {sn.tolist()}")
    grand = sn.mean()
    total = float(np.sum((sn - grand) ** 2))
    raw = []
    for column, factor in enumerate(factors):
        groups = [sn[array[:, column] == level] for level in range(len(factor.levels))]
        means = np.array([g.mean() for g in groups])
        sds = np.array([g.std(ddof=1) if g.size > 1 else 0.0 for g in groups])
        ss = float(sum(g.size * (m - grand) ** 2 for g, m in zip(groups, means)))
        raw.append((factor, means, sds, ss))
    deltas = [float(np.ptp(means)) for _, means, _, _ in raw]
    order = np.argsort(deltas)[::-1]
    ranks = np.empty(len(raw), int)
    ranks[order] = np.arange(1, len(raw) + 1)
    return [FactorEffect(factor, tuple(means.tolist()), tuple(sds.tolist()), delta, int(rank), int(np.argmax(means)),
                         100 * ss / total if total > 0 else 0.0)
            for (factor, means, sds, ss), delta, rank in zip(raw, deltas, ranks)]


@dataclass(frozen=True)
class AnovaRow:
    """One-way ANOVA of a response over the levels of one factor."""

    factor: str
    df_between: int
    df_within: int
    ss_between: float
    ss_within: float
    f: float
    p: float


def one_way_anova(frame: pd.DataFrame, factor: str, response: str) -> AnovaRow:
    """One-way ANOVA (statsmodels OLS on C(factor), `anova_lm`) of column `response` over `factor`."""
    for column in (factor, response):
        if column not in frame:
            raise ValueError(f"{column}: not a column of the table; columns are {list(frame.columns)}")
    data = frame[[factor, response]].rename(columns={factor: "level", response: "y"})
    if data["level"].nunique() < 2:
        raise ValueError(f"{factor}: needs at least two levels for an ANOVA")
    table = anova_lm(ols("y ~ C(level)", data=data).fit())
    between, within = table.iloc[0], table.iloc[1]
    return AnovaRow(factor, int(between["df"]), int(within["df"]), float(between["sum_sq"]),
                    float(within["sum_sq"]), float(between["F"]), float(between["PR(>F)"]))


def tukey_pairs(frame: pd.DataFrame, factor: str, response: str, alpha: float = 0.05) -> list[tuple]:
    """Tukey HSD (statsmodels) pairs of `factor` levels whose `response` means differ at `alpha`:
    (level a, level b, mean difference b - a, adjusted p)."""
    result = pairwise_tukeyhsd(frame[response].to_numpy(float), frame[factor].to_numpy(), alpha=alpha)
    pairs = itertools.combinations(result.groupsunique.tolist(), 2)  # statsmodels' pair order
    return [(a, b, float(d), float(p)) for (a, b), d, p, rejected in
            zip(pairs, result.meandiffs, result.pvalues, result.reject) if rejected]

"""Paper 2's population numbers from the per-subject records of `paper2.run_population`: the fraction
of subjects with at least one, two or all three major veins detected (overall, by BMI group and by
Fitzpatrick group), per-vein detection counts, the normalised path length γ and its multiple
regression on BMI and skin type, and the paired NIR-vs-visible comparison (McNemar's exact test).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import statsmodels.api as sm
from statsmodels.stats.contingency_tables import mcnemar

__all__ = ["OUTCOMES", "BMI_GROUPS", "FITZPATRICK_GROUPS", "PAPER2_REFERENCE", "detected_count", "path_length_ratio",
           "fractions", "group_labels", "group_fractions", "vein_counts", "regression", "nir_vs_visible", "contrast_sweep"]

#: BMI groups (kg/m², [lo, hi)): the paper's Supplementary Fig. 5 uses 4 groups whose edges are only
#: drawn; these are the WHO normal / overweight / obese cuts with 22 (the paper's Taguchi level) added.
BMI_GROUPS = ((0.0, 22.0), (22.0, 25.0), (25.0, 30.0), (30.0, math.inf))
#: Fitzpatrick groups: the paper's three (Supplementary Fig. 5), read as I-II, III-IV, V-VI.
FITZPATRICK_GROUPS = ((1, 2), (3, 4), (5, 6))
#: The paper's numbers given as text (101 subjects, the device under 940 nm light, and the
#: phlebotomist); the visible-light results are only drawn (Supplementary Fig. 5).
PAPER2_REFERENCE = {
    "subjects": 101,
    "device_nir": {"at_least_1": 99 / 101, "all_3": 81 / 101,
                   "vein_counts": {"median_cubital": 92, "cephalic": 75, "basilic": 61}},
    "phlebotomist": {"at_least_1": 76 / 101, "all_3": 51 / 101},
    "regression_adjusted_r2": 0.692,
}


#: The per-vein path lengths a subject record holds: segmented by the paper's chain (the headline),
#: segmented on the vein-free twin's frame (chance), and the known-location observer's.
OUTCOMES = ("detected_mm", "chance_mm", "observer_mm")


def detected_count(record: dict[str, Any], band: str, key: str = "detected_mm") -> int:
    """Number of the subject's veins detected in `band` (e.g. "940") by the `key` path (`OUTCOMES`)."""
    return sum(v[key] > 0 for v in record["bands"][band]["veins"].values())


def path_length_ratio(record: dict[str, Any], band: str, forearm_length_mm: float) -> float:
    """γ: the detected path of all veins (mm) over the forearm length (mm)."""
    return sum(v["detected_mm"] for v in record["bands"][band]["veins"].values()) / forearm_length_mm


def fractions(records: Sequence[dict[str, Any]], band: str, key: str = "detected_mm") -> dict[str, float]:
    """Fraction of subjects with at least 1, at least 2 and all veins detected (by the `key` path),
    and the subject count."""
    counts = np.array([detected_count(r, band, key) for r in records])
    n_veins = len(records[0]["bands"][band]["veins"]) if records else 0
    if not len(counts):
        return {"at_least_1": math.nan, "at_least_2": math.nan, "all_3": math.nan, "n": 0}
    return {"at_least_1": float(np.mean(counts >= 1)), "at_least_2": float(np.mean(counts >= 2)),
            "all_3": float(np.mean(counts >= n_veins)), "n": int(len(counts))}


def _bmi_label(lo: float, hi: float) -> str:
    return f"< {hi:g}" if lo <= 0 else (f">= {lo:g}" if math.isinf(hi) else f"{lo:g}-{hi:g}")


def _type_label(group: tuple[int, ...]) -> str:
    return "-".join(("I", "II", "III", "IV", "V", "VI")[t - 1] for t in group)


def group_labels() -> dict[str, list[str]]:
    """The BMI and Fitzpatrick group labels of `group_fractions`, in increasing order."""
    return {"bmi": [_bmi_label(lo, hi) for lo, hi in BMI_GROUPS], "fitzpatrick": [_type_label(g) for g in FITZPATRICK_GROUPS]}


def group_fractions(records: Sequence[dict[str, Any]], band: str) -> dict[str, dict[str, dict[str, float]]]:
    """`fractions` per BMI group and per Fitzpatrick group (labels -> fractions)."""
    by_bmi = {_bmi_label(lo, hi): fractions([r for r in records if lo <= r["bmi"] < hi], band) for lo, hi in BMI_GROUPS}
    by_type = {_type_label(group): fractions([r for r in records if r["fitzpatrick"] in group], band)
               for group in FITZPATRICK_GROUPS}
    return {"bmi": by_bmi, "fitzpatrick": by_type}


def vein_counts(records: Sequence[dict[str, Any]], band: str) -> dict[str, int]:
    """How many subjects had each vein detected."""
    names = records[0]["bands"][band]["veins"] if records else {}
    return {name: int(sum(r["bands"][band]["veins"][name]["detected_mm"] > 0 for r in records)) for name in names}


def regression(records: Sequence[dict[str, Any]], band: str, forearm_length_mm: float) -> dict[str, Any]:
    """Least-squares γ = b0 + b_BMI·BMI + b_FST·type (statsmodels OLS): coefficients, two-tailed
    p-values, R² and adjusted R² (NaN when γ does not vary)."""
    gamma = np.array([path_length_ratio(r, band, forearm_length_mm) for r in records])
    design = sm.add_constant(np.column_stack([[r["bmi"] for r in records], [r["fitzpatrick"] for r in records]]))
    if len(records) < 4 or np.ptp(gamma) == 0:
        nan = {"const": math.nan, "bmi": math.nan, "fitzpatrick": math.nan}
        return {"coefficients": nan, "p_values": dict(nan), "r2": math.nan, "r2_adjusted": math.nan,
                "mean_gamma": float(np.mean(gamma)) if len(gamma) else math.nan}
    fit = sm.OLS(gamma, design).fit()
    names = ("const", "bmi", "fitzpatrick")
    return {"coefficients": dict(zip(names, map(float, fit.params))), "p_values": dict(zip(names, map(float, fit.pvalues))),
            "r2": float(fit.rsquared), "r2_adjusted": float(fit.rsquared_adj), "mean_gamma": float(np.mean(gamma))}


def nir_vs_visible(records: Sequence[dict[str, Any]], nir: str, visible: str) -> dict[str, dict[str, float]]:
    """Paired comparison per outcome (at least 1, 2, all veins): subjects detected under NIR only and
    visible only, and McNemar's exact two-tailed p-value."""
    n_veins = len(records[0]["bands"][nir]["veins"]) if records else 0
    out = {}
    for key, need in (("at_least_1", 1), ("at_least_2", 2), ("all_3", n_veins)):
        a = np.array([detected_count(r, nir) >= need for r in records])
        b = np.array([detected_count(r, visible) >= need for r in records])
        table = [[int(np.sum(a & b)), int(np.sum(a & ~b))], [int(np.sum(~a & b)), int(np.sum(~a & ~b))]]
        p = float(mcnemar(table, exact=True).pvalue) if table[0][1] + table[1][0] > 0 else 1.0
        out[key] = {"nir_only": table[0][1], "visible_only": table[1][0], "p_value": p}
    return out


def contrast_sweep(records: Sequence[dict[str, Any]], band: str, thresholds: Sequence[float]) -> dict[str, list[float]]:
    """The fractions of `fractions` if a vein needed only its rendered shadow ≥ each threshold
    (every visible vein; the photon-budget and Monte Carlo terms of the rule left out)."""
    out: dict[str, list[float]] = {"threshold": list(map(float, thresholds)), "at_least_1": [], "at_least_2": [], "all_3": []}
    for threshold in thresholds:
        counts = np.array([sum(v["visible_mm"] > 0 and v["shadow"] >= threshold
                               for v in r["bands"][band]["veins"].values()) for r in records])
        n_veins = len(records[0]["bands"][band]["veins"])
        out["at_least_1"].append(float(np.mean(counts >= 1)))
        out["at_least_2"].append(float(np.mean(counts >= 2)))
        out["all_3"].append(float(np.mean(counts >= n_veins)))
    return out

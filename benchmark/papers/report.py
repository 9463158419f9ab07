"""`results/papers/README.md`: both papers' tables beside the synthetic numbers, with agree /
disagree verdicts computed from the numbers and the reasons, and the list of figures."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from render.io import write_text

from .paper2_tables import PAPER2_REFERENCE, group_labels

__all__ = ["readme", "verdict", "fmt", "fmt_p"]

_SCENE_TEST = {"fernandez2017-hand-dorsum": "1 (hand)", "fernandez2017-wrist": "2 (wrist)",
               "fernandez2017-forearm": "3 (forearm)"}
_METHOD = {"fernandez2017_max_curvature": "adapted max. curvature", "fernandez2017_kmeans": "k-means"}


def fmt(value: Any, digits: int = 1, percent: bool = False) -> str:
    """A number for a table: fixed digits, '–' for None/NaN, optionally ×100 with '%'."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if percent:
        return f"{100 * value:.{digits}f} %"
    return f"{value:.{digits}f}"


def fmt_p(value: float) -> str:
    """A p-value: 'p < 0.001' below that, else 'p = ' and three decimals."""
    return "p < 0.001" if isinstance(value, float) and value < 0.001 else f"p = {fmt(value, 3)}"


def verdict(agrees: bool) -> str:
    return "**agrees**" if agrees else "**disagrees**"


def _table1(rows: list[dict[str, Any]]) -> list[str]:
    lines = ["| test | method | TP (eq. 5) synthetic / paper | accuracy (eq. 6) synthetic / paper | "
             "error rate (eq. 7) synthetic / paper | sensitivity | true vein share of scored pixels | "
             "rendered vein shadow |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {_SCENE_TEST.get(r['scene'], r['scene'])} | {_METHOD.get(r['method'], r['method'])} | "
                     f"{fmt(r['tp_percent'])} / {fmt(r['paper_tp_percent'])} | "
                     f"{fmt(r['accuracy_percent'])} / {fmt(r['paper_accuracy_percent'])} | "
                     f"{fmt(r['error_rate_percent'])} / {fmt(r['paper_error_rate_percent'])} | "
                     f"{fmt(r['sensitivity_percent'])} | {fmt(r['vein_fraction_percent'])} | "
                     f"{fmt(r['vein_shadow_percent'])} |")
    return lines


def _table1_verdicts(rows: list[dict[str, Any]]) -> list[str]:
    by_scene: dict[str, dict[str, dict[str, Any]]] = {}
    for r in rows:
        by_scene.setdefault(r["scene"], {})[r["method"]] = r
    pairs = [v for v in by_scene.values() if len(v) == 2]
    mc, km = "fernandez2017_max_curvature", "fernandez2017_kmeans"
    tp_order = sum(p[km]["tp_percent"] > p[mc]["tp_percent"] for p in pairs)
    acc_order = sum(p[mc]["accuracy_percent"] > p[km]["accuracy_percent"] for p in pairs)
    accuracies = [r["accuracy_percent"] for r in rows]
    lines = [
        f"- Paper: k-means has the much higher TP rate (72-87 % vs 16-22 %). Synthetic: k-means higher in "
        f"{tp_order} of {len(pairs)} scenes: {verdict(tp_order == len(pairs))}.",
        f"- Paper: maximum curvature has the slightly higher accuracy and lower error rate in every test. Synthetic: "
        f"in {acc_order} of {len(pairs)} scenes: {verdict(acc_order == len(pairs))}.",
        f"- Paper: accuracy 96-97 % everywhere. Synthetic: {fmt(min(accuracies))}-{fmt(max(accuracies))} %: "
        f"{verdict(min(accuracies) >= 95.0)}.",
    ]
    return lines


def _axis_rows(label: str, errors: dict[str, Any]) -> list[str]:
    out = []
    for axis in "xyz":
        e = errors.get(axis)
        if e is None:
            out.append(f"| {label} | {axis} | – | – | – | – |")
            continue
        out.append(f"| {label} | {axis} | {fmt(e['min_abs_mm'])} | {fmt(e['max_abs_mm'])} | {fmt(e['mean_abs_mm'])} | "
                   f"{fmt(e.get('bias_mm'))} |")
    return out


def _table2(table: dict[str, Any]) -> list[str]:
    lines = ["| points | axis | min (mm) | max (mm) | mean abs. (mm) | signed bias (mm) |", "|---|---|---:|---:|---:|---:|"]
    lines += _axis_rows("paper 1, 10 control points × 3 tests", table["paper"])
    n = table["control_points"]["points"]
    lines += _axis_rows(f"synthetic control points (n = {n})", table["control_points"])
    lines += _axis_rows(f"synthetic, z after skin offset calibration ({fmt(table['skin_z_offset_mm'])} mm)",
                        table["control_points_skin_calibrated"])
    lines += _axis_rows(f"synthetic k-means vein pixels (n = {table['vein_pixels']['points']})", table["vein_pixels"])
    for scene, errors in sorted(table["per_scene"].items(), key=lambda item: _SCENE_TEST.get(item[0], item[0])):
        lines += _axis_rows(f"synthetic control points, test {_SCENE_TEST.get(scene, scene)}", errors)
    return lines


def _table2_verdicts(table: dict[str, Any]) -> list[str]:
    ours, paper = table["control_points"], table["paper"]
    if "x" not in ours:
        return ["- No control point mapped to a valid TOF pixel."]
    lines = []
    for axis in "xyz":
        ratio = ours[axis]["mean_abs_mm"] / paper[axis]["mean_abs_mm"]
        lines.append(f"- {axis}: mean absolute error {fmt(ours[axis]['mean_abs_mm'])} mm vs the paper's "
                     f"{fmt(paper[axis]['mean_abs_mm'])} mm ({fmt(ratio, 1)}×): {verdict(0.5 <= ratio <= 2.0)} "
                     f"(agreement: within a factor 2).")
    z_largest = ours["z"]["max_abs_mm"] >= max(ours["x"]["max_abs_mm"], ours["y"]["max_abs_mm"])
    lines.append(f"- Paper: the largest errors are along z (optical axis, 9.9 mm). Synthetic: "
                 f"{verdict(z_largest)}; the signed z bias is {fmt(ours['z']['bias_mm'])} mm (TOF surface deeper than "
                 f"the skin when positive).")
    return lines


def _fraction_rows(summary: dict[str, Any]) -> list[str]:
    ref_d, ref_p = PAPER2_REFERENCE["device_nir"], PAPER2_REFERENCE["phlebotomist"]
    overall, test = summary["overall"], summary["nir_vs_visible"]
    lines = ["| outcome | paper: device 940 nm | paper: phlebotomist | synthetic 940 nm | synthetic 470 nm | "
             "NIR-only / VIS-only subjects | McNemar's exact test |", "|---|---:|---:|---:|---:|---:|---:|"]
    for key, label in (("at_least_1", "≥ 1 of 3 veins"), ("at_least_2", "≥ 2 of 3 veins"), ("all_3", "all 3 veins")):
        lines.append(f"| {label} | {fmt(ref_d.get(key), percent=True)} | {fmt(ref_p.get(key), percent=True)} | "
                     f"{fmt(overall['940'][key], percent=True)} | {fmt(overall['470'][key], percent=True)} | "
                     f"{test[key]['nir_only']} / {test[key]['visible_only']} | {fmt_p(test[key]['p_value'])} |")
    return lines


def _outcome_rows(summary: dict[str, Any]) -> list[str]:
    """Segmented, chance and observer fractions side by side per band (subjects with >= 1 / all veins)."""
    outcomes = summary.get("outcomes")
    if not outcomes:
        return []
    names = {"detected_mm": "paper's chain on the frame", "chance_mm": "same chain on the vein-free frame (chance)",
             "observer_mm": "known-location observer"}
    lines = ["| detection | 940 nm: ≥ 1 / ≥ 2 / all 3 | 470 nm: ≥ 1 / ≥ 2 / all 3 |", "|---|---:|---:|"]
    for key, label in names.items():
        cells = [" / ".join(fmt(outcomes[b][key][k], percent=True) for k in ("at_least_1", "at_least_2", "all_3"))
                 for b in ("940", "470")]
        lines.append(f"| {label} | {cells[0]} | {cells[1]} |")
    return lines


def _vein_rows(summary: dict[str, Any], n: int) -> list[str]:
    ref = PAPER2_REFERENCE["device_nir"]["vein_counts"]
    lines = ["| vein | paper: segmented, 940 nm (of 101) | synthetic 940 nm (of " + str(n) + ") | synthetic 470 nm |",
             "|---|---:|---:|---:|"]
    for name in sorted(summary["vein_counts"]["940"], key=lambda v: -ref.get(v, 0)):
        lines.append(f"| {name.replace('_', ' ')} | {ref.get(name, '–')} | {summary['vein_counts']['940'][name]} | "
                     f"{summary['vein_counts']['470'][name]} |")
    return lines


def _group_rows(summary: dict[str, Any]) -> list[str]:
    lines = ["| group | n | 940 nm: ≥ 1 / ≥ 2 / all 3 | 470 nm: ≥ 1 / ≥ 2 / all 3 |", "|---|---:|---:|---:|"]
    for kind, title in (("bmi", "BMI"), ("fitzpatrick", "Fitzpatrick")):
        for group in group_labels()[kind]:
            nir, vis = summary["groups"]["940"][kind][group], summary["groups"]["470"][kind][group]
            cells = [" / ".join(fmt(f[k], 0, percent=True) for k in ("at_least_1", "at_least_2", "all_3")) for f in (nir, vis)]
            lines.append(f"| {title} {group} | {nir['n']} | {cells[0]} | {cells[1]} |")
    return lines


def _regression_rows(summary: dict[str, Any]) -> list[str]:
    lines = ["| band | mean γ | BMI coefficient (per kg/m²), p | Fitzpatrick coefficient (per type), p | adjusted R² |",
             "|---|---:|---:|---:|---:|"]
    for band in ("940", "470"):
        fit = summary["regression"][band]
        c, p = fit["coefficients"], fit["p_values"]
        lines.append(f"| {band} nm | {fmt(fit['mean_gamma'], 3)} | {fmt(c['bmi'], 4)}, {fmt_p(p['bmi'])} | "
                     f"{fmt(c['fitzpatrick'], 4)}, {fmt_p(p['fitzpatrick'])} | {fmt(fit['r2_adjusted'], 2)} |")
    lines.append("| paper (device, NIR) | – (Fig. 4a) | negative, p < 0.05 | negative, p < 0.05 | 0.69 |")
    return lines


def _paper2_verdicts(summary: dict[str, Any]) -> list[str]:
    overall, test, fits = summary["overall"], summary["nir_vs_visible"], summary["regression"]
    nir_better = all(overall["940"][k] > overall["470"][k] and test[k]["p_value"] < 0.05
                     for k in ("at_least_1", "at_least_2", "all_3"))
    ref = PAPER2_REFERENCE["device_nir"]
    counts = summary["vein_counts"]["940"]
    order = sorted(counts, key=counts.get, reverse=True)
    paper_order = sorted(ref["vein_counts"], key=ref["vein_counts"].get, reverse=True)
    nir = fits["940"]
    bmi_neg = nir["coefficients"]["bmi"] < 0 and nir["p_values"]["bmi"] < 0.05
    fst_neg = nir["coefficients"]["fitzpatrick"] < 0 and nir["p_values"]["fitzpatrick"] < 0.05
    return [
        f"- NIR (940 nm) detects significantly more subjects' veins than visible light (470 nm) at ≥ 1, ≥ 2 and "
        f"all 3 veins (paper: Supplementary Fig. 5d): {verdict(nir_better)}.",
        f"- Fraction with ≥ 1 vein at 940 nm: {fmt(overall['940']['at_least_1'], percent=True)} vs the paper's "
        f"{fmt(ref['at_least_1'], percent=True)}: {verdict(abs(overall['940']['at_least_1'] - ref['at_least_1']) <= 0.10)} "
        f"(agreement: within 10 points); all 3 veins: {fmt(overall['940']['all_3'], percent=True)} vs "
        f"{fmt(ref['all_3'], percent=True)}: {verdict(abs(overall['940']['all_3'] - ref['all_3']) <= 0.10)}.",
        f"- Per-vein order at 940 nm: synthetic {' > '.join(order)}, paper {' > '.join(paper_order)}: "
        f"{verdict(order == paper_order)}.",
        f"- γ falls with BMI at 940 nm (paper: significant): coefficient {fmt(nir['coefficients']['bmi'], 4)} per "
        f"kg/m², {fmt_p(nir['p_values']['bmi'])}: {verdict(bmi_neg)}.",
        f"- γ falls with Fitzpatrick type at 940 nm (paper: significant): coefficient "
        f"{fmt(nir['coefficients']['fitzpatrick'], 4)} per type, {fmt_p(nir['p_values']['fitzpatrick'])}: "
        f"{verdict(fst_neg)}.",
    ]

_DEPTH_BINS_MM = ((0.0, 3.2), (3.2, 4.0), (4.0, 5.0), (5.0, math.inf))


def _shadow_rows(records: list[dict[str, Any]]) -> list[str]:
    """Median rendered shadow (and median Monte Carlo SE) by vein depth, per band."""
    lines = ["| vein centre depth | veins | 940 nm: median δ (median SE) | 470 nm: median δ (median SE) |",
             "|---|---:|---:|---:|"]
    for lo, hi in _DEPTH_BINS_MM:
        cells, count = [], 0
        for band in ("940", "470"):
            values = [(v["shadow"], v["shadow_se"]) for r in records for name, v in r["bands"][band]["veins"].items()
                      if lo <= r["layers_mm"][name] < hi and v["visible_mm"] > 0 and math.isfinite(v["shadow"])]
            count = len(values)
            if values:
                shadow, se = (sorted(x)[len(x) // 2] for x in zip(*values))
                cells.append(f"{100 * shadow:.2f} % ({100 * se:.2f} %)")
            else:
                cells.append("–")
        label = f"< {hi:g} mm" if lo == 0 else (f">= {lo:g} mm" if math.isinf(hi) else f"{lo:g}-{hi:g} mm")
        lines.append(f"| {label} | {count} | {cells[0]} | {cells[1]} |")
    return lines


def _beyond_chance(summary: dict, band: str) -> str:
    """Which outcomes the chain reaches more often on the frames than on the vein-free twins."""
    outcomes = summary["outcomes"][band]
    labels = {"at_least_1": "≥ 1", "at_least_2": "≥ 2", "all_3": "all 3"}
    above = [f"{labels[k]} veins {100 * outcomes['detected_mm'][k]:.1f} % vs {100 * outcomes['chance_mm'][k]:.1f} %"
             for k in labels if outcomes["detected_mm"][k] > outcomes["chance_mm"][k] + 0.5 / outcomes["detected_mm"]["n"]]
    return ("beats its chance level only at " + "; ".join(above)) if above else "equals its chance level on every outcome"


def _electron_range(subjects: list[dict]) -> str:
    medians = [np.median([s["bands"]["940"]["skin_electrons"] for s in subjects if s["fitzpatrick"] == f])
               for f in sorted({s["fitzpatrick"] for s in subjects})]
    return f"{min(medians):,.0f}–{max(medians):,.0f}"


def _paper2_why(summary: dict, subjects: list[dict]) -> list[str]:
    """The explanation under paper 2's tables, its comparisons with chance measured from `summary`."""
    return [
        f"Why: read the chain's rates against its chance level (the same chain and scoring on the vein-free twin "
        f"frame). At 470 nm the chain {_beyond_chance(summary, '470')}: blood and melanin absorb strongly and "
        "scattering is high, so light returns from the first ~0.5 mm, the rendered shadow of a vein 3 mm or deeper is "
        "~0 (table above) and the known-location observer finds nothing; what the chain reports there is sensor "
        "noise and shading that its skeleton happens to cover. The chance level is high because the scoring "
        "is lenient: one 1 cm step whose samples lie half within 3 mm of any skeleton branch counts a vein, and the "
        "chain's skeleton covers much of the skin (it segments noise ridges as well as veins), so "
        "'≥ 1 vein' says nothing about veins here, and the paper's 98 % (a phlebotomist's check) cannot be compared "
        f"with it. At 940 nm the chain {_beyond_chance(summary, '940')}; the shadow falls by about half per "
        "millimetre of depth and depth grows with BMI in our population, so γ falls with BMI as in the paper. "
        "Melanin absorbs little at 940 nm and sits in a 75 µm epidermis crossed by all light alike, so it scales the "
        "image more than the vein contrast, and the auto-exposure restores the photon budget (median skin signal "
        f"{_electron_range(subjects)} e⁻ per pixel across the six types at 940 nm), so our model has no strong "
        "skin-type mechanism: its 940 nm coefficient above is small and should be read with its p value (the paper "
        "does not say what caused its own). Our shadows are weaker than the device's veins "
        "appear (the model's dermis and fat scatter and absorb more between the vein and the camera, or the "
        "subjects' veins were shallower and wider, e.g. under a tourniquet), which is why 'all 3 veins' stays below "
        "the paper's 80 %.",
    ]


def _population_facts(records: list[dict[str, Any]], summary: dict[str, Any], rule: dict[str, Any],
                      max_exposure_s: float) -> list[str]:
    """Numbers the explanation rests on: the photon-budget term, BMI by skin-type group, and the
    threshold at which the paper's '≥ 1 vein' fraction would be reached."""
    thresholds = [v["threshold"] for r in records for b in r["bands"].values() for v in b["veins"].values()
                  if math.isfinite(v["threshold"])]
    lowest = min(b["skin_electrons"] for r in records for b in r["bands"].values())
    capped = sum(b["exposure_s"] >= max_exposure_s * (1 - 1e-9) for r in records for b in r["bands"].values())
    groups = []
    for group in ((1, 2), (3, 4), (5, 6)):
        bmi = [r["bmi"] for r in records if r["fitzpatrick"] in group]
        if bmi:
            groups.append(f"{'-'.join(('I', 'II', 'III', 'IV', 'V', 'VI')[t - 1] for t in group)}: {sum(bmi) / len(bmi):.1f}")
    sweep = summary["threshold_sweep"]
    reach = [t for t, f in zip(sweep["threshold"], sweep["at_least_1"]) if f >= PAPER2_REFERENCE["device_nir"]["at_least_1"]]
    return [
        f"- Photon budget: the lowest median skin signal was {lowest:.0f} e- per pixel ({capped} band images at the "
        f"exposure cap); the rule's threshold ranged {100 * min(thresholds):.2f}-{100 * max(thresholds):.2f} %, so the "
        f"{100 * rule['min_contrast']:g} % contrast threshold, not the sensor noise, decided every step.",
        f"- Mean BMI by skin-type group (kg/m²): {', '.join(groups)}.",
        "- The paper's ≥ 1 vein fraction (98 %) would be reached with a contrast threshold of "
        + (f"{100 * max(reach):.2f} % or less (without the Monte Carlo term)." if reach else "none of those swept."),
    ]


def _reused(context: dict[str, Any], paper1: dict[str, Any], paper2: dict[str, Any]) -> str:
    """Which paper `veinbench papers --only` took from an earlier run, and that run's code version."""
    reused = context.get("reused")
    if not reused:
        return ""
    earlier = (paper1 if reused == "paper1" else paper2)["context"]
    return f" ({reused.replace('paper', 'paper ')} from an earlier run, code {earlier['code_version']})"


def readme(path: str | Path, paper1: dict[str, Any], paper2: dict[str, Any], context: dict[str, Any]) -> None:
    """Write the README (module docstring) from the two JSON documents of `reproduce`."""
    s1, s2 = paper1["settings"], paper2["settings"]
    summary = paper2["summary"]
    n = len(paper2["subjects"])
    rule = s2["rule"]
    pop = s2["population"]
    quick = ("\n> **Quick run** (`--quick`): tiny sizes for tests; these numbers only show that the pipeline runs.\n"
             if context["quick"] else "")
    lines = [
        "# Reproducing paper 1 (Fernández & Armada 2017) and paper 2 (Chen et al. 2013) on synthetic data",
        quick,
        "Regenerate everything in this folder with one command (from the repository root):",
        "",
        "```",
        "veinbench papers --out results/papers          # the committed run",
        "veinbench papers --out papers-quick --quick    # a tiny smoke run (~2 min)",
        "```",
        "",
        f"This run: {fmt(context['seconds'] / 60)} min on `{context['machine']}` (code {context['code_version']}); "
        f"paper 1 {fmt(paper1['seconds'])} s, paper 2 {fmt(paper2['seconds'])} s{_reused(context, paper1, paper2)}. "
        "Numbers: `paper1.json`, `paper2.json` "
        "(settings, tables, every subject). The renders are Monte Carlo path tracing with the similarity relation "
        "(error ≤ ~1 %, `results/interface_error.md`), one band at the LED peak (the monochromatic limit of the "
        "LED × filter × QE quadrature).",
        "",
        "## How the synthetic images are made (both papers)",
        "",
        "Every frame comes from the `kernel` image estimator (`render/kernel_image.py`): Monte Carlo tables of "
        "the skin (its reflectance kernel and each vein's shadow profile, tallied by the validated walk) reused by "
        "every pixel, so a frame's render noise (~0.1-0.3 % per pixel) lies below the camera's own shot noise and "
        "the papers' detectors see the veins, not the renderer (`results/kernel_validation.md`: unbiased against "
        "the brute-force walk on six scenes). The vein-free twin of each frame comes from the same tables "
        "(`benchmark/papers/twin_render.py`), so each vein's rendered shadow is measured without the kernel's "
        "noise. The sensor models (EMVA 1288) then add real camera noise.",
        "",
        "## Paper 1: SWIR + TOF vein localisation (Fernández & Armada 2017)",
        "",
        f"Scenes `{', '.join(s1['scenes'])}`; SWIR at {s1['swir_scale']:g} × 636×508 px; "
        f"TOF SR4000 176×144 px, {1000 * s1['tof_exposure_s']:.1f} ms integration; kernel tables of "
        f"{s1['kernel']['kernel_photons']:,} + {s1['kernel']['profile_photons_per_bin']:,} photons per profile bin. Detection: "
        "`fernandez2017_max_curvature` and `fernandez2017_kmeans` on the whole SWIR frame (Otsu, 10/15 px background "
        "dilations, CLAHE, 1 % saturation; pixel lengths × the SWIR scale). Scored as the paper did, inside the "
        "segmentation's own mask (the AND of its two masks), but against the exact geometric vein mask (pixels whose "
        "ray meets a vein tube) instead of hand labels.",
        "",
        "### Table 1: detection performance (per cent)",
        "",
        *_table1(paper1["table1"]),
        "",
        "Test 3's TP rates are not legible in the stored text of the paper (–).",
        "",
        *_table1_verdicts(paper1["table1"]),
        "",
        "Why: (1) our vein contrast is low: the preset veins lie 2.2-3.7 mm deep (under the hand's 2.2 mm dermis, or in "
        "the wrist and forearm fat) and their rendered shadows (last column) are a few per cent, weaker than the illumination fall-off across "
        "the limb, so the 3-cluster k-means labels the darker limb edges as its 'vein' cluster (its sensitivity is "
        "high, its TP rate low) while the paper's SWIR images showed veins as the darkest structures; (2) the truth "
        "is the exact vein-tube projection, thinner than the diffuse shadow a labeller marks, so every method's TP "
        "rate is penalised for the shadow's halo; (3) the accuracy is dominated by the true-negative pixels: our "
        "scored regions are small crops of the limb where veins cover 7-15 % of the pixels, so any false "
        "positive area costs more accuracy than in the paper's frames.",
        "",
        "Figure: `paper1_segmentations.png` (frame, truth, both segmentations per scene).",
        "",
        "### Table 2: position errors of the 3-D registered data",
        "",
        f"Registration: {paper1['registration']['pairs']} control-point pairs over the scenes (the paper: 5 pairs in "
        f"each of 20 scenes), hand-picking error σ = {s1['picking_sigma_px']} px, RANSAC with scale "
        f"(ε = {s1['ransac_threshold_px']} px): {paper1['registration']['inliers']} inliers, scale "
        f"{fmt(paper1['registration']['scale'], 3)}, rotation {fmt(math.degrees(paper1['registration']['rotation_rad']), 2)}°. "
        f"Then {s1['control_points_per_scene']} further control points per scene (the paper's ten measured points) "
        "are mapped from their SWIR pixel onto the TOF xyz image and compared with their true position in the TOF "
        "camera frame (x ≈ across the limb, y ≈ along it, z = the TOF optical axis).",
        "",
        *_table2(paper1["table2"]),
        "",
        *_table2_verdicts(paper1["table2"]),
        "",
        "Why: the TOF camera sees light that travelled under the skin, so the phase of its return is delayed and "
        "the measured surface lies too deep: ~5 mm at 850 nm on the flat hand (test 1's signed z bias), as on a flat "
        "forearm patch at 1 m (4.9 ± 0.2 mm, `tests/render/test_tof_render.py`, checked against an independent Monte "
        "Carlo in `tests/render/test_tof_independent.py`). A distance calibration on a target, as the paper did "
        "([33]), does not remove that delay; an offset calibrated on skin removes the bias but not the spread (the "
        "calibrated row subtracts the mean z error of the registration points). Along each TOF pixel ray a too-long "
        "distance also shifts x and y in proportion to the ray's slope (the TOF camera sits 90 mm beside the SWIR "
        "camera, so x shifts by ~0.2 × the z error), which is much of the synthetic x error. The 2-D similarity "
        "from the control points is exact only for skin at the depth of the points it was fitted to, so on the "
        "curved wrist and forearm, points off the limb's crest map to neighbouring TOF pixels and, near the "
        "silhouette, onto the table (flying pixels): the maximum errors, and mean z errors about twice the hand's "
        "(compare the planar hand's rows with the wrist's and forearm's). The paper's smaller z errors (3.1 mm mean "
        "absolute, against our 5.3 mm on the hand) suggest its skin sat closer to its calibration, or that real skin "
        "delays the 850 nm return less than our tissue model. Along y (the limb's axis, at right angles to the "
        "cameras' 90 mm offset) neither effect acts, so our y errors stay below the paper's, which also hold its "
        "hand-measured ground truth's own errors (the paper's Discussion).",
        "",
        "Until December 2026 this table read a z bias of 16.6 mm: the renderer averaged the distance from each "
        "skin exit to the LED with a weight other than the light's (the Fresnel transmittance T was missing from "
        "the distance, adding D(1/T − 1)/2 to the distance at camera distance D: ~6 mm at this rig's 0.4 m, 16 mm "
        "at 1 m). That was fixed (`render/lights.py`) and is guarded by a test that the skin bias does not depend "
        "on the camera's distance.",
        "",
        "Figure: `paper1_position_errors.png`.",
        "",
        "## Paper 2: NIR vs visible vein detection over a virtual population (Chen et al. 2013)",
        "",
        f"{n} subjects (seed {s2['seed']}): Fitzpatrick type uniform over {pop['fitzpatrick_types']}; BMI normal "
        f"{pop['bmi_mean']} ± {pop['bmi_sd']} kg/m² clipped to {list(pop['bmi_range'])}; each vein at its own depth, its "
        f"centre at a uniform fraction {list(pop['depth_fraction_range'])} of the room the subcutaneous fat leaves it "
        "(so veins deepen with BMI, as Park et al. 2023 measured: 4.81 ± 2.17 mm), the fat thickness from the "
        "materials BMI model but at least the widest vein plus margins (scenes refuses a vein that crosses a layer). "
        "Age and sex are not modelled (nothing in the renderer depends on them; the paper found no effect). Each "
        f"subject's `chen2013-forearm-acf` scene is imaged at 940 nm and at 470 nm (LEDs moved to the band; the "
        f"850-1060 nm filter replaced by a {s2['visible_filter_fwhm_nm']:g} nm wide one at 470 nm) by the left stereo "
        f"camera at {s2['scale']:g} × 752×480 px (kernel tables of {s2['kernel']['kernel_photons']:,} + "
        f"{s2['kernel']['profile_photons_per_bin']:,} photons per profile bin), auto-exposure capped at "
        f"{1000 * s2['max_exposure_s']:.1f} ms. The stereo pair's 3-D reconstruction is not run (twice the rendering).",
        "",
        "**What counts as detected** (`benchmark/papers/vein_detection.py`), as the paper ran it: the paper's own "
        "segmentation chain (`chen2013`: difference of Gaussians, low-pass, Hessian vesselness, matched line filter, "
        "local contrast normalisation, Otsu, skeleton; its pixel lengths, set for the full frame, times the camera "
        f"scale) runs on each exposed frame inside the skin eroded by {s2['roi_erosion_mm']:g} mm (the limb's "
        "silhouette is the frame's strongest ridge; the paper's frames were filled by the forearm). In 1 cm steps "
        "along each vein's true centreline (the phlebotomist's markers), a step counts as segmented when at least "
        f"{100 * s2['segmentation']['min_fraction']:g} % of it lies within {s2['segmentation']['tolerance_mm']:g} mm "
        "of the chain's skeleton; a vein is detected when any step is. The same chain on the frame of the vein-free "
        "twin (same sensor noise) gives the chance level: what it 'finds' on those lines with no vein there. γ = "
        f"segmented path / forearm length ({fmt(summary['forearm_length_mm'], 0)} mm). Until December 2026 these "
        "tables came from a known-location observer instead, because frames rendered with the brute-force walk "
        "carried more Monte Carlo noise than vein and the chain found the noise; that observer is kept for "
        "comparison (next table): a step is detected when the rendered shadow δ = 1 − Σ(with veins)/Σ(without) "
        f"minus {rule['mc_sigmas']:g} SE_MC reaches max({100 * rule['min_contrast']:g} %, {rule['rose_k']:g} × the "
        "photon-noise SE).",
        "",
        *_outcome_rows(summary),
        "",
        "### Detection across the population (paper: Results and Supplementary Fig. 5d)",
        "",
        *_fraction_rows(summary),
        "",
        "The paper gives no '≥ 2 veins' number and its visible-light percentages only as a figure.",
        "",
        *_vein_rows(summary, n),
        "",
        "### Trends with BMI and skin type (paper: Fig. 4a, Supplementary Fig. 5b-c)",
        "",
        *_group_rows(summary),
        "",
        *_regression_rows(summary),
        "",
        *_paper2_verdicts(summary),
        "",
        "Rendered shadows by depth (`paper2_shadows.png`):",
        "",
        *_shadow_rows(paper2["subjects"]),
        "",
        *_population_facts(paper2["subjects"], summary, rule, s2["max_exposure_s"]),
        "",
        *_paper2_why(summary, paper2["subjects"]),
        "",
        "Figures: `paper2_detection.png` (fractions), `paper2_trends.png` (γ vs BMI and type), `paper2_groups.png` "
        "(fractions by BMI and type group), `paper2_shadows.png` (rendered shadow vs depth), `paper2_threshold.png` "
        "(outcomes vs the contrast threshold), `paper2_frames.png` (visible and NIR frames of four subjects).",
        "",
    ]
    write_text(path, "\n".join(lines))

"""PNG figures of the reproduced papers (matplotlib, Agg), written atomically."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from benchmark.studies.output import save_figure  # noqa: E402

from .paper1 import METHODS, SceneResult  # noqa: E402
from .paper2 import BandResult  # noqa: E402
from .paper2_tables import PAPER2_REFERENCE, detected_count, group_labels, path_length_ratio  # noqa: E402

__all__ = ["paper1_segmentations", "paper1_position_errors", "paper2_detection", "paper2_trends",
           "paper2_groups", "paper2_shadows", "paper2_threshold", "paper2_frames"]

_BAND_COLOURS = {"940": "tab:red", "470": "tab:blue"}
_OUTCOMES = (("at_least_1", "≥ 1 vein"), ("at_least_2", "≥ 2 veins"), ("all_3", "all 3 veins"))


def _crop(mask: np.ndarray, pad: int = 8) -> tuple[slice, slice]:
    rows, cols = np.nonzero(mask)
    if not len(rows):
        return slice(None), slice(None)
    return (slice(max(0, rows.min() - pad), rows.max() + pad + 1), slice(max(0, cols.min() - pad), cols.max() + pad + 1))


def paper1_segmentations(path: Path, results: Sequence[SceneResult]) -> None:
    """Per scene: the SWIR frame, the true vein mask and each method's segmentation (like paper 1's
    Figs. 5, 9, 13 and 15), cropped to the limb."""
    fig, axes = plt.subplots(len(results), 2 + len(METHODS), figsize=(3.2 * (2 + len(METHODS)), 3.2 * len(results)),
                             squeeze=False)
    for row, result in zip(axes, results):
        window = _crop(result.image > 0.05 * result.image.max())
        panels = [(result.image, "SWIR frame", "gray"), (result.truth_mask, "true vein mask", "magma")]
        panels += [(result.masks[m], m.replace("fernandez2017_", ""), "magma") for m in METHODS]
        for ax, (image, title, cmap) in zip(row, panels):
            ax.imshow(image[window], cmap=cmap, interpolation="nearest")
            ax.set_title(f"{result.name.replace('fernandez2017-', '')}: {title}", fontsize=8)
            ax.axis("off")
    save_figure(fig, path)
    plt.close(fig)


def paper1_position_errors(path: Path, table: dict[str, Any]) -> None:
    """Table 2 as bars: mean absolute error per axis with min-max whiskers, ours beside the paper's."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    sets = [("paper 1", table["paper"], "0.6"), ("synthetic", table["control_points"], "tab:orange"),
            ("synthetic, skin-calibrated z", table["control_points_skin_calibrated"], "tab:green")]
    for k, (label, errors, colour) in enumerate(sets):
        x = np.arange(3) + (k - 1) * 0.27
        mean = [errors[a]["mean_abs_mm"] if a in errors else np.nan for a in "xyz"]
        lo = [errors[a]["min_abs_mm"] if a in errors else np.nan for a in "xyz"]
        hi = [errors[a]["max_abs_mm"] if a in errors else np.nan for a in "xyz"]
        ax.bar(x, mean, 0.25, color=colour, label=label,
               yerr=[np.subtract(mean, lo), np.subtract(hi, mean)], capsize=3)
    ax.set_xticks(range(3), ["x", "y", "z"])
    ax.set_ylabel("absolute error (mm)")
    ax.set_yscale("symlog", linthresh=10)
    ax.set_title("Paper 1 Table 2: control points, TOF surface vs truth", fontsize=9)
    ax.legend(fontsize=7)
    save_figure(fig, path)
    plt.close(fig)


def paper2_detection(path: Path, overall: dict[str, dict[str, float]]) -> None:
    """Fraction of subjects with ≥ 1, ≥ 2, all 3 veins detected: NIR and visible, and the paper's device."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    x = np.arange(len(_OUTCOMES))
    ref = PAPER2_REFERENCE["device_nir"]
    ax.bar(x - 0.27, [ref.get(k, np.nan) for k, _ in _OUTCOMES], 0.25, color="0.6", label="paper 2 device, 940 nm")
    for k, band in enumerate(("940", "470")):
        ax.bar(x + k * 0.27, [overall[band][key] for key, _ in _OUTCOMES], 0.25, color=_BAND_COLOURS[band],
               label=f"synthetic, {band} nm")
    ax.set_xticks(x, [label for _, label in _OUTCOMES])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("fraction of subjects")
    ax.legend(fontsize=7)
    ax.set_title("Major forearm veins detected (paper 2 gives no '≥ 2' number)", fontsize=9)
    save_figure(fig, path)
    plt.close(fig)


def paper2_trends(path: Path, records: Sequence[dict[str, Any]], regressions: dict[str, dict[str, Any]],
                  forearm_length_mm: float) -> None:
    """γ (detected path over forearm length) against BMI and Fitzpatrick type, both bands, with the
    least-squares lines at the mean of the other factor."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    bmi = np.array([r["bmi"] for r in records])
    fst = np.array([r["fitzpatrick"] for r in records])
    for band, colour in _BAND_COLOURS.items():
        gamma = np.array([path_length_ratio(r, band, forearm_length_mm) for r in records])
        c = regressions[band]["coefficients"]
        left.scatter(bmi, gamma, s=10, color=colour, alpha=0.6, label=f"{band} nm")
        right.scatter(fst + (0.1 if band == "940" else -0.1), gamma, s=10, color=colour, alpha=0.6)
        if np.isfinite(c["bmi"]):
            xs = np.linspace(bmi.min(), bmi.max(), 2)
            left.plot(xs, c["const"] + c["bmi"] * xs + c["fitzpatrick"] * fst.mean(), color=colour)
            ts = np.arange(1, 7)
            right.plot(ts, c["const"] + c["bmi"] * bmi.mean() + c["fitzpatrick"] * ts, color=colour)
    left.set_xlabel("BMI (kg/m²)")
    right.set_xlabel("Fitzpatrick type")
    right.set_xticks(range(1, 7), ["I", "II", "III", "IV", "V", "VI"])
    left.set_ylabel("γ = detected path / forearm length")
    left.legend(fontsize=7)
    fig.suptitle("Paper 2 Fig. 4a trends on the synthetic population", fontsize=9)
    save_figure(fig, path)
    plt.close(fig)


def paper2_groups(path: Path, groups: dict[str, dict[str, dict[str, dict[str, float]]]]) -> None:
    """Detection fractions by BMI group and by Fitzpatrick group, both bands (Supplementary Fig. 5b, c)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for ax, kind in zip(axes, ("bmi", "fitzpatrick")):
        labels = group_labels()[kind]
        x = np.arange(len(labels))
        for k, (key, outcome) in enumerate(_OUTCOMES):
            for band, offset in (("940", -0.14), ("470", 0.14)):
                values = [groups[band][kind][g][key] for g in labels]
                ax.bar(x + offset + (k - 1) * 0.09, values, 0.08, color=_BAND_COLOURS[band], alpha=(1.0, 0.65, 0.35)[k],
                       label=f"{band} nm, {outcome}" if ax is axes[0] else None)
        counts = [groups["940"][kind][g]["n"] for g in labels]
        ax.set_xticks(x, [f"{g}\n(n = {n})" for g, n in zip(labels, counts)])
        ax.set_xlabel("BMI group (kg/m²)" if kind == "bmi" else "Fitzpatrick group")
    axes[0].set_ylabel("fraction of subjects")
    axes[0].set_ylim(0, 1.05)
    axes[0].legend(fontsize=6, ncol=2)
    save_figure(fig, path)
    plt.close(fig)


def paper2_shadows(path: Path, records: Sequence[dict[str, Any]], threshold: float) -> None:
    """Rendered vein shadow δ against vein depth, per band, with the rule's contrast threshold."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for band, colour in _BAND_COLOURS.items():
        depth, shadow, error = [], [], []
        for r in records:
            for name, vein in r["bands"][band]["veins"].items():
                if vein["visible_mm"] > 0 and np.isfinite(vein["shadow"]):
                    depth.append(r["layers_mm"][name])
                    shadow.append(vein["shadow"])
                    error.append(vein["shadow_se"])
        ax.errorbar(depth, np.multiply(shadow, 100), yerr=np.multiply(error, 100), fmt="o", ms=3, color=colour,
                    alpha=0.5, elinewidth=0.5, label=f"{band} nm")
    ax.axhline(100 * threshold, color="k", ls="--", lw=0.8, label="rule's contrast threshold")
    ax.set_xlabel("vein centre depth below the skin (mm)")
    ax.set_ylabel("shadow δ = 1 − R/T (%)")
    ax.legend(fontsize=7)
    ax.set_title("Rendered vein shadows (± Monte Carlo SE)", fontsize=9)
    save_figure(fig, path)
    plt.close(fig)


def paper2_threshold(path: Path, sweep: dict[str, list[float]], chosen: float) -> None:
    """NIR detection fractions if the rule's contrast threshold were another value."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    t = np.multiply(sweep["threshold"], 100)
    for (key, label), style in zip(_OUTCOMES, ("-", "--", ":")):
        ax.plot(t, sweep[key], style, color="tab:red", label=f"940 nm, {label}")
    ref = PAPER2_REFERENCE["device_nir"]
    ax.axhline(ref["at_least_1"], color="0.5", lw=0.8, label="paper 2: ≥ 1 (99/101)")
    ax.axhline(ref["all_3"], color="0.5", lw=0.8, ls=":", label="paper 2: all 3 (81/101)")
    ax.axvline(100 * chosen, color="k", lw=0.8, ls="--")
    ax.set_xlabel("contrast threshold (%)")
    ax.set_ylabel("fraction of subjects")
    ax.legend(fontsize=7)
    ax.set_title("Sensitivity to the one free parameter of the detection rule", fontsize=9)
    save_figure(fig, path)
    plt.close(fig)


def paper2_frames(path: Path, kept: dict[int, dict[float, BandResult]], records: Sequence[dict[str, Any]]) -> None:
    """Visible and NIR frames of a few subjects with the true veins outlined (like paper 2's Fig. 3b)."""
    by_index = {r["index"]: r for r in records}
    subjects = sorted(kept)
    fig, axes = plt.subplots(2, len(subjects), figsize=(2.6 * len(subjects), 6.4), squeeze=False)
    for column, index in enumerate(subjects):
        record = by_index[index]
        for row, band in enumerate(sorted(kept[index], reverse=False)):
            result = kept[index][band]
            ax = axes[row, column]
            window = _crop(result.image > 0.05 * result.image.max())
            ax.imshow(result.image[window], cmap="gray", interpolation="nearest")
            ax.contour(result.vein_id[window] > 0, levels=[0.5], colors="tab:orange", linewidths=0.4)
            found = detected_count(record, f"{band:g}")
            ax.set_title(f"FST {record['fitzpatrick']}, BMI {record['bmi']:.1f}\n{band:g} nm: {found} of 3 detected",
                         fontsize=7)
            ax.axis("off")
    save_figure(fig, path)
    plt.close(fig)

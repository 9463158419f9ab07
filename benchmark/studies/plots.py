"""Study figures: the sweep (IC with Monte Carlo error bars, its running mean and plateau shaded,
SNR, F1 against the first swept parameter, with absorption spectra and marked absorption features
for a band sweep) and paper 2's
main-effects plot (mean SN per level with SD error bars, best level, ANOVA stars, contribution bars).

Marked features (peak positions): water 970, 1200, 1450 nm (Segelstein 1981, `materials`);
oxyhaemoglobin Q bands 542 and 577 nm, deoxyhaemoglobin 555 and 760 nm, their isosbestic point near
800 nm (Prahl's tabulation, `materials`). Melanin has no band in 470-1700 nm: its absorption falls
monotonically, shown by the epidermis spectra of the swept skin types.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import materials  # noqa: E402
from materials import demographics  # noqa: E402
from materials.spectra import blood_mua_mm, water_mua_mm  # noqa: E402
from scenes.anatomy import VENOUS_SATURATION  # noqa: E402

from .evaluate import Measurement  # noqa: E402
from .output import save_figure  # noqa: E402
from .parameters import PARAMETERS  # noqa: E402
from .sweep import PLATEAU_FRACTION, SMOOTH_POINTS, SeriesBest  # noqa: E402
from .taguchi import AnovaRow, FactorEffect  # noqa: E402

__all__ = ["plot_sweep", "plot_main_effects", "series_label", "SPECTRAL_FEATURES_NM"]

#: (wavelength nm, label, chromophore) of the marked absorption features.
SPECTRAL_FEATURES_NM = (
    (542.0, "HbO2", "blood"), (555.0, "Hb", "blood"), (577.0, "HbO2", "blood"), (760.0, "Hb", "blood"),
    (800.0, "isosbestic", "blood"), (970.0, "water", "water"), (1200.0, "water", "water"),
    (1450.0, "water", "water"),
)
_FEATURE_COLOURS = {"blood": "tab:red", "water": "tab:blue"}
_ROMAN = ("", "I", "II", "III", "IV", "V", "VI")
_FIELDS = {p.field: p for p in PARAMETERS.values()}


def series_label(series: dict[str, float]) -> str:
    """A legend label for a series, e.g. `Fitzpatrick II, led_angle 45 deg`."""
    parts = []
    for field, value in series.items():
        if field == "fitzpatrick":
            parts.append(f"Fitzpatrick {_ROMAN[int(value)]}")
        else:
            p = _FIELDS[field]
            parts.append(f"{p.name} {value:g} {p.unit}".rstrip())
    return ", ".join(parts) or "all"


def _x_label(x_field: str) -> str:
    p = _FIELDS[x_field]
    return f"{p.name} ({p.unit})" if p.unit else p.name


def _spectra_panel(ax, wavelengths: np.ndarray, fitzpatricks: Sequence[int]) -> None:
    lam = np.linspace(wavelengths.min(), wavelengths.max(), 400)
    ax.semilogy(lam, blood_mua_mm(lam, VENOUS_SATURATION), color="tab:red",
                label=f"venous blood (SO2 {VENOUS_SATURATION:.2f})")
    ax.semilogy(lam, water_mua_mm(lam), color="tab:blue", label="water")
    for f in fitzpatricks:
        epidermis = dataclasses.replace(materials.tissue("epidermis"), melanin_fraction=demographics.melanin_fraction(f))
        ax.semilogy(lam, materials.optical_properties(epidermis, lam).mua_mm, color="0.3",
                    linestyle="--" if f >= 4 else ":", label=f"epidermis, Fitzpatrick {_ROMAN[f]}")
    ax.set_ylabel("μa (mm⁻¹)")
    low, high = ax.get_ylim()
    ax.set_ylim(low, high * 300)  # room for the legend above the curves
    ax.legend(fontsize=7, ncol=4, loc="upper center", frameon=False)


def _mark_features(axes, lo: float, hi: float) -> None:
    for wavelength, label, kind in SPECTRAL_FEATURES_NM:
        if not lo <= wavelength <= hi:
            continue
        for ax in axes:
            ax.axvline(wavelength, color=_FEATURE_COLOURS[kind], alpha=0.35, linewidth=0.8)
        axes[0].annotate(f"{label} {wavelength:g}", (wavelength, 0.02), xycoords=("data", "axes fraction"),
                         rotation=90, fontsize=6, va="bottom", ha="right", color=_FEATURE_COLOURS[kind])


def _sensor_spans(ax, xs: np.ndarray, sensors: Sequence[str]) -> None:
    """Label the x ranges imaged by each sensor along the top of `ax`."""
    start = 0
    for i in range(1, len(xs) + 1):
        if i == len(xs) or sensors[i] != sensors[start]:
            ax.annotate(sensors[start], ((xs[start] + xs[i - 1]) / 2, 0.98), xycoords=("data", "axes fraction"),
                        fontsize=7, ha="center", va="top", color="0.35")
            if i < len(xs):
                ax.axvline((xs[i - 1] + xs[i]) / 2, color="0.5", linestyle=":", linewidth=0.8)
            start = i


def plot_sweep(path: str | Path, measurements: Sequence[Measurement], x_field: str, bests: Sequence[SeriesBest],
               headline: str) -> None:
    """The sweep figure (module docstring) to `path` (PNG); `headline` is the first title line."""
    band_sweep = x_field == "band_nm"
    rows = 4 if band_sweep else 3
    fig, axes = plt.subplots(rows, 1, figsize=(9, 2.4 * rows + 0.6), sharex=True,
                             gridspec_kw={"height_ratios": ([0.8] if band_sweep else []) + [1.2, 1, 1]})
    ic_ax, snr_ax, f1_ax = axes[-3:]
    for index, best in enumerate(bests):
        group = best.group
        xs = np.array([getattr(m.setting, x_field) for m in group])
        colour = f"C{index}"
        label = series_label(best.series)
        ic_ax.errorbar(xs, [m.ic for m in group], yerr=[m.ic_se for m in group], color=colour, marker=".",
                       markersize=3, linewidth=1, elinewidth=0.6, capsize=1.5, label=label)
        ic_ax.plot(getattr(best.best.setting, x_field), best.best.ic, marker="*", markersize=13, color=colour,
                   markeredgecolor="k", linestyle="none")
        if len(group) >= 2 * SMOOTH_POINTS:
            ic_ax.plot(xs, best.smoothed_ic, color=colour, linewidth=2.2, alpha=0.5)
            ic_ax.axvspan(*best.plateau_x, color=colour, alpha=0.08)
        snr_ax.plot(xs, [m.snr for m in group], color=colour, marker=".", markersize=3, linewidth=1)
        f1_ax.plot(xs, [m.f1 for m in group], color=colour, marker=".", markersize=3, linewidth=1)
        if index == 0 and len({m.sensor for m in group}) > 1:
            _sensor_spans(snr_ax, xs, [m.sensor for m in group])
    ic_ax.set_ylabel("vein contrast IC")
    ic_ax.set_ylim(bottom=min(0.0, ic_ax.get_ylim()[0]))
    ic_ax.legend(fontsize=8, loc="upper right")
    snr_ax.set_ylabel("SNR (Ib − Iv)/σ\n(electrons, 1 frame)")
    snr_ax.axhline(0, color="0.6", linewidth=0.6)
    f1_ax.set_ylabel("detection F1")
    f1_ax.set_ylim(0, 1)
    f1_ax.set_xlabel(_x_label(x_field))
    if band_sweep:
        xs_all = np.array(sorted({m.setting.band_nm for m in measurements}))
        fitz = sorted({m.setting.fitzpatrick for m in measurements})
        _spectra_panel(axes[0], xs_all, fitz)
        _mark_features(list(axes), xs_all.min(), xs_all.max())
    name = _FIELDS[x_field].name
    lines = [headline] + [f"{series_label(b.series)}: best {name} {getattr(b.best.setting, x_field):g} "
                          f"(IC {b.best.ic:.3f} ± {b.best.ic_se:.3f}); {SMOOTH_POINTS}-point mean ≥ "
                          f"{PLATEAU_FRACTION:.0%} of its peak over {b.plateau_x[0]:g}–{b.plateau_x[1]:g}"
                          for b in bests]
    fig.suptitle("\n".join(lines), fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_main_effects(path: str | Path, effects: Sequence[FactorEffect], anova: dict[str, AnovaRow],
                      title: str, alpha: float = 0.05) -> None:
    """Paper 2's Supplementary Fig. 3b for one analysis: per factor, mean SN per level with the SD of
    the SNs at that level, the best level marked (arrow), a red star where the factor's one-way
    ANOVA has p < `alpha`; a last panel with each factor's share of the SN sum of squares."""
    fig, axes = plt.subplots(1, len(effects) + 1, figsize=(2.3 * (len(effects) + 1), 3.2), sharey=False)
    means = np.array([e.level_means for e in effects])
    lo, hi = np.nanmin(means - np.array([e.level_sds for e in effects])), np.nanmax(means + np.array([e.level_sds for e in effects]))
    pad = 0.1 * (hi - lo or 1.0)
    for ax, effect in zip(axes, effects):
        levels = effect.factor.levels
        x = np.arange(len(levels))
        ax.errorbar(x, effect.level_means, yerr=effect.level_sds, marker="o", capsize=3, color="k", linewidth=1)
        best = effect.best_level
        ax.annotate("", xy=(best, effect.level_means[best]), xytext=(best, hi + pad),
                    arrowprops={"arrowstyle": "->", "color": "k"})
        row = anova.get(effect.factor.name)
        if row is not None and row.p < alpha:
            ax.text(best, hi + 1.3 * pad, "*", color="red", fontsize=16, ha="center", va="bottom")
        ax.set_xticks(x, [f"{v:g}" for v in levels])
        ax.set_xlabel(f"{effect.factor.name}\n({effect.factor.unit.split(' (')[0]})", fontsize=8)
        ax.set_ylim(lo - pad, hi + 3 * pad)
        ax.tick_params(labelsize=7)
    axes[0].set_ylabel("mean SN (dB)")
    share = axes[-1]
    share.bar(range(len(effects)), [e.contribution_pct for e in effects], color="0.5")
    share.set_xticks(range(len(effects)), [e.factor.name for e in effects], rotation=60, fontsize=7)
    share.set_ylabel("share of SN variance (%)", fontsize=8)
    share.tick_params(labelsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)

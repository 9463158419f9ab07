"""Figures of a design study (PNG, atomic): Pareto front, visible fraction vs band, strata,
optimiser traces, and rendered previews of the chosen design on a few members."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from benchmark.studies.output import save_figure  # noqa: E402
from render.capture import camera_sensor, scene_led_spectrum  # noqa: E402
from render.kernel_image import KernelSettings  # noqa: E402

from . import rig  # noqa: E402
from .evaluate import Evaluation, Evaluator, camera_sensor_model  # noqa: E402
from .space import camera_parts  # noqa: E402
from .tables import member_renderer  # noqa: E402

__all__ = ["write_all", "previews", "replot"]


def _pareto(out: Path, record: dict, designs: list[dict]) -> None:
    fig, ax = plt.subplots(figsize=(7.6, 4.2))
    feasible = [e for e in designs if e["feasible"]]
    bad = [e for e in designs if not e["feasible"]]
    ax.scatter([e["total_power_mW"] for e in feasible], [e["visible_fraction"] for e in feasible], s=5, c="0.7",
               label=f"evaluated designs ({len(feasible)} feasible)")
    if bad:
        ax.scatter([e["total_power_mW"] for e in bad], [e["visible_fraction"] for e in bad], s=5, marker="x",
                   c="tab:red", alpha=0.3, label=f"infeasible ({len(bad)})")
    front = record["pareto_front"]
    power = [f["total_power_mW"] for f in front]
    ax.step(power + [record["limits"]["total_power_mW"]], [f["visible_fraction"] for f in front] +
            [front[-1]["visible_fraction"]], where="post", c="k", lw=1)
    ax.plot(power, [f["visible_fraction"] for f in front], "ko", ms=3, label="Pareto front")
    best, paper2 = record["best"], record["paper2"]
    ax.scatter([best["total_power_mW"]], [best["visible_fraction"]], marker="*", s=160, c="tab:green", zorder=5,
               label=f"best ({best['design']['led']}, {best['design']['camera']})")
    ax.scatter([paper2["total_power_mW"]], [paper2["visible_fraction"]], marker="s", s=60, c="tab:blue", zorder=5,
               label="paper 2 (940 nm, crossed, 12 arrays)")
    ax.axvline(record["limits"]["total_power_mW"], c="tab:red", ls=":", lw=1, label="power limit")
    ax.set_xscale("log")
    ax.set_xlabel("total LED optical power (mW)")
    ax.set_ylabel(f"visible fraction (CNR >= {record['cnr_threshold']:g})")
    ax.set_title(f"{record['population']}: {record['veins']} veins x {record['field_points']} positions")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_figure(fig, out / "pareto.png")
    plt.close(fig)


def _band(out: Path, record: dict) -> None:
    fig, ax = plt.subplots(figsize=(5.6, 3.6))
    curve = record["band_curve"]
    for camera in sorted({c["camera"] for c in curve}):
        rows = [c for c in curve if c["camera"] == camera]
        ax.plot([r["band_nm"] for r in rows], [r["best_visible_fraction"] for r in rows], "o-", label=camera)
    ax.scatter([940.0], [record["standing"]["paper2"]["value"]], marker="s", c="tab:blue", zorder=5, label="paper 2")
    ax.set_xlabel("LED band (nm)")
    ax.set_ylabel("best visible fraction")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    ax.set_title("optimised design per LED band and camera")
    save_figure(fig, out / "band.png")
    plt.close(fig)


def _strata(out: Path, record: dict) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), sharey=True)
    for ax, key, title in zip(axes, ("fitzpatrick", "bmi", "depth_mm"), ("Fitzpatrick type", "BMI (kg/m²)",
                                                                         "vein depth (mm)")):
        labels = list(record["strata"]["paper2"][key])
        x = np.arange(len(labels))
        for k, (name, colour) in enumerate((("best", "tab:green"), ("paper2", "tab:blue"))):
            values = [record["strata"][name][key].get(label, {}).get("visible_fraction", np.nan) for label in labels]
            ax.bar(x + (k - 0.5) * 0.4, values, 0.4, color=colour, label="best" if name == "best" else "paper 2")
        ax.set_xticks(x, labels)
        ax.set_title(title)
    axes[0].set_ylabel("visible fraction")
    axes[0].legend(fontsize=8)
    save_figure(fig, out / "strata.png")
    plt.close(fig)


def _optimisers(out: Path, record: dict) -> None:
    comparisons = record["optimiser_comparison"]
    fig, axes = plt.subplots(1, len(comparisons), figsize=(5.6 * len(comparisons), 3.6), squeeze=False)
    colours = {"cmaes": "tab:orange", "gradient": "tab:purple"}
    for ax, comparison in zip(axes[0], comparisons):
        for run in comparison["runs"]:
            cost = np.arange(1, len(run["trace"]) + 1) * run["light_evaluations"] / max(len(run["trace"]), 1)
            ax.plot(cost, run["trace"], c=colours[run["method"]], alpha=0.8,
                    label=run["method"] if run["run"] == 0 else None)
        ch = comparison["choice"]
        ax.set_xlabel("light evaluations (one gradient = 1 + 4)")
        ax.set_title(f"{ch['led']} / {ch['camera']} / {'polarised' if ch['polarised'] else 'no polarisers'}",
                     fontsize=9)
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("best feasible visible fraction so far")
    fig.suptitle("CMA-ES vs Adam with Dr.Jit AD over " + ", ".join(comparisons[0]["variables"]), fontsize=9)
    save_figure(fig, out / "optimisers.png")
    plt.close(fig)


def write_all(out: Path, record: dict, designs: list[dict]) -> None:
    """Every figure but the previews, from the study record and every evaluated design's record."""
    _pareto(out, record, designs)
    _band(out, record)
    _strata(out, record)
    _optimisers(out, record)


def replot(out: str | Path) -> None:
    """Redraw the figures of a finished study from its study.json and designs.json."""
    import json

    out = Path(out)
    record = json.loads((out / "study.json").read_text())
    if "limits" not in record:  # a study written before the record carried its limits
        from .space import load_space

        record["limits"] = {"total_power_mW": load_space(record["space"]).total_power_mW}
    from .study import read_designs

    write_all(out, record, read_designs(out / "designs.json"))


def previews(out: Path, evaluator: Evaluator, best: Evaluation, options) -> list[dict[str, Any]]:
    """Kernel-estimator renders of the chosen design on `options.previews` members (shallowest,
    median and deepest mean vein depth), exposed through its sensor at the member's auto-exposure
    with EMVA noise; writes `previews.png` and returns what was rendered."""
    design = best.design
    members = list(evaluator.population.members)
    order = np.argsort([np.mean([v.depth_mm for v in m.veins]) for m in members])
    picks = [int(order[i]) for i in np.unique(np.linspace(0, len(order) - 1, options.previews).round().astype(int))]
    width, height = options.preview_px
    pixel_mm = evaluator.space.field_mm[0] / width
    sensor_name = camera_parts()[design.camera].sensor
    swir = float(camera_sensor_model(sensor_name).emva.qe(np.array([1300.0]))[0]) > 0
    camera = {"name": "design", "kind": "swir" if swir else "nir", "width_px": width, "height_px": height,
              "fx": design.camera_height_mm / pixel_mm, "fy": design.camera_height_mm / pixel_mm,
              "cx": (width - 1) / 2, "cy": (height - 1) / 2, "sensor": sensor_name, "exposure_s": 0.01,
              "filter": {"cwl_nm": design.filter_cwl_nm, "fwhm_nm": design.filter_fwhm_nm},
              "polarizer_deg": design.polarizer_deg if design.polarised else None,
              "position_mm": [0.0, 0.0, design.camera_height_mm], "look_at_mm": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    settings = KernelSettings(kernel_photons=200_000, profile_photons_per_bin=4_000, batches=2)
    fig, axes = plt.subplots(1, len(picks), figsize=(3.6 * len(picks), 2.9), squeeze=False)
    rendered = []
    for ax, i in zip(axes[0], picks):
        member = members[i]
        band = design.part.peak_nm
        renderer = member_renderer(member, band, leds=rig.led_arrays(design), camera=camera, settings=settings)
        image = renderer.render_band(band, spp=4, seed=member.seed % 2**31)
        scene = renderer.scene
        sensor = camera_sensor(scene, scene.cameras[0])
        exposure = float(best.exposure_s[i])
        frame = sensor.expose(image.radiance[None], [band], scene_led_spectrum(scene), exposure, sensor.emva.gain_min,
                              np.random.default_rng(member.seed % 2**32))
        dn = frame.dn.astype(float) - sensor.emva.offset_dn
        ax.imshow(dn, cmap="gray", vmin=np.percentile(dn, 1), vmax=np.percentile(dn, 99.5))
        depths = ", ".join(f"{v.depth_mm:.1f}" for v in member.veins)
        ax.set_title(f"member {member.index}: type {member.fitzpatrick}, BMI {member.bmi:.0f}\nvein depths {depths} mm",
                     fontsize=8)
        ax.axis("off")
        rendered.append({"member": member.index, "exposure_ms": round(exposure * 1e3, 3),
                         "render_seconds": round(image.stats["seconds"], 1),
                         "max_electrons": round(float(frame.electrons_mean.max()), 1)})
    fig.suptitle(f"chosen design, exposed frames ({design.led}, {design.camera}); veins 20 mm apart along y", fontsize=9)
    save_figure(fig, out / "previews.png")
    plt.close(fig)
    return rendered

"""A full design study: tables → optimisation per discrete choice → best design, Pareto front,
paper 2's standing with intervals, strata, optimiser comparison, previews; every output written.

Intervals: members are the sampling unit (a member's veins and field points are correlated), so
visible fractions get percentile bootstrap intervals over members (`BOOTSTRAP` resamples, seeded),
and the best-vs-paper-2 difference a paired bootstrap on the same members. The best design was
chosen on those members, so it is also scored on a held-out draw of the population (another
seed), which has no selection bias.
"""
from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from render.io import write_json, write_text
from render.provenance import code_version

from . import plots
from .evaluate import Evaluation, Evaluator, PopulationTables
from .optimise import GRADIENT_VARIABLES, RunResult, optimise_choice, rank_key, surrogate
from .population import Population, load_population
from .space import IEC62471_EXEMPT_IR_W_M2, Design, DesignSpace, paper2_design
from .tables import TableBudget, member_tables

__all__ = ["StudyOptions", "run_study", "bootstrap_fraction", "pareto_front", "strata", "read_designs", "write_designs"]

BOOTSTRAP = 2000
#: Population seed of the held-out draw (the shipped files use seed 0).
HELD_OUT_SEED = 1000
PAPER2_BAND_NM = 940.0


@dataclass(frozen=True)
class StudyOptions:
    """Sizes of a study: members (None = the file's), table budget, evaluations per choice, the
    optimiser comparison's runs, held-out members, previews."""

    members: int | None = None
    budget: TableBudget = TableBudget(kernel_photons=30_000, shadow_photons_per_bin=3_000)
    evaluations: int | None = None
    comparison_runs: int = 3
    comparison_evaluations: int = 60
    held_out: int = 40
    previews: int = 3
    preview_px: tuple[int, int] = (96, 64)
    seed: int = 0
    progress: bool = True

    @classmethod
    def quick(cls) -> "StudyOptions":
        """The CI variant: 3 members, tiny tables, a few evaluations, no held-out set or previews."""
        return cls(members=3, budget=TableBudget(kernel_photons=4_000, shadow_photons_per_bin=400), evaluations=12,
                   comparison_runs=1, comparison_evaluations=10, held_out=0, previews=0, progress=False)


def _progress(enabled: bool, total: int, label: str):
    if not enabled:
        return None
    from rich.progress import Progress

    bar = Progress(transient=True)
    bar.start()
    bar.add_task(label, total=total)
    return bar


def population_tables(population: Population, bands: list[float], budget: TableBudget, seed: int,
                      progress: bool) -> dict[float, PopulationTables]:
    """Every member's tables in every band (one tally per (band, member), seeded per member)."""
    out = {}
    bar = _progress(progress, len(bands) * len(population.members), "tables")
    for band in bands:
        tables = []
        for m in population.members:
            tables.append(member_tables(m, band, budget, (m.seed + seed * 7919 + int(band)) % 2**31))
            if bar:
                bar.advance(bar.task_ids[0])
        out[band] = PopulationTables.stack(population, tables)
    if bar:
        bar.stop()
    return out


def cached_tables(path: Path, population: Population, bands: list[float],
                  options: StudyOptions) -> dict[float, PopulationTables]:
    """`population_tables`, read from `path` when it holds the same population, bands, budget and
    seed (written there otherwise): a rerun of a study (new space, plots) skips the tallies."""
    key = json.dumps({"population": population.name, "members": [m.record() for m in population.members],
                      "bands": bands, "budget": dataclasses.asdict(options.budget), "seed": options.seed,
                      "code": code_version().split("-dirty")[0]}, sort_keys=True)
    if path.is_file():
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"]) == key:
                return {b: PopulationTables(**{f: (data[f"{b}/{f}"] if data[f"{b}/{f}"].ndim else data[f"{b}/{f}"].item())
                                               for f in PopulationTables.__dataclass_fields__}) for b in bands}
    tables = population_tables(population, bands, options.budget, options.seed, options.progress)
    arrays = {f"{b}/{f}": np.asarray(getattr(t, f)) for b, t in tables.items() for f in PopulationTables.__dataclass_fields__}
    tmp = path.with_name(f".{path.stem}.tmp.npz")
    np.savez_compressed(tmp, key=np.asarray(key), **arrays)
    tmp.replace(path)
    return tables


def bootstrap_fraction(visible: np.ndarray, valid: np.ndarray, rng: np.random.Generator,
                       other: np.ndarray | None = None) -> dict[str, float]:
    """Visible fraction (M, V, P booleans; `valid` marks present veins) with a 95 % percentile
    bootstrap interval over members; with `other` (same shape) the paired difference instead."""
    per_hit = (visible & valid).sum(axis=(1, 2)).astype(float)
    per_n = valid.sum(axis=(1, 2)).astype(float)
    per_other = None if other is None else (other & valid).sum(axis=(1, 2)).astype(float)
    idx = rng.integers(0, len(per_n), size=(BOOTSTRAP, len(per_n)))
    if per_other is not None:
        diff = (per_hit - per_other)
        stats = diff[idx].sum(axis=1) / per_n[idx].sum(axis=1)
        point = diff.sum() / per_n.sum()
    else:
        stats = per_hit[idx].sum(axis=1) / per_n[idx].sum(axis=1)
        point = per_hit.sum() / per_n.sum()
    lo, hi = np.percentile(stats, [2.5, 97.5])
    return {"value": round(float(point), 4), "ci95": [round(float(lo), 4), round(float(hi), 4)]}


def pareto_front(evaluations: list[Evaluation]) -> list[Evaluation]:
    """Feasible designs that no other beats in both visible fraction (higher) and total power (lower)."""
    feasible = sorted((e for e in evaluations if e.feasible), key=lambda e: (e.total_power_mW, -e.visible_fraction))
    front, best = [], -1.0
    for e in feasible:
        if e.visible_fraction > best + 1e-12:
            front.append(e)
            best = e.visible_fraction
    return front


def strata(ev: Evaluation, tables: PopulationTables, threshold: float) -> dict[str, dict[str, Any]]:
    """Visible fraction by Fitzpatrick type, BMI band and vein depth band (counts included)."""
    visible = ev.visible(threshold)
    valid = ~np.isnan(ev.cnr)
    m, v, p = ev.cnr.shape
    fitz = np.broadcast_to(tables.fitzpatrick[:, None, None], (m, v, p))
    bmi = np.broadcast_to(tables.bmi[:, None, None], (m, v, p))
    depth = np.broadcast_to(tables.depth_mm[:, :, None], (m, v, p))
    groups = {"fitzpatrick": [(f"{t}", fitz == t) for t in range(1, 7)],
              "bmi": [("<22", bmi < 22), ("22-30", (bmi >= 22) & (bmi < 30)), (">=30", bmi >= 30)],
              "depth_mm": [("<3", depth < 3), ("3-4", (depth >= 3) & (depth < 4)), ("4-5", (depth >= 4) & (depth < 5)),
                           ("5-7", (depth >= 5) & (depth < 7)), (">=7", depth >= 7)]}
    out = {}
    for name, cells in groups.items():
        out[name] = {}
        for label, mask in cells:
            mask = mask & valid
            if mask.any():
                out[name][label] = {"visible_fraction": round(float(visible[mask].mean()), 4),
                                    "veins": int(mask[:, :, 0].sum())}
    return out


def _choice_response(evaluator: Evaluator, led: str, camera: str, polarised: bool) -> float:
    design = evaluator.space.design(led, camera, polarised, {k: lo for k, (lo, _) in evaluator.space.ranges.items()})
    return float(evaluator.response(design).max())


def _comparison(evaluator: Evaluator, best: Design, options: StudyOptions) -> dict[str, Any]:
    """CMA-ES vs Adam-with-AD on the LED positions, tilts and intensities of the best choice, from
    the same starts, with the same budget of light evaluations (one gradient costs 1 + 4)."""
    space = evaluator.space
    rng = np.random.default_rng(options.seed + 11)
    runs = []
    for k in range(options.comparison_runs):
        start_values = {n: float(getattr(best, n)) for n in ("diffuser_deg", "polarizer_deg", "arrays")}
        for n in GRADIENT_VARIABLES:
            lo, hi = space.ranges[n]
            start_values[n] = lo + rng.uniform(0.2, 0.8) * (hi - lo)
        start = space.design(best.led, best.camera, best.polarised, start_values)
        for method in ("cmaes", "gradient"):
            result = optimise_choice(evaluator, best.led, best.camera, best.polarised, method=method,
                                     budget=options.comparison_evaluations, seed=options.seed + k, start=start,
                                     variables=list(GRADIENT_VARIABLES))
            trace = np.maximum.accumulate([e.visible_fraction if e.feasible else 0.0 for e in result.evaluations])
            runs.append({"run": k, "method": method, "seconds": round(result.seconds, 2),
                         "light_evaluations": result.light_evaluations, "designs": len(result.evaluations),
                         "best_visible_fraction": round(result.best.visible_fraction, 4),
                         "best_surrogate": round(surrogate(result.best.cnr, space.cnr_threshold), 4),
                         "best_total_power_mW": round(result.best.total_power_mW, 2),
                         "trace": [round(float(t), 4) for t in trace]})
    summary = {}
    for method in ("cmaes", "gradient"):
        rows = [r for r in runs if r["method"] == method]
        summary[method] = {"mean_best_visible_fraction": round(float(np.mean([r["best_visible_fraction"] for r in rows])), 4),
                           "mean_best_surrogate": round(float(np.mean([r["best_surrogate"] for r in rows])), 4),
                           "mean_seconds": round(float(np.mean([r["seconds"] for r in rows])), 2)}
    return {"choice": {"led": best.led, "camera": best.camera, "polarised": best.polarised}, "runs": runs,
            "summary": summary, "variables": list(GRADIENT_VARIABLES)}


def _most_sensitive(runs: list[RunResult]) -> Design:
    """The best design of the choice whose feasible evaluations spread most in visible fraction
    (where the LED geometry matters most)."""
    def spread(r: RunResult) -> float:
        values = [e.visible_fraction for e in r.evaluations if e.feasible]
        return float(np.ptp(values)) if values else 0.0

    return max(runs, key=spread).best.design


def _drive_sweep(evaluator: Evaluator, design: Design) -> list[Evaluation]:
    """The design at lower drives and array counts: the low-power end of the Pareto front."""
    space = evaluator.space
    out = []
    lo_d, hi_d = space.ranges["drive"]
    for arrays in sorted({space.arrays[0], design.arrays}):
        for drive in np.geomspace(lo_d, max(design.drive, lo_d), 10):
            out.append(evaluator.evaluate(dataclasses.replace(design, arrays=arrays, drive=float(drive))))
    return out


def run_study(space: DesignSpace, out_dir: str | Path, options: StudyOptions = StudyOptions()) -> dict[str, Any]:
    """Run the study (module docstring) and write `study.json`, `designs.json`, `summary.md` and
    the plots into `out_dir`; returns the study record."""
    started = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    population = load_population(space.population, size=options.members)
    bands = sorted({part_peak(led) for led in space.leds} | {PAPER2_BAND_NM})
    t0 = time.perf_counter()
    tables = cached_tables(out / "tables.npz", population, bands, options)
    tables_s = time.perf_counter() - t0
    evaluator = Evaluator(space, population, tables)
    paper2 = evaluator.evaluate(paper2_design(space.camera_height_mm))

    t0 = time.perf_counter()
    choices, runs = [], []
    bar = _progress(options.progress, len(space.discrete_choices()), "designs")
    for led, camera, polarised in space.discrete_choices():
        entry = {"led": led, "camera": camera, "polarised": polarised}
        if _choice_response(evaluator, led, camera, polarised) <= 0:
            entry["skipped"] = "the camera does not respond at this LED's band"
        else:
            result = optimise_choice(evaluator, led, camera, polarised, budget=options.evaluations)
            runs.append(result)
            entry.update({"best_visible_fraction": round(result.best.visible_fraction, 4),
                          "best_total_power_mW": round(result.best.total_power_mW, 2), "feasible": result.best.feasible,
                          "evaluations": len(result.evaluations), "seconds": round(result.seconds, 2)})
        choices.append(entry)
        if bar:
            bar.advance(bar.task_ids[0])
    if bar:
        bar.stop()
    optimise_s = time.perf_counter() - t0
    best = max((r.best for r in runs), key=lambda e: rank_key(e, space))
    _drive_sweep(evaluator, best.design)
    front = pareto_front(evaluator.history)

    t0 = time.perf_counter()
    comparison = [_comparison(evaluator, best.design, options)]
    sensitive = _most_sensitive(runs)
    if (sensitive.led, sensitive.camera, sensitive.polarised) != (best.design.led, best.design.camera,
                                                                   best.design.polarised):
        comparison.append(_comparison(evaluator, sensitive, options))
    comparison_s = time.perf_counter() - t0

    rng = np.random.default_rng(options.seed + 5)
    valid = ~np.isnan(best.cnr)
    thr = space.cnr_threshold
    p2_valid = ~np.isnan(paper2.cnr)
    standing = {"best": bootstrap_fraction(best.visible(thr), valid, rng),
                "paper2": bootstrap_fraction(paper2.visible(thr), p2_valid, rng),
                "best_minus_paper2": bootstrap_fraction(best.visible(thr), valid & p2_valid, rng, paper2.visible(thr))}
    held = None
    if options.held_out:
        held = _held_out(space, best.design, options)
    strata_out = {"best": strata(best, tables[best.design.part.peak_nm], thr),
                  "paper2": strata(paper2, tables[PAPER2_BAND_NM], thr)}
    band_curve = _band_curve(choices)
    record = {
        "space": space.name, "population": population.name, "members": len(population.members),
        "veins": int(valid[:, :, 0].sum()), "field_points": int(best.cnr.shape[2]), "cnr_threshold": thr,
        "bands_nm": bands, "code_version": code_version(), "seed": options.seed,
        "limits": {"total_power_mW": space.total_power_mW, "iec62471_exempt_W_m2": IEC62471_EXEMPT_IR_W_M2
                   if space.iec62471_exempt else None, "frame_rate_hz": space.frame_rate_hz},
        "table_budget": dataclasses.asdict(options.budget),
        "units": {"power": "mW (optical, all diodes)", "irradiance": "W/m^2", "lengths": "mm", "angles": "deg"},
        "best": best.record(), "paper2": paper2.record(), "standing": standing, "held_out": held,
        "strata": strata_out, "choices": choices, "band_curve": band_curve,
        "pareto_front": [e.record() for e in front], "optimiser_comparison": comparison,
        "shadow_table_se_median": float(np.nanmedian(np.concatenate([t.shadow_se.ravel() for t in tables.values()]))),
        "seconds": {"tables": round(tables_s, 1), "optimise": round(optimise_s, 1), "comparison": round(comparison_s, 1)},
        "evaluated_designs": len(evaluator.history),
    }
    plots.write_all(out, record, [e.record() for e in evaluator.history])
    if options.previews:
        t0 = time.perf_counter()
        record["previews"] = plots.previews(out, evaluator, best, options)
        record["seconds"]["previews"] = round(time.perf_counter() - t0, 1)
    record["seconds"]["total"] = round(time.perf_counter() - started, 1)
    write_designs(out / "designs.json", [e.record() for e in evaluator.history], record["units"])
    write_json(out / "study.json", record)
    write_text(out / "summary.md", summary_markdown(record))
    return record


def write_designs(path: Path, records: list[dict[str, Any]], units: dict[str, str]) -> None:
    """Every evaluated design as one compact JSON table: `columns` (the design's fields, then the
    scores) and one row per design, in evaluation order."""
    flat = [{**r["design"], **{k: v for k, v in r.items() if k != "design"}} for r in records]
    columns = list(flat[0])
    rows = [[f[c] for c in columns] for f in flat]
    text = json.dumps({"units": units, "columns": columns, "rows": rows}, separators=(",", ":"))
    write_text(path, text.replace("],[", "],\n[") + "\n")


def read_designs(path: str | Path) -> list[dict[str, Any]]:
    """The rows of `designs.json` as flat dicts (design fields and scores)."""
    data = json.loads(Path(path).read_text())
    return [dict(zip(data["columns"], row)) for row in data["rows"]]


def part_peak(led: str) -> float:
    from .space import led_parts

    return led_parts()[led].peak_nm


def _band_curve(choices: list[dict]) -> list[dict]:
    """Best visible fraction per band and camera (polariser modes pooled)."""
    rows: dict[tuple, float] = {}
    for c in choices:
        if "best_visible_fraction" not in c or not c.get("feasible"):
            continue
        key = (part_peak(c["led"]), c["camera"])
        rows[key] = max(rows.get(key, 0.0), c["best_visible_fraction"])
    return [{"band_nm": b, "camera": cam, "best_visible_fraction": v} for (b, cam), v in sorted(rows.items())]


def _held_out(space: DesignSpace, best: Design, options: StudyOptions) -> dict[str, Any]:
    """The best and paper 2's designs on a fresh draw of the population (seed `HELD_OUT_SEED` + study seed)."""
    fresh = load_population(space.population, size=options.held_out, seed=HELD_OUT_SEED + options.seed)
    bands = sorted({best.part.peak_nm, PAPER2_BAND_NM})
    tables = population_tables(fresh, bands, options.budget, options.seed + 1, options.progress)
    evaluator = Evaluator(space, fresh, tables)
    a = evaluator.evaluate(best)
    b = evaluator.evaluate(paper2_design(space.camera_height_mm))
    rng = np.random.default_rng(options.seed + 6)
    valid = ~np.isnan(a.cnr)
    thr = space.cnr_threshold
    return {"members": len(fresh.members), "best": bootstrap_fraction(a.visible(thr), valid, rng),
            "paper2": bootstrap_fraction(b.visible(thr), valid, rng),
            "best_minus_paper2": bootstrap_fraction(a.visible(thr), valid, rng, b.visible(thr))}


def summary_markdown(record: dict[str, Any]) -> str:
    """A short Markdown summary of a study record."""
    s = record["standing"]
    b, p = record["best"], record["paper2"]
    d = b["design"]
    lines = [f"# Design study `{record['space']}` on `{record['population']}` ({record['members']} members, "
             f"{record['veins']} veins x {record['field_points']} field points)", "",
             f"Code {record['code_version']}, seed {record['seed']}, CNR threshold {record['cnr_threshold']:g}. "
             f"Runtime {record['seconds']['total']:.0f} s (tables {record['seconds']['tables']:.0f} s, optimisation "
             f"{record['seconds']['optimise']:.0f} s); {record['evaluated_designs']} designs evaluated.", "",
             "| design | visible fraction (95 % CI) | total LED power mW | peak irradiance W/m2 | feasible |",
             "|---|---|---|---|---|",
             f"| best: {d['led']}, {d['camera']}, {d['arrays']} x {d['diodes_per_array']}, ring {d['ring_radius_mm']:.0f} mm, "
             f"height {d['height_mm']:.0f} mm, tilt {d['tilt_deg']:.1f} deg, drive {d['drive']:.2f}, diffuser "
             f"{d['diffuser_deg']:.0f} deg, {'polariser ' + format(d['polarizer_deg'], '.0f') + ' deg' if d['polarised'] else 'no polarisers'} "
             f"| {s['best']['value']:.3f} [{s['best']['ci95'][0]:.3f}, {s['best']['ci95'][1]:.3f}] | {b['total_power_mW']:.0f} "
             f"| {b['peak_irradiance_W_m2']:.1f} | {b['feasible']} |",
             f"| paper 2 (940 nm, crossed, 12 arrays) | {s['paper2']['value']:.3f} [{s['paper2']['ci95'][0]:.3f}, "
             f"{s['paper2']['ci95'][1]:.3f}] | {p['total_power_mW']:.0f} | {p['peak_irradiance_W_m2']:.1f} | {p['feasible']} "
             f"{'; '.join(p['violations'])} |", "",
             f"Best − paper 2 (paired, same members): {s['best_minus_paper2']['value']:+.3f} "
             f"[{s['best_minus_paper2']['ci95'][0]:+.3f}, {s['best_minus_paper2']['ci95'][1]:+.3f}]."]
    if record.get("held_out"):
        h = record["held_out"]
        lines.append(f"Held-out draw ({h['members']} members): best {h['best']['value']:.3f} {h['best']['ci95']}, "
                     f"paper 2 {h['paper2']['value']:.3f} {h['paper2']['ci95']}, difference "
                     f"{h['best_minus_paper2']['value']:+.3f} {h['best_minus_paper2']['ci95']}.")
    for comp in record["optimiser_comparison"]:
        c, ch = comp["summary"], comp["choice"]
        lines += ["", f"Optimisers on ring radius, height, tilt and drive of {ch['led']} / {ch['camera']} / "
                  f"{'polarised' if ch['polarised'] else 'no polarisers'} (same starts, same light-evaluation budget): "
                  + "; ".join(f"{m}: best visible fraction {v['mean_best_visible_fraction']:.3f}, surrogate "
                              f"{v['mean_best_surrogate']:.3f}, {v['mean_seconds']:.1f} s" for m, v in c.items()) + "."]
    return "\n".join(lines) + "\n"

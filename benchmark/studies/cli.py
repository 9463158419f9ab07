"""`veinbench study sweep` and `veinbench study taguchi`.

sweep: every combination of the `--param NAME=VALUES` values (A..B:STEP, V1,V2,... or V); the first
swept parameter is the x axis, each combination of the other multi-valued ones a series. Writes
sweep.csv, sweep.json and sweep.png to --out and prints the best x per series.
taguchi: paper 2's L16 x L4 design (see `benchmark.studies.taguchi`); writes taguchi_runs.csv,
taguchi.json, taguchi.md and one main-effects plot per --analysis.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import Any

import yaml

from .parameters import PARAMETERS

_DEFAULT_ANALYSES = ("snr:larger", "ic:larger", "f1:larger", "gamma:nominal")


def _exposure(text: str) -> float | None:
    if text.strip().lower() == "auto":
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"exposure: must be 'auto' or seconds in (0, 10], got {text!r}") from None


def _detector_params(items: list[str]) -> dict[str, Any]:
    params = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"detector-param: {item!r} must be KEY=VALUE, e.g. min_length_px=12")
        params[key.strip()] = yaml.safe_load(value)
    return params


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--estimator", choices=("kernel", "reference"), default="kernel",
                        help="image estimator (default kernel: Monte Carlo tables of the skin; reference: the "
                             "brute-force walk)")
    parser.add_argument("--spp", type=int, default=None,
                        help="samples per pixel (default: the estimator's: 4 sub-pixel samples for the kernel, "
                             "64 paths for the reference walk)")
    parser.add_argument("--detector", default="chen2013", help="vein detector for F1 (default chen2013, lengths "
                        "scaled to the study camera)")
    parser.add_argument("--detector-param", action="append", default=[], metavar="KEY=VALUE",
                        help="detector parameter (repeatable; YAML value, e.g. scales_px=[2,4])")
    parser.add_argument("--seed", type=int, default=0, help="master seed (default 0)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def register(subparsers) -> None:
    study = subparsers.add_parser("study", help="design studies: parameter sweeps and paper 2's Taguchi design",
                                  description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = study.add_subparsers(dest="study_command", metavar="STUDY")
    study.set_defaults(func=lambda args: (study.print_help(), 2)[1])

    names = "; ".join(f"{p.name} {p.interval()}: {p.help}" for p in PARAMETERS.values())
    sweep = commands.add_parser(
        "sweep", help="IC, SNR and F1 over a grid of parameters, with a plot",
        description="Render the study scene (one straight vein under a strip camera, two LED bars) for every "
                    "combination of the swept values; IC with its Monte Carlo error, SNR in sensor electrons and "
                    f"detector F1 per setting. Parameters: {names}.")
    sweep.add_argument("--param", action="append", required=True, metavar="NAME=VALUES",
                       help="a parameter and its values: A..B:STEP, V1,V2,... or V (repeatable; first = x axis)")
    sweep.add_argument("--site", choices=("planar", "forearm"), default="planar",
                       help="flat patch (default) or a 40 mm-radius forearm (needed for LED angles >= 90 deg)")
    sweep.add_argument("--reference", choices=("background", "twin"), default="background",
                       help="contrast background: mean of the skin 3 vein radii away (default) or a vein-free twin render")
    sweep.add_argument("--sensor", default="auto",
                       help="sensor file name, or auto: per band the shipped camera with the higher QE (default)")
    sweep.add_argument("--exposure", type=_exposure, default=None, metavar="S|auto",
                       help="exposure in seconds, or auto (default): 50 %% full well at the 99th percentile")
    _common(sweep)
    sweep.set_defaults(func=_run_sweep)

    taguchi = commands.add_parser(
        "taguchi", help="paper 2's orthogonal design: 5 device factors x demographic noise, SN, ANOVA",
        description="Chen et al. 2013's L16(4^5) control array (wavelength, LED distance, angle, polariser, power "
                    "per diode) crossed with the BMI x skin-type noise conditions: 64 renders of a forearm; Taguchi "
                    "SN per run, main-effects plots, one-way ANOVA (statsmodels) with Tukey HSD, as Markdown.")
    taguchi.add_argument("--design", choices=("L16",), default="L16", help="control array (paper 2: L16)")
    taguchi.add_argument("--analysis", action="append", default=None, metavar="RESPONSE:KIND",
                         help="response (snr, ic, f1, gamma) and SN kind (nominal, larger, smaller); repeatable "
                              f"(default: {', '.join(_DEFAULT_ANALYSES)})")
    _common(taguchi)
    taguchi.set_defaults(func=_run_taguchi)


def _meta(args: argparse.Namespace, rig, detector) -> dict[str, Any]:
    from render.provenance import code_version

    return {"command": "veinbench " + " ".join(sys.argv[1:]), "code_version": code_version(), "seed": args.seed,
            "rig": rig.record(), "detector": {"name": detector.name, "params": detector.params_dict()},
            "units": {"radiance": "W m^-2 sr^-1", "electrons": "e- per pixel per exposure", "exposure_s": "s",
                      "seconds": "wall-clock s"}}


def _headline(fixed: dict[str, float], rig) -> str:
    parts = [f"{p.name} {fixed[p.field]:g} {p.unit}".rstrip() for p in PARAMETERS.values() if p.field in fixed]
    return f"{rig.site} site, {rig.estimator} estimator: " + ", ".join(parts)


def _run_sweep(args: argparse.Namespace) -> int:
    from .evaluate import study_detector
    from .parameters import StudySetting, grid, parse_params
    from .plots import plot_sweep, series_label
    from .study_scene import StudyRig
    from .sweep import best_per_series, run_settings, write_sweep

    swept = parse_params(args.param)
    rig = StudyRig(site=args.site, reference=args.reference, sensor=args.sensor, exposure_s=args.exposure,
                   estimator=args.estimator, spp=args.spp)
    detector = study_detector(rig, args.detector, _detector_params(args.detector_param))
    settings = grid(swept)
    x_field = next(iter(swept))
    series_fields = [f for f, values in swept.items() if f != x_field and len(values) > 1]
    measurements = run_settings(settings, rig, detector, args.seed, progress=not args.quiet)
    bests = best_per_series(measurements, x_field, series_fields)
    base = StudySetting().record()
    fixed = {f: (swept[f][0] if f in swept else base[f]) for f in base if f not in series_fields and f != x_field}
    paths = write_sweep(args.out, measurements, bests, {**_meta(args, rig, detector), "x": x_field,
                                                          "series": series_fields, "fixed": fixed})
    plot_sweep(f"{args.out}/sweep.png", measurements, x_field, bests, _headline(fixed, rig))
    x_name = next(p.name for p in PARAMETERS.values() if p.field == x_field)
    for best in bests:
        print(f"{series_label(best.series)}: best {x_name} {getattr(best.best.setting, x_field):g} "
              f"(IC {best.best.ic:.4f} ± {best.best.ic_se:.4f}, SNR {best.best.snr:.1f}, F1 {best.best.f1:.2f}); "
              f"running mean peaks at {best.smoothed_peak_x:g}, plateau {best.plateau_x[0]:g}-{best.plateau_x[1]:g}")
    print(f"wrote {paths['csv']}, {paths['json']} and {args.out}/sweep.png")
    return 0


_TAGUCHI_ASSUMPTIONS = (
    "See `benchmark/studies/taguchi.py` for the array construction and every guess: the nominal SN read as "
    "+10 log10(ybar^2/s^2); age not modelled (the noise conditions are BMI 20/30 x Fitzpatrick II/V); the vein "
    "centre in the middle of the fat; electrical power -> radiant intensity with the SMC870's efficiency at every "
    "wavelength; the camera's bandpass follows the wavelength (the paper swapped VIS/NIR imaging); LED angle from "
    "the skin normal at the apex of a 40 mm-radius forearm (90 and 135 deg light the arm's side only), with no "
    "table or device shell blocking light; gamma = detected fraction of the true centreline within 2 px.")


def _run_taguchi(args: argparse.Namespace) -> int:
    from .evaluate import study_detector
    from .sweep import run_settings
    from .taguchi import TAGUCHI_RIG, design
    from .taguchi_report import analyse, design_table, parse_analysis, write_taguchi

    analyses_wanted = [parse_analysis(a) for a in (args.analysis or _DEFAULT_ANALYSES)]
    rig = dataclasses.replace(TAGUCHI_RIG, estimator=args.estimator, spp=args.spp)
    detector = study_detector(rig, args.detector, _detector_params(args.detector_param))
    points = design(rig)
    measurements = run_settings([p.setting for p in points], rig, detector, args.seed, progress=not args.quiet)
    table = design_table(points, measurements)
    analyses = [analyse(table, response, kind) for response, kind in analyses_wanted]
    description = (f"Forearm (radius {rig.forearm_radius_mm:g} mm), {rig.sensor} camera at {rig.exposure_s * 1e3:g} ms, "
                   f"{rig.width_px}x{rig.height_px} px of {rig.pixel_mm:g} mm, {rig.estimator} estimator, detector "
                   f"{detector.name}, seed {args.seed}.")
    paths = write_taguchi(args.out, table, analyses, {**_meta(args, rig, detector), "description": description,
                                                     "assumptions": _TAGUCHI_ASSUMPTIONS})
    for a in analyses:
        print(f"{a.response}:{a.kind}: levels maximising SN: "
              + ", ".join(f"{k} {v:g}" for k, v in a.best_levels().items())
              + "; ANOVA p: " + ", ".join(f"{k} {row.p:.2g}" for k, row in a.anova.items()))
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0

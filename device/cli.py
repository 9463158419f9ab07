"""`veinbench device run|campaign|cache`: procedures on the simulated (or replayed) device."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["register"]


def _overrides(args: argparse.Namespace) -> dict:
    overrides: dict = {}
    for item in args.backend or []:
        kind, eq, name = item.partition("=")
        if not eq:
            raise ValueError(f"--backend: write KIND=NAME (e.g. stereo=replay), got {item!r}")
        overrides.setdefault(kind, {})["backend"] = name
    for item in getattr(args, "set", None) or []:
        import yaml

        path, eq, value = item.partition("=")
        section, dot, key = path.partition(".")
        if not (eq and dot and section and key):
            raise ValueError(f"--set: write SECTION.KEY=VALUE (e.g. localisation.skin_offset=false), got {item!r}")
        overrides.setdefault(section, {})[key] = yaml.safe_load(value)
    if args.dataset:
        rig = "swir_tof" if "swir_tof=replay" in (args.backend or []) else "stereo"
        overrides.setdefault(rig, {})["dataset"] = str(Path(args.dataset).resolve())
    return overrides


def _faults(args: argparse.Namespace) -> list:
    from .faults import load_faults, parse_fault

    faults = load_faults(args.faults) if args.faults else []
    faults += [parse_fault(text) for text in args.fault or []]
    return sorted(faults, key=lambda f: f.at_s)


def _run(args: argparse.Namespace) -> int:
    from .config import load_config
    from .run import run_procedure

    config = load_config(args.preset, _overrides(args))
    report = run_procedure(config, args.seed, _faults(args), out_dir=args.out, record_dir=args.record)
    if config.system == "localisation":
        summary = {k: report[k] for k in ("outcome", "reason", "vein_points", "time_to_completion_s")}
        if report["table2"] is not None:
            summary["table2_control_points"] = report["table2"]["control_points"]["table2"]
        summary["points_from_bad_frames"] = (report["safety_audit"] or {}).get("points_from_bad_frames")
    else:
        summary = {k: report[k] for k in ("outcome", "reason", "tip_to_vein_axis_mm", "time_to_completion_s")}
    summary["faults"] = [{"kind": f["fault"]["kind"], "struck_s": f["struck_s"], "reaction": f["reaction"]}
                         for f in report["faults"]]
    print(json.dumps(summary, indent=2))
    return 0 if report["outcome"] in ("success", "aborted") else 1


def _campaign(args: argparse.Namespace) -> int:
    from .campaign import run_campaign
    from .config import load_config

    config = load_config(args.preset, _overrides(args))
    summary = run_campaign(config, runs=args.runs, faults_per_run=args.faults_per_run, seed=args.seed,
                           window_s=(0.0, args.window), out_dir=args.out)
    print(json.dumps({k: v for k, v in summary.items() if k != "runs"}, indent=2))
    unsafe = summary.get("insertions_during_hazard", 0) + summary.get("points_from_bad_frames", 0)
    return 0 if unsafe == 0 and summary["undefined_end_states"] == 0 else 1


def _calibrate(args: argparse.Namespace) -> int:
    from .calibrate import calibrate_rig
    from .config import load_config

    data = calibrate_rig(load_config(args.preset), args.seed, args.out)
    c = data["calibration"]
    print(json.dumps({k: c[k] for k in ("label", "pairs", "inliers", "rms_px", "tof_to_swir_scale",
                                        "tof_to_swir_angle_rad", "skin_offset_mm")}, indent=2))
    return 0


def _cache(args: argparse.Namespace) -> int:
    from .campaign import build_render_cache
    from .config import load_config

    config = load_config(args.preset)
    for line in build_render_cache(config, progress=True):
        print(line)
    return 0


def register(subparsers) -> None:
    from .backends import available_backends

    device = subparsers.add_parser("device", help="run either paper's procedure on the simulated device",
                                   description="The device layer: mock/replay backends, fault injection, the "
                                               "Chen et al. 2013 venipuncture and the Fernandez & Armada 2017 "
                                               "vein localisation (presets fernandez2017-*).")
    commands = device.add_subparsers(dest="device_command", metavar="SUBCOMMAND")

    def common(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("preset", help="device preset name (device/presets/) or a device YAML file")
        parser.add_argument("--seed", type=int, default=0, help="master seed (sensor noise, random faults)")
        parser.add_argument("--backend", action="append", metavar="KIND=NAME",
                            help="override a device's backend, e.g. stereo=replay (repeatable); available: "
                                 + "; ".join(f"{k}: {', '.join(v)}" for k, v in available_backends().items()))
        parser.add_argument("--dataset", help="recording folder for the replay backend")
        parser.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                            help="override one setting of the preset, e.g. localisation.skin_offset=false (repeatable)")

    run = commands.add_parser("run", help="one procedure; writes DIR/report.json and annotated frames")
    common(run)
    run.add_argument("--faults", help="YAML file with `faults: [...]`")
    run.add_argument("--fault", action="append", metavar="KIND:key=value,...",
                     help="one fault, e.g. encoder_slip:at_s=6,axis=insertion,amount=0.5 (repeatable)")
    run.add_argument("--out", help="output folder for report.json and frames")
    run.add_argument("--record", help="record every grab of the rig into this folder (for --backend stereo=replay "
                                      "or swir_tof=replay)")
    run.set_defaults(func=_run)

    campaign = commands.add_parser("campaign", help="many procedures with random faults; safety summary")
    common(campaign)
    campaign.add_argument("--runs", type=int, default=200)
    campaign.add_argument("--faults-per-run", type=int, default=2)
    campaign.add_argument("--window", type=float, default=8.0, help="faults strike uniformly in [0, WINDOW] s")
    campaign.add_argument("--out", help="folder for campaign.json")
    campaign.set_defaults(func=_campaign)

    calibrate = commands.add_parser("calibrate", help="paper 1's rig: make the stored SWIR-TOF registration "
                                                      "from a calibration sequence")
    calibrate.add_argument("preset")
    calibrate.add_argument("--seed", type=int, default=2017)
    calibrate.add_argument("--out", required=True, help="calibration JSON to write")
    calibrate.set_defaults(func=_calibrate)

    cache = commands.add_parser("cache", help="render the preset's frames into device/mock/cache (slow)")
    cache.add_argument("preset")
    cache.set_defaults(func=_cache)

    device.set_defaults(func=lambda args: (device.print_help(), 2)[1])

"""`veinbench dataset generate` and `veinbench dataset verify`."""
from __future__ import annotations

import argparse
import signal
import sys

import yaml

from .card import DEFAULT_LICENCE
from .recipes import recipe


def _value(text: str) -> object:
    """An int or float when the text is one (YAML 1.1 reads `1e-05` as a string), else YAML."""
    for parse in (int, float):
        try:
            return parse(text)
        except ValueError:
            pass
    return yaml.safe_load(text)


def _assignment(text: str) -> tuple[str, object]:
    path, sep, value = text.partition("=")
    if not sep or not path.strip():
        raise argparse.ArgumentTypeError(f"--set: {text!r} must look like PATH=VALUE, e.g. render.spp=16")
    return path.strip(), _value(value.strip())


def register(subparsers) -> None:
    dataset = subparsers.add_parser("dataset", help="generate and verify labelled datasets on disk",
                                    description="Labelled datasets: one folder per sample, a manifest, a card.")
    commands = dataset.add_subparsers(dest="dataset_command", metavar="SUBCOMMAND")
    gen = commands.add_parser(
        "generate", help="render N samples of a preset into a folder or fsspec URL (resumable)",
        description="Render samples 0..N-1 of a preset. Rerun the same command after a crash or Ctrl-C to "
                    "finish the missing samples; the result is byte-identical to an uninterrupted run.")
    gen.add_argument("--preset", required=True, help="scene preset name or YAML path")
    gen.add_argument("--vary", default=None,
                     help="per-sample ranges, e.g. fitzpatrick=I..VI,bmi=18..40,band=850..1550 or band=940|1300 "
                          "('none': no variation; default: the preset's recipe, if any)")
    gen.add_argument("--samples", type=int, default=None, help="number of samples (default: the preset's recipe)")
    gen.add_argument("--out", required=True, help="output folder or fsspec URL (file://, memory://, ...)")
    gen.add_argument("--seed", type=int, default=0, help="master seed; sample i's seed is derived from it")
    where = gen.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    where.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    gen.add_argument("--set", dest="overrides", type=_assignment, action="append", default=[], metavar="PATH=VALUE",
                     help="scene override for every sample, e.g. --set render.spp=16 (repeatable; applied on top "
                          "of the preset recipe's overrides)")
    gen.add_argument("--licence", default=DEFAULT_LICENCE, help=f"licence of the data (default {DEFAULT_LICENCE})")
    gen.add_argument("--no-progress", action="store_true", help="no progress bar")
    gen.set_defaults(func=_generate)
    ver = commands.add_parser("verify", help="check every file of a dataset against its manifest (exit 1 on problems)")
    ver.add_argument("dir", help="dataset folder or fsspec URL")
    ver.set_defaults(func=_verify)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def _generate(args: argparse.Namespace) -> int:
    """Generate; SIGTERM (e.g. from a batch scheduler) stops as cleanly as Ctrl-C."""
    from .generate import generate

    defaults = recipe(args.preset)
    vary = args.vary if args.vary is not None else (defaults.vary if defaults else "")
    samples = args.samples if args.samples is not None else (defaults.samples if defaults else None)
    if samples is None:
        raise ValueError(f"samples: give --samples N (>= 1); preset {args.preset!r} has no default count")
    overrides = dict(defaults.overrides) if defaults else {}
    overrides.update(args.overrides)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        summary = generate(args.out, preset=args.preset, samples=samples, seed=args.seed,
                           vary="" if vary.strip().lower() == "none" else vary, overrides=overrides,
                           workers=args.workers, scheduler=args.scheduler, licence=args.licence,
                           progress=not args.no_progress)
    except KeyboardInterrupt:
        print("interrupted: finished samples are kept; rerun the same command to resume", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"{summary.out}: {summary.ok} samples ok, {summary.skipped} skipped, {summary.rendered} rendered by this "
          f"run in {summary.seconds:.1f} s; dataset hash {summary.hash}")
    return 0


def _verify(args: argparse.Namespace) -> int:
    from .loader import open_dataset
    from .verify import verify

    problems = verify(args.dir)
    if problems:
        print(f"{args.dir}: {len(problems)} problem(s)", file=sys.stderr)
        for problem in problems:
            print(f"  {problem}", file=sys.stderr)
        return 1
    dataset = open_dataset(args.dir)
    print(f"{args.dir}: {len(dataset)} samples ({len(dataset.skipped)} skipped), every file matches the manifest; "
          f"dataset hash {dataset.hash}")
    return 0

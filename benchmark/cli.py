"""The `veinbench` command line: one subcommand per job, each defined next to the code it runs.

Every package that offers a subcommand has a `cli` module with `register(subparsers)`; that function
adds its parser(s) and sets `func` (a callable taking the parsed args and returning an exit code).
"""
from __future__ import annotations

import argparse
import importlib
import sys

#: Modules that contribute subcommands, in the order they appear in `veinbench --help`.
SUBCOMMAND_MODULES = (
    "benchmark.demo_cli",
    "materials.cli",
    "render.cli",
    "render.dataset.cli",
    "detectors.cli",
    "detectors.geometry.cli",
    "benchmark.bench_cli",
    "benchmark.studies.cli",
    "benchmark.papers.cli",
    "benchmark.design.cli",
    "device.cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="veinbench",
        description="Physically based NIR/SWIR skin rendering and vein-detection benchmark.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as err:  # a package whose CLI is not written yet
            if not (name == err.name or name.startswith(f"{err.name}.")):
                raise
            continue
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as err:  # bad input: one clear line, no traceback
        print(f"veinbench {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

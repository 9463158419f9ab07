"""`veinbench demo`: the main job on an embedded default, for a first look after setup."""
from __future__ import annotations

import argparse


def register(subparsers) -> None:
    demo = subparsers.add_parser(
        "demo", help="render the bench-small scene at 940 nm and print the dermis spectra (first run after setup)")
    demo.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    demo.add_argument("--spp", type=int, default=None,
                      help="samples per pixel (default: the estimator's, 4 sub-pixel samples for the kernel)")
    demo.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from benchmark.cli import main

    print("== Tissue optics: dermis, 470-1700 nm ==")
    code = main(["materials", "--tissue", "dermis", "--from", "470", "--to", "1700", "--step", "100"])
    if code:
        return code
    print("\n== bench-small at 940 nm (fast skin interface) ==")
    return main(["render", "bench-small", "--band", "940", "--out", args.out,
                 *(["--spp", str(args.spp)] if args.spp else [])])

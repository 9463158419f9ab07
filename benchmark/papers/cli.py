"""`veinbench papers`: reproduce paper 1 (Fernández & Armada 2017) and paper 2 (Chen et al. 2013) on
synthetic data into one folder (README.md with the side-by-side tables, JSON numbers, PNG figures)."""
from __future__ import annotations

import argparse


def _run(args: argparse.Namespace) -> int:
    from .reproduce import full_settings, quick_settings, reproduce

    reproduce(args.out, quick_settings() if args.quick else full_settings(),
              log=(lambda message: None) if args.quiet else (lambda message: print(message, flush=True)),
              only=args.only)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("papers", help="reproduce both papers' tables and trends on synthetic data",
                                   description=__doc__)
    parser.add_argument("--out", default="results/papers", help="output folder (default results/papers)")
    parser.add_argument("--quick", action="store_true",
                        help="tiny run (one paper-1 scene, 4 subjects, few samples; ~2 min) for tests")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    parser.add_argument("--only", choices=("paper1", "paper2"),
                        help="run one paper and take the other's numbers from its JSON already in --out")
    parser.set_defaults(func=_run)

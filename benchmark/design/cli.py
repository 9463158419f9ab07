"""`veinbench design`: the best LED bands, geometry and polarisers for a population, in one command.

    veinbench design --out results/design            # the default space on paper 2's population
    veinbench design --quick --out /tmp/design       # the CI-sized variant (the `quick` space, ~30 s)
    veinbench design --space my_space.yaml --population park2023 --out DIR

Writes study.json (best design, paper 2's standing with intervals, strata, optimiser comparison,
Pareto front), designs.json (every evaluated design), summary.md, pareto.png, band.png,
strata.png, optimisers.png and previews.png.
"""
from __future__ import annotations

import argparse

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    if args.replot:
        from .plots import replot

        replot(args.out)
        return 0
    from .space import load_space
    from .study import StudyOptions, run_study

    overrides = {}
    if args.population:
        overrides["population"] = args.population
    space = load_space(args.space or ("quick" if args.quick else "default"), overrides)
    options = StudyOptions.quick() if args.quick else StudyOptions()
    changes = {}
    if args.members is not None:
        changes["members"] = args.members
    if args.evaluations is not None:
        changes["evaluations"] = args.evaluations
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.quiet:
        changes["progress"] = False
    if changes:
        import dataclasses

        options = dataclasses.replace(options, **changes)
    record = run_study(space, args.out, options)
    b = record["best"]
    s = record["standing"]
    print(f"best: {b['design']['led']} / {b['design']['camera']} / {b['design']['arrays']} arrays: visible "
          f"{s['best']['value']:.3f} {s['best']['ci95']} at {b['total_power_mW']:.0f} mW; paper 2: "
          f"{s['paper2']['value']:.3f} {s['paper2']['ci95']}; {record['seconds']['total']:.0f} s -> {args.out}")
    return 0


def register(subparsers) -> None:
    """Add the `design` subcommand."""
    parser = subparsers.add_parser("design", help="design optimiser: LED bands, geometry and polarisers for a population",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--space", help="design space: a shipped name or a YAML path (default: `default`, with "
                        "--quick `quick`)")
    parser.add_argument("--population", help="replace the space's population (a shipped name or a YAML path)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--quick", action="store_true", help="CI-sized study: the quick space, 3 members, tiny tables, "
                        "few evaluations, no held-out draw or previews")
    parser.add_argument("--members", type=int, help="use the first N members of the population")
    parser.add_argument("--evaluations", type=int, help="designs per discrete choice (LED x camera x polariser mode)")
    parser.add_argument("--seed", type=int, help="study seed (tables, comparison starts, bootstrap)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--replot", action="store_true", help="only redraw the figures of the study in --out")
    parser.set_defaults(func=_run)

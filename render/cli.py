"""`veinbench slab` and `veinbench render`."""
from __future__ import annotations

import argparse
import json
import math


def _length_mm(text: str) -> float:
    """A thickness in mm; `inf` for a semi-infinite slab."""
    return math.inf if text.strip().lower() in ("inf", "infinite") else float(text)


def register(subparsers) -> None:
    slab = subparsers.add_parser(
        "slab", help="reflectance/transmittance of a slab (physics check against MCML / adding-doubling)",
        description="Collimated normal-incidence Rd, Rsp, Tt of a laterally infinite slab in air, "
                    "computed with the image renderer's random walk (exact interfaces).")
    slab.add_argument("--mua", type=float, required=True, help="absorption coefficient, mm^-1")
    slab.add_argument("--mus", type=float, required=True, help="scattering coefficient, mm^-1")
    slab.add_argument("--g", type=float, required=True, help="Henyey-Greenstein anisotropy")
    slab.add_argument("--n", type=float, required=True, help="refractive index of the slab (air outside)")
    slab.add_argument("--thickness", type=_length_mm, required=True, help="thickness in mm, or inf")
    slab.add_argument("--paths", type=float, default=1e6, help="number of photon paths (default 1e6)")
    slab.add_argument("--offset-mm", type=float, default=0.0, help="beam at lateral position (X, X) mm")
    slab.add_argument("--seed", type=int, default=0)
    slab.add_argument("--passes", type=int, default=10, help="independent passes for the standard errors")
    slab.add_argument("--absorption", choices=("analog", "implicit"), default="analog")
    slab.add_argument("--json", action="store_true", help="print one JSON object")
    slab.set_defaults(func=_run_slab)


def _run_slab(args: argparse.Namespace) -> int:
    from render.slab import simulate_slab

    result = simulate_slab(args.mua, args.mus, args.g, args.n, args.thickness, paths=int(args.paths),
                           offset_mm=args.offset_mm, seed=args.seed, passes=args.passes,
                           absorption=args.absorption)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(f"Rd  = {result.Rd:.5f} ± {result.Rd_stderr:.5f}\nRsp = {result.Rsp:.5f}\n"
              f"Tt  = {result.Tt:.5f} ± {result.Tt_stderr:.5f}\n"
              f"{result.paths:.3g} paths, {result.interactions:.3g} interactions in {result.seconds:.1f} s")
    return 0

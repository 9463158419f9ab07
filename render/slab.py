"""Collimated normal-incidence reflectance and transmittance of a laterally infinite slab in air,
computed with the same random walk as images (exact mode: smooth Fresnel surfaces).

MCML conventions (Wang, Jacques & Zheng 1995): `Rsp` is the specular reflection at entry, the photon
enters with weight 1 − Rsp; `Rd` is the diffuse reflectance (escaping through the top, internal
Fresnel reflection handled by weight splitting); `Tt` the total transmittance including the
unscattered beam. All per unit incident power. Standard errors come from independent passes.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from render.backend import dr, mi
from render.geometry import Geometry, LayerStack
from render.walk import Photons, RegionOptics, Walker, fresnel_split


class SmoothSurfaceExit:
    """A smooth dielectric skin surface: the escaping share w(1 − R) is scored, wR reflects."""

    def __init__(self, n_outside: float = 1.0):
        self.n_outside = n_outside

    def exit(self, p, d, normal, n_inside, w, path_mm, rng):
        r, d_refl, _ = fresnel_split(d, normal, n_inside, mi.Float(self.n_outside))
        return w * (1 - r), mi.Float(0.0), w * r, d_refl


@dataclass(frozen=True)
class SlabResult:
    """Slab reflectance/transmittance per unit incident power, with standard errors."""

    Rd: float
    Rsp: float
    Tt: float
    Rd_stderr: float
    Tt_stderr: float
    paths: int
    passes: int
    interactions: int
    truncated: float
    seconds: float
    mua_mm: float
    mus_mm: float
    g: float
    n: float
    thickness_mm: float
    offset_mm: float
    seed: int
    max_depth: int
    absorption: str

    def to_dict(self) -> dict:
        out = asdict(self)
        if math.isinf(out["thickness_mm"]):
            out["thickness_mm"] = "inf"
        return out


def _check(name: str, value: float, lo: float, hi: float, lo_open: bool = False) -> None:
    ok = (lo < value if lo_open else lo <= value) and value <= hi
    if not ok or math.isnan(value):
        bracket = "(" if lo_open else "["
        raise ValueError(f"{name}: must be in {bracket}{lo}, {hi}], got {value}")


def simulate_slab(mua_mm: float, mus_mm: float, g: float, n: float, thickness_mm: float,
                  paths: int = 1_000_000, offset_mm: float = 0.0, seed: int = 0, passes: int = 10,
                  max_depth: int = 100_000, absorption: str = "analog") -> SlabResult:
    """Rd, Rsp, Tt of a slab (thickness in mm, `math.inf` for semi-infinite; coefficients in mm⁻¹)
    lit at normal incidence at the lateral position (offset_mm, offset_mm)."""
    import time

    _check("mua_mm", mua_mm, 0, 1e4)
    _check("mus_mm", mus_mm, 0, 1e5)
    _check("g", g, -1, 1, lo_open=True)
    if g >= 1:
        raise ValueError(f"g: must be in (-1, 1), got {g}")
    _check("n", n, 1, 3)
    _check("thickness_mm", thickness_mm, 0, math.inf, lo_open=True)
    _check("offset_mm", offset_mm, -1000, 1000)
    if paths < passes or passes < 2:
        raise ValueError(f"paths: must be >= passes >= 2, got paths={paths}, passes={passes}")

    stack = LayerStack(bottoms_mm=(thickness_mm,))
    geometry = Geometry(stack)
    optics = RegionOptics.for_geometry(geometry, mua_mm, mus_mm, g, n)
    walker = Walker(geometry, optics, SmoothSurfaceExit(), max_depth=max_depth, absorption=absorption)
    rsp = ((n - 1) / (n + 1)) ** 2

    per_pass = paths // passes
    rd, tt = [], []
    interactions, truncated = 0, 0.0
    start = time.perf_counter()
    for k in range(passes):
        count = per_pass
        lane = dr.arange(mi.UInt64, count)
        # seed and pass offset as opaque kernel inputs: changing them must not recompile the walk
        rng = mi.PCG32(size=count, initstate=dr.opaque(mi.UInt64, (seed * 0x9E3779B97F4A7C15 + 1) % 2**64),
                       initseq=lane + dr.opaque(mi.UInt64, k * per_pass))
        photons = Photons(
            rng=rng,
            p=mi.Vector3f(offset_mm, offset_mm, 0.0) + dr.zeros(mi.Vector3f, count),
            d=mi.Vector3f(0, 0, -1) + dr.zeros(mi.Vector3f, count),
            w=dr.full(mi.Float, 1.0 - rsp, count),
            region=dr.zeros(mi.UInt32, count),
            depth=dr.zeros(mi.UInt32, count),
            path_mm=dr.zeros(mi.Float, count),
            pid=dr.zeros(mi.UInt32, count),
        )
        totals = walker.run(photons, n_outputs=1)
        rd.append(totals.top[0] / count)
        tt.append(totals.bottom[0] / count)
        interactions += totals.interactions
        truncated += totals.truncated / count
    seconds = time.perf_counter() - start
    rd_arr, tt_arr = np.array(rd), np.array(tt)
    return SlabResult(
        Rd=float(rd_arr.mean()), Rsp=rsp, Tt=float(tt_arr.mean()),
        Rd_stderr=float(rd_arr.std(ddof=1) / math.sqrt(passes)),
        Tt_stderr=float(tt_arr.std(ddof=1) / math.sqrt(passes)),
        paths=per_pass * passes, passes=passes, interactions=interactions,
        truncated=truncated / passes, seconds=seconds,
        mua_mm=mua_mm, mus_mm=mus_mm, g=g, n=n, thickness_mm=thickness_mm,
        offset_mm=offset_mm, seed=seed, max_depth=max_depth, absorption=absorption,
    )

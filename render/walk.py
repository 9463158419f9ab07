"""The photon random walk through tissue, shared by the slab command and image rendering.

A wavefront of photons (one Dr.Jit lane each) steps through the regions of a `Geometry`:
free paths sampled from μt, Henyey–Greenstein scattering, exact boundary crossings with Fresnel
reflection/refraction between regions of different n. Absorption is `analog` (at each interaction
the photon is absorbed with probability μa/μt, so paths end by themselves, without bias) or
`implicit` (MCML's weight × albedo; paths then end only by leaving the tissue or at `max_depth`).
There is no Russian roulette; the weight a path still carries at `max_depth` is reported as the
truncation loss.

What happens when a photon reaches the skin surface from inside is the job of a `SurfaceExit`
(smooth Fresnel for the slab, LED next-event estimation for images): it scores a contribution and
returns the weight and direction with which the photon is reflected back into the tissue.

The walk runs in chunks of `chunk_iters` symbolic-loop iterations; between chunks, finished lanes are
compacted away (`dr.compress`), which keeps the SIMD lanes busy on long-tailed skin paths
(measured 19× faster than one symbolic loop on a semi-infinite μa 0.02, μs 20 /mm, g 0.9 slab).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from render.backend import dr, mi
from render.geometry import Geometry

#: Speed of light in vacuum, mm/s.
C_MM_PER_S = 299_792_458_000.0
#: Scores summed as integers in units of 2⁻⁴⁰ (`fixed_point`, `Walker.run(exact_sums=True)`): integer
#: addition does not depend on the order in which threads add, so the sums are the same bytes for
#: every thread count and schedule, which float atomics are not; scores below 2⁻⁴⁰ (~1e-12) are lost.
FIXED_POINT_SCALE = 2.0 ** 40


def fixed_point(value):
    """A Dr.Jit Float as an Int64 count of 2⁻⁴⁰ (see `FIXED_POINT_SCALE`)."""
    return mi.Int64(dr.round(value * FIXED_POINT_SCALE))


@dataclass
class RegionOptics:
    """Per-region optical coefficients as NumPy arrays (regions, then air_top, air_bottom, lost).

    mua_mm, mus_mm: absorption and scattering coefficients (mm⁻¹); g: HG anisotropy; n: refractive
    index. Build it with `RegionOptics.for_geometry`."""

    mua_mm: np.ndarray
    mus_mm: np.ndarray
    g: np.ndarray
    n: np.ndarray

    @classmethod
    def for_geometry(cls, geometry: Geometry, mua_mm, mus_mm, g, n, n_above: float = 1.0,
                     n_below: float = 1.0, similarity: bool = False) -> "RegionOptics":
        """Coefficients of each tissue region plus the media around it (air by default).

        similarity: apply the similarity relation (g → 0, μs → μs(1 − g)), which keeps μs′ and
        shortens paths by a factor 1/(1 − g)."""
        count = geometry.stack.n_regions
        arrays = [np.broadcast_to(np.asarray(x, dtype=float), (count,)).copy() for x in (mua_mm, mus_mm, g, n)]
        mua, mus, gg, nn = arrays
        for name, arr, lo, hi in (("mua_mm", mua, 0, math.inf), ("mus_mm", mus, 0, math.inf),
                                  ("g", gg, -1, 1), ("n", nn, 1, 3)):
            bad = ~((arr >= lo) & (arr <= hi)) | (name == "g") & (np.abs(arr) >= 1)
            if bad.any():
                raise ValueError(f"{name}: must be in [{lo}, {hi}]{' (open)' if name == 'g' else ''}, "
                                 f"got {arr[bad][0]} for region {int(np.flatnonzero(bad)[0])}")
        if similarity:
            mus, gg = mus * (1 - gg), np.zeros_like(gg)
        pad = np.array([0.0, 0.0, 0.0])
        return cls(np.r_[mua, pad], np.r_[mus, pad], np.r_[gg, pad], np.r_[nn, n_above, n_below, 1.0])


class SurfaceExit(Protocol):
    """What happens when a photon meets the skin surface from inside."""

    def exit(self, p, d, normal, n_inside, w, path_mm, rng):
        """Return (score, extra_path_mm, w_reflected, d_reflected): the contribution scored now
        (and the optical path it still travels outside, for time of flight), and the reflected
        share of the weight with its direction; the walk continues the path with probability
        w_reflected / w at unchanged weight. A surface whose attribute `gains` is true may return
        w_reflected > w: the path then continues with probability 1 at weight w_reflected."""


def reflect(d, normal):
    """Mirror direction of d about the plane with unit normal `normal`."""
    return d - 2 * dr.dot(d, normal) * normal


def fresnel_split(d, normal, n1, n2):
    """Fresnel reflectance R for a ray d going from index n1 into n2 through a surface with unit
    normal `normal` (either orientation), and the reflected and refracted directions."""
    cos_d = dr.dot(d, normal)
    facing = dr.select(cos_d < 0, normal, -normal)  # points back towards the incident side
    cos_i = dr.abs(cos_d)
    r, cos_t, _, eta_ti = mi.fresnel(cos_i, n2 / n1)
    refracted = eta_ti * d + (eta_ti * cos_i - dr.abs(cos_t)) * facing
    return r, d + 2 * cos_i * facing, dr.normalize(refracted)


def sample_hg(d, g, u1, u2):
    """A new direction after Henyey–Greenstein scattering of d with anisotropy g."""
    sq = (1 - g * g) / (1 - g + 2 * g * u1)
    cos_t = dr.select(dr.abs(g) < 1e-4, 1 - 2 * u1, (1 + g * g - sq * sq) / (2 * g))
    cos_t = dr.clip(cos_t, -1, 1)
    sin_t = dr.safe_sqrt(1 - cos_t * cos_t)
    s, c = dr.sincos(2 * dr.pi * u2)
    return mi.Frame3f(d).to_world(mi.Vector3f(sin_t * c, sin_t * s, cos_t))


class Photons:
    """The wavefront state: one lane per photon. `pid` says where its score is accumulated."""

    DRJIT_STRUCT = {
        "rng": mi.PCG32, "p": mi.Vector3f, "d": mi.Vector3f, "w": mi.Float, "region": mi.UInt32,
        "depth": mi.UInt32, "path_mm": mi.Float, "pid": mi.UInt32,
    }

    def __init__(self, rng=None, p=None, d=None, w=None, region=None, depth=None, path_mm=None, pid=None):
        self.rng, self.p, self.d, self.w = rng, p, d, w
        self.region, self.depth, self.path_mm, self.pid = region, depth, path_mm, pid


@dataclass
class WalkTotals:
    """Per-`pid` accumulated scores (NumPy, float64): surface score, its TOF phasor, bottom score,
    and what was lost: weight left at `max_depth`, weight that left through the patch side."""

    top: np.ndarray
    top_re: np.ndarray
    top_im: np.ndarray
    bottom: np.ndarray
    truncated: float
    lost_sideways: float
    interactions: int


class Walker:
    """Runs photon wavefronts through a geometry with given optics and surface behaviour."""

    def __init__(self, geometry: Geometry, optics: RegionOptics, surface: SurfaceExit,
                 max_depth: int = 100_000, chunk_iters: int = 256, f_mod_hz: float = 0.0,
                 absorption: str = "analog", retag=None):
        """`retag(pid, p, d, step, crosses, next_region) -> pid`, when given, is called after every
        free flight (from p along d for `step` mm, ending on the boundary to `next_region` where
        `crosses`) and may move a photon's later scores to another output (`Photons.pid`)."""
        if max_depth < 1:
            raise ValueError(f"max_depth: must be >= 1, got {max_depth}")
        if absorption not in ("analog", "implicit"):
            raise ValueError(f"absorption: must be 'analog' or 'implicit', got {absorption!r}")
        self.geometry = geometry
        self.surface = surface
        self._gains = bool(getattr(surface, "gains", False))
        self.max_depth = max_depth
        self.absorption = absorption
        self.chunk_iters = chunk_iters
        self.retag = retag
        self.k_mod = 2 * math.pi * f_mod_hz / C_MM_PER_S  # rad per mm of optical path
        self.set_optics(optics)

    def set_optics(self, optics: RegionOptics) -> None:
        """Swap the coefficients (e.g. for another band) without recompiling the kernels."""
        self.optics = optics
        self._mua, self._mus, self._g, self._n = (
            mi.Float(np.asarray(a, dtype=np.float32)) for a in (optics.mua_mm, optics.mus_mm, optics.g, optics.n))
        dr.make_opaque(self._mua, self._mus, self._g, self._n)

    @dr.syntax
    def _chunk(self, ph: Photons, alive: mi.Bool, iters: mi.UInt32):
        geo = self.geometry
        stack = geo.stack
        air_top, air_bottom, lost = stack.air_top, stack.air_bottom, stack.lost
        max_depth = dr.opaque(mi.UInt32, self.max_depth)
        top = dr.zeros(mi.Float, dr.width(ph.w))
        top_re = dr.zeros(mi.Float, dr.width(ph.w))
        top_im = dr.zeros(mi.Float, dr.width(ph.w))
        bottom = dr.zeros(mi.Float, dr.width(ph.w))
        side = dr.zeros(mi.Float, dr.width(ph.w))
        events = dr.zeros(mi.UInt32, dr.width(ph.w))
        it = mi.UInt32(0)
        while alive & (it < iters):
            it += 1
            mua = dr.gather(mi.Float, self._mua, ph.region)
            mus = dr.gather(mi.Float, self._mus, ph.region)
            n_here = dr.gather(mi.Float, self._n, ph.region)
            mut = mua + mus
            s = -dr.log(1 - ph.rng.next_float32()) / mut
            t_b, nxt = geo.next_boundary(ph.p, ph.d, ph.region, s)
            crosses = t_b <= s
            step = dr.select(crosses, t_b, s)
            if self.retag is not None:
                ph.pid = self.retag(ph.pid, ph.p, ph.d, step, crosses, nxt)
            ph.p = ph.p + ph.d * step
            ph.path_mm += n_here * step
            if crosses:
                normal = geo.boundary_normal(ph.p, ph.region, nxt)
                n_next = dr.gather(mi.Float, self._n, nxt)
                if nxt == air_top:
                    score, extra, w_refl, d_refl = self.surface.exit(
                        ph.p, ph.d, normal, n_here, ph.w, ph.path_mm, ph.rng)
                    top += score
                    if self.k_mod != 0:
                        sn, cs = dr.sincos(self.k_mod * (ph.path_mm + extra))
                        top_re += score * cs
                        top_im += score * sn
                    # the reflected share goes on stochastically (MCML's default), which ends
                    # a path at its first escape instead of tracing ever-fainter echoes
                    reflect_p = w_refl / dr.maximum(ph.w, 1e-30)
                    ph.d = d_refl
                    alive = ph.rng.next_float32() < reflect_p
                    if self._gains:
                        ph.w = dr.maximum(ph.w, w_refl)
                elif nxt == air_bottom:
                    r, d_refl, _ = fresnel_split(ph.d, normal, n_here, n_next)
                    bottom += ph.w * (1 - r)
                    ph.d = d_refl
                    alive = ph.rng.next_float32() < r
                elif nxt == lost:
                    side += ph.w
                    alive = mi.Bool(False)
                else:
                    r, d_refl, d_refr = fresnel_split(ph.d, normal, n_here, n_next)
                    if ph.rng.next_float32() < r:
                        ph.d = d_refl
                    else:
                        ph.d = d_refr
                        ph.region = nxt
            else:
                if self.absorption == "analog":
                    alive = ph.rng.next_float32() * mut < mus
                else:
                    ph.w *= mus / mut
                g = dr.gather(mi.Float, self._g, ph.region)
                ph.d = sample_hg(ph.d, g, ph.rng.next_float32(), ph.rng.next_float32())
                ph.depth += 1
                events += 1
                alive &= ph.depth < max_depth
        return ph, alive, top, top_re, top_im, bottom, side, events

    def run(self, photons: Photons, n_outputs: int, progress=None, exact_sums: bool = False) -> WalkTotals:
        """Walk `photons` until every one has left or reached `max_depth`; scores are summed per
        `pid` into arrays of length `n_outputs` (with `exact_sums`, in fixed point: the same bytes
        whatever the thread count, `FIXED_POINT_SCALE`)."""
        acc = [dr.zeros(mi.Int64 if exact_sums else mi.Float, n_outputs) for _ in range(4)]
        truncated = 0.0
        lost_sideways = 0.0
        interactions = 0
        ph = photons
        alive = dr.full(mi.Bool, True, dr.width(ph.w))
        iters = dr.opaque(mi.UInt32, self.chunk_iters)
        while dr.width(ph.w) > 0:
            ph, alive, top, top_re, top_im, bottom, side, events = self._chunk(ph, alive, iters)
            for a, v in zip(acc, (top, top_re, top_im, bottom)):
                dr.scatter_reduce(dr.ReduceOp.Add, a, fixed_point(v) if exact_sums else v, ph.pid)
            at_limit = (~alive) & (ph.depth >= self.max_depth)
            stats = dr.sum(dr.select(at_limit, ph.w, 0.0)), dr.sum(side), dr.sum(mi.Float(events))
            dr.eval(ph, alive, acc, stats)
            truncated += float(stats[0][0])
            lost_sideways += float(stats[1][0])
            interactions += int(stats[2][0])
            keep = dr.compress(alive)
            if progress is not None:
                progress(dr.width(keep))
            if dr.width(keep) == 0:
                break
            ph = dr.gather(Photons, ph, keep)
            alive = dr.full(mi.Bool, True, dr.width(keep))
        out = [np.asarray(a, dtype=np.float64) / (FIXED_POINT_SCALE if exact_sums else 1.0) for a in acc]
        return WalkTotals(*out, truncated=truncated, lost_sideways=lost_sideways, interactions=interactions)

"""Vectorised photon-packet random walk through a `LayeredMedium` (NumPy, one array slot per packet).

Per step: a free path s = −ln ξ / μt of the current region; the nearest boundary along the
direction (the region's planes, or the cylinder: entering from its host layer, leaving from inside);
if the boundary comes first the packet moves there and meets it, else it interacts: it is absorbed
with probability μa/μt (analog absorption) or scattered by Henyey–Greenstein. At a boundary between
regions the packet is reflected or refracted stochastically with the Fresnel reflectance (`optics`);
at the skin surface the surface model scores its expected exit and the packet goes on reflected
with the model's reflection probability; through the bottom of a finite stack its Fresnel
transmittance is scored as transmission. Packets that reach `max_events` scatterings stop and
their weight is reported as truncated. Every random number comes from the caller's generator.

`nee_up=True` adds next-event estimation of the radiance leaving straight up (along +z) for a
smooth surface: at every scattering event at depth z in layer k, the packet scores
w p_HG(u_z) e^{−τ(z)} Π T_j(0) / n_k², the radiance (per unit area, integrated over the surface)
of the collision reaching the air along the vertical through the planar boundaries above it
(τ the optical depth Σ μt Δz up to the surface, T_j(0) each boundary's normal-incidence Fresnel
transmittance, 1/n_k² the solid-angle compression dΩ_air/dΩ_k = n_k² of a normal ray). Events whose
vertical meets the cylinder score nothing there; the light that reaches the surface through the
cylinder, or after any reflection since the packet's last scattering ("bent" flights), is scored
instead by the surface's exit tally, which then counts only bent flights (as the radiance averaged
over its exit-angle bin: the one approximation, confined to those flights). The two sets of paths
are disjoint and together complete.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from benchmark.independent_mc.medium import LayeredMedium
from benchmark.independent_mc.optics import hg_cosine, reflect_refract, turn, fresnel_reflectance


#: Region codes beyond the tissue: the air above the skin and the medium below a finite stack.
ABOVE, BELOW = -1, -2


class Tally(Protocol):
    """Receives the scores: lateral exit position x (mm), surface channel, score (packet weight ×
    the surface's score), geometric and optical (n-weighted) path inside the tissue (mm)."""

    def add(self, x_mm: np.ndarray, channel: np.ndarray, score: np.ndarray, path_mm: np.ndarray,
            optical_path_mm: np.ndarray) -> None: ...


@dataclass
class WalkResult:
    """What the tally did not see: weight transmitted through the bottom, weight truncated at
    `max_events`, and the number of interactions (absorptions and scatterings)."""

    transmitted: float
    truncated: float
    interactions: int


def _cylinder_roots(x, z, ux, uz, cyl):
    """Ray parameters (t1 ≤ t2) where the line (x, z) + t (ux, uz) meets the cylinder's circle; NaN if it misses."""
    dx, dz = x - cyl.x_mm, z + cyl.depth_mm
    a = ux * ux + uz * uz
    b = dx * ux + dz * uz
    c = dx * dx + dz * dz - cyl.radius_mm ** 2
    disc = b * b - a * c
    ok = (disc >= 0) & (a > 1e-14)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    a_safe = np.where(ok, a, 1.0)
    return np.where(ok, (-b - sq) / a_safe, np.nan), np.where(ok, (-b + sq) / a_safe, np.nan)


def _vertical_escape(medium: LayeredMedium) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per layer, from its top boundary straight up to the surface: the optical depth τ, the product
    of the normal-incidence Fresnel transmittances of every boundary on the way (the skin surface
    included) and the optical path Σ n Δz (mm)."""
    mut = medium.array("mua") + medium.array("mus")
    n = medium.array("n")
    thick = np.diff(np.r_[0.0, np.asarray(medium.bottoms_mm[:-1], float)])
    tau = np.r_[0.0, np.cumsum(mut[:medium.n_layers - 1] * thick)]
    t_surface = 1 - fresnel_reflectance(1.0, n[0], medium.n_above)[0]
    t_inner = [1 - fresnel_reflectance(1.0, n[k], n[k - 1])[0] for k in range(1, medium.n_layers)]
    opt = np.r_[0.0, np.cumsum(n[:medium.n_layers - 1] * thick)]
    return tau, t_surface * np.r_[1.0, np.cumprod(t_inner)], opt


def _score_nee(medium, x, z, uz, w, region, escape, tally: Tally, path, opath):
    """Append the vertical next-event scores of the scattering events (see the module docstring)."""
    tau_top, trans_top, opt_top = escape
    layer = np.minimum(region, medium.n_layers - 1)
    ok = region < medium.n_layers
    cyl = medium.cylinder
    if cyl is not None:
        dx = x - cyl.x_mm
        half = np.sqrt(np.clip(cyl.radius_mm ** 2 - dx * dx, 0.0, None))
        ok &= ~((np.abs(dx) < cyl.radius_mm) & (z < -cyl.depth_mm + half))
    mut = medium.array("mua")[layer] + medium.array("mus")[layer]
    rise = medium.array("z_top")[layer] - z
    tau = tau_top[layer] + mut * rise
    g = medium.array("g")[layer]
    phase = (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * uz) ** 1.5)
    n = medium.array("n")[layer]
    score = w * phase * np.exp(-tau) * trans_top[layer] / (n * n)
    keep = ok & (score > 0)
    if keep.any():
        tally.add(x[keep], np.zeros(int(keep.sum()), int), score[keep], path[keep] - z[keep],
                  opath[keep] + opt_top[layer[keep]] + n[keep] * rise[keep])


def walk(medium: LayeredMedium, surface, x0_mm: np.ndarray, rng: np.random.Generator, tally: Tally,
         launch_weight: np.ndarray | float = 1.0, max_events: int = 100_000, nee_up: bool = False) -> WalkResult:
    """Launch one packet per entry of `x0_mm` (lateral entry positions, mm) with weight
    `launch_weight` × the surface's entry weight, and walk every packet until it is absorbed, leaves
    or reaches `max_events` scatterings. Scores carry the packet weight."""
    count = len(x0_mm)
    ux, uy, uz, w = surface.enter(count, rng)
    w = w * launch_weight
    x = np.asarray(x0_mm, float).copy()
    z = np.zeros(count)
    region = np.zeros(count, np.int64)
    events = np.zeros(count, np.int64)
    path = np.zeros(count)
    opath = np.zeros(count)
    mua, mus, gg, nn = (medium.array(k) for k in ("mua", "mus", "g", "n"))
    z_top, z_bot = medium.array("z_top"), medium.array("z_bot")
    n_layers = medium.n_layers
    cyl = medium.cylinder
    vein = n_layers
    bent = np.zeros(count, bool)
    if nee_up:
        escape = _vertical_escape(medium)
    transmitted = truncated = 0.0
    interactions = 0
    while x.size:
        m_a, m_s, n_here = mua[region], mus[region], nn[region]
        mut = m_a + m_s
        s = -np.log(1.0 - rng.random(x.size)) / mut
        # planar boundaries of the current layer (none inside the cylinder)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_up = np.where(uz > 0, (z_top[region] - z) / uz, np.inf)
            t_dn = np.where(uz < 0, (z_bot[region] - z) / uz, np.inf)
        t_b = np.minimum(t_up, t_dn)
        nxt = np.where(t_up < t_dn, region - 1, np.where(region + 1 == n_layers, BELOW, region + 1))
        kind = np.where(t_up < t_dn, 1, 2)  # 1 plane above, 2 plane below, 3 cylinder
        if cyl is not None:
            t1, t2 = _cylinder_roots(x, z, ux, uz, cyl)
            in_cyl = region == vein
            t_enter = np.where((region == cyl.layer) & (t1 > 1e-12), t1, np.inf)
            t_leave = np.where(in_cyl & (t2 > 0), t2, np.inf)
            t_c = np.where(in_cyl, t_leave, t_enter)
            t_b = np.where(in_cyl, np.inf, t_b)
            hit_c = t_c < t_b
            t_b = np.where(hit_c, t_c, t_b)
            nxt = np.where(hit_c, np.where(in_cyl, cyl.layer, vein), nxt)
            kind = np.where(hit_c, 3, kind)
        t_b = np.nan_to_num(t_b, nan=np.inf)
        crosses = t_b <= s
        step = np.where(crosses, t_b, s)
        x = x + ux * step
        z = z + uz * step
        path += step
        opath += n_here * step
        alive = np.ones(x.size, bool)
        # interactions
        inter = ~crosses
        if inter.any():
            idx = np.flatnonzero(inter)
            interactions += idx.size
            absorbed = rng.random(idx.size) * mut[idx] < m_a[idx]
            alive[idx[absorbed]] = False
            sc = idx[~absorbed]
            if nee_up:
                _score_nee(medium, x[sc], z[sc], uz[sc], w[sc], region[sc], escape, tally, path[sc], opath[sc])
                bent[sc] = False
            cos_t = hg_cosine(gg[region[sc]], rng.random(sc.size))
            ux[sc], uy[sc], uz[sc] = turn(ux[sc], uy[sc], uz[sc], cos_t, 2 * np.pi * rng.random(sc.size))
            events[sc] += 1
        # planar boundaries: snap onto the plane
        plane = crosses & (kind != 3)
        z = np.where(plane & (kind == 1), z_top[region], z)
        z = np.where(plane & (kind == 2), z_bot[region], z)
        top = plane & (nxt == ABOVE)
        if top.any():
            idx = np.flatnonzero(top)
            score, channel, r_refl = surface.exit(uz[idx])
            # with next-event estimation only bent flights after a scattering are left to score here
            keep = (channel >= 0) & ((bent[idx] & (events[idx] > 0)) if nee_up else True)
            if keep.any():
                hit = idx[keep]
                tally.add(x[hit], channel[keep], w[hit] * score[keep], path[hit], opath[hit])
            back = rng.random(idx.size) < r_refl
            uz[idx[back]] = -uz[idx[back]]
            bent[idx[back]] = True
            alive[idx[~back]] = False
        bottom = plane & (nxt == BELOW)
        if bottom.any():
            idx = np.flatnonzero(bottom)
            r, _ = fresnel_reflectance(-uz[idx], n_here[idx], medium.n_below)
            transmitted += float(np.sum(w[idx] * (1 - r)))
            back = rng.random(idx.size) < r
            uz[idx[back]] = -uz[idx[back]]
            bent[idx[back]] = True
            alive[idx[~back]] = False
        inner = crosses & ~top & ~bottom
        if inner.any():
            idx = np.flatnonzero(inner)
            if cyl is not None:
                on_c = kind[idx] == 3
                nx = np.where(on_c, (x[idx] - cyl.x_mm) / cyl.radius_mm, 0.0)
                nz = np.where(on_c, (z[idx] + cyl.depth_mm) / cyl.radius_mm, 1.0)
            else:
                nx, nz = np.zeros(idx.size), np.ones(idx.size)
            ox, oy, oz, through = reflect_refract(ux[idx], uy[idx], uz[idx], nx, nz, n_here[idx], nn[nxt[idx]],
                                                  rng.random(idx.size))
            ux[idx], uy[idx], uz[idx] = ox, oy, oz
            region[idx[through]] = nxt[idx[through]]
            bent[idx] |= ~through | (kind[idx] == 3)
        over = alive & (events >= max_events)
        truncated += float(np.sum(w[over]))
        alive &= ~over
        if not alive.all():
            x, z, ux, uy, uz, w, region, events, path, opath, bent = (
                a[alive] for a in (x, z, ux, uy, uz, w, region, events, path, opath, bent))
    return WalkResult(transmitted, truncated, interactions)

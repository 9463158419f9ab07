"""Monte Carlo tables of layered skin for the kernel image estimator (`render.kernel_image`).

Both tables come from the validated random walk (`render.walk`) with the `fast` skin interface:
photons start at one surface point with that interface's entry (directions cosine-distributed in
the escape cone, weight T_skin(θ′)·(1/n²)/T̄_air, the camera's T_air(θ_c) left out), and every
arrival at the surface from inside scores w·T_skin(θ_b)/(π T̄_skin), the radiance sent out per unit
Fresnel-weighted irradiance, before the photon is reflected back with probability 1 − T_skin.

* `tally_kernel`: the spatially resolved reflectance k(Δu, Δv) of the vein-free stack, tallied per
  mm² on a square grid of chart cells (`render.surface_chart`) around the launch point, with the
  weight that lands beyond the grid kept apart (CONV's impulse response, Wang & Jacques 1995).

Every table holds the intensity (each score as it is); with f_mod_hz also the path-length phasor
(each score times exp(i k L), L the optical path in the tissue), from the same photons. Channel 0
is the intensity and channel 1 the phasor (`Kernel.channel`, `ShadowProfile.channel`).
* `tally_vein_profiles`: the shadow of each straight vein, S(d) = 1 + ΔT(d)/T, for photons entering
  at the chart distance d from the vein's axis; ΔT is the change of their total score when the vein
  is there, measured with the same random numbers with and without it (correlated sampling: a path
  that never meets the vein scores the same twice, so it adds no noise), T the kernel's total.
* `tally_edge_profile`: the same for the lateral edge of a finite patch (or a limb's end), as the
  ratio of the walk that loses what crosses the edge to the unbounded walk cut at it.

Each table is tallied in `batches` independent parts, whose spread gives the standard error; its
sums are fixed point (`render.walk.FIXED_POINT_SCALE`), so a seed gives the same bytes whatever the
thread count.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from render.backend import dr, mi
from render.geometry import Geometry, LayerStack, VeinTube
from render.walk import C_MM_PER_S, FIXED_POINT_SCALE, Photons, RegionOptics, Walker, fixed_point, reflect

#: Length (mm) of the straight vein of a profile tally on each side of the launch line.
PROFILE_TUBE_HALF_LENGTH_MM = 100.0
#: Half width (mm) of the patch whose edge an edge-profile tally launches next to.
EDGE_HALF_WIDTH_MM = 100.0
#: Axial offsets t (mm) at which a vein shadow's axial share C(d, t) is tabulated (`tally_axial_shares`).
AXIAL_OFFSETS_MM = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.5, 8.0])


@dataclass
class Kernel:
    """k per batch (batches, 2n+1 rows along v, 2n+1 columns along u) in mm⁻², centred on the
    launch point, the cell size `cell_mm`, the total beyond the grid per batch, walk statistics,
    and with TOF the same for the phasor (complex; None without)."""

    density: np.ndarray
    cell_mm: float
    beyond: np.ndarray
    interactions: int
    photons: int
    phasor_density: np.ndarray | None = None
    phasor_beyond: np.ndarray | None = None

    def channel(self, c: int) -> tuple[np.ndarray, np.ndarray]:
        """(density, beyond) of channel 0 (intensity) or 1 (phasor)."""
        return (self.density, self.beyond) if c == 0 else (self.phasor_density, self.phasor_beyond)

    @property
    def total(self) -> np.ndarray:
        """∫ k dA per batch (the grid plus what lies beyond it)."""
        return self.density.sum(axis=(1, 2)) * self.cell_mm ** 2 + self.beyond

    @property
    def phasor_total(self) -> np.ndarray | None:
        """The phasor's ∫ k dA per batch (None without TOF)."""
        if self.phasor_density is None:
            return None
        return self.phasor_density.sum(axis=(1, 2)) * self.cell_mm ** 2 + self.phasor_beyond


@dataclass
class ShadowProfile:
    """S(d) per batch (batches, bins) at chart distances `distance_mm` (bin centres) from the axis
    of a straight vein of `radius_mm` whose axis lies `depth_mm` below the surface (both 0 for a
    patch edge, whose d is the distance inside the edge)."""

    distance_mm: np.ndarray
    shadow: np.ndarray
    depth_mm: float
    radius_mm: float
    interactions: int
    photons: int
    phasor_shadow: np.ndarray | None = None
    #: C(d, t) per batch (batches, bins, `AXIAL_OFFSETS_MM`) at `axial_distance_mm`, when tallied
    #: (`tally_axial_shares`: only for a vein with an end in view).
    axial_share: np.ndarray | None = None
    axial_distance_mm: np.ndarray | None = None

    def channel(self, c: int) -> np.ndarray:
        """S of channel 0 (intensity) or 1 (the phasor's, complex)."""
        return self.shadow if c == 0 else self.phasor_shadow


class _TallyExit:
    """`SurfaceExit` for tallies: scores with the fast interface per unit irradiance; with a grid,
    scatters the score into the chart cell of the exit point instead of returning it."""

    def __init__(self, surface, chart_kind: str, radius_mm: float, k_mod: float, grid=None,
                 clip: tuple[int, float] | None = None):
        self.surface = surface
        self.cylinder = chart_kind == "cylinder"
        self.radius = radius_mm
        self.k_mod = k_mod
        self.grid = grid  # (cell_mm, half_cells, [acc_re, acc_im or None])
        self.clip = clip  # (chart axis 0 = u or 1 = v, bound mm): exits beyond it score nothing

    def exit(self, p, d, normal, n_inside, w, path_mm, rng):
        per_irradiance, reflected = self.surface.fast_exit(dr.dot(d, normal))
        score = w * per_irradiance
        u = self.radius * dr.atan2(p.x, p.z + self.radius) if self.cylinder else p.x
        if self.clip is not None:
            axis, bound = self.clip
            score = dr.select((u if axis == 0 else p.y) <= bound, score, 0.0)
        if self.grid is not None:
            cell, half, acc = self.grid
            i = mi.Int32(dr.round(u / cell)) + half
            j = mi.Int32(dr.round(p.y / cell)) + half
            side = 2 * half + 1
            inside = (i >= 0) & (i < side) & (j >= 0) & (j < side)
            index = mi.UInt32(dr.select(inside, j * side + i, side * side))
            dr.scatter_reduce(dr.ReduceOp.Add, acc[0], fixed_point(score), index)
            if self.k_mod:
                s, c = dr.sincos(self.k_mod * path_mm)
                dr.scatter_reduce(dr.ReduceOp.Add, acc[1], fixed_point(score * c), index)
                dr.scatter_reduce(dr.ReduceOp.Add, acc[2], fixed_point(score * s), index)
            score = mi.Float(0.0)
        return score, mi.Float(0.0), w * reflected, reflect(d, normal)


def _launch(surface, chart_kind: str, radius_mm: float, u_mm, n: int, seed: int, pid, v_mm=0.0) -> Photons:
    """`n` photons entering at chart points (u_mm, v_mm) (Dr.Jit Floats or numbers) with the fast
    interface's entry; random numbers from PCG32 streams seeded by `seed`."""
    lane = dr.arange(mi.UInt64, n)
    rng = mi.PCG32(size=n, initstate=dr.opaque(mi.UInt64, seed % 2**64), initseq=lane)
    u = u_mm if isinstance(u_mm, mi.Float) else mi.Float(u_mm)
    v = v_mm if isinstance(v_mm, mi.Float) else mi.Float(v_mm)
    if chart_kind == "cylinder":
        phi = u / radius_mm
        sin_p, cos_p = dr.sincos(phi)
        normal = mi.Vector3f(sin_p, 0.0, cos_p)
        p = mi.Vector3f(radius_mm * sin_p, v, radius_mm * cos_p - radius_mm)
    else:
        normal = mi.Vector3f(0.0, 0.0, 1.0)
        p = mi.Vector3f(u, v, 0.0)
    d_in, t_skin = surface.fast_entry(normal, rng.next_float32(), rng.next_float32())
    weight = t_skin * surface.cone / surface._tbar_air
    p = dr.zeros(mi.Vector3f, n) + p
    return Photons(rng=rng, p=p, d=d_in, w=dr.zeros(mi.Float, n) + weight, region=dr.zeros(mi.UInt32, n),
                   depth=dr.zeros(mi.UInt32, n), path_mm=dr.zeros(mi.Float, n), pid=pid)


def _vein_free(stack: LayerStack) -> LayerStack:
    return LayerStack(stack.bottoms_mm, kind=stack.kind, radius_mm=stack.radius_mm, half_extent_mm=None)


def tally_kernel(stack: LayerStack, optics: RegionOptics, surface, photons: int, batches: int, seed: int,
                 cell_mm: float, half_width_mm: float, max_depth: int, f_mod_hz: float = 0.0) -> Kernel:
    """The vein-free kernel of `stack` (its layers only; `optics` may carry vein regions after
    them, which are ignored) from `photons` photons in `batches` walks (see the module docstring)."""
    free = _vein_free(stack)
    n_l = free.n_layers
    geometry = Geometry(free)
    layer_optics = RegionOptics.for_geometry(geometry, optics.mua_mm[:n_l], optics.mus_mm[:n_l], optics.g[:n_l],
                                             optics.n[:n_l])
    half = int(math.ceil(half_width_mm / cell_mm))
    side = 2 * half + 1
    k_mod = 2 * math.pi * f_mod_hz / C_MM_PER_S
    acc = [dr.zeros(mi.Int64, side * side + 1) for _ in range(3 if k_mod else 1)]  # fixed point
    exit_ = _TallyExit(surface, free.kind, free.radius_mm, k_mod, grid=(cell_mm, half, acc))
    walker = Walker(geometry, layer_optics, exit_, max_depth=max_depth)
    per_batch = photons // batches
    density, beyond, interactions = [], [], 0
    for b in range(batches):
        for k in range(len(acc)):
            acc[k] = dr.zeros(mi.Int64, side * side + 1)
        photons_b = _launch(surface, free.kind, free.radius_mm, 0.0, per_batch, seed * 1_000_003 + b,
                            dr.zeros(mi.UInt32, per_batch))
        totals = walker.run(photons_b, n_outputs=1)
        interactions += totals.interactions
        sums = [np.asarray(a, np.float64) / FIXED_POINT_SCALE for a in acc]
        channels = [sums[0]] + ([sums[1] + 1j * sums[2]] if k_mod else [])
        values = np.stack(channels)
        density.append(values[:, :-1].reshape(len(channels), side, side) / (per_batch * cell_mm ** 2))  # rows v, columns u
        beyond.append(values[:, -1] / per_batch)
    density, beyond = np.stack(density, axis=1), np.stack(beyond, axis=1)  # (channels, batches, ...)
    phasor = (density[1], beyond[1]) if k_mod else (None, None)
    return Kernel(density[0].real, cell_mm, beyond[0].real, interactions, per_batch * batches, *phasor)


def _binned_launch_points(edges_mm: np.ndarray, photons_per_bin: int, position, seed: int, batch: int):
    """Chart launch points (u, v) and bin index (pid) of `photons_per_bin` photons per distance bin,
    uniform within each bin, for batch `batch`: `position(d)` maps a distance to the chart point."""
    lower = mi.Float(edges_mm[:-1].astype(np.float32))
    widths = mi.Float(np.diff(edges_mm).astype(np.float32))
    n = (len(edges_mm) - 1) * photons_per_bin
    pid = dr.arange(mi.UInt32, n) // photons_per_bin
    jitter = mi.PCG32(size=n, initstate=dr.opaque(mi.UInt64, (seed * 7_919 + batch) % 2**64),
                      initseq=dr.arange(mi.UInt64, n)).next_float32()
    u, v = position(dr.gather(mi.Float, lower, pid) + jitter * dr.gather(mi.Float, widths, pid))
    return u, v, pid


def _twin_profiles(perturbed: list[tuple[LayerStack, list]], reference: tuple[LayerStack, list], clip, surface,
                   photons_per_bin: int, edges_mm: np.ndarray, position, batches: int, seed: int, max_depth: int,
                   f_mod_hz: float) -> tuple[np.ndarray, list[np.ndarray], np.ndarray, int, int]:
    """Mean total score per photon, per channel, batch and distance bin, of the same photons walked
    through each perturbed (stack, coefficients) and once through the reference one: (bin centres,
    one (channels, batches, bins) array per perturbed stack, the reference's, events, paths). `position(d)` gives
    the chart launch point (u, v) at distance d; `clip` bounds the reference walk's exits."""
    k_mod = 2 * math.pi * f_mod_hz / C_MM_PER_S
    walkers = []
    for (st, coeff), bound in zip([*perturbed, reference], [None] * len(perturbed) + [clip]):
        geometry = Geometry(st)
        walkers.append(Walker(geometry, RegionOptics.for_geometry(geometry, *coeff),
                              _TallyExit(surface, st.kind, st.radius_mm, k_mod, clip=bound), max_depth=max_depth,
                              f_mod_hz=f_mod_hz))
    edges_mm = np.asarray(edges_mm, float)
    bins = len(edges_mm) - 1
    n = bins * photons_per_bin
    kind, radius = reference[0].kind, reference[0].radius_mm
    means = [[] for _ in walkers]
    interactions = 0
    for b in range(batches):
        u, v, pid = _binned_launch_points(edges_mm, photons_per_bin, position, seed, b)
        for walker, out in zip(walkers, means):  # the same photons in every stack
            totals = walker.run(_launch(surface, kind, radius, u, n, seed * 1_000_003 + 17 * b + 5, pid, v),
                                n_outputs=bins, exact_sums=True)
            interactions += totals.interactions
            channels = [totals.top] + ([totals.top_re + 1j * totals.top_im] if k_mod else [])
            out.append(np.stack(channels) / photons_per_bin)
    centres = 0.5 * (edges_mm[:-1] + edges_mm[1:])
    arrays = [np.stack(m, axis=1) for m in means]
    return centres, arrays[:-1], arrays[-1], interactions, len(walkers) * n * batches


def _layer_coefficients(optics: RegionOptics, n_layers: int, extra=None) -> list:
    arrays = (optics.mua_mm, optics.mus_mm, optics.g, optics.n)
    if extra is None:
        return [np.asarray(a)[:n_layers] for a in arrays]
    return [np.r_[np.asarray(a)[:n_layers], [v]] for a, v in zip(arrays, extra)]


@dataclass(frozen=True)
class VeinSpec:
    """A straight vein of a profile tally: blood optics (μa, μs mm⁻¹, g, n), the layer that holds
    it, the depth of its axis below the surface and its radius (mm)."""

    optics: tuple[float, float, float, float]
    layer: int
    depth_mm: float
    radius_mm: float


def tally_vein_profiles(stack: LayerStack, optics: RegionOptics, veins: list[VeinSpec], reference_total: np.ndarray,
                        surface, photons_per_bin: int, edges_mm: np.ndarray, batches: int, seed: int, max_depth: int,
                        f_mod_hz: float = 0.0) -> list[ShadowProfile]:
    """S(d) of each straight vein along v in the distance bins `edges_mm` (values at the bin
    centres), from `photons_per_bin` photons per bin and batch entering uniformly within the bin.
    The same photons walk every vein's stack and, once, the vein-free one; `reference_total` is the
    kernel's total T per channel (its mean over batches: the intensity's, and with TOF the phasor's)."""
    free = _vein_free(stack)
    n_l = free.n_layers
    perturbed = []
    for vein in veins:
        ends = [[0.0, -PROFILE_TUBE_HALF_LENGTH_MM, -vein.depth_mm], [0.0, PROFILE_TUBE_HALF_LENGTH_MM, -vein.depth_mm]]
        veined = LayerStack(free.bottoms_mm, kind=free.kind, radius_mm=free.radius_mm, half_extent_mm=None,
                            veins=(VeinTube(np.array(ends), vein.radius_mm, vein.layer),))
        perturbed.append((veined, _layer_coefficients(optics, n_l, vein.optics)))
    centres, with_vein, without, interactions, paths = _twin_profiles(
        perturbed, (free, _layer_coefficients(optics, n_l)), None, surface, photons_per_bin, edges_mm,
        lambda d: (d, mi.Float(0.0)), batches, seed, max_depth, f_mod_hz)
    share = interactions // max(len(veins), 1), paths // max(len(veins), 1)
    total = np.asarray(reference_total)[:, None, None]
    shadows = [1 + (w - without) / total for w in with_vein]  # (channels, batches, bins)
    return [ShadowProfile(centres, sh[0].real, v.depth_mm, v.radius_mm, *share, sh[1] if len(sh) > 1 else None)
            for v, sh in zip(veins, shadows)]


def tally_edge_profile(stack: LayerStack, optics: RegionOptics, axis: int, surface,
                       photons_per_bin: int, edges_mm: np.ndarray, batches: int, seed: int, max_depth: int,
                       f_mod_hz: float = 0.0) -> ShadowProfile:
    """S(e) of the lateral edge of a finite patch (or the end of a limb) at chart distance e inside
    it, across chart axis `axis` (0: u = x, planar only; 1: v = y): the walk loses what crosses the
    edge, against the vein-free kernel cut at the edge (the image gets no light from beyond it):
    S = T_edge/T_cut, a ratio of correlated estimates. The same random numbers walk a patch whose edge lies at +`EDGE_HALF_WIDTH_MM` and the unbounded
    stack, whose exits beyond that line are not counted."""
    free = _vein_free(stack)
    n_l = free.n_layers
    bound = EDGE_HALF_WIDTH_MM  # the far edge lies 2 × that away: out of reach
    other = 2 * free.radius_mm if free.kind == "cylinder" else bound
    extent = (bound, bound) if axis == 0 else (other, bound)
    if axis == 0 and free.kind == "cylinder":
        raise ValueError("axis: a limb has edges only along v (its ends)")
    edged = LayerStack(free.bottoms_mm, kind=free.kind, radius_mm=free.radius_mm, half_extent_mm=extent)
    coeff = _layer_coefficients(optics, n_l)
    position = (lambda e: (bound - e, mi.Float(0.0))) if axis == 0 else (lambda e: (mi.Float(0.0), bound - e))
    centres, (edged_total,), cut_total, interactions, paths = _twin_profiles(
        [(edged, coeff)], (free, coeff), (axis, bound), surface, photons_per_bin, edges_mm, position, batches, seed,
        max_depth, f_mod_hz)
    ratio = edged_total / cut_total  # (channels, batches, bins)
    return ShadowProfile(centres, ratio[0].real, 0.0, 0.0, interactions, paths, ratio[1] if len(ratio) > 1 else None)


#: Width (mm) of the axial bins of first contacts (every `AXIAL_OFFSETS_MM` is a multiple of it).
AXIAL_BIN_MM = 0.25


def _axial_bin(v, reach_mm: float):
    """Index of the axial bin of v (mm): 0 below −reach, then `AXIAL_BIN_MM` bins, the last past +reach."""
    cells = int(round(2 * reach_mm / AXIAL_BIN_MM))
    index = mi.Int32(dr.floor((v + reach_mm) / AXIAL_BIN_MM)) + 1
    return mi.UInt32(dr.clip(index, 0, cells + 1))  # reach_mm is the module's constant: no recompilation


def tally_axial_shares(stack: LayerStack, optics: RegionOptics, veins: list[VeinSpec], surface,
                       photons_per_bin: int, edges_mm: np.ndarray, batches: int, seed: int,
                       max_depth: int) -> list[np.ndarray]:
    """Per straight vein, C(d, t) per batch (batches, bins, `AXIAL_OFFSETS_MM`): the share of its
    shadow ΔT(d) carried by the paths whose first contact with the vein lies less than t mm ahead of
    their entry point along the vein's axis (first-contact attribution). A vein that ends t mm ahead
    of a pixel casts C(d, t) of the infinite vein's shadow there (in the exponent:
    S_end = S(d)^C(d, t)); two pieces joined end to end sum to the whole (C(d, t) + C(d, −t) = 1).

    The same photons walk the vein's stack and the vein-free one; each walk moves a photon's later
    scores to the axial bin of its first contact (the veined walk where it meets the vein's
    boundary, the vein-free walk where its free flight enters the vein's cylinder), so the scores
    before it cancel. Estimated on both sides of the entry point and symmetrised:
    C(d, t) = ½[F(d, t) + 1 − F(d, −t)], F the cumulative share (C(d, 0) = ½ exactly)."""
    free = _vein_free(stack)
    n_l = free.n_layers
    reach = float(AXIAL_OFFSETS_MM[-1])
    cells = int(round(2 * reach / AXIAL_BIN_MM))
    n_axial = cells + 2  # below -reach, the cells, past +reach
    edge_mm = -reach + AXIAL_BIN_MM * np.arange(cells + 1)  # the cells' edges: F is tallied at each
    plus = np.searchsorted(edge_mm, AXIAL_OFFSETS_MM - 1e-9)
    minus = np.searchsorted(edge_mm, -AXIAL_OFFSETS_MM - 1e-9)
    edges_mm = np.asarray(edges_mm, float)
    bins = len(edges_mm) - 1
    n = bins * photons_per_bin
    geometry_free = Geometry(free)
    shares = []
    for vein in veins:
        ends = [[0.0, -PROFILE_TUBE_HALF_LENGTH_MM, -vein.depth_mm], [0.0, PROFILE_TUBE_HALF_LENGTH_MM, -vein.depth_mm]]
        veined = LayerStack(free.bottoms_mm, kind=free.kind, radius_mm=free.radius_mm, half_extent_mm=None,
                            veins=(VeinTube(np.array(ends), vein.radius_mm, vein.layer),))
        # opaque: one compiled walk serves every vein and frame (literals would compile a kernel each)
        h, r2 = dr.opaque(mi.Float, float(vein.depth_mm)), dr.opaque(mi.Float, float(vein.radius_mm) ** 2)
        tagged_from, stride = dr.opaque(mi.UInt32, bins), dr.opaque(mi.UInt32, n_axial)

        def tag(pid, touch, v_hit):
            return dr.select(touch & (pid < tagged_from), tagged_from + pid * stride + _axial_bin(v_hit, reach), pid)

        def retag_veined(pid, p, d, step, crosses, nxt):
            return tag(pid, crosses & (nxt == n_l), p.y + step * d.y)

        def retag_free(pid, p, d, step, crosses, nxt):
            oz = p.z + h
            a = d.x * d.x + d.z * d.z
            b = p.x * d.x + oz * d.z
            c = p.x * p.x + oz * oz - r2
            disc = b * b - a * c
            t0 = (-b - dr.safe_sqrt(disc)) / dr.maximum(a, 1e-20)
            inside = c <= 0
            touch = inside | ((a > 0) & (disc >= 0) & (t0 >= 0) & (t0 <= step))
            return tag(pid, touch, p.y + dr.select(inside, 0.0, t0) * d.y)

        walkers = []
        for st, coeff, retag in ((veined, _layer_coefficients(optics, n_l, vein.optics), retag_veined),
                                 (free, _layer_coefficients(optics, n_l), retag_free)):
            geometry = geometry_free if st is free else Geometry(st)
            walkers.append(Walker(geometry, RegionOptics.for_geometry(geometry, *coeff),
                                  _TallyExit(surface, st.kind, st.radius_mm, 0.0), max_depth=max_depth, retag=retag))
        per_batch = []
        for b in range(batches):
            u, v, pid = _binned_launch_points(edges_mm, photons_per_bin, lambda dist: (dist, mi.Float(0.0)), seed, b)
            tops = [w.run(_launch(surface, free.kind, free.radius_mm, u, n, seed * 1_000_003 + 17 * b + 5, pid, v),
                          n_outputs=bins * (1 + n_axial), exact_sums=True).top for w in walkers]
            delta = (tops[0] - tops[1])[bins:].reshape(bins, n_axial)
            total = delta.sum(axis=1, keepdims=True)
            cumulative = np.cumsum(delta, axis=1)[:, :-1] / np.where(total == 0, 1.0, total)  # F at each edge
            share = 0.5 * (cumulative[:, plus] + 1 - cumulative[:, minus])
            share = np.maximum.accumulate(np.clip(share, 0.5, 1.0), axis=1)
            per_batch.append(share)
        shares.append(np.stack(per_batch))
    return shares


#: Gaps (mm) between the walls of two parallel veins at which their shadows' interaction is tabulated;
#: beyond the last the veins' shadows multiply.
PAIR_GAPS_MM = np.array([0.05, 1.0, 2.5, 5.0])
#: Reach (mm) past either vein's wall of the interaction table.
PAIR_REACH_MM = 4.0


@dataclass
class PairInteraction:
    """K(x; Δ) = S_ab / (S_a · S_b) per batch (batches, gaps, bins), for two parallel straight veins
    of `radius_mm` with axes `depth_mm` deep, a at chart u = 0 and b at u = Δ = 2r + gap, for photons
    entering at u = x (`x_mm`, bin centres); with TOF the phasor's too (complex)."""

    x_mm: np.ndarray
    separation_mm: np.ndarray
    interaction: np.ndarray
    radius_mm: float
    depth_mm: float
    interactions: int
    photons: int
    phasor_interaction: np.ndarray | None = None

    def channel(self, c: int) -> np.ndarray:
        return self.interaction if c == 0 else self.phasor_interaction


def _straight_tube(free: LayerStack, u_mm: float, vein: VeinSpec) -> VeinTube:
    """A straight vein along v at chart u (mm), `vein`'s depth and radius, in `free`'s chart."""
    if free.kind == "cylinder":
        rho, phi = free.radius_mm - vein.depth_mm, u_mm / free.radius_mm
        x, z = rho * math.sin(phi), rho * math.cos(phi) - free.radius_mm
    else:
        x, z = u_mm, -vein.depth_mm
    ends = [[x, -PROFILE_TUBE_HALF_LENGTH_MM, z], [x, PROFILE_TUBE_HALF_LENGTH_MM, z]]
    return VeinTube(np.array(ends), vein.radius_mm, vein.layer)


def tally_pair_interaction(stack: LayerStack, optics: RegionOptics, vein: VeinSpec, reference_total: np.ndarray,
                           surface, photons_per_bin: int, batches: int, seed: int, max_depth: int,
                           f_mod_hz: float = 0.0, bin_mm: float = 0.25) -> PairInteraction:
    """How two neighbouring veins shield each other: K(x; Δ) (`PairInteraction`) at the gaps
    `PAIR_GAPS_MM`, from the same photons walked through the vein-free stack, vein a alone, and per
    gap vein b alone and both veins (correlated sampling: a path that meets neither scores the same
    in every walk, one that meets only a the same with and without b until it meets b). The
    product of two veins' shadows counts the light they both would take twice; K < 1 corrects it."""
    free = _vein_free(stack)
    n_l = free.n_layers
    layers = _layer_coefficients(optics, n_l)
    one = [np.r_[a, [v]] for a, v in zip(layers, vein.optics)]
    two = [np.r_[a, [v, v]] for a, v in zip(layers, vein.optics)]
    separations = 2 * vein.radius_mm + PAIR_GAPS_MM
    lo, hi = -(vein.radius_mm + PAIR_REACH_MM), float(separations[-1]) + vein.radius_mm + PAIR_REACH_MM
    edges = np.arange(lo, hi + bin_mm / 2, bin_mm)

    def stack_with(*us: float) -> LayerStack:
        return LayerStack(free.bottoms_mm, kind=free.kind, radius_mm=free.radius_mm, half_extent_mm=None,
                          veins=tuple(_straight_tube(free, u, vein) for u in us))

    perturbed = [(stack_with(0.0), one)]
    for sep in separations:
        perturbed += [(stack_with(float(sep)), one), (stack_with(0.0, float(sep)), two)]
    centres, walked, without, interactions, paths = _twin_profiles(
        perturbed, (free, layers), None, surface, photons_per_bin, edges, lambda x: (x, mi.Float(0.0)), batches,
        seed, max_depth, f_mod_hz)
    total = np.asarray(reference_total)[:, None, None]
    shadows = [1 + (w - without) / total for w in walked]  # (channels, batches, bins)
    alone_a = shadows[0]
    k = np.stack([shadows[2 + 2 * g] / (alone_a * shadows[1 + 2 * g]) for g in range(len(separations))], axis=2)
    return PairInteraction(centres, separations, k[0].real, vein.radius_mm, vein.depth_mm, interactions, paths,
                           k[1] if len(k) > 1 else None)

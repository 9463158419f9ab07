"""The `kernel` image estimator: camera frames from Monte Carlo tables of the skin, with per-pixel
render noise far below a camera's shot noise.

With the `fast` skin interface the subsurface radiance a camera sees at the skin point x_p is

    L_sub(x_p) = A(x_p) ∫ k(x_p → x′) E(x′) dA′,

A(x_p) = T_air(θ_c) × the polarisers' depolarised factor × the texture's transmittance at x_p (the
only factors of the entry weight that depend on the camera), E(x′) = Σ_LEDs T_air(θ_a) I cos θ_a / d²
the Fresnel-weighted LED irradiance at the exit point x′ (times the exit texture's transmittance),
and k the expected score density of photons entering at x_p (`render.kernel_tally`). In vein-free
layered tissue k depends only on x′ − x_p in the chart of the surface (`render.surface_chart`: the
plane, or the forearm cylinder unrolled), so one tally per band serves every pixel and the
integral is a convolution on a grid of chart cells (CONV; Wang, Jacques & Zheng 1995). A vein
multiplies the result by its shadow profile S(d), d the chart distance of x_p from the vein's
centreline, tallied once per vein with correlated twin walks (with and without a straight vein of
the same depth and radius). A network's pieces each cast the shadow of the blood they alone hold,
w_v(x_p) ∈ [0, 1] of their infinite shadow from the axial share of `render.vein_ends` (1 away from
any end; pieces joined end to end add up to the whole vein). So

    L_sub(x_p) ≈ A(x_p) · [(k ⊛ E)(x_p)] · Π_veins S_v(d_v(x_p)) ** w_v(x_p).

Approximations (each measured against the `reference` walk; NOTES.md, results/kernel_validation.md
and results/kernel_network_validation.md): S is tallied under uniform illumination and for a straight
vein of constant depth (curved, diving or branching veins use the local distance and depth); two
neighbouring veins' shadows carry the tallied interaction of two parallel veins of the frame's mean
radius and depth at their nearest points (`tally_pair_interaction`: a branch diverging at 50-90°
still reads ~+9 % 3-5 mm from its junction); a free end's fade follows first contacts (~1 mm too
short); texture enters at entry and exit but not at
internal reflections (melanin's exp(−2τ) there is averaged out). Glare and the table under the limb
are summed over every diode at each sub-pixel sample, without sampling noise. The per-pixel
standard error is the spread over independent table batches. For TOF every table and field has a
second, complex channel beside the intensity: the phasor, which carries exp(i k L) (k = 2π f_mod /
c) through the same tables from the same photons: camera leg, tissue path (tallied) and the LED
leg at each exit; the intensity channel is the frame's radiance (the TOF's DC).
"""
from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import map_coordinates
from scipy.signal import fftconvolve

from render.backend import dr, mi
from render.image import PER_MM2_TO_PER_M2, BandImage, CameraRenderer
from render.kernel_tally import (AXIAL_OFFSETS_MM, PAIR_GAPS_MM, PAIR_REACH_MM, Kernel, PairInteraction, ShadowProfile,
                                 VeinSpec, tally_axial_shares, tally_edge_profile, tally_kernel,
                                 tally_pair_interaction, tally_vein_profiles)
from render.surface_chart import SurfaceChart
from render.vein_ends import axial_share, blood_intervals, polyline_coordinates
from render.walk import RegionOptics
from scenes.segments import segment_segment_distance
from scenes.settings import KernelSettings


def profile_bin_edges(radius_mm: float, settings: KernelSettings) -> np.ndarray:
    """Bin edges (mm) of a shadow profile: fine bins to 2 mm past the vein wall, then each bin
    `profile_growth` times the last, out to `radius_mm + profile_reach_mm`."""
    fine = settings.profile_fine_bin_mm
    edges = list(np.arange(0.0, radius_mm + 2.0 + fine / 2, fine))
    width = fine
    while edges[-1] < radius_mm + settings.profile_reach_mm:
        width *= settings.profile_growth
        edges.append(edges[-1] + width)
    return np.asarray(edges)


def edge_bin_edges(settings: KernelSettings) -> np.ndarray:
    """Bin edges (mm) of an edge profile: a quarter of the fine bin over the first 0.5 mm, where
    the loss through the edge changes fastest, then as `profile_bin_edges` from 0.5 mm."""
    first = np.arange(0.0, 0.5, settings.profile_fine_bin_mm / 4)
    rest = profile_bin_edges(0.0, settings)
    return np.r_[first, 0.5 + rest[rest + 0.5 <= settings.profile_reach_mm + 2.0]]


@dataclass
class _Grid:
    """Chart cells: u = u0 + i·cell (columns), v = v0 + j·cell (rows)."""

    u0: float
    v0: float
    cell: float
    shape: tuple[int, int]
    #: Chart box (u_min, u_max, v_min, v_max) mm of the skin points the pixels see.
    view_mm: tuple[float, float, float, float] = (-math.inf, math.inf, -math.inf, math.inf)

    def coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        j, i = np.mgrid[0:self.shape[0], 0:self.shape[1]]
        return self.u0 + i * self.cell, self.v0 + j * self.cell

    def sample(self, field: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Bilinear interpolation of a grid field at chart points (0 outside)."""
        coords = np.stack([(v - self.v0) / self.cell, (u - self.u0) / self.cell])
        if np.iscomplexobj(field):
            return (map_coordinates(field.real, coords, order=1, mode="nearest")
                    + 1j * map_coordinates(field.imag, coords, order=1, mode="nearest"))
        return map_coordinates(field, coords, order=1, mode="nearest")


class KernelRenderer(CameraRenderer):
    """Renders bands of one scene through one camera with the kernel estimator; same interface and
    outputs as the reference `CameraRenderer`, whose camera, lights, surface and table it uses.
    `spp` is the number of sub-pixel samples (the pixel footprint and the glare), not of paths."""

    def __init__(self, scene, camera, interface: str | None = None, lights=None, f_mod_hz: float = 0.0,
                 roughness: float = 0.3, similarity: bool | None = None, settings: KernelSettings | None = None):
        """`settings`: the tables' budgets (default: the scene's `render.kernel`)."""
        super().__init__(scene, camera, interface, lights, f_mod_hz, roughness, similarity)
        if self.interface != "fast":
            raise ValueError(f"interface: the kernel estimator needs the 'fast' skin interface, got {self.interface!r} "
                             "(render 'exact' with the reference estimator)")
        self.settings = settings or scene.render.kernel
        self.chart = SurfaceChart.of(self.stack)

    # -- tables ---------------------------------------------------------------------------------
    def _vein_depths(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per vein: its simplified centreline in chart coordinates (u, v, depth) mm."""
        return [self.chart.to_chart(tube.points_mm) for tube in self.stack.veins]

    def _depth_nodes(self, depth: np.ndarray) -> np.ndarray:
        lo, hi = float(depth.min()), float(depth.max())
        if hi - lo <= 0.1:
            return np.array([0.5 * (lo + hi)])
        return np.linspace(lo, hi, int(math.ceil((hi - lo) / self.settings.depth_step_mm)) + 1)

    def _edge_distances(self, gu: np.ndarray, gv: np.ndarray) -> list[np.ndarray]:
        """Chart distances (mm) of points to the patch's sides (planar: x and y edges) or to the
        limb's ends (cylinder: y only), nearest side per axis."""
        hx, hy = self.stack.half_extent_mm
        ends = [hy - np.abs(gv)]
        return ([hx - np.abs(gu)] if self.stack.kind == "planar" else []) + ends

    def tables(self, optics: RegionOptics, seed: int, grid: "_Grid | None" = None
               ) -> tuple[Kernel, list[list[ShadowProfile]], ShadowProfile | None, PairInteraction | None]:
        """The band's kernel, per vein its shadow profiles at the depth nodes, the profile of the
        patch's edges when `grid` reaches within their reach, and the interaction of neighbouring
        veins when two come within its reach (`_pairs`)."""
        s = self.settings
        kernel = tally_kernel(self.stack, optics, self.surface, s.kernel_photons, s.batches, seed, s.cell_mm,
                              s.kernel_half_width_mm, self.scene.render.max_depth, self.f_mod_hz)
        reference = np.array([kernel.total.mean()] + ([kernel.phasor_total.mean()] if self.f_mod_hz else []))
        edge = None
        edges_mm = edge_bin_edges(s)
        if grid is not None and min(float(d.min()) for d in self._edge_distances(*grid.coordinates())) < edges_mm[-1]:
            edge = tally_edge_profile(self.stack, optics, 0 if self.stack.kind == "planar" else 1, self.surface,
                                      s.profile_photons_per_bin // s.batches, edges_mm, s.batches, seed + 999,
                                      self.scene.render.max_depth, self.f_mod_hz)
        n_l = self.stack.n_layers
        specs, owner = [], []
        for v, (tube, (_, _, depth)) in enumerate(zip(self.stack.veins, self._vein_depths())):
            blood = tuple(float(np.asarray(a)[n_l + v]) for a in (optics.mua_mm, optics.mus_mm, optics.g, optics.n))
            for h in self._depth_nodes(depth):
                specs.append(VeinSpec(blood, tube.layer, float(h), tube.radius_mm))
                owner.append(v)
        profiles = [[] for _ in self.stack.veins]
        if specs:
            widest = max(tube.radius_mm for tube in self.stack.veins)
            tallied = tally_vein_profiles(self.stack, optics, specs, reference, self.surface,
                                          s.profile_photons_per_bin // s.batches, profile_bin_edges(widest, s),
                                          s.batches, seed + 1000, self.scene.render.max_depth, self.f_mod_hz)
            for v, profile in zip(owner, tallied):
                profiles[v].append(profile)
            self._tally_axial_shares(optics, seed, grid, specs, owner, profiles)
        pair = None
        if self._pairs:
            mean = VeinSpec(specs[0].optics, specs[0].layer, float(np.mean([x.depth_mm for x in specs])),
                            float(np.mean([x.radius_mm for x in specs])))
            pair = tally_pair_interaction(self.stack, optics, mean, reference, self.surface,
                                          max(s.profile_photons_per_bin // s.batches // 4, 1), s.batches, seed + 3000,
                                          self.scene.render.max_depth, self.f_mod_hz)
        return kernel, profiles, edge, pair

    @functools.cached_property
    def _pairs(self) -> list[tuple[int, int]]:
        """Pairs of veins whose walls come within the interaction table's last gap of each other,
        except pieces joined end to end (their union is the continued vein: `render.vein_ends`)."""
        lines = [np.stack(c, axis=1) for c in self._vein_depths()]
        radii = [tube.radius_mm for tube in self.stack.veins]
        partners = self._partners
        out = []
        for i in range(len(lines)):
            for j in range(i + 1, len(lines)):
                ends_i, ends_j = lines[i][[0, -1]], lines[j][[0, -1]]
                if j in partners[i] and np.min(np.linalg.norm(ends_i[:, None] - ends_j[None], axis=-1)) < 0.01:
                    continue
                if _polyline_gap(lines[i], lines[j]) - radii[i] - radii[j] <= PAIR_GAPS_MM[-1]:
                    out.append((i, j))
        return out

    @functools.cached_property
    def _partners(self) -> list[set[int]]:
        """Per vein the indices of the veins it forms a junction with (`junction_with`, both ways)."""
        names = [vein.name for vein in self.scene.veins]
        partners = [set() for _ in names]
        for i, vein in enumerate(self.scene.veins):
            for other in vein.junction_with:
                j = names.index(other)
                partners[i].add(j)
                partners[j].add(i)
        return partners

    def _blood_intervals(self, grid: "_Grid | None") -> list[tuple[float, float]]:
        """Per vein the chart arc-length interval (mm) of the blood it alone holds
        (`render.vein_ends.blood_intervals`); ends out of the view's reach, or at the patch's sides or
        the limb's ends, lie at infinity."""
        lines = [np.stack(c, axis=1) for c in self._vein_depths()]
        radii = [tube.radius_mm for tube in self.stack.veins]
        view = grid.view_mm if grid is not None else (0.0, 0.0, 0.0, 0.0)
        reach = float(AXIAL_OFFSETS_MM[-1]) + max(radii, default=0.0)  # C(d, t) = 1 beyond the last offset
        hx, hy = self.stack.half_extent_mm if self.stack.half_extent_mm is not None else (math.inf, math.inf)

        def in_reach(point: np.ndarray) -> bool:
            u, v = float(point[0]), float(point[1])
            on_side = abs(v) >= hy - 0.5 or (self.stack.kind == "planar" and abs(u) >= hx - 0.5)
            near = view[0] - reach <= u <= view[1] + reach and view[2] - reach <= v <= view[3] + reach
            return near and not on_side

        return blood_intervals(lines, radii, self._partners, in_reach)

    def _networks(self) -> list[list[int]]:
        """The veins grouped by junctions (connected components of `_partners`)."""
        partners, seen, groups = self._partners, set(), []
        for start in range(len(partners)):
            if start in seen:
                continue
            group, todo = [], [start]
            while todo:
                i = todo.pop()
                if i not in seen:
                    seen.add(i)
                    group.append(i)
                    todo.extend(partners[i] - seen)
            groups.append(sorted(group))
        return groups

    def _tally_axial_shares(self, optics: RegionOptics, seed: int, grid: "_Grid | None", specs: list[VeinSpec],
                            owner: list[int], profiles: list[list[ShadowProfile]]) -> None:
        """C(d, t) (`tally_axial_shares`) for every network of veins with an end in view, attached to
        the `ShadowProfile`s of all its pieces: one table per network, at its pieces' mean depth and
        radius, so pieces joined end to end add up to the whole vein in every batch (C's noise cancels
        at a joint). Tallied on the profile's bins out to 4 mm past the wall."""
        ends = [any(math.isfinite(b) for b in interval) for interval in self._blood_intervals(grid)]
        groups = [g for g in self._networks() if any(ends[v] for v in g)]
        if not groups:
            return
        s = self.settings
        group_specs = []
        for group in groups:
            own = [specs[k] for k, v in enumerate(owner) if v in group]
            group_specs.append(VeinSpec(own[0].optics, own[0].layer, float(np.mean([x.depth_mm for x in own])),
                                        float(np.mean([x.radius_mm for x in own]))))
        widest = max(x.radius_mm for x in group_specs)
        edges = profile_bin_edges(widest, s)
        edges = edges[edges <= widest + 4.0 + 1e-9]
        shares = tally_axial_shares(self.stack, optics, group_specs, self.surface,
                                    max(s.profile_photons_per_bin // s.batches, 1), edges, s.batches, seed + 2000,
                                    self.scene.render.max_depth)
        centres = 0.5 * (edges[:-1] + edges[1:])
        for group, share in zip(groups, shares):
            for v in group:
                for profile in profiles[v]:
                    profile.axial_share, profile.axial_distance_mm = share, centres

    # -- fields on the chart grid ----------------------------------------------------------------
    def _grid(self, u: np.ndarray, v: np.ndarray) -> _Grid:
        cell = self.settings.cell_mm
        margin = self.settings.kernel_half_width_mm + 2 * cell
        lo_u, hi_u = float(u.min()) - margin, float(u.max()) + margin
        lo_v, hi_v = float(v.min()) - margin, float(v.max()) + margin
        if self.stack.kind == "planar":  # cells inside the patch: its edges are cell boundaries
            hx, hy = self.stack.half_extent_mm
            lo_u, hi_u = max(lo_u, -hx + cell / 2), min(hi_u, hx - cell / 2)
            lo_v, hi_v = max(lo_v, -hy + cell / 2), min(hi_v, hy - cell / 2)
        else:
            quarter = math.pi / 2 * self.stack.radius_mm
            lo_u, hi_u = max(lo_u, -quarter - margin), min(hi_u, quarter + margin)
            hy = self.stack.half_extent_mm[1]
            lo_v, hi_v = max(lo_v, -hy), min(hi_v, hy)
        shape = (int(math.floor((hi_v - lo_v) / cell)) + 1, int(math.floor((hi_u - lo_u) / cell)) + 1)
        view = (float(u.min()), float(u.max()), float(v.min()), float(v.max()))
        return _Grid(lo_u, lo_v, cell, shape, view)

    def _exit_field(self, grid: _Grid) -> np.ndarray:
        """E(x′) on the grid (W/mm²) per channel (channels, rows, columns): the Fresnel-weighted LED
        irradiance × the exit texture's transmittance, and for TOF the same × exp(i k d_LED)."""
        gu, gv = grid.coordinates()
        points, normals = self.chart.to_world(gu.ravel(), gv.ravel())
        p = mi.Vector3f(*[mi.Float(points[:, k].astype(np.float32)) for k in range(3)])
        n = mi.Vector3f(*[mi.Float(normals[:, k].astype(np.float32)) for k in range(3)])
        e, dist = self.surface.fresnel_irradiance(p, n)
        if self.surface.screen is not None:
            e = e * self.surface.screen.crossing(p)
        field = np.asarray(e, np.float64).reshape(grid.shape)
        if not self.f_mod_hz:
            return field[None]
        phase = np.exp(1j * self.k_mod * np.asarray(dist, np.float64)).reshape(grid.shape)
        return np.stack([field.astype(complex), field * phase])

    def _shadow_fields(self, grid: _Grid, profiles: list[list[ShadowProfile]], edge: ShadowProfile | None,
                       batches: int, with_veins: bool = True, pair: PairInteraction | None = None) -> list[np.ndarray]:
        """Per batch, Π over veins of S_v(d) ** w_v on the grid cells per channel (channels, rows,
        columns), d and the depth taken at the nearest point of the vein's chart centreline, w_v its
        share of the blood (`render.vein_ends`), times each neighbouring pair's interaction
        K ** (w_i w_j) (`_pair_interaction`) and the edges' S(e). The distances are computed once;
        only the tabulated profiles differ between batches. Without veins: the edges only."""
        gu, gv = grid.coordinates()
        edge_distances = self._edge_distances(gu, gv) if edge is not None else []
        reach = max((p.distance_mm[-1] for per_vein in profiles for p in per_vein), default=0.0) + grid.cell
        veins = []
        if with_veins:
            for (cu, cv, ch), (a, b) in zip(self._vein_depths(), self._blood_intervals(grid)):
                dist, depth, sigma, perp, near_u, near_v = polyline_coordinates(gu, gv, cu, cv, ch, reach)
                ends = (a, b) if math.isfinite(a) or math.isfinite(b) else None
                veins.append((perp if ends else dist, depth, sigma, ends, near_u, near_v))
        pairs = self._pairs if (with_veins and pair is not None) else []
        rows = np.arange(grid.shape[0])[:, None]
        cols = np.arange(grid.shape[1])[None, :]
        fields = []
        channels = 2 if self.f_mod_hz else 1
        for batch in range(batches):
            per_channel = []
            for c in range(channels):
                total = np.ones(grid.shape, complex if c else float)
                for dist in edge_distances:
                    inside = _interp(np.maximum(dist, 0.0), edge.distance_mm, edge.channel(c)[batch])
                    total = total * np.where(dist > edge.distance_mm[-1], 1.0, inside)
                weights = []
                for (dist, depth, sigma, ends, _, _), per_vein in zip(veins, profiles):
                    values = [np.where(dist > prof.distance_mm[-1], 1.0,
                                       _interp(dist, prof.distance_mm, prof.channel(c)[batch])) for prof in per_vein]
                    weight = 1.0 if ends is None else _end_weight(per_vein[0], batch, dist, sigma, ends)
                    weights.append(weight)
                    if ends is not None:
                        values = [_power(value, weight) for value in values]
                    if len(values) == 1:
                        total = total * values[0]
                        continue
                    nodes = np.array([prof.depth_mm for prof in per_vein])
                    t = np.clip(np.interp(depth, nodes, np.arange(len(nodes))), 0, len(nodes) - 1)
                    k = np.minimum(t.astype(int), len(nodes) - 2)
                    frac = t - k
                    stacked = np.stack(values)
                    total = total * ((1 - frac) * stacked[k, rows, cols] + frac * stacked[k + 1, rows, cols])
                for i, j in pairs:
                    total = total * _pair_interaction(pair, c, batch, gu, gv, veins[i], veins[j],
                                                      weights[i] * weights[j])
                per_channel.append(total)
            fields.append(per_channel)
        return fields

    # -- rendering ------------------------------------------------------------------------------
    def render_band(self, band_nm: float, spp: int | None = None, seed: int | None = None,
                    progress: bool = False, optics: RegionOptics | None = None) -> BandImage:
        """Render one band (nm) with `spp` sub-pixel samples (default: the settings' `sub_samples`)
        and the tables' budgets."""
        return self._render(band_nm, spp, seed, optics, twin=False)[0]

    def render_twin(self, band_nm: float, spp: int | None = None, seed: int | None = None,
                    optics: RegionOptics | None = None) -> tuple[BandImage, BandImage]:
        """The band with its veins and the same band without them, from the same tables (the
        vein-free image is the veined one with every shadow profile set to 1): their ratio holds
        only the tabulated vein shadows, without the kernel's noise."""
        veined, free = self._render(band_nm, spp, seed, optics, twin=True)
        return veined, free

    def _render(self, band_nm: float, spp: int | None, seed: int | None, optics: RegionOptics | None,
                twin: bool) -> list[BandImage]:
        spp = self.settings.sub_samples if spp is None else spp
        seed = self.scene.render.seed if seed is None else seed
        if not (isinstance(spp, int) and 1 <= spp <= 1024):
            raise ValueError(f"spp: the kernel estimator takes 1 to 1024 sub-pixel samples, got {spp!r}")
        start = time.perf_counter()
        optics = optics or self.optics(band_nm)
        self.surface.set_index(float(optics.n[0]))
        if self.surface.screen is not None:
            self.surface.screen.set_band(band_nm)
        width, height = self.camera.width_px, self.camera.height_px
        pixels = width * height
        samples = self._samples(spp, seed)
        hit = samples["hit"]
        grid = self._grid(samples["u"][hit], samples["v"][hit]) if hit.any() else None
        tables_start = time.perf_counter()
        kernel, profiles, edge, pair = self.tables(optics, seed, grid)
        tables_s = time.perf_counter() - tables_start
        batches = self.settings.batches
        channels = 2 if self.f_mod_hz else 1
        dtype = complex if self.f_mod_hz else float
        subs = [np.zeros((channels, batches, pixels), dtype) for _ in range(2 if twin else 1)]
        if grid is not None:
            exit_field = self._exit_field(grid)
            shadows = self._shadow_fields(grid, profiles, edge, batches, pair=pair)
            # the twin keeps the patch's edges: only the veins are taken out
            free = self._shadow_fields(grid, profiles, edge, batches, with_veins=False) if twin else None
            for b in range(batches):
                for c in range(channels):
                    density, beyond = kernel.channel(c)
                    cell_weight = density[b][::-1, ::-1] * kernel.cell_mm ** 2
                    conv = fftconvolve(exit_field[c], cell_weight, mode="same") + beyond[b] * exit_field[c]
                    fields = [conv * shadows[b][c]] + ([conv * free[b][c]] if twin else [])
                    for sub, field in zip(subs, fields):
                        value = np.zeros(len(hit), field.dtype)
                        value[hit] = grid.sample(field, samples["u"][hit], samples["v"][hit]) * samples["camera"][hit]
                        if c:  # the phasor: the camera leg's phase
                            value = value * np.exp(1j * self.k_mod * samples["t"])
                        sub[c, b] = np.bincount(samples["pix"], weights=value.real, minlength=pixels)
                        if c:
                            sub[c, b] = sub[c, b] + 1j * np.bincount(samples["pix"], weights=value.imag,
                                                                     minlength=pixels)
        tallies = [p for pv in profiles for p in pv] + [t for t in (edge, pair) if t is not None]
        stats = {"seconds": time.perf_counter() - start, "tables_seconds": tables_s, "spp": spp, "band_nm": band_nm,
                 "interface": self.interface, "seed": seed, "estimator": "kernel",
                 "interactions": kernel.interactions + sum(p.interactions for p in tallies),
                 "paths": kernel.photons + sum(p.photons for p in tallies), "truncated": 0.0,
                 "lost_sideways": 0.0, "grid_cells": 0 if grid is None else grid.shape[0] * grid.shape[1],
                 "batches": batches}
        return [self._band_image(band_nm, sub, samples, spp, stats) for sub in subs]

    def _band_image(self, band_nm: float, sub: np.ndarray, samples: dict, spp: int, stats: dict) -> BandImage:
        """A `BandImage` from the per-channel and batch subsurface sums `sub` (channels, batches,
        pixels) and the samples' glare and table radiance (channels, pixels): the intensity from
        channel 0, the TOF phasor from channel 1; `passes` holds the per-batch radiance images."""
        width, height = self.camera.width_px, self.camera.height_px
        sub = sub / spp * PER_MM2_TO_PER_M2
        glare = samples["glare"] / spp * PER_MM2_TO_PER_M2
        bg = samples["table"] / spp * PER_MM2_TO_PER_M2
        intensity = sub[0].real
        mean_sub = intensity.mean(axis=0)
        direct = glare[0].real + bg[0].real
        radiance = mean_sub + direct
        stderr = intensity.std(axis=0, ddof=1) / math.sqrt(len(intensity))
        shape = (height, width)
        phasor = _cap(sub[1].mean(axis=0) + glare[1] + bg[1], radiance) if self.f_mod_hz else None
        passes = (intensity + direct).reshape(len(intensity), *shape)
        return BandImage(band_nm, radiance.reshape(shape), mean_sub.reshape(shape), glare[0].real.reshape(shape),
                         bg[0].real.reshape(shape), stderr.reshape(shape),
                         phasor.real.reshape(shape) if phasor is not None else None,
                         phasor.imag.reshape(shape) if phasor is not None else None, dict(stats), passes)

    def _samples(self, spp: int, seed: int) -> dict[str, np.ndarray]:
        """Sub-pixel samples: stratified positions (an m × m grid with seeded jitter when spp = m²),
        their skin hits in chart coordinates, A(x_p), the camera leg t, and the glare and table
        radiance summed over every diode per channel (the intensity, and with TOF the phasor)."""
        width, height = self.camera.width_px, self.camera.height_px
        lanes = width * height * spp
        lane = dr.arange(mi.UInt32, lanes)
        rng = mi.PCG32(size=lanes, initstate=dr.opaque(mi.UInt64, (seed * 0x9E3779B97F4A7C15 + 7) % 2**64),
                       initseq=mi.UInt64(lane))
        pix = lane // spp
        m = int(round(math.sqrt(spp)))
        if m * m == spp:
            k = lane % spp
            u1 = (mi.Float(k % m) + rng.next_float32()) / m
            u2 = (mi.Float(k // m) + rng.next_float32()) / m
        else:
            u1, u2 = rng.next_float32(), rng.next_float32()
        o, d = self._rays(pix, u1, u2)
        t, hit, normal = self._skin_hit(o, d)
        x = o + t * d
        to_camera = -d
        camera = dr.select(hit, self.surface.camera_factor(x, normal, to_camera), 0.0)
        count = self.lights.count
        channels = 2 if self.f_mod_hz else 1
        glare = np.zeros((channels, lanes), complex if self.f_mod_hz else float)
        table = np.zeros_like(glare)
        for i in range(count):
            pick = dr.opaque(mi.Float, (i + 0.5) / count)
            g, g_dist = self.surface.glare(x, normal, to_camera, pick)
            g = dr.select(hit, g, 0.0) / count
            b, b_path = self._table(o, d, pick, ~hit)
            b = b / count
            dr.eval(g, g_dist, b, b_path)
            g_np, b_np = np.asarray(g, np.float64), np.asarray(b, np.float64)
            glare[0] += g_np
            table[0] += b_np
            if self.f_mod_hz:
                glare[1] += g_np * np.exp(1j * self.k_mod * (np.asarray(t, np.float64) + np.asarray(g_dist, np.float64)))
                table[1] += b_np * np.exp(1j * self.k_mod * np.asarray(b_path, np.float64))
        pixels = width * height
        pix_np = np.asarray(pix, np.int64)
        per_pixel = {}
        for key, value in (("glare", glare), ("table", table)):
            acc = np.stack([np.bincount(pix_np, weights=v.real, minlength=pixels) for v in value]).astype(value.dtype)
            if np.iscomplexobj(value):
                acc = acc + 1j * np.stack([np.bincount(pix_np, weights=v.imag, minlength=pixels) for v in value])
            per_pixel[key] = acc
        points = np.stack([np.asarray(c, np.float64) for c in (x.x, x.y, x.z)], -1)
        hit_np = np.asarray(hit, bool)
        u, v, _ = self.chart.to_chart(np.where(hit_np[:, None], points, 0.0))
        return {"pix": pix_np, "hit": hit_np, "u": u, "v": v, "camera": np.asarray(camera, np.float64),
                "t": np.asarray(t, np.float64), **per_pixel}


def _cap(phasor: np.ndarray, dc: np.ndarray) -> np.ndarray:
    """The phasor scaled to |P| = dc where it exceeds it: a sum of unit phasors cannot, but the
    product of separately tallied factors (kernel ⊛ E, shadow profiles) can by ~1e-5 (measured on
    paper 1's hand at 850 nm: at most 1.0000099)."""
    magnitude = np.abs(phasor)
    over = magnitude > dc
    return np.where(over, phasor * dc / np.where(over, magnitude, 1.0), phasor)


def _interp(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """np.interp for real or complex tables (held flat below the first centre)."""
    if np.iscomplexobj(fp):
        return np.interp(x, xp, fp.real) + 1j * np.interp(x, xp, fp.imag)
    return np.interp(x, xp, fp)


def _end_weight(profile: ShadowProfile, batch: int, d: np.ndarray, sigma: np.ndarray,
                ends: tuple[float, float]) -> np.ndarray:
    """A piece's share of its infinite shadow with its blood on the arc interval `ends`
    (`render.vein_ends`): C(d, b − σ) − C(d, a − σ), held to [0, 1]."""
    a, b = ends
    share = profile.axial_share[batch]
    ahead = axial_share(share, profile.axial_distance_mm, AXIAL_OFFSETS_MM, d, b - sigma)
    behind = axial_share(share, profile.axial_distance_mm, AXIAL_OFFSETS_MM, d, a - sigma)
    return np.clip(ahead - behind, 0.0, 1.0)


def _power(shadow: np.ndarray, weight) -> np.ndarray:
    """shadow ** weight for real or complex shadows (near 1)."""
    if np.iscomplexobj(shadow):
        return np.exp(weight * np.log(shadow))
    return np.power(np.maximum(shadow, 1e-300), weight)


def _pair_interaction(pair: PairInteraction, channel: int, batch: int, gu: np.ndarray, gv: np.ndarray,
                      first: tuple, second: tuple, weight) -> np.ndarray:
    """K(x; Δ) ** weight of two veins on the grid: Δ the distance between the nearest points of
    their axes (chart u, v and depth), x the cell's position along that line from the first's axis
    (the pair taken as parallel veins side by side there, also where one crosses above the other);
    1 where either vein is beyond the table's reach or the gap beyond its last."""
    d_1, h_1, _, _, u_1, v_1 = first
    d_2, h_2, _, _, u_2, v_2 = second
    reach = pair.radius_mm + PAIR_REACH_MM
    near = (d_1 < reach) & (d_2 < reach)
    out = np.ones(gu.shape, complex if channel else float)
    if not near.any():
        return out
    du, dv = u_2[near] - u_1[near], v_2[near] - v_1[near]
    separation = np.maximum(np.sqrt(du * du + dv * dv + (h_2[near] - h_1[near]) ** 2), 1e-9)
    x = ((gu[near] - u_1[near]) * du + (gv[near] - v_1[near]) * dv) / separation
    table = pair.channel(channel)[batch]  # (gaps, bins)
    seps = pair.separation_mm
    i_gap = np.interp(separation, seps, np.arange(len(seps)))
    i_x = np.interp(x, pair.x_mm, np.arange(len(pair.x_mm)))
    coords = [i_gap, i_x]
    if np.iscomplexobj(table):
        value = map_coordinates(table.real, coords, order=1, mode="nearest") + \
            1j * map_coordinates(table.imag, coords, order=1, mode="nearest")
    else:
        value = map_coordinates(table, coords, order=1, mode="nearest")
    value = np.where(separation > seps[-1], 1.0, value)
    w = weight[near] if np.ndim(weight) else weight
    out[near] = _power(value, w)
    return out


def _polyline_gap(first: np.ndarray, second: np.ndarray) -> float:
    """Smallest distance (mm) between two chart polylines (u, v, depth), segment to segment."""
    return float(segment_segment_distance(first[:-1], first[1:], second[:-1], second[1:]).min())

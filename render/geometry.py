"""Analytic tissue geometry for the random walk: layer boundaries (planes or coaxial cylinders) and
veins (unions of capsules along a polyline), intersected exactly in Dr.Jit.

Regions are numbered: layers 0..L-1 from the skin surface down, then veins L..L+V-1. Three codes past
the last region mark where a walk leaves the tissue: `air_top` (through the skin surface), `air_bottom`
(through the bottom of a finite stack) and `lost` (through the lateral edge of a finite patch).

All lengths in mm, world frame with z up out of the skin (see NOTES.md). Geometry parameters are
passed to kernels as opaque Dr.Jit scalars, so scenes with the same topology share compiled kernels.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from render.backend import dr, mi

#: Consecutive capsules that share one bounding box (see `Geometry.__init__`).
CAPSULES_PER_GROUP = 4


@dataclass(frozen=True)
class VeinTube:
    """A vein: polyline centre points (N, 3) mm in the world frame, a radius in mm, and the index of
    the layer that holds it (a vein may not cross a layer boundary)."""

    points_mm: np.ndarray
    radius_mm: float
    layer: int

    def __post_init__(self) -> None:
        pts = np.asarray(self.points_mm, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise ValueError(f"VeinTube.points_mm: need an (N>=2, 3) array, got shape {pts.shape}")
        if not self.radius_mm > 0:
            raise ValueError(f"VeinTube.radius_mm: must be > 0 mm, got {self.radius_mm}")
        object.__setattr__(self, "points_mm", pts)


@dataclass(frozen=True)
class LayerStack:
    """Layer geometry. `bottoms_mm[k]` is the depth (mm, > 0) of the lower boundary of layer k;
    the last may be `inf` (semi-infinite). `kind` is "planar" (boundaries z = -depth) or "cylinder"
    (coaxial cylinders along y around the axis x = 0, z = -radius_mm; skin top at z = 0; a last depth
    of `inf` then means "down to the axis").
    `half_extent_mm` (x, y) bounds a finite patch laterally (None: laterally infinite)."""

    bottoms_mm: tuple[float, ...]
    kind: str = "planar"
    radius_mm: float = math.inf
    half_extent_mm: tuple[float, float] | None = None
    veins: tuple[VeinTube, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        b = list(self.bottoms_mm)
        if any(math.isinf(x) for x in b[:-1]):
            raise ValueError(f"LayerStack.bottoms_mm: only the last layer may be semi-infinite, got {b}")
        if not b or any(not (x > 0) for x in b) or any(b2 <= b1 for b1, b2 in zip(b, b[1:])):
            raise ValueError(f"LayerStack.bottoms_mm: must be increasing depths > 0 mm, got {b}")
        if self.kind not in ("planar", "cylinder"):
            raise ValueError(f"LayerStack.kind: must be 'planar' or 'cylinder', got {self.kind!r}")
        deepest = max([x for x in b if not math.isinf(x)], default=0.0)
        if self.kind == "cylinder" and not (deepest < self.radius_mm < math.inf):
            raise ValueError(
                f"LayerStack.radius_mm: a cylinder needs a finite radius larger than the stack depth "
                f"{deepest} mm, got {self.radius_mm} (a last depth of inf reaches the axis)")
        for i, v in enumerate(self.veins):
            if not 0 <= v.layer < len(b):
                raise ValueError(f"veins[{i}].layer: must be in [0, {len(b) - 1}], got {v.layer}")

    @property
    def n_layers(self) -> int:
        return len(self.bottoms_mm)

    @property
    def n_regions(self) -> int:
        return self.n_layers + len(self.veins)

    @property
    def air_top(self) -> int:
        return self.n_regions

    @property
    def air_bottom(self) -> int:
        return self.n_regions + 1

    @property
    def lost(self) -> int:
        return self.n_regions + 2


def _scalar(value: float) -> mi.Float:
    """An opaque width-1 kernel parameter (`inf` is kept as the largest float32)."""
    value = float(value)
    if math.isinf(value):
        value = math.copysign(3.0e38, value)
    return dr.opaque(mi.Float, value)


class Geometry:
    """Dr.Jit view of a `LayerStack`: exact distance to the next region boundary along a ray."""

    def __init__(self, stack: LayerStack):
        self.stack = stack
        self._depths = [_scalar(0.0)] + [_scalar(x) for x in stack.bottoms_mm]
        self._radius = _scalar(stack.radius_mm if stack.kind == "cylinder" else 0.0)
        # Capsules of each vein in groups of consecutive segments with a bounding box each: a
        # group's exact tests run only when some lane's step reaches its box (Dr.Jit skips a
        # branch for a packet of lanes that all fail it), so far-away veins cost a box test.
        self._groups = []  # (vein, lo corner, hi corner, [capsule, ...]); capsule = (k, a, u, length, r)
        self._capsules = []
        for v, tube in enumerate(stack.veins):
            pts = tube.points_mm
            r = tube.radius_mm
            for g0 in range(0, len(pts) - 1, CAPSULES_PER_GROUP):
                chunk = pts[g0:g0 + CAPSULES_PER_GROUP + 1]
                members = []
                for a, b in zip(chunk[:-1], chunk[1:]):
                    axis = b - a
                    length = float(np.linalg.norm(axis))
                    if length == 0:
                        continue
                    cap = (len(self._capsules), v, mi.Vector3f(*[_scalar(c) for c in a]),
                           mi.Vector3f(*[_scalar(c) for c in axis / length]), _scalar(length), _scalar(r))
                    self._capsules.append(cap)
                    members.append(cap)
                lo = mi.Vector3f(*[_scalar(c) for c in chunk.min(axis=0) - r])
                hi = mi.Vector3f(*[_scalar(c) for c in chunk.max(axis=0) + r])
                self._groups.append((v, lo, hi, members))
        if stack.half_extent_mm is not None:
            self._half = [_scalar(stack.half_extent_mm[0]), _scalar(stack.half_extent_mm[1])]

    # -- layer boundaries -------------------------------------------------------------------
    def _boundary_depth(self, k: mi.UInt32) -> mi.Float:
        """Depth (mm) of boundary k (0 = skin surface, k = lower boundary of layer k-1)."""
        out = mi.Float(self._depths[-1])
        for i in range(len(self._depths) - 1, -1, -1):
            out = dr.select(k == i, self._depths[i], out)
        return out

    def _plane_distance(self, p, d, depth_mm):
        """Ray distance to the plane z = -depth that the ray heads out through: inf when parallel,
        0 when rounding left the ray's origin just past it."""
        t = (-depth_mm - p.z) / d.z
        return dr.select(d.z != 0, dr.maximum(t, 0.0), dr.inf)

    def _cylinder_exit_entry(self, p, d, r):
        """Distances to leave (going outwards) and to enter (coming inwards) the cylinder of
        radius r about the y axis at z = -R: (t_far_root, t_near_root), inf when absent, 0 when
        rounding left the ray's origin just past the surface it crosses (outside going outwards,
        inside going inwards)."""
        ox, oz = p.x, p.z + self._radius
        a = d.x * d.x + d.z * d.z
        b = ox * d.x + oz * d.z
        c = ox * ox + oz * oz - r * r
        disc = b * b - a * c
        sq = dr.safe_sqrt(disc)
        valid = (disc >= 0) & (a > 0)
        t1 = (-b - sq) / a
        t2 = (-b + sq) / a
        far = dr.select(valid, dr.maximum(t2, 0.0), dr.inf)
        near = dr.select(valid & (b < 0), dr.maximum(t1, 0.0), dr.inf)
        return far, near

    def layer_boundaries(self, p, d, layer):
        """(t_up, t_down): distances along (p, d) to the upper and lower boundary of `layer`."""
        z_top = self._boundary_depth(layer)
        z_bot = self._boundary_depth(layer + 1)
        if self.stack.kind == "planar":
            t_up = dr.select(d.z > 0, self._plane_distance(p, d, z_top), dr.inf)
            t_dn = dr.select(d.z < 0, self._plane_distance(p, d, z_bot), dr.inf)
            return t_up, t_dn
        r_out = self._radius - z_top
        r_in = self._radius - z_bot
        t_up, _ = self._cylinder_exit_entry(p, d, r_out)
        _, t_dn = self._cylinder_exit_entry(p, d, dr.maximum(r_in, 0.0))
        return t_up, dr.select(r_in > 0, t_dn, dr.inf)

    def normal_at(self, q):
        """Unit normal (pointing away from the limb axis / up) of the layer surface through q."""
        if self.stack.kind == "planar":
            return mi.Vector3f(0, 0, 1)
        return dr.normalize(mi.Vector3f(q.x, 0, q.z + self._radius))

    # -- veins ------------------------------------------------------------------------------
    def _capsule_interval(self, p, d, a, u, length, r):
        """Interval [t0, t1] of the ray p + t d (|d| = 1) inside the capsule (segment a..a+u*length,
        radius r); t0 > t1 when the ray misses it."""
        big = mi.Float(3.0e38)
        t0, t1 = mi.Float(big), mi.Float(-big)
        # infinite cylinder part, clipped to the segment slab
        w = p - a
        dd = dr.dot(d, u)
        wu = dr.dot(w, u)
        dp = d - dd * u
        wp = w - wu * u
        qa = dr.dot(dp, dp)
        qb = dr.dot(wp, dp)
        qc = dr.dot(wp, wp) - r * r
        disc = qb * qb - qa * qc
        ok = (disc >= 0) & (qa > 1e-12)
        sq = dr.safe_sqrt(disc)
        c0 = (-qb - sq) / qa
        c1 = (-qb + sq) / qa
        # slab 0 <= (w + t d).u <= length
        inv = dr.rcp(dd)
        s0 = (0 - wu) * inv
        s1 = (length - wu) * inv
        slo = dr.select(dd != 0, dr.minimum(s0, s1), dr.select((wu >= 0) & (wu <= length), -big, big))
        shi = dr.select(dd != 0, dr.maximum(s0, s1), dr.select((wu >= 0) & (wu <= length), big, -big))
        lo = dr.maximum(c0, slo)
        hi = dr.minimum(c1, shi)
        cyl_ok = ok & (lo <= hi)
        t0 = dr.select(cyl_ok, lo, t0)
        t1 = dr.select(cyl_ok, hi, t1)
        # the two end spheres
        for centre in (a, a + u * length):
            m = p - centre
            b = dr.dot(m, d)
            c = dr.dot(m, m) - r * r
            disc_s = b * b - c
            ok_s = disc_s >= 0
            sq_s = dr.safe_sqrt(disc_s)
            t0 = dr.select(ok_s, dr.minimum(t0, -b - sq_s), t0)
            t1 = dr.select(ok_s, dr.maximum(t1, -b + sq_s), t1)
        return t0, t1

    def _group_intervals(self, p, d, members):
        """Ray intervals inside each capsule of a group: ([t0...], [t1...])."""
        pairs = [self._capsule_interval(p, d, *cap[2:]) for cap in members]
        return [pair[0] for pair in pairs], [pair[1] for pair in pairs]

    @staticmethod
    def _empty_intervals(count):
        return [mi.Float(3.0e38) for _ in range(count)], [mi.Float(-3.0e38) for _ in range(count)]

    @dr.syntax
    def vein_crossing(self, p, d, region, reach):
        """Distance along (p, d) to enter a vein of the current layer (from a layer region) or to
        leave the current vein (from a vein region), looking no farther than `reach` mm; inf when
        there is no such crossing within reach. Returns (t, region beyond)."""
        n_layers = self.stack.n_layers
        in_vein = region >= n_layers
        vein = dr.select(in_vein, region - n_layers, 0)
        layer = dr.select(in_vein, 0, region)
        reach = dr.minimum(reach, 1.0e30)
        far = p + d * reach
        seg_lo = dr.minimum(p, far)
        seg_hi = dr.maximum(p, far)
        t0, t1 = [None] * len(self._capsules), [None] * len(self._capsules)  # set group by group
        for v, lo, hi, members in self._groups:
            tube_layer = self.stack.veins[v].layer
            relevant = dr.select(in_vein, vein == v, layer == tube_layer)
            near = relevant & dr.all((seg_lo <= hi) & (seg_hi >= lo))
            ks = [m[0] for m in members]
            if near:
                group0, group1 = self._group_intervals(p, d, members)
            else:
                group0, group1 = self._empty_intervals(len(members))
            for idx, k in enumerate(ks):
                t0[k] = group0[idx]
                t1[k] = group1[idx]
        t_enter = mi.Float(dr.inf)
        region_enter = mi.UInt32(0)
        t_exit = mi.Float(dr.inf)
        for k, v, *_ in self._capsules:
            hit = (t0[k] <= t1[k]) & (t0[k] > 0) & (t0[k] < t_enter)
            t_enter = dr.select(hit, t0[k], t_enter)
            region_enter = dr.select(hit, n_layers + v, region_enter)
            # leaving capsule k where no neighbouring capsule of the same vein still covers the ray
            covered = mi.Bool(False)
            for j in (k - 1, k + 1):
                if 0 <= j < len(self._capsules) and self._capsules[j][1] == v:
                    covered |= (t0[j] < t1[k]) & (t1[k] < t1[j])
            leave = (t1[k] > 0) & (t0[k] <= t1[k]) & ~covered
            t_exit = dr.select(leave, dr.minimum(t_exit, t1[k]), t_exit)
        vein_layer = mi.UInt32(0)
        for v, tube in enumerate(self.stack.veins):
            vein_layer = dr.select(vein == v, tube.layer, vein_layer)
        t = dr.select(in_vein, t_exit, t_enter)
        nxt = dr.select(in_vein, vein_layer, region_enter)
        return t, nxt

    def vein_normal(self, q, vein):
        """Outward unit normal of vein `vein` at the surface point q (nearest capsule axis)."""
        best = mi.Float(dr.inf)
        normal = mi.Vector3f(0, 0, 1)
        for _, v, a, u, length, r in self._capsules:
            w = q - a
            s = dr.clip(dr.dot(w, u), 0, length)
            radial = w - s * u
            dist = dr.abs(dr.norm(radial) - r)
            take = (vein == v) & (dist < best)
            best = dr.select(take, dist, best)
            normal = dr.select(take, radial, normal)
        return dr.normalize(normal)

    # -- lateral extent -----------------------------------------------------------------------
    def lateral_exit(self, p, d):
        """Distance to leave the finite patch sideways (inf for a laterally infinite stack)."""
        if self.stack.half_extent_mm is None:
            return mi.Float(dr.inf)
        t = mi.Float(dr.inf)
        for comp, half in ((0, self._half[0]), (1, self._half[1])):
            pc, dc = p[comp], d[comp]
            tc = dr.select(dc > 0, (half - pc) / dc, dr.select(dc < 0, (-half - pc) / dc, dr.inf))
            t = dr.minimum(t, dr.maximum(tc, 0.0))
        return t

    # -- the query the walk uses -------------------------------------------------------------
    def next_boundary(self, p, d, region, reach):
        """Distance t to the next boundary along (p, d) from inside `region`, and the region that
        lies beyond it (codes `air_top`, `air_bottom`, `lost` for leaving the tissue). Boundaries
        beyond `reach` mm (the sampled free path) may be missed: then t > reach."""
        s = self.stack
        n_layers = s.n_layers
        in_vein = region >= n_layers
        layer = dr.select(in_vein, 0, region)
        t_up, t_dn = self.layer_boundaries(p, d, layer)
        up_region = dr.select(layer == 0, s.air_top, layer - 1)
        down_region = dr.select(layer == n_layers - 1, s.air_bottom, layer + 1)
        t = dr.select(in_vein, dr.inf, dr.select(t_up < t_dn, t_up, t_dn))
        nxt = dr.select(t_up < t_dn, up_region, down_region)
        t_l = self.lateral_exit(p, d)
        side = t_l < t
        t = dr.select(side, t_l, t)
        nxt = dr.select(side, s.lost, nxt)
        if s.veins:
            t_v, v_region = self.vein_crossing(p, d, region, dr.minimum(t, reach))
            cross = t_v < t
            t = dr.select(cross, t_v, t)
            nxt = dr.select(cross, v_region, nxt)
        return t, nxt

    def boundary_normal(self, q, region, nxt):
        """Unit normal of the boundary at q between `region` and `nxt` (orientation arbitrary)."""
        n_layers = self.stack.n_layers
        normal = self.normal_at(q)
        if self.stack.veins:
            vein = dr.select(region >= n_layers, region - n_layers, nxt - n_layers)
            touches_vein = ((region >= n_layers) & (region < self.stack.n_regions)) | (
                (nxt >= n_layers) & (nxt < self.stack.n_regions))
            normal = dr.select(touches_vein, self.vein_normal(q, vein), normal)
        return normal

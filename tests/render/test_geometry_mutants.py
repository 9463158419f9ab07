"""The walk's ray queries (render.geometry) against a brute-force ray march written here (issue 16).

Each ray starts inside the tissue, in a region the test finds itself (depth below a plane or a
cylinder, distance to each vein's centreline segments); the true next boundary is where that
region first changes along the ray (marched at 5 µm, then bisected), and the region beyond is the
one just past it. `Geometry.next_boundary` must give that distance and that region, and
`boundary_normal` the normal of that surface. The image tests reach these queries only through
noisy renders, so a wrong end sphere, a joint between capsules or a cylinder root passed them.
"""
import math

import numpy as np
import pytest

from render.backend import dr, mi
from render.geometry import Geometry, LayerStack, VeinTube

BOTTOMS = (0.1, 1.5, 4.0)
HALF = (8.0, 10.0)
RADIUS = 30.0
REACH = 12.0
STEP = 0.005


def planar_stack() -> LayerStack:
    bent = VeinTube(np.array([[-6.0, -8.0, -2.5], [0.0, 0.0, -2.7], [5.0, 7.0, -2.4]]), 0.6, 2)
    short = VeinTube(np.array([[-6.0, 5.0, -3.2], [-1.0, 6.0, -3.0]]), 0.4, 2)
    shallow = VeinTube(np.array([[2.0, -6.0, -0.8], [2.0, -1.0, -0.8]]), 0.3, 1)
    # eight points: seven capsules in two bounding-box groups (CAPSULES_PER_GROUP = 4), so a ray
    # inside it crosses joints within a group and the joint between groups
    wavy = VeinTube(np.array([[5.0 + (k % 2), -9.0 + k, -3.0] for k in range(8)]), 0.3, 2)
    return LayerStack(BOTTOMS, half_extent_mm=HALF, veins=(bent, short, shallow, wavy))


def cylinder_stack() -> LayerStack:
    along = VeinTube(np.array([[0.0, -9.0, -2.5], [0.5, 0.0, -2.6], [0.0, 9.0, -2.5]]), 0.7, 2)
    return LayerStack(BOTTOMS, kind="cylinder", radius_mm=RADIUS, veins=(along,))


def _segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    s = np.clip(((q - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(q - (a + s[..., None] * ab), axis=-1)


def regions(stack: LayerStack, q: np.ndarray) -> np.ndarray:
    """The region code of each point (..., 3), by the stack's definition."""
    n = stack.n_layers
    if stack.kind == "planar":
        depth = -q[..., 2]
    else:
        depth = stack.radius_mm - np.hypot(q[..., 0], q[..., 2] + stack.radius_mm)
    out = np.searchsorted(np.asarray(stack.bottoms_mm), depth, side="left")  # 0..n-1, n below the stack
    out = np.where(out >= n, stack.air_bottom, out)
    for k, vein in enumerate(stack.veins):
        pts = vein.points_mm
        inside = np.zeros(q.shape[:-1], bool)
        for a, b in zip(pts[:-1], pts[1:]):
            inside |= _segment_distance(q, a, b) < vein.radius_mm
        out = np.where(inside, n + k, out)
    out = np.where(depth < 0, stack.air_top, out)
    if stack.half_extent_mm is not None:
        lateral = (np.abs(q[..., 0]) > HALF[0]) | (np.abs(q[..., 1]) > HALF[1])
        out = np.where(lateral & (depth >= 0), stack.lost, out)
    return out


def marched(stack: LayerStack, p: np.ndarray, d: np.ndarray):
    """(t, region beyond) of the first region change along each ray within REACH (inf, -1 if none)."""
    t = np.arange(1, int(REACH / STEP) + 1) * STEP
    start = regions(stack, p)
    has, first = np.zeros(len(p), bool), np.zeros(len(p), int)
    for lo in range(0, len(p), 200):  # 200 rays at a time bounds the memory
        block = slice(lo, lo + 200)
        seen = regions(stack, p[block, None, :] + t[None, :, None] * d[block, None, :])
        changed = seen != start[block, None]
        has[block], first[block] = changed.any(axis=1), np.argmax(changed, axis=1)
    lo, hi = np.where(first > 0, t[first - 1], 0.0), t[first]
    for _ in range(30):  # bisect to well below float32 resolution
        mid = 0.5 * (lo + hi)
        same = regions(stack, p + mid[:, None] * d) == start
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    beyond = regions(stack, p + (hi + 1e-4)[:, None] * d)
    return np.where(has, hi, np.inf), np.where(has, beyond, -1), start


def starts(stack: LayerStack, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Start points inside the tissue (half of them near a vein centreline) and unit directions."""
    rng = np.random.default_rng(seed)
    box = np.c_[rng.uniform(-HALF[0], HALF[0], count), rng.uniform(-HALF[1], HALF[1], count),
                rng.uniform(-4.0, 0.0, count)]
    near = []
    for vein in stack.veins:
        pts = vein.points_mm
        k = rng.integers(0, len(pts) - 1, count)
        s = rng.uniform(0, 1, count)[:, None]
        near.append(pts[k] + s * (pts[k + 1] - pts[k]) + rng.normal(0, vein.radius_mm, (count, 3)))
    p = np.concatenate([box, *near])
    p = p[rng.permutation(len(p))[:count]]
    d = rng.normal(size=(count, 3))
    return p, d / np.linalg.norm(d, axis=1, keepdims=True)


def queried(stack: LayerStack, p: np.ndarray, d: np.ndarray, region: np.ndarray):
    geometry = Geometry(stack)
    pj, dj = mi.Point3f(*p.T.astype(np.float32)), mi.Vector3f(*d.T.astype(np.float32))
    rj = mi.UInt32(region.astype(np.uint32))
    t, nxt = geometry.next_boundary(pj, dj, rj, mi.Float(REACH))
    q = pj + dj * t
    normal = geometry.boundary_normal(q, rj, nxt)
    dr.eval(t, nxt, normal)
    return np.array(t, float), np.array(nxt, int), np.array(normal, float).reshape(3, -1).T


def expected_normal(stack: LayerStack, q: np.ndarray, region: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """The boundary normal (up to sign) at points q between region and nxt."""
    n = stack.n_layers
    if stack.kind == "planar":
        out = np.tile([0.0, 0.0, 1.0], (len(q), 1))
    else:
        radial = np.c_[q[:, 0], np.zeros(len(q)), q[:, 2] + stack.radius_mm]
        out = radial / np.linalg.norm(radial, axis=1, keepdims=True)
    vein_of = np.where(region >= n, region - n, nxt - n)
    for k, vein in enumerate(stack.veins):
        sel = (vein_of == k) & (((region >= n) & (region < stack.n_regions)) | ((nxt >= n) & (nxt < stack.n_regions)))
        if not sel.any():
            continue
        pts = vein.points_mm
        best = np.full(sel.sum(), np.inf)
        normal = np.zeros((sel.sum(), 3))
        for a, b in zip(pts[:-1], pts[1:]):
            ab = b - a
            s = np.clip(((q[sel] - a) @ ab) / (ab @ ab), 0.0, 1.0)
            radial = q[sel] - (a + s[:, None] * ab)
            gap = np.abs(np.linalg.norm(radial, axis=1) - vein.radius_mm)
            take = gap < best
            best = np.where(take, gap, best)
            normal = np.where(take[:, None], radial, normal)
        out[sel] = normal / np.linalg.norm(normal, axis=1, keepdims=True)
    return out


@pytest.mark.parametrize("build", [planar_stack, cylinder_stack], ids=["planar_patch", "forearm_cylinder"])
def test_next_boundary_and_its_normal_match_a_brute_force_march(build):
    """Guards every term of the plane, cylinder and capsule intersections, the end spheres, the
    joint test between neighbouring capsules, the lateral exit and the region codes beyond."""
    stack = build()
    p, d = starts(stack, 3000, seed=5)
    t_ref, beyond_ref, region = marched(stack, p, d)
    keep = region < stack.n_regions  # the walk only asks from inside the tissue
    p, d, t_ref, beyond_ref, region = p[keep], d[keep], t_ref[keep], beyond_ref[keep], region[keep]
    assert len(p) > 2000 and (region >= stack.n_layers).sum() > 300  # many start inside a vein
    t, nxt, normal = queried(stack, p, d, region)
    found = np.isfinite(t_ref)
    # float32 kernels: a distance agrees to 2e-3 mm; rays that merely graze a surface (a chord
    # shorter than the march step) may be missed by either side, at most 0.3 % of them
    agree = np.where(found, (np.abs(t - t_ref) < 2e-3) & (nxt == beyond_ref), t > REACH - 1e-3)
    assert agree.mean() > 0.997, np.flatnonzero(~agree)[:10]
    ok = found & agree & (beyond_ref != stack.lost)
    q = p[ok] + t_ref[ok, None] * d[ok]
    cos = np.abs(np.einsum("ij,ij->i", normal[ok], expected_normal(stack, q, region[ok], beyond_ref[ok])))
    assert np.mean(cos > 1 - 1e-3) > 0.997
    # every kind of crossing occurs: into and out of each vein, up, down and (planar) sideways
    for code in range(stack.n_regions):
        assert (beyond_ref[ok] == code).any()
    assert (beyond_ref == stack.air_top).any() and (beyond_ref == stack.air_bottom).any()
    if stack.half_extent_mm is not None:
        assert (beyond_ref == stack.lost).any()


def test_stack_and_vein_checks_name_the_field_and_keep_their_bounds():
    """Depths increasing and > 0, only the last one infinite, a cylinder radius strictly between the
    deepest finite boundary (0 when there is none) and infinity, a vein's layer in range, a tube of
    ≥ 2 points and r > 0."""
    LayerStack((1.0, 5.0), kind="cylinder", radius_mm=5.001)
    LayerStack((1.0, math.inf), kind="cylinder", radius_mm=1.001)
    LayerStack((math.inf,), kind="cylinder", radius_mm=0.5)  # no finite boundary: any radius > 0
    bad = [dict(bottoms_mm=(1.0, 5.0), kind="cylinder", radius_mm=5.0),
           dict(bottoms_mm=(1.0, 5.0), kind="cylinder", radius_mm=math.inf),
           dict(bottoms_mm=(1.0, 1.0)), dict(bottoms_mm=(0.0, 1.0)), dict(bottoms_mm=()),
           dict(bottoms_mm=(math.inf, 2.0)), dict(bottoms_mm=(1.0,), kind="sphere")]
    for kwargs in bad:
        with pytest.raises(ValueError, match="LayerStack"):
            LayerStack(**kwargs)
    for bottoms in ((math.inf, 2.0), (1.0, math.inf, 2.0)):  # the specific message, not "increasing"
        with pytest.raises(ValueError, match="only the last layer may be semi-infinite"):
            LayerStack(bottoms)
    tube = VeinTube(np.array([[0.0, 0.0, -1.0], [0.0, 1.0, -1.0]]), 0.2, 1)
    LayerStack((0.5, 2.0), veins=(tube,))
    LayerStack((2.0,), veins=(VeinTube(tube.points_mm, 0.2, 0),))  # layer 0 is in range
    with pytest.raises(ValueError, match=r"veins\[0\].layer: must be in \[0, 0\]"):
        LayerStack((2.0,), veins=(tube,))
    for points, radius in ((np.array([[0.0, 0.0, -1.0]]), 0.2), (np.zeros((2, 2)), 0.2),
                           (np.array([[0.0, 0.0, -1.0], [0.0, 1.0, -1.0]]), 0.0)):
        with pytest.raises(ValueError, match="VeinTube"):
            VeinTube(points, radius, 0)


def test_a_thin_inner_core_of_a_cylinder_stack_is_still_a_boundary():
    """Layers down to 4.5 mm in a 5 mm radius limb leave a 0.5 mm core about the axis: rays aimed
    at the axis from inside the deepest layer meet its surface (air_bottom) where the march does."""
    stack = LayerStack((1.0, 4.5), kind="cylinder", radius_mm=5.0)
    rng = np.random.default_rng(9)
    angle = rng.uniform(0, 2 * np.pi, 400)
    r = rng.uniform(0.6, 0.9, 400)
    p = np.c_[r * np.cos(angle), rng.uniform(-5, 5, 400), r * np.sin(angle) - 5.0]
    d = np.c_[-np.cos(angle), np.zeros(400), -np.sin(angle)] + rng.normal(0, 0.2, (400, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    t_ref, beyond_ref, region = marched(stack, p, d)
    assert np.all(region == 1) and (beyond_ref == stack.air_bottom).sum() > 100
    t, nxt, _ = queried(stack, p, d, region)
    found = np.isfinite(t_ref)
    agree = np.where(found, (np.abs(t - t_ref) < 2e-3) & (nxt == beyond_ref), t > REACH - 1e-3)
    assert agree.mean() > 0.99


def _ray_cylinder_roots(p: np.ndarray, d: np.ndarray, radius_mm: float, r: float):
    """Both roots (float64) of the ray p + t d on the cylinder of radius r about the limb axis."""
    ox, oz = p[:, 0], p[:, 2] + radius_mm
    a = d[:, 0] ** 2 + d[:, 2] ** 2
    b = ox * d[:, 0] + oz * d[:, 2]
    sq = np.sqrt(np.maximum(b * b - a * (ox * ox + oz * oz - r * r), 0.0))
    return (-b - sq) / a, (-b + sq) / a


@pytest.mark.parametrize("kind", ["planar", "cylinder"])
def test_a_photon_that_rounding_left_just_past_its_layer_boundary_crosses_it_at_once(kind):
    """After a crossing the walk's position p + t d lies within an ulp of the boundary, on either
    side. A photon still labelled with its layer but just past (or exactly on) the boundary it is
    heading out through must cross it now (t = 0, into the region beyond), not fly on through the
    next layer with this one's optics; heading back into its layer it must meet the layer's other
    boundary where geometry puts it. Guards `_plane_distance`'s `t > 0` (a photon exactly on its
    layer's top plane flew on: it crossed nothing) and the cylinder roots' `t2 > 0`, `t1 > 0`
    (a photon a rounding error outside its layer's outer cylinder flew on outwards)."""
    stack = LayerStack(BOTTOMS) if kind == "planar" else LayerStack(BOTTOMS, kind="cylinder", radius_mm=RADIUS)
    radius = stack.radius_mm
    depths = (0.0, *BOTTOMS)
    rng = np.random.default_rng(3)
    count = 600
    for layer in range(stack.n_layers):
        for side, past in (("top", 1.0), ("bottom", -1.0)):
            boundary = depths[layer] if side == "top" else depths[layer + 1]
            offset = np.where(np.arange(count) % 3 == 0, 0.0, 2e-5 * rng.uniform(0.5, 1.0, count))
            depth = boundary - past * offset  # above the top / below the bottom
            d = rng.normal(size=(count, 3))
            d[:, 1] *= 0.5  # keep rays off the limb axis' direction (a cylinder needs d_xz != 0)
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            angle = rng.uniform(-0.6, 0.6, count)  # around the limb's top
            if kind == "planar":
                p = np.c_[rng.uniform(-5, 5, count), rng.uniform(-5, 5, count), -depth]
                outward = d[:, 2]
            else:
                r = radius - depth
                p = np.c_[r * np.sin(angle), rng.uniform(-5, 5, count), r * np.cos(angle) - radius]
                outward = d[:, 0] * np.sin(angle) + d[:, 2] * np.cos(angle)
            p = p.astype(np.float32).astype(float)
            leaving = (outward > 0) if side == "top" else (outward < 0)
            region = np.full(count, layer)
            t, nxt, _ = queried(stack, p, d, region)
            beyond = (layer - 1 if layer > 0 else stack.air_top) if side == "top" else (
                layer + 1 if layer < stack.n_layers - 1 else stack.air_bottom)
            # leaving: 0 from past the surface, else the float64 distance to it (micrometres)
            if kind == "planar":
                exit_t = np.maximum((-boundary - p[:, 2]) / d[:, 2], 0.0)
            else:
                lo, hi = _ray_cylinder_roots(p, d, radius, radius - boundary)
                exit_t = np.maximum(hi if side == "top" else lo, 0.0)
            assert np.all(t[leaving] >= 0.0) and np.all(nxt[leaving] == beyond), (kind, layer, side)
            clear = leaving & (np.abs(outward) > 0.05)
            assert np.all(np.abs(t[clear] - exit_t[clear]) < 1e-4), (kind, layer, side)
            assert np.mean(t[clear] == 0.0) > 0.3  # the past and the on-plane ones cross at once
            # heading back in: the distance to the layer's other boundary (float64 geometry here)
            back = ~leaving & (np.abs(outward) > 1e-3)
            other = depths[layer + 1] if side == "top" else depths[layer]
            if kind == "planar":
                expected = (-other - p[back, 2]) / d[back, 2]
            else:
                r_other = radius - other
                lo, hi = _ray_cylinder_roots(p[back], d[back], radius, r_other)
                expected = hi if side == "bottom" else np.where(np.isfinite(lo) & (lo > 0), lo, np.inf)
                if side == "top":  # inwards from the top: the inner cylinder if the ray meets it, else out again
                    _, out_far = _ray_cylinder_roots(p[back], d[back], radius, radius - depths[layer])
                    misses = ~((hi - lo) > 0) | ~(lo > 0)
                    expected = np.where(misses, out_far, expected)
            expected = np.minimum(expected, REACH + 1.0)
            got = np.minimum(t[back], REACH + 1.0)
            assert np.allclose(got, expected, atol=2e-3, rtol=1e-4), (kind, layer, side)


def test_rays_with_a_zero_direction_component_meet_the_boundary_the_march_finds():
    """A collimated beam at normal incidence, or a camera ray through the centre pixel, runs with
    d_x = d_y = 0 exactly until its first scattering; such a ray never meets the patch's x or y
    walls. Guards `lateral_exit`'s `dc < 0` (as `dc < 1`, a ray with d_x = 0 was lost sideways at
    once: random directions never have an exact zero)."""
    stack = planar_stack()
    s = math.sqrt(0.5)
    directions = np.array([(0, 0, -1), (0, 0, 1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0),
                           (s, 0, -s), (0, s, -s), (-s, 0, s), (0, -s, s)], float)
    rng = np.random.default_rng(11)
    count = 150
    box = np.c_[rng.uniform(-HALF[0] + 0.5, HALF[0] - 0.5, count),
                rng.uniform(-HALF[1] + 0.5, HALF[1] - 0.5, count), rng.uniform(-4.0, -0.05, count)]
    p = np.repeat(box, len(directions), axis=0)
    d = np.tile(directions, (count, 1))
    t_ref, beyond_ref, region = marched(stack, p, d)
    keep = region < stack.n_regions
    p, d, t_ref, beyond_ref, region = p[keep], d[keep], t_ref[keep], beyond_ref[keep], region[keep]
    t, nxt, _ = queried(stack, p, d, region)
    found = np.isfinite(t_ref)
    agree = np.where(found, (np.abs(t - t_ref) < 2e-3) & (nxt == beyond_ref), t > REACH - 1e-3)
    assert agree.mean() > 0.99, np.flatnonzero(~agree)[:10]
    assert (beyond_ref[found] == stack.lost).any()  # the rays along x and y do reach the walls


def test_rays_perpendicular_to_a_vein_axis_meet_it_along_its_whole_length():
    """A ray exactly perpendicular to a straight vein's axis (d·u = 0: light straight down onto a
    vein along y) takes the capsule's `dd == 0` branch, which keeps the cylinder part where the
    ray's axial position lies within the segment. Rays onto the shallow vein (along y from y = -6
    to -1 mm) between 0.4 and 0.95 mm from its start, out of its end sphere's reach, from above and
    from the side. Guards the `(wu >= 0) & (wu <= length)` bounds (as `wu >= 1` those rays missed
    the vein)."""
    stack = planar_stack()
    rng = np.random.default_rng(13)
    count = 200
    y = rng.uniform(-5.6, -5.05, count)
    above = np.c_[2.0 + rng.uniform(-0.2, 0.2, count), y, np.full(count, -0.3)]
    side = np.c_[np.full(count, 0.5), y, -0.8 + rng.uniform(-0.2, 0.2, count)]
    p = np.concatenate([above, side])
    d = np.concatenate([np.tile([0.0, 0.0, -1.0], (count, 1)), np.tile([1.0, 0.0, 0.0], (count, 1))])
    t_ref, beyond_ref, region = marched(stack, p, d)
    shallow = stack.n_layers + 2
    assert np.all(region == 1) and np.all(beyond_ref == shallow)  # every ray enters the vein
    t, nxt, _ = queried(stack, p, d, region)
    assert np.all(nxt == shallow) and np.allclose(t, t_ref, atol=2e-3)

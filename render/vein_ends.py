"""Where a vein's blood starts and ends along its axis, for the kernel estimator's shadows.

The kernel estimator (`render.kernel_image`) shades every pixel by each vein's shadow profile S(d),
tallied for an infinite straight vein. A vein network is made of finite pieces: a trunk tapers in
pieces joined end to end, a branch leaves its parent's axis, a communicating vein ends on another.
Multiplying each piece's infinite shadow counts the blood where pieces meet twice (a taper joint
came out ~1.9× too dark) and rings every end with the profile turned radial.

Here each piece casts the shadow of the blood it alone holds. Along its chart arc length σ (mm) a
piece holds blood on [a, b]: an end inside a junction partner's tube is moved to where the piece's
axis leaves that tube (that blood is the partner's); a free end is moved out by 2r/3, the length of
tube that holds its hemispherical cap's volume. A pixel at perpendicular distance d from the axis
and at arc position σ then sees

    S_piece = S(d) ** [C(d, b − σ) − C(d, a − σ)],

C(d, t) the share of an infinite vein's shadow carried by the paths that first meet it less than t mm
ahead along its axis (`render.kernel_tally.tally_axial_shares`; C(d, 0) = ½, C(d, −t) = 1 − C(d, t)).
Pieces joined end to end add up to the whole vein exactly, whatever C is; the shape of C sets how a
free end fades (first-contact attribution: measured against the reference walk in
results/kernel_network_validation.md). An end that no pixel sees within the table's last offset lies at
infinity (there C = 1 and 0).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import map_coordinates

__all__ = ["CAP_LENGTH_PER_RADIUS", "blood_intervals", "polyline_coordinates", "axial_share"]

#: A capsule's hemispherical cap holds the blood of this many radii of tube.
CAP_LENGTH_PER_RADIUS = 2.0 / 3.0
#: A junction clips a piece where its axis is the partner's radius plus this many of its own radii
#: from the partner's axis.
JUNCTION_CLEARANCE_RADII = 0.0
#: Step (mm) of the march along a piece's axis out of its junction partners' tubes (then bisected).
CLIP_STEP_MM = 0.02
#: Slack (mm) along a partner's segment when asking whether a point lies in its (uncapped) tube.
TUBE_SLACK_MM = 0.01


def _arc(points: np.ndarray) -> np.ndarray:
    """Cumulative chart arc length (mm) of a polyline's (u, v) vertices."""
    return np.r_[0.0, np.cumsum(np.hypot(*np.diff(points[:, :2], axis=0).T))]


def _in_tube(point: np.ndarray, polyline: np.ndarray, radius_mm: float, slack_mm: float = 0.0) -> bool:
    """Whether a 3-D point lies inside the uncapped tube of `radius_mm` around `polyline` (its
    segments lengthened by `slack_mm` at both ends)."""
    a, b = polyline[:-1], polyline[1:]
    seg = b - a
    length = np.linalg.norm(seg, axis=1)
    along = np.einsum("ij,ij->i", point - a, seg) / np.maximum(length, 1e-12)
    within = (along >= -slack_mm) & (along <= length + slack_mm)
    foot = a + np.clip(along / np.maximum(length, 1e-12), 0, 1)[:, None] * seg
    return bool(np.any(within & (np.linalg.norm(point - foot, axis=1) < radius_mm)))


def _point_at(polyline: np.ndarray, arc: np.ndarray, sigma: float) -> np.ndarray:
    return np.stack([np.interp(sigma, arc, polyline[:, k]) for k in range(3)])


def _exit(line: np.ndarray, arc: np.ndarray, end: float, inward: float, tubes) -> float:
    """Arc length (mm) where the axis, followed from `end` in direction `inward`, leaves the tubes:
    marched in `CLIP_STEP_MM` steps, then bisected to 1 µm (an end exactly on a partner's end gives
    that end)."""
    def inside(sigma: float) -> bool:
        return any(_in_tube(_point_at(line, arc, sigma), pl, r) for pl, r in tubes)

    if not inside(end):
        return end
    length = float(arc[-1])
    last_in = end
    while 0.0 <= last_in + inward * CLIP_STEP_MM <= length and inside(last_in + inward * CLIP_STEP_MM):
        last_in += inward * CLIP_STEP_MM
    first_out = last_in + inward * CLIP_STEP_MM
    while abs(first_out - last_in) > 1e-3 * CLIP_STEP_MM:
        middle = 0.5 * (last_in + first_out)
        last_in, first_out = (middle, first_out) if inside(middle) else (last_in, middle)
    return 0.5 * (last_in + first_out)


def blood_intervals(polylines: list[np.ndarray], radii_mm: list[float], partners: list[set[int]],
                    in_reach) -> list[tuple[float, float]]:
    """Per piece, the chart arc-length interval (a, b) in mm of the blood it alone holds.

    polylines: per piece its centreline in chart coordinates (N, 3: u, v, depth) mm; partners: per
    piece the indices of the pieces it forms a junction with (symmetric); in_reach(point) says
    whether an end at that chart point can shade a pixel (else it lies at ±infinity)."""
    out = []
    for i, (line, radius) in enumerate(zip(polylines, radii_mm)):
        arc = _arc(line)
        length = float(arc[-1])
        bounds = []
        for end, inward in ((0.0, 1.0), (length, -1.0)):
            point = _point_at(line, arc, end)
            if not in_reach(point):
                bounds.append(-inward * math.inf)
                continue
            tubes = [(polylines[j], radii_mm[j] + JUNCTION_CLEARANCE_RADII * radius) for j in sorted(partners[i])]
            if any(_in_tube(point, pl, r, TUBE_SLACK_MM) for pl, r in tubes):
                bounds.append(_exit(line, arc, end, inward, tubes))
            else:
                bounds.append(end - inward * CAP_LENGTH_PER_RADIUS * radius)
        out.append((bounds[0], bounds[1]))
    return out


def polyline_coordinates(gu: np.ndarray, gv: np.ndarray, cu: np.ndarray, cv: np.ndarray, ch: np.ndarray,
                         reach_mm: float = math.inf) -> tuple[np.ndarray, ...]:
    """For the points of a regular chart grid (gu, gv: 2-D, u along columns, v along rows), their
    distance (mm) to the polyline (cu, cv), the polyline's depth `ch` at the nearest point, the
    nearest point's arc length σ (mm; continued past either end along the end segment, so < 0 before
    the start and > the length after the end) and the perpendicular distance to the axis there (to
    the end segment's line past an end), and the nearest point's chart coordinates (u, v). Only
    points within `reach_mm` of a segment's bounding box are measured (the others keep an infinite
    distance)."""
    best = np.full(gu.shape, np.inf)
    depth = np.zeros(gu.shape)
    sigma = np.zeros(gu.shape)
    perp = np.full(gu.shape, np.inf)
    near_u, near_v = np.zeros(gu.shape), np.zeros(gu.shape)
    u_axis, v_axis = gu[0], gv[:, 0]
    arc = _arc(np.stack([cu, cv], axis=1))
    last = len(cu) - 2
    for k in range(len(cu) - 1):
        au, av = cu[k], cv[k]
        du, dv = cu[k + 1] - au, cv[k + 1] - av
        cols = slice(*np.searchsorted(u_axis, [min(au, au + du) - reach_mm, max(au, au + du) + reach_mm]))
        rows = slice(*np.searchsorted(v_axis, [min(av, av + dv) - reach_mm, max(av, av + dv) + reach_mm]))
        pu, pv = gu[rows, cols], gv[rows, cols]
        if pu.size == 0:
            continue
        length2 = du * du + dv * dv
        free_t = np.zeros(pu.shape) if length2 == 0 else ((pu - au) * du + (pv - av) * dv) / length2
        t = np.clip(free_t, 0, 1)
        dist = np.hypot(pu - (au + t * du), pv - (av + t * dv))
        past = ((free_t < 0) & (k == 0)) | ((free_t > 1) & (k == last))
        t_arc = np.where(past, free_t, t)
        line_dist = (np.abs((pu - au) * dv - (pv - av) * du) / math.sqrt(length2)) if length2 > 0 else dist
        window_best = best[rows, cols]
        closer = dist < window_best
        best[rows, cols] = np.where(closer, dist, window_best)
        depth[rows, cols] = np.where(closer, ch[k] + t * (ch[k + 1] - ch[k]), depth[rows, cols])
        sigma[rows, cols] = np.where(closer, arc[k] + t_arc * math.sqrt(length2), sigma[rows, cols])
        perp[rows, cols] = np.where(closer, np.where(past, line_dist, dist), perp[rows, cols])
        near_u[rows, cols] = np.where(closer, au + t * du, near_u[rows, cols])
        near_v[rows, cols] = np.where(closer, av + t * dv, near_v[rows, cols])
    return best, depth, sigma, perp, near_u, near_v


def axial_share(share: np.ndarray, distance_mm: np.ndarray, offsets_mm: np.ndarray, d: np.ndarray,
                t: np.ndarray | float) -> np.ndarray:
    """C(d, t) from its table `share` (bins at `distance_mm`, offsets ≥ 0 at `offsets_mm`), bilinear,
    held flat beyond the last distance; C(d, −t) = 1 − C(d, t), 1 past the last offset, and t = ±inf
    gives 1 and 0."""
    t = np.broadcast_to(np.asarray(t, float), d.shape)
    x = np.abs(t)
    i_d = np.interp(d, distance_mm, np.arange(len(distance_mm)))
    i_t = np.interp(np.where(np.isfinite(x), x, 0.0), offsets_mm, np.arange(len(offsets_mm)))
    ahead = map_coordinates(share, [i_d, i_t], order=1, mode="nearest")
    ahead = np.where(x > offsets_mm[-1], 1.0, ahead)
    return np.where(t >= 0, ahead, 1.0 - ahead)

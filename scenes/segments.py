"""Vectorised distances between points and line segments, and between pairs of segments (mm)."""
from __future__ import annotations

import numpy as np

__all__ = ["point_segment_distance", "segment_segment_distance"]

#: Upper bound on points x segments handled in one NumPy block (memory ~ 24 bytes each).
_BLOCK = 1 << 22


def point_segment_distance(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distance from each point (P, 3) to the nearest of the segments starts[i]->ends[i] (S, 3): (P,)."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    starts, ends = np.asarray(starts, float).reshape(-1, 3), np.asarray(ends, float).reshape(-1, 3)
    axes = ends - starts
    lengths2 = np.maximum(np.einsum("ij,ij->i", axes, axes), 1e-300)
    best = np.full(len(points), np.inf)
    step = max(1, _BLOCK // max(1, len(points)))
    for lo in range(0, len(starts), step):
        s, a, l2 = starts[lo : lo + step], axes[lo : lo + step], lengths2[lo : lo + step]
        rel = points[:, None, :] - s[None, :, :]
        t = np.clip(np.einsum("psk,sk->ps", rel, a) / l2, 0.0, 1.0)
        gap = rel - t[..., None] * a
        best = np.minimum(best, np.sqrt(np.einsum("psk,psk->ps", gap, gap).min(axis=1)))
    return best


def segment_segment_distance(
    p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray
) -> np.ndarray:
    """Shortest distance between segments p0->p1 (A, 3) and q0->q1 (B, 3), for every pair: (A, B).

    Minimises |P(s) - Q(t)| over s, t in [0, 1]: the unconstrained minimiser of the quadratic is
    clamped to [0, 1] for s, then t is the clamped optimum for that s, and s is re-optimised for
    the clamped t (exact for convex quadratics on a square).
    """
    p0, q0 = np.asarray(p0, float)[:, None, :], np.asarray(q0, float)[None, :, :]
    u, v = np.asarray(p1, float)[:, None, :] - p0, np.asarray(q1, float)[None, :, :] - q0
    w = p0 - q0
    a, b, c = (u * u).sum(-1), (u * v).sum(-1), (v * v).sum(-1)
    d, e = (u * w).sum(-1), (v * w).sum(-1)
    det = a * c - b * b
    tiny = 1e-12 * np.maximum(a * c, 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(det > tiny, (b * e - c * d) / det, 0.0)
        s = np.clip(s, 0.0, 1.0)
        t = np.clip(np.where(c > 0, (b * s + e) / c, 0.0), 0.0, 1.0)
        s = np.clip(np.where(a > 0, (b * t - d) / a, 0.0), 0.0, 1.0)
    gap = w + s[..., None] * u - t[..., None] * v
    return np.sqrt((gap * gap).sum(-1))

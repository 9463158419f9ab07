"""Vein contrast under laterally uniform light: the exiting radiance as a function of lateral
position x, from packets launched over |x| < X (mm) across a vein along y at x = x_v.

Launch density p(x) = q/(2X) + (1 − q) e^{−|x−x_v|/b} / (2b(1 − e^{−X/b})) on |x − x_v| < X: a uniform part
and a truncated Laplace part that puts more packets near the vein, each packet weighted 1/p(x), so
Σ w score / (N Δx) over the exits in a bin of width Δx estimates the bin's mean radiance per unit
incident irradiance (light entering beyond X reaches the bins with a weight ∝ e^{−μeff (X − |x|)}).
The far-field radiance I_far is that of the same layers without the vein: by translation invariance,
the mean exit score per packet launched anywhere. Axis contrast C = 1 − I(|x − x_v| < a)/I_far.
Standard errors from the spread of independent batches (seeds spawned from one recorded seed).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from benchmark.independent_mc.medium import LayeredMedium
from benchmark.independent_mc.tallies import LateralTally, TotalTally
from benchmark.independent_mc.walk import walk


@dataclass
class ContrastResult:
    """Axis contrast per surface channel (e.g. exit-angle bins) with standard errors, the folded
    lateral profile I(|x − x_v|)/I_far per channel, and the work done."""

    contrast: np.ndarray
    contrast_se: np.ndarray
    bin_edges_mm: np.ndarray
    profile: np.ndarray
    profile_se: np.ndarray
    far_radiance: np.ndarray
    far_radiance_se: np.ndarray
    packets: int
    interactions: int
    seconds: float


def launch_positions(count: int, rng: np.random.Generator, half_width_mm: float, scale_mm: float,
                     uniform_share: float) -> tuple[np.ndarray, np.ndarray]:
    """Offsets from the vein axis (mm) drawn from the mixture p(x) above, and the weights 1/p(x)."""
    uniform = rng.random(count) < uniform_share
    tail = 1 - math.exp(-half_width_mm / scale_mm)
    lap = -scale_mm * np.log(1 - rng.random(count) * tail)
    x = np.where(uniform, (2 * rng.random(count) - 1) * half_width_mm, np.where(rng.random(count) < 0.5, -lap, lap))
    p = uniform_share / (2 * half_width_mm) + (1 - uniform_share) * np.exp(-np.abs(x) / scale_mm) / (2 * scale_mm * tail)
    return x, 1 / p


def vein_contrast(medium: LayeredMedium, surface, packets: int, seed: int, batches: int = 10,
                  far_packets: int | None = None, axis_half_width_mm: float = 0.5,
                  half_width_mm: float = 45.0, scale_mm: float = 2.5, uniform_share: float = 0.3,
                  bin_edges_mm: np.ndarray | None = None, max_events: int = 100_000, nee_up: bool = False,
                  progress=None) -> ContrastResult:
    """Axis contrast of `medium`'s cylinder seen through `surface` (see the module docstring), from
    `packets` packets in `batches` batches across the vein and `far_packets` (default packets/4)
    in the layers alone; `nee_up`: the walk's vertical next-event estimation (smooth surface)."""
    if medium.cylinder is None:
        raise ValueError("medium.cylinder: the vein contrast needs a cylinder")
    start = time.perf_counter()
    edges = np.asarray(bin_edges_mm if bin_edges_mm is not None else
                       np.r_[0.0, axis_half_width_mm, np.arange(1.0, 30.0, 1.0)], float)
    if not np.isclose(edges[1], axis_half_width_mm) or edges[0] != 0:
        raise ValueError("bin_edges_mm: must start 0, axis_half_width_mm")
    far_packets = far_packets or packets // 4
    channels = surface.channels
    seeds = np.random.SeedSequence(seed).spawn(2 * batches)
    x_v = medium.cylinder.x_mm
    slab = medium.without_cylinder()
    per, far_per = packets // batches, far_packets // batches
    prof = np.zeros((batches, channels, len(edges) - 1))
    far = np.zeros((batches, channels))
    interactions = 0
    for b in range(batches):
        rng = np.random.default_rng(seeds[b])
        off, wts = launch_positions(per, rng, half_width_mm, scale_mm, uniform_share)
        lateral = LateralTally(edges, x_v, channels)
        res = walk(medium, surface, x_v + off, rng, lateral, launch_weight=wts, max_events=max_events, nee_up=nee_up)
        prof[b] = lateral.sums / (per * 2 * np.diff(edges))
        total = TotalTally(channels)
        res_far = walk(slab, surface, np.zeros(far_per), np.random.default_rng(seeds[batches + b]), total,
                       max_events=max_events, nee_up=nee_up)
        far[b] = total.total / far_per
        interactions += res.interactions + res_far.interactions
        if progress is not None:
            progress()
    i_far, i_far_se = far.mean(0), far.std(0, ddof=1) / math.sqrt(batches)
    p_mean, p_se = prof.mean(0), prof.std(0, ddof=1) / math.sqrt(batches)
    ratio = p_mean / i_far[:, None]
    ratio_se = ratio * np.hypot(p_se / p_mean, (i_far_se / i_far)[:, None])
    return ContrastResult(1 - ratio[:, 0], ratio_se[:, 0], edges, ratio, ratio_se, i_far, i_far_se,
                          batches * (per + far_per), interactions, time.perf_counter() - start)

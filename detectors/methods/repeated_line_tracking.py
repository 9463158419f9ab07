"""Repeated line tracking (Miura, Nagasaka & Miyatake 2004, Machine Vision and Applications 15:194-203).

Step 1: a start point drawn uniformly from the ROI, with random moving-direction attributes D_lr
(left/right) and D_ud (up/down). Step 2: the tracking point may move to the unvisited ROI neighbours in
N_3(D_lr) with probability p_lr, in N_3(D_ud) with probability p_ud, else in N_8; for each candidate
direction theta the cross-sectional valley depth at distance r ahead,
  V = F(c + (W-1)/2 n) + F(c - (W-1)/2 n) - 2 F(c),   c = p + r (cos theta, sin theta),  n normal to theta,
is computed; the point is registered in the locus table T_c and moves to the deepest valley while it is
positive (V <= 0 ends the walk). Step 3: every pixel of T_c gains one in the locus space T_r.
Steps 1-3 repeat N times. Binarisation at the median of the positive locus values (as bob.bio.vein).

Vectorisation: the depth V of the 8 directions is precomputed for every pixel (bilinear sampling for the
diagonals), and the walks run simultaneously in batches, each walk with its own visited set (a bitset).

mode="reference" runs the walks one after another with the conventions of bob.bio.vein's
`RepeatedLineTracking` (without its dataset-specific 0.6 rescaling), which replay exactly from the seed:
- N = 3000, r = 1, W = 21 (bob's defaults; p_lr = 50 %, p_ud = 25 % as the paper);
- the ROI loses a border of r + (W-1)/2 px; the start points are the first N of
  `numpy.random.RandomState(seed).permutation` of its (row, column) list (row-major); then, per walk, two
  `random_sample()` draws set D_lr (left if >= 0.5, else right) and D_ud (up if >= 0.5, else down), and
  every step draws one more: < p_lr moves within the column on the D_lr side, < p_lr + p_ud within the row
  on the D_ud side, else to any of the 8 neighbours;
- candidates in column-major order of the 3 x 3 window (dx, then dy); the depth is sampled on the pixel
  grid: the cross-section's centre r px ahead (round(r/sqrt 2) px along each axis for the diagonals), its
  ends (W-1)/2 px to either side (round((W-1)/(2 sqrt 2)) px along each axis for the diagonals); the first
  deepest candidate wins;
- as the paper, a walk ends when no candidate is left or the deepest valley is not positive (bob never
  ends on the depth); a point enters T_c when the walk moves on from it;
- binarisation at the median of the positive T_r, then a 2 x 2 binary closing (SciPy), as bob.
"""
from __future__ import annotations

import cv2
import numpy as np
from pydantic import Field, field_validator, model_validator
from scipy import ndimage

from detectors.methods.max_curvature import binarise_at_median
from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap

#: Walks run together in batches of this many (a batch's visited bitset is H*W*BATCH/8 bytes).
BATCH = 512

#: The 8 neighbours (dx, dy), counter-clockwise on screen from +x; image y points down.
NEIGHBOURS = np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)])


#: bob.bio.vein's N, r and W (px); the paper's p_lr and p_ud.
REFERENCE_ITERATIONS, REFERENCE_DISTANCE_PX, REFERENCE_PROFILE_WIDTH_PX = 3000, 1, 21
PAPER_P_LR, PAPER_P_UD = 0.5, 0.25


class RepeatedLineTrackingParams(ModeParams):
    """Parameters of repeated line tracking (pixels; probabilities in [0, 1]); mode "reference" fixes all but
    the seed."""

    REFERENCE = {
        "iterations": REFERENCE_ITERATIONS,
        "distance_px": REFERENCE_DISTANCE_PX,
        "profile_width_px": REFERENCE_PROFILE_WIDTH_PX,
        "p_lr": PAPER_P_LR,
        "p_ud": PAPER_P_UD,
    }

    iterations: int = Field(3000, ge=1, le=200_000, description="N, the number of walks (the paper: 3000)")
    distance_px: int = Field(1, ge=1, le=10, description="r, distance from the tracking point to the cross-section")
    profile_width_px: int = Field(21, ge=3, le=101, description="W, width of the cross-sectional profile (odd; wider than veins)")
    p_lr: float = Field(0.5, ge=0.0, le=1.0, description="probability of moving left/right (the paper: 50 %)")
    p_ud: float = Field(0.25, ge=0.0, le=1.0, description="probability of moving up/down (the paper: 25 %)")
    seed: int = Field(0, ge=0, description="seed of the start points and of every random choice")
    mode: Mode = mode_field()

    @field_validator("profile_width_px")
    @classmethod
    def _odd(cls, value: int) -> int:
        if value % 2 == 0:
            raise ValueError("must be odd")
        return value

    @model_validator(mode="after")
    def _probabilities(self) -> "RepeatedLineTrackingParams":
        if self.p_lr + self.p_ud > 1.0:
            raise ValueError(f"p_lr + p_ud must be <= 1, got {self.p_lr + self.p_ud}")
        return self


def valley_depths(image: np.ndarray, distance_px: int, profile_width_px: int) -> np.ndarray:
    """V for the 8 moving directions at every pixel, shape (8, H*W), float32."""
    h, w = image.shape
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    half = (profile_width_px - 1) / 2
    img = np.ascontiguousarray(image, dtype=np.float32)

    def sample(dx: float, dy: float) -> np.ndarray:
        return cv2.remap(img, xs + np.float32(dx), ys + np.float32(dy), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    depths = np.empty((8, h * w), dtype=np.float32)
    for k in range(8):
        theta = k * np.pi / 4
        cx, cy = distance_px * np.cos(theta), distance_px * np.sin(theta)
        nx, ny = -np.sin(theta) * half, np.cos(theta) * half
        depth = sample(cx + nx, cy + ny) + sample(cx - nx, cy - ny) - 2.0 * sample(cx, cy)
        depths[k] = depth.ravel()
    return depths


def locus_space(image: np.ndarray, roi: np.ndarray, params: RepeatedLineTrackingParams) -> np.ndarray:
    """T_r: how many walks visited each pixel (int32, image shape)."""
    h, w = image.shape
    region = roi.copy()
    region[[0, -1], :] = False  # every neighbour of a region pixel lies inside the image
    region[:, [0, -1]] = False
    region_flat = region.ravel()
    inside = np.flatnonzero(region_flat)
    locus = np.zeros(h * w, dtype=np.int32)
    if inside.size == 0:
        return locus.reshape(h, w)
    depths = valley_depths(image, params.distance_px, params.profile_width_px)
    offsets = NEIGHBOURS[:, 1] * w + NEIGHBOURS[:, 0]
    towards_lr = np.stack([NEIGHBOURS[:, 0] == -1, NEIGHBOURS[:, 0] == 1])  # index 0: left, 1: right
    towards_ud = np.stack([NEIGHBOURS[:, 1] == -1, NEIGHBOURS[:, 1] == 1])  # index 0: up, 1: down
    rng = np.random.default_rng(params.seed)
    starts = rng.choice(inside, size=params.iterations)
    lr_all = rng.integers(0, 2, size=params.iterations)
    ud_all = rng.integers(0, 2, size=params.iterations)
    visited = np.zeros((h * w, BATCH // 64), dtype=np.uint64)
    for first in range(0, params.iterations, BATCH):
        pos = starts[first : first + BATCH].copy()
        lr, ud = lr_all[first : first + BATCH], ud_all[first : first + BATCH]
        walker = np.arange(pos.size)
        visited.fill(0)
        while pos.size:
            word = walker >> 6
            bit = np.left_shift(np.uint64(1), (walker & 63).astype(np.uint64))
            np.bitwise_or.at(visited, (pos, word), bit)  # register the tracking point in its T_c
            np.add.at(locus, pos, 1)
            u = rng.random(pos.size)[:, None]
            allowed = np.where(u < params.p_lr, towards_lr[lr], np.where(u < params.p_lr + params.p_ud, towards_ud[ud], True))
            cand = pos[:, None] + offsets
            fresh = (visited[cand, word[:, None]] & bit[:, None]) == 0
            ok = allowed & region_flat[cand] & fresh
            values = np.where(ok, depths[:, pos].T, -np.inf)
            best = np.argmax(values, axis=1)
            keep = values[np.arange(pos.size), best] > 0
            pos = cand[np.arange(pos.size), best][keep]
            lr, ud, walker = lr[keep], ud[keep], walker[keep]
    return locus.reshape(h, w)


def grid_depths(image: np.ndarray, distance_px: int, profile_width_px: int) -> dict[tuple[int, int], np.ndarray]:
    """The reference mode's valley depth of every move (dx, dy), sampled on the pixel grid (float64 maps)."""
    img = np.asarray(image, dtype=np.float64)
    half = (profile_width_px - 1) // 2
    ahead_o, half_o = int(np.round(distance_px / np.sqrt(2))), int(np.round(half / np.sqrt(2)))
    pad = distance_px + half
    padded = np.pad(img, pad, mode="edge")
    h, w = img.shape

    def at(dx: int, dy: int) -> np.ndarray:
        return padded[pad + dy : pad + dy + h, pad + dx : pad + dx + w]

    depths = {}
    for dx, dy in ((dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy):
        if dx and dy:  # diagonal: the ends lie along the other diagonal
            cx, cy, ex, ey = ahead_o * dx, ahead_o * dy, half_o * dy, -half_o * dx
        else:
            cx, cy, ex, ey = distance_px * dx, distance_px * dy, half * abs(dy), half * abs(dx)
        depths[(dx, dy)] = at(cx + ex, cy + ey) + at(cx - ex, cy - ey) - 2.0 * at(cx, cy)
    return depths


def locus_space_reference(image: np.ndarray, roi: np.ndarray, params: RepeatedLineTrackingParams) -> np.ndarray:
    """T_r of the reference mode (int64, image shape)."""
    r, width = params.distance_px, params.profile_width_px
    border = r + (width - 1) // 2
    h, w = image.shape
    region = roi.copy()
    region[:border], region[h - border :], region[:, :border], region[:, w - border :] = False, False, False, False
    locus = np.zeros((h, w), dtype=np.int64)
    rng = np.random.RandomState(params.seed)
    starts = rng.permutation(np.argwhere(region))[: params.iterations]
    depths = {move: depth.tolist() for move, depth in grid_depths(image, r, width).items()}
    inside = region.tolist()
    moves = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
    for y, x in starts.tolist():
        d_lr = -1 if rng.random_sample() >= 0.5 else 1
        d_ud = -1 if rng.random_sample() >= 0.5 else 1
        visited: set[tuple[int, int]] = set()
        while True:
            u = rng.random_sample()
            if u < params.p_lr:
                allowed = [m for m in moves if m[0] == d_lr]
            elif u < params.p_lr + params.p_ud:
                allowed = [m for m in moves if m[1] == d_ud]
            else:
                allowed = moves
            best, best_depth = None, 0.0
            for dx, dy in allowed:
                if inside[y + dy][x + dx] and (y + dy, x + dx) not in visited:
                    depth = depths[(dx, dy)][y][x]
                    if best is None or depth > best_depth:
                        best, best_depth = (dx, dy), depth
            if best is None or best_depth <= 0:
                break
            visited.add((y, x))
            locus[y, x] += 1
            x, y = x + best[0], y + best[1]
    return locus


def run(image: np.ndarray, roi: np.ndarray, params: RepeatedLineTrackingParams) -> VeinMap:
    if params.mode == "reference":
        locus = locus_space_reference(image, roi, params).astype(np.float32)
        mask = ndimage.binary_closing(binarise_at_median(locus), structure=np.ones((2, 2), bool))
        return VeinMap(mask=mask, score=locus)
    locus = locus_space(image, roi, params)
    return VeinMap(mask=binarise_at_median(locus.astype(np.float32)), score=locus.astype(np.float32))


METHODS = (
    Method(
        name="repeated_line_tracking",
        run=run,
        params=RepeatedLineTrackingParams,
        summary="Miura et al. 2004: repeated line tracking of dark lines from random start points",
    ),
)

"""Cannulation-site suitability Ψ_p of Chen et al. 2013, eq. (3), and vein segments to score.

For a point p on the skeleton S of vein v (all weights ω_i = 1 in the paper)::

    Ψ_p = [ ω1 L/max_v L + ω2 A_p/max_v A_p + ω3 C/max_v C + ω4 (1 − I_p)/Ī_v
            + ω5 (1 − 2D/L) + ω6 Vesselness_p ] / Σ ω_i

L: skeleton length of v; A_p: vein cross-section about p (π r_p²); C: contrast of v,
IC = |I_V − I_B| / (I_V + I_B) (the paper's Fig. 2 definition); I_p: intensity at p and Ī_v the mean
intensity of v (images normalised to [0, 1]); D: distance from p to the skeleton midpoint, measured
along the skeleton; Vesselness_p: a vesselness response in [0, 1]. Maxima run over all candidate veins.
The printed term ``(1 − 2D)/L`` is read as ``1 − 2D/L`` (1 at the midpoint, 0 at either end); the
intensity term is taken as printed, ``(1 − I_p)/Ī_v``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import ndimage
from skimage.filters import frangi
from skimage.morphology import skeletonize

_NEIGHBOURS = np.ones((3, 3), bool)


@dataclass(frozen=True, eq=False)
class VeinSegment:
    """One candidate vein: an ordered skeleton with per-point radius, intensity and vesselness.

    ``centreline`` is (N, 2) px or (N, 3) mm; ``radius`` uses the same unit; ``intensity`` and
    ``vesselness`` are in [0, 1]; ``contrast`` is the vein's IC.
    """

    centreline: np.ndarray
    radius: np.ndarray
    intensity: np.ndarray
    vesselness: np.ndarray
    contrast: float

    def __post_init__(self) -> None:
        line = np.asarray(self.centreline, np.float64)
        if line.ndim != 2 or line.shape[1] not in (2, 3) or line.shape[0] < 2:
            raise ValueError(f"centreline must be (N >= 2, 2 or 3), got {line.shape}")
        n = line.shape[0]
        for name in ("radius", "intensity", "vesselness"):
            values = np.asarray(getattr(self, name), np.float64).ravel()
            if values.shape != (n,) or not np.all(np.isfinite(values)):
                raise ValueError(f"{name} must hold {n} finite values (one per centreline point)")
            object.__setattr__(self, name, values)
        if np.any(self.radius < 0):
            raise ValueError("radius must be >= 0")
        if np.any((self.intensity < 0) | (self.intensity > 1)) or np.any((self.vesselness < 0) | (self.vesselness > 1)):
            raise ValueError("intensity and vesselness must lie in [0, 1]")
        if not 0.0 <= self.contrast <= 1.0:
            raise ValueError(f"contrast must lie in [0, 1], got {self.contrast}")
        object.__setattr__(self, "centreline", line)

    @property
    def arc_length(self) -> np.ndarray:
        """Cumulative distance along the skeleton at each point (same unit as ``centreline``)."""
        steps = np.linalg.norm(np.diff(self.centreline, axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(steps)])

    @property
    def length(self) -> float:
        return float(self.arc_length[-1])


def suitability(segments: Sequence[VeinSegment], weights: Sequence[float] = (1, 1, 1, 1, 1, 1)) -> list[np.ndarray]:
    """Ψ_p of eq. (3) for every centreline point of every segment (one array per segment)."""
    w = np.asarray(weights, np.float64)
    if w.shape != (6,) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError(f"weights must be 6 values >= 0 with a positive sum, got {weights!r}")
    if len(segments) == 0:
        raise ValueError("segments must hold at least one vein")
    max_length = max(s.length for s in segments)
    max_area = max(float(np.max(np.pi * s.radius**2)) for s in segments)
    max_contrast = max(s.contrast for s in segments)
    if max_length <= 0 or max_area <= 0 or max_contrast <= 0:
        raise ValueError("the candidate veins need a positive length, radius and contrast")
    scores = []
    for s in segments:
        mean_intensity = float(np.mean(s.intensity))
        if mean_intensity <= 0:
            raise ValueError("a vein's mean intensity must be > 0 (the term (1 − I_p)/Ī_v)")
        distance_to_mid = np.abs(s.arc_length - 0.5 * s.length)
        terms = (
            np.full(len(s.radius), s.length / max_length),
            np.pi * s.radius**2 / max_area,
            np.full(len(s.radius), s.contrast / max_contrast),
            (1.0 - s.intensity) / mean_intensity,
            1.0 - 2.0 * distance_to_mid / s.length,
            s.vesselness,
        )
        scores.append(sum(wi * term for wi, term in zip(w, terms)) / w.sum())
    return scores


def best_site(segments: Sequence[VeinSegment], weights: Sequence[float] = (1, 1, 1, 1, 1, 1)) -> tuple[int, int, float]:
    """``(segment index, point index, Ψ)`` of the most suitable puncture point."""
    scores = suitability(segments, weights)
    segment = int(np.argmax([s.max() for s in scores]))
    point = int(np.argmax(scores[segment]))
    return segment, point, float(scores[segment][point])


def multiscale_vesselness(image: np.ndarray, sigmas_px: Sequence[float] = (1, 2, 3, 4, 5, 6, 7)) -> np.ndarray:
    """Frangi vesselness of dark ridges (paper 2, eq. (1)), in [0, 1]: the maximum over scales of
    single-scale responses, each with its own structureness constant c (half the largest Hessian norm at
    that scale), so that wide veins are not judged against the curvature of narrow ones."""
    responses = [frangi(image, sigmas=[s], black_ridges=True) for s in sigmas_px]
    return np.clip(np.max(responses, axis=0), 0.0, 1.0)


def _trace(component: np.ndarray) -> np.ndarray:
    """Order the pixels of a one-pixel-wide path (bool image) from one end to the other (row, col)."""
    pixels = {tuple(p) for p in np.argwhere(component)}
    degree = ndimage.convolve(component.astype(np.uint8), _NEIGHBOURS.astype(np.uint8), mode="constant") - 1
    ends = [tuple(p) for p in np.argwhere(component & (degree == 1))]
    current = min(ends) if ends else min(pixels)
    path = [current]
    pixels.discard(current)
    while pixels:
        r, c = current
        # Prefer 4-connected steps so that diagonal shortcuts do not skip a pixel.
        options = [(r + dr, c + dc) for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1))]
        step = next((p for p in options if p in pixels), None)
        if step is None:
            break
        path.append(step)
        pixels.discard(step)
        current = step
    return np.array(path, dtype=np.float64)


def segments_from_mask(
    vein_mask: np.ndarray,
    image: np.ndarray,
    vesselness: np.ndarray | None = None,
    background_px: int = 6,
    min_length_px: float = 10.0,
) -> list[VeinSegment]:
    """Split a vein mask into skeleton branches and measure each one for :func:`suitability`.

    ``image`` is the NIR image normalised to [0, 1] (veins dark). Branches are the skeleton with its
    junction pixels removed; each mask pixel belongs to its nearest branch; the background of a branch
    is the ring of non-vein pixels within ``background_px`` of its vein pixels. ``vesselness`` defaults to
    :func:`multiscale_vesselness`. Centrelines are in px, (x, y).
    """
    mask = np.asarray(vein_mask, bool)
    img = np.asarray(image, np.float64)
    if mask.shape != img.shape or mask.ndim != 2:
        raise ValueError(f"vein_mask and image must be 2D arrays of one shape, got {mask.shape} and {img.shape}")
    if np.any((img < 0) | (img > 1)):
        raise ValueError("image must be normalised to [0, 1]")
    if vesselness is None:
        vesselness = multiscale_vesselness(img)
    vesselness = np.clip(np.asarray(vesselness, np.float64), 0.0, 1.0)

    skeleton = skeletonize(mask)
    degree = ndimage.convolve(skeleton.astype(np.uint8), _NEIGHBOURS.astype(np.uint8), mode="constant") - 1
    branches, count = ndimage.label(skeleton & (degree <= 2), structure=_NEIGHBOURS)
    if count == 0:
        return []
    radius = ndimage.distance_transform_edt(mask)
    # Each pixel takes the label of its nearest branch pixel.
    _, (near_r, near_c) = ndimage.distance_transform_edt(branches == 0, return_indices=True)
    owner = branches[near_r, near_c]
    ring = ndimage.binary_dilation(mask, iterations=background_px) & ~mask

    segments = []
    for label in range(1, count + 1):
        path = _trace(branches == label)
        if len(path) < 2:
            continue
        rows, cols = path[:, 0].astype(int), path[:, 1].astype(int)
        centreline = path[:, ::-1]
        if np.sum(np.linalg.norm(np.diff(centreline, axis=0), axis=1)) < min_length_px:
            continue
        vein_mean = float(img[mask & (owner == label)].mean())
        background = img[ring & (owner == label)]
        if background.size == 0:
            continue
        background_mean = float(background.mean())
        contrast = abs(vein_mean - background_mean) / (vein_mean + background_mean)
        segments.append(
            VeinSegment(centreline, radius[rows, cols], img[rows, cols], vesselness[rows, cols], contrast)
        )
    return segments

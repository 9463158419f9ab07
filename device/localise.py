"""Scan → veins → cannulation site → 3D: the vision half of the procedure (Chen et al. 2013).

1. The averaged left and right frames are normalised to [0, 1]; the skin is what is brighter than
   a fraction of the bright level (the table beneath the arm is dark).
2. Veins are segmented in the left image by a `detectors` method (default paper 2's chain) and
   split into skeleton branches; every skeleton point gets the suitability Ψ of paper 2, eq. (3)
   (`detectors.geometry.suitability`).
3. Candidates are tried in decreasing Ψ: the vein centre is refined across the vein (sub-pixel
   minimum of the smoothed, detrended profile), its right-image match is found by normalised
   cross-correlation along the epipolar line and triangulated: that is the skin point S over the
   vein. The vein direction comes from matched points along the skeleton, the skin normal from a
   plane fitted to matched points around S. Diffuse NIR images show a vein's shadow on the skin,
   not its depth, so the vein axis is put `vein_depth_prior_mm` below S along the normal.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

import detectors
from detectors.geometry import segments_from_mask, suitability

from .stereo_geometry import StereoGeometry

__all__ = ["Scan", "SiteEstimate", "normalise_frames", "scan_veins", "localise_site", "skin_mask"]

#: Fraction of the bright level (99th percentile) above which a pixel is skin.
SKIN_FRACTION = 0.45
#: Gaussian smoothing (px) of the images used for sub-pixel vein centres and matching.
SMOOTH_PX = 1.5


@dataclass
class Scan:
    """Normalised left/right images, the skin mask and vein map of the left image, its skeleton
    segments and each point's Ψ."""

    left: np.ndarray
    right: np.ndarray
    skin: np.ndarray
    veins: np.ndarray
    segments: list
    scores: list


@dataclass(frozen=True)
class SiteEstimate:
    """A localised cannulation site (device frame, mm; pixels (x, y) in the ROI images)."""

    left_px: np.ndarray
    right_px: np.ndarray
    surface_mm: np.ndarray
    tangent: np.ndarray
    normal: np.ndarray
    axis_mm: np.ndarray
    psi: float
    segment: int
    match_score: float


def normalise_frames(images_dn: list[np.ndarray], offset_dn: float = 0.0) -> np.ndarray:
    """The mean of frames (DN) scaled to [0, 1] by the 99.5th percentile."""
    mean = np.mean([np.asarray(im, np.float64) for im in images_dn], axis=0) - offset_dn
    top = np.percentile(mean, 99.5)
    return np.clip(mean / top, 0.0, 1.0) if top > 0 else np.zeros_like(mean)


def skin_mask(image: np.ndarray, erode_px: int = 3) -> np.ndarray:
    """Pixels of the limb: brighter than `SKIN_FRACTION` of the 99th percentile, eroded."""
    mask = image > SKIN_FRACTION * np.percentile(image, 99.0)
    return ndimage.binary_erosion(mask, iterations=erode_px) if erode_px else mask


def scan_veins(left: np.ndarray, right: np.ndarray, detector: str, min_length_px: float = 15.0) -> Scan:
    """Segment the veins of the left image and score every skeleton point (Ψ)."""
    skin = skin_mask(left)
    vein_map = detectors.get(detector)(left.astype(np.float32), skin)
    segments = segments_from_mask(vein_map.mask, left, min_length_px=min_length_px)
    scores = suitability(segments) if segments else []
    return Scan(left, right, skin, vein_map.mask, segments, scores)


def _refine_across(image: np.ndarray, point: np.ndarray, normal: np.ndarray, half_px: float = 10.0) -> np.ndarray | None:
    """Sub-pixel position of the vein's shadow minimum across the vein (detrended profile)."""
    offsets = np.arange(-half_px, half_px + 1e-9, 0.5)
    pts = (point + offsets[:, None] * normal).astype(np.float32)
    profile = cv2.remap(image.astype(np.float32), pts[None, :, 0], pts[None, :, 1], cv2.INTER_LINEAR).ravel()
    trend = np.polyval(np.polyfit(offsets, profile, 1), offsets)
    rest = profile - trend
    centre = slice(len(offsets) // 4, 3 * len(offsets) // 4)
    k = centre.start + int(np.argmin(rest[centre]))
    a, b, c = rest[k - 1], rest[k], rest[k + 1]
    denom = a - 2 * b + c
    if denom <= 0:
        return None
    shift = np.clip(0.5 * (a - c) / denom, -0.5, 0.5) * 0.5
    return point + (offsets[k] + shift) * normal


def _local_direction(centreline: np.ndarray, index: int, half_span: int = 8) -> np.ndarray:
    lo, hi = max(index - half_span, 0), min(index + half_span + 1, len(centreline))
    pts = centreline[lo:hi].astype(np.float32)
    vx, vy, _, _ = cv2.fitLine(pts, cv2.DIST_L2, 0, 0.01, 0.01).ravel()
    return np.array([vx, vy], float)


def _plane_normal(points: np.ndarray) -> np.ndarray:
    centred = points - points.mean(axis=0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
    return normal if normal[2] > 0 else -normal


class _Matcher:
    """Left → right correspondences by NCC along epipolar lines, seeded by the plane z = z_guess."""

    def __init__(self, geometry: StereoGeometry, left: np.ndarray, right: np.ndarray, z_guess_mm: float) -> None:
        self.geometry = geometry
        self.left = ndimage.gaussian_filter(left, SMOOTH_PX)
        self.right = ndimage.gaussian_filter(right, SMOOTH_PX)
        self.z_guess = z_guess_mm
        r, t = geometry.poses[0]
        self._k_inv = np.linalg.inv(geometry.matrices[0])
        self._r, self._t = r, t

    def guess(self, left_px: np.ndarray, z_mm: float | None = None) -> np.ndarray:
        """Right pixel of the point on the left ray at device height z (default the guess plane)."""
        z = self.z_guess if z_mm is None else z_mm
        ray_cam = self._k_inv @ np.r_[self.geometry.undistort(left_px, 0)[0], 1.0]
        ray = self._r.T @ ray_cam
        centre = self.geometry.centres[0]
        point = centre + (z - centre[2]) / ray[2] * ray
        return self.geometry.project(point, 1)[0]

    def point(self, left_px: np.ndarray, z_mm: float | None = None, search_px: float = 12.0,
              min_score: float = 0.8) -> tuple[np.ndarray, np.ndarray, float] | None:
        """(device point mm, right px, score) for a left pixel, or None when no good match."""
        match = self.geometry.match_along_epipolar(self.left, self.right, left_px, self.guess(left_px, z_mm),
                                                   search_px=search_px)
        if match is None or match[1] < min_score:
            return None
        right_px, score = match
        return self.geometry.triangulate(left_px[None], right_px[None])[0], right_px, score


def localise_site(scan: Scan, geometry: StereoGeometry, depth_prior_mm: float, border_px: int,
                  z_guess_mm: float = 0.0, max_candidates: int = 40, accept=None) -> tuple[SiteEstimate | None, list[str]]:
    """The best-Ψ site that localises in 3D (and that `accept(site)` approves, e.g. reachability),
    and the reasons candidates were skipped."""
    height, width = scan.left.shape
    matcher = _Matcher(geometry, scan.left, scan.right, z_guess_mm)
    smooth = matcher.left
    ranked = sorted(((float(psi), s, p) for s, scores in enumerate(scan.scores) for p, psi in enumerate(scores)),
                    reverse=True)
    skipped: list[str] = []
    tried: list[np.ndarray] = []
    for psi, s, p in ranked:
        if len(tried) >= max_candidates:
            break
        segment = scan.segments[s]
        px = segment.centreline[p]
        if not (border_px <= px[0] < width - border_px and border_px <= px[1] < height - border_px):
            continue
        if any(np.linalg.norm(px - q) < 6.0 for q in tried):
            continue
        tried.append(px)
        along = _local_direction(segment.centreline, p)
        across = np.array([-along[1], along[0]])
        centre = _refine_across(smooth, px, across)
        if centre is None:
            skipped.append(f"Ψ {psi:.3f} at {px.round(1).tolist()}: no clear vein minimum across the vein")
            continue
        hit = matcher.point(centre)
        if hit is None:
            skipped.append(f"Ψ {psi:.3f} at {px.round(1).tolist()}: no stereo match along the epipolar line")
            continue
        surface, right_px, score = hit
        ahead = [matcher.point(centre + k * along, surface[2]) for k in (-10.0, -5.0, 5.0, 10.0)]
        line = [h[0] for h in ahead if h is not None] + [surface]
        if len(line) < 3:
            skipped.append(f"Ψ {psi:.3f} at {px.round(1).tolist()}: too few matches along the vein")
            continue
        pts = np.asarray(line)
        tangent = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)[2][0]
        tangent = tangent if tangent[1] >= 0 else -tangent
        grid = [centre + a * along + b * across for a in (-12.0, 0.0, 12.0) for b in (-12.0, -6.0, 0.0, 6.0, 12.0)]
        patch = [matcher.point(g, surface[2]) for g in grid]
        patch_pts = np.asarray([h[0] for h in patch if h is not None])
        if len(patch_pts) < 8:
            skipped.append(f"Ψ {psi:.3f} at {px.round(1).tolist()}: too few surface matches for the skin normal")
            continue
        normal = _plane_normal(patch_pts)
        site = SiteEstimate(centre, right_px, surface, tangent, normal, surface - depth_prior_mm * normal, psi, s, score)
        if accept is not None:
            verdict = accept(site)
            if verdict:
                skipped.append(f"Ψ {psi:.3f} at {px.round(1).tolist()}: {verdict}")
                continue
        return site, skipped
    return None, skipped

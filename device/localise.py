"""Scan → veins → cannulation site → 3D: the vision half of the procedure (Chen et al. 2013).

1. The averaged left and right frames are normalised to [0, 1]; the skin is what is brighter than
   a fraction of the bright level (the table beneath the arm is dark).
2. Veins are segmented in the left image by a `detectors` method (default paper 2's chain) and
   split into skeleton branches; every skeleton point gets the suitability Ψ of paper 2, eq. (3)
   (`detectors.geometry.suitability`).
3. Vein centres are refined across the vein (a shadow model fitted to the whole smoothed
   profile); each one's right-image match is the shadow found along its epipolar line, and the pair
   is triangulated: a skin point over the vein. (The rendered skin has no texture, so vein shadows
   are the only features passive stereo can match; the shading ramp biases window correlation by
   the view-dependent Fresnel exit factor. The shallow shadows' matches scatter by ~1 px, ~1.3 mm
   in depth, so they fit the limb and confirm the site but do not place it.)
4. The limb is a circular cylinder lying in the arm rest (along device y, its bottom at the rest
   height, its axis near the rest's centre line); a robust fit of its radius to all triangulated
   vein points gives the limb. The skin point over the vein is where the left camera's ray through
   the smoothed vein centre meets it, the vein direction the same 10 px either side, the normal the
   limb's. Diffuse NIR images show a vein's shadow on the skin, not its depth, so the vein axis is
   put `vein_depth_prior_mm` below the skin point along that normal.
Candidates are tried in decreasing Ψ until one localises and `accept` (reachability) approves it.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage
from scipy.optimize import least_squares

import detectors
from detectors.geometry import segments_from_mask, suitability

from .stereo_geometry import StereoGeometry

__all__ = ["Limb", "Scan", "SiteEstimate", "fit_limb", "localise_site", "normalise_frames", "scan_veins", "skin_mask",
           "vein_surface_points"]

#: Fraction of the bright level (99th percentile) above which a pixel is skin.
SKIN_FRACTION = 0.3
#: Erosion (px) of the skin mask away from the limb's silhouette.
SKIN_ERODE_PX = 10
#: Candidate sites tried per skeleton branch (so one branch cannot use up every try). Sixteen, not
#: four: on renders without Monte Carlo texture (the kernel estimator) a branch's best-Ψ points
#: cluster mid-window, where the needle at the standoff does not fit; more reach along the branch
#: (with ten, 19 of the 20 fault-free seeds of tests/device/test_procedure.py found a site).
CANDIDATES_PER_SEGMENT = 16
#: Gaussian smoothing (px) of the images used for sub-pixel vein centres and matching.
SMOOTH_PX = 1.5
#: Spacing (px) of the vein points triangulated for the limb and vein-curve fits.
POINT_STEP_PX = 3
#: Scale (mm) of the robust losses of the limb and vein fits: points farther off count less.
LIMB_LOSS_MM = 0.5
#: Width (Gaussian sigma, px) of the shadow model the vein centres are fitted with.
DIP_WIDTH_PX = 4.0
#: Shortest skeleton branch (px) whose points are triangulated (shorter ones are mostly noise).
MIN_SEGMENT_PX = 20.0
#: Fewest refined centres a branch needs for its smooth centreline (and vein points for the limb).
MIN_CURVE_POINTS = 6
#: Largest distance (mm) between the limb-ray skin point and the right image's match that still
#: confirms the vein (the per-point match scatter is ~1 px, ~1.3 mm in depth).
STEREO_CHECK_MM = 3.0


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
class Limb:
    """A cylinder (device frame, mm): a point on its axis, the unit axis direction, the radius."""

    axis_point: np.ndarray
    axis: np.ndarray
    radius_mm: float

    def intersect(self, origin: np.ndarray, direction: np.ndarray) -> np.ndarray | None:
        """Where the ray origin + t·direction first meets the cylinder (None if it misses)."""
        o = np.asarray(origin, float) - self.axis_point
        d = np.asarray(direction, float)
        op, dp = o - (o @ self.axis) * self.axis, d - (d @ self.axis) * self.axis
        a, b, c = dp @ dp, 2 * op @ dp, op @ op - self.radius_mm**2
        disc = b * b - 4 * a * c
        if a == 0 or disc < 0:
            return None
        t = (-b - np.sqrt(disc)) / (2 * a)
        return None if t <= 0 else np.asarray(origin, float) + t * d

    def normal_at(self, point: np.ndarray) -> np.ndarray:
        """Outward unit normal of the cylinder through `point`."""
        rel = np.asarray(point, float) - self.axis_point
        radial = rel - (rel @ self.axis) * self.axis
        return radial / np.linalg.norm(radial)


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
    limb: Limb


def normalise_frames(images_dn: list[np.ndarray]) -> np.ndarray:
    """The mean of frames (DN) scaled to [0, 1] by the 99.5th percentile."""
    mean = np.mean([np.asarray(im, np.float64) for im in images_dn], axis=0)
    top = np.percentile(mean, 99.5)
    return np.clip(mean / top, 0.0, 1.0) if top > 0 else np.zeros_like(mean)


def skin_mask(image: np.ndarray, erode_px: int = SKIN_ERODE_PX) -> np.ndarray:
    """Pixels of the limb: brighter than `SKIN_FRACTION` of the 99th percentile, eroded (the
    shading next to the limb's silhouette looks like a vein to curvature filters)."""
    mask = image > SKIN_FRACTION * np.percentile(image, 99.0)
    return ndimage.binary_erosion(mask, iterations=erode_px) if erode_px else mask


def scan_veins(left: np.ndarray, right: np.ndarray, detector: str, detector_params: dict | None = None,
               min_length_px: float = 15.0) -> Scan:
    """Segment the veins of the left image and score every skeleton point (Ψ; its vesselness term
    is the method's own response scaled to [0, 1], else the multi-scale Frangi vesselness)."""
    skin = skin_mask(left)
    vein_map = detectors.get(detector, **(detector_params or {}))(left.astype(np.float32), skin)
    vesselness = None
    if vein_map.score is not None and float(vein_map.score.max()) > 0:  # the method's own response, in [0, 1]
        vesselness = np.clip(vein_map.score / float(vein_map.score.max()), 0.0, 1.0)
    segments = segments_from_mask(vein_map.mask, left, vesselness=vesselness, min_length_px=min_length_px)
    scores = suitability(segments) if segments else []
    return Scan(left, right, skin, vein_map.mask, segments, scores)


def _dip(image: np.ndarray, points: np.ndarray, offsets: np.ndarray, min_depth: float) -> float | None:
    """Centre (offset) of the vein shadow in the profile sampled at `points`, by least squares over
    the whole profile: for each trial centre c (0.25 px grid) the model quadratic background − A·g(o − c),
    g a Gaussian of width `DIP_WIDTH_PX`, is linear in its four coefficients; the centre with the
    smallest residual (parabola-refined) wins. Every sample counts, so it is far more precise than
    the minimum of a wide, shallow dip. None unless A > `min_depth` × the residual scatter and the
    centre lies inside the profile."""
    pts = points.astype(np.float32)
    profile = cv2.remap(image.astype(np.float32), pts[None, :, 0], pts[None, :, 1], cv2.INTER_LINEAR).ravel()
    profile = profile.astype(np.float64)
    margin = (offsets[-1] - offsets[0]) / 6
    centres = np.arange(offsets[0] + margin, offsets[-1] - margin + 1e-9, 0.25)
    o = offsets[None, :]
    design = np.stack([np.ones((len(centres), len(offsets))), np.broadcast_to(o, (len(centres), len(offsets))),
                       np.broadcast_to(o**2, (len(centres), len(offsets))),
                       -np.exp(-0.5 * ((o - centres[:, None]) / DIP_WIDTH_PX) ** 2)], axis=-1)
    normal = np.einsum("cnk,cnl->ckl", design, design)
    rhs = np.einsum("cnk,n->ck", design, profile)
    coefficients = np.linalg.solve(normal, rhs[..., None])[..., 0]
    residual = ((np.einsum("cnk,ck->cn", design, coefficients) - profile) ** 2).sum(axis=1)
    k = int(np.argmin(residual))
    depth = coefficients[k, 3]
    scatter = np.sqrt(residual[k] / (len(offsets) - 4)) + 1e-12
    if depth < min_depth * scatter or k == 0 or k == len(centres) - 1:
        return None
    a, b, c = residual[k - 1], residual[k], residual[k + 1]
    denom = a - 2 * b + c
    shift = 0.0 if denom <= 0 else float(np.clip(0.5 * (a - c) / denom, -0.5, 0.5))
    return float(centres[k] + shift * (centres[1] - centres[0]))


class _Matcher:
    """Vein-shadow correspondences between the smoothed left and right images."""

    def __init__(self, geometry: StereoGeometry, left: np.ndarray, right: np.ndarray, z_guess_mm: float) -> None:
        self.geometry = geometry
        self.left = ndimage.gaussian_filter(left, SMOOTH_PX)
        self.right = ndimage.gaussian_filter(right, SMOOTH_PX)
        self.z_guess = z_guess_mm
        self._k_inv = np.linalg.inv(geometry.matrices[0])

    def refine(self, left_px: np.ndarray, across: np.ndarray, half_px: float = 12.0) -> np.ndarray | None:
        """The vein's sub-pixel centre across the vein in the left image."""
        offsets = np.arange(-half_px, half_px + 1e-9, 0.5)
        shift = _dip(self.left, left_px + offsets[:, None] * across, offsets, min_depth=3.0)
        return None if shift is None else left_px + shift * across

    def guess(self, left_px: np.ndarray, z_mm: float | None = None) -> np.ndarray:
        """Right pixel of the point on the left pixel's ray at device height z (default the guess plane)."""
        z = self.z_guess if z_mm is None else z_mm
        rotation, _ = self.geometry.poses[0]
        ray = rotation.T @ (self._k_inv @ np.r_[self.geometry.undistort(left_px, 0)[0], 1.0])
        centre = self.geometry.centres[0]
        return self.geometry.project(centre + (z - centre[2]) / ray[2] * ray, 1)[0]

    def match(self, left_px: np.ndarray, z_mm: float | None = None,
              search_px: float = 15.0) -> tuple[np.ndarray, np.ndarray] | None:
        """(device point mm, right px) of the vein shadow at a left vein centre: the minimum of the
        right image along the epipolar line near the guess."""
        line = self.geometry.epipolar_line(left_px)
        along = np.array([line[1], -line[0]])
        foot = self.geometry.undistort(self.guess(left_px, z_mm), 1)[0]
        foot = foot - (line[:2] @ foot + line[2]) * line[:2]
        offsets = np.arange(-search_px, search_px + 1e-9, 0.5)
        shift = _dip(self.right, self.geometry.distort(foot + offsets[:, None] * along, 1), offsets, min_depth=3.0)
        if shift is None:
            return None
        right_px = self.geometry.distort(foot + shift * along, 1)[0]
        return self.geometry.triangulate(left_px[None], right_px[None])[0], right_px


def _local_direction(centreline: np.ndarray, index: int, half_span: int = 8) -> np.ndarray:
    lo, hi = max(index - half_span, 0), min(index + half_span + 1, len(centreline))
    vx, vy, _, _ = cv2.fitLine(centreline[lo:hi].astype(np.float32), cv2.DIST_L2, 0, 0.01, 0.01).ravel()
    return np.array([vx, vy], float)


def vein_surface_points(scan: Scan, matcher: _Matcher) -> dict[int, np.ndarray]:
    """Triangulated skin points over each vein segment (index → N×3 mm; segments without any left
    out), from centreline samples every `POINT_STEP_PX` px whose shadow is found in both images."""
    found: dict[int, np.ndarray] = {}
    for index, segment in enumerate(scan.segments):
        if segment.length < MIN_SEGMENT_PX:
            continue
        line = segment.centreline
        points = []
        for i in range(0, len(line), POINT_STEP_PX):
            along = _local_direction(line, i)
            centre = matcher.refine(line[i], np.array([-along[1], along[0]]))
            hit = None if centre is None else matcher.match(centre)
            if hit is not None:
                points.append(hit[0])
        if points:
            found[index] = np.asarray(points)
    return found


def _smooth_centreline(matcher: "_Matcher", centreline: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The segment's vein centre in the left image, refined across the vein every `POINT_STEP_PX`
    px and fitted robustly (soft-L1, 0.5 px) by a quadratic of the across-coordinate against the
    along-coordinate: (origin px, 3 coefficients) in the segment's principal frame, or None."""
    refined = []
    for i in range(0, len(centreline), POINT_STEP_PX):
        along = _local_direction(centreline, i)
        centre = matcher.refine(centreline[i], np.array([-along[1], along[0]]))
        if centre is not None:
            refined.append(centre)
    if len(refined) < MIN_CURVE_POINTS:
        return None
    pts = np.asarray(refined)
    origin = pts.mean(axis=0)
    axis = np.linalg.svd(pts - origin, full_matrices=False)[2][0]
    normal = np.array([-axis[1], axis[0]])
    a, b = (pts - origin) @ axis, (pts - origin) @ normal
    fit = least_squares(lambda c: np.polyval(c, a) - b, np.polyfit(a, b, 2), loss="soft_l1", f_scale=0.5)
    frame = np.stack([origin, axis, normal])
    return frame, fit.x


def _curve_point(frame: np.ndarray, coefficients: np.ndarray, px: np.ndarray) -> np.ndarray:
    """The smoothed centreline point at the along-coordinate of pixel `px`."""
    origin, axis, normal = frame
    a = float((px - origin) @ axis)
    return origin + a * axis + float(np.polyval(coefficients, a)) * normal


def fit_limb(points: np.ndarray, rest_z_mm: float, radius_prior_mm: float, rest_x_mm: float = 0.0,
             radius_scale_mm: float = 20.0, rest_x_scale_mm: float = 1.0) -> Limb:
    """A cylinder along the arm rest (device y), lying on z = `rest_z_mm`, through the points
    (robust least squares), with priors that hold against all the points together: radius
    `radius_prior_mm` ± `radius_scale_mm` (weak) and axis over the rest's centre line x =
    `rest_x_mm` ± `rest_x_scale_mm` (the sleeve centres the arm; with one vein it decides)."""
    if len(points) < 3:
        raise ValueError(f"points: the limb fit needs at least 3 vein points, got {len(points)}")
    axis = np.array([0.0, 1.0, 0.0])
    across = np.cross([0.0, 0.0, 1.0], axis)  # horizontal, perpendicular to the axis
    u, w = points @ across, points[:, 2]

    rest_u = float(np.array([rest_x_mm, 0.0, 0.0]) @ across)

    def residuals(p: np.ndarray) -> np.ndarray:
        centre_u, radius = p
        centre_w = rest_z_mm + radius
        ring = np.hypot(u - centre_u, w - centre_w) - radius
        weight = LIMB_LOSS_MM * np.sqrt(len(u))
        return np.r_[ring, weight * (radius - radius_prior_mm) / radius_scale_mm,
                     weight * (centre_u - rest_u) / rest_x_scale_mm]

    start = np.array([rest_u, radius_prior_mm])
    fit = least_squares(residuals, start, loss="soft_l1", f_scale=LIMB_LOSS_MM)
    centre_u, radius = fit.x
    return Limb(centre_u * across + np.array([0.0, 0.0, rest_z_mm + radius]), axis, float(radius))


def localise_site(scan: Scan, geometry: StereoGeometry, depth_prior_mm: float, border_px: int, rest_z_mm: float,
                  radius_prior_mm: float, rest_x_mm: float = 0.0, z_guess_mm: float = 0.0, max_candidates: int = 40,
                  accept=None) -> tuple[SiteEstimate | None, list[str]]:
    """The best-Ψ site that localises in 3D and that `accept(site)` approves (it returns None, or
    why not), and the reasons candidates were skipped.

    The skin point is where the left camera's ray through the vein's smoothed centre meets the
    fitted limb; its direction comes from the same construction 10 px either side. (Per-point
    stereo matches of the shallow shadows scatter by ~1 px, so they only fit the limb.)"""
    height, width = scan.left.shape
    matcher = _Matcher(geometry, scan.left, scan.right, z_guess_mm)
    per_segment = vein_surface_points(scan, matcher)
    if sum(len(p) for p in per_segment.values()) < MIN_CURVE_POINTS:
        return None, ["too few vein points could be triangulated in both images to fit the limb"]
    limb = fit_limb(np.concatenate(list(per_segment.values())), rest_z_mm, radius_prior_mm, rest_x_mm)
    rotation, _ = geometry.poses[0]
    k_inv = np.linalg.inv(geometry.matrices[0])

    def on_limb(px: np.ndarray) -> np.ndarray | None:
        ray = rotation.T @ (k_inv @ np.r_[geometry.undistort(px, 0)[0], 1.0])
        return limb.intersect(geometry.centres[0], ray / np.linalg.norm(ray))

    ranked = sorted(((float(psi), s, p) for s, scores in enumerate(scan.scores) for p, psi in enumerate(scores)),
                    reverse=True)
    smoothed: dict[int, tuple | None] = {}
    skipped: list[str] = []
    tried: list[np.ndarray] = []
    per_branch: dict[int, int] = {}
    for psi, s, p in ranked:
        if len(tried) >= max_candidates:
            break
        px = scan.segments[s].centreline[p]
        if not (border_px <= px[0] < width - border_px and border_px <= px[1] < height - border_px):
            continue
        if per_branch.get(s, 0) >= CANDIDATES_PER_SEGMENT or any(np.linalg.norm(px - q) < 6.0 for q in tried):
            continue
        tried.append(px)
        per_branch[s] = per_branch.get(s, 0) + 1
        where = f"Ψ {psi:.3f} at {px.round(1).tolist()}"
        if s not in smoothed:
            smoothed[s] = _smooth_centreline(matcher, scan.segments[s].centreline)
        if smoothed[s] is None:
            skipped.append(f"{where}: too few clear vein centres along this branch")
            continue
        frame, coefficients = smoothed[s]
        centre = _curve_point(frame, coefficients, px)
        ends = [on_limb(_curve_point(frame, coefficients, centre + k * frame[1])) for k in (-10.0, 10.0)]
        surface = on_limb(centre)
        if surface is None or any(e is None for e in ends):
            skipped.append(f"{where}: the camera ray misses the fitted limb")
            continue
        hit = matcher.match(centre, surface[2])
        if hit is None or np.linalg.norm(hit[0] - surface) > STEREO_CHECK_MM:
            skipped.append(f"{where}: the right image does not confirm the vein there")
            continue
        tangent = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
        tangent = tangent if tangent[1] >= 0 else -tangent
        normal = limb.normal_at(surface)
        site = SiteEstimate(centre, geometry.project(surface, 1)[0], surface, tangent, normal,
                            surface - depth_prior_mm * normal, psi, s, limb)
        if accept is not None:
            verdict = accept(site)
            if verdict:
                skipped.append(f"{where}: {verdict}")
                continue
        return site, skipped
    return None, skipped

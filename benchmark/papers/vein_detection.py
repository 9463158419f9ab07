"""Paper 2's "vein detected" and "path length of detected veins", scored in 1 cm steps along each
vein's true centreline, two ways.

Chen et al. 2013 counted, per subject, which of the basilic, cephalic and median cubital veins were
segmented, and the path length of the segmented veins normalised by the forearm length (the
phlebotomist marked veins in 1 cm steps).

**Segmented** (`segmented_path_mm`, the paper's way): the paper's own segmentation chain
(`detectors` `chen2013`) runs on the exposed frame; a 1 cm segment of a vein is segmented when at
least `min_fraction` of its visible centreline samples lie within `tolerance_mm` of the chain's
centreline. The same scoring on the frame of the vein-free twin (same sensor noise) gives the
chance level: what the chain "finds" on those lines when no vein is there.

**Observer** (`score_veins`): a known-location observer decided from two rendered quantities per
vein:

- its *shadow* δ = 1 − Σ R / Σ T over the pixels whose ray meets the vein (`render.truth` vein ids)
  inside the scoring ROI, R and T the renders with and without veins from the same kernel tables
  (`twin_render`), with its Monte Carlo standard error from the spread over the tables' batches;
- per 1 cm segment of its centreline, the sensor's temporal noise at the device's full resolution:
  the segment's vein area (length × diameter) holds N = area / footprint² device pixels with the
  segment's mean signal e photo-electrons each (from the exposed frame), σ² = e + dark + read² +
  (PRNU e)², and the vein-minus-skin difference has a standard error SE = σ / e · sqrt(2 / N).

A segment is *detected* when δ − `mc_sigmas` × SE_MC ≥ max(`min_contrast`, `rose_k` × SE): the
rendered shadow is, beyond its Monte Carlo error, above both a clutter-limited contrast threshold
(ASSUMPTION, default 2 %: skin texture and shading, absent from our smooth renders, hide fainter
veins) and the Rose criterion on the photon budget. The *detected path* is the 3-D length of the
detected segments; a vein is detected when it is > 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scipy import ndimage

from render.sensors import EmvaParameters
from render.truth import CameraTruth, calibration, project_points
from scenes import Camera, Scene

__all__ = ["DetectionRule", "SegmentationRule", "VeinScore", "resample_polyline", "vein_shadow", "segment_noise",
           "score_veins", "segmented_path_mm"]


@dataclass(frozen=True)
class DetectionRule:
    """Parameters of the observer (module docstring): mm along the vein, contrasts as fractions."""

    step_mm: float = 1.0
    segment_mm: float = 10.0
    min_contrast: float = 0.02
    rose_k: float = 5.0
    mc_sigmas: float = 1.0

    def __post_init__(self) -> None:
        if not 0 < self.step_mm <= self.segment_mm <= 100:
            raise ValueError(f"step_mm, segment_mm: need 0 < step_mm <= segment_mm <= 100 mm, "
                             f"got {self.step_mm}, {self.segment_mm}")
        if not 0 <= self.min_contrast < 1:
            raise ValueError(f"min_contrast: must be in [0, 1), got {self.min_contrast}")
        if not 0 <= self.rose_k <= 20:
            raise ValueError(f"rose_k: must be in [0, 20], got {self.rose_k}")
        if not 0 <= self.mc_sigmas <= 10:
            raise ValueError(f"mc_sigmas: must be in [0, 10], got {self.mc_sigmas}")


@dataclass(frozen=True)
class SegmentationRule:
    """When a 1 cm segment counts as segmented (module docstring): mm on the skin, a fraction."""

    tolerance_mm: float = 3.0
    min_fraction: float = 0.5

    def __post_init__(self) -> None:
        if not 0 < self.tolerance_mm <= 50:
            raise ValueError(f"tolerance_mm: must be in (0, 50] mm, got {self.tolerance_mm}")
        if not 0 < self.min_fraction <= 1:
            raise ValueError(f"min_fraction: must be in (0, 1], got {self.min_fraction}")


@dataclass(frozen=True)
class VeinScore:
    """One vein: visible and detected path (mm), shadow δ and its Monte Carlo SE, and the smallest
    contrast the observer could detect on the best-lit visible segment."""

    name: str
    visible_mm: float
    detected_mm: float
    shadow: float
    shadow_se: float
    threshold: float

    def record(self) -> dict[str, float]:
        return {"visible_mm": self.visible_mm, "detected_mm": self.detected_mm, "shadow": self.shadow,
                "shadow_se": self.shadow_se, "threshold": self.threshold}


def resample_polyline(points_mm: np.ndarray, step_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Points at most `step_mm` apart along a polyline (N×3 mm) and the 3-D length each stands for (mm)."""
    pts = np.asarray(points_mm, float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
        raise ValueError(f"points_mm: must be (N >= 2, 3) mm, got shape {pts.shape}")
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    count = max(2, int(np.ceil(along[-1] / step_mm)) + 1)
    s = np.linspace(0.0, along[-1], count)
    samples = np.stack([np.interp(s, along, pts[:, k]) for k in range(3)], axis=1)
    weight = np.full(count, along[-1] / (count - 1))
    weight[[0, -1]] /= 2
    return samples, weight


def vein_shadow(with_veins: np.ndarray, without_veins: np.ndarray, footprint: np.ndarray) -> tuple[float, float]:
    """δ = 1 − Σ R / Σ T over the `footprint` pixels, and its standard error from the spread of δ
    over the render's passes when R and T are (passes, H, W) stacks (their means give δ), else NaN;
    (NaN, NaN) without footprint pixels."""
    r, t = np.asarray(with_veins, float), np.asarray(without_veins, float)
    if r.ndim == 2:
        r, t = r[None], t[None]
    r, t = r[:, footprint], t[:, footprint]
    ok = t.mean(axis=0) > 0
    if not ok.any():
        return float("nan"), float("nan")
    per_pass = 1.0 - r[:, ok].sum(axis=1) / t[:, ok].sum(axis=1)
    se = float(np.std(per_pass, ddof=1) / np.sqrt(len(per_pass))) if len(per_pass) > 1 else float("nan")
    return float(1.0 - r[:, ok].mean(axis=0).sum() / t[:, ok].mean(axis=0).sum()), se


def segment_noise(electrons: np.ndarray, exposure_s: float, emva: EmvaParameters, device_pixels: np.ndarray) -> np.ndarray:
    """Standard error of a vein-minus-skin contrast over `device_pixels` pixels of `electrons`
    photo-electrons each (sensor temporal noise and PRNU; module docstring)."""
    e = np.maximum(np.asarray(electrons, float), 1e-9)
    variance = e + emva.dark_current_at() * exposure_s + emva.read_noise_e**2 + (emva.prnu_fraction * e) ** 2
    return np.sqrt(variance) / e * np.sqrt(2.0 / np.maximum(np.asarray(device_pixels, float), 1e-9))


def score_veins(scene: Scene, camera: Camera, truth: CameraTruth, with_veins: np.ndarray, without_veins: np.ndarray,
                electrons: np.ndarray, exposure_s: float, emva: EmvaParameters, roi: np.ndarray,
                device_footprint_mm: float, rule: DetectionRule = DetectionRule()) -> list[VeinScore]:
    """The observer for every vein of `scene` seen by `camera` (module docstring). `electrons` is the
    exposed frame's mean photo-electrons (H×W) and `device_footprint_mm` one device pixel on the skin."""
    shape = (camera.height_px, camera.width_px)
    if roi.shape != shape or np.shape(electrons) != shape:
        raise ValueError(f"roi and electrons must be {shape[0]}x{shape[1]} images")
    calib = calibration(camera)
    scores = []
    for index, tube in enumerate(scene.geometry().veins):
        shadow, shadow_se = vein_shadow(with_veins, without_veins, (truth.vein_id == index + 1) & roi)
        uv, weight, visible, segment = _vein_segments(tube.points_mm, calib, roi, rule.step_mm, rule.segment_mm)
        detected_mm, best = 0.0, float("inf")
        for j in np.unique(segment[visible]):
            members = visible & (segment == j)
            length = float(weight[members].sum())
            e = float(np.mean(electrons[uv[members, 1], uv[members, 0]]))
            pixels = length * 2 * tube.radius_mm / device_footprint_mm**2
            threshold = max(rule.min_contrast, rule.rose_k * float(segment_noise(e, exposure_s, emva, pixels)))
            best = min(best, threshold)
            if np.isfinite(shadow) and shadow - rule.mc_sigmas * shadow_se >= threshold:
                detected_mm += length
        scores.append(VeinScore(tube.name, float(weight[visible].sum()), detected_mm, shadow, shadow_se,
                                best if np.isfinite(best) else float("nan")))
    return scores


def _vein_segments(points_mm: np.ndarray, calib: dict, roi: np.ndarray, step_mm: float, segment_mm: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A vein's centreline resampled every `step_mm`: the samples' pixels (N×2, u v), the length
    each stands for (mm), whether the camera sees it inside `roi`, and its `segment_mm` segment."""
    samples, weight = resample_polyline(points_mm, step_mm)
    uv = np.rint(project_points(samples, calib)).astype(int)
    shape = roi.shape
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < shape[1]) & (uv[:, 1] >= 0) & (uv[:, 1] < shape[0])
    visible = np.zeros(len(samples), bool)
    visible[inside] = roi[uv[inside, 1], uv[inside, 0]]
    return uv, weight, visible, (np.cumsum(weight) // segment_mm).astype(int)


def segmented_path_mm(scene: Scene, camera: Camera, centreline: np.ndarray, roi: np.ndarray, mm_per_px: float,
                      rule: SegmentationRule = SegmentationRule(), step_mm: float = 1.0,
                      segment_mm: float = 10.0) -> dict[str, float]:
    """Per vein of `scene`, the length (mm) of its 1 cm segments that the segmentation's
    `centreline` (H×W bool) covers (module docstring); `mm_per_px` is one pixel on the skin."""
    centreline = np.asarray(centreline, bool)
    if centreline.shape != roi.shape:
        raise ValueError(f"centreline: must be a {roi.shape[0]}x{roi.shape[1]} mask, got {centreline.shape}")
    if not mm_per_px > 0:
        raise ValueError(f"mm_per_px: must be > 0 mm, got {mm_per_px}")
    distance_px = ndimage.distance_transform_edt(~centreline) if centreline.any() else np.full(roi.shape, np.inf)
    near = distance_px * mm_per_px <= rule.tolerance_mm
    calib = calibration(camera)
    out = {}
    for tube in scene.geometry().veins:
        uv, weight, visible, segment = _vein_segments(tube.points_mm, calib, roi, step_mm, segment_mm)
        covered = np.zeros(len(weight), bool)
        covered[visible] = near[uv[visible, 1], uv[visible, 0]]
        length = 0.0
        for j in np.unique(segment[visible]):
            members = visible & (segment == j)
            if covered[members].mean() >= rule.min_fraction:
                length += float(weight[members].sum())
        out[tube.name] = length
    return out

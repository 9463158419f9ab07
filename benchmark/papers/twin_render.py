"""Low-noise expected radiance of a scene with veins: a vein-free twin rendered with common random
numbers as a control variate, plus smoothing of the two smooth factors.

Why: a vein 3-5 mm under the skin darkens the diffuse radiance by only a few per cent, while one
camera path at 940 nm has a relative standard deviation of ~0.8, so a frame rendered at the spp a
population study can afford (16) carries ~20 % Monte Carlo noise per pixel at 1.5 mm pixels, far
above a real camera's shot noise (~1.6 % at 4000 e-). Rendering the same scene without veins with
the same seed (`render.image.CameraRenderer` seeds every lane from (seed, pass, lane)) gives the
same paths except those that meet a vein, so the ratio A = R / T (with veins / without) is exactly 1
away from the veins and carries only the vein shadow there (measured: 1.000 ± 0 off the veins,
shadow depth 5-8 % for veins 3 mm deep). The estimate is

    L = G_bg[T] · G_att[A]   inside the skin ROI,      L = R   elsewhere (the table),

with G a Gaussian normalised-convolution smoothing inside the ROI at `background_sigma_mm` for the
vein-free image (its expectation has no structure finer than the limb's shading) and at
`attenuation_sigma_mm` for the vein shadow map. Both scales are in mm on the skin, converted with
the camera's pixel footprint there. The cost: the smoothing widens a vein shadow by its scale (a
few tenths of its width) and T costs ~1/4 of R (no vein tests).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from render.image import CameraRenderer
from render.truth import CameraTruth
from scenes import Camera, Scene

__all__ = ["TwinImage", "without_veins", "pixel_footprint_mm", "smooth_in_roi", "render_twin"]


@dataclass(frozen=True)
class TwinImage:
    """The low-noise radiance (W m⁻² sr⁻¹, H×W) and its parts: the raw renders with and without veins,
    the smoothed vein-free background and vein attenuation (1 = no shadow), and timings."""

    radiance: np.ndarray
    with_veins: np.ndarray
    without_veins: np.ndarray
    background: np.ndarray
    attenuation: np.ndarray
    seconds: float


def without_veins(scene: Scene) -> Scene:
    """The same scene with no vein tubes (the control variate)."""
    data = scene.model_dump()
    data["veins"] = []
    return Scene.from_data(data)


def pixel_footprint_mm(camera: Camera, truth: CameraTruth) -> float:
    """Median size (mm) of one pixel on the skin: camera depth of the skin over the focal length."""
    if not truth.roi.any():
        raise ValueError(f"camera {camera.name!r}: sees no skin, so no pixel footprint on it")
    return float(np.median(truth.surface_depth_mm[truth.roi])) / max(camera.fx, camera.fy)


def smooth_in_roi(image: np.ndarray, roi: np.ndarray, sigma_px: float) -> np.ndarray:
    """Gaussian normalised convolution of `image` over the `roi` pixels (values outside are ignored;
    the result outside the ROI is the input)."""
    if not sigma_px >= 0:
        raise ValueError(f"sigma_px: must be >= 0, got {sigma_px}")
    if sigma_px == 0:
        return np.asarray(image, float).copy()
    weight = roi.astype(float)
    blurred = ndimage.gaussian_filter(np.where(roi, image, 0.0), sigma_px, mode="constant")
    norm = ndimage.gaussian_filter(weight, sigma_px, mode="constant")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(roi, blurred / norm, image)


def render_twin(scene: Scene, camera: Camera, truth: CameraTruth, band_nm: float, spp: int, seed: int,
                background_sigma_mm: float = 4.5, attenuation_sigma_mm: float = 1.5) -> TwinImage:
    """Render `camera` of `scene` at `band_nm` with and without veins (same `seed` and `spp`) and
    combine them as in the module docstring. `truth` is `render.truth.camera_truth(scene, camera)`."""
    for name, value in (("background_sigma_mm", background_sigma_mm), ("attenuation_sigma_mm", attenuation_sigma_mm)):
        if not 0 <= value <= 50:
            raise ValueError(f"{name}: must be in [0, 50] mm, got {value}")
    start = time.perf_counter()
    veins = CameraRenderer(scene, camera).render_band(band_nm, spp=spp, seed=seed).radiance.astype(float)
    bare = without_veins(scene)
    free = CameraRenderer(bare, camera).render_band(band_nm, spp=spp, seed=seed).radiance.astype(float)
    roi = truth.roi & (free > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(roi, veins / np.where(roi, free, 1.0), 1.0)
    mm = pixel_footprint_mm(camera, truth)
    background = smooth_in_roi(free, roi, background_sigma_mm / mm)
    attenuation = smooth_in_roi(ratio, roi, attenuation_sigma_mm / mm)
    radiance = np.where(roi, background * attenuation, veins)
    return TwinImage(radiance, veins, free, background, np.where(roi, attenuation, 1.0), time.perf_counter() - start)

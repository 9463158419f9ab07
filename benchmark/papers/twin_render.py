"""A scene's clean frame and its vein-free twin from one set of kernel tables.

Both papers' frames come from the `kernel` image estimator (`render.kernel_image`): its per-pixel
render noise (~0.1-0.3 %) lies below the cameras' shot noise, so the frames go to the sensor model
and the papers' own detectors as they are. `KernelRenderer.render_twin` also gives the same band
without the veins from the same tables (every shadow profile set to 1), so the ratio of the two is
exactly the tabulated vein shadow: `vein_shadow` measures each vein's darkening δ from it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from render.kernel_image import KernelRenderer
from render.truth import CameraTruth
from scenes import Camera, KernelSettings, Scene

__all__ = ["TwinImage", "pixel_footprint_mm", "render_twin"]


@dataclass(frozen=True)
class TwinImage:
    """The radiance with veins (W m⁻² sr⁻¹, H×W), the same without them, both per table batch
    (batches, H, W; their means are the images), and the render time (s)."""

    with_veins: np.ndarray
    without_veins: np.ndarray
    with_passes: np.ndarray
    without_passes: np.ndarray
    seconds: float

    @property
    def radiance(self) -> np.ndarray:
        """The frame's radiance (with veins)."""
        return self.with_veins


def pixel_footprint_mm(camera: Camera, truth: CameraTruth) -> float:
    """Median size (mm) of one pixel on the skin: camera depth of the skin over the focal length."""
    if not truth.roi.any():
        raise ValueError(f"camera {camera.name!r}: sees no skin, so no pixel footprint on it")
    return float(np.median(truth.surface_depth_mm[truth.roi])) / max(camera.fx, camera.fy)


def render_twin(scene: Scene, camera: Camera, band_nm: float, seed: int,
                settings: KernelSettings | None = None) -> TwinImage:
    """Render `camera` of `scene` at `band_nm` with and without veins from one set of kernel tables
    (`settings`: their budgets, default the scene's `render.kernel`)."""
    start = time.perf_counter()
    veined, free = KernelRenderer(scene, camera, settings=settings).render_twin(band_nm, seed=seed)
    return TwinImage(veined.radiance.astype(float), free.radiance.astype(float), veined.passes, free.passes,
                     time.perf_counter() - start)

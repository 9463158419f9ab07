"""Image estimators by name: every one renders a band of one camera into a `render.image.BandImage`.

* `reference`: the brute-force walk (`render.image.CameraRenderer`): every camera sample starts a
  random walk; unbiased for every interface and scene, and what the others are validated against.
* `kernel`: tables of the skin reused by every pixel (`render.kernel_image.KernelRenderer`), for the
  `fast` interface; its per-pixel noise is ~100× lower at equal time.
"""
from __future__ import annotations

from render.image import CameraRenderer
from render.kernel_image import KernelRenderer

ESTIMATORS: dict[str, type[CameraRenderer]] = {"reference": CameraRenderer, "kernel": KernelRenderer}


def camera_renderer(scene, camera, estimator: str = "reference", **options) -> CameraRenderer:
    """The renderer of `camera` in `scene` with the named estimator; `options` go to its constructor."""
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator: must be one of {sorted(ESTIMATORS)}, got {estimator!r}")
    return ESTIMATORS[estimator](scene, camera, **options)

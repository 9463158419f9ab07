"""Image estimators by name: every one renders a band of one camera into a `render.image.BandImage`.

* `kernel` (the default with the `fast` skin interface): Monte Carlo tables of the skin reused by
  every pixel (`render.kernel_image.KernelRenderer`); per-pixel noise ~100× lower at equal time.
* `reference` (the default with the `exact` interface): the brute-force walk
  (`render.image.CameraRenderer`): every camera sample starts a random walk; unbiased for every
  interface and scene, and what the kernel is validated against (results/kernel_validation.md).

A scene chooses with `render.estimator` (None: by its interface, `render.estimators.estimator_name`).
"""
from __future__ import annotations

from render.image import CameraRenderer
from render.kernel_image import KernelRenderer

ESTIMATORS: dict[str, type[CameraRenderer]] = {"reference": CameraRenderer, "kernel": KernelRenderer}


def estimator_name(scene, estimator: str | None = None, interface: str | None = None) -> str:
    """`estimator`, or the scene's (`render.estimator`), or the default for the interface in use
    (`interface`, else the scene's): `kernel` with `fast`, `reference` with `exact`."""
    name = estimator or scene.render.estimator
    if name is None:
        name = "kernel" if (interface or scene.render.interface) == "fast" else "reference"
    if name not in ESTIMATORS:
        raise ValueError(f"estimator: must be one of {sorted(ESTIMATORS)}, got {name!r}")
    return name


def camera_renderer(scene, camera, estimator: str | None = None, **options) -> CameraRenderer:
    """The renderer of `camera` in `scene` with the named estimator (default: `estimator_name`);
    `options` go to its constructor."""
    return ESTIMATORS[estimator_name(scene, estimator, options.get("interface"))](scene, camera, **options)

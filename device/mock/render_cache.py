"""Rendered radiance of (scene state, camera, bands, samples, seed), computed once and kept.

Rendering takes seconds to minutes per frame, so a mock camera never renders the same thing twice:
results are kept in memory, looked up in the renders shipped with the package (`cache/`, made by
`veinbench device cache`), then in an optional folder, and only rendered (through
`render.estimators.camera_renderer`, by the estimator the device settings name: `kernel` for the
shipped presets, whose table budgets are the scene's `render.kernel`) when none has them. Every entry is keyed by a SHA-256 of what
determines the radiance (the scene's tissue, veins, LEDs and render settings, the optical
coefficients of every region at every band; the camera's pose, intrinsics, distortion and
polariser), the bands (nm), the samples per pixel, the seed and the estimator, so a
changed scene, LED setting, polariser or ROI is a different entry, while an exposure change is not. Radiance is W m⁻² sr⁻¹ for
every LED at its scene intensity (`render.image.BandImage.radiance`).

A time-of-flight camera's render (`TofLighting`) is lit by its own modulated source at the camera
instead of the scene's LEDs, and keeps the radiance-weighted phasor of the optical path length
(`phasor_re`/`phasor_im`, same unit) at the modulation frequency; the source and the frequency are
part of its key, the integration time is not.
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["CachedRender", "RENDER_ENV", "RenderCache", "SHIPPED_CACHE_DIR", "StaleRenderCache", "TofLighting",
           "render_key"]

#: Renders shipped with the package (committed), looked up before rendering.
SHIPPED_CACHE_DIR = Path(__file__).parent / "cache"
#: Image estimators a render may be made with (`render.estimators`).
ESTIMATOR_NAMES = ("kernel", "reference")
#: Environment variable: "0" makes a missing render an error (`StaleRenderCache`).
RENDER_ENV = "VEINBENCH_DEVICE_RENDER"


class StaleRenderCache(RuntimeError):
    """A render is missing and rendering it is not allowed."""


@dataclass(frozen=True)
class CachedRender:
    """Per-band radiance (B×H×W, W m⁻² sr⁻¹) and its Monte Carlo standard error, with the bands (nm);
    for a TOF render also the per-band phasor sums (B×H×W, W m⁻² sr⁻¹), else None."""

    bands_nm: np.ndarray
    radiance: np.ndarray
    stderr: np.ndarray
    metadata: dict[str, Any]
    phasor_re: np.ndarray | None = None
    phasor_im: np.ndarray | None = None


@dataclass(frozen=True)
class TofLighting:
    """A TOF camera's own source, one diode at the camera centre along its optical axis (as
    `render.capture` lights a TOF camera): on-axis radiant intensity (W/sr), half angle (deg) of
    its cos^m beam, and the modulation frequency (Hz) of the phasor."""

    radiant_intensity_w_sr: float
    half_angle_deg: float
    modulation_frequency_hz: float


#: Fields that do not change a camera's rendered radiance: names, the sensor behind the lens (its
#: exposure, sensor file and filter act after rendering), the other cameras, and the render
#: settings passed explicitly.
_SCENE_IGNORED = ("name", "description", "cameras", "stereo_pairs")
_RENDER_IGNORED = ("spp", "seed")
_CAMERA_IGNORED = ("name", "exposure_s", "sensor", "filter")


def render_key(scene, camera, bands_nm, spp: int, seed: int, tof: TofLighting | None = None,
               estimator: str = "reference") -> str:
    """Hex SHA-256 of everything that determines the rendered radiance of `camera` in `scene`,
    including the optical coefficients `materials` gives each region at each band (so a changed
    tissue model is a different entry too), the TOF lighting when given, and the image estimator
    (`render.estimators`; the kernel's table budgets are the scene's `render.kernel`, part of the
    scene's entry)."""
    from render.scene_optics import region_coefficients

    scene_data = {k: v for k, v in scene.model_dump(mode="json").items() if k not in _SCENE_IGNORED}
    scene_data["render"] = {k: v for k, v in scene_data["render"].items() if k not in _RENDER_IGNORED}
    optics = [[np.round(c, 12).tolist() for c in region_coefficients(scene, float(b))] for b in np.atleast_1d(bands_nm)]
    payload = {
        "scene": scene_data,
        "optics": optics,
        "camera": {k: v for k, v in camera.model_dump(mode="json").items() if k not in _CAMERA_IGNORED},
        "bands_nm": [float(b) for b in np.atleast_1d(bands_nm)],
        "spp": int(spp),
        "seed": int(seed),
    }
    if estimator != "reference":  # reference keys stay those of the renders made before estimators had names
        payload["estimator"] = estimator
    if tof is not None:
        payload["tof"] = asdict(tof)
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _band_seeds(seed: int, count: int) -> list[int]:
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(count, np.uint32)]


class RenderCache:
    """Memory → shipped folder → `directory` → render. New renders are written to `directory`
    (atomically) when one is given. With `allow_render` False (default: the environment variable
    `VEINBENCH_DEVICE_RENDER`, "0" forbids) a missing entry raises instead of rendering for minutes:
    the shipped renders are stale and `veinbench device cache PRESET` remakes them."""

    def __init__(self, directory: str | Path | None = None, shipped: str | Path | None = SHIPPED_CACHE_DIR,
                 allow_render: bool | None = None) -> None:
        if allow_render is None:
            allow_render = os.environ.get(RENDER_ENV, "1") != "0"
        self.allow_render = allow_render
        self.directory = None if directory is None else Path(directory)
        self.shipped = None if shipped is None else Path(shipped)
        self._memory: dict[str, CachedRender] = {}
        self.renders = 0  # renders made by this cache (not found anywhere)

    def _path(self, folder: Path | None, key: str) -> Path | None:
        return None if folder is None else folder / f"{key[:24]}.npz"

    def get(self, scene, camera, bands_nm, spp: int, seed: int, progress: bool = False,
            tof: TofLighting | None = None, estimator: str = "reference") -> CachedRender:
        """The render of `camera` (a posed `scenes.Camera`) in `scene` at `bands_nm` (lit by its own
        modulated source, with phasors, when `tof` is given) by the named image estimator
        (`spp`: paths per pixel for `reference`, sub-pixel samples for `kernel`)."""
        if estimator not in ESTIMATOR_NAMES:
            raise ValueError(f"estimator: must be one of {list(ESTIMATOR_NAMES)}, got {estimator!r}")
        if spp < (2 if estimator == "reference" else 1):
            raise ValueError(f"spp: must be >= 2 samples per pixel, got {spp}")
        key = render_key(scene, camera, bands_nm, spp, seed, tof, estimator)
        if key in self._memory:
            return self._memory[key]
        for folder in (self.shipped, self.directory):
            path = self._path(folder, key)
            if path is not None and path.is_file():
                entry = self._load(path, key)
                if entry is not None:
                    self._memory[key] = entry
                    return entry
        if not self.allow_render:
            raise StaleRenderCache(
                f"no shipped render of camera {camera.name!r} for this scene state ({key[:12]}): the scene, the "
                f"tissue optics or the device preset changed; run `veinbench device cache PRESET` to remake them")
        entry = self._render(scene, camera, bands_nm, spp, seed, progress, tof, estimator)
        self.renders += 1
        self._memory[key] = entry
        path = self._path(self.directory, key)
        if path is not None:
            self._save(path, key, entry)
        return entry

    @staticmethod
    def _load(path: Path, key: str) -> CachedRender | None:
        with np.load(path, allow_pickle=False) as data:
            metadata = json.loads(str(data["metadata"]))
            if metadata.get("key") != key:
                return None
            phasors = [data[name] if name in data.files else None for name in ("phasor_re", "phasor_im")]
            return CachedRender(data["bands_nm"], data["radiance"], data["stderr"], metadata, *phasors)

    @staticmethod
    def _save(path: Path, key: str, entry: CachedRender) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}.npz")
        metadata = json.dumps({**entry.metadata, "key": key}, sort_keys=True)
        phasors = {} if entry.phasor_re is None else {"phasor_re": entry.phasor_re, "phasor_im": entry.phasor_im}
        np.savez_compressed(tmp, bands_nm=entry.bands_nm, radiance=entry.radiance, stderr=entry.stderr,
                            metadata=np.array(metadata), **phasors)
        os.replace(tmp, path)

    @staticmethod
    def _render(scene, camera, bands_nm, spp: int, seed: int, progress: bool, tof: TofLighting | None,
                estimator: str) -> CachedRender:
        from render.capture import tof_renderer
        from render.estimators import camera_renderer
        from render.provenance import code_version

        bands = np.atleast_1d(np.asarray(bands_nm, float))
        if tof is None:
            renderer = camera_renderer(scene, camera, estimator)
        else:
            renderer = tof_renderer(scene, camera, tof.radiant_intensity_w_sr, tof.half_angle_deg,
                                    tof.modulation_frequency_hz, estimator)
        seeds = _band_seeds(seed, len(bands))
        images = [renderer.render_band(float(b), spp=spp, seed=s, progress=progress) for b, s in zip(bands, seeds)]
        metadata = {"camera": camera.name, "estimator": estimator, "spp": int(spp), "seed": int(seed),
                    "code_version": code_version(), "seconds": float(sum(im.stats["seconds"] for im in images)),
                    "unit": "W m^-2 sr^-1"}
        kernel = getattr(scene.render, "kernel", None)
        if estimator == "kernel" and kernel is not None:
            metadata["kernel_settings"] = kernel.model_dump(mode="json")
        stack = lambda name: np.stack([getattr(im, name) for im in images]).astype(np.float32)  # noqa: E731
        phasors = (stack("phasor_re"), stack("phasor_im")) if tof is not None else ()
        return CachedRender(bands, stack("radiance"), stack("stderr"), metadata, *phasors)

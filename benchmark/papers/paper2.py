"""Paper 2 (Chen et al. 2013) on synthetic subjects: each subject's forearm imaged at 940 nm (NIR) and
470 nm (visible) by one camera of the stereo pair, the paper's segmentation chain (`chen2013`) run
on the frame, and each of the three major veins scored as segmented or not along its length
(`vein_detection.segmented_path_mm`), beside the chance level on the vein-free twin's frame and the
known-location observer of `vein_detection.score_veins`.

Per subject and band: the subject's scene (`population.subject_scene`) with every LED moved to the
band (the 850-1060 nm bandpass replaced by a `visible_filter_fwhm_nm` filter centred on 470 nm for
the visible images: the paper changed the light, and a NIR filter would block it); the left camera
of the stereo pair at `scale` of its resolution; clean frames with and without veins from one set of
kernel tables (budgets `kernel`) in the monochromatic limit (one band at the LED peak;
`twin_render`); an auto-exposure capped at the frame time (dark skin and blue light get fewer
electrons, not a longer exposure) and the sensor model; `chen2013` with its pixel lengths (set for
the full 752×480 frame) times `scale`, run and scored inside the skin eroded by `roi_erosion_mm` (the limb's silhouette, which
the chain's difference of Gaussians turns into the frame's strongest ridge: the paper's frames were
filled by the forearm).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy import ndimage

import detectors
import scenes
from detectors.methods.chen2013 import Chen2013Params
from detectors.registry import Detector
from render.capture import camera_sensor
from render.camera_views import scaled_camera
from render.truth import camera_truth
from scenes import Camera, KernelSettings, Scene

from .frames import capped_auto_exposure_s, expose
from .population import PopulationSpec, sample_population, subject_layers_mm, subject_scene
from .twin_render import pixel_footprint_mm, render_twin
from .vein_detection import DetectionRule, SegmentationRule, score_veins, segmented_path_mm

__all__ = ["Paper2Settings", "BandResult", "base_scene", "band_scene", "device_camera", "device_detector", "image_subject",
           "run_population"]

@dataclass(frozen=True)
class Paper2Settings:
    """Everything the population run depends on (lengths mm, wavelengths nm, seconds)."""

    scene: str = "chen2013-forearm-acf"
    scale: float = 0.25
    #: The kernel estimator's budgets: a twentieth of the default kernel photons, an eighth of the
    #: profile photons and 0.5 mm between shadow-profile depths (render noise ~0.3-0.4 % per pixel
    #: at 940 nm, a quarter of the sensor's ~1.3 % shot noise at the frames' ~6000 e- per pixel).
    kernel: KernelSettings = KernelSettings(kernel_photons=100_000, profile_photons_per_bin=2_000, depth_step_mm=0.5)
    nir_nm: float = 940.0
    visible_nm: float = 470.0
    visible_filter_fwhm_nm: float = 50.0
    capsule_step_mm: float = 5.0
    roi_erosion_mm: float = 6.0
    max_exposure_s: float = 1 / 60
    population: PopulationSpec = field(default_factory=PopulationSpec)
    rule: DetectionRule = field(default_factory=DetectionRule)
    segmentation: SegmentationRule = field(default_factory=SegmentationRule)
    seed: int = 2013

    def __post_init__(self) -> None:
        if not 0 < self.scale <= 1:
            raise ValueError(f"scale: must be in (0, 1], got {self.scale}")
        if not 0 <= self.roi_erosion_mm <= 30:
            raise ValueError(f"roi_erosion_mm: must be in [0, 30] mm, got {self.roi_erosion_mm}")
        if not 0 < self.capsule_step_mm <= 50:
            raise ValueError(f"capsule_step_mm: must be in (0, 50] mm, got {self.capsule_step_mm}")

    @property
    def bands_nm(self) -> tuple[float, float]:
        return (self.nir_nm, self.visible_nm)

    def record(self) -> dict[str, Any]:
        """JSON-ready settings."""
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        nested = {name: dataclasses.asdict(fields[name]) for name in ("population", "rule", "segmentation")}
        return {**fields, **nested, "kernel": self.kernel.model_dump()}


@dataclass(frozen=True)
class BandResult:
    """One subject in one band: exposure (s), median skin photo-electrons, per vein the observer's
    `vein_detection.VeinScore` record (its `detected_mm` as `observer_mm`) with the segmented path
    `detected_mm` and the chance path `chance_mm` (segmented on the vein-free frame), and for
    figures the frame (scaled to its brightest pixel), the segmentation and the true vein ids."""

    band_nm: float
    exposure_s: float
    skin_electrons: float
    veins: dict[str, dict[str, float]]
    image: np.ndarray
    segmentation: np.ndarray
    vein_id: np.ndarray
    seconds: float

    def record(self) -> dict[str, Any]:
        return {"band_nm": self.band_nm, "exposure_s": self.exposure_s, "skin_electrons": self.skin_electrons,
                "veins": self.veins, "seconds": self.seconds}


def base_scene(settings: Paper2Settings) -> Scene:
    """The preset with the similarity relation, the kernel estimator with the settings' budgets,
    one render band and `capsule_step_mm` capsules."""
    scene = scenes.load_scene(settings.scene)
    if scene.site.kind != "forearm" or not scene.stereo_pairs or not scene.veins:
        raise ValueError(f"scene: {settings.scene!r} must be a forearm scene with a stereo pair and veins")
    paths: dict[str, Any] = {"render.similarity": True, "render.bands_nm": [scene.leds[0].peak_nm],
                             "render.estimator": "kernel", "render.kernel": settings.kernel.model_dump()}
    paths.update({f"veins[{i}].step_mm": settings.capsule_step_mm for i in range(len(scene.veins))})
    return scene.with_overrides(paths=paths)


def band_scene(scene: Scene, band_nm: float, settings: Paper2Settings) -> Scene:
    """`scene` with every LED at `band_nm`; the visible band also gets a filter centred on it."""
    paths = {}
    if band_nm == settings.visible_nm:
        paths = {f"stereo_pairs[{i}].camera.filter": {"cwl_nm": band_nm, "fwhm_nm": settings.visible_filter_fwhm_nm}
                 for i in range(len(scene.stereo_pairs))}
    return scene.with_overrides(paths=paths, band_nm=band_nm)


def device_camera(scene: Scene, scale: float) -> Camera:
    """The left camera of the first stereo pair at `scale` of its resolution (same field of view)."""
    return scaled_camera(scene.stereo_pairs[0].cameras()[0], scale)


def device_detector(scale: float) -> Detector:
    """`chen2013` with every pixel length of its defaults (set for the full 752×480 frame) times
    `scale` (the matched line at least 3 px)."""
    defaults = Chen2013Params()
    lengths = ("dog_sigma_small_px", "dog_sigma_large_px", "lowpass_sigma_px", "normalisation_sigma_px")
    params: dict[str, Any] = {name: getattr(defaults, name) * scale for name in lengths}
    params.update(scales_px=tuple(s * scale for s in defaults.scales_px),
                  line_length_px=max(3.0, defaults.line_length_px * scale),
                  min_length_px=int(round(defaults.min_length_px * scale)))
    return detectors.get("chen2013", **params)


def image_subject(scene: Scene, band_nm: float, settings: Paper2Settings, seed: np.random.SeedSequence) -> BandResult:
    """Render, expose, segment and score one subject scene in one band (module docstring)."""
    start = time.perf_counter()
    scene = band_scene(scene, band_nm, settings)
    camera = device_camera(scene, settings.scale)
    truth = camera_truth(scene, camera)
    render_seed, noise_seed = seed.spawn(2)
    twin = render_twin(scene, camera, band_nm, int(render_seed.generate_state(1)[0]))
    exposure = capped_auto_exposure_s(scene, camera, twin.radiance, truth.roi, band_nm, settings.max_exposure_s)
    noise = int(noise_seed.generate_state(1)[0])
    frame, image = expose(scene, camera, twin.with_veins, band_nm, exposure, np.random.default_rng(noise))
    _, free_image = expose(scene, camera, twin.without_veins, band_nm, exposure, np.random.default_rng(noise))
    mm = pixel_footprint_mm(camera, truth)
    roi = ndimage.binary_erosion(truth.roi, iterations=max(1, int(round(settings.roi_erosion_mm / mm))))
    detector = device_detector(settings.scale)
    found, chance = detector(image, roi), detector(free_image, roi)
    segmented = segmented_path_mm(scene, camera, found.centreline & roi, roi, mm, settings.segmentation)
    by_chance = segmented_path_mm(scene, camera, chance.centreline & roi, roi, mm, settings.segmentation)
    emva = camera_sensor(scene, camera).emva
    scores = score_veins(scene, camera, truth, twin.with_passes, twin.without_passes, frame.electrons_mean, exposure,
                         emva, roi, mm * settings.scale, settings.rule)
    veins = {}
    for score in scores:
        record = score.record()
        veins[score.name] = {**record, "observer_mm": record["detected_mm"], "detected_mm": segmented[score.name],
                             "chance_mm": by_chance[score.name]}
    return BandResult(band_nm, exposure, float(np.median(frame.electrons_mean[truth.roi])), veins, image,
                      found.mask & roi, truth.vein_id, time.perf_counter() - start)


def run_population(settings: Paper2Settings, progress: Callable[[int, int], None] | None = None,
                   keep_frames: tuple[int, ...] = ()) -> tuple[list[dict[str, Any]], dict[int, dict[float, BandResult]]]:
    """Every subject of the population in both bands: one record per subject (its demographics,
    layers, and per band `BandResult.record()`), and the full results of the `keep_frames` subjects."""
    base = base_scene(settings)
    names = [v.name for v in base.veins]
    subjects = sample_population(settings.population, names, settings.seed)
    records, kept = [], {}
    for done, subject in enumerate(subjects):
        scene = subject_scene(base, subject, settings.population.margin_mm)
        band_seeds = np.random.SeedSequence(subject.seed).spawn(len(settings.bands_nm))
        results = {band: image_subject(scene, band, settings, s)
                   for band, s in zip(settings.bands_nm, band_seeds)}
        records.append({**subject.record(), "layers_mm": subject_layers_mm(base, subject, settings.population.margin_mm),
                        "bands": {f"{band:g}": r.record() for band, r in results.items()}})
        if subject.index in keep_frames:
            kept[subject.index] = results
        if progress:
            progress(done + 1, len(subjects))
    return records, kept


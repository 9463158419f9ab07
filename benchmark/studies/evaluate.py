"""One study setting -> one `Measurement`: render the band, expose it, detect the vein, score it.

Per setting: the study scene (`study_scene`) is rendered in its band by the rig's image estimator
(`render.estimators`; the kernel's twin without the vein comes from the same tables) with its spp
and similarity mode; the geometric truth (`render.truth.camera_truth`) gives the vein
mask, the skin ROI and the 1 px vein centreline; the frame is exposed through the camera's sensor
model (`render.capture.camera_sensor`, EMVA 1288, bandpass centred on the band); IC and SNR follow
`benchmark.studies.contrast`, the IC's standard error from its spread over the render's independent
passes (`BandImage.passes`: the pixels of one pass are correlated, so per-pixel errors do not add
up as independent ones); the detector runs on the exposed frame and is scored inside the ROI
with `benchmark.metrics.image_metrics`: F1 against the vein mask and gamma, the fraction of the true
centreline within `CENTRELINE_TOLERANCE_PX` of the detected one (paper 2's "path length of detected
veins" per unit length of vein in view).

Auto-exposure (rig `exposure_s` None): the exposure that fills the full well to
`AUTO_EXPOSURE_FILL` at the `AUTO_EXPOSURE_PERCENTILE` percentile of the skin pixels, within the
sensor's exposure range, at the lowest analog gain.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

import detectors
from benchmark.metrics import image_metrics
from detectors.registry import Detector
from render.capture import camera_sensor, scene_led_spectrum
from render.estimators import camera_renderer
from render.image import BandImage
from render.kernel_image import KernelRenderer
from render.sensors import EmvaParameters
from render.truth import camera_truth

from .contrast import background_mask, electron_snr, masked_mean, pass_contrast_se, vein_contrast
from .parameters import StudySetting
from .study_scene import StudyRig, choose_sensor, study_scene, without_veins

__all__ = ["Measurement", "evaluate", "study_detector", "detector_image", "auto_exposure_s",
           "CHEN2013_STUDY_MM", "CENTRELINE_TOLERANCE_PX"]

AUTO_EXPOSURE_FILL = 0.5
AUTO_EXPOSURE_PERCENTILE = 99.0
CENTRELINE_TOLERANCE_PX = 2.0
#: chen2013 lengths for the study camera, in mm on the skin (converted to pixels with the rig's pixel
#: size): Hessian scales for 1-3 mm wide veins, illumination removal, low-pass, matched line,
#: normalisation and shortest kept vein. The method's own defaults are for whole-forearm frames.
CHEN2013_STUDY_MM = {"dog_sigma_large": 4.0, "lowpass_sigma": 0.25, "scales": (0.75, 1.5), "line_length": 3.75,
                     "normalisation_sigma": 2.0, "min_length": 2.5}


@dataclass(frozen=True)
class Measurement:
    """What one setting gave. Radiance in W m⁻² sr⁻¹, electrons per pixel per exposure, seconds."""

    setting: StudySetting
    sensor: str
    exposure_s: float
    ic: float
    ic_se: float
    vein_radiance: float
    background_radiance: float
    vein_e: float
    background_e: float
    noise_e: float
    snr: float
    f1: float
    gamma: float
    saturated_fraction: float
    spp: int
    seconds: float

    def record(self) -> dict[str, Any]:
        """The setting's fields followed by the results, as one flat JSON/CSV-ready dict."""
        result = self.setting.record()
        result.update({k: getattr(self, k) for k in self.__dataclass_fields__ if k != "setting"})
        return result


def study_detector(rig: StudyRig, name: str = "chen2013", params: dict[str, Any] | None = None) -> Detector:
    """The detector `name` with `params`; for chen2013 the `CHEN2013_STUDY_MM` lengths in the rig's
    pixels come first (given params replace them)."""
    base: dict[str, Any] = {}
    if name == "chen2013":
        px = rig.pixel_mm
        mm = CHEN2013_STUDY_MM
        base = {"dog_sigma_large_px": mm["dog_sigma_large"] / px, "lowpass_sigma_px": mm["lowpass_sigma"] / px,
                "scales_px": tuple(s / px for s in mm["scales"]),
                "line_length_px": max(3.0, mm["line_length"] / px),
                "normalisation_sigma_px": mm["normalisation_sigma"] / px,
                "min_length_px": int(round(mm["min_length"] / px))}
    return detectors.get(name, **{**base, **(params or {})})


def detector_image(dn: np.ndarray, emva: EmvaParameters) -> np.ndarray:
    """A frame for the detectors: black level removed, scaled so its brightest pixel is 1 (float32)."""
    image = np.clip((np.asarray(dn, float) - emva.offset_dn) / (emva.max_dn - emva.offset_dn), 0.0, 1.0)
    top = float(image.max())
    return (image / top if top > 0 else image).astype(np.float32)


def auto_exposure_s(sensor, radiance: np.ndarray, roi: np.ndarray, spectrum, band_nm: float, gain: float) -> float:
    """Exposure (s) putting the `AUTO_EXPOSURE_PERCENTILE` percentile of the ROI at
    `AUTO_EXPOSURE_FILL` of the full well, within the sensor's exposure range (electrons are linear
    in exposure; the probe frame's noise is not used)."""
    emva = sensor.emva
    probe = sensor.expose(radiance[None], [band_nm], spectrum, emva.exposure_max_s, gain, np.random.default_rng(0))
    rate = float(np.percentile(probe.electrons_mean[roi], AUTO_EXPOSURE_PERCENTILE)) / emva.exposure_max_s
    if rate <= 0:
        return emva.exposure_max_s
    return float(np.clip(AUTO_EXPOSURE_FILL * emva.full_well_e / rate, emva.exposure_min_s, emva.exposure_max_s))


def evaluate(setting: StudySetting, rig: StudyRig, detector: Detector, seed: np.random.SeedSequence) -> Measurement:
    """Render, expose, detect and score one setting (module docstring); `seed` gives the render seed
    (shared by the twin render) and the sensor-noise generator."""
    start = time.perf_counter()
    scene = study_scene(setting, rig, choose_sensor(setting.band_nm, rig.sensor))
    camera = scene.cameras[0]
    render_seed, noise_seed = (int(s.generate_state(1)[0]) for s in seed.spawn(2))
    image, twin = _render(scene, rig, setting.band_nm, render_seed)
    truth = camera_truth(scene, camera)
    vein = (truth.vein_id > 0) & truth.roi
    background = background_mask(vein, truth.roi, setting.radius_mm / rig.pixel_mm)
    reference_image, reference_mask = (image, background) if twin is None else (twin, vein)
    contrast = vein_contrast(masked_mean(image.radiance, image.stderr, vein),
                             masked_mean(reference_image.radiance, reference_image.stderr, reference_mask))
    ic_se = pass_contrast_se(image.passes, vein, reference_image.passes, reference_mask)

    sensor = camera_sensor(scene, camera)
    spectrum = scene_led_spectrum(scene)
    gain = sensor.emva.gain_min
    exposure = rig.exposure_s or auto_exposure_s(sensor, image.radiance, truth.roi, spectrum, setting.band_nm, gain)
    frame = sensor.expose(image.radiance[None], [setting.band_nm], spectrum, exposure, gain,
                          np.random.default_rng(noise_seed))
    full_well = sensor.emva.full_well_e
    electrons = np.minimum(frame.electrons_mean, full_well)
    if twin is None:
        background_e = float(electrons[background].mean())
    else:
        bare_frame = sensor.expose(twin.radiance[None], [setting.band_nm], spectrum, exposure, gain,
                                   np.random.default_rng(0))  # only its noise-free electrons are used
        background_e = float(np.minimum(bare_frame.electrons_mean, full_well)[vein].mean())
    snr = electron_snr(float(electrons[vein].mean()), background_e, sensor.emva, exposure, gain)

    found = detector(detector_image(frame.dn, sensor.emva), truth.roi)
    scores = image_metrics(found.mask, vein, truth.roi, pred_centreline=found.centreline,
                           truth_centreline=truth.centreline_masks["vein"], tolerance_px=CENTRELINE_TOLERANCE_PX)
    return Measurement(
        setting=setting, sensor=camera.sensor, exposure_s=float(exposure), ic=contrast.ic, ic_se=ic_se,
        vein_radiance=contrast.vein_mean, background_radiance=contrast.background_mean, vein_e=snr.vein_e,
        background_e=snr.background_e, noise_e=snr.noise_e, snr=snr.snr, f1=scores["f1"],
        gamma=scores["centreline_recall"], saturated_fraction=float(frame.metadata["saturated_fraction"]),
        spp=int(image.stats["spp"]), seconds=time.perf_counter() - start)


def _render(scene, rig: StudyRig, band_nm: float, seed: int) -> tuple[BandImage, BandImage | None]:
    """The band with the vein and, for the `twin` reference, without it (same seed; with the kernel
    estimator from the same tables)."""
    renderer = camera_renderer(scene, scene.cameras[0])
    if rig.reference != "twin":
        return renderer.render_band(band_nm, seed=seed), None
    if isinstance(renderer, KernelRenderer):
        return renderer.render_twin(band_nm, seed=seed)
    bare = without_veins(scene)
    return (renderer.render_band(band_nm, seed=seed),
            camera_renderer(bare, bare.cameras[0]).render_band(band_nm, seed=seed))

"""A full sensor capture of a scene: every camera's rendered bands exposed through its sensor model,
with the geometric ground truth (`render.truth`) and the calibration.

Per camera: quadrature bands for LED spectrum × filter × sensor QE (`render.sensors.choose_bands`;
the count is the length of `scene.render.bands_nm`, and one band means the monochromatic limit at
the LED peak), one `CameraRenderer` for all bands, and the EMVA 1288 exposure at the camera's
`exposure_s` (SWIR/NIR) or the AMCW 4-tap measurement (TOF). A TOF camera is lit only by its own
modulated illumination (the sensor file's spectrum, radiant intensity and half angle, at the camera
centre along its optical axis); the scene's LEDs are unmodulated and taken as rejected by its
demodulation. The sensor file gives EMVA, optics and illumination; the scene camera gives the
intrinsics, resolution and distortion (a scene may read out an ROI), and its filter replaces the
file's passband centre and width.

Randomness: `numpy.random.SeedSequence(seed)` spawns one child for rendering, one for the control
points and one per camera of `scene.all_cameras()` for sensor noise, so a camera's frame does not
depend on which other cameras are captured.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from render.estimators import camera_renderer
from render.image import CameraRenderer, camera_model
from render.lights import PointLights
from render.provenance import code_version
from render.sensors import (BandpassFilter, LedSpectrum, Sensor, StereoPair, TabulatedCurve, TofCamera, TofFrame,
                            choose_bands, load_sensor)
from render.sensors.quadrature import band_weights
from render.truth import CameraTruth, ControlPoints, calibration, camera_truth, centrelines, control_points
from scenes import Camera, Scene

#: Largest seed accepted (63 bits, as the dataset's per-sample seeds).
MAX_SEED = 2**63 - 1
#: Relative excess of a rendered phasor magnitude over its dc that is float32 rounding (measured
#: up to 2.4e-7 on a flat target at 1024 spp; `TofCamera.measure` allows 5e-7).
PHASOR_ROUNDING = 1e-5


@dataclass(frozen=True)
class CameraCapture:
    """One camera's capture. `frame`: uint16 H×W digital numbers (for a TOF camera its amplitude
    image, `tof.amplitude_u16`); `radiance`: float32 H×W, the response-weighted mean of the band
    radiances Σ w_b L_b / Σ w_b (W m⁻² sr⁻¹); `electrons_mean`: noise-free photo-electrons per pixel
    (None for TOF); `bands_nm`/`band_weights` (photons/J) of the quadrature; `tof`: the TOF frame."""

    name: str
    kind: str
    frame: np.ndarray
    radiance: np.ndarray
    electrons_mean: np.ndarray | None
    bands_nm: np.ndarray
    band_weights: np.ndarray
    tof: TofFrame | None
    truth: CameraTruth
    calibration: dict[str, Any]
    stats: dict[str, Any]


@dataclass(frozen=True)
class SceneCapture:
    """Everything captured from one scene with one seed (`scene` is `Scene.resolved()`)."""

    scene: Scene
    seed: int
    cameras: dict[str, CameraCapture]
    centrelines: dict[str, np.ndarray]
    control_points: ControlPoints
    stats: dict[str, Any]


def scene_led_spectrum(scene: Scene) -> LedSpectrum:
    """The one Gaussian spectrum shared by every LED array of the scene."""
    spectra = {(led.peak_nm, led.fwhm_nm) for led in scene.leds}
    if len(spectra) != 1:
        raise ValueError(f"leds[*].peak_nm/fwhm_nm: capture needs one LED spectrum for all arrays, "
                         f"got {sorted(spectra)}")
    peak, fwhm = spectra.pop()
    return LedSpectrum(peak_nm=peak, fwhm_nm=fwhm)


def camera_sensor(scene: Scene, camera: Camera) -> Sensor | TofCamera:
    """The sensor model of `camera`: its file's `Sensor` or `TofCamera` (a stereo file gives the
    pair's left or right sensor, by the scene's stereo pairs) with the scene camera's intrinsics,
    resolution and distortion, and the camera's filter centre/width if it has one."""
    sensor = load_sensor(camera.sensor)
    if isinstance(sensor, StereoPair):
        rights = {pair.cameras()[1].name for pair in scene.stereo_pairs}
        sensor = sensor.right if camera.name in rights else sensor.left
    if (camera.kind == "tof") != isinstance(sensor, TofCamera):
        raise ValueError(f"cameras ({camera.name!r}).sensor: {camera.sensor!r} is a {sensor.kind} sensor file, "
                         f"which does not fit a {camera.kind!r} camera")
    update: dict[str, Any] = {"camera": camera_model(camera)}
    if camera.filter is not None:
        base = sensor.filter.model_dump(exclude={"table"}) if sensor.filter is not None else {}
        update["filter"] = BandpassFilter(**{**base, "cwl_nm": camera.filter.cwl_nm, "fwhm_nm": camera.filter.fwhm_nm})
    return sensor.model_copy(update=update)


def quadrature_bands(spectrum: LedSpectrum, filter: BandpassFilter | None, qe: TabulatedCurve,
                     n_bands: int) -> np.ndarray:
    """Bands (nm) for spectrum × filter × QE: the peak for one band, else `choose_bands`."""
    if n_bands == 1:
        return np.array([spectrum.peak_nm])
    return choose_bands(spectrum, filter, qe, n_bands=n_bands)


def check_response(bands_nm: np.ndarray, weights: np.ndarray, sensor: Sensor | TofCamera, name: str) -> None:
    """Refuse bands (nm) outside the sensor's QE curve, or bands the camera does not respond to at
    all (its frame would be 0/0 radiance), naming the bands and the sensor's range."""
    lo, hi = sensor.emva.qe.support_nm()
    outside = [float(b) for b in bands_nm if not lo <= b <= hi]
    if outside or not np.sum(weights) > 0:
        raise ValueError(f"bands_nm: camera {name!r} ({sensor.name}) does not respond at "
                         f"{[round(float(b), 3) for b in (outside or bands_nm)]} nm; its QE curve covers "
                         f"[{lo:g}, {hi:g}] nm (the bands follow the LED peak and the scene's render.bands_nm)")


def integration_register(tof: TofCamera, exposure_s: float, name: str) -> int:
    """The SR4000 register N whose integration time 0.300 ms + N × 0.100 ms equals `exposure_s`."""
    register = tof.nearest_integration_register(exposure_s)
    if not 0 <= register <= tof.max_integration_register or not math.isclose(
            tof.integration_time_s(register), exposure_s, rel_tol=1e-6):
        raise ValueError(f"cameras ({name!r}).exposure_s: a TOF integration time must be 0.300 ms + N x 0.100 ms "
                         f"with N in [0, {tof.max_integration_register}], got {exposure_s:g} s")
    return register


def tof_renderer(scene: Scene, camera: Camera, radiant_intensity_w_sr: float, half_angle_deg: float,
                 modulation_frequency_hz: float, estimator: str | None = None) -> CameraRenderer:
    """A renderer of `camera` lit only by its own modulated source, a point on the camera centre aimed
    along its optical axis (on-axis intensity W/sr, cos^m beam of the given half angle, degrees), with
    phasors at `modulation_frequency_hz` (Hz), by the named image estimator (default: the scene's,
    `render.estimators.estimator_name`)."""
    lights = PointLights.single(camera.position_mm, camera.extrinsics()[0][2], radiant_intensity_w_sr, half_angle_deg)
    return camera_renderer(scene, camera, estimator, lights=lights, f_mod_hz=modulation_frequency_hz)


def cap_phasor(dc: np.ndarray, re: np.ndarray, im: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Phasor sums scaled to |P| = dc where float32 accumulation put them within `PHASOR_ROUNDING`
    above it (a single-return pixel has |P| = dc exactly); anything larger is left for
    `TofCamera.measure` to refuse."""
    magnitude = np.hypot(re, im)
    rounding = (magnitude > dc) & (magnitude <= dc * (1 + PHASOR_ROUNDING))
    scale = np.where(rounding, dc / np.where(rounding, magnitude, 1.0), 1.0)
    return re * scale, im * scale


def _seeds(seed: int, n_cameras: int) -> tuple[list[np.random.SeedSequence], np.random.SeedSequence,
                                                  list[np.random.SeedSequence]]:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
        raise ValueError(f"seed: must be an integer in [0, 2**63 - 1], got {seed!r}")
    render, points, *noise = np.random.SeedSequence(int(seed)).spawn(2 + n_cameras)
    return render.spawn(n_cameras), points, noise


def capture(scene: Scene, seed: int, spp: int | None = None, cameras: list[str] | None = None, progress: bool = False,
            n_control_points: int = 10, estimator: str | None = None,
            auto_exposure: float | None = None) -> SceneCapture:
    """Render and expose every camera of `scene` (or the named subset) by the named image estimator
    (default: the scene's, `render.estimators.estimator_name`) with `spp` samples per pixel
    (default: the scene's `render.spp` for the reference walk, `render.kernel.sub_samples` sub-pixel
    samples for the kernel); see the module docstring.

    `auto_exposure` (a fraction of the full well, (0, 1]): each SWIR/NIR camera of `scene.cameras`
    meters its rendered radiance (`Sensor.metered_exposure_s`: the brightest 1 % of its skin pixels
    at that fraction) and exposes at that time instead of its `exposure_s`; the returned scene
    records the exposures used, so capturing it again without `auto_exposure` gives the same frames."""
    start = time.perf_counter()
    every = scene.all_cameras()
    names = [c.name for c in every]
    wanted = names if cameras is None else list(cameras)
    unknown = [n for n in wanted if n not in names]
    if unknown or not wanted:
        raise ValueError(f"cameras: unknown or no camera names {unknown or wanted}; the scene has {names}")
    if auto_exposure is not None and not 0.0 < auto_exposure <= 1.0:
        raise ValueError(f"auto_exposure: must be a fraction of the full well in (0, 1], got {auto_exposure}")
    render_seeds, point_seed, noise_seeds = _seeds(seed, len(every))
    n_bands = len(scene.render.bands_nm)
    metered = {camera.name: i for i, camera in enumerate(scene.cameras)} if auto_exposure is not None else {}
    results, interactions, exposures = {}, 0, {}
    for index, camera in enumerate(every):
        if camera.name not in wanted:
            continue
        result = _capture_camera(scene, camera, n_bands, render_seeds[index], np.random.default_rng(noise_seeds[index]),
                                 spp, progress, estimator, auto_exposure if camera.name in metered else None)
        interactions += result.stats["interactions"]
        results[camera.name] = result
        if camera.name in metered and "exposure_s" in result.stats:
            exposures[f"cameras[{metered[camera.name]}].exposure_s"] = result.stats["exposure_s"]
    if exposures:
        scene = scene.with_overrides(paths=exposures)
    points = control_points(scene, {name: r.truth for name, r in results.items()}, n_control_points, point_seed)
    first = next(iter(results.values())).stats
    stats = {"seconds": time.perf_counter() - start, "estimator": first["estimator"], "spp": first["spp"],
             "interactions": interactions, "code_version": code_version()}
    return SceneCapture(scene.resolved(), int(seed), results, centrelines(scene), points, stats)


def _capture_camera(scene: Scene, camera: Camera, n_bands: int, render_seed: np.random.SeedSequence,
                    rng: np.random.Generator, spp: int | None, progress: bool, estimator: str,
                    auto_exposure: float | None = None) -> CameraCapture:
    sensor = camera_sensor(scene, camera)
    tof = isinstance(sensor, TofCamera)
    if tof:
        register = integration_register(sensor, camera.exposure_s, camera.name)
        spectrum = sensor.illumination.spectrum
        renderer = tof_renderer(scene, camera, sensor.illumination.radiant_intensity_w_sr,
                                sensor.illumination.half_angle_deg, sensor.modulation_frequency_hz, estimator)
    else:
        sensor.emva.check_exposure(camera.exposure_s, sensor.emva.gain_min)
        spectrum = scene_led_spectrum(scene)
        renderer = camera_renderer(scene, camera, estimator)
    truth = camera_truth(scene, camera)
    bands = quadrature_bands(spectrum, sensor.filter, sensor.emva.qe, n_bands)
    weights = band_weights(bands, spectrum, sensor.filter, sensor.emva.qe)
    check_response(bands, weights, sensor, camera.name)
    band_seeds = render_seed.generate_state(len(bands), np.uint32)
    images = [renderer.render_band(float(band), spp=spp, seed=int(band_seed), progress=progress)
              for band, band_seed in zip(bands, band_seeds)]
    dc = np.stack([im.radiance for im in images])
    radiance = (np.tensordot(weights, dc, axes=1) / weights.sum()).astype(np.float32)
    if tof:
        capped = [cap_phasor(im.radiance, im.phasor_re, im.phasor_im) for im in images]
        re, im_ = np.stack([c[0] for c in capped]), np.stack([c[1] for c in capped])
        tof_frame = sensor.measure(dc, re, im_, bands, register, rng)
        frame, electrons = tof_frame.amplitude_u16, None
    else:
        exposure_s = camera.exposure_s
        if auto_exposure is not None:
            exposure_s = sensor.metered_exposure_s(dc, bands, spectrum, truth.roi, auto_exposure)
        exposure = sensor.expose(dc, bands, spectrum, exposure_s, sensor.emva.gain_min, rng)
        tof_frame, frame, electrons = None, exposure.dn, exposure.electrons_mean
    stats = {"seconds": sum(im.stats["seconds"] for im in images), "estimator": images[0].stats["estimator"],
             "spp": images[0].stats["spp"], "interactions": sum(im.stats["interactions"] for im in images),
             "bands": [im.stats for im in images]}
    if not tof:
        stats["exposure_s"] = exposure_s
    return CameraCapture(camera.name, camera.kind, frame, radiance, electrons, bands, weights, tof_frame,
                         truth, calibration(camera), stats)

"""From a camera's radiance to its frame: the camera's sensor model (EMVA 1288 noise, its filter and
QE at the band) and an auto-exposure capped at the frame time.
"""
from __future__ import annotations

import numpy as np

from benchmark.studies.evaluate import auto_exposure_s, detector_image
from render.capture import camera_sensor, scene_led_spectrum
from render.sensors import Frame
from scenes import Camera, Scene

__all__ = ["expose", "capped_auto_exposure_s"]


def expose(scene: Scene, camera: Camera, radiance: np.ndarray, band_nm: float, exposure_s: float,
           rng: np.random.Generator) -> tuple[Frame, np.ndarray]:
    """The camera's frame of a one-band radiance image (W m⁻² sr⁻¹, the monochromatic limit at
    `band_nm`) at `exposure_s` and the lowest gain, and that frame scaled for the detectors (black
    level removed, brightest pixel 1)."""
    sensor = camera_sensor(scene, camera)
    frame = sensor.expose(np.asarray(radiance)[None], [band_nm], scene_led_spectrum(scene), exposure_s,
                          sensor.emva.gain_min, rng)
    return frame, detector_image(frame.dn, sensor.emva)


def capped_auto_exposure_s(scene: Scene, camera: Camera, radiance: np.ndarray, roi: np.ndarray, band_nm: float,
                           max_exposure_s: float) -> float:
    """`benchmark.studies.evaluate.auto_exposure_s` (99th percentile of the skin at half the full
    well), at most `max_exposure_s` (the frame time of a real-time device)."""
    if not max_exposure_s > 0:
        raise ValueError(f"max_exposure_s: must be > 0 s, got {max_exposure_s}")
    sensor = camera_sensor(scene, camera)
    auto = auto_exposure_s(sensor, radiance, roi, scene_led_spectrum(scene), band_nm, sensor.emva.gain_min)
    return float(max(sensor.emva.exposure_min_s, min(auto, max_exposure_s)))


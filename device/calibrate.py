"""`veinbench device calibrate`: paper 1's SWIR-TOF registration made on the (simulated) rig by its
calibration sequence, written as the rig's stored calibration (JSON).

The LEDs are switched on, one pair is grabbed at the configured exposure and integration time (its
TOF frame gives the skin offset), the sequence picks the control points, and RANSAC fits the
similarity (`device.registration.fit_registration`)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from render.io import write_json
from render.provenance import code_version

from .backends import build_devices
from .config import DeviceConfig
from .registration import Registration, fit_registration

__all__ = ["calibrate_rig"]


def calibrate_rig(config: DeviceConfig, seed: int, out_path: str | Path | None = None) -> dict[str, Any]:
    """The registration of `config`'s rig from one calibration sequence (random streams from `seed`)."""
    if config.swir_tof is None or config.localisation is None:
        raise ValueError(f"preset {config.name!r}: has no swir_tof rig and localisation procedure to calibrate")
    bare = config.model_copy(update={"swir_tof": config.swir_tof.model_copy(update={"calibration_file": None})})
    devices = build_devices(bare, seed)
    rig, leds, s = devices.swir_tof, devices.leds, config.localisation
    rig.open()
    leds.open()
    for channel in leds.channels:
        leds.set_current(channel, config.leds.current_mA)
    leds.set_enabled(True)
    rig.swir.set_exposure(s.initial_exposure_s)
    rig.tof.set_integration_time(s.initial_integration_s)
    frames = rig.grab(s.grab_timeout_s)
    pairs = rig.calibration_sequence(config.swir_tof.calibration_pairs, seed)
    cameras = Registration(rig.intrinsics())
    label = f"{config.name} calibration sequence, seed {seed}"
    calibration = fit_registration(pairs, cameras.swir, cameras.tof, s.ransac_threshold_px, seed, frames.tof, None, label)
    data = {"preset": config.name, "scene": config.scene, "seed": int(seed), "code_version": code_version(),
            "units": {"pixels": "frame px of each camera", "skin_offset_mm": "mm (radial TOF distance)"},
            "calibration": calibration.to_dict()}
    if out_path is not None:
        write_json(out_path, data)
    return data

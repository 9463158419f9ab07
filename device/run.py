"""One procedure run end to end: build the devices from a configuration, inject faults, run the
procedure, evaluate against the simulated truth, write the report and frames."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from .backends import build_devices
from .config import DeviceConfig
from .evaluate import hazard_windows, safety_audit, truth_summary
from .procedure import Procedure
from .report import build_report, write_report

__all__ = ["run_localisation", "run_procedure"]


def run_localisation(config: DeviceConfig, seed: int, faults: list[Any] = (), out_dir: str | Path | None = None,
                     record_dir: str | Path | None = None, cache: Any = None, frames: Any = None) -> dict[str, Any]:
    """Paper 1's localisation once (`device.localisation`): the report, and with `out_dir` the 3-D
    vein map and figures; `record_dir` records every grab of the rig for the replay backend."""
    from .localisation import LocalisationProcedure
    from .localisation_report import (audit_points, build_localisation_report, evaluate_localisation,
                                      write_localisation_outputs)

    devices = build_devices(config, seed, faults, cache, frames)
    recorder = None
    if record_dir is not None:
        from .replay.swir_tof import RecordingSwirTofRig

        recorder = devices.swir_tof = RecordingSwirTofRig(devices.swir_tof, record_dir, devices.clock)
    procedure = LocalisationProcedure(devices, config)
    procedure.references["seed"] = int(seed)
    result = procedure.run()
    records = devices.injector.records if devices.injector is not None else []
    if devices.injector is not None:
        devices.injector.finish(devices.clock.now)
    truth_rig = recorder.rig if recorder is not None else devices.swir_tof
    truth_devices = devices if recorder is None else _with_rig(devices, truth_rig)
    evaluation = evaluate_localisation(truth_devices, config, result)
    audit = audit_points(truth_devices, config, result)
    leds_off = not devices.leds.outputs_on() if hasattr(devices.leds, "outputs_on") else result.final_state["leds"] != "on"
    defined = leds_off and result.outcome in ("success", "aborted", "failed") and (
        (result.vein_map is not None) == (result.outcome == "success"))
    report = build_localisation_report(config, seed, result, records, evaluation, audit, defined)
    if recorder is not None:
        recorder.save()
    if out_dir is not None:
        write_localisation_outputs(out_dir, report, result)
    return report


def _with_rig(devices, rig):
    from dataclasses import replace

    return replace(devices, swir_tof=rig)


def run_procedure(config: DeviceConfig, seed: int, faults: list[Any] = (), out_dir: str | Path | None = None,
                  record_dir: str | Path | None = None, cache: Any = None, frames: Any = None) -> dict[str, Any]:
    """Run once; returns the report (also written to `out_dir`/report.json with frames when given).
    `record_dir` records every stereo grab for the replay backend; `cache`/`frames` are shared
    render and frame caches. A configuration with `localisation:` runs paper 1's procedure
    (`run_localisation`)."""
    if config.system == "localisation":
        return run_localisation(config, seed, faults, out_dir, record_dir, cache, frames)
    from .mock.leds import MockLedDriver
    from .mock.robot import MockRobot

    devices = build_devices(config, seed, faults, cache, frames)
    recorder = None
    if record_dir is not None:
        from .replay import RecordingStereoRig

        recorder = devices.stereo = RecordingStereoRig(devices.stereo, record_dir, devices.clock)
    result = Procedure(devices, config).run()
    records = devices.injector.records if devices.injector is not None else []
    if devices.injector is not None:
        devices.injector.finish(devices.clock.now)
    simulated = isinstance(devices.robot, MockRobot) and devices.world is not None
    truth = truth_summary(devices, result) if simulated else None
    audit = None
    if simulated and isinstance(devices.leds, MockLedDriver):
        cameras = ("stereo", devices.stereo.left.name, devices.stereo.right.name)
        audit = safety_audit(result.insert_steps, hazard_windows(records, devices.leds, result.references, cameras))
    report = build_report(config, seed, result, records, truth, audit)
    if recorder is not None:
        recorder.save()
    if out_dir is not None:
        write_report(out_dir, report, result.snapshots)
    return report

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

__all__ = ["run_procedure"]


def run_procedure(config: DeviceConfig, seed: int, faults: list[Any] = (), out_dir: str | Path | None = None,
                  record_dir: str | Path | None = None, cache: Any = None, frames: Any = None) -> dict[str, Any]:
    """Run once; returns the report (also written to `out_dir`/report.json with frames when given).
    `record_dir` records every stereo grab for the replay backend; `cache`/`frames` are shared
    render and frame caches."""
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

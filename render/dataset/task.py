"""One sample as an independent task: draw its parameters, render it, encode its files.

Runs in a worker process (local pool or Dask). Dr.Jit is limited to one thread per worker: its
multi-threaded LLVM reductions add floats in a varying order (measured: the same band rendered
twice with 2 threads differs in the last bits), so one thread is what makes a sample's bytes
depend on its seed alone. Parallelism comes from running samples side by side.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from scenes import Scene

from .manifest import Record
from .vary import MAX_ATTEMPTS, Vary, draw, parameter_stream

__all__ = ["SampleTask", "SampleResult", "realise", "render_sample", "DRJIT_THREADS"]

DRJIT_THREADS = 1


@dataclass(frozen=True)
class SampleTask:
    """Sample `index` (folder `id`) of a dataset: its seed, the base scene (plain data) and the ranges."""

    index: int
    id: str
    seed: int
    scene: dict[str, Any]
    vary: tuple[Vary, ...]
    generator: dict[str, str]
    #: Metered exposure (fraction of the full well, `render.capture.capture`), or the scene's.
    auto_exposure: float | None = None


@dataclass(frozen=True)
class SampleResult:
    """A rendered (or skipped) sample: its manifest record without file hashes, and its files."""

    record: Record
    files: dict[str, bytes]


def realise(task: SampleTask) -> tuple[Scene | None, dict[str, Any], int, str | None]:
    """The sample's scene (its `render.seed` set to the sample seed), the drawn parameters, the
    number of draws and, when no draw gives a valid scene in `MAX_ATTEMPTS`, None and the last reason."""
    base = Scene.from_data(task.scene).with_overrides(paths={"render.seed": task.seed})
    rng = parameter_stream(task.seed)
    reason = None
    for attempt in range(1, MAX_ATTEMPTS + 1):
        parameters = draw(task.vary, rng)
        try:
            return base.with_overrides(**parameters), parameters, attempt, None
        except ValueError as err:
            reason = str(err)
        if not task.vary:
            break
    return None, parameters, attempt, reason


def _bit_depths(scene) -> dict[str, int]:
    from render.capture import camera_sensor
    from render.sensors import TofCamera

    depths = {}
    for camera in scene.all_cameras():
        sensor = camera_sensor(scene, camera)
        depths[camera.name] = 16 if isinstance(sensor, TofCamera) else sensor.emva.bit_depth
    return depths


def render_sample(task: SampleTask) -> SampleResult:
    """Render one sample (see the module docstring)."""
    from render.backend import dr
    from render.capture import capture

    from .layout import sample_files

    dr.set_thread_count(DRJIT_THREADS)
    start = time.perf_counter()
    scene, parameters, attempts, reason = realise(task)
    record = dict(id=task.id, index=task.index, seed=task.seed, parameters=parameters, attempts=attempts)
    if scene is None:
        return SampleResult(Record(**record, status="skipped", reason=reason), {})
    result = capture(scene, task.seed, auto_exposure=task.auto_exposure)
    files = sample_files(result, sample_id=task.id, index=task.index, parameters=parameters, attempts=attempts,
                         bit_depths=_bit_depths(scene), generator=task.generator)
    info = {"render_s": time.perf_counter() - start, "code_version": result.stats["code_version"],
            "interactions": result.stats["interactions"]}
    return SampleResult(Record(**record, status="ok", info=info), files)

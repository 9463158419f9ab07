"""Backend registry: builds the devices a `DeviceConfig` names, so swapping the simulator for
recorded data or a real driver is a change of `backend:` in the YAML file.

A backend is a factory `factory(context) -> device` registered under a device kind (`stereo`,
`leds`, `polarizer`, `robot`, `watchdog`, `tof`, `swir_tof`) and a name. Built-in: `mock` for every
kind, `replay` for `stereo` and `swir_tof`. A configuration builds only the devices it has sections
for: paper 2's device has `stereo`, `polarizer` and `robot` (and optionally `tof`), paper 1's the
`swir_tof` rig (a SWIR and a TOF camera with their registration) and no robot.
A real driver package calls `register_backend("robot", "zaber", make_robot)`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .clock import SimClock
from .config import DeviceConfig

__all__ = ["BuildContext", "Devices", "available_backends", "build_devices", "load_calibration", "register_backend"]

KINDS = ("watchdog", "leds", "polarizer", "robot", "stereo", "tof", "swir_tof")  # build order: later kinds may use earlier ones
#: Kinds a configuration may leave out (its section is None).
OPTIONAL_KINDS = ("polarizer", "robot", "stereo", "tof", "swir_tof")


@dataclass
class BuildContext:
    """What a factory gets: the configuration, the clock, the devices built so far, a seed
    sequence for its random streams, and (for mocks) the shared world, render and frame caches."""

    config: DeviceConfig
    clock: SimClock
    seed: np.random.SeedSequence
    built: dict[str, Any] = field(default_factory=dict)
    cache: Any = None
    frames: Any = None
    _world: Any = None

    def world(self):
        """The simulated patient (made on first use)."""
        if self._world is None:
            from .mock.world import World

            self._world = World(self.config.load_scene())
        return self._world


@dataclass
class Devices:
    """The built devices, the clock they share, and (when simulated) the world and fault injector;
    `tof` is None when the configuration has no TOF camera."""

    stereo: Any
    leds: Any
    polarizer: Any
    robot: Any
    watchdog: Any
    clock: SimClock
    world: Any = None
    injector: Any = None
    tof: Any = None
    swir_tof: Any = None

    def fault_targets(self) -> dict[str, Any]:
        """Devices faults may be injected into, by name (the TOF camera as `tof`, paper 1's rig as
        `swir_tof`, its cameras as `swir` and `tof`)."""
        targets = {name: device for name, device in (("leds", self.leds), ("polarizer", self.polarizer),
                                                     ("robot", self.robot), ("stereo", self.stereo))
                   if device is not None}
        for camera in (getattr(self.stereo, "left", None), getattr(self.stereo, "right", None)):
            if camera is not None:
                targets[camera.name] = camera
        if self.tof is not None:
            targets["tof"] = self.tof
        if self.swir_tof is not None:
            targets.update(swir_tof=self.swir_tof, swir=self.swir_tof.swir, tof=self.swir_tof.tof)
        return targets


_FACTORIES: dict[str, dict[str, Callable[[BuildContext], Any]]] = {kind: {} for kind in KINDS}


def register_backend(kind: str, name: str, factory: Callable[[BuildContext], Any]) -> None:
    """Make `factory` available as `backend: name` for devices of `kind`."""
    if kind not in _FACTORIES:
        raise ValueError(f"kind: must be one of {list(KINDS)}, got {kind!r}")
    _FACTORIES[kind][name] = factory


def available_backends() -> dict[str, list[str]]:
    return {kind: sorted(names) for kind, names in _FACTORIES.items()}


def _require_mock(context: BuildContext, kind: str, cls: type, needed_by: str) -> Any:
    device = context.built[kind]
    if not isinstance(device, cls):
        raise ValueError(f"{needed_by}: the mock backend simulates the {kind} it images, so {kind}.backend must be "
                         f"'mock' too (got {type(device).__name__})")
    return device


def _render_cache(context: BuildContext):
    """The render cache the mock cameras share (a fresh `RenderCache` unless one was given)."""
    if context.cache is None:
        from .mock.render_cache import RenderCache

        context.cache = RenderCache()
    return context.cache


def _mock_watchdog(context: BuildContext):
    from .mock.watchdog import MockWatchdog

    return MockWatchdog(context.clock, context.config.watchdog.timeout_s)


def _mock_leds(context: BuildContext):
    from .mock.leds import MockLedDriver

    scene = context.world().rest_scene
    leds = MockLedDriver(context.clock, context.config.leds, tuple(led.name for led in scene.leds),
                         tuple(led.radiant_intensity_mW_sr for led in scene.leds))
    context.built["watchdog"].on_expire(leds.fail_safe)
    return leds


def _mock_polarizer(context: BuildContext):
    from .mock.polarizer import MockPolarizer

    scene = context.world().rest_scene
    angles = {c.polarizer_deg for c in scene.all_cameras() if c.kind != "tof"}  # a TOF camera sits outside it
    initial = context.config.polarizer.angle_deg
    if initial is None:
        if len(angles) != 1 or None in angles:
            raise ValueError("polarizer.angle_deg: the scene's cameras have no single polariser angle; give one")
        initial = angles.pop()
    return MockPolarizer(context.clock, context.config.polarizer, initial)


def _mock_robot(context: BuildContext):
    from .mock.robot import MockRobot

    robot = MockRobot(context.clock, context.world(), context.config.robot)
    context.built["watchdog"].on_expire(robot.fail_safe)
    return robot


def _mock_stereo(context: BuildContext):
    from .mock.camera import MockCamera, MockStereoRig
    from .mock.leds import MockLedDriver
    from .mock.polarizer import MockPolarizer
    from .mock.robot import MockRobot

    settings = context.config.stereo
    leds = _require_mock(context, "leds", MockLedDriver, "stereo.backend")
    polarizer = _require_mock(context, "polarizer", MockPolarizer, "stereo.backend")
    robot = _require_mock(context, "robot", MockRobot, "stereo.backend")
    world = context.world()
    pairs = {p.name: p for p in world.rest_scene.stereo_pairs}
    if settings.pair not in pairs:
        raise ValueError(f"stereo.pair: must name one of the scene's stereo pairs {sorted(pairs)}, got {settings.pair!r}")
    left_cam, right_cam = pairs[settings.pair].cameras()
    cache = _render_cache(context)
    seeds = [int(s.generate_state(1)[0]) for s in context.seed.spawn(2)]
    cameras = [MockCamera(context.clock, world, leds, polarizer, robot, cam.name, settings, cache, s, context.frames)
               for cam, s in zip((left_cam, right_cam), seeds)]
    return MockStereoRig(context.clock, *cameras)


def _mock_tof(context: BuildContext):
    from .mock.tof import MockTofCamera

    noise_seed = int(context.seed.spawn(1)[0].generate_state(1)[0])  # spawned after the stereo's streams
    return MockTofCamera(context.clock, context.world(), context.config.tof, _render_cache(context), noise_seed)


def load_calibration(path):
    """A stored SWIR-TOF registration (`device.hal.SwirTofCalibration` as JSON)."""
    import json
    from pathlib import Path

    from .hal import SwirTofCalibration

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"swir_tof.calibration_file: no such file {path.name!r} (make one: veinbench device calibrate)")
    return SwirTofCalibration.from_dict(json.loads(path.read_text(encoding="utf-8"))["calibration"])


def _mock_swir_tof(context: BuildContext):
    from .mock.camera import MockCamera
    from .mock.leds import MockLedDriver
    from .mock.swir_tof import MockSwirTofRig
    from .mock.tof import MockTofCamera

    settings = context.config.swir_tof
    leds = _require_mock(context, "leds", MockLedDriver, "swir_tof.backend")
    world = context.world()
    kinds = {c.name: c.kind for c in world.rest_scene.all_cameras()}
    if kinds.get(settings.swir.camera) not in ("swir", "nir"):
        raise ValueError(f"swir_tof.swir.camera: must name one of the scene's SWIR/NIR cameras "
                         f"{sorted(n for n, k in kinds.items() if k in ('swir', 'nir'))}, got {settings.swir.camera!r}")
    cache = _render_cache(context)
    swir_seed, tof_seed, rig_seed = (int(s.generate_state(1)[0]) for s in context.seed.spawn(3))
    swir = MockCamera(context.clock, world, leds, None, None, settings.swir.camera, settings.swir, cache, swir_seed,
                      context.frames)
    tof = MockTofCamera(context.clock, world, settings.tof, cache, tof_seed)
    stored = None if settings.calibration_file is None else load_calibration(context.config.resolve(settings.calibration_file))
    return MockSwirTofRig(context.clock, world, swir, tof, settings, stored, rig_seed)


def _replay_swir_tof(context: BuildContext):
    from .replay.swir_tof import ReplaySwirTofRig

    dataset = context.config.swir_tof.dataset
    if dataset is None:
        raise ValueError("swir_tof.dataset: the replay backend needs the folder of a recording (veinbench device run --record)")
    return ReplaySwirTofRig(context.clock, context.config.resolve(dataset))


def _replay_stereo(context: BuildContext):
    from .replay.stereo import ReplayStereoRig

    dataset = context.config.stereo.dataset
    if dataset is None:
        raise ValueError("stereo.dataset: the replay backend needs the folder of a recording (veinbench device run --record)")
    return ReplayStereoRig(context.clock, context.config.resolve(dataset))


for _kind, _factory in (("watchdog", _mock_watchdog), ("leds", _mock_leds), ("polarizer", _mock_polarizer),
                        ("robot", _mock_robot), ("stereo", _mock_stereo), ("tof", _mock_tof),
                        ("swir_tof", _mock_swir_tof)):
    register_backend(_kind, "mock", _factory)
register_backend("stereo", "replay", _replay_stereo)
register_backend("swir_tof", "replay", _replay_swir_tof)


def build_devices(config: DeviceConfig, seed: int, faults: list[Any] = (), cache: Any = None,
                  frames: Any = None) -> Devices:
    """Build every device of `config` (random streams from `seed`) and schedule `faults`; mocks
    share the render `cache` and the `frames` cache when given."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise ValueError(f"seed: must be an integer in [0, 2**63), got {seed!r}")
    clock = SimClock()
    context = BuildContext(config, clock, np.random.SeedSequence(int(seed)), cache=cache, frames=frames)
    for kind in KINDS:
        section = getattr(config, kind)
        if section is None and kind in OPTIONAL_KINDS:
            context.built[kind] = None
            continue
        name = section.backend
        factory = _FACTORIES[kind].get(name)
        if factory is None:
            raise ValueError(f"{kind}.backend: must be one of {sorted(_FACTORIES[kind])}, got {name!r}")
        context.built[kind] = factory(context)
    devices = Devices(*(context.built[k] for k in ("stereo", "leds", "polarizer", "robot", "watchdog")), clock,
                      context._world, tof=context.built["tof"], swir_tof=context.built["swir_tof"])
    if faults:
        from .mock.injector import FaultInjector

        devices.injector = FaultInjector(clock, devices.fault_targets(), context._world, list(faults))
    return devices

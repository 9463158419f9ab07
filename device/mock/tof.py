"""Mock AMCW time-of-flight camera (paper 1's SR4000) whose frames are rendered from the scene.

A grab renders (once per arm offset and modulation frequency, through `RenderCache`) the world's
scene as the camera's own modulated source lights it — radiance and the phasor of every light
path's optical length at the modulation frequency, so light that scattered under the skin biases
the phase as on real skin — and measures it with the sensor file's 4-tap model
(`render.sensors.TofCamera.measure`): shot, read and quantisation noise, tap saturation and the
phase → distance → xyz conversion. The integration time and the noise act after rendering, so
changing the integration time never re-renders. The scene's LEDs are unmodulated and taken as
rejected by the demodulation (as in `render.capture`).

Timing (ASSUMPTION, see `TofSettings`): a grab triggers at once; the frame integrates its phase
samples one after another, then reads out and transfers 6 bytes per pixel. Frame k draws its
noise from `default_rng([noise_seed, k])`. Faults are `MockCamera`'s (`CameraFaults`, `Link`):
dropped frames and timeouts make `grab` raise `DeviceTimeout` after the timeout, a disconnect
cuts the link, saturated exposure pins the integration time at 4× the set one (within the
sensor's longest); and its own: multipath (`tof_multipath`: pixels at the limb's silhouette mix
the limb's and the table's returns, their distances a blend of the two: flying pixels), and a
trigger lagging the rig's
(`timing_skew`, see `device.mock.swir_tof`). Every frame's truth (which pixels a fault corrupted,
which taps saturated) is kept in `truth` by frame id, out of the procedure's sight.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import binary_dilation, maximum_filter, minimum_filter

from device.clock import SimClock
from device.config import TofSettings
from device.hal import DeviceTimeout, TofFrame
from render.capture import camera_sensor, cap_phasor, quadrature_bands
from render.sensors import TofCamera as TofSensor

from .camera import SATURATION_EXPOSURE_FACTOR, CameraFaults, render_seed
from .link import Link
from .render_cache import CachedRender, RenderCache, TofLighting
from .world import World

__all__ = ["MockTofCamera", "BYTES_PER_PIXEL"]

#: Distance, amplitude and confidence images, uint16 each (research/sensors.md §2 [R1]).
BYTES_PER_PIXEL = 6
#: Largest relative excess of a kernel render's |phasor| over its dc scaled back (measured: 3.7e-5
#: on 6 pixels of the fernandez2017-forearm TOF view; larger is refused by the sensor model).
KERNEL_PHASOR_SLACK = 1e-4
#: Speed of light, mm/s.
C_MM_S = 299_792_458e3
#: A pixel whose 3x3 neighbourhood spans more (noise-free) distance than this sees the limb's edge (mm).
EDGE_JUMP_MM = 15.0
#: Pixels (TOF px) on either side of the edge a multipath fault corrupts.
MULTIPATH_BAND_PX = 1


class MockTofCamera:
    """Implements `device.hal.TofCamera` for the scene's TOF camera `settings.camera`."""

    def __init__(self, clock: SimClock, world: World, settings: TofSettings, cache: RenderCache,
                 noise_seed: int) -> None:
        cameras = {c.name: c for c in world.rest_scene.all_cameras()}
        tofs = sorted(name for name, c in cameras.items() if c.kind == "tof")
        if settings.camera not in tofs:
            raise ValueError(f"tof.camera: must name one of the scene's TOF cameras {tofs}, got {settings.camera!r}")
        self.clock = clock
        self.world = world
        self.settings = settings
        self.cache = cache
        self.noise_seed = int(noise_seed)
        self.name = settings.camera
        self.index = [c.name for c in world.rest_scene.all_cameras()].index(self.name)
        self.link = Link(self.name)
        self.faults = CameraFaults()
        sensor: TofSensor = camera_sensor(world.rest_scene, cameras[self.name])  # refuses a non-TOF sensor file
        self._sensor = sensor
        self.bands_nm = quadrature_bands(sensor.illumination.spectrum, sensor.filter, sensor.emva.qe,
                                         len(world.rest_scene.render.bands_nm))
        self._renders: dict[tuple, CachedRender] = {}
        self.truth: dict[int, dict] = {}
        self.frame_id = 0
        self.integration_s = self._snap_integration(settings.integration_time_s or cameras[self.name].exposure_s,
                                                    "tof.integration_time_s")
        frequency = settings.modulation_frequency_hz or sensor.modulation_frequency_hz
        self._sensor = self._with_frequency(self._snap_frequency(frequency, "tof.modulation_frequency_hz"))

    # -- settings ---------------------------------------------------------------------------------
    def open(self) -> None:
        self.link.open()

    def close(self) -> None:
        self.link.close()

    def integration_range_s(self) -> tuple[float, float]:
        """Shortest and longest integration time (s): 0.300 ms + N × 0.100 ms, N = 0 … max register."""
        sensor = self._sensor
        return sensor.integration_time_s(0), sensor.integration_time_s(sensor.max_integration_register)

    def supported_frequencies_hz(self) -> tuple[float, ...]:
        return tuple(f * 1e6 for f in self._sensor.allowed_modulation_mhz)

    def _snap_integration(self, integration_s: float, name: str) -> float:
        lo, hi = self.integration_range_s()
        if not lo <= integration_s <= hi:
            raise ValueError(f"{name}: must be in [{lo:g}, {hi:g}] s, got {integration_s:g}")
        return self._sensor.integration_time_s(self._sensor.nearest_integration_register(integration_s))

    def _snap_frequency(self, frequency_hz: float, name: str) -> float:
        supported = self.supported_frequencies_hz()
        if not min(supported) <= frequency_hz <= max(supported):
            raise ValueError(f"{name}: must be in [{min(supported):g}, {max(supported):g}] Hz, got {frequency_hz:g}")
        return min(supported, key=lambda f: abs(f - frequency_hz))

    def _with_frequency(self, frequency_hz: float) -> TofSensor:
        return self._sensor.model_copy(update={"modulation_frequency_mhz": frequency_hz / 1e6})

    def set_integration_time(self, integration_s: float) -> float:
        self.link.require()
        self.integration_s = self._snap_integration(integration_s, "integration_s")
        return self.integration_s

    def set_modulation_frequency(self, frequency_hz: float) -> float:
        self.link.require()
        self._sensor = self._with_frequency(self._snap_frequency(frequency_hz, "frequency_hz"))
        return self._sensor.modulation_frequency_hz

    @property
    def modulation_frequency_hz(self) -> float:
        return self._sensor.modulation_frequency_hz

    # -- timing -----------------------------------------------------------------------------------
    def effective_integration_s(self) -> float:
        """Integration time in force now (a saturation fault pins it at 4× the set one)."""
        if self.clock.now < self.faults.saturate_until:
            return min(self.integration_range_s()[1], SATURATION_EXPOSURE_FACTOR * self.integration_s)
        return self.integration_s

    def acquisition_s(self) -> float:
        """Trigger to the end of the last phase sample's integration."""
        return self.settings.samples_per_frame * self.effective_integration_s()

    def latency_s(self) -> float:
        """Trigger to frame delivered: integration + readout + transfer."""
        pixels = self._sensor.camera.width * self._sensor.camera.height
        transfer = BYTES_PER_PIXEL * pixels / self.settings.link_bytes_per_s
        return self.acquisition_s() + self.settings.readout_s + transfer

    # -- imaging ----------------------------------------------------------------------------------
    def render(self) -> CachedRender:
        """The render for the present arm offset and modulation frequency (made once per state)."""
        key = (tuple(np.round(self.world.arm_offset_mm, 9)), self.modulation_frequency_hz)
        if key not in self._renders:
            scene = self.world.scene()
            illumination = self._sensor.illumination
            lighting = TofLighting(illumination.radiant_intensity_w_sr, illumination.half_angle_deg,
                                   self.modulation_frequency_hz)
            self._renders[key] = self.cache.get(scene, scene.all_cameras()[self.index], self.bands_nm,
                                                self.settings.spp, render_seed(self.settings.render_seed, self.index),
                                                tof=lighting, estimator=self.settings.estimator)
        return self._renders[key]

    def capture(self, trigger_s: float) -> TofFrame:
        """Measure a frame whose integration starts at `trigger_s` (the state then) without
        advancing time: the cached phasors through the 4-tap model with fresh noise."""
        integration = self.effective_integration_s()
        entry = self.render()
        self.frame_id += 1
        dc = entry.radiance.astype(np.float64)
        capped = [self._cap(d, r, i) for d, r, i in zip(dc, entry.phasor_re.astype(np.float64),
                                                        entry.phasor_im.astype(np.float64))]
        rng = np.random.default_rng([self.noise_seed, self.frame_id])  # fresh noise, reproducible per frame
        raw = self._sensor.measure(dc, np.stack([c[0] for c in capped]), np.stack([c[1] for c in capped]),
                                   self.bands_nm, self._sensor.nearest_integration_register(integration), rng)
        metadata = {"camera": self.name, "sensor": self._sensor.name, "bands_nm": list(map(float, self.bands_nm)),
                    "integration_register": raw.metadata["integration_register"],
                    "unambiguous_range_mm": raw.metadata["unambiguous_range_mm"], "spp": self.settings.spp,
                    "estimator": self.settings.estimator, "acquisition_s": self.acquisition_s()}
        distance, xyz = raw.distance_mm, raw.xyz_mm
        corrupted = np.zeros(distance.shape, bool)
        if self.clock.now < self.faults.multipath_until:
            distance, xyz, corrupted = self._flying_pixels(distance, xyz, self._render_distance_mm(entry), rng)
        self.truth[self.frame_id] = {"trigger_s": trigger_s, "arm_offset_mm": self.world.arm_offset_mm.tolist(),
                                     "corrupted": corrupted, "saturated": np.asarray(raw.saturated, bool)}
        return TofFrame(distance, raw.amplitude_dn, raw.confidence, xyz,
                        trigger_s + self.acquisition_s(), self.frame_id, self.modulation_frequency_hz, integration,
                        float(np.mean(raw.saturated)), metadata)

    def _cap(self, dc: np.ndarray, re: np.ndarray, im: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`render.capture.cap_phasor`; for a kernel render also |P| scaled to the dc where it
        exceeds it by up to `KERNEL_PHASOR_SLACK` (the product of its tabulated shadow profiles
        and float32 storage)."""
        re, im = cap_phasor(dc, re, im)
        if self.settings.estimator == "kernel":
            magnitude = np.hypot(re, im)
            over = (magnitude > dc) & (magnitude <= dc * (1 + KERNEL_PHASOR_SLACK))
            scale = np.where(over, dc / np.where(over, magnitude, 1.0), 1.0)
            re, im = re * scale, im * scale
        return re, im

    def _render_distance_mm(self, entry: CachedRender) -> np.ndarray:
        """The noise-free distance of the render (phase of the band-summed phasor), mm."""
        phase = np.angle(entry.phasor_re.astype(np.float64).sum(axis=0) + 1j * entry.phasor_im.astype(np.float64).sum(axis=0))
        return np.mod(phase, 2 * np.pi) * C_MM_S / (4 * np.pi * self.modulation_frequency_hz)

    @staticmethod
    def _flying_pixels(distance: np.ndarray, xyz: np.ndarray, true_mm: np.ndarray, rng: np.random.Generator
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Multipath at the limb's edge: every pixel within `MULTIPATH_BAND_PX` of a jump of the
        noise-free distance `true_mm` gets a blend (uniform weight in [0.2, 0.8]) of the nearest and
        farthest true distance of its 5x5 neighbourhood, along its own ray. Returns (distance, xyz,
        corrupted mask)."""
        finite = np.where(np.isfinite(distance), distance, np.nan)
        near = minimum_filter(true_mm, size=5)
        far = maximum_filter(true_mm, size=5)
        jump = (maximum_filter(true_mm, size=3) - minimum_filter(true_mm, size=3)) > EDGE_JUMP_MM
        band = binary_dilation(jump, iterations=MULTIPATH_BAND_PX) & np.isfinite(finite)
        weight = rng.uniform(0.2, 0.8, distance.shape)
        blended = np.where(band, near + weight * (far - near), distance)
        with np.errstate(invalid="ignore", divide="ignore"):  # pixels without a distance stay NaN
            ratio = np.where(band, blended / distance, 1.0)
            moved = (xyz * ratio[..., None]).astype(xyz.dtype)
        return blended.astype(distance.dtype), moved, band

    def grab(self, timeout_s: float) -> TofFrame:
        """The next frame; DeviceTimeout after `timeout_s` (dropped frame, timeout fault, or a
        frame that would arrive too late)."""
        self.link.require()
        if not timeout_s > 0 or not math.isfinite(timeout_s):
            raise ValueError(f"timeout_s: must be > 0 s and finite, got {timeout_s}")
        self.faults.check(self.clock, timeout_s, self.name)
        latency = self.latency_s()
        if latency > timeout_s:
            self.clock.advance(timeout_s)
            raise DeviceTimeout(self.name, f"frame takes longer than the {timeout_s:g} s timeout")
        frame = self.capture(self.clock.now)
        self.clock.advance(latency)
        return frame


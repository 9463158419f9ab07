"""LEDs as point emitters with a cos^m beam, for next-event estimation from the skin surface.

Every diode of every array is one point light: position (mm), optical axis, on-axis radiant
intensity I0 (W/sr) and beam exponent m, so I(θ) = I0 cos^m θ. A diffuser widens the beam: its
full diffusion angle is taken as a second half-intensity half-angle added in quadrature to the
LED's (a Gaussian-beam approximation), at the holographic diffuser's transmission (0.9, research/
sensors.md §7) and with the total power conserved, I0' = I0 T (m' + 1)/(m + 1).
Each diode also carries its polariser axis (a unit vector perpendicular to its optical axis) when
the array has a polariser.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from render.backend import dr, mi

#: Transmission of a holographic light-shaping diffuser (85–92 %, research/sensors.md §7).
DIFFUSER_TRANSMISSION = 0.9


def cos_exponent(half_angle_deg: float) -> float:
    """Exponent m with cos^m(half_angle) = 1/2."""
    return math.log(0.5) / math.log(math.cos(math.radians(half_angle_deg)))


def polarizer_axis(direction: np.ndarray, angle_deg: float) -> np.ndarray:
    """Transmission axis of a linear polariser across a beam along `direction` (unit, (..., 3)):
    the world x axis projected perpendicular to the beam (world y if the beam is along x),
    turned by `angle_deg` about the beam."""
    direction = np.asarray(direction, float)
    ref = np.where(np.abs(direction[..., :1]) > 0.99, [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    e1 = ref - np.sum(ref * direction, -1, keepdims=True) * direction
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(direction, e1)
    a = math.radians(angle_deg)
    return math.cos(a) * e1 + math.sin(a) * e2


@dataclass(frozen=True)
class PointLights:
    """All diodes of a rig, as NumPy arrays (N diodes)."""

    positions_mm: np.ndarray
    axes: np.ndarray
    intensity_w_sr: np.ndarray
    exponent: np.ndarray
    polarizer_axes: np.ndarray | None  # (N, 3) or None: unpolarised

    @property
    def count(self) -> int:
        return len(self.positions_mm)

    @classmethod
    def from_led_arrays(cls, leds) -> "PointLights":
        """From `scenes.LedArray`s (all polarised or none)."""
        if not leds:
            raise ValueError("leds: the scene needs at least one LED array to render a camera image")
        polarised = {led.polarizer_deg is not None for led in leds}
        if len(polarised) > 1:
            raise ValueError("leds[*].polarizer_deg: give a polariser on every LED array or on none")
        pos, axes, i0, m, pol = [], [], [], [], []
        for led in leds:
            p = led.diode_positions_mm()
            d = led.diode_directions()
            half = led.half_angle_deg
            intensity = led.radiant_intensity_mW_sr * 1e-3
            m_led = cos_exponent(half)
            if led.diffuser_deg is not None:
                half = min(math.hypot(half, led.diffuser_deg / 2), 89.0)
                m_new = cos_exponent(half)
                intensity *= DIFFUSER_TRANSMISSION * (m_new + 1) / (m_led + 1)
                m_led = m_new
            pos.append(p)
            axes.append(d)
            i0.append(np.full(len(p), intensity))
            m.append(np.full(len(p), m_led))
            if led.polarizer_deg is not None:
                pol.append(polarizer_axis(d, led.polarizer_deg))
        return cls(np.concatenate(pos), np.concatenate(axes), np.concatenate(i0), np.concatenate(m),
                   np.concatenate(pol) if pol else None)

    @classmethod
    def single(cls, position_mm, axis, intensity_w_sr: float, half_angle_deg: float) -> "PointLights":
        """One unpolarised diode (e.g. a TOF camera's own illumination)."""
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        return cls(np.asarray([position_mm], float), axis[None], np.array([intensity_w_sr]),
                   np.array([cos_exponent(half_angle_deg)]), None)


class LightSampler:
    """Dr.Jit side of `PointLights`: pick one diode uniformly and evaluate its irradiance."""

    def __init__(self, lights: PointLights):
        self.lights = lights
        f32 = lambda a: mi.Float(np.ascontiguousarray(a, dtype=np.float32))  # noqa: E731
        self._pos = [f32(lights.positions_mm[:, k]) for k in range(3)]
        self._axis = [f32(lights.axes[:, k]) for k in range(3)]
        self._i0 = f32(lights.intensity_w_sr)
        self._m = f32(lights.exponent)
        self._pol = None if lights.polarizer_axes is None else [f32(lights.polarizer_axes[:, k]) for k in range(3)]
        dr.make_opaque(*self._pos, *self._axis, self._i0, self._m)
        if self._pol:
            dr.make_opaque(*self._pol)
        self.count = lights.count

    @dr.syntax
    def irradiance_sum(self, x, normal, weight_fn):
        """Σ over every diode of weight_fn(direction, cos_to_normal) × irradiance (W/mm²) at
        surface points x with outward normal `normal` (a symbolic loop over the diodes), and the
        mean LED distance (mm) weighted by the same terms: the path a time-of-flight phasor of
        the sum travels outside the skin (0 where nothing arrives)."""
        total = dr.zeros(mi.Float, dr.width(x))
        far = dr.zeros(mi.Float, dr.width(x))
        i = mi.UInt32(0)
        while i < self.count:
            pos = mi.Vector3f(*[dr.gather(mi.Float, c, i) for c in self._pos])
            axis = mi.Vector3f(*[dr.gather(mi.Float, c, i) for c in self._axis])
            to_light = pos - x
            dist = dr.norm(to_light)
            direction = to_light / dist
            cos_emit = dr.maximum(-dr.dot(direction, axis), 0.0)
            cos_a = dr.dot(direction, normal)
            intensity = dr.gather(mi.Float, self._i0, i) * dr.power(cos_emit, dr.gather(mi.Float, self._m, i))
            e = dr.select(cos_a > 0, intensity * cos_a / (dist * dist), 0.0)
            weighted = dr.select(cos_a > 0, weight_fn(direction, cos_a) * e, 0.0)
            total += weighted
            far += weighted * dist
            i += 1
        return total, dr.select(total > 0, far / total, 0.0)

    def sample(self, x, u):
        """Choose diode floor(u·N) for points x: returns (direction to it, distance mm, intensity
        towards x in W/sr divided by the pick probability 1/N, its polariser axis or None)."""
        index = mi.UInt32(dr.minimum(mi.UInt32(u * self.count), self.count - 1))
        pos = mi.Vector3f(*[dr.gather(mi.Float, c, index) for c in self._pos])
        axis = mi.Vector3f(*[dr.gather(mi.Float, c, index) for c in self._axis])
        to_light = pos - x
        dist = dr.norm(to_light)
        direction = to_light / dist
        cos_emit = dr.maximum(-dr.dot(direction, axis), 0.0)
        m = dr.gather(mi.Float, self._m, index)
        intensity = dr.gather(mi.Float, self._i0, index) * dr.power(cos_emit, m) * self.count
        pol = None if self._pol is None else mi.Vector3f(*[dr.gather(mi.Float, c, index) for c in self._pol])
        return direction, dist, intensity, pol

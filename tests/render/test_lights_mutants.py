"""`render.lights` against the point-source law written here (issue 16): E = I0 cos^m θ cos a / r²
from each diode (θ off its axis, a off the surface normal, nothing behind the diode or below the
surface horizon), and the polariser axes of many beams at once. The image tests place their points
near the beam axes, so an intensity that ignored the beam angle passed them.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

import scenes
from render.backend import mi
from render.lights import LightSampler, PointLights, cos_exponent, polarizer_axis


def point_law(points, normal, pos, axis, i0, half):
    """Σ_k I0 cos^m θ cos a / r² and the same-weighted mean distance, from the definition."""
    total, far = np.zeros(len(points)), np.zeros(len(points))
    for p, ax, i, h in zip(pos, axis, i0, half):
        m = math.log(0.5) / math.log(math.cos(math.radians(h)))
        to = p - points
        r = np.linalg.norm(to, axis=1)
        w = to / r[:, None]
        cos_t = -(w @ ax)
        cos_a = w @ normal
        e = np.where((cos_t > 0) & (cos_a > 0), i * np.clip(cos_t, 0, None) ** m * cos_a / r**2, 0.0)
        total += e
        far += e * r
    return total, np.where(total > 0, far / np.where(total > 0, total, 1), 0.0)


def test_irradiance_follows_the_beam_angle_and_is_zero_behind_a_diode():
    """Two diodes, one aimed down at the skin and one aimed up and away from it (so its rear half
    faces the skin): points from on-axis to 70° off it get I0 cos^m θ cos a / r² from the first and
    nothing from the second."""
    pos = np.array([[0.0, 0.0, 50.0], [10.0, 0.0, 30.0]])
    axis = np.array([[0.0, 0.0, -1.0], [0.0, 0.6, 0.8]])
    i0, half = np.array([0.5, 2.0]), np.array([20.0, 40.0])
    lights = PointLights(pos, axis, i0, np.array([cos_exponent(h) for h in half]), None)
    x = np.c_[np.linspace(0.0, 140.0, 57), np.linspace(0, 20.0, 57), np.zeros(57)]
    normal = np.array([0.0, 0.0, 1.0])
    total, dist = LightSampler(lights).irradiance_sum(
        mi.Vector3f(*x.T.astype(np.float32)), mi.Vector3f(0, 0, 1), lambda wi, cos_a: mi.Float(1.0))
    expected, expected_dist = point_law(x, normal, pos, axis, i0, half)
    assert expected[-1] < 1e-3 * expected[0]  # the far points are well off the first beam's axis
    np.testing.assert_allclose(np.array(total), expected, rtol=2e-5, atol=1e-12)
    np.testing.assert_allclose(np.array(dist), expected_dist, rtol=2e-5)
    assert np.all(np.isfinite(np.array(total)))


def test_sampled_diode_intensity_follows_the_beam_angle():
    """`sample` returns I0 cos^m θ × N towards x (N diodes, pick probability 1/N), 0 behind it."""
    pos = np.array([[0.0, 0.0, 50.0], [10.0, 0.0, 30.0]])
    axis = np.array([[0.0, 0.0, -1.0], [0.0, 0.6, 0.8]])
    lights = PointLights(pos, axis, np.array([0.5, 2.0]), np.array([cos_exponent(20.0), cos_exponent(40.0)]), None)
    x = np.array([[30.0, 5.0, 0.0], [30.0, 5.0, 0.0]])
    u = mi.Float([0.25, 0.75])  # diode 0, then diode 1
    wi, dist, intensity, pol = LightSampler(lights).sample(mi.Vector3f(*x.T.astype(np.float32)), u)
    cos_t = (50.0) / np.linalg.norm([30.0, 5.0, 50.0])
    np.testing.assert_allclose(np.array(intensity), [2 * 0.5 * cos_t ** cos_exponent(20.0), 0.0], rtol=2e-5)
    assert pol is None


def test_polariser_axes_of_many_beams_at_once_are_each_beams_own():
    """An (N, 3) array of beams gives, row by row, world x projected across that beam and turned
    about it (guards the projection's sum over the last axis)."""
    rng = np.random.default_rng(8)
    d = rng.normal(size=(12, 3))
    d[:, 2] = -np.abs(d[:, 2]) - 0.5
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    axes = polarizer_axis(d, 25.0)
    for beam, axis in zip(d, axes):
        e1 = np.array([1.0, 0.0, 0.0]) - beam[0] * beam
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(beam, e1)
        a = math.radians(25.0)
        np.testing.assert_allclose(axis, math.cos(a) * e1 + math.sin(a) * e2, atol=1e-12)


@pytest.mark.parametrize("half, diffuser", [(20.0, 40.0), (60.0, 2 * math.sqrt(88.5**2 - 60.0**2))])
def test_a_diffuser_widens_the_beam_in_quadrature_and_keeps_its_power_times_the_transmission(half, diffuser):
    """A diffuser of full angle D on a beam of half-intensity half-angle h: the new beam halves at
    √(h² + (D/2)²) (the module's Gaussian-beam rule; 88.5° in the second case, just inside the 89°
    clamp) and carries 0.9 × the radiant power, both measured here on the cos^m beam (the angle
    where I(θ) = I0/2, and ∫ I dΩ over the hemisphere by quadrature): guards the clamp
    `min(..., 89.0)` against 88.0, and the power factor (m' + 1)/(m + 1)."""
    led = scenes.LedArray(name="d", positions_mm=[[0.0, 0.0, 50.0]], direction=[0.0, 0.0, -1.0], peak_nm=940.0,
                          fwhm_nm=40.0, radiant_intensity_mW_sr=30.0, half_angle_deg=half, diffuser_deg=diffuser)
    lights = PointLights.from_led_arrays([led])
    i0, m = float(lights.intensity_w_sr[0]), float(lights.exponent[0])
    half_new = math.degrees(math.acos(0.5 ** (1 / m)))
    assert half_new == pytest.approx(math.hypot(half, diffuser / 2), abs=1e-6)

    def power(intensity, exponent):
        return quad(lambda t: intensity * math.cos(t) ** exponent * 2 * math.pi * math.sin(t), 0, math.pi / 2)[0]

    m_led = math.log(0.5) / math.log(math.cos(math.radians(half)))
    assert power(i0, m) == pytest.approx(0.9 * power(30e-3, m_led), rel=1e-6)

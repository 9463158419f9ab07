"""The `fast` skin interface term by term against Fresnel's equations and the GGX microfacet model
written here (issue 16): no render, so a wrong factor shows without Monte Carlo noise.

Fresnel (unpolarised): F = (r_s² + r_p²)/2 with r_s = (n1 cos θi − n2 cos θt)/(n1 cos θi + n2 cos θt),
r_p = (n1 cos θt − n2 cos θi)/(n1 cos θt + n2 cos θi), F = 1 past the critical angle.
GGX (Walter et al. 2007): D(m) = α²/(π cos⁴θm (α² + tan²θm)²), Smith G1(v) = 2/(1 + √(1 + α² tan²θv)),
the specular BRDF D G F/(4 cos θi cos θo).
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from render.backend import dr, mi
from render.lights import LightSampler, PointLights
from render.skin_interface import POLARIZER_T1, POLARIZER_T2, SkinSurface, hemispherical_transmittance

N_SKIN = 1.4
NORMAL = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])


def fresnel(cos_i: float, n1: float, n2: float) -> float:
    sin_t = n1 / n2 * math.sqrt(max(0.0, 1 - cos_i * cos_i))
    if sin_t >= 1:
        return 1.0
    cos_t = math.sqrt(1 - sin_t * sin_t)
    rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)
    rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i)
    return 0.5 * (rs * rs + rp * rp)


def t_air(mu: float) -> float:
    return 1 - fresnel(mu, 1.0, N_SKIN)


def t_skin(mu: float) -> float:
    return 1 - fresnel(mu, N_SKIN, 1.0)


def tbar_air() -> float:
    return 2 * quad(lambda mu: t_air(mu) * mu, 0, 1, epsabs=1e-12)[0]


def tbar_skin() -> float:
    mu_c = math.sqrt(1 - 1 / N_SKIN**2)  # no transmission below the critical cosine
    return 2 * quad(lambda mu: t_skin(mu) * mu, mu_c, 1, epsabs=1e-12)[0]


def surface(**lights) -> SkinSurface:
    light = PointLights.single(lights.get("position", [20.0, 0.0, 100.0]), lights.get("axis", [-0.2, 0.0, -1.0]),
                               lights.get("intensity", 0.5), lights.get("half_angle", 30.0))
    s = SkinSurface(LightSampler(light), mode="fast", roughness=lights.get("roughness", 0.3))
    s.set_index(N_SKIN)
    return s


def vec(v) -> mi.Vector3f:
    a = np.atleast_2d(np.asarray(v, np.float32))
    return mi.Vector3f(*a.T)


def test_hemispherical_transmittances_are_the_fresnel_integrals_on_each_side():
    """T̄ = 2∫(1 − F)μ dμ from air (smooth: Gauss–Legendre is exact to 1e-6) and from skin (through
    the critical-angle kink, integrated here piecewise): guards the quadrature's factors and the
    reciprocity n² T̄_skin = T̄_air the code uses on the skin side."""
    assert hemispherical_transmittance(N_SKIN) == pytest.approx(tbar_air(), rel=1e-5)
    s = surface()
    assert float(s._tbar_air[0]) == pytest.approx(tbar_air(), rel=1e-5)
    assert float(s._tbar_skin[0]) == pytest.approx(tbar_skin(), rel=1e-4)
    assert float(s.cone[0]) == pytest.approx(1 / N_SKIN**2, rel=1e-6)


def test_fast_exit_sends_the_fresnel_transmitted_share_out_diffusely():
    """Per unit Fresnel-weighted irradiance the exit radiance is T_skin(θb)/(π T̄_skin), and the
    reflected share 1 − T_skin(θb): 0 transmitted past the critical angle (θc = 45.6° at n = 1.4)."""
    s = surface()
    cos_b = np.array([1.0, 0.95, 0.8, 0.72, 0.70, 0.5, 0.1])
    out, reflected = s.fast_exit(mi.Float(cos_b.astype(np.float32)))
    expected = np.array([t_skin(c) for c in cos_b]) / (math.pi * tbar_skin())
    np.testing.assert_allclose(np.array(out), expected, rtol=2e-4, atol=1e-7)
    np.testing.assert_allclose(np.array(reflected), [1 - t_skin(c) for c in cos_b], rtol=1e-5, atol=1e-6)


def test_fast_entry_is_cosine_distributed_in_the_escape_cone_into_the_tissue():
    """sin²θ′ = u1/n² (uniform in the projected escape cone), azimuth 2π u2 about −n, into the
    tissue, and the returned weight T_skin(θ′); the camera path's entry weight is
    T_air(θc)·T_skin(θ′)·(1/n²)/T̄_air (the reciprocal of the exit's normalisation)."""
    s = surface()
    rng = np.random.default_rng(2)
    u1, u2 = rng.uniform(size=500), rng.uniform(size=500)
    normal = vec(np.tile(NORMAL, (500, 1)))
    d_in, weight = s.fast_entry(normal, mi.Float(u1.astype(np.float32)), mi.Float(u2.astype(np.float32)))
    d = np.array(d_in).reshape(3, -1).T
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-5)
    cos_t = -(d @ NORMAL)
    np.testing.assert_allclose(1 - cos_t**2, u1 / N_SKIN**2, atol=2e-5)
    # float32 near the critical angle, where T_skin is steep: 3e-4 absolute
    np.testing.assert_allclose(np.array(weight), [t_skin(c) for c in cos_t], rtol=2e-4, atol=3e-4)
    # the azimuth advances with u2: the tangential part turns by 2π Δu2
    tangential = d + cos_t[:, None] * NORMAL
    tangential /= np.linalg.norm(tangential, axis=1, keepdims=True)
    ref = tangential[0]
    cos_az = tangential @ ref
    np.testing.assert_allclose(cos_az, np.cos(2 * np.pi * (u2 - u2[0])), atol=2e-3)
    to_camera = np.array([0.0, 0.5, 0.8]) / np.linalg.norm([0.0, 0.5, 0.8])
    cos_c = float(to_camera @ NORMAL)
    x = vec(np.zeros((500, 3)))
    d2, w2 = s.enter(x, normal, vec(np.tile(to_camera, (500, 1))), mi.Float(u1.astype(np.float32)),
                     mi.Float(u2.astype(np.float32)))
    expected = t_air(cos_c) * np.array([t_skin(c) for c in cos_t]) / N_SKIN**2 / tbar_air()
    np.testing.assert_allclose(np.array(w2), expected, rtol=3e-4, atol=3e-4)
    np.testing.assert_allclose(np.array(s.camera_factor(x, normal, vec(np.tile(to_camera, (500, 1))))),
                               t_air(cos_c), rtol=1e-5)


def ggx_glare(x, normal, to_camera, led, axis, intensity, half_angle, alpha):
    """Specular radiance (W mm⁻² sr⁻¹) of one cos^m LED off a GGX surface of index N_SKIN."""
    wi = led - x
    dist = np.linalg.norm(wi)
    wi /= dist
    m_exp = math.log(0.5) / math.log(math.cos(math.radians(half_angle)))
    emit = max(-(wi @ axis), 0.0) ** m_exp * intensity
    h = wi + to_camera
    h /= np.linalg.norm(h)
    cos_h, cos_i, cos_o = h @ normal, wi @ normal, to_camera @ normal
    tan2 = lambda c: (1 - c * c) / (c * c)  # noqa: E731
    d = alpha**2 / (math.pi * cos_h**4 * (alpha**2 + tan2(cos_h)) ** 2)
    g1 = lambda c: 2 / (1 + math.sqrt(1 + alpha**2 * tan2(c)))  # noqa: E731
    f = fresnel(wi @ h, 1.0, N_SKIN)
    return d * g1(cos_i) * g1(cos_o) * f / (4 * cos_i * cos_o) * emit * cos_i / dist**2


@pytest.mark.parametrize("alpha, camera", [(0.3, [0.1, 0.05, 1.0]), (0.1, [-0.3, 0.2, 1.0]), (0.6, [0.6, -0.3, 0.7])])
def test_glare_of_one_led_is_the_ggx_microfacet_reflection(alpha, camera):
    """Unpolarised LED and camera: D·G·F/(4 cos θi cos θo) × the LED's irradiance I cos^m / r²;
    guards the microfacet factors, the half vector, the Fresnel cosine and the visibility test."""
    axis = np.array([-0.2, 0.0, -1.0]) / np.linalg.norm([-0.2, 0.0, -1.0])
    s = surface(roughness=alpha)
    to_camera = np.asarray(camera) / np.linalg.norm(camera)
    x = np.array([1.0, -2.0, 0.0])
    normal = np.array([0.0, 0.0, 1.0])
    value, dist = s.glare(vec(x), vec(normal), vec(to_camera), mi.Float(0.3))
    led = np.array([20.0, 0.0, 100.0])
    expected = ggx_glare(x, normal, to_camera, led, axis, 0.5, 30.0, alpha)
    assert float(np.array(value)[0]) == pytest.approx(expected, rel=2e-3)
    assert float(np.array(dist)[0]) == pytest.approx(np.linalg.norm(led - x), rel=1e-5)
    # seen from below the surface (camera behind it) there is no glare
    below, _ = s.glare(vec(x), vec(normal), vec(to_camera * [1, 1, -1]), mi.Float(0.3))
    assert float(np.array(below)[0]) == 0.0


def test_polarisers_pass_depolarised_light_with_their_mean_transmittance():
    """Each polariser passes unpolarised light with (T1 + T2)/2 (sheet polariser, T1 0.8, T2 8e-4);
    LED and camera polarisers both: its square."""
    t = (POLARIZER_T1 + POLARIZER_T2) / 2
    assert t == pytest.approx(0.4004)
    unpolarised = surface()
    assert unpolarised.depolarised_factor == 1.0
    leds = PointLights.single([0.0, 0.0, 100.0], [0.0, 0.0, -1.0], 0.5, 30.0)
    polarised_leds = PointLights(leds.positions_mm, leds.axes, leds.intensity_w_sr, leds.exponent,
                                 np.array([[1.0, 0.0, 0.0]]))
    both = SkinSurface(LightSampler(polarised_leds), camera_polarizer_axis=np.array([0.0, 1.0, 0.0]))
    assert both.depolarised_factor == pytest.approx(t * t, rel=1e-12)
    camera_only = SkinSurface(LightSampler(leds), camera_polarizer_axis=np.array([0.0, 1.0, 0.0]))
    assert camera_only.depolarised_factor == pytest.approx(t, rel=1e-12)


def test_bad_mode_and_roughness_are_refused_with_their_range():
    """Roughness in [0.001, 1], both ends accepted."""
    lights = LightSampler(PointLights.single([0.0, 0.0, 100.0], [0.0, 0.0, -1.0], 0.5, 30.0))
    SkinSurface(lights, roughness=0.001)
    SkinSurface(lights, roughness=1.0)
    for bad in (0.0009, 1.001):
        with pytest.raises(ValueError, match=r"roughness: must be in \[0.001, 1\]"):
            SkinSurface(lights, roughness=bad)
    with pytest.raises(ValueError, match="interface: must be 'fast' or 'exact'"):
        SkinSurface(lights, mode="smooth")


def test_the_exact_interface_gives_the_smooth_surface_radiance_factor_to_within_an_eighth():
    """A quick version of test_image_radiometry's exact-interface check (which takes minutes): at
    GGX α 0.05 the `exact` (roughdielectric) image of the validation half-space has π L/E within
    12 % + 4σ of the smooth-surface slab walk (one 1024 spp render, ~10 s). Guards the exit
    BTDF's division by cos θa (Mitsuba's eval holds one cosine): without it, or with a floor of 1
    instead of 1e-8, the 56° LED's contribution drops by cos 56° = 0.56."""
    from render.validation import forward_radiance_factor, image_radiance_factor

    reference, ref_se = forward_radiance_factor(paths=40_000, passes=2)
    exact, se = image_radiance_factor("exact", roughness=0.05, spp=1024)
    assert abs(exact - reference) <= 0.12 * reference + 4 * math.hypot(se, ref_se), (exact, se, reference, ref_se)


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_polarisers_scale_a_camera_paths_entry_weight_by_their_mean_transmittance(mode):
    """Subsurface light is depolarised: with an LED and a camera polariser the entry weight of the
    same camera paths is ((T1 + T2)/2)² times the unpolarised one, in either interface mode."""
    leds = PointLights.single([0.0, 0.0, 100.0], [0.0, 0.0, -1.0], 0.5, 30.0)
    polarised = PointLights(leds.positions_mm, leds.axes, leds.intensity_w_sr, leds.exponent,
                            np.array([[1.0, 0.0, 0.0]]))
    plain = SkinSurface(LightSampler(leds), mode=mode, roughness=0.3)
    both = SkinSurface(LightSampler(polarised), mode=mode, roughness=0.3,
                       camera_polarizer_axis=np.array([0.0, 1.0, 0.0]))
    rng = np.random.default_rng(12)
    n = 200
    u1, u2 = mi.Float(rng.uniform(size=n).astype(np.float32)), mi.Float(rng.uniform(size=n).astype(np.float32))
    to_camera = np.array([0.2, 0.1, 1.0]) / np.linalg.norm([0.2, 0.1, 1.0])
    args = (vec(np.zeros((n, 3))), vec(np.tile([0.0, 0.0, 1.0], (n, 1))), vec(np.tile(to_camera, (n, 1))), u1, u2)
    _, w_plain = plain.enter(*args)
    _, w_both = both.enter(*args)
    w_plain, w_both = np.array(w_plain), np.array(w_both)
    t = (POLARIZER_T1 + POLARIZER_T2) / 2
    assert (w_plain > 0).sum() > n / 2
    np.testing.assert_allclose(w_both, t * t * w_plain, rtol=1e-5)

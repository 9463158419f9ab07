"""The walk's building blocks against closed forms written here (issue 16): Henyey–Greenstein
moments, Fresnel's equations with Snell's law, mirror reflection, the similarity relation and the
optics checks. The slab tests check the whole walk against MCML; these pin each piece without noise.

HG phase function (Henyey & Greenstein 1941): ⟨cos θ⟩ = g, ⟨cos²θ⟩ = (1 + 2g²)/3, and its CDF
P(cos θ ≤ μ) = (1 − g²)/(2g) · [(1 + g² − 2gμ)^(-1/2) − (1 + g)^(-1)].
"""
import math

import numpy as np
import pytest

from render.backend import dr, mi
from render.geometry import Geometry, LayerStack
from render.walk import C_MM_PER_S, RegionOptics, fresnel_split, reflect, sample_hg

D0 = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
NORMAL = np.array([0.1, 0.2, 1.0]) / np.linalg.norm([0.1, 0.2, 1.0])


def vec(a) -> mi.Vector3f:
    return mi.Vector3f(*np.atleast_2d(np.asarray(a, np.float32)).T)


def arr(v) -> np.ndarray:
    return np.array(v, float).reshape(3, -1).T


def hg_cdf(mu, g):
    return (1 - g * g) / (2 * g) * ((1 + g * g - 2 * g * mu) ** -0.5 - 1 / (1 + g))


@pytest.mark.parametrize("g", [0.9, 0.5, -0.3, 0.0])
def test_hg_scattering_follows_the_henyey_greenstein_distribution(g):
    """Stratified u1 (200 000 lanes): the mean and mean square cosine to the old direction and the
    CDF at five cosines agree with HG to 5e-3; the azimuth is uniform. Guards every term of the
    inversion and the g → 0 branch."""
    n = 200_000
    u1 = (np.arange(n) + 0.5) / n
    u2 = np.random.default_rng(1).permutation(u1)
    out = arr(sample_hg(vec(np.tile(D0, (n, 1))), mi.Float(g), mi.Float(u1.astype(np.float32)),
                        mi.Float(u2.astype(np.float32))))
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-5)
    mu = out @ D0
    assert mu.mean() == pytest.approx(g, abs=5e-3)
    assert (mu**2).mean() == pytest.approx((1 + 2 * g * g) / 3, abs=5e-3)
    for m in (-0.8, -0.2, 0.3, 0.7, 0.95):
        expected = (m + 1) / 2 if g == 0 else hg_cdf(m, g)
        assert np.mean(mu <= m) == pytest.approx(expected, abs=5e-3)
    # azimuth about D0: the transverse part points every way equally (zero mean, isotropic spread)
    transverse = out - mu[:, None] * D0
    assert np.abs(transverse.mean(axis=0)).max() < 5e-3


def fresnel(cos_i, n1, n2):
    sin_t = n1 / n2 * np.sqrt(np.maximum(0, 1 - cos_i**2))
    tir = sin_t >= 1
    cos_t = np.sqrt(np.maximum(0, 1 - sin_t**2))
    rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)
    rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i)
    return np.where(tir, 1.0, 0.5 * (rs**2 + rp**2))


@pytest.mark.parametrize("n1, n2", [(1.4, 1.0), (1.0, 1.4), (1.37, 1.44)])
@pytest.mark.parametrize("flip", [False, True])
def test_fresnel_split_reflects_and_refracts_by_fresnel_and_snell(n1, n2, flip):
    """R from Fresnel's equations, the mirror direction, and a refracted direction in the plane of
    incidence with n1 sin θi = n2 sin θt, for either orientation of the normal."""
    rng = np.random.default_rng(4)
    d = rng.normal(size=(400, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    normal = -NORMAL if flip else NORMAL
    r, d_refl, d_refr = fresnel_split(vec(d), vec(np.tile(normal, (400, 1))), mi.Float(n1), mi.Float(n2))
    r, d_refl, d_refr = np.array(r, float), arr(d_refl), arr(d_refr)
    cos_i = np.abs(d @ normal)
    np.testing.assert_allclose(r, fresnel(cos_i, n1, n2), atol=2e-5)
    np.testing.assert_allclose(d_refl, d - 2 * (d @ normal)[:, None] * normal, atol=1e-5)
    ok = r < 1 - 1e-6
    side = np.sign(d[ok] @ normal)
    cos_t = np.abs(d_refr[ok] @ normal)
    sin_i, sin_t = np.sqrt(1 - cos_i[ok] ** 2), np.sqrt(np.maximum(0, 1 - cos_t**2))
    np.testing.assert_allclose(n1 * sin_i, n2 * sin_t, atol=2e-4)
    assert np.all(np.sign(d_refr[ok] @ normal) == side)  # goes on through the surface
    coplanar = np.einsum("ij,ij->i", np.cross(d[ok], normal), d_refr[ok])
    np.testing.assert_allclose(coplanar, 0.0, atol=1e-4)
    np.testing.assert_allclose(arr(reflect(vec(d), vec(np.tile(normal, (400, 1))))), d_refl, atol=1e-5)


def test_similarity_relation_keeps_reduced_scattering_and_optics_are_checked():
    """μs → μs(1 − g), g → 0; regions then air_top, air_bottom, lost with n_above, n_below, 1; every
    range check names the field and its range, ends included (g open)."""
    geometry = Geometry(LayerStack((0.1, 2.0)))
    optics = RegionOptics.for_geometry(geometry, [0.02, 0.01], [30.0, 20.0], [0.8, 0.9], [1.45, 1.4],
                                       n_above=1.33, n_below=1.5, similarity=True)
    np.testing.assert_allclose(optics.mus_mm, [6.0, 2.0, 0, 0, 0])
    np.testing.assert_allclose(optics.g, 0.0)
    np.testing.assert_allclose(optics.mua_mm, [0.02, 0.01, 0, 0, 0])
    np.testing.assert_allclose(optics.n, [1.45, 1.4, 1.33, 1.5, 1.0])
    full = RegionOptics.for_geometry(geometry, 0.0, 0.0, -0.99, 3.0)
    np.testing.assert_allclose(full.g, [-0.99, -0.99, 0, 0, 0])
    RegionOptics.for_geometry(geometry, 0.0, 0.0, 0.0, 1.0)
    cases = (("mua_mm", (-0.1, 1, 0, 1.4), r"\[0, inf\]"), ("mus_mm", (0, -1, 0, 1.4), r"\[0, inf\]"),
             ("g", (0, 1, 1.0, 1.4), r"\[-1, 1\] \(open\)"), ("g", (0, 1, -1.0, 1.4), r"\[-1, 1\] \(open\)"),
             ("n", (0, 1, 0, 0.99), r"\[1, 3\]"), ("n", (0, 1, 0, 3.01), r"\[1, 3\]"))
    for field, values, text in cases:
        with pytest.raises(ValueError, match=rf"{field}: must be in {text}, got .* for region 0"):
            RegionOptics.for_geometry(geometry, *values)


def test_speed_of_light_is_the_defined_value():
    """c = 299 792 458 m/s exactly (SI), in mm/s: TOF phases are 2π f L/c."""
    assert C_MM_PER_S == 299_792_458 * 1000
    assert math.isclose(C_MM_PER_S, 2.99792458e11)


def test_paths_stopped_at_max_depth_are_reported_as_the_truncation_loss():
    """Non-absorbing, isotropic, index-matched half-space lit at normal incidence: with max_depth 1
    every path is stopped at its first scattering (truncated = 1, Rd = 0); with max_depth 2 a path
    escapes only between its first two scatterings, with probability ½∫e^(−z)E2(z)dz = (1 − ln 2)/2,
    and the rest is truncated (Rd + truncated = 1). Guards the truncation sum over lanes."""
    from render.slab import simulate_slab

    first = simulate_slab(0.0, 1.0, 0.0, 1.0, math.inf, paths=20_000, passes=2, max_depth=1, seed=3)
    assert first.truncated == pytest.approx(1.0, abs=1e-6) and first.Rd == 0.0
    n = 200_000
    r = simulate_slab(0.0, 1.0, 0.0, 1.0, math.inf, paths=n, passes=4, max_depth=2, seed=4)
    escape = (1 - math.log(2)) / 2
    se = math.sqrt(escape * (1 - escape) / n)
    assert r.Rd == pytest.approx(escape, abs=4 * se)
    assert r.truncated == pytest.approx(1 - r.Rd, abs=1e-5)


def test_a_pixels_tof_phasor_never_exceeds_its_radiance():
    """|Σ w e^{ikL}| ≤ Σ w: at 30 MHz every pixel's phasor (glare, table and subsurface paths) is at
    most its radiance, and close to it (kL ≈ 0.1 rad over these paths); guards the walk's phasor
    sums, which only the TOF renders see."""
    from render.image import CameraRenderer
    from render.probe_scenes import strip_scene

    scene = strip_scene()
    image = CameraRenderer(scene, scene.cameras[0], f_mod_hz=30e6).render_band(940.0, spp=4, seed=3)
    magnitude = np.hypot(image.phasor_re, image.phasor_im)
    assert np.all(magnitude <= image.radiance * (1 + 1e-5) + 1e-12)
    assert image.subsurface.mean() > image.glare.mean() and np.all(magnitude > 0.5 * image.radiance)


def test_one_photon_at_a_time_is_followed_to_its_end():
    """Forty passes of one photon each in a non-absorbing half-space: each photon escapes or is
    truncated at max_depth, so Rd + truncated = 1 exactly, also for the photons that outlive the
    walk's first chunk of 256 steps (guards the loop's stop once no lane is left)."""
    from render.slab import simulate_slab

    r = simulate_slab(0.0, 10.0, 0.0, 1.0, math.inf, paths=40, passes=40, max_depth=3000, seed=5)
    assert r.Rd + r.truncated == pytest.approx(1.0, abs=1e-6)


def test_implicit_absorption_reproduces_the_mcml_thin_slab():
    """The `implicit` absorption mode (weight × albedo at each scattering instead of an absorption
    roll; `veinbench slab --absorption implicit`) gives MCML Table 6.1 (n = 1, μa 1, μs 9 /mm,
    g 0.75, d 0.2 mm: Rd 0.09739, Tt 0.66096) within 0.5 % or 3 standard errors: guards
    `ph.w *= mus / mut` against `mus * mut`, which no other test runs."""
    from render.slab import simulate_slab

    r = simulate_slab(1.0, 9.0, 0.75, 1.0, 0.2, paths=200_000, seed=21, absorption="implicit")
    for value, stderr, reference in ((r.Rd, r.Rd_stderr, 0.09739), (r.Tt, r.Tt_stderr, 0.66096)):
        assert abs(value - reference) <= max(0.005 * reference, 3 * stderr), r


def test_fixed_point_sums_keep_scores_far_below_one():
    """`Walker.run(exact_sums=True)` (the kernel estimator's tables) sums scores in units of 2⁻⁴⁰:
    photons of weight 10⁻³ through MCML Table 6.1's slab (n = 1, μa 1, μs 9 /mm, g 0.75, d 0.2 mm)
    still give Rd 0.09739 and Tt 0.66096 (within 0.5 % or 4 binomial standard errors), and the
    float sums of the same walk to 10⁻⁴: guards FIXED_POINT_SCALE = 2.0 ** 40 against 2.0 * 40
    (units of 1/80, in which every such score rounds to zero)."""
    from render.slab import SmoothSurfaceExit
    from render.walk import Photons, Walker

    geometry = Geometry(LayerStack(bottoms_mm=(0.2,)))
    walker = Walker(geometry, RegionOptics.for_geometry(geometry, 1.0, 9.0, 0.75, 1.0), SmoothSurfaceExit())
    count, weight = 200_000, 1e-3

    def walk(exact):
        photons = Photons(rng=mi.PCG32(size=count, initstate=7, initseq=dr.arange(mi.UInt64, count)),
                          p=dr.zeros(mi.Vector3f, count), d=mi.Vector3f(0, 0, -1) + dr.zeros(mi.Vector3f, count),
                          w=dr.full(mi.Float, weight, count), region=dr.zeros(mi.UInt32, count),
                          depth=dr.zeros(mi.UInt32, count), path_mm=dr.zeros(mi.Float, count),
                          pid=dr.zeros(mi.UInt32, count))
        return walker.run(photons, n_outputs=1, exact_sums=exact)

    exact, floats = walk(True), walk(False)
    for value, reference in ((exact.top[0], 0.09739), (exact.bottom[0], 0.66096)):
        fraction = value / (count * weight)
        assert abs(fraction - reference) <= max(0.005 * reference, 4 * math.sqrt(reference * (1 - reference) / count))
    np.testing.assert_allclose([exact.top[0], exact.bottom[0]], [floats.top[0], floats.bottom[0]], rtol=1e-4)


def test_every_path_stopped_at_its_first_scattering_counts_one_interaction():
    """Non-absorbing, index-matched half-space lit at normal incidence with max_depth 1: every path
    scatters exactly once and stops, so the walk reports one interaction per path: guards the
    interaction counter's start `interactions = 0` (against -1 per walk)."""
    from render.slab import simulate_slab

    r = simulate_slab(0.0, 1.0, 0.0, 1.0, math.inf, paths=20_000, passes=2, max_depth=1, seed=3)
    assert r.interactions == 20_000


def test_the_phasor_of_single_scattered_light_has_the_exponential_path_law():
    """Non-absorbing, isotropic, index-matched half-space (μs 1 /mm) lit at normal incidence, walked
    up to its second scattering (max_depth 2): a path scattering at depth z into cosine μ escapes
    with probability e^(−z/μ) after L = z (1 + 1/μ), so given escape L is exponential with mean 1/μt
    and the phasor is Rd · μt / (μt − ik), Rd = (1 − ln 2)/2. At k = μt (f = c/2π per mm) the phasor
    over the radiance is (1 + i)/2 (within 4 standard errors of the escapes' cos and sin): guards
    the walk's phase `k_mod * (path + extra)` (against `/`, which only the TOF renders saw)."""
    from render.slab import SmoothSurfaceExit
    from render.walk import Photons, Walker

    geometry = Geometry(LayerStack(bottoms_mm=(math.inf,)))
    walker = Walker(geometry, RegionOptics.for_geometry(geometry, 0.0, 1.0, 0.0, 1.0), SmoothSurfaceExit(),
                    max_depth=2, f_mod_hz=C_MM_PER_S / (2 * math.pi))  # k = 1 rad/mm = μt
    count = 200_000
    photons = Photons(rng=mi.PCG32(size=count, initstate=9, initseq=dr.arange(mi.UInt64, count)),
                      p=dr.zeros(mi.Vector3f, count), d=mi.Vector3f(0, 0, -1) + dr.zeros(mi.Vector3f, count),
                      w=dr.full(mi.Float, 1.0, count), region=dr.zeros(mi.UInt32, count),
                      depth=dr.zeros(mi.UInt32, count), path_mm=dr.zeros(mi.Float, count),
                      pid=dr.zeros(mi.UInt32, count))
    t = walker.run(photons, n_outputs=1)
    escaped = t.top[0]
    assert escaped / count == pytest.approx((1 - math.log(2)) / 2, abs=4 * math.sqrt(0.16 * 0.84 / count))
    # cos and sin of an exponential phase with mean 1 rad: E cos² = (1 + 1/5)/2, so variances 0.35 and 0.15
    assert t.top_re[0] / escaped == pytest.approx(0.5, abs=4 * math.sqrt(0.35 / escaped))
    assert t.top_im[0] / escaped == pytest.approx(0.5, abs=4 * math.sqrt(0.15 / escaped))

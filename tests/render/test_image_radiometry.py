"""Absolute image radiometry (W m⁻² sr⁻¹), each against a reference that does not use the image
renderer: the validated slab walk for subsurface light (see `render/validation.py`) and a
closed-form Lambertian table lit by N point diodes, written here in NumPy.

Tolerances are k = 4 standard errors of the Monte Carlo estimate plus the stated model error.
"""
import math

import numpy as np
import pytest

import render.validation as validation
import scenes
from render.image import CameraRenderer
from render.walk import RegionOptics
from render.validation import forward_radiance_factor, image_radiance_factor

K_SIGMA = 4.0


@pytest.fixture(scope="module")
def slab_reference():
    """π L/E of the smooth-surface half-space (μa 0.01, μs′ 2 /mm, n 1.4, light at 56°, exit
    within 10° of the normal) from the MCML-validated slab walk, and its standard error."""
    return forward_radiance_factor(paths=500_000, passes=4)


def test_fast_interface_matches_smooth_surface_radiance_factor(slab_reference):
    """The fast skin interface reproduces the smooth-surface radiance factor within 2 %."""
    reference, ref_se = slab_reference
    fast, fast_se = image_radiance_factor("fast")
    assert abs(fast - reference) <= 0.02 * reference + 3 * math.hypot(ref_se, fast_se), (fast, reference, ref_se, fast_se)


# -- N diodes ------------------------------------------------------------------------------------
#: Diodes of the ring: 7 at the validation's 56° incidence and 2000 mm, spread in azimuth.
RING_DIODES = 7


def _ring_scene(count: int = RING_DIODES) -> scenes.Scene:
    """The validation's homogeneous half-space lit by `count` 1 W/sr diodes on a cone of 56° about
    the normal, 2000 mm away (irradiance uniform over the 16 x 16 px field to < 1e-4)."""
    theta, dist = validation.THETA_IN, validation.LED_DISTANCE_MM
    azimuths = np.arange(count) * 2 * math.pi / count + 0.3
    positions = [[dist * math.sin(theta) * math.cos(a), dist * math.sin(theta) * math.sin(a), dist * math.cos(theta)]
                 for a in azimuths]
    tissue = {"blood_fraction": 0.0, "water_fraction": 0.0, "fat_fraction": 0.0, "melanin_fraction": 0.0,
              "n": validation.N}
    layers = {name: {"tissue": tissue} for name in ("epidermis", "dermis", "subcutaneous_fat", "muscle")}
    led = {"name": "ring", "positions_mm": positions, "aim_point_mm": [0.0, 0.0, 0.0], "peak_nm": 940.0,
           "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 1000.0, "half_angle_deg": 60.0}
    camera = {"name": "c", "kind": "nir", "width_px": 16, "height_px": 16, "fx": 800.0, "fy": 800.0, "cx": 7.5,
              "cy": 7.5, "sensor": "firefly_mv_stereo", "exposure_s": 0.01, "position_mm": [0.0, 0.0, 200.0],
              "look_at_mm": [0.0, 0.0, 0.0]}
    return scenes.Scene.from_data({
        "name": "ring", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [400.0, 400.0]},
        "demographics": {"fitzpatrick": 1, "bmi": 25.0}, "layers": layers, "leds": [led], "cameras": [camera],
        "render": {"bands_nm": [940.0], "interface": "fast", "similarity": True, "max_depth": 100000}})


def _half_space_factor(scene: scenes.Scene, spp: int, seed: int, interface: str = "fast",
                       roughness: float = 0.3) -> tuple[float, float]:
    """(π L/E, standard error) of the rendered half-space, E = N · 1 W/sr · cos 56° / (2000 mm)²."""
    renderer = CameraRenderer(scene, scene.cameras[0], interface=interface, roughness=roughness)
    optics = RegionOptics.for_geometry(renderer.geometry, validation.MUA, validation.MUS, 0.0, validation.N)
    image = renderer.render_band(940.0, spp=spp, seed=seed, optics=optics)
    count = len(scene.leds[0].positions_mm)
    irradiance = count * math.cos(validation.THETA_IN) / validation.LED_DISTANCE_MM ** 2 * 1e6  # W/m²
    se = float(np.sqrt(np.sum(image.stderr ** 2)) / image.stderr.size)
    return math.pi * image.subsurface.mean() / irradiance, math.pi * se / irradiance


def test_n_diodes_at_one_incidence_add_up_to_n_times_the_slab_radiance_factor(slab_reference):
    """Seven 1 W/sr diodes at 56°, 2000 mm: E = 7 · cos 56° / (2000 mm)², and the subsurface
    radiance is (π L/E)_slab · E / π within 2 % (the fast interface's measured +0.7 %) + 4σ.

    Guards against (issue 16) one diode's light standing for all of them in `irradiance_sum`
    (`total = e` for `total += e`, or the loop stopping at `count - 1`), which a one-LED scene
    cannot see, and against a per-diode factor lost from the radiometry."""
    reference, ref_se = slab_reference
    factor, se = _half_space_factor(_ring_scene(RING_DIODES), spp=256, seed=11)
    assert abs(factor - reference) <= 0.02 * reference + K_SIGMA * math.hypot(se, ref_se), (factor, reference, se)


#: GGX roughness of the exact-interface check: small enough that the single-scattering microfacet
#: model's energy loss on internal reflections (∝ α²: measured −5.6 ± 0.5 % at α 0.1, −1.3 ± 1.1 %
#: at 0.05, +0.2 ± 3.3 % at 0.02) stays under EXACT_MODEL_ERROR, large enough for the BTDF lobe
#: towards the LED to be hit by enough exits.
EXACT_ROUGHNESS = 0.05
EXACT_MODEL_ERROR = 0.025
EXACT_SEEDS = 6


def test_exact_interface_tends_to_the_smooth_surface_slab_reference(slab_reference):
    """The `exact` mode (Mitsuba roughdielectric) at GGX α 0.05 reproduces the smooth-surface
    slab walk's radiance factor within 2.5 % (its microfacet energy loss) + 4σ, σ from the spread
    of 6 independently seeded renders (two passes per render give too rough an error bar here).

    Guards against (issue 16; the exact interface had no image test) a wrong exit BTDF, e.g. the
    division by cos θ in `SkinSurface._exit`'s `btdf` dropped (Mitsuba's eval already holds one
    cosine), or the entry weight's polariser/transmission factor lost in `SkinSurface.enter`."""
    reference, ref_se = slab_reference
    values = [_half_space_factor(_ring_scene(1), spp=1024, seed=seed, interface="exact",
                                 roughness=EXACT_ROUGHNESS)[0] for seed in range(EXACT_SEEDS)]
    exact, se = float(np.mean(values)), float(np.std(values, ddof=1) / math.sqrt(EXACT_SEEDS))
    assert abs(exact - reference) <= EXACT_MODEL_ERROR * reference + K_SIGMA * math.hypot(se, ref_se), (
        exact, se, reference)


# -- the table: a closed-form N-diode reference ---------------------------------------------------
TABLE_DEPTH_MM = 20.0
TABLE_ALBEDO = 0.5
#: Two arrays: 3 diodes on one side and 2 with a diffuser on the other, different powers and beams.
ARRAYS = (
    {"name": "a", "positions_mm": [[60.0, -20.0, 80.0], [70.0, 0.0, 90.0], [55.0, 25.0, 70.0]],
     "aim_point_mm": [5.0, 0.0, -20.0], "radiant_intensity_mW_sr": 40.0, "half_angle_deg": 20.0},
    {"name": "b", "positions_mm": [[-50.0, 10.0, 120.0], [-40.0, -30.0, 60.0]], "aim_point_mm": [0.0, 0.0, -20.0],
     "radiant_intensity_mW_sr": 25.0, "half_angle_deg": 30.0, "diffuser_deg": 40.0},
)
#: Transmission of the holographic diffuser (85–92 %, research/sensors.md §7; 0.9 taken).
DIFFUSER_T = 0.9


def _table_scene() -> scenes.Scene:
    """A 1 mm skin patch (so the camera sees almost only the table 20 mm below), unpolarised LEDs."""
    camera = {"name": "c", "kind": "nir", "width_px": 48, "height_px": 32, "fx": 150.0, "fy": 150.0, "cx": 23.5,
              "cy": 15.5, "sensor": "firefly_mv_stereo", "exposure_s": 0.01, "position_mm": [0.0, 0.0, 100.0],
              "look_at_mm": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    leds = [{**a, "peak_nm": 940.0, "fwhm_nm": 40.0} for a in ARRAYS]
    return scenes.Scene.from_data({
        "name": "table", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [1.0, 1.0]},
        "demographics": {"fitzpatrick": 2, "bmi": 25.0}, "leds": leds, "cameras": [camera],
        "render": {"bands_nm": [940.0], "spp": 16, "table_depth_mm": TABLE_DEPTH_MM, "table_albedo": TABLE_ALBEDO}})


def _exponent(half_angle_deg: float) -> float:
    """m of a cos^m beam that is at half intensity at `half_angle_deg`."""
    return math.log(0.5) / math.log(math.cos(math.radians(half_angle_deg)))


def _diodes() -> list[tuple[np.ndarray, np.ndarray, float, float]]:
    """(position mm, unit axis, on-axis intensity W/sr, exponent m) of every diode. A diffuser
    widens the beam to the quadrature sum of half angles and keeps T × the power 2π I0 /(m + 1)."""
    out = []
    for a in ARRAYS:
        m = _exponent(a["half_angle_deg"])
        i0 = a["radiant_intensity_mW_sr"] * 1e-3
        if "diffuser_deg" in a:
            m_new = _exponent(math.hypot(a["half_angle_deg"], a["diffuser_deg"] / 2))
            i0 = DIFFUSER_T * (2 * math.pi * i0 / (m + 1)) * (m_new + 1) / (2 * math.pi)
            m = m_new
        for p in a["positions_mm"]:
            p = np.asarray(p)
            axis = np.asarray(a["aim_point_mm"]) - p
            out.append((p, axis / np.linalg.norm(axis), i0, m))
    return out


def _table_radiance(camera, sub: int = 4) -> np.ndarray:
    """Closed form: L = (ρ/π) Σ_i I0_i cos^m_i(θ_emit) cos θ_table / d² (W m⁻² sr⁻¹) at the table
    point of each pixel, averaged over a sub × sub grid inside the pixel (pinhole camera)."""
    rot, trans = camera.extrinsics()
    origin = -rot.T @ trans
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    v, u = np.mgrid[0:camera.height_px, 0:camera.width_px].astype(float)
    total = np.zeros(u.shape)
    for du in offsets:
        for dv in offsets:
            d_cam = np.stack([(u + du - camera.cx) / camera.fx, (v + dv - camera.cy) / camera.fy, np.ones_like(u)], -1)
            d = d_cam @ rot  # rows: R^T d_cam
            q = origin + ((-TABLE_DEPTH_MM - origin[2]) / d[..., 2])[..., None] * d
            for p, axis, i0, m in _diodes():
                to_led = p - q
                dist = np.linalg.norm(to_led, axis=-1)
                wi = to_led / dist[..., None]
                cos_emit = np.clip(-(wi @ axis), 0, None)
                total += TABLE_ALBEDO / math.pi * i0 * cos_emit ** m * np.clip(wi[..., 2], 0, None) / dist ** 2
    return total / sub ** 2 * 1e6


def test_table_radiance_is_the_closed_form_sum_over_every_diode():
    """The directly lit table under a 1 mm patch, 5 diodes in two arrays (one with a diffuser),
    against the closed-form sum: in each quarter of the frame the mean of image/closed form is 1
    within 4σ (σ from the pixel-to-pixel scatter) + 0.5 % (the patch's pixels excluded).

    Guards against (issue 16) the per-diode factor `* self.count` dropped from `LightSampler.sample`
    (one diode is picked with probability 1/N, so the table would be N× too dark), a lost 1/d²
    or cos^m, and the diffuser's power or beam law changed in `PointLights.from_led_arrays`."""
    scene = _table_scene()
    camera = scene.cameras[0]
    image = CameraRenderer(scene, camera).render_band(940.0, spp=32, seed=4)
    expected = _table_radiance(camera)
    table = (image.subsurface == 0) & (image.glare == 0)
    ys, xs = np.nonzero(~table)
    assert ys.size < 0.02 * table.size  # the patch covers a few pixels only
    table[max(ys.min() - 1, 0):ys.max() + 2, max(xs.min() - 1, 0):xs.max() + 2] = False
    ratio = image.background / expected
    for quarter in np.array_split(np.arange(camera.width_px), 4):
        r = ratio[:, quarter][table[:, quarter]]
        se = r.std(ddof=1) / math.sqrt(r.size)
        assert abs(r.mean() - 1) <= 0.005 + K_SIGMA * se, (quarter[0], r.mean(), se)
    # the skin patch returns at most what a white Lambertian surface would of its irradiance (π L ≤ E)
    irradiance = sum(i0 * max(-(p / np.linalg.norm(p)) @ axis, 0) ** m * p[2] / np.linalg.norm(p) ** 3
                     for p, axis, i0, m in _diodes()) * 1e6  # W/m² at the origin
    patch = image.subsurface[~table & (image.subsurface > 0)]
    assert patch.size > 0 and math.pi * patch.mean() < irradiance, (math.pi * patch.mean(), irradiance)
    left, right = expected[:, :12].mean(), expected[:, -12:].mean()
    assert max(left / right, right / left) > 1.2  # a gradient (measured 1.29): a wrong falloff law would show


def test_the_flank_of_a_forearm_turned_away_from_the_led_stays_dark():
    """A 40 mm-radius forearm lit by one diode level with its axis, 150 mm to the +x side: skin on
    the −x flank (surface point x < −15 mm) faces away from the diode and is lit only by light
    that diffused round from the lit side, which is nothing over 15+ mm of skin (< 1e-3 of the lit
    flank's mean), and no pixel returns more than a white Lambertian surface at the diode's
    closest approach would (π L ≤ I/d²). Planar scenes cannot test this: they refuse a diode
    below the skin's plane.

    Guards against (a survivor of benchmark/mutation on render/lights.py) light from below a
    surface point's horizon counted there: `irradiance_sum`'s
    `dr.select(cos_a > 0, weight_fn(direction, cos_a) * e, 0.0)` → `..., 1.0)`."""
    from render.truth import camera_truth

    led = {"name": "side", "positions_mm": [[150.0, 0.0, -40.0]], "aim_point_mm": [0.0, 0.0, -40.0],
           "peak_nm": 940.0, "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 100.0, "half_angle_deg": 30.0}
    camera = {"name": "c", "kind": "nir", "width_px": 32, "height_px": 8, "fx": 64.0, "fy": 64.0, "cx": 15.5,
              "cy": 3.5, "sensor": "firefly_mv_stereo", "exposure_s": 0.01, "position_mm": [0.0, 0.0, 200.0],
              "look_at_mm": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    scene = scenes.Scene.from_data({
        "name": "forearm", "site": {"kind": "forearm", "region": "forearm_anterior", "radius_mm": 40.0,
                                    "length_mm": 200.0},
        "demographics": {"fitzpatrick": 2, "bmi": 25.0}, "leds": [led], "cameras": [camera],
        "render": {"bands_nm": [940.0], "spp": 16, "similarity": True}})
    image = CameraRenderer(scene, scene.cameras[0]).render_band(940.0, spp=16, seed=9)
    x = camera_truth(scene, scene.cameras[0]).surface_point_mm[..., 0]
    away, lit = np.isfinite(x) & (x < -15.0), np.isfinite(x) & (x > 15.0)
    assert away.sum() >= 8 and lit.sum() >= 8
    assert image.subsurface[away].max() < 1e-3 * image.subsurface[lit].mean(), (
        image.subsurface[away].max(), image.subsurface[lit].mean())
    closest_mm = 150.0 - 40.0
    assert math.pi * image.subsurface.max() < 0.1 / closest_mm ** 2 * 1e6  # I = 0.1 W/sr, W/m²
    # a time-of-flight render of the same scene: exits that see no diode carry no phase (finite phasors)
    tof = CameraRenderer(scene, scene.cameras[0], f_mod_hz=30e6).render_band(940.0, spp=4, seed=9)
    assert np.isfinite(tof.phasor_re).all() and np.isfinite(tof.phasor_im).all()


def test_subsurface_light_follows_the_irradiance_of_a_near_narrow_led():
    """One diode 10 mm off axis and 50 mm above a flat patch, a 15° half-angle beam aimed at the
    origin: the strip's subsurface radiance on the LED's side over that on the other side (|x| 4–16
    mm) equals the ratio of the closed-form irradiance I0 cos^m θ_emit cos θ / d² there within 10 %
    (the diffuse spread, ~2 mm, blurs a profile that changes over ~10 mm) — measured; the ratio itself is ~3.

    Guards against (survivors of benchmark/mutation on render/lights.py) the direction to a diode
    taken from the wrong end (`to_light = pos - x` → `pos + x` in `irradiance_sum`, invisible for
    distant LEDs) and the beam profile inverted (`* dr.power(cos_emit, m)` → `/`, invisible for
    LEDs aimed at the point)."""
    from render.probe_scenes import FIELD_MM, STRIP_WIDTH_PX, ring_leds, strip_scene

    leds = ring_leds(count=1, radius_mm=10.0, height_mm=50.0)
    leds[0]["half_angle_deg"] = 15.0
    scene = strip_scene(leds=leds)
    image = CameraRenderer(scene, scene.cameras[0]).render_band(940.0, spp=64, seed=2)
    x = (np.arange(STRIP_WIDTH_PX) - (STRIP_WIDTH_PX - 1) / 2) * FIELD_MM / STRIP_WIDTH_PX
    p, axis = np.array([10.0, 0.0, 50.0]), -np.array([10.0, 0.0, 50.0]) / math.hypot(10.0, 50.0)
    to_led = p - np.stack([x, np.zeros_like(x), np.zeros_like(x)], -1)
    d = np.linalg.norm(to_led, axis=-1)
    irradiance = (np.clip(-(to_led / d[:, None]) @ axis, 0, None) ** _exponent(15.0)) * to_led[:, 2] / d ** 3
    near, far = (x > 4) & (x < 16), (x < -4) & (x > -16)
    measured = image.subsurface[:, near].mean() / image.subsurface[:, far].mean()
    predicted = irradiance[near].mean() / irradiance[far].mean()
    assert measured == pytest.approx(predicted, rel=0.10), (measured, predicted)

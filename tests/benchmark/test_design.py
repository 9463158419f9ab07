"""The design optimiser (`benchmark.design`): bad spaces, populations, the light it re-evaluates
per design against closed forms, the kernel's ring reduction against a direct convolution, Dr.Jit
gradients against finite differences, the constructed optimum, and the evaluator against the
kernel estimator's own image."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml
from scipy.stats import truncnorm

from benchmark.cli import main
from benchmark.design import rig
from benchmark.design.evaluate import Evaluator, PopulationTables, light_fields, noise_e
from benchmark.design.optimise import adam_maximise, cmaes_maximise, light_gradients
from benchmark.design.population import MARGIN_MM, Member, Population, Vein, load_population
from benchmark.design.space import load_space, paper2_design, space_from_mapping
from benchmark.design.study import read_designs
from benchmark.design.tables import RING_EDGES_MM, TableBudget, member_renderer, member_tables, ring_weights
from benchmark.studies.contrast import temporal_noise_e
from render.backend import mi
from render.kernel_image import KernelSettings

SHIPPED = yaml.safe_load(open(load_space.__globals__["HERE"] / "spaces" / "default.yaml"))


def _space(**changes):
    return space_from_mapping({**SHIPPED, **changes})


@pytest.mark.parametrize("changes, field", [
    ({"ring_radius_mm": [100.0, 50.0]}, "ring_radius_mm:"),
    ({"tilt_deg": []}, "tilt_deg:"),
    ({"leds": ["smc940", "no_such_led"]}, "leds: unknown part 'no_such_led'"),
    ({"cameras": ["webcam"]}, "cameras: unknown part 'webcam'"),
    ({"leds": []}, "leds:"),
    ({"limits": {"total_power_mW": 0.01}}, "limits.total_power_mW:"),
    ({"limits": {"frame_rate_hz": 500.0}}, "limits.frame_rate_hz:"),
    ({"arrays": {"count": [8, 4]}}, "arrays.count:"),
    ({"polarizer_modes": ["sometimes"]}, "polarizer_modes:"),
    ({"objective": {"cnr_threshold": -1}}, "objective.cnr_threshold:"),
    ({"bogus": 1}, "bogus: unknown field"),
])
def test_bad_design_spaces_name_the_field(changes, field):
    with pytest.raises(ValueError) as err:
        _space(**changes)
    message = str(err.value)
    assert message.startswith(field) and "\n" not in message


def test_bad_space_on_the_command_line_is_one_line(tmp_path, capsys):
    path = tmp_path / "space.yaml"
    path.write_text(yaml.safe_dump({**SHIPPED, "leds": ["smc940", "laser9000"]}))
    assert main(["design", "--space", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "leds: unknown part 'laser9000'" in err[0]


def test_park_population_follows_its_distributions():
    """Diameters follow the truncated normal of the file (mean within 4 standard errors); every
    vein lies inside the fat with the margin; skin types follow their weights."""
    pop = load_population("park2023", size=3000, seed=3)
    d = np.array([2 * v.radius_mm for m in pop.members for v in m.veins])
    mean, sd, (lo, hi) = 3.01, 1.10, (1.0, 6.0)
    dist = truncnorm((lo - mean) / sd, (hi - mean) / sd, loc=mean, scale=sd)
    assert abs(d.mean() - dist.mean()) < 4 * dist.std() / math.sqrt(len(d))
    for m in pop.members:
        top = 0.075 + m.dermis_mm
        for v in m.veins:
            assert v.depth_mm - v.radius_mm >= top + MARGIN_MM - 1e-9
            assert v.depth_mm + v.radius_mm <= top + m.fat_mm - MARGIN_MM + 1e-9
    types = np.array([m.fitzpatrick for m in pop.members])
    for t, w in zip((2, 3, 4), (0.25, 0.5, 0.25)):
        assert abs((types == t).mean() - w) < 4 * math.sqrt(w * (1 - w) / len(types))


def test_paper2_population_is_papers_population():
    from benchmark.papers.population import PopulationSpec, sample_population
    import scenes

    pop = load_population("paper2", size=5)
    base = scenes.load_scene("chen2013-forearm-acf")
    subjects = sample_population(PopulationSpec(size=5), [v.name for v in base.veins], 0)
    assert [m.fitzpatrick for m in pop.members] == [s.fitzpatrick for s in subjects]
    assert [m.bmi for m in pop.members] == [s.bmi for s in subjects]
    assert [v.radius_mm for v in pop.members[0].veins] == [v.radius_mm for v in base.veins]


def _fresnel_unpolarised(cos_i: np.ndarray, n: float) -> np.ndarray:
    """Air → medium of index n (the Fresnel equations, mean of s and p)."""
    sin_t = np.sqrt(1 - cos_i**2) / n
    cos_t = np.sqrt(1 - sin_t**2)
    rs = (cos_i - n * cos_t) / (cos_i + n * cos_t)
    rp = (n * cos_i - cos_t) / (n * cos_i + cos_t)
    return 0.5 * (rs**2 + rp**2)


def test_irradiance_follows_the_closed_form():
    """One bare diode: E = (1 − F(θa)) I0 cos^m θe cos θa / d² at skin points (float32 accuracy)."""
    d = dataclasses.replace(paper2_design(), arrays=1, diodes_per_array=1, diffuser_deg=0.0, polarised=False,
                            tilt_deg=30.0, drive=0.5)
    pts = np.array([[0.0, 0.0], [12.0, -7.0], [-30.0, 18.0], [55.0, 5.0]])
    lf = light_fields(d, 1.42, pts)
    led = np.array([d.ring_radius_mm, 0.0, d.height_mm])
    axis = np.array([-math.sin(math.radians(30)), 0.0, -math.cos(math.radians(30))])
    to_led = led - np.c_[pts, np.zeros(len(pts))]
    dist = np.linalg.norm(to_led, axis=1)
    cos_a = to_led[:, 2] / dist
    cos_e = -(to_led / dist[:, None]) @ axis
    m = math.log(0.5) / math.log(math.cos(math.radians(d.part.half_angle_deg)))
    i0 = d.drive * d.part.radiant_intensity_mW_sr * 1e-3
    expected = (1 - _fresnel_unpolarised(cos_a, 1.42)) * i0 * cos_e**m * cos_a / dist**2
    np.testing.assert_allclose(lf.e_centre, expected, rtol=2e-5)


def test_ring_reduction_matches_a_direct_convolution():
    """Σ_j w_j Ē_j(p) against the direct sum Σ_cells k(x′ − p) E(x′) ΔA for a radially symmetric
    kernel (exp(−r/1.5 mm)) on 0.1 mm cells under a near, narrow-beam LED ring (height 40 mm, 10°
    half angle), where E changes by tens of percent across the kernel: within 0.3 % (the shipped
    designs' wide beams stay within 0.1 %)."""
    d = dataclasses.replace(paper2_design(), led="ty50ir940", height_mm=40.0, ring_radius_mm=40.0, tilt_deg=30.0,
                            arrays=5, diffuser_deg=0.0)
    cell = 0.1
    half = int(15 / cell)
    c = (np.arange(2 * half + 1) - half) * cell
    gu, gv = np.meshgrid(c, c)
    r = np.hypot(gu, gv)
    density = np.exp(-r / 1.5) / (2 * math.pi * 1.5**2)
    weights = ring_weights(density, cell)
    assert weights.sum() == pytest.approx(density.sum() * cell**2)
    pts = np.array([[0.0, 0.0], [8.0, -5.0], [20.0, 10.0]])
    lf = light_fields(d, 1.42, pts)
    surface = rig.skin_surface(d, 1.42)
    for k, p in enumerate(pts):
        cells = np.c_[gu.ravel() + p[0], gv.ravel() + p[1], np.zeros(gu.size)]
        e, _ = surface.fresnel_irradiance(mi.Vector3f(*[mi.Float(cells[:, i].astype(np.float32)) for i in range(3)]),
                                          mi.Vector3f(0.0, 0.0, 1.0))
        e = np.asarray(e, np.float64)
        direct = float(np.sum(density.ravel() * e) * cell**2)
        reduced = float(weights @ lf.e_rings[k])
        assert np.ptp(e[r.ravel() <= 15]) / e.mean() > 0.1  # the light is not uniform on the kernel
        assert reduced == pytest.approx(direct, rel=3e-3)
    assert len(weights) == len(RING_EDGES_MM) - 1


def test_dr_jit_gradients_match_finite_differences():
    """Forward-mode AD through the LED next-event estimation (E at the points and annuli, glare
    through crossed polarisers) against central differences, per variable."""
    d = dataclasses.replace(paper2_design(), tilt_deg=38.0)
    pts = np.array([[0.0, 0.0], [20.0, 10.0], [-25.0, 15.0]])
    _, tangents = light_gradients(d, 1.42, pts)
    for name, h in (("ring_radius_mm", 0.25), ("height_mm", 0.25), ("tilt_deg", 0.1), ("drive", 0.01)):
        up = light_fields(dataclasses.replace(d, **{name: getattr(d, name) + h}), 1.42, pts)
        down = light_fields(dataclasses.replace(d, **{name: getattr(d, name) - h}), 1.42, pts)
        for key in ("e_centre", "e_rings", "glare"):
            fd = (getattr(up, key) - getattr(down, key)) / (2 * h)
            ad = getattr(tangents[name], key)
            assert np.max(np.abs(ad - fd)) <= 5e-3 * np.max(np.abs(fd)), (name, key)


def test_constructed_optimum_is_found():
    """A contrast model with an analytic maximum: C(λ) = exp(−(λ − 1012 nm)²/(2·60²)) times
    sqrt(E) at the field centre under a ring of 8 single diodes at radius 90 mm, height 110 mm
    with a narrow beam, whose irradiance at the centre peaks where every diode aims at it,
    tilt* = atan(90/110) = 39.29°. CMA-ES (on the objective) and Adam (with the Dr.Jit gradient
    for the tilt, the analytic one for the band) must land within 1 nm and 0.2°."""
    base = dataclasses.replace(paper2_design(), led="ty50ir940", arrays=8, diodes_per_array=1, ring_radius_mm=90.0,
                               height_mm=110.0, diffuser_deg=0.0, polarised=False)
    band_star, width, tilt_star = 1012.0, 60.0, math.degrees(math.atan(90.0 / 110.0))
    bands, tilts = (800.0, 1600.0), (0.0, 75.0)
    centre = np.zeros((1, 2))

    def unpack(x):
        return bands[0] + x[0] * (bands[1] - bands[0]), tilts[0] + x[1] * (tilts[1] - tilts[0])

    def objective(x):
        band, tilt = unpack(np.clip(x, 0, 1))
        e = light_fields(dataclasses.replace(base, tilt_deg=tilt), 1.42, centre).e_centre[0]
        return math.exp(-((band - band_star) ** 2) / (2 * width**2)) * math.sqrt(e * 1e6)

    def value_and_grad(x):
        band, tilt = unpack(x)
        light, tangents = light_gradients(dataclasses.replace(base, tilt_deg=tilt), 1.42, centre, ("tilt_deg",))
        e, de = light.e_centre[0] * 1e6, tangents["tilt_deg"].e_centre[0] * 1e6
        c = math.exp(-((band - band_star) ** 2) / (2 * width**2))
        value = c * math.sqrt(e)
        return value, np.array([value * -(band - band_star) / width**2 * (bands[1] - bands[0]),
                                c * de / (2 * math.sqrt(e)) * (tilts[1] - tilts[0])])

    x, _, _ = cmaes_maximise(objective, 2, 400, seed=3, x0=np.array([0.2, 0.8]))
    band, tilt = unpack(x)
    assert abs(band - band_star) < 1.0 and abs(tilt - tilt_star) < 0.2
    x, _, _ = adam_maximise(value_and_grad, np.array([0.2, 0.8]), 150, rate=0.02)
    band, tilt = unpack(x)
    assert abs(band - band_star) < 1.0 and abs(tilt - tilt_star) < 0.2


def test_noise_without_fixed_pattern_is_the_studies_temporal_noise():
    from benchmark.design.evaluate import camera_sensor_model

    emva = camera_sensor_model("goldeye_p032").emva.model_copy(update={"prnu_fraction": 0.0, "dsnu_e": 0.0})
    signal = np.array([0.0, 10.0, 5e3, 1.5e5])
    ours = noise_e(signal, emva, np.full(4, 2e-3), 1.0)
    theirs = [temporal_noise_e(s, emva, 2e-3, 1.0) for s in signal]
    np.testing.assert_allclose(ours, theirs, rtol=1e-12)


def test_evaluator_matches_the_kernel_image():
    """The design evaluation (ring-reduced kernel × E, camera factor, glare) against the kernel
    estimator's image of the same member and design at the field centre, 10 mm from two thin deep
    veins (their shadow there is below 0.1 %): subsurface within 3 combined standard errors + 0.3 %,
    glare within 1 % (the image averages it over the pixel)."""
    member = Member(0, 2, 25.0, 1.2, 8.0, (Vein(5.0, 0.3), Vein(5.0, 0.3)), 7)
    design = paper2_design()
    band = 940.0
    budget = TableBudget(kernel_photons=100_000, shadow_photons_per_bin=500)
    tables = member_tables(member, band, budget, seed=11)
    population = Population("one", "", (member,))
    space = load_space("quick", {"objective": {"cnr_threshold": 5.0, "field_mm": [1.0, 1.0], "field_points": [1, 1]}})
    evaluator = Evaluator(space, population, {band: PopulationTables.stack(population, [tables])})
    light = light_fields(design, tables.n_skin, evaluator.field_points)
    conv = tables.ring_weight @ light.e_rings[0] + tables.beyond * light.e_centre[0]  # per batch
    predicted = light.camera[0] * conv * 1e6
    pixel = 0.25
    camera = {"name": "probe", "kind": "nir", "width_px": 4, "height_px": 4, "fx": design.camera_height_mm / pixel,
              "fy": design.camera_height_mm / pixel, "cx": 1.5, "cy": 1.5, "sensor": "firefly_mv_stereo",
              "exposure_s": 0.003, "filter": {"cwl_nm": 955.0, "fwhm_nm": 210.0}, "polarizer_deg": 90.0,
              "position_mm": [0.0, 0.0, design.camera_height_mm], "look_at_mm": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    renderer = member_renderer(member, band, leds=rig.led_arrays(design), camera=camera,
                               settings=KernelSettings(kernel_photons=200_000, profile_photons_per_bin=1_000, batches=4))
    image = renderer.render_band(band, spp=4, seed=5)
    sub = float(image.subsurface.mean())
    sub_se = float(np.sqrt(np.mean(image.stderr**2)))
    pred_se = float(predicted.std(ddof=1) / math.sqrt(len(predicted)))
    assert abs(sub - predicted.mean()) <= 3 * math.hypot(sub_se, pred_se) + 3e-3 * sub
    assert float(image.glare.mean()) == pytest.approx(light.glare[0] * 1e6, rel=1e-2)


def test_quick_study_writes_a_consistent_study(tmp_path):
    """`veinbench design --quick`: every output, the best design is the top-ranked evaluated one,
    the Pareto front rises in both power and visible fraction, intervals bracket their values."""
    import json

    out = tmp_path / "design"
    assert main(["design", "--quick", "--out", str(out), "--quiet"]) == 0
    for name in ("study.json", "designs.json", "summary.md", "pareto.png", "band.png", "strata.png", "optimisers.png",
                 "tables.npz"):
        assert (out / name).is_file(), name
    study = json.loads((out / "study.json").read_text())
    designs = read_designs(out / "designs.json")
    assert len(designs) == study["evaluated_designs"]
    feasible = [d for d in designs if d["feasible"]]
    assert study["best"]["feasible"]
    assert study["best"]["visible_fraction"] >= max(d["visible_fraction"] for d in feasible) - 1e-9
    front = study["pareto_front"]
    assert all(a["total_power_mW"] <= b["total_power_mW"] and a["visible_fraction"] < b["visible_fraction"]
               for a, b in zip(front, front[1:]))
    for key in ("best", "paper2"):
        s = study["standing"][key]
        assert s["ci95"][0] <= s["value"] <= s["ci95"][1]
        assert 0.0 <= s["value"] <= 1.0
    assert study["paper2"]["design"]["led"] == "smc940" and study["paper2"]["design"]["arrays"] == 12
    assert all(set(c["summary"]) == {"cmaes", "gradient"} for c in study["optimiser_comparison"])
    tables = (out / "tables.npz").stat().st_mtime
    assert main(["design", "--quick", "--out", str(out), "--quiet"]) == 0  # a rerun reuses the tables
    assert (out / "tables.npz").stat().st_mtime == tables
    assert json.loads((out / "study.json").read_text())["best"] == study["best"]


def _synthetic_evaluator(radii_mm: tuple[float, ...], shadow: float, design, frame_rate_hz: float = 30.0):
    """An evaluator on one field point, one member with veins of `radii_mm` all casting `shadow`,
    whose tables are given rather than tallied (ring weights 0.01 per annulus, beyond 0.02)."""
    space = dataclasses.replace(load_space("quick", {"objective": {"field_mm": [1.0, 1.0], "field_points": [1, 1]}}),
                                frame_rate_hz=frame_rate_hz)
    veins = tuple(Vein(5.0, r) for r in radii_mm)
    population = Population("synthetic", "", (Member(0, 2, 25.0, 1.2, 8.0, veins, 1),))
    v, j = len(veins), len(RING_EDGES_MM) - 1
    tables = PopulationTables(design.part.peak_nm, np.full((1, j), 0.01), np.array([0.02]), np.full((1, v), shadow),
                              np.zeros((1, v)), np.array([radii_mm]), np.full((1, v), 5.0), np.array([2]),
                              np.array([25.0]), 1.4, 0.0)
    return Evaluator(space, population, {design.part.peak_nm: tables}), tables


def _light(e_w_mm2: float, camera: float = 0.8):
    """Uniform irradiance `e_w_mm2` (W/mm²) at the point and on every annulus, no glare."""
    from benchmark.design.evaluate import LightFields

    return LightFields(np.array([e_w_mm2]), np.full((1, len(RING_EDGES_MM) - 1), e_w_mm2), np.array([camera]),
                       np.zeros(1), 1.0)


def _emva_sigma_e(signal_e: float, emva, exposure_s: float) -> float:
    """EMVA 1288 noise of one pixel (e⁻): √(μe + μd t + σr² + σq²/K² + (PRNU μe)² + DSNU²), K the
    system gain at the lowest analogue gain (the evaluator's), σq² = 1/12 DN²."""
    k = emva.system_gain_dn_per_e * emva.gain_min
    return math.sqrt(signal_e + emva.dark_current_at() * exposure_s + emva.read_noise_e**2 + 1 / 12 / k**2
                     + (emva.prnu_fraction * signal_e) ** 2 + emva.dsnu_e**2)


def test_vein_cnr_is_rose_contrast_times_the_footprint_over_the_noise():
    """Rose's model at auto-exposure: the background fills AUTO_EXPOSURE_FILL of the full well, so
    e_b = fill·FW whatever the light, e_v = S e_b, and CNR = (1 − S) e_b √n / σ(e_b) with
    √n = 2r/pixel (the vein's square footprint in pixels, at least one pixel) and σ the EMVA 1288
    noise; the exposure is t = fill·FW/(κ L_b), L_b = A (Σ w_j Ē_j + beyond·E)·10⁶ W m⁻² sr⁻¹.
    Veins of 1, 2 and 4 pixels across have CNRs in the ratio 1 : 2 : 4; a vein narrower than a
    pixel has the one-pixel CNR."""
    from benchmark.design.evaluate import camera_sensor_model
    from benchmark.studies.evaluate import AUTO_EXPOSURE_FILL

    design = dataclasses.replace(paper2_design(), led="swir1300", camera="goldeye_p032")
    probe, _ = _synthetic_evaluator((1.0,), 0.9, design)
    pixel_mm = probe.pixel_mm(design)
    radii = (0.25 * pixel_mm, 0.5 * pixel_mm, pixel_mm, 2 * pixel_mm)
    evaluator, tables = _synthetic_evaluator(radii, 0.9, design)
    emva = camera_sensor_model("goldeye_p032").emva
    kappa = float(evaluator.response(design)[0])
    exposure_s = 5e-3  # inside the sensor's range and one frame at 30 Hz
    full_well_e = AUTO_EXPOSURE_FILL * emva.full_well_e
    radiance = full_well_e / (kappa * exposure_s)  # W m⁻² sr⁻¹ that the auto-exposure meets at 5 ms
    e_w_mm2 = radiance / (0.8 * 1e6 * (tables.rings.sum() + tables.beyond[0]))
    cnr, exposure = evaluator.cnr(design, _light(e_w_mm2))
    assert exposure[0] == pytest.approx(exposure_s, rel=1e-9)
    expected = (1 - 0.9) * full_well_e * np.maximum(2 * np.array(radii) / pixel_mm, 1.0) \
        / _emva_sigma_e(full_well_e, emva, exposure_s)
    np.testing.assert_allclose(cnr[0, :, 0], expected, rtol=1e-9)
    np.testing.assert_allclose(cnr[0, :, 0] / cnr[0, 1, 0], [1.0, 1.0, 2.0, 4.0], rtol=1e-12)


def test_exposure_stops_at_one_frame_period_and_the_cnr_follows_the_photons():
    """Light too weak for auto-exposure within one frame at the space's frame rate: t = 1/f (below
    the sensor's longest exposure), e_b = κ L_b t < fill·FW, and the CNR has the EMVA noise of that
    signal; the frame rate limit binds (twice the frame rate halves the exposure and e_b)."""
    from benchmark.design.evaluate import camera_sensor_model
    from benchmark.studies.evaluate import AUTO_EXPOSURE_FILL

    design = dataclasses.replace(paper2_design(), led="swir1300", camera="goldeye_p032")
    emva = camera_sensor_model("goldeye_p032").emva
    for rate_hz in (30.0, 60.0):
        evaluator, tables = _synthetic_evaluator((1.0,), 0.8, design, frame_rate_hz=rate_hz)
        kappa = float(evaluator.response(design)[0])
        frame_s = 1.0 / rate_hz
        assert frame_s < emva.exposure_max_s
        radiance = 0.1 * AUTO_EXPOSURE_FILL * emva.full_well_e / (kappa * frame_s)  # a tenth of the fill in a frame
        e_w_mm2 = radiance / (0.8 * 1e6 * (tables.rings.sum() + tables.beyond[0]))
        cnr, exposure = evaluator.cnr(design, _light(e_w_mm2))
        assert exposure[0] == pytest.approx(frame_s, rel=1e-12)
        signal_e = kappa * radiance * frame_s
        footprint = max(2 * 1.0 / evaluator.pixel_mm(design), 1.0)
        assert cnr[0, 0, 0] == pytest.approx(0.2 * signal_e * footprint / _emva_sigma_e(signal_e, emva, frame_s),
                                             rel=1e-9)


def test_design_power_and_the_constraints_it_is_held_to():
    """Optical power N·I₀·2π/(m + 1) of N cos^m diodes (m = ln ½ / ln cos θ½): paper 2's 72 SMC940
    at 20 mW/sr, θ½ = 55° (m = 1.2470) give 72·20·2π/2.2470 = 4026.7 mW. `constraints` names the
    total power over the space's limit and an irradiance over the IEC 62471 exempt-group 100 W/m²,
    and nothing for a design within both."""
    from benchmark.design.space import IEC62471_EXEMPT_IR_W_M2

    design = paper2_design()
    m = math.log(0.5) / math.log(math.cos(math.radians(55.0)))
    assert design.total_power_mW() == pytest.approx(72 * 20.0 * 2 * math.pi / (m + 1), rel=1e-12)
    assert design.total_power_mW() == pytest.approx(4026.7, abs=0.1)
    assert dataclasses.replace(design, drive=0.5).total_power_mW() == pytest.approx(design.total_power_mW() / 2)
    evaluator, _ = _synthetic_evaluator((1.0,), 0.9, design)
    light = _light(1e-6)
    within = dataclasses.replace(evaluator.space, total_power_mW=4030.0)
    over = dataclasses.replace(evaluator.space, total_power_mW=4020.0)
    evaluator.space = within
    assert evaluator.constraints(design, dataclasses.replace(light, peak_irradiance_w_m2=99.9)) == []
    bright = evaluator.constraints(design, dataclasses.replace(light, peak_irradiance_w_m2=100.1))
    assert len(bright) == 1 and bright[0].startswith("irradiance 100.1 W/m2 > IEC 62471 exempt 100")
    evaluator.space = over
    assert evaluator.constraints(design, dataclasses.replace(light, peak_irradiance_w_m2=99.9)) == [
        "total_power_mW 4027 > 4020"]
    assert IEC62471_EXEMPT_IR_W_M2 == 100.0
    evaluator.space = dataclasses.replace(over, iec62471_exempt=False)
    assert evaluator.constraints(design, dataclasses.replace(light, peak_irradiance_w_m2=1e3)) == [
        "total_power_mW 4027 > 4020"]

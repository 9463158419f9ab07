"""Absolute radiance of layered skin: the image of a flat forearm patch (epidermis, 0.9 mm dermis,
fat, muscle; Fitzpatrick II, BMI 30) at 940 nm against the slab walk on the same layer stack.

The reference is built here from the scene's layer thicknesses and `materials.optical_properties`
of each layer, not through `render.scene_optics`, and run through a smooth Fresnel surface (the
MCML-validated slab code path), so the image's layer stack, per-region coefficients, top-layer
index and skin interface are all checked against it. Both use the similarity relation (the full-g
slab walk takes ~50 s here; similarity vs full g is tested in test_similarity.py).
"""
import math

import numpy as np

import materials
import render.validation as validation
import scenes
from render.image import CameraRenderer
from render.walk import RegionOptics

K_SIGMA = 4.0
BAND_NM = 940.0
#: The fast interface's model error against a smooth surface: it grows with absorption (measured
#: on the half-space: +0.7 % at μa 0.01 /mm, results/interface_error.md; +1.9 % at 0.05 /mm,
#: test_similarity.py) and is +2.5 to +3.4 % (± 0.5 %) on this stack (epidermis μa 0.29 /mm).
MODEL_ERROR = 0.04
LAYERS = ("epidermis", "dermis", "subcutaneous_fat", "muscle")


def _scene() -> scenes.Scene:
    """The flat patch without veins, one 1 W/sr diode at 56° and 2000 mm, camera 200 mm above."""
    theta, dist = validation.THETA_IN, validation.LED_DISTANCE_MM
    led = {"name": "l", "positions_mm": [[dist * math.sin(theta), 0.0, dist * math.cos(theta)]],
           "aim_point_mm": [0.0, 0.0, 0.0], "peak_nm": BAND_NM, "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 1000.0,
           "half_angle_deg": 60.0}
    camera = {"name": "c", "kind": "nir", "width_px": 16, "height_px": 16, "fx": 800.0, "fy": 800.0, "cx": 7.5,
              "cy": 7.5, "sensor": "firefly_mv_stereo", "exposure_s": 0.01, "position_mm": [0.0, 0.0, 200.0],
              "look_at_mm": [0.0, 0.0, 0.0]}
    return scenes.Scene.from_data({
        "name": "layered", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [400.0, 400.0]},
        "demographics": {"fitzpatrick": 2, "bmi": 30.0}, "layers": {"dermis": {"thickness_mm": 0.9}},
        "leds": [led], "cameras": [camera],
        "render": {"bands_nm": [BAND_NM], "interface": "fast", "similarity": True, "max_depth": 100000}})


def test_a_clear_absorbing_top_layer_attenuates_by_beer_lambert_along_both_legs():
    """Slab walk, two index-matched layers (n 1 everywhere, so no light is reflected back at the
    surface and each leg crosses the top layer once): a 0.2 mm non-scattering top layer with
    μa 0.5 /mm over a scattering half-space (μa 0.05, μs 2 /mm, g 0) dims the light that returns
    within 10° of the normal by exp(−μa d (1/μ_in + 1/μ_out)) exactly (μ_in = cos 56°,
    1/μ_out = 1.0077 ± 0.0077 over the cone), against the same half-space without the layer.
    Within 4σ + 0.1 % (the spread of 1/μ_out over the cone).

    Guards the walk's per-region coefficients in a stack (every MCML reference in
    test_slab_physics is one layer): e.g. `mua`/`mus` gathered for region 0 instead of `ph.region`,
    or a crossing that keeps the photon's old region."""
    mua_top, depth = 0.5, 0.2
    half, half_se = validation.cone_radiance_factor((math.inf,), 0.05, 2.0, 0.0, 1.0, 200_000, 4, seed=700)
    covered, covered_se = validation.cone_radiance_factor((depth, math.inf), [mua_top, 0.05], [0.0, 2.0], 0.0, 1.0,
                                                         200_000, 4, seed=800)
    expected = math.exp(-mua_top * depth * (1 / math.cos(validation.THETA_IN) + 1.0077))
    ratio = covered / half
    ratio_se = ratio * math.hypot(half_se / half, covered_se / covered)
    assert abs(ratio - expected) <= 0.001 * expected + K_SIGMA * ratio_se, (ratio, ratio_se, expected)


def slab_layered_factor(scene: scenes.Scene, paths: int = 200_000, passes: int = 4) -> tuple[float, float]:
    """(π L/E, standard error) of the scene's layer stack under a smooth surface, collimated light
    at 56°, exit within 10° of the normal; coefficients from `materials` (similarity applied)."""
    thickness = scene.layer_thicknesses_mm()
    bottoms = tuple(float(b) for b in np.cumsum([thickness[name] for name in LAYERS[:-1]])) + (math.inf,)
    props = [materials.optical_properties(t, BAND_NM) for t in scene.tissues().layers]
    assert [t.name for t in scene.tissues().layers] == list(LAYERS)
    mua, mus, g, n = (np.array([float(getattr(p, k)) for p in props]) for k in ("mua_mm", "mus_mm", "g", "n"))
    return validation.cone_radiance_factor(bottoms, mua, mus * (1 - g), 0.0, n, paths, passes, seed=500)


def test_layered_skin_image_radiance_matches_the_slab_walk_on_the_same_stack():
    """π L/E of the rendered patch (materials' coefficients through the scene) equals the slab
    walk's on the independently built stack within 4 % + 4σ; the layers matter (the same image
    with the dermis's coefficients everywhere differs by far more than the tolerance).

    Guards against (issue 16: absolute radiance was checked only on a homogeneous g = 0
    half-space) the image using another layer's refractive index at the surface
    (`set_index(optics.n[0])` → `n[1]` in `CameraRenderer.render_band`), a layer stack whose
    boundaries or coefficients are shifted by one layer, and g taken from the wrong region."""
    scene = _scene()
    reference, ref_se = slab_layered_factor(scene)
    renderer = CameraRenderer(scene, scene.cameras[0])
    irradiance = math.cos(validation.THETA_IN) / validation.LED_DISTANCE_MM ** 2 * 1e6  # W/m² for 1 W/sr
    image = renderer.render_band(BAND_NM, spp=512, seed=6)
    factor = math.pi * image.subsurface.mean() / irradiance
    se = math.pi * float(np.sqrt(np.sum(image.stderr ** 2)) / image.stderr.size) / irradiance
    assert abs(factor - reference) <= MODEL_ERROR * reference + K_SIGMA * math.hypot(se, ref_se), (
        factor, se, reference, ref_se)
    dermis = renderer.optics(BAND_NM)
    homogeneous = RegionOptics.for_geometry(renderer.geometry, dermis.mua_mm[1], dermis.mus_mm[1], dermis.g[1],
                                            dermis.n[1])
    flat = math.pi * renderer.render_band(BAND_NM, spp=128, seed=6, optics=homogeneous).subsurface.mean() / irradiance
    assert abs(flat - reference) > MODEL_ERROR * reference + K_SIGMA * math.hypot(se, ref_se), (flat, reference)

"""The similarity relation (g → 0, μs → μs(1 − g)) in images, against full-g rendering and against
the slab walk run with the full anisotropy (a code path that does not touch the image renderer's
skin interface, camera or `similarity` switch).

Half-space: μa 0.05, μs 10 /mm, g 0.8 (μs′ 2 /mm), n 1.4, one 1 W/sr diode at 56° and 2000 mm,
camera on the normal. Measured: slab walk, full g, 0.4817 ± 0.0029; its similarity twin
0.4888 ± 0.0039 (+1.5 %); image full g 0.4907 ± 0.0013 (+1.9 %, the fast interface at this μa);
image with similarity 0.4937 ± 0.0015 (+2.5 %).
"""
import math

import numpy as np
import pytest

import render.validation as validation
import scenes
from render.geometry import Geometry, LayerStack
from render.image import CameraRenderer
from render.probe_scenes import contrast, strip_scene
from render.walk import RegionOptics

K_SIGMA = 4.0
MUA_MM, MUS_MM, G, N = 0.05, 10.0, 0.8, 1.4
#: Model error allowed: the fast interface (+0.7 % at μa 0.01, +1.9 % here) and the similarity
#: relation (−1 %/+0.5 % on skin, results/interface_error.md; +1.5 % here) together.
MODEL_ERROR = 0.03


def slab_radiance_factor(mua_mm: float, mus_mm: float, g: float, paths: int = 250_000,
                         passes: int = 4) -> tuple[float, float]:
    """(π L/E, standard error) of a smooth-surface half-space lit by a collimated beam at 56°,
    from the slab walk (Henyey–Greenstein g as given, no similarity)."""
    return validation.cone_radiance_factor((math.inf,), mua_mm, mus_mm, g, N, paths, passes, seed=300)


def _half_space_scene() -> scenes.Scene:
    """A 400 mm patch, camera 200 mm above on the normal (16 x 16 px), one diode at 56°."""
    theta, dist = validation.THETA_IN, validation.LED_DISTANCE_MM
    led = {"name": "l", "positions_mm": [[dist * math.sin(theta), 0.0, dist * math.cos(theta)]],
           "aim_point_mm": [0.0, 0.0, 0.0], "peak_nm": 940.0, "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 1000.0,
           "half_angle_deg": 60.0}
    camera = {"name": "c", "kind": "nir", "width_px": 16, "height_px": 16, "fx": 800.0, "fy": 800.0, "cx": 7.5,
              "cy": 7.5, "sensor": "firefly_mv_stereo", "exposure_s": 0.01, "position_mm": [0.0, 0.0, 200.0],
              "look_at_mm": [0.0, 0.0, 0.0]}
    return scenes.Scene.from_data({
        "name": "half-space", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [400.0, 400.0]},
        "demographics": {"fitzpatrick": 1, "bmi": 25.0}, "leds": [led], "cameras": [camera],
        "render": {"bands_nm": [940.0], "interface": "fast", "max_depth": 100000}})


def _image_factor(similarity: bool, spp: int = 512, seed: int = 2) -> tuple[float, float]:
    """(π L/E, standard error) of the rendered half-space, with or without the similarity relation."""
    scene = _half_space_scene()
    renderer = CameraRenderer(scene, scene.cameras[0], similarity=similarity)
    optics = RegionOptics.for_geometry(renderer.geometry, MUA_MM, MUS_MM, G, N, similarity=renderer.similarity)
    image = renderer.render_band(940.0, spp=spp, seed=seed, optics=optics)
    irradiance = math.cos(validation.THETA_IN) / validation.LED_DISTANCE_MM ** 2 * 1e6  # W/m² for 1 W/sr
    se = float(np.sqrt(np.sum(image.stderr ** 2)) / image.stderr.size)
    return math.pi * image.subsurface.mean() / irradiance, math.pi * se / irradiance


def test_similarity_and_full_g_images_match_the_full_g_slab_walk():
    """Full-g image and similarity image each within 3 % + 4σ of the slab walk with the full g,
    and within 2 % + 4σ of each other.

    Guards against a similarity relation that does not keep μs′ (e.g. `mus * (1 - gg)` → `mus` or
    `mus * gg` in `RegionOptics.for_geometry`, or g left unchanged: the image is then ~5× darker or
    brighter), and against a `similarity=False` renderer that applies it anyway."""
    reference, ref_se = slab_radiance_factor(MUA_MM, MUS_MM, G)
    full, full_se = _image_factor(similarity=False)
    similar, similar_se = _image_factor(similarity=True)
    for value, se in ((full, full_se), (similar, similar_se)):
        assert abs(value - reference) <= MODEL_ERROR * reference + K_SIGMA * math.hypot(se, ref_se), (
            value, se, reference, ref_se)
    assert abs(similar - full) <= 0.02 * full + K_SIGMA * math.hypot(similar_se, full_se), (similar, full)


def test_similarity_keeps_the_vein_contrast_of_full_g_rendering():
    """The strip probe (vein centre 1.9 mm deep, radius 0.9 mm, in the fat; 940 nm): the vein contrast IC with the
    similarity relation equals the full-g IC within 4σ, and both show the vein (IC > 8σ).
    (No independent IC number: the check is that the relation keeps the contrast within noise.)"""
    values = {}
    for similarity, spp in ((False, 128), (True, 256)):
        scene = strip_scene(depth_mm=1.9, radius_mm=0.9, similarity=similarity)
        image = CameraRenderer(scene, scene.cameras[0]).render_band(940.0, spp=spp, seed=5)
        values[similarity] = contrast(image, scene, 0.9)
    (ic_full, se_full), (ic_sim, se_sim) = values[False], values[True]
    assert ic_full > 8 * se_full and ic_sim > 8 * se_sim, values
    assert abs(ic_sim - ic_full) <= K_SIGMA * math.hypot(se_full, se_sim), values


@pytest.mark.parametrize("g", [0.0, 0.9])
def test_similarity_optics_keep_the_reduced_scattering(g):
    """`RegionOptics.for_geometry(similarity=True)` gives g = 0 and μs = μs(1 − g) in every region."""
    geo = Geometry(LayerStack((1.0, math.inf)))
    optics = RegionOptics.for_geometry(geo, [0.1, 0.2], [20.0, 10.0], [g, g], [1.4, 1.4], similarity=True)
    np.testing.assert_allclose(optics.mus_mm[:2], np.array([20.0, 10.0]) * (1 - g))
    np.testing.assert_array_equal(optics.g[:2], 0.0)
    np.testing.assert_allclose(optics.mua_mm[:2], [0.1, 0.2])

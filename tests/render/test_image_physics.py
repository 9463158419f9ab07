"""Image-level physics: polariser transmission of glare and of depolarised subsurface light, vein
contrast against wavelength, depth and skin type, and position independence. Each claim is
checked beyond its Monte Carlo standard error (k standard errors, k = 3). Absolute radiometry
(N diodes, inverse square, exact interface) is in test_image_radiometry.py."""
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import render.sensors

from render.image import CameraRenderer
from render.probe_scenes import contrast, ring_leds, strip_scene

K_SIGMA = 3.0


def _render(scene, band_nm, spp=128, seed=3):
    return CameraRenderer(scene, scene.cameras[0]).render_band(band_nm, spp=spp, seed=seed)


def _ic(depth_mm=2.0, fitzpatrick=2, band_nm=940.0, spp=128, radius_mm=0.75):
    scene = strip_scene(depth_mm=depth_mm, radius_mm=radius_mm, fitzpatrick=fitzpatrick, band_nm=band_nm)
    return contrast(_render(scene, band_nm, spp), scene, radius_mm)


def test_vein_contrast_higher_in_nir_than_blue():
    """A 2 mm-deep vein in light skin: IC(940 nm) > IC(470 nm) (paper 2's NIR vs visible finding)."""
    ic_nir, se_nir = _ic(band_nm=940.0)
    ic_blue, se_blue = _ic(band_nm=470.0)
    assert ic_nir - ic_blue > K_SIGMA * math.hypot(se_nir, se_blue), (ic_nir, se_nir, ic_blue, se_blue)


def test_vein_contrast_falls_with_depth():
    ics = [_ic(depth_mm=d, spp=768) for d in (1.8, 2.6, 3.4)]
    for (a, sa), (b, sb) in zip(ics, ics[1:]):
        assert a - b > K_SIGMA * math.hypot(sa, sb), ics


def test_dark_skin_lowers_contrast_in_blue():
    """At 470 nm melanin (Fitzpatrick VI) dims the light that saw the vein, but not the surface glare.
    (A shallow dermal vein, since blue light barely reaches the fat.)"""
    ic_light, se_light = _ic(fitzpatrick=1, band_nm=470.0, depth_mm=0.6, radius_mm=0.25, spp=768)
    ic_dark, se_dark = _ic(fitzpatrick=6, band_nm=470.0, depth_mm=0.6, radius_mm=0.25, spp=768)
    assert ic_light - ic_dark > K_SIGMA * math.hypot(se_light, se_dark), (ic_light, ic_dark)


def _polariser_transmittances() -> tuple[float, float]:
    """(T1, T2) of the rig's sheet polarisers, read from the sensor file (not from the renderer)."""
    data = yaml.safe_load((Path(render.sensors.__file__).parent / "firefly_mv_stereo.yaml").read_text())
    pol = data["sensor"]["polarizer"]
    return float(pol["t1"]), float(pol["t2"])


@pytest.fixture(scope="module")
def polariser_images():
    """The strip lit by 4 LEDs near the camera axis (so the glare highlight is in view), same seed:
    no polarisers at all, an LED polariser at 0° only, and LED 0° with the camera at 0°, 45°, 90°."""
    images = {}
    for key, led_deg, cam_deg in (("none", None, None), ("led", 0.0, None), (0, 0.0, 0.0), (45, 0.0, 45.0),
                                  (90, 0.0, 90.0)):
        leds = ring_leds(count=4, radius_mm=6.0, height_mm=100.0, polarizer_deg=led_deg)
        images[key] = _render(strip_scene(leds=leds, camera_polarizer_deg=cam_deg), 940.0, spp=16)
    return images


def test_depolarised_subsurface_light_passes_each_polariser_with_the_mean_transmittance(polariser_images):
    """Subsurface light is unpolarised after its first scattering, so each polariser it crosses
    passes (T1 + T2)/2 of it, whatever the camera polariser's angle: per pixel, the image behind
    an LED polariser and a camera polariser at 0°, 45° or 90° is ((T1 + T2)/2)² of the image
    without polarisers (same seed, so to float32 rounding), and (T1 + T2)/2 behind the LED
    polariser alone. T1, T2 from the sensor file.

    Guards against (issue 16): `t_unpol = POLARIZER_T1` in `SkinSurface.__init__` (depolarised light
    treated as if aligned with the polariser), which the old "crossed within 10 % of parallel"
    check passed because the factor is the same at every camera angle."""
    t1, t2 = _polariser_transmittances()
    t_unpol = (t1 + t2) / 2
    plain = polariser_images["none"].subsurface
    np.testing.assert_allclose(polariser_images["led"].subsurface, t_unpol * plain, rtol=1e-5)
    for angle in (0, 45, 90):
        np.testing.assert_allclose(polariser_images[angle].subsurface, t_unpol ** 2 * plain, rtol=1e-5,
                                   err_msg=f"camera polariser at {angle} deg")


def test_glare_follows_malus_law_through_the_led_and_camera_polarisers(polariser_images):
    """Near-normal specular reflection keeps a linear polarisation (r_s ≈ r_p), so light through
    an LED polariser (Stokes I·((T1+T2)/2, (T1−T2)/2, 0, 0)) and a camera polariser at angle θ
    gives glare/glare_unpolarised = [(T1+T2)² + (T1−T2)² cos 2θ]/4: (T1² + T2²)/2 parallel, ((T1+T2)/2)²
    at 45°, T1·T2 crossed; (T1+T2)/2 behind the LED polariser alone (Malus, in Stokes form).
    Tolerances: 1 % for the tilt of the highlight's half vectors (≤ 6° here: second order) where the
    prediction is not small; crossed, the tilted microfacets rotate the plane by ~1-2° and leak
    t_d² sin² 2ε, so crossed lies between T1·T2 and 4·T1·T2 (measured 2.8·T1·T2)."""
    t1, t2 = _polariser_transmittances()
    glare = {key: image.glare.mean() for key, image in polariser_images.items()}
    assert glare["none"] > 0.05 * polariser_images["none"].subsurface.mean(), "the highlight must be in view"
    ratio = {key: value / glare["none"] for key, value in glare.items()}
    assert ratio["led"] == pytest.approx((t1 + t2) / 2, rel=1e-3)
    assert ratio[0] == pytest.approx((t1 ** 2 + t2 ** 2) / 2, rel=0.01)
    assert ratio[45] == pytest.approx(((t1 + t2) / 2) ** 2, rel=0.01)
    assert 0.99 * t1 * t2 < ratio[90] < 4 * t1 * t2, ratio[90]


def test_image_is_independent_of_where_the_patch_sits():
    """The same vein, camera and LEDs translated 30 mm along x and y give the same image within
    0.5 % + noise: no float32 offset drift across a 60 mm field of view."""
    at_origin = _render(strip_scene(offset_mm=(0.0, 0.0)), 940.0, spp=64, seed=8)
    shifted = _render(strip_scene(offset_mm=(30.0, 30.0)), 940.0, spp=64, seed=9)
    a, b = at_origin.radiance.mean(), shifted.radiance.mean()
    se = math.hypot(np.sqrt(np.sum(at_origin.stderr ** 2)), np.sqrt(np.sum(shifted.stderr ** 2))) / at_origin.radiance.size
    assert abs(a - b) <= 0.005 * a + K_SIGMA * se, (a, b, se)

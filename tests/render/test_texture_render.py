"""Skin texture screens in the renderer (render.texture): a uniform ink film scales the image by
exactly 10^(−2 OD); the melanin screen follows the epidermis's melanin absorption band by band (so
its contrast fades from 850 to 1300 nm); a screen that absorbs nothing leaves the image bit-identical.

Textured and plain renders share their seed: the screens draw no random numbers, so the ink's
factor is exact up to float32 rounding and the melanin's map is compared pixel by pixel.
"""
import csv
from pathlib import Path

import numpy as np
import pytest

import materials
from render.image import CameraRenderer
from render.truth import camera_truth
from scenes.texture import surface_uv_mm
from render.probe_scenes import ring_leds, strip_scene

SEED = 3


def _render(scene, band_nm=940.0, spp=16):
    return CameraRenderer(scene, scene.cameras[0]).render_band(band_nm, spp=spp, seed=SEED)


def _near_leds():
    """LEDs close to the camera axis, so that the strip also sees glare."""
    return ring_leds(count=4, radius_mm=6.0, height_mm=100.0)


def test_a_uniform_ink_film_scales_subsurface_light_and_glare_by_ten_to_minus_two_od():
    """Light enters and leaves through the film (10^−OD each way); the glare, reflected by the skin
    beneath it, also crosses it twice. Per pixel within float32 rounding (1e-5)."""
    od = 0.2
    plain = strip_scene(leds=_near_leds())
    inked = plain.with_overrides({"site.texture": [{"kind": "ink", "optical_density": od, "coverage": 1.0,
                                                    "feature_mm": 1.0, "seed": 0}]})
    a, b = _render(plain), _render(inked)
    assert a.glare.sum() > 0.05 * a.subsurface.sum()
    np.testing.assert_allclose(b.subsurface, a.subsurface * 10 ** (-2 * od), rtol=1e-5)
    np.testing.assert_allclose(b.glare, a.glare * 10 ** (-2 * od), rtol=1e-5)


def test_a_screen_that_absorbs_nothing_is_bit_identical():
    """A melanin screen on an epidermis without melanin (τ = 0 everywhere) changes no bit."""
    plain = strip_scene(leds=_near_leds()).with_overrides({"layers.epidermis.tissue": {"melanin_fraction": 0.0}})
    screened = plain.with_overrides({"site.texture": [{"kind": "melanin", "amplitude": 0.5, "feature_mm": 1.0,
                                                       "seed": 0}]})
    a, b = _render(plain), _render(screened)
    for key in ("radiance", "subsurface", "glare", "stderr"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key


#: Eumelanosome μa at 500 nm (519 cm⁻¹) and its power-law exponent past the Sarna & Swartz data
#: (Jacques 2013, Phys Med Biol 58:R37, eq. 8 and Fig. 12 legend).
MELANOSOME_MUA500_MM = 51.9
EUMELANIN_EXPONENT = 2.46


def _published_melanin_mua_mm(melanin_fraction: float, band_nm: float) -> float:
    """Melanin μa of an epidermis (mm⁻¹) from the published numbers, not from the code: the Sarna &
    Swartz eumelanin curve (materials/data) scaled to 519 cm⁻¹ at 500 nm, ∝ λ^−2.46 past its last point."""
    path = Path(materials.__file__).parent / "data" / "melanin_extinction_sarna_swartz.csv"
    with open(path, newline="") as f:
        rows = [(float(r["wavelength_nm"]), float(r["ext_cm-1_per_mg_per_mL"])) for r in csv.DictReader(f)
                if r["species"] == "eumelanin"]
    wl, ext = np.array(rows).T
    at_500 = np.interp(500.0, wl, ext)
    if band_nm <= wl[-1]:
        shape = np.interp(band_nm, wl, ext) / at_500
    else:
        shape = ext[-1] / at_500 * (band_nm / wl[-1]) ** -EUMELANIN_EXPONENT
    return melanin_fraction * MELANOSOME_MUA500_MM * float(shape)


def _melanin_response(band_nm):
    """Per-pixel log(textured / plain) regressed on the prediction −2τ(x) of a single crossing in
    and out at the pixel's skin point: (slope, its standard error, std of the measured log ratio)."""
    plain = strip_scene(fitzpatrick=6, band_nm=band_nm)
    texture = {"kind": "melanin", "amplitude": 0.5, "feature_mm": 3.0, "seed": 1}
    textured = plain.with_overrides({"site.texture": [texture]})
    a, b = _render(plain, band_nm, spp=64), _render(textured, band_nm, spp=64)
    truth = camera_truth(textured, textured.cameras[0])
    u, v = surface_uv_mm("planar", truth.surface_point_mm)
    screen = textured.site.texture[0]
    epidermis = textured.tissues().layers[0]
    assert epidermis.pheomelanin_ratio == 0.0  # the published curve below is eumelanin's
    unit = _published_melanin_mua_mm(epidermis.melanin_fraction, band_nm) * textured.layer_thicknesses_mm()["epidermis"]
    predicted = (-2 * unit * np.maximum(screen.amplitude * screen.field(u, v), -1)).ravel()
    measured = np.log(b.radiance / a.radiance).ravel()
    slope, intercept = np.polyfit(predicted, measured, 1)
    residual = measured - (slope * predicted + intercept)
    slope_se = residual.std() / (predicted.std() * np.sqrt(predicted.size / 16))  # ~16 px per independent sample
    return slope, slope_se, measured.std()


def test_melanin_texture_follows_the_melanin_absorption_and_fades_at_long_wavelengths():
    """Fitzpatrick VI, melanin ±50 % with 3 mm correlation length. The image's log contrast follows
    the predicted −2τ(x), τ from the published eumelanin absorption (Sarna & Swartz shape, 519 cm⁻¹
    at 500 nm, λ^−2.46 tail: computed here, not by render.texture) × the epidermis's melanin and
    thickness, with the same slope at 850 and 1300 nm (within 0.9–1.4: internal reflections cross
    the basal layer again, the diffuse spread blurs the exit side; measured 1.17 and 1.18), and is
    weaker at 1300 nm by the published absorption ratio (1300/850)^2.46 = 2.84 (± 25 %, measured 2.58).

    Guards against (issue 16) a wrong screen τ in `render.texture`, e.g. `melanin_screen_mua_mm`
    without the melanin fraction (τ 6.5× too large for type VI), which the old version of this test
    passed because it predicted τ with that same function."""
    slope_850, se_850, contrast_850 = _melanin_response(850.0)
    slope_1300, se_1300, contrast_1300 = _melanin_response(1300.0)
    for slope, se in ((slope_850, se_850), (slope_1300, se_1300)):
        assert 0.9 < slope < 1.4, (slope, se)
    assert abs(slope_850 - slope_1300) < 3 * np.hypot(se_850, se_1300) + 0.05, (slope_850, slope_1300)
    ratio = (1300.0 / 850.0) ** EUMELANIN_EXPONENT  # 2.84, both bands past the data's 820 nm
    assert contrast_850 / contrast_1300 == pytest.approx(ratio, rel=0.25)  # measured 2.58

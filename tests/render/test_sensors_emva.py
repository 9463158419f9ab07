"""EMVA 1288 camera chain: photon transfer, saturation, dark current, radiometry, validation."""
import math

import numpy as np
import pytest
from scipy.constants import c, h

from render.sensors import EmvaParameters, LedSpectrum, load_sensor, photon_transfer, pixel_rays
from render.sensors.emva import QUANTISATION_VARIANCE_DN2

LED = LedSpectrum(peak_nm=940.0, fwhm_nm=50.0)


@pytest.fixture(scope="module")
def goldeye():
    return load_sensor("goldeye_p032")


def flat(sensor, radiance, n_bands=1):
    return np.full((n_bands, sensor.camera.height, sensor.camera.width), radiance)


def test_photon_transfer_line_matches_the_emva_model_within_5_percent(goldeye):
    emva = goldeye.emva
    rng = np.random.default_rng(1288)
    bands = np.array([940.0])
    bright, dark = flat(goldeye, 0.05), flat(goldeye, 0.0)
    rate = goldeye.expose(bright, bands, LED, 1e-3, 1.0, rng).electrons_mean.max() / 1e-3  # e-/s, brightest pixel
    t_full = emva.full_well_e / rate
    exposures = np.linspace(0.04, 1.5, 16) * t_full  # from 4 % to beyond saturation
    pairs = [
        tuple(goldeye.expose(image, bands, LED, t, 1.0, rng).dn for _ in range(2))
        for t in exposures
        for image in (bright, dark)
    ]
    ptc = photon_transfer(pairs[0::2], pairs[1::2])
    k, sigma_d = emva.system_gain_dn_per_e, emva.read_noise_e
    assert ptc.fitted.sum() >= 6 and not ptc.fitted[-1]
    assert ptc.gain_dn_per_e == pytest.approx(k, rel=0.05)
    assert ptc.slope_dn_per_e == pytest.approx(k, rel=0.05)
    assert ptc.intercept_dn2 == pytest.approx(k**2 * sigma_d**2 + QUANTISATION_VARIANCE_DN2, rel=0.05)
    assert ptc.read_noise_e == pytest.approx(sigma_d, rel=0.05)
    # past saturation the variance collapses below the photon-transfer line (EMVA's saturation mark)
    line = ptc.intercept_dn2 + ptc.slope_dn_per_e * ptc.signal_dn[-1]
    assert ptc.variance_dn2[-1] < 0.5 * line


def test_saturation_at_full_well_and_adc_clipping(goldeye):
    emva = goldeye.emva
    rng = np.random.default_rng(3)
    frame = goldeye.expose(flat(goldeye, 50.0), [940.0], LED, 0.01, 1.0, rng)
    assert frame.dn.dtype == np.uint16 and frame.metadata["saturated_fraction"] == 1.0
    expected = emva.offset_dn + emva.system_gain_dn_per_e * emva.full_well_e
    assert frame.dn.mean() == pytest.approx(expected, rel=0.002)
    hot = goldeye.model_copy(update={"emva": EmvaParameters(**{**emva.model_dump(), "system_gain_dn_per_e": 0.2})})
    frame = hot.expose(flat(hot, 50.0), [940.0], LED, 0.01, 1.0, rng)
    assert frame.dn.max() == emva.max_dn == 2**14 - 1 and np.all(frame.dn == emva.max_dn)


def test_dark_current_doubles_per_doubling_temperature_and_accumulates(goldeye):
    emva = goldeye.emva
    ref = emva.dark_current_at(emva.dark_reference_c)
    assert ref == emva.dark_current_e_per_s
    assert emva.dark_current_at(emva.dark_reference_c + emva.dark_doubling_k) == pytest.approx(2 * ref, rel=1e-12)
    t = 0.5
    frame = goldeye.expose(flat(goldeye, 0.0), [940.0], LED, t, 1.0, np.random.default_rng(9))
    expected = emva.offset_dn + emva.system_gain_dn_per_e * emva.dark_current_at() * t
    noise = emva.system_gain_dn_per_e * math.sqrt(emva.read_noise_e**2 + emva.dsnu_e**2 + emva.dark_current_at() * t)
    assert abs(frame.dn.mean() - expected) < 4 * noise / math.sqrt(frame.dn.size)


def test_camera_equation_and_cos4_falloff(goldeye):
    # μ_e = L · π/(4N²) · T · A_pix · t · QE(λ) · λ/(hc), times cos⁴ of the pixel's field angle
    radiance, t = 0.02, 2e-3
    frame = goldeye.expose(flat(goldeye, radiance), [1300.0], LED, t, 1.0, np.random.default_rng(0))
    o, cam = goldeye.optics, goldeye.camera
    on_axis = (radiance * math.pi / (4 * o.f_number**2) * o.lens_transmission * (o.pixel_pitch_um * 1e-6) ** 2
               * t * goldeye.emva.qe(1300.0) * 1300e-9 / (h * c))
    v, u = 0, 0  # corner pixel: tan θ from the (undistorted) pinhole geometry
    tan2 = ((u - cam.cx) / cam.fx) ** 2 + ((v - cam.cy) / cam.fy) ** 2
    cos4 = 1.0 / (1.0 + tan2) ** 2
    assert frame.electrons_mean[v, u] == pytest.approx(on_axis * cos4, rel=1e-9)
    assert pixel_rays(cam)[v, u, 2] ** 4 == pytest.approx(cos4, rel=1e-9)


def test_analog_gain_scales_the_signal():
    stereo = load_sensor("firefly_mv_stereo")
    cam = stereo.left
    rng = np.random.default_rng(4)
    image = flat(cam, 2.0)
    frames = [cam.expose(image, [940.0], LED, 2e-3, gain, rng) for gain in (1.0, 2.0)]
    assert all(f.metadata["saturated_fraction"] == 0.0 for f in frames)
    one, two = (f.dn.astype(float) - cam.emva.offset_dn for f in frames)
    assert two.mean() / one.mean() == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"exposure_s": 5.0}, "exposure_s"),
        ({"gain": 2.0}, "gain"),
        ({"radiance": np.zeros((1, 10, 10))}, "radiance_bands"),
        ({"radiance": -1.0}, "radiance_bands"),
    ],
)
def test_expose_rejects_bad_input(goldeye, kwargs, field):
    radiance = kwargs.get("radiance", 0.01)
    image = radiance if isinstance(radiance, np.ndarray) else flat(goldeye, radiance)
    with pytest.raises(ValueError, match=field):
        goldeye.expose(image, [940.0], LED, kwargs.get("exposure_s", 1e-3), kwargs.get("gain", 1.0),
                       np.random.default_rng(0))


def test_expose_requires_an_explicit_generator(goldeye):
    with pytest.raises(ValueError, match="rng"):
        goldeye.expose(flat(goldeye, 0.01), [940.0], LED, 1e-3, 1.0, 42)


def test_emva_parameters_validate_fields(goldeye):
    base = goldeye.emva.model_dump()
    for update, field in (({"offset_dn": 20000.0}, "offset_dn"), ({"read_noise_e": -1.0}, "read_noise_e"),
                          ({"bit_depth": 17}, "bit_depth"), ({"gain_max": 0.5}, "gain_max")):
        with pytest.raises(ValueError, match=field):
            EmvaParameters(**{**base, **update})

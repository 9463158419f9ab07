"""Band weights, band choice, filter and polariser models against analytic results."""
import math

import numpy as np
import pytest
from scipy.constants import c, h
from scipy.optimize import brentq

from render.sensors import (
    BandpassFilter,
    LedSpectrum,
    Polarizer,
    TabulatedCurve,
    band_weights,
    choose_bands,
    load_sensor,
)

SIGMA_PER_FWHM = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


def photons_per_joule(lam_nm):
    return lam_nm * 1e-9 / (h * c)


def test_led_spectrum_is_normalised_with_requested_fwhm():
    led = LedSpectrum(peak_nm=940.0, fwhm_nm=45.0)
    lam = np.arange(700.0, 1200.0, 0.01)
    assert np.trapezoid(led(lam), lam) == pytest.approx(1.0, rel=1e-9)
    assert led(940.0 + 22.5) / led(940.0) == pytest.approx(0.5, rel=1e-12)


def test_table_led_spectrum_is_normalised():
    led = LedSpectrum(table=TabulatedCurve(wavelength_nm=(900, 940, 980), values=(0.0, 1.0, 0.0)))
    lam = np.linspace(900, 980, 8001)
    assert np.trapezoid(led(lam), lam) == pytest.approx(1.0, rel=1e-9)  # triangle of area 40 → peak 1/40
    assert led(940.0) == pytest.approx(1.0 / 40.0, rel=1e-12)


def test_band_weights_integrate_gaussian_led_times_linear_qe():
    # ∫ N(λ; λ0, σ) (a + b(λ − λ0)) λ/(hc) dλ = (a λ0 + b σ²) · 1e-9/(hc)  (λ in nm)
    led = LedSpectrum(peak_nm=940.0, fwhm_nm=50.0)
    sigma, a, b = 50.0 * SIGMA_PER_FWHM, 0.6, -0.001
    qe = TabulatedCurve(wavelength_nm=(700.0, 1200.0), values=(a + b * (700 - 940), a + b * (1200 - 940)))
    bands = np.arange(940.0 - 7 * sigma, 940.0 + 7 * sigma, 0.5)
    exact = (a * 940.0 + b * sigma**2) * 1e-9 / (h * c)
    assert band_weights(bands, led, None, qe).sum() == pytest.approx(exact, rel=1e-8)


def test_band_weights_integrate_product_of_two_gaussians():
    # Gaussian LED × Gaussian filter: ∫ = T0 σf/√(σl²+σf²) exp(−Δ²/2(σl²+σf²)) · μ* 1e-9/(hc)
    led = LedSpectrum(peak_nm=940.0, fwhm_nm=40.0)
    filt = BandpassFilter(cwl_nm=950.0, fwhm_nm=20.0, shape="gaussian", peak_transmission=0.8, blocking_od=10.0)
    sl, sf = 40.0 * SIGMA_PER_FWHM, 20.0 * SIGMA_PER_FWHM
    s2 = sl**2 + sf**2
    mean = (940.0 * sf**2 + 950.0 * sl**2) / s2
    exact = 0.8 * sf / math.sqrt(s2) * math.exp(-(10.0**2) / (2 * s2)) * photons_per_joule(mean)
    bands = np.arange(800.0, 1080.0, 0.25)
    assert band_weights(bands, led, filt, None).sum() == pytest.approx(exact, rel=1e-7)


def test_single_band_is_the_monochromatic_limit():
    qe = TabulatedCurve(wavelength_nm=(800.0, 900.0), values=(0.3, 0.2))
    filt = BandpassFilter(cwl_nm=850.0, fwhm_nm=60.0, peak_transmission=0.9)
    w = band_weights(np.array([850.0]), LedSpectrum(peak_nm=850.0), filt, qe)
    assert w[0] == pytest.approx(filt(850.0) * 0.25 * photons_per_joule(850.0), rel=1e-12)


def test_band_weights_reject_unsorted_bands():
    with pytest.raises(ValueError, match="bands_nm"):
        band_weights(np.array([950.0, 940.0]), LedSpectrum(), None, None)


@pytest.mark.parametrize("preset, n_bands", [("goldeye_p032", 5), ("goldeye_p032", 7), ("firefly_mv_stereo", 5)])
def test_chosen_bands_capture_the_product_and_a_smooth_spectrum(preset, n_bands):
    sensor = load_sensor(preset)
    sensor = getattr(sensor, "left", sensor)
    led = LedSpectrum(peak_nm=940.0, fwhm_nm=50.0)
    bands = choose_bands(led, sensor.filter, sensor.emva.qe, n_bands)
    w = band_weights(bands, led, sensor.filter, sensor.emva.qe)
    lam = np.arange(600.0, 1300.0, 0.01)
    density = led(lam) * (sensor.filter(lam) if sensor.filter else 1.0) * sensor.emva.qe(lam) * photons_per_joule(lam)
    assert w.sum() == pytest.approx(np.trapezoid(density, lam), rel=0.01)
    radiance = np.exp(-(lam - 900.0) / 150.0)  # a smoothly falling tissue-like spectrum
    exact = np.trapezoid(density * radiance, lam)
    assert (w * np.exp(-(bands - 900.0) / 150.0)).sum() == pytest.approx(exact, rel=0.01)


def test_choose_bands_refuses_too_few_bands_and_no_overlap():
    qe = load_sensor("goldeye_p032").emva.qe
    with pytest.raises(ValueError, match="n_bands"):
        choose_bands(LedSpectrum(peak_nm=940.0, fwhm_nm=50.0), None, qe, 2)
    with pytest.raises(ValueError, match="do not overlap"):
        choose_bands(LedSpectrum(peak_nm=600.0, fwhm_nm=20.0), None, qe, 5)


def test_flat_top_filter_half_power_points_edges_and_blocking():
    f = BandpassFilter(cwl_nm=955.0, fwhm_nm=210.0, peak_transmission=0.9, blocking_od=4.0, edge_nm=10.0)
    assert f(955.0) == pytest.approx(0.9, rel=1e-9)
    assert f(850.0) == pytest.approx(0.5 * (0.9 + 1e-4), rel=1e-6)
    assert f(1060.0) == pytest.approx(0.5 * (0.9 + 1e-4), rel=1e-6)
    assert f(700.0) == pytest.approx(1e-4, rel=1e-9)
    lo = lambda frac: brentq(lambda x: f(x) - (1e-4 + frac * (0.9 - 1e-4)), 800.0, 900.0)  # noqa: E731
    assert lo(0.9) - lo(0.1) == pytest.approx(10.0, rel=0.01)


def test_gaussian_filter_fwhm():
    f = BandpassFilter(cwl_nm=940.0, fwhm_nm=10.0, shape="gaussian", peak_transmission=0.9, blocking_od=6.0)
    assert (f(945.0) - 1e-6) / (f(940.0) - 1e-6) == pytest.approx(0.5, rel=1e-12)


def test_polarizer_definitions():
    p = Polarizer(t1=0.8, t2=0.0008)
    assert p.extinction_ratio == pytest.approx(1000.0)
    assert p.degree_of_polarization == pytest.approx((0.8 - 0.0008) / 0.8008)


@pytest.mark.parametrize(
    "build, field",
    [
        (lambda: LedSpectrum(fwhm_nm=-5.0), "fwhm_nm"),
        (lambda: TabulatedCurve(wavelength_nm=(900, 900), values=(0.1, 0.2)), "wavelength_nm"),
        (lambda: TabulatedCurve(wavelength_nm=(900, 950), values=(0.1, 1.2)), "values"),
        (lambda: Polarizer(t1=0.5, t2=0.6), "t2"),
        (lambda: BandpassFilter(peak_transmission=1.5), "peak_transmission"),
        (lambda: BandpassFilter(peak_transmission=0.5, blocking_od=0.1), "blocking_od"),
    ],
)
def test_bad_parameters_raise_value_error_naming_the_field(build, field):
    with pytest.raises(ValueError, match=field):
        build()

"""Spectral quadrature against integrals done by hand (issue 16).

A flat (table) LED spectrum s = 1/W over [a, a + W] with no filter and QE = 1 makes the integrand
s·λ/(hc) linear in λ, so the trapezoid rule is exact on any grid and the integral over [x, y] is
(y² − x²)/(2W)·1e-9/(hc). The Gaussian tests in test_sensors_spectra.py span ±7σ, where the end
bands carry no weight, so a wrong end width passed them.
"""
import numpy as np
import pytest
from scipy.constants import c, h

from render.sensors import LedSpectrum, TabulatedCurve, band_weights, choose_bands

A_NM, W_NM = 880.0, 60.0


def flat_led() -> LedSpectrum:
    return LedSpectrum(table=TabulatedCurve(wavelength_nm=(A_NM, A_NM + W_NM), values=(1.0, 1.0)))


def linear_integral(x_nm: float, y_nm: float) -> float:
    """∫_x^y (1/W) λ·1e-9/(hc) dλ (photons per joule)."""
    return (y_nm**2 - x_nm**2) / (2 * W_NM) * 1e-9 / (h * c)


def test_band_weights_are_trapezoid_widths_times_the_integrand_at_each_band():
    """Unequal bands 900, 904, 916, 920 nm: widths 2, 8, 8, 2 nm, and the sum is the exact integral
    over [900, 920]. Guards every end and interior width (0.5·Δ → 0.5/Δ, the ±1 indices)."""
    bands = np.array([900.0, 904.0, 916.0, 920.0])
    widths = np.array([2.0, 8.0, 8.0, 2.0])
    w = band_weights(bands, flat_led(), None, None)
    expected = widths * bands * 1e-9 / (h * c) / W_NM
    np.testing.assert_allclose(w, expected, rtol=1e-9)
    assert w.sum() == pytest.approx(linear_integral(900.0, 920.0), rel=1e-9)


def test_chosen_bands_of_a_flat_led_reproduce_the_whole_table_integral():
    """The best span reproduces ∫ over the whole table (the exact value, not the code's own fine
    sum) to 1e-4: guards the fine grid's end point (`hi + step` → `hi − step`, which drops 0.1 nm of
    the 60 nm table, −0.17 %), and the span choice."""
    bands = choose_bands(flat_led(), None, None, n_bands=5)
    w = band_weights(bands, flat_led(), None, None)
    assert w.sum() == pytest.approx(linear_integral(A_NM, A_NM + W_NM), rel=1e-4)


def test_choose_bands_takes_2_to_64_bands_and_a_coverage_strictly_between_half_and_one():
    """Both ends of each argument range, each side (guards `<` ↔ `<=` and the constants)."""
    led = flat_led()
    assert len(choose_bands(led, None, None, n_bands=2, coverage=0.95)) == 2
    assert len(choose_bands(led, None, None, n_bands=64)) == 64
    for n in (1, 65):
        with pytest.raises(ValueError, match=r"n_bands must be an integer in \[2, 64\]"):
            choose_bands(led, None, None, n_bands=n)
    assert len(choose_bands(led, None, None, coverage=0.5 + 1e-9)) == 5
    with pytest.raises(ValueError, match="needs more bands"):  # accepted, then not met to 1e-9
        choose_bands(led, None, None, coverage=1.0 - 1e-9)
    for coverage in (0.5, 1.0):
        with pytest.raises(ValueError, match=r"coverage must lie in \(0.5, 1\)"):
            choose_bands(led, None, None, coverage=coverage)


def test_a_falling_ramp_led_is_reproduced_by_five_bands():
    """s(λ) = 2(960 − λ)/60² on [900, 960] nm, QE = 1: ∫ s λ/(hc) dλ = ⟨λ⟩/(hc) with ⟨λ⟩ = 920 nm.
    The ramp puts the largest density at the first fine sample, so a trapezoid CDF built with the
    wrong neighbour (`density[:-1]` → `density[:+1]`) picks spans that miss the integral by 17 %."""
    led = LedSpectrum(table=TabulatedCurve(wavelength_nm=(900.0, 960.0), values=(1.0, 0.0)))
    bands = choose_bands(led, None, None, n_bands=5)
    assert band_weights(bands, led, None, None).sum() == pytest.approx(920e-9 / (h * c), rel=0.01)


@pytest.mark.parametrize("bands", [[0.0, 900.0], [np.nan, 900.0], [[900.0, 910.0]], [-5.0]])
def test_band_weights_refuse_bands_that_are_not_positive_finite_wavelengths(bands):
    """A band at 0 nm, a NaN, a 2-D array and a negative band are each refused on their own
    (guards `<= 0` → `< 0` and `or` → `and` in the check)."""
    with pytest.raises(ValueError, match="finite wavelengths > 0 nm"):
        band_weights(np.array(bands), flat_led(), None, None)

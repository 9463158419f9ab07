"""Spectral quadrature: band weights for LED × filter × QE, and the choice of bands to render.

A sensor signal is ∫ s(λ) T(λ) QE(λ) L(λ) λ/(hc) dλ, with s the LED spectrum (1/nm), T the filter
transmission, QE the quantum efficiency and L the radiance the scene shows at λ for the LED's full
radiant intensity. The renderer samples L at a few bands λ_b; `band_weights` gives w_b (photons/J)
such that the signal is Σ_b w_b L_b.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.constants import c as SPEED_OF_LIGHT_M_S
from scipy.constants import h as PLANCK_J_S

from .spectra import LedSpectrum

Curve = Callable[[np.ndarray], np.ndarray]
FINE_STEP_NM = 0.05
_TAILS = np.geomspace(0.15, 1e-6, 81)  # candidate probability left out on each side of the span


def photons_per_joule(wavelength_nm: np.ndarray | float) -> np.ndarray:
    """λ/(hc): photons per joule at wavelength λ (nm)."""
    return np.asarray(wavelength_nm, dtype=float) * 1e-9 / (PLANCK_J_S * SPEED_OF_LIGHT_M_S)


def _one(lam: np.ndarray) -> np.ndarray:
    return np.ones_like(lam)


def band_weights(
    bands_nm: np.ndarray, led_spectrum: Curve, filter: Curve | None, qe: Curve | None
) -> np.ndarray:
    """Quadrature weights w_b (photons per joule) of ∫ s T QE λ/(hc) dλ at the bands λ_b (nm).

    w_b = s(λ_b) T(λ_b) QE(λ_b) λ_b/(hc) Δλ_b with trapezoid widths Δλ_b. `filter` or `qe` None
    means 1. A single band is the monochromatic limit: w = T QE λ/(hc) at λ_b (∫ s dλ = 1).
    """
    lam = np.atleast_1d(np.asarray(bands_nm, dtype=float))
    if lam.ndim != 1 or not np.all(np.isfinite(lam)) or np.any(lam <= 0):
        raise ValueError("bands_nm must be a 1-D array of finite wavelengths > 0 nm")
    if lam.size > 1 and not np.all(np.diff(lam) > 0):
        raise ValueError("bands_nm must be strictly increasing")
    filt = filter or _one
    eff = qe or _one
    response = filt(lam) * eff(lam) * photons_per_joule(lam)
    if lam.size == 1:
        return response
    width = np.empty_like(lam)
    width[0] = 0.5 * (lam[1] - lam[0])
    width[-1] = 0.5 * (lam[-1] - lam[-2])
    width[1:-1] = 0.5 * (lam[2:] - lam[:-2])
    return led_spectrum(lam) * response * width


def band_weights_integrand(
    wavelength_nm: np.ndarray, led_spectrum: Curve, filter: Curve | None, qe: Curve | None
) -> np.ndarray:
    """The integrand s T QE λ/(hc) (photons per joule per nm)."""
    lam = np.asarray(wavelength_nm, dtype=float)
    return led_spectrum(lam) * (filter or _one)(lam) * (qe or _one)(lam) * photons_per_joule(lam)


def choose_bands(
    led_spectrum: LedSpectrum,
    filter: Curve | None,
    qe: Curve | None,
    n_bands: int = 5,
    coverage: float = 0.99,
) -> np.ndarray:
    """Equally spaced bands (nm) whose `band_weights` reproduce ∫ s T QE λ/(hc) dλ.

    The bands span a central interval of the product's cumulative distribution (equal tails); the
    span whose trapezoid sum Σ w_b is closest to the exact integral is kept. Raises ValueError when
    even that one misses the integral by more than 1 − coverage (too few bands for the product).
    An odd n_bands puts a band at the centre and does best for peaked products (5 bands reproduce
    a 940 nm/50 nm LED × InGaAs QE within 0.1 %).
    """
    if not isinstance(n_bands, (int, np.integer)) or not 2 <= n_bands <= 64:
        raise ValueError(f"n_bands must be an integer in [2, 64] (got {n_bands!r})")
    if not 0.5 < coverage < 1.0:
        raise ValueError(f"coverage must lie in (0.5, 1) (got {coverage})")
    lo, hi = led_spectrum.support_nm()
    lam = np.arange(lo, hi + FINE_STEP_NM, FINE_STEP_NM)
    density = band_weights_integrand(lam, led_spectrum, filter, qe)
    total = float(np.trapezoid(density, lam))
    if not total > 0:
        raise ValueError("led_spectrum, filter and qe do not overlap: their product integrates to 0")
    cdf = np.concatenate(([0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(lam)))) / total
    best, best_error = None, np.inf
    for tail in _TAILS:
        a, b = np.interp([tail, 1.0 - tail], cdf, lam)
        bands = np.linspace(a, b, n_bands)
        error = abs(band_weights(bands, led_spectrum, filter, qe).sum() / total - 1.0)
        if error < best_error:
            best, best_error = bands, error
    if best_error > 1.0 - coverage:
        raise ValueError(
            f"n_bands={n_bands} misses the LED × filter × QE integral by {best_error:.2%}; "
            f"coverage {coverage} needs more bands"
        )
    return best

"""Maximum curvature (Miura et al. 2007): agreement with a literal transcription, and known geometry."""
from __future__ import annotations

import math

import numpy as np
import pytest

import detectors
from detectors.methods import max_curvature


def test_agrees_with_the_literal_reference_on_a_full_636x508_frame(easy_scene, miura_reference):
    image = easy_scene.image
    assert image.shape == (508, 636)
    fast = detectors.get("max_curvature", sigma=5)(image).mask
    slow = miura_reference.maximum_curvature(image, sigma=5.0)
    agreement = float((fast == slow).mean())
    assert agreement >= 0.995, f"agreement {agreement:.5f}"
    assert slow.sum() > 1000  # the comparison is not between two empty masks


def test_separable_kernels_are_the_reference_2d_kernels():
    sigma = 2.5
    g, g1, g2 = max_curvature.gaussian_kernels(sigma)
    half = math.ceil(4 * sigma)
    x, y = np.meshgrid(np.arange(-half, half + 1), np.arange(-half, half + 1))
    gauss = np.exp(-(x**2 + y**2) / (2 * sigma**2)) / (2 * math.pi * sigma**2)
    np.testing.assert_allclose(np.outer(g, g), gauss, rtol=1e-12, atol=0)
    np.testing.assert_allclose(np.outer(g, g1), -x / sigma**2 * gauss, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(np.outer(g, g2), (x**2 - sigma**2) / sigma**4 * gauss, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(np.outer(g1, g1), x * y / sigma**4 * gauss, rtol=1e-12, atol=1e-18)


def _line(angle_deg: float, dark: bool, shape=(96, 96)) -> np.ndarray:
    """A Gaussian line (width sigma 3 px) through the centre at `angle_deg`, depth growing along it."""
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]].astype(float)
    cx, cy = shape[1] / 2, shape[0] / 2
    theta = math.radians(angle_deg)
    across = -(x - cx) * math.sin(theta) + (y - cy) * math.cos(theta)
    along = (x - cx) * math.cos(theta) + (y - cy) * math.sin(theta)
    profile = (0.2 + 0.001 * along) * np.exp(-(across**2) / (2 * 3.0**2))
    return 0.5 - profile if dark else 0.3 + profile


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 45.0, 90.0, 135.0])
def test_dark_line_centre_is_found_on_its_axis(angle_deg):
    image = _line(angle_deg, dark=True)
    veins = detectors.get("max_curvature", sigma=3)(image)
    y, x = np.nonzero(veins.mask)
    theta = math.radians(angle_deg)
    across = -(x - 48) * math.sin(theta) + (y - 48) * math.cos(theta)
    assert veins.mask.sum() > 40
    assert np.abs(across).max() <= 2.0  # centre line within 2 px of the axis


def test_bright_line_is_not_a_vein():
    veins = detectors.get("max_curvature", sigma=3)(_line(0.0, dark=False))
    y, _ = np.nonzero(veins.mask)
    assert not (np.abs(y - 48) <= 3).any()  # nothing on the ridge itself

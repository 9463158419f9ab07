"""Cannulation-site suitability Ψ (Chen et al. 2013, eq. (3)) on hand-computed and constructed cases."""
import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial import cKDTree

from detectors.geometry import VeinSegment, best_site, segments_from_mask, suitability

HEIGHT, WIDTH = 300, 320
_yy, _xx = np.mgrid[0:HEIGHT, 0:WIDTH]


def _segment(length: float, radius: float, intensity: float, contrast: float, n: int = 11, vesselness: float = 0.5):
    x = np.linspace(0.0, length, n)
    return VeinSegment(np.column_stack([x, np.zeros(n)]), np.full(n, radius), np.full(n, intensity),
                       np.full(n, vesselness), contrast)


def test_equation_3_term_by_term():
    """Two straight veins; every term of eq. (3) computed by hand (all weights 1)."""
    a = _segment(100.0, 2.0, 0.4, 0.3)
    b = _segment(50.0, 1.0, 0.6, 0.1)
    psi_a, psi_b = suitability([a, b])
    # Midpoint of a: L 1, A 1, C 1, (1 - 0.4)/0.4 = 1.5, 1 - 2·0/100 = 1, V 0.5 → 6.0 / 6.
    assert psi_a[5] == pytest.approx((1 + 1 + 1 + 1.5 + 1 + 0.5) / 6)
    # End of a: D = L/2 so the centrality term is 0.
    assert psi_a[0] == pytest.approx((1 + 1 + 1 + 1.5 + 0 + 0.5) / 6)
    # Midpoint of b: L 0.5, A (π·1²)/(π·2²) = 0.25, C 1/3, (1 - 0.6)/0.6, 1, 0.5.
    assert psi_b[5] == pytest.approx((0.5 + 0.25 + 1 / 3 + 0.4 / 0.6 + 1 + 0.5) / 6)
    # Weights: only the area term left → Ψ is A_p / max A_p.
    only_area = suitability([a, b], weights=(0, 1, 0, 0, 0, 0))
    np.testing.assert_allclose(only_area[1], 0.25)
    assert best_site([a, b]) == (0, 5, pytest.approx(1.0))


def _draw(image, mask, centreline, radius, depth):
    """A vein of ``radius`` px whose absorption profile is a cylinder's chord length."""
    distance, _ = cKDTree(centreline).query(np.column_stack([_xx.ravel(), _yy.ravel()]))
    distance = distance.reshape(HEIGHT, WIDTH)
    image -= depth * np.sqrt(np.clip(1 - (distance / radius) ** 2, 0, 1))
    mask |= distance < radius


def _constructed_case(first=(5.0, 0.35)):
    """Four veins 240 px long: (1) straight, wide, dark; (2) tortuous, as wide, lighter; (3) straight,
    narrow; (4) straight, wide, faint. ``first`` = (radius px, depth) of vein (1)."""
    x = np.linspace(40, 280, 2000)
    image = np.full((HEIGHT, WIDTH), 0.7)
    mask = np.zeros((HEIGHT, WIDTH), bool)
    _draw(image, mask, np.column_stack([x, np.full_like(x, 40.0)]), *first)
    _draw(image, mask, np.column_stack([x, 110 + 12 * np.sin(2 * np.pi * (x - 40) / 60)]), 5.0, 0.25)
    _draw(image, mask, np.column_stack([x, np.full_like(x, 180.0)]), 2.0, 0.35)
    _draw(image, mask, np.column_stack([x, np.full_like(x, 250.0)]), 5.0, 0.12)
    # Light diffusion in tissue blurs the veins; the sensor adds noise.
    image = ndimage.gaussian_filter(image, 1.5) + np.random.default_rng(0).normal(0, 0.01, image.shape)
    return np.clip(image, 0, 1), mask


def _winner_row(first=(5.0, 0.35)) -> float:
    image, mask = _constructed_case(first)
    segments = segments_from_mask(mask, image)
    assert len(segments) == 4
    segment, point, _ = best_site(segments)
    return segments[segment].centreline[point, 1]


def test_psi_picks_the_straight_wide_high_contrast_vein():
    row = _winner_row()
    assert abs(row - 40) < 5
    image, mask = _constructed_case()
    segments = sorted(segments_from_mask(mask, image), key=lambda s: s.centreline[:, 1].mean())
    # The chosen point is central on that vein (the (1 − 2D/L) term).
    scores = suitability(segments)
    best = int(np.argmax(scores[0]))
    assert abs(segments[0].arc_length[best] - 0.5 * segments[0].length) < 0.25 * segments[0].length
    # The IC contrast is highest for the dark straight vein and lowest for the faint one.
    contrasts = [s.contrast for s in segments]
    assert contrasts[0] == max(contrasts) and contrasts[3] == min(contrasts)


@pytest.mark.parametrize("degraded", [(2.0, 0.35), (5.0, 0.12), (3.0, 0.2)], ids=["narrow", "faint", "both"])
def test_the_same_vein_loses_once_degraded(degraded):
    assert abs(_winner_row(degraded) - 40) > 20


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="weights must be 6 values"):
        suitability([_segment(10, 1, 0.5, 0.1)], weights=(1, 1, 1))
    with pytest.raises(ValueError, match="segments must hold at least one vein"):
        suitability([])
    with pytest.raises(ValueError, match="radius must hold 11 finite values"):
        VeinSegment(np.zeros((11, 2)), np.zeros(3), np.zeros(11), np.zeros(11), 0.1)
    with pytest.raises(ValueError, match="contrast must lie in"):
        _segment(10, 1, 0.5, 1.5)
    with pytest.raises(ValueError, match="image must be normalised"):
        segments_from_mask(np.zeros((5, 5), bool), np.full((5, 5), 2.0))

"""Skin texture screens (scenes.texture): validation, the random field's statistics, surface
coordinates, and that an untextured scene serialises without any texture key."""
import json
import math

import numpy as np
import pytest

from scenes import Scene, SceneError, load_scene
from scenes.texture import InkTexture, MelaninTexture, surface_uv_mm

INK = {"kind": "ink", "optical_density": 0.3, "feature_mm": 0.5, "seed": 4}
MELANIN = {"kind": "melanin", "amplitude": 0.3, "feature_mm": 2.0, "seed": 5}


def _grid(texture, half_mm, steps_per_feature=10):
    """The field over a square of side 2·half_mm, `steps_per_feature` samples per correlation length."""
    axis = np.arange(-half_mm, half_mm, texture.feature_mm / steps_per_feature)
    u, v = np.meshgrid(axis, axis)
    return u, v, texture.field(u, v)


def test_untextured_presets_dump_without_a_texture_key():
    """Recorded scenes, render-cache keys and dataset hashes depend on the dump: no new key."""
    for name in ("bench-small", "chen2013-forearm-acf", "fernandez2017-hand-dorsum"):
        scene = load_scene(name)
        assert "texture" not in scene.model_dump(mode="json")["site"]
        assert '"texture"' not in scene.model_dump_json()
        assert "texture" not in scene.resolved().model_dump()["site"]


def test_a_texture_round_trips_through_json():
    scene = load_scene("chen2013-forearm-acf").with_overrides({"site.texture": [INK, MELANIN]})
    data = json.loads(scene.model_dump_json())
    assert data["site"]["texture"] == [{**INK, "coverage": 0.5}, MELANIN]
    assert Scene.from_data(data) == scene


@pytest.mark.parametrize("change, message", [
    ({"optical_density": 0.0}, r"site.texture\[0\].optical_density: must be in \(0, 4\]"),
    ({"optical_density": 4.5}, r"site.texture\[0\].optical_density: must be in \(0, 4\]"),
    ({"coverage": 1.2}, r"site.texture\[0\].coverage: must be in \(0, 1\]"),
    ({"feature_mm": 0.01}, r"site.texture\[0\].feature_mm: must be in \[0.05, 100\] mm"),
    ({"seed": -1}, r"site.texture\[0\].seed: must be in \[0, "),
    ({"kind": "freckles"}, r"site.texture\[0\]\.kind: Input tag 'freckles'"),
    ({"amplitude": 0.2}, r"site.texture\[0\].amplitude: unknown key"),
])
def test_bad_ink_fields_are_named(change, message):
    with pytest.raises(SceneError, match=message):
        load_scene("bench-small").with_overrides({"site.texture": [{**INK, **change}]})


def test_bad_melanin_amplitude_is_named():
    with pytest.raises(SceneError, match=r"site.texture\[0\].amplitude: must be in \(0, 1\]"):
        load_scene("bench-small").with_overrides({"site.texture": [{**MELANIN, "amplitude": 1.5}]})


def test_field_has_zero_mean_unit_variance_and_its_correlation_length():
    """Over 80 correlation lengths: mean 0 ± 0.05, mean square 1 ± 0.05; the autocorrelation at a
    lag of ℓ is exp(−1/2) = 0.61 ± 0.1 (32 cosines: a sampled Gaussian spectrum)."""
    texture = MelaninTexture(**MELANIN)
    u, v, n = _grid(texture, 80.0)
    assert abs(n.mean()) < 0.05
    assert abs(np.mean(n**2) - 1) < 0.05
    lag = 10  # one correlation length in grid steps
    rho = 0.5 * (np.mean(n[:, lag:] * n[:, :-lag]) + np.mean(n[lag:] * n[:-lag]))
    assert abs(rho - math.exp(-0.5)) < 0.1, rho


def test_seed_changes_the_field_and_is_reproducible():
    a, b = InkTexture(**INK), InkTexture(**{**INK, "seed": 5})
    u, v, n = _grid(a, 5.0)
    assert np.array_equal(n, InkTexture(**INK).field(u, v))
    assert abs(np.corrcoef(n.ravel(), b.field(u, v).ravel())[0, 1]) < 0.2


@pytest.mark.parametrize("coverage", [0.2, 0.5, 0.8])
def test_ink_covers_the_requested_fraction(coverage):
    ink = InkTexture(**{**INK, "coverage": coverage})
    u, v, _ = _grid(ink, 20.0, steps_per_feature=3)  # 6400 correlation areas
    assert abs(ink.inked(u, v).mean() - coverage) < 0.05


def test_full_coverage_is_a_uniform_film():
    ink = InkTexture(**{**INK, "coverage": 1.0})
    u, v, _ = _grid(ink, 5.0)
    assert ink.threshold == -math.inf and ink.inked(u, v).all()


def test_relative_melanin_is_clipped_at_zero():
    texture = MelaninTexture(**{**MELANIN, "amplitude": 1.0})
    u, v, n = _grid(texture, 20.0)
    relative = texture.relative_melanin(u, v)
    assert relative.min() == 0.0 and np.allclose(relative[n > -1], 1 + n[n > -1])


def test_forearm_coordinates_are_arc_length_and_y():
    radius = 40.0
    angle = np.array([0.0, 0.3, -1.2, math.pi / 2])
    points = np.stack([radius * np.sin(angle), np.full(4, 7.0), radius * np.cos(angle) - radius], axis=-1)
    u, v = surface_uv_mm("forearm", points, radius)
    np.testing.assert_allclose(u, radius * angle, atol=1e-12)
    np.testing.assert_allclose(v, 7.0)
    u, v = surface_uv_mm("planar", points)
    np.testing.assert_allclose(u, points[:, 0])
    with pytest.raises(ValueError, match="site_kind: must be 'planar' or 'forearm'"):
        surface_uv_mm("sphere", points)

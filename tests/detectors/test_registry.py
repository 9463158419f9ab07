"""The registry: names, typed/validated parameters recorded in results, input checks, plugins."""
from __future__ import annotations

import sys
import types
from importlib.metadata import EntryPoint

import numpy as np
import pytest

import detectors
from detectors import registry

REQUIRED = {
    "max_curvature",
    "kmeans",
    "fernandez2017_max_curvature",
    "fernandez2017_kmeans",
    "chen2013",
    "repeated_line_tracking",
    "wide_line_detector",
    "principal_curvature",
    "sato",
    "meijering",
    "frangi",
    "learned_pixel",
}


@pytest.fixture
def image() -> np.ndarray:
    """A dark vertical line at x = 40 whose depth grows down the image."""
    y, x = np.mgrid[0:64, 0:80]
    return (0.6 - (0.2 + 0.002 * y) * np.exp(-((x - 40.0) ** 2) / (2 * 3.0**2))).astype(np.float64)


def test_every_required_method_is_available():
    assert REQUIRED <= set(detectors.available())


def test_detector_returns_veinmap_with_method_and_params_recorded(image):
    detector = detectors.get("max_curvature", sigma=3)
    veins = detector(image)
    assert isinstance(veins, detectors.VeinMap)
    assert veins.mask.shape == image.shape and veins.mask.dtype == bool
    assert veins.method == "max_curvature"
    assert veins.params == {"sigma": 3.0}
    assert veins.record() == {"method": "max_curvature", "params": {"sigma": 3.0}, "vein_pixels": int(veins.mask.sum())}
    # the dark line at x = 40 is found, and only there
    columns = np.flatnonzero(veins.mask.any(axis=0))
    assert columns.min() >= 36 and columns.max() <= 44


def test_roi_restricts_the_result(image):
    roi = np.zeros(image.shape, bool)
    roi[:, :60] = True
    roi[:32] = False
    veins = detectors.get("kmeans")(image, roi)
    assert not (veins.mask & ~roi).any()


@pytest.mark.parametrize(
    ("params", "expected"),
    [
        ({"sigma": -1}, "parameter 'sigma' = -1 is invalid: Input should be greater than 0; allowed: float, > 0.0 and <= 50.0"),
        ({"sigma": "wide"}, "parameter 'sigma' = 'wide' is invalid"),
        ({"sgima": 3}, "unknown parameter 'sgima'; allowed parameters: sigma"),
    ],
)
def test_bad_parameter_is_a_clear_value_error(params, expected):
    with pytest.raises(ValueError) as err:
        detectors.get("max_curvature", **params)
    assert str(err.value).startswith(f"max_curvature: {expected}")


def test_cross_parameter_and_element_rules_are_reported():
    with pytest.raises(ValueError, match=r"repeated_line_tracking: parameter 'profile_width_px' = 20 is invalid: .*must be odd"):
        detectors.get("repeated_line_tracking", profile_width_px=20)
    with pytest.raises(ValueError, match=r"repeated_line_tracking: invalid parameters: .*p_lr \+ p_ud must be <= 1"):
        detectors.get("repeated_line_tracking", p_lr=0.8, p_ud=0.4)
    with pytest.raises(ValueError, match=r"'dilation_widths_px\[1\]' = 0 is invalid.*each >= 1 and <= 101"):
        detectors.get("fernandez2017_kmeans", dilation_widths_px=(10, 0))


def test_parameters_are_typed_and_coerced_from_text():
    detector = detectors.get("chen2013", scales_px=["2", 4], min_length_px="25")
    assert detector.params.scales_px == (2.0, 4.0) and detector.params.min_length_px == 25


def test_unknown_method_lists_the_available_ones():
    with pytest.raises(ValueError, match=r"unknown method 'nope'; available: .*max_curvature"):
        detectors.get("nope")


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.zeros((8, 40, 3)), r"image: must be a 2-D grey-level array \(H, W\), got shape \(8, 40, 3\)"),
        (np.zeros((40, 40), np.uint8), r"image: must be a float array with values in \[0, 1\], got dtype uint8"),
        (np.full((40, 40), 1.5), r"image: values must be finite and lie in \[0, 1\], got min 1.5 and max 1.5"),
        (np.full((40, 40), np.nan), r"image: values must be finite"),
        (np.zeros((8, 40)), r"image: each side must be at least 16 pixels"),
    ],
)
def test_bad_image_is_a_clear_value_error(bad, message):
    with pytest.raises(ValueError, match=message):
        detectors.get("kmeans")(bad)


def test_bad_mask_is_a_clear_value_error(image):
    detector = detectors.get("kmeans")
    with pytest.raises(ValueError, match=r"mask: must be a boolean array of the image's shape \(64, 80\)"):
        detector(image, np.ones((64, 80), np.uint8))
    with pytest.raises(ValueError, match="mask: the region of interest is empty"):
        detector(image, np.zeros(image.shape, bool))


def _threshold_run(image, roi, params):
    return detectors.VeinMap(mask=image < params.level)


class _ThresholdParams(detectors.Params):
    level: float = 0.5


@pytest.fixture
def fake_plugins(monkeypatch):
    """Entry points of the group veinbench.detectors: one good plugin, three broken ones."""
    module = types.ModuleType("fake_veinbench_plugin")
    module.GOOD = detectors.Method(name="darker_than", run=_threshold_run, params=_ThresholdParams, summary="fake")
    module.NOT_A_METHOD = object()
    monkeypatch.setitem(sys.modules, module.__name__, module)
    group = registry.ENTRY_POINT_GROUP
    points = [
        EntryPoint("darker_than", f"{module.__name__}:GOOD", group),
        EntryPoint("missing", "no_such_module_for_veinbench:METHOD", group),
        EntryPoint("wrong_type", f"{module.__name__}:NOT_A_METHOD", group),
        EntryPoint("kmeans", f"{module.__name__}:GOOD", group),  # name clash with a built-in
    ]
    monkeypatch.setattr(registry, "entry_points", lambda group: [p for p in points if p.group == group])
    registry.refresh()
    yield
    monkeypatch.undo()
    registry.refresh()


def test_plugin_entry_point_joins_the_registry(fake_plugins, image):
    assert registry.ENTRY_POINT_GROUP == "veinbench.detectors"
    with pytest.warns(RuntimeWarning) as caught:
        names = detectors.available()
    assert sorted(str(w.message).split("'")[1] for w in caught) == ["kmeans", "missing", "wrong_type"]
    assert "darker_than" in names and REQUIRED <= set(names)
    veins = detectors.get("darker_than", level=0.4)(image)
    assert veins.method == "darker_than" and veins.params == {"level": 0.4}
    assert veins.mask.sum() == (image.astype(np.float32) < np.float32(0.4)).sum() > 0  # methods get float32


def test_broken_plugin_is_reported_but_does_not_break_the_others(fake_plugins):
    with pytest.warns(RuntimeWarning):
        names = detectors.available()
    assert {"missing", "wrong_type"}.isdisjoint(names)
    errors = detectors.plugin_errors()
    assert "ModuleNotFoundError" in errors["missing"]
    assert "not a detectors.Method" in errors["wrong_type"]
    assert "already taken" in errors["kmeans"]
    with pytest.raises(ValueError, match=r"plugin 'missing' \(no_such_module_for_veinbench:METHOD\) failed to load"):
        detectors.get("missing")
    assert detectors.get("kmeans").method.summary != "fake"  # the built-in kept its name


def test_describe_lists_the_choices_of_a_literal_parameter():
    """`describe` names a Literal parameter's allowed values (it printed only 'Literal' before)."""
    from detectors.registry import describe

    line = next(line for line in describe("wide_line_detector").splitlines() if line.strip().startswith("mode:"))
    assert "one of 'scaled', 'reference'" in line and "(default 'scaled')" in line

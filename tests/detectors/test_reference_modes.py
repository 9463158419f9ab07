"""Every classic method's mode="reference" against an independent transcription of its paper.

The transcriptions (tests/detectors/transcriptions/, one module per paper, loops and SciPy, no code shared
with detectors/) give the known output of each test image: a small 8-bit image of dark veins of known
width on a gradient with seeded noise, with an ROI edge through it (paper 1's pipelines: the same limb on a
dark background, as a raw frame). Each comparison must agree on at least
99.95 % of the pixels (the issue's 0.05 %), and the transcription with the one-line change the case
guards against must disagree by more, so that the test image exposes that change.
"""
from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import detectors
from detectors.methods import chen2013 as chen2013_method
from detectors.preprocess import otsu_threshold

#: Largest fraction of pixels on which a reference mode may disagree with its transcription.
MAX_DISAGREEMENT = 0.0005


def _transcriptions(module: str):
    folder = Path(__file__).with_name("transcriptions")
    package = "veinbench_transcriptions"
    if package not in sys.modules:
        spec = importlib.util.spec_from_file_location(package, folder / "__init__.py", submodule_search_locations=[str(folder)])
        sys.modules[package] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[package])
    return importlib.import_module(f"{package}.{module}")


CASES = _transcriptions("cases").CASES


def reference_mask(name: str, image: np.ndarray, roi: np.ndarray, params: dict) -> np.ndarray:
    """The reference mode's mask; for chen2013 its Eq. (1) stage (the later steps have no equations),
    thresholded by Otsu in the ROI."""
    if name == "chen2013":
        v, _ = chen2013_method.vesselness_reference(image, roi, chen2013_method.Chen2013Params(mode="reference", **params))
        return roi & (v.astype(np.float32) > otsu_threshold(v[roi]))
    return detectors.get(name, mode="reference", **params)(image, roi).mask


@pytest.mark.parametrize("name", sorted(CASES))
def test_reference_mode_matches_its_transcription(name):
    """Each reference mode agrees with its paper's transcription on >= 99.95 % of the pixels; the case's
    `guards` line names the one-line change its mutant makes, which must show (> 0.05 %)."""
    case = CASES[name]
    image, roi = case.image(), case.roi()
    expected = case.transcribe(image, roi)
    got = reference_mask(name, image, roi, dict(case.params))
    assert expected.any() and not expected.all()
    assert np.mean(got != expected) <= MAX_DISAGREEMENT, f"{name}: {np.mean(got != expected):.4%} of pixels disagree"
    assert np.mean(case.mutant(image, roi) != expected) > MAX_DISAGREEMENT, f"{name}: the image does not expose: {case.guards}"


def test_wide_line_reference_on_bands_of_known_width():
    """Guards against a wrong disc (radius or shape) or a relative g: on flat bands 60 levels darker, a
    band pixel is a vein iff at most 41 of the 81 disc pixels (column heights 11, 9, 9, 9, 7, 1 from the
    centre) fall in the band: 11 for a 1 px band, 29 for a 3 px one, 45-47 for a 5 px one; background
    pixels count all 81; centres within 5 px of the border are never veins."""
    images = _transcriptions("images")
    bands = [(30, 1), (50, 3), (70, 5)]
    image = images.flat_bands((40, 96), bands).astype(np.float32)
    roi = np.ones(image.shape, dtype=bool)
    roi[:, :20] = False
    veins = detectors.get("wide_line_detector", mode="reference")(image, roi).mask
    heights = {dx: 2 * int(np.sqrt(25 - dx * dx)) + 1 for dx in range(-5, 6)}
    expected = np.zeros(image.shape, dtype=bool)
    for first, width in bands:
        for x in range(first, first + width):
            in_band = sum(heights[c - x] for c in range(first, first + width) if abs(c - x) <= 5)
            expected[5:-5, x] = in_band <= 41
    assert np.array_equal(veins, expected & roi)
    assert veins[5:-5, 30].all() and veins[5:-5, 50:53].all() and not veins[:, 70:75].any()


def test_max_curvature_default_is_its_reference():
    """Guards against the default drifting from Miura 2007 as bob.bio.vein runs it (transcription:
    tests/detectors/miura2007_reference.py): mode "reference" and the default agree with it."""
    spec = importlib.util.spec_from_file_location("veinbench_miura2007", Path(__file__).with_name("miura2007_reference.py"))
    miura2007 = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(miura2007)
    case = CASES["kmeans"]  # any 80 x 96 case: the same image and ROI
    image, roi = case.image(), case.roi()
    expected = miura2007.maximum_curvature(image, 5.0, roi)
    for params in ({}, {"mode": "reference"}):
        got = detectors.get("max_curvature", **params)(image, roi).mask
        assert np.mean(got != expected) <= MAX_DISAGREEMENT


@pytest.mark.parametrize("name", sorted(CASES) + ["max_curvature"])
def test_scaled_mode_is_the_unrecorded_default(name):
    """Guards against the mode changing the default runs or their records: mode="scaled" is the default
    and is not recorded; a reference run records its mode."""
    assert "mode" not in detectors.get(name).params_dict()
    assert detectors.get(name, mode="scaled").params_dict() == detectors.get(name).params_dict()
    assert detectors.get(name, mode="reference").params_dict()["mode"] == "reference"


def test_reference_mode_refuses_the_parameters_it_fixes():
    """Guards against a reference run silently taking a scaled parameter: it is a clear error."""
    with pytest.raises(ValueError, match=r"wide_line_detector: invalid parameters: .*radius_px: only for mode 'scaled'"):
        detectors.get("wide_line_detector", mode="reference", radius_px=16)
    with pytest.raises(ValueError, match=r"mode.*'scaled' or 'reference'"):
        detectors.get("frangi", mode="paper")

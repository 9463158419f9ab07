"""Every registered method on a RENDERED easy scene with exact ground truth: precision and recall above floors.

The frame: preset `easy-veins-940` (scenes/presets), captured once by `render.capture` (the default kernel
estimator with the similarity relation, seed 1; until December 2026 the reference walk at 128 spp)
through the GoldEye P-032 sensor model:
160 x 128 px at 0.2 mm/px, four veins 12-15 px wide whose tops lie 0.8-1.0 mm below thin skin,
Fitzpatrick II, 940 nm LEDs, crossed polarisers; local vein contrast 5-10 %, ~0.1 % render noise per
pixel (the sensor's shot noise dominates). On these clean frames most methods gained recall over the
reference walk's noisy ones (k-means 0.54 -> 0.90, learned_pixel 0.36 -> 0.55); Miura's maximum
curvature lost it (0.16 -> 0.06): without noise only the strongest valleys keep a positive score. The image is the frame in digital numbers over
2^14 - 1, as the datasets give it. Truth is `render.truth`'s vein-id mask (geometry only).

The ROI, given to the methods and used for scoring, is the skin more than 2 mm (10 px) inside the
limb's edge, as a user would draw it and as paper 1's background dilation does: light leaks out of
the finite patch's sides, so its outer ~3 mm darken, and over the whole skin the bare k-means keeps
that rim as its darkest cluster (precision 0.36, below chance) and the limb edge skews Otsu's
threshold of Frangi's response (recall 0.06). Inside the ROI 48 % of the pixels are vein, the
precision of a random guess. The methods run with their default parameters, except the Fernández &
Armada pipelines, which find the skin themselves (Otsu) and run at the paper's scale
(`paper_scale_params`: 3 and 4 px dilations on this 160 px frame), and the learned baseline, which
uses weights trained on phantom frames only (conftest).

Floors sit 25 % below the lowest value measured on render seeds 1, 2, 3 (in brackets: mean precision
/ recall over the three seeds, and the lowest of the three, measured with this preset). Centre-line
methods (maximum curvature, repeated line tracking, and chen2013's thin Otsu mask) mark a few pixels per
vein width, hence their low recall by design.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy import ndimage

import detectors
import scenes
from detectors.methods import fernandez2017
from render.capture import camera_sensor, capture

PRESET = "easy-veins-940"
SEED = 1
#: The ROI stays this far (px, 0.2 mm each) inside the limb's edge.
RIM_PX = 10

CASES = [
    # method, precision floor, recall floor: 3/4 of the lowest on seeds 1-3 (kernel frames, December 2026)
    #   [mean P / R on seeds 1-3; lowest P / R]
    ("chen2013", 0.75, 0.25),  # [1.00 / 0.355; 1.000 / 0.336]
    ("fernandez2017_kmeans", 0.67, 0.67),  # [0.93 / 0.902; 0.896 / 0.894]
    ("fernandez2017_max_curvature", 0.73, 0.07),  # [0.99 / 0.104; 0.984 / 0.099]
    ("frangi", 0.75, 0.30),  # [1.00 / 0.422; 1.000 / 0.406]
    ("kmeans", 0.69, 0.39),  # [0.95 / 0.537; 0.924 / 0.523]
    ("learned_pixel", 0.75, 0.39),  # [1.00 / 0.550; 1.000 / 0.530] (the test's phantom-trained weights)
    ("max_curvature", 0.75, 0.04),  # [1.00 / 0.059; 1.000 / 0.059]
    ("meijering", 0.75, 0.48),  # [1.00 / 0.645; 1.000 / 0.642]
    ("principal_curvature", 0.75, 0.42),  # [1.00 / 0.567; 1.000 / 0.567]
    ("repeated_line_tracking", 0.70, 0.38),  # [0.94 / 0.544; 0.941 / 0.517]
    ("sato", 0.75, 0.45),  # [1.00 / 0.611; 1.000 / 0.605]
    ("wide_line_detector", 0.74, 0.46),  # [1.00 / 0.662; 0.999 / 0.616]
]


@dataclass(frozen=True)
class RenderedFrame:
    """A captured frame in [0, 1], its truth vein mask and the ROI (skin > 2 mm inside its edge), bool H x W."""

    image: np.ndarray
    truth: np.ndarray
    skin: np.ndarray


@pytest.fixture(scope="module")
def rendered() -> RenderedFrame:
    scene = scenes.load_scene(PRESET)
    camera = scene.cameras[0]
    view = capture(scene, seed=SEED, cameras=[camera.name]).cameras[camera.name]
    image = view.frame.astype(np.float64) / camera_sensor(scene, camera).emva.max_dn
    inside = ndimage.binary_erosion(view.truth.roi, np.ones((2 * RIM_PX + 1,) * 2, bool), border_value=1)
    return RenderedFrame(image=image, truth=(view.truth.vein_id > 0) & inside, skin=inside)


def precision_recall(predicted: np.ndarray, frame: RenderedFrame) -> tuple[float, float]:
    """Pixel precision and recall of `predicted` against the truth, counted inside the ROI."""
    p, t = predicted & frame.skin, frame.truth
    tp = float((p & t).sum())
    return tp / max(float(p.sum()), 1.0), tp / max(float(t.sum()), 1.0)


def test_the_easy_frame_is_what_the_floors_assume(rendered):
    # vein pixels 43-53 % of the ROI; the frame unsaturated (below 80 % of full scale) yet bright
    # (skin median above 30 %): the exposure measured for the preset
    assert 0.43 <= rendered.truth.sum() / rendered.skin.sum() <= 0.53
    assert rendered.image.max() < 0.8 and np.median(rendered.image[rendered.skin]) > 0.3
    # every vein is darker than the skin just beside it (measured 5-10 % on seeds 1-3)
    labels, n = ndimage.label(rendered.truth)
    assert n == 4
    for k in range(1, n + 1):
        vein = labels == k
        beside = ndimage.binary_dilation(vein, iterations=5) & ~ndimage.binary_dilation(vein, iterations=2)
        beside &= rendered.skin & ~rendered.truth
        contrast = 1.0 - rendered.image[vein].mean() / rendered.image[beside].mean()
        assert 0.04 <= contrast <= 0.15, (k, contrast)


def test_every_built_in_method_has_a_floor():
    built_in = {name for name in detectors.available() if detectors.registry.method(name).run.__module__.startswith("detectors.")}
    assert built_in == {name for name, *_ in CASES}


@pytest.mark.parametrize(("name", "min_precision", "min_recall"), CASES, ids=[c[0] for c in CASES])
def test_precision_and_recall_exceed_the_floors(rendered, learned_weights, name, min_precision, min_recall):
    params, roi = {}, rendered.skin
    if name.startswith("fernandez2017"):
        params, roi = fernandez2017.paper_scale_params(rendered.image.shape[1]), None
    elif name == "learned_pixel":
        params = {"weights": str(learned_weights)}
    veins = detectors.get(name, **params)(rendered.image, roi)
    precision, recall = precision_recall(veins.mask, rendered)
    assert precision >= min_precision and recall >= min_recall, f"{name}: precision {precision:.3f}, recall {recall:.3f}"

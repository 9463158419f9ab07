"""The test cases of the reference modes: per registered method, its test image and ROI, the transcription
that gives the known output, and the one-line change of the method that the comparison guards against."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import chen2013, choi2009, fernandez2017, frangi1998, huang2010, meijering2004, miura2004, sato1998
from .images import limb_on_background, veins_on_gradient
from .kernels import otsu_mask

#: Scales of the three line filters and of Chen et al.'s chain in the tests (px).
LINE_FILTER_SIGMAS = (1.5, 3.0)
CHEN_PARAMS = {"dog_sigma_small_px": 1.0, "dog_sigma_large_px": 40.0, "lowpass_sigma_px": 2.0, "scales_px": (3.0, 6.0, 12.0)}


def roi_without_left_strip(shape: tuple[int, int], strip_px: int = 12) -> np.ndarray:
    """The frame less its `strip_px` leftmost columns (an ROI edge through the image)."""
    roi = np.ones(shape, dtype=bool)
    roi[:, :strip_px] = False
    return roi


@dataclass(frozen=True)
class Case:
    """One method's test: `transcribe(image, roi)` is the known output (boolean mask); `mutant(image, roi)`
    is the transcription with the one-line change `guards` names, which the test image must expose."""

    method: str
    shape: tuple[int, int]
    transcribe: Callable[[np.ndarray, np.ndarray], np.ndarray]
    mutant: Callable[[np.ndarray, np.ndarray], np.ndarray]
    guards: str
    params: tuple[tuple[str, object], ...] = ()
    seed: int = 0
    raw_frame: bool = False  # a limb on a dark background, no ROI: the pipelines segment it themselves

    def image(self) -> np.ndarray:
        """The test image as the detectors receive it (float32)."""
        draw = limb_on_background if self.raw_frame else veins_on_gradient
        return draw(self.shape, seed=self.seed).astype(np.float32)

    def roi(self) -> np.ndarray:
        return np.ones(self.shape, dtype=bool) if self.raw_frame else roi_without_left_strip(self.shape)


def _chen(dark_model: bool) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    def transcribe(image: np.ndarray, roi: np.ndarray) -> np.ndarray:
        v = chen2013.vesselness(image, roi, (CHEN_PARAMS["dog_sigma_small_px"], CHEN_PARAMS["dog_sigma_large_px"]),
                                CHEN_PARAMS["lowpass_sigma_px"], CHEN_PARAMS["scales_px"], dark_model=dark_model)
        return otsu_mask(v, roi)
    return transcribe


S = LINE_FILTER_SIGMAS
CASES = {
    case.method: case
    for case in (
        Case("wide_line_detector", (80, 96),
             lambda im, roi: huang2010.wide_line_detector(im, roi),
             lambda im, roi: huang2010.wide_line_detector(im, roi, roi_neighbours_only=True),
             "counting only the neighbours inside the ROI (the scaled mode's normalisation)"),
        Case("principal_curvature", (80, 96),
             lambda im, roi: choi2009.principal_curvature(im, roi),
             lambda im, roi: choi2009.principal_curvature(im, roi, rescale=False),
             "binarising the raw curvature, without bob.bio.vein's frame-wide [0, 1] rescaling"),
        Case("repeated_line_tracking", (64, 80),
             lambda im, roi: miura2004.repeated_line_tracking(im, roi)[1],
             lambda im, roi: miura2004.repeated_line_tracking(im, roi, stop_on_depth=False)[1],
             "walks that end only when no candidate is left (bob.bio.vein's loop) instead of at a non-positive valley"),
        Case("frangi", (80, 96),
             lambda im, roi: frangi1998.frangi_mask(im, roi, S),
             lambda im, roi: frangi1998.frangi_mask(im, roi, S, c_per_scale=False),
             "c kept from the first scale (scikit-image's frangi) instead of half the largest S of each scale",
             params=(("sigmas_px", S),)),
        Case("sato", (80, 96),
             lambda im, roi: sato1998.sato_mask(im, roi, S),
             lambda im, roi: sato1998.sato_mask(im, roi, S, gamma=0.0),
             "dropping the shape factor (gamma = 0: abs(l2) alone, close to scikit-image's sato)",
             params=(("sigmas_px", S),)),
        Case("meijering", (80, 96),
             lambda im, roi: meijering2004.meijering_mask(im, roi, S),
             lambda im, roi: meijering2004.meijering_mask(im, roi, S, alpha=1.0 / 3.0),
             "alpha = +1/3 (scikit-image's default) instead of the paper's -1/3",
             params=(("sigmas_px", S),)),
        Case("kmeans", (80, 96),
             lambda im, roi: fernandez2017.kmeans_veins(im, roi),
             lambda im, roi: fernandez2017.kmeans_veins(im, roi, whole_frame=False),
             "clustering only the ROI's pixels (the scaled mode) instead of the whole masked frame"),
        Case("chen2013", (80, 96), _chen(True), _chen(False),
             "reading Eq. (1)'s printed case literally (V = 0 where l2 < 0) against the paper's dark-vein model",
             params=tuple(CHEN_PARAMS.items())),
        Case("fernandez2017_max_curvature", (80, 96),
             lambda im, roi: fernandez2017.max_curvature_pipeline(im, roi),
             lambda im, roi: fernandez2017.max_curvature_pipeline(im, roi, tol=0.0),
             "an intensity adjustment that saturates 0 % instead of the paper's 1 % at each end", raw_frame=True),
        Case("fernandez2017_kmeans", (80, 96),
             lambda im, roi: fernandez2017.kmeans_pipeline(im, roi),
             lambda im, roi: fernandez2017.kmeans_pipeline(im, roi, combine=np.logical_or),
             "combining the two masks' results with OR instead of the paper's AND", raw_frame=True),
    )
}

"""Sato (1998), Meijering (2004) and Frangi (1998) ridge filters from scikit-image, thresholded by Otsu.

Each filter responds to dark ridges (`black_ridges=True`) over the scales `sigmas_px`; the vein mask
is the response above Otsu's threshold of the responses inside the ROI.
"""
from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field
from skimage import filters

from detectors.preprocess import otsu_threshold
from detectors.registry import Method, Params
from detectors.veinmap import VeinMap

Sigmas = tuple[Annotated[float, Field(gt=0.0, le=50.0)], ...]


class SatoParams(Params):
    """Parameters of the Sato tubeness filter."""

    sigmas_px: Sigmas = Field((3.0, 6.0, 9.0), min_length=1, max_length=8, description="Gaussian scales (pixels)")


class MeijeringParams(Params):
    """Parameters of the Meijering neuriteness filter."""

    sigmas_px: Sigmas = Field((3.0, 6.0, 9.0), min_length=1, max_length=8, description="Gaussian scales (pixels)")
    alpha: float | None = Field(None, description="shape of the modified Hessian (None: -1/3 in 2-D, the paper's)")


class FrangiParams(Params):
    """Parameters of the Frangi vesselness filter."""

    sigmas_px: Sigmas = Field((3.0, 6.0, 9.0), min_length=1, max_length=8, description="Gaussian scales (pixels)")
    beta: float = Field(0.5, gt=0.0, le=5.0, description="sensitivity to the blob measure R_B")
    gamma: float | None = Field(None, gt=0.0, description="sensitivity to structure S (None: half the largest Hessian norm)")


def _otsu_mask(response: np.ndarray, roi: np.ndarray) -> VeinMap:
    response = np.asarray(response, dtype=np.float32) * roi
    return VeinMap(mask=roi & (response > otsu_threshold(response[roi])), score=response)


def run_sato(image: np.ndarray, roi: np.ndarray, params: SatoParams) -> VeinMap:
    return _otsu_mask(filters.sato(image, sigmas=params.sigmas_px, black_ridges=True, mode="nearest"), roi)


def run_meijering(image: np.ndarray, roi: np.ndarray, params: MeijeringParams) -> VeinMap:
    response = filters.meijering(image, sigmas=params.sigmas_px, alpha=params.alpha, black_ridges=True, mode="nearest")
    return _otsu_mask(response, roi)


def run_frangi(image: np.ndarray, roi: np.ndarray, params: FrangiParams) -> VeinMap:
    response = filters.frangi(
        image, sigmas=params.sigmas_px, beta=params.beta, gamma=params.gamma, black_ridges=True, mode="nearest"
    )
    return _otsu_mask(response, roi)


METHODS = (
    Method(name="sato", run=run_sato, params=SatoParams, summary="Sato et al. 1998 tubeness (scikit-image), Otsu threshold"),
    Method(
        name="meijering",
        run=run_meijering,
        params=MeijeringParams,
        summary="Meijering et al. 2004 neuriteness (scikit-image), Otsu threshold",
    ),
    Method(name="frangi", run=run_frangi, params=FrangiParams, summary="Frangi et al. 1998 vesselness (scikit-image), Otsu threshold"),
)

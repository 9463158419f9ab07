"""Sato (1998), Meijering (2004) and Frangi (1998) ridge filters from scikit-image, thresholded by Otsu.

Each filter responds to dark ridges (`black_ridges=True`) over the scales `sigmas_px`; the vein mask
is the response above Otsu's threshold of the responses inside the ROI.

mode="reference" computes each paper's formula itself (the scaled default is scikit-image's adaptation):
sigma^2-normalised Hessians of Gaussian derivatives (SciPy, truncated at 4 sigma, replicated borders),
eigenvalues in closed form, dark ridges as the papers' bright ones on the negated image, the maximum over
`sigmas_px`, then the same Otsu threshold:
- Frangi et al. 1998's 2-D vesselness: with |l1| <= |l2| on the negated image (the veins as the paper's
  bright vessels), V = 0 where l2 > 0, else exp(-R_B^2 / 2 beta^2) (1 - exp(-S^2 / 2 c^2)),
  R_B = l1 / l2, S = sqrt(l1^2 + l2^2), beta = 0.5 and c = half the largest S of each scale.
- Sato et al. 1998 line measure reduced to 2-D (l1 >= l2 of the negated image): |l2| (1 + l1/|l2|)^gamma
  for l2 < l1 <= 0, |l2| (1 - alpha l1/|l2|)^gamma for l2 < 0 < l1 < |l2|/alpha, else 0; gamma = 1,
  alpha = 0.25 (the paper's values).
- Meijering et al. 2004 neuriteness: modified eigenvalues l1' = l1 + a l2, l2' = l2 + a l1 with a = -1/3,
  l_max the one of larger magnitude, rho = l_max / min(l_max) where l_max < 0, else 0 (per scale).
"""
from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field
from scipy import ndimage
from skimage import filters

from detectors.preprocess import otsu_threshold
from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap

Sigmas = tuple[Annotated[float, Field(gt=0.0, le=50.0)], ...]


#: Frangi et al. 1998's beta and c (as half the largest Hessian norm); Sato et al. 1998's gamma and alpha;
#: Meijering et al. 2004's alpha in 2-D.
FRANGI_BETA, FRANGI_C_FRACTION = 0.5, 0.5
SATO_GAMMA, SATO_ALPHA = 1.0, 0.25
MEIJERING_ALPHA = -1.0 / 3.0


class SatoParams(ModeParams):
    """Parameters of the Sato tubeness filter."""

    sigmas_px: Sigmas = Field((3.0, 6.0, 9.0), min_length=1, max_length=8, description="Gaussian scales (pixels)")
    mode: Mode = mode_field()


class MeijeringParams(ModeParams):
    """Parameters of the Meijering neuriteness filter."""

    REFERENCE = {"alpha": MEIJERING_ALPHA}

    sigmas_px: Sigmas = Field((3.0, 6.0, 9.0), min_length=1, max_length=8, description="Gaussian scales (pixels)")
    alpha: float | None = Field(None, description="shape of the modified Hessian (None: -1/3 in 2-D, the paper's)")
    mode: Mode = mode_field()


class FrangiParams(ModeParams):
    """Parameters of the Frangi vesselness filter."""

    REFERENCE = {"beta": FRANGI_BETA, "gamma": None}

    sigmas_px: Sigmas = Field((3.0, 6.0, 9.0), min_length=1, max_length=8, description="Gaussian scales (pixels)")
    beta: float = Field(0.5, gt=0.0, le=5.0, description="sensitivity to the blob measure R_B")
    gamma: float | None = Field(None, gt=0.0, description="sensitivity to structure S (None: half the largest Hessian norm)")
    mode: Mode = mode_field()


def _otsu_mask(response: np.ndarray, roi: np.ndarray) -> VeinMap:
    response = np.asarray(response, dtype=np.float32) * roi
    return VeinMap(mask=roi & (response > otsu_threshold(response[roi])), score=response)


def bright_ridge_eigenvalues(image: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues l1 >= l2 of sigma^2 times the Hessian of the negated image at scale sigma (float64)."""
    negated = -np.asarray(image, dtype=np.float64)

    def derivative(order: tuple[int, int]) -> np.ndarray:
        return sigma**2 * ndimage.gaussian_filter(negated, sigma, order=order, mode="nearest", truncate=4.0)

    hrr, hrc, hcc = derivative((2, 0)), derivative((1, 1)), derivative((0, 2))
    half_trace, radius = 0.5 * (hrr + hcc), np.sqrt((0.5 * (hrr - hcc)) ** 2 + hrc**2)
    return half_trace + radius, half_trace - radius


def frangi_reference(image: np.ndarray, sigmas_px: tuple[float, ...], beta: float = FRANGI_BETA) -> np.ndarray:
    """Frangi et al. 1998's 2-D vesselness of dark vessels, the maximum over the scales."""
    best = np.zeros(np.shape(image))
    for sigma in sigmas_px:
        large, small = bright_ridge_eigenvalues(image, sigma)
        by_size = np.abs(large) >= np.abs(small)
        l2, l1 = np.where(by_size, large, small), np.where(by_size, small, large)  # |l1| <= |l2|
        s2 = l1**2 + l2**2
        c2 = (FRANGI_C_FRACTION**2 * s2.max()) or 1.0
        rb2 = np.divide(l1**2, l2**2, out=np.zeros_like(l1), where=l2 != 0)
        v = np.exp(-rb2 / (2 * beta**2)) * (1.0 - np.exp(-s2 / (2 * c2)))
        best = np.maximum(best, np.where(l2 < 0, v, 0.0))
    return best


def sato_reference(image: np.ndarray, sigmas_px: tuple[float, ...]) -> np.ndarray:
    """Sato et al. 1998's line measure in 2-D for dark lines, the maximum over the scales."""
    best = np.zeros(np.shape(image))
    for sigma in sigmas_px:
        l1, l2 = bright_ridge_eigenvalues(image, sigma)
        depth = np.abs(l2)
        ratio = np.divide(l1, depth, out=np.zeros_like(l1), where=depth > 0)
        flat = (l2 < l1) & (l1 <= 0)
        bent = (l2 < 0) & (l1 > 0) & (l1 < depth / SATO_ALPHA)
        v = np.where(flat, depth * np.abs(1.0 + ratio) ** SATO_GAMMA, 0.0)
        v = np.where(bent, depth * np.abs(1.0 - SATO_ALPHA * ratio) ** SATO_GAMMA, v)
        best = np.maximum(best, v)
    return best


def meijering_reference(image: np.ndarray, sigmas_px: tuple[float, ...], alpha: float = MEIJERING_ALPHA) -> np.ndarray:
    """Meijering et al. 2004's neuriteness of dark neurites, the maximum over the scales."""
    best = np.zeros(np.shape(image))
    for sigma in sigmas_px:
        l1, l2 = bright_ridge_eigenvalues(image, sigma)
        m1, m2 = l1 + alpha * l2, l2 + alpha * l1
        lmax = np.where(np.abs(m1) >= np.abs(m2), m1, m2)
        lowest = float(lmax.min())
        if lowest < 0:
            best = np.maximum(best, np.where(lmax < 0, lmax / lowest, 0.0))
    return best


def run_sato(image: np.ndarray, roi: np.ndarray, params: SatoParams) -> VeinMap:
    if params.mode == "reference":
        return _otsu_mask(sato_reference(image, params.sigmas_px), roi)
    return _otsu_mask(filters.sato(image, sigmas=params.sigmas_px, black_ridges=True, mode="nearest"), roi)


def run_meijering(image: np.ndarray, roi: np.ndarray, params: MeijeringParams) -> VeinMap:
    if params.mode == "reference":
        return _otsu_mask(meijering_reference(image, params.sigmas_px, params.alpha), roi)
    response = filters.meijering(image, sigmas=params.sigmas_px, alpha=params.alpha, black_ridges=True, mode="nearest")
    return _otsu_mask(response, roi)


def run_frangi(image: np.ndarray, roi: np.ndarray, params: FrangiParams) -> VeinMap:
    if params.mode == "reference":
        return _otsu_mask(frangi_reference(image, params.sigmas_px, params.beta), roi)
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

"""Chen et al. 2013 (NIR stereo venipuncture robot): their vein segmentation chain (Fig. 3a, Methods).

(ii) difference of Gaussians, (iii) spatial low-pass, (iv) multi-scale Hessian vesselness, Eq. (1):
V(sigma) = exp(-R_B^2 / 2 beta^2) (1 - exp(-S^2 / 2 c^2)) with R_B = l1/l2 and S = ||H||_F, l1 >= l2,
(v) a linear anisotropic matched filter along the direction of least curvature, (vi) local contrast
normalisation, (vii) Otsu's threshold and removal of short artefacts, (viii) medial-axis skeleton.

Conventions where the paper is silent or ambiguous (all parameters):
- The paper models a dark vein by l1 ~ 0, |l1| << |l2|, l2 < 0, i.e. on an image where veins are
  bright ridges; the Hessian is therefore taken of the negated band-passed image and V = 0 where
  l2 >= 0 (the case printed in Eq. (1), "0 if l2 < 0", contradicts the text's model and is read as its
  complement). beta = 0.5 and c = half the largest S in the ROI per scale, Frangi et al. 1998's defaults;
  sigma^2-normalised Hessians; V = max over scales.
- The matched filter averages V along a line through each pixel in the direction of its least-curvature
  eigenvector (taken at the scale of the largest response), Gaussian-weighted over `line_length_px`.
- Local contrast normalisation divides by the local RMS at `normalisation_sigma_px`.
- Short artefacts: connected components whose skeleton is shorter than `min_length_px` are removed.
- The medial-axis skeleton is computed by thinning (scikit-image `skeletonize`), 12x faster here than
  the distance-transform `medial_axis`, for the same one-pixel centre line.

mode="reference" runs the same chain with exact filters where the default takes fast approximations
(`detectors.methods.hessian`: blur-and-difference Hessians from 4 px, decimated ones from 8 px;
`detectors.preprocess.gaussian`: decimated blurs above 8 px, the DoG's 40 px among them): every Gaussian,
Gaussian derivative and local RMS is SciPy's exact filter (truncated at 4 sigma, replicated borders), in
float64. The paper gives no numbers; the parameters are the same in both modes.
"""
from __future__ import annotations

from typing import Annotated

import cv2
import numpy as np
from pydantic import Field, field_validator, model_validator
from scipy import ndimage
from skimage.morphology import skeletonize

from detectors import preprocess
from detectors.methods.hessian import Hessian, eigenvalues, hessian, principal_direction
from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap


class Chen2013Params(ModeParams):
    """Parameters of the Chen et al. 2013 chain (pixels unless stated)."""

    dog_sigma_small_px: float = Field(1.0, gt=0.0, le=20.0, description="inner Gaussian of the difference of Gaussians")
    dog_sigma_large_px: float = Field(40.0, gt=0.0, le=200.0, description="outer Gaussian (removes illumination)")
    lowpass_sigma_px: float = Field(2.0, gt=0.0, le=20.0, description="spatial low-pass against small-scale noise")
    scales_px: tuple[Annotated[float, Field(gt=0.0, le=50.0)], ...] = Field(
        (3.0, 6.0, 12.0), min_length=1, max_length=8, description="Hessian scales of the vesselness"
    )
    beta: float = Field(0.5, gt=0.0, le=5.0, description="weight of the blob ratio R_B in Eq. (1)")
    c_fraction: float = Field(0.5, gt=0.0, le=5.0, description="c of Eq. (1) as a fraction of the largest S per scale")
    line_length_px: float = Field(31.0, ge=3.0, le=201.0, description="length of the matched line filter (4 sigma of its weights)")
    line_samples: int = Field(9, ge=3, le=41, description="samples along the matched line filter (odd)")
    normalisation_sigma_px: float = Field(16.0, gt=0.0, le=200.0, description="scale of the local contrast normalisation")
    min_length_px: int = Field(40, ge=0, le=5000, description="shortest kept vein (skeleton length)")
    mode: Mode = mode_field()

    @field_validator("line_samples")
    @classmethod
    def _odd(cls, value: int) -> int:
        if value % 2 == 0:
            raise ValueError("must be odd (the centre and pairs at +-t)")
        return value

    @model_validator(mode="after")
    def _band(self) -> "Chen2013Params":
        if self.dog_sigma_small_px >= self.dog_sigma_large_px:
            raise ValueError(
                f"dog_sigma_small_px ({self.dog_sigma_small_px}) must be smaller than dog_sigma_large_px ({self.dog_sigma_large_px})"
            )
        return self


def vesselness(image: np.ndarray, roi: np.ndarray, params: Chen2013Params) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Multi-scale Eq. (1) vesselness of dark veins, and the least-curvature direction (unit x, y
    components) at the scale of the largest response."""
    bright = -np.asarray(image, dtype=np.float32)  # veins as bright ridges, as the paper's model has them
    best = np.zeros(bright.shape, dtype=np.float32)
    best_h = None
    rb_gain = np.float32(-1.0 / (2 * params.beta**2))
    for sigma in params.scales_px:
        h = hessian(bright, sigma)
        l1, l2 = eigenvalues(h)
        dark_vein = l2 < 0
        l1 *= l1
        l2 *= l2
        s2 = l1 + l2
        c2 = params.c_fraction**2 * float(np.max(s2, where=roi, initial=0.0)) or 1.0
        np.maximum(l2, np.float32(1e-30), out=l2)
        l1 /= l2  # R_B^2
        v = np.exp(l1 * rb_gain)
        s2 *= np.float32(-0.5 / c2)
        np.exp(s2, out=s2)
        v *= 1.0 - s2
        v *= dark_vein
        better = v > best
        np.maximum(best, v, out=best)
        best_h = h if best_h is None else Hessian(*(np.where(better, new, old) for new, old in zip(h, best_h)))
    return best, principal_direction(best_h)


def exact_gaussian(image: np.ndarray, sigma: float, order: tuple[int, int] = (0, 0)) -> np.ndarray:
    """SciPy's Gaussian (derivative) filter of order (rows, columns), 4 sigma, replicated borders, float64."""
    return ndimage.gaussian_filter(np.asarray(image, dtype=np.float64), sigma, order=order, mode="nearest", truncate=4.0)


def vesselness_reference(image: np.ndarray, roi: np.ndarray, params: Chen2013Params) -> tuple[np.ndarray, Hessian]:
    """Steps (ii)-(iv) with exact filters: Eq. (1) vesselness of the DoG-band-passed, low-passed image (float64),
    and the sigma^2-normalised Hessian (x = columns) at the scale of the largest response."""
    band = exact_gaussian(image, params.dog_sigma_small_px) - exact_gaussian(image, params.dog_sigma_large_px)
    bright = -exact_gaussian(band, params.lowpass_sigma_px)
    best = np.zeros(bright.shape)
    best_h = None
    for sigma in params.scales_px:
        h = Hessian(*(sigma**2 * exact_gaussian(bright, sigma, order) for order in ((0, 2), (1, 1), (2, 0))))
        l1, l2 = eigenvalues(h)
        s2 = l1**2 + l2**2
        c2 = params.c_fraction**2 * float(np.max(s2, where=roi, initial=0.0)) or 1.0
        rb2 = np.divide(l1**2, l2**2, out=np.zeros_like(l1), where=l2 != 0)
        v = np.where(l2 < 0, np.exp(-rb2 / (2 * params.beta**2)) * (1.0 - np.exp(-s2 / (2 * c2))), 0.0)
        better = v > best
        best = np.maximum(best, v)
        best_h = h if best_h is None else Hessian(*(np.where(better, new, old) for new, old in zip(h, best_h)))
    return best, best_h


def matched_line_filter(
    response: np.ndarray, direction: tuple[np.ndarray, np.ndarray], length_px: float, samples: int
) -> np.ndarray:
    """Gaussian-weighted mean of `response` along the line through each pixel in `direction` (ux, uy)."""
    h, w = response.shape
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    ux, uy = (np.asarray(c, dtype=np.float32) for c in direction)
    offsets = np.linspace(0.0, length_px / 2, samples // 2 + 1, dtype=np.float32)[1:]
    weights = np.exp(-0.5 * (np.concatenate([[0.0], offsets]) / (length_px / 4)) ** 2)
    weights /= weights[0] + 2 * weights[1:].sum()
    out = response * np.float32(weights[0])
    for t, wt in zip(offsets, weights[1:]):
        for step in (float(t), -float(t)):  # the two samples at +t and -t along the line
            mapx, mapy = cv2.scaleAdd(ux, step, xs), cv2.scaleAdd(uy, step, ys)
            sample = cv2.remap(response, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
            cv2.scaleAdd(sample, float(wt), out, dst=out)
    return out


def remove_short(mask: np.ndarray, min_length_px: int) -> tuple[np.ndarray, np.ndarray]:
    """Drop connected components whose skeleton has fewer than `min_length_px` pixels: (mask, skeleton)."""
    skeleton = skeletonize(mask)
    n, labels = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    lengths = np.bincount(labels[skeleton], minlength=n)
    keep = lengths >= max(min_length_px, 1)
    keep[0] = False
    kept = keep[labels]
    return kept, skeleton & kept


def local_contrast_normalise_reference(response: np.ndarray, sigma_px: float, floor: float = 0.25) -> np.ndarray:
    """`preprocess.local_contrast_normalise` with SciPy's exact Gaussian for the local RMS (float64)."""
    r = np.asarray(response, dtype=np.float64)
    local_rms = np.sqrt(np.maximum(exact_gaussian(r * r, sigma_px), 0.0))
    global_rms = float(np.sqrt(np.mean(r * r))) or 1.0
    return r / np.maximum(local_rms, floor * global_rms)


def run(image: np.ndarray, roi: np.ndarray, params: Chen2013Params) -> VeinMap:
    if params.mode == "reference":
        v, best_h = vesselness_reference(image, roi, params)
        direction = principal_direction(Hessian(*(c.astype(np.float32) for c in best_h)))
        lines = matched_line_filter(v.astype(np.float32), direction, params.line_length_px, params.line_samples)
        normalised = local_contrast_normalise_reference(lines, params.normalisation_sigma_px) * roi
    else:
        band = preprocess.difference_of_gaussians(image, params.dog_sigma_small_px, params.dog_sigma_large_px)
        smooth = preprocess.gaussian(band, params.lowpass_sigma_px)
        v, direction = vesselness(smooth, roi, params)
        lines = matched_line_filter(v, direction, params.line_length_px, params.line_samples)
        normalised = preprocess.local_contrast_normalise(lines, params.normalisation_sigma_px) * roi
    values = normalised[roi]
    mask = roi & (normalised > preprocess.otsu_threshold(values)) if values.max() > 0 else np.zeros_like(roi)
    mask, skeleton = remove_short(mask, params.min_length_px)
    return VeinMap(mask=mask, score=normalised.astype(np.float32), centreline=skeleton)


METHODS = (
    Method(
        name="chen2013",
        run=run,
        params=Chen2013Params,
        summary="Chen et al. 2013: DoG, low-pass, Hessian vesselness Eq. (1), matched line filter, LCN, Otsu, skeleton",
    ),
)

"""Principal curvature of the normalised gradient field (Choi, Lee, Kim & Kim 2009, Proc. SPIE 7251,
"Finger vein extraction using gradient normalization and principal curvature").

1. Gradient of the image at Gaussian scale `sigma_px`; gradients weaker than `gradient_threshold` of
   the largest are set to zero (noise), the others normalised to unit length.
2. The Hessian of the image is replaced by the Jacobian of this normalised gradient field at scale
   sigma/sqrt(2) (symmetrised), whose larger eigenvalue, the principal curvature, is positive and
   large across dark valleys whatever their contrast.
3. Binarisation at the median of the positive curvatures (as bob.bio.vein's PrincipalCurvature).

mode="reference" is the method as bob.bio.vein's `PrincipalCurvature` runs it, with Choi's parameters for
their 320 x 128 fingers (sigma = 3 px, 4 %): SciPy Gaussian derivatives of the image at sigma (mirrored
borders, 4 sigma), components zeroed where the gradient magnitude is below 4 % of its maximum, divided by
the magnitude; derivatives of that field at sigma/sqrt(2): h_rr = d(n_r)/dr, h_rc = d(n_r)/dc,
h_cc = d(n_c)/dc (r, c the row and column axes); the larger eigenvalue
l1 = (h_rr + h_cc + sqrt((h_rr - h_cc)^2 + 4 h_rc^2)) / 2 times the ROI, shifted and scaled to [0, 1]
over the frame, times the ROI again, and binarised at the median of its positive values.
"""
from __future__ import annotations

import math

import cv2
import numpy as np
from pydantic import Field
from scipy import ndimage

from detectors.methods.max_curvature import binarise_at_median
from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap


#: Choi et al. 2009's Gaussian scale (px, for 320 x 128 px fingers) and gradient threshold (% of the maximum).
PAPER_SIGMA_PX, PAPER_THRESHOLD_PERCENT = 3.0, 4.0


class PrincipalCurvatureParams(ModeParams):
    """Parameters of the principal-curvature method; mode "reference" fixes both to Choi's."""

    REFERENCE = {"sigma_px": PAPER_SIGMA_PX, "gradient_threshold": PAPER_THRESHOLD_PERCENT / 100}

    sigma_px: float = Field(6.0, gt=0.0, le=30.0, description="Gaussian scale of the gradient (pixels); Choi: 3 for 320x128 fingers")
    gradient_threshold: float = Field(0.04, ge=0.0, lt=1.0, description="gradients below this fraction of the largest are zeroed (Choi: 4 %)")
    mode: Mode = mode_field()


def _derivative_kernels(sigma: float) -> tuple[np.ndarray, np.ndarray]:
    half = max(1, math.ceil(4 * sigma))
    t = np.arange(-half, half + 1, dtype=np.float64)
    g = np.exp(-(t**2) / (2 * sigma**2))
    g /= g.sum()
    return g.astype(np.float32), (t / sigma**2 * g).astype(np.float32)  # g and the reversed g' for correlation


def _gradient(img: np.ndarray, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    g, g1 = _derivative_kernels(sigma)
    gx = cv2.sepFilter2D(img, cv2.CV_32F, g1, g, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.sepFilter2D(img, cv2.CV_32F, g, g1, borderType=cv2.BORDER_REPLICATE)
    return gx, gy


def principal_curvature(image: np.ndarray, sigma_px: float, gradient_threshold: float) -> np.ndarray:
    """The larger eigenvalue of the symmetrised Jacobian of the normalised gradient field."""
    gx, gy = _gradient(np.ascontiguousarray(image, dtype=np.float32), sigma_px)
    magnitude = np.sqrt(gx * gx + gy * gy)
    strong = magnitude >= gradient_threshold * float(magnitude.max())
    scale = np.where(strong & (magnitude > 0), 1.0 / np.maximum(magnitude, 1e-30), 0.0).astype(np.float32)
    nx, ny = gx * scale, gy * scale
    inner = sigma_px / math.sqrt(2)
    hxx, hxy = _gradient(nx, inner)
    _, hyy = _gradient(ny, inner)
    half_trace = 0.5 * (hxx + hyy)
    return half_trace + np.sqrt((0.5 * (hxx - hyy)) ** 2 + hxy * hxy)


def principal_curvature_reference(image: np.ndarray, roi: np.ndarray, sigma: float, gradient_threshold: float) -> np.ndarray:
    """The reference mode's vein score in [0, 1] (float64; zero outside the ROI)."""
    img = np.asarray(image, dtype=np.float64)
    g_r, g_c = (ndimage.gaussian_filter(img, sigma, order=order) for order in ((1, 0), (0, 1)))
    magnitude = np.sqrt(g_r**2 + g_c**2)
    weak = magnitude < gradient_threshold * magnitude.max()
    g_r[weak], g_c[weak] = 0.0, 0.0
    magnitude[magnitude == 0] = 1.0
    n_r, n_c = g_r / magnitude, g_c / magnitude
    inner = math.sqrt(sigma**2 / 2)
    h_rr = ndimage.gaussian_filter(n_r, inner, order=(1, 0))
    h_rc = ndimage.gaussian_filter(n_r, inner, order=(0, 1))
    h_cc = ndimage.gaussian_filter(n_c, inner, order=(0, 1))
    veins = 0.5 * (h_rr + h_cc + np.sqrt((h_rr - h_cc) ** 2 + 4 * h_rc**2)) * roi
    veins -= veins.min()
    top = veins.max()
    return (veins / top if top > 0 else veins) * roi


def run(image: np.ndarray, roi: np.ndarray, params: PrincipalCurvatureParams) -> VeinMap:
    if params.mode == "reference":
        score = principal_curvature_reference(image, roi, params.sigma_px, params.gradient_threshold)
        return VeinMap(mask=binarise_at_median(score), score=score.astype(np.float32))
    curvature = principal_curvature(image, params.sigma_px, params.gradient_threshold) * roi
    return VeinMap(mask=binarise_at_median(curvature), score=curvature.astype(np.float32))


METHODS = (
    Method(
        name="principal_curvature",
        run=run,
        params=PrincipalCurvatureParams,
        summary="Choi et al. 2009: principal curvature of the normalised gradient field",
    ),
)

"""Wide line detector (Huang, Dai, Li, Tang & Li 2010, ICPR, "Finger-vein authentication based on wide
line detector and pattern normalization").

For every pixel (x0, y0) count, in the disc of radius r around it, the neighbours whose grey level
exceeds the centre's by no more than t: m = sum s, s = 1 if I(x, y) - I(x0, y0) <= t. A vein pixel is
darker than most of its neighbourhood, so it is a vein when m <= g. The count runs on 8-bit levels
(t in levels; the paper's t = 1 suits its smooth 8-bit finger images, noisier frames need t above the
noise) with scikit-image's rank filter `pop_bilateral`; g is given as a
fraction of the neighbours inside the image and the ROI (the paper's g = 41 of the 81 pixels of r = 5),
so that borders and ROI edges are not biased.
"""
from __future__ import annotations

import cv2
import numpy as np
from pydantic import Field
from skimage.filters.rank import pop_bilateral
from skimage.morphology import disk

from detectors.preprocess import to_uint8
from detectors.registry import Method, Params
from detectors.veinmap import VeinMap


class WideLineParams(Params):
    """Parameters of the wide line detector (pixels, 8-bit grey levels)."""

    radius_px: int = Field(16, ge=1, le=40, description="radius of the circular neighbourhood, wider than the veins (paper: 5)")
    threshold_levels: int = Field(3, ge=0, le=255, description="t: neighbours brighter by more than t do not count; above the noise (paper: 1)")
    g_fraction: float = Field(41 / 81, gt=0.0, lt=1.0, description="g as a fraction of the neighbourhood (paper: 41 of 81)")


def run(image: np.ndarray, roi: np.ndarray, params: WideLineParams) -> VeinMap:
    footprint = disk(params.radius_px)
    levels = to_uint8(image)
    count = np.empty(image.shape, np.uint16)
    # scikit-image counts the levels v with g - s1 < v < g + s0 around the centre level g (measured: the
    # bounds are exclusive and s0 is the upper one); s = 1 for v - g <= t is therefore s0 = t + 1.
    pop_bilateral(levels, footprint, out=count, mask=roi, s0=params.threshold_levels + 1, s1=256)
    valid = cv2.filter2D(roi.astype(np.float32), -1, footprint.astype(np.float32), borderType=cv2.BORDER_CONSTANT)
    fraction = count / np.maximum(valid, 1.0)
    return VeinMap(mask=roi & (fraction <= params.g_fraction), score=(1.0 - fraction).astype(np.float32))


METHODS = (
    Method(
        name="wide_line_detector",
        run=run,
        params=WideLineParams,
        summary="Huang et al. 2010: wide line detector (neighbourhood count of similar-or-darker pixels)",
    ),
)

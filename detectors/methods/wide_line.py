"""Wide line detector (Huang, Dai, Li, Tang & Li 2010, ICPR, "Finger-vein authentication based on wide
line detector and pattern normalization").

For every pixel (x0, y0) count, in the disc of radius r around it, the neighbours whose grey level
exceeds the centre's by no more than t: m = sum s, s = 1 if I(x, y) - I(x0, y0) <= t. A vein pixel is
darker than most of its neighbourhood, so it is a vein when m <= g. The count runs on 8-bit levels
(t in levels; the paper's t = 1 suits its smooth 8-bit finger images, noisier frames need t above the
noise) with scikit-image's rank filter `pop_bilateral`; g is given as a
fraction of the neighbours inside the image and the ROI (the paper's g = 41 of the 81 pixels of r = 5),
so that borders and ROI edges are not biased.

mode="reference" is the paper as bob.bio.vein's `WideLineDetector` runs it (without its dataset-specific
0.24 rescaling): r = 5, t = 1 level, the absolute g = 41 of the 81 pixels of the disc; every neighbour
counts, inside the ROI or not; centres whose disc leaves the image are never veins; the ROI masks the
result afterwards.
"""
from __future__ import annotations

import cv2
import numpy as np
from pydantic import Field
from skimage.filters.rank import pop_bilateral
from skimage.morphology import disk

from detectors.preprocess import to_uint8
from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap


#: The paper's radius (px), threshold t (8-bit levels) and absolute g (neighbours), Huang et al. 2010 Sect. 2.
PAPER_RADIUS_PX, PAPER_THRESHOLD_LEVELS, PAPER_G = 5, 1, 41


class WideLineParams(ModeParams):
    """Parameters of the wide line detector (pixels, 8-bit grey levels); mode "reference" fixes r, t and g."""

    REFERENCE = {
        "radius_px": PAPER_RADIUS_PX,
        "threshold_levels": PAPER_THRESHOLD_LEVELS,
        "g_fraction": PAPER_G / 81,  # g of the 81 pixels of the r = 5 disc; counted absolutely
    }

    radius_px: int = Field(16, ge=1, le=40, description="radius of the circular neighbourhood, wider than the veins (paper: 5)")
    threshold_levels: int = Field(3, ge=0, le=255, description="t: neighbours brighter by more than t do not count; above the noise (paper: 1)")
    g_fraction: float = Field(41 / 81, gt=0.0, lt=1.0, description="g as a fraction of the neighbourhood (paper: 41 of 81)")
    mode: Mode = mode_field()


def neighbour_count(levels: np.ndarray, radius_px: int, threshold_levels: int, roi: np.ndarray | None = None) -> np.ndarray:
    """m: the neighbours in the disc (inside the image, and the ROI when given) at most t levels brighter."""
    count = np.empty(levels.shape, np.uint16)
    # scikit-image counts the levels v with g - s1 < v < g + s0 around the centre level g (measured: the
    # bounds are exclusive and s0 is the upper one); s = 1 for v - g <= t is therefore s0 = t + 1.
    pop_bilateral(levels, disk(radius_px), out=count, mask=roi, s0=threshold_levels + 1, s1=256)
    return count


def run_reference(image: np.ndarray, roi: np.ndarray, params: WideLineParams) -> VeinMap:
    """Huang et al. 2010's count with an absolute g = round(g_fraction x disc size), border pixels never veins."""
    r = params.radius_px
    count = neighbour_count(to_uint8(image), r, params.threshold_levels)
    inside = np.zeros(image.shape, dtype=bool)
    inside[r:-r, r:-r] = True  # the disc lies inside the image
    size = int(disk(r).sum())
    score = np.where(inside, 1.0 - count / size, 0.0).astype(np.float32)
    return VeinMap(mask=roi & inside & (count <= round(params.g_fraction * size)), score=score)


def run(image: np.ndarray, roi: np.ndarray, params: WideLineParams) -> VeinMap:
    if params.mode == "reference":
        return run_reference(image, roi, params)
    footprint = disk(params.radius_px)
    count = neighbour_count(to_uint8(image), params.radius_px, params.threshold_levels, roi)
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

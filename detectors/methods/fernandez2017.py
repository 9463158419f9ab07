"""Fernández & Armada 2017 (SWIR + TOF vein localisation): their preprocessing + vein extraction.

Pipeline (Sect. 2 of the paper): Otsu's threshold splits the frame into foreground (the limb) and
background; the background is dilated twice, with 10 and 15 px square elements, giving two masks; each
mask is applied to the original image (pixels outside set to 0), followed by CLAHE and an intensity
adjustment that saturates 1 % of the data at each end; the veins are extracted from each of the two
images and the two results are combined by a logical AND, which removes false detections caused by
the foreground's edges. The extraction is either Miura's maximum curvature or k-means with 3 clusters.

The 10 and 15 px widths are for the paper's 636 x 508 px SWIR frames. `paper_scale_params(width)`
gives the same widths as fractions of another frame's width (round(w x width / 636), at least 1 px),
which is how the leaderboard runs these pipelines on its small frames; the defaults stay the paper's.
mode="reference" fixes every parameter to the paper's (the defaults; widths unscaled) and clusters with
`kmeans`' reference mode (Eq. (1)'s exact minimum instead of a k-means++ local one).
"""
from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from pydantic import Field

from detectors import preprocess
from detectors.methods import kmeans, max_curvature
from detectors.methods.modes import Mode, ModeParams, mode_field
from detectors.registry import Method
from detectors.veinmap import VeinMap


#: Width (px) of the SWIR frames the paper's pixel sizes are for (GoldEye P-032, 636 x 508 px).
PAPER_FRAME_WIDTH_PX = 636
#: The paper's widths (px) of the square elements that dilate the background.
PAPER_DILATION_WIDTHS_PX = (10, 15)


def scaled_dilation_widths_px(frame_width_px: int) -> tuple[int, ...]:
    """The paper's dilation widths for a frame `frame_width_px` wide: round(w x frame_width_px / 636)
    (halves rounded up), at least 1 px; (10, 15) for the paper's 636 px frames."""
    if isinstance(frame_width_px, bool) or not isinstance(frame_width_px, (int, np.integer)) or not 1 <= frame_width_px <= 100_000:
        raise ValueError(f"frame_width_px: must be an integer in [1, 100000] px, got {frame_width_px!r}")
    return tuple(max(1, math.floor(w * int(frame_width_px) / PAPER_FRAME_WIDTH_PX + 0.5)) for w in PAPER_DILATION_WIDTHS_PX)


def paper_scale_params(frame_width_px: int) -> dict[str, Any]:
    """Parameters that run a `fernandez2017_*` pipeline at the paper's scale on a frame `frame_width_px` wide."""
    return {"dilation_widths_px": scaled_dilation_widths_px(frame_width_px)}


class Fernandez2017Params(ModeParams):
    """The paper's preprocessing parameters (MATLAB defaults where the paper gives none)."""

    REFERENCE = {
        "segment_foreground": True,
        "dilation_widths_px": PAPER_DILATION_WIDTHS_PX,
        "clahe_clip_limit": 0.01,
        "clahe_tiles": 8,
        "saturation": 0.01,
    }

    segment_foreground: bool = Field(True, description="Otsu foreground/background split (off: the whole frame is skin)")
    dilation_widths_px: tuple[Annotated[int, Field(ge=1, le=101)], ...] = Field(
        PAPER_DILATION_WIDTHS_PX, min_length=1, max_length=4, description="widths of the square elements dilating the background (pixels)"
    )
    clahe_clip_limit: float = Field(0.01, ge=0.0, le=1.0, description="CLAHE clip limit, MATLAB adapthisteq's normalised ClipLimit")
    clahe_tiles: int = Field(8, ge=2, le=64, description="CLAHE tiles per side (MATLAB NumTiles [n n])")
    saturation: float = Field(0.01, ge=0.0, lt=0.5, description="fraction saturated at each end by the intensity adjustment")


class Fernandez2017MaxCurvatureParams(Fernandez2017Params):
    REFERENCE = {**Fernandez2017Params.REFERENCE, "sigma": 5.0}
    sigma: float = Field(5.0, gt=0.0, le=50.0, description="maximum curvature's Gaussian scale (pixels)")
    mode: Mode = mode_field()


class Fernandez2017KMeansParams(Fernandez2017Params):
    REFERENCE = {**Fernandez2017Params.REFERENCE, "n_clusters": 3}
    UNUSED_BY_REFERENCE = ("n_init", "seed")
    n_clusters: int = Field(3, ge=2, le=8, description="k-means clusters (the paper: background, tissue, veins)")
    n_init: int = Field(5, ge=1, le=50, description="k-means++ restarts")
    seed: int = Field(0, ge=0, description="seed of the k-means++ initialisation")
    mode: Mode = mode_field()


def masked_enhanced_images(image: np.ndarray, roi: np.ndarray, params: Fernandez2017Params) -> list[tuple[np.ndarray, np.ndarray]]:
    """For every dilation width: (mask, enhanced image) with the mask applied, CLAHE and the 1 % adjustment."""
    foreground = preprocess.otsu_foreground(image) if params.segment_foreground else np.ones(image.shape, bool)
    tiles = (params.clahe_tiles, params.clahe_tiles)
    out = []
    for width in params.dilation_widths_px:
        mask = roi & preprocess.erode_by_background(foreground, width)
        if not mask.any():
            raise ValueError(f"dilation_widths_px: a {width} px dilation of the background leaves no foreground")
        equalised = preprocess.clahe(image * mask, params.clahe_clip_limit, tiles)
        out.append((mask, preprocess.saturate_percent(equalised, params.saturation)))
    return out


def _and_of(results: list[VeinMap]) -> VeinMap:
    mask = np.logical_and.reduce([r.mask for r in results])
    score = np.minimum.reduce([r.score for r in results])
    return VeinMap(mask=mask, score=score)


def run_max_curvature(image: np.ndarray, roi: np.ndarray, params: Fernandez2017MaxCurvatureParams) -> VeinMap:
    results = []
    for mask, enhanced in masked_enhanced_images(image, roi, params):
        g = max_curvature.max_curvature_score(enhanced, mask, params.sigma)
        results.append(VeinMap(mask=max_curvature.binarise_at_median(g) & mask, score=g))
    return _and_of(results)


def run_kmeans(image: np.ndarray, roi: np.ndarray, params: Fernandez2017KMeansParams) -> VeinMap:
    if params.mode == "reference":
        cluster_params = kmeans.KMeansParams(mode="reference")
    else:
        cluster_params = kmeans.KMeansParams(n_clusters=params.n_clusters, n_init=params.n_init, seed=params.seed)
    results = [
        kmeans.vein_cluster(enhanced, mask, cluster_params, cluster_whole_frame=True)
        for mask, enhanced in masked_enhanced_images(image, roi, params)
    ]
    return _and_of(results)


METHODS = (
    Method(
        name="fernandez2017_max_curvature",
        run=run_max_curvature,
        params=Fernandez2017MaxCurvatureParams,
        summary="Fernández & Armada 2017: Otsu masks (10/15 px), CLAHE, 1 % adjustment, maximum curvature, AND",
    ),
    Method(
        name="fernandez2017_kmeans",
        run=run_kmeans,
        params=Fernandez2017KMeansParams,
        summary="Fernández & Armada 2017: Otsu masks (10/15 px), CLAHE, 1 % adjustment, 3-cluster k-means, AND",
    ),
)

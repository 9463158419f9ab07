"""Image preprocessing steps used by the pipelines (all on float32 images in [0, 1], sizes in pixels).

Paper 1 (Fernández & Armada 2017): Otsu foreground, background dilation masks, CLAHE and the 1 %
saturating intensity adjustment, with MATLAB's `graythresh`, `adapthisteq` and `imadjust(I,
stretchlim(I))` semantics. Paper 2 (Chen et al. 2013): difference of Gaussians, spatial low-pass and
local contrast normalisation.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

#: Grey levels of the histograms MATLAB's graythresh, adapthisteq and stretchlim use for images in [0, 1].
HIST_LEVELS = 256


def to_uint8(image: np.ndarray) -> np.ndarray:
    """[0, 1] float -> uint8 levels 0..255 (rounded, as MATLAB's im2uint8)."""
    return np.clip(np.rint(np.asarray(image, dtype=np.float32) * 255.0), 0, 255).astype(np.uint8)


def otsu_threshold(values: np.ndarray) -> float:
    """Otsu's threshold of `values` (any units), from a 256-bin histogram over their range."""
    v = np.asarray(values, dtype=np.float32).ravel()
    lo, hi = float(v.min()), float(v.max())
    if hi <= lo:
        return lo
    levels = np.rint((v - lo) * (255.0 / (hi - lo))).astype(np.uint8).reshape(-1, 1)
    level, _ = cv2.threshold(levels, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return lo + (level + 0.5) * (hi - lo) / 255.0


def otsu_foreground(image: np.ndarray) -> np.ndarray:
    """Pixels brighter than Otsu's global threshold (MATLAB `imbinarize(I, graythresh(I))`)."""
    level, fg = cv2.threshold(to_uint8(image), 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return fg.astype(bool)


def erode_by_background(foreground: np.ndarray, width_px: int) -> np.ndarray:
    """The foreground left after dilating the background with a `width_px` square element."""
    if width_px < 1:
        raise ValueError(f"width_px: must be >= 1, got {width_px}")
    background = (~foreground).astype(np.uint8)
    dilated = cv2.dilate(background, np.ones((width_px, width_px), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return dilated == 0


def clahe(image: np.ndarray, clip_limit: float = 0.01, tiles: tuple[int, int] = (8, 8)) -> np.ndarray:
    """Contrast-limited adaptive histogram equalisation with MATLAB `adapthisteq` semantics.

    clip_limit: MATLAB's normalised 'ClipLimit' in [0, 1] (default 0.01); tiles: (rows, cols) of the
    tile grid (MATLAB 'NumTiles', default 8 x 8); 256 bins, uniform target distribution. The clip limit
    is converted to OpenCV's (a multiple of the mean bin count) for the same absolute limit per tile.
    """
    if not 0.0 <= clip_limit <= 1.0:
        raise ValueError(f"clip_limit: must lie in [0, 1] (MATLAB's normalised ClipLimit), got {clip_limit}")
    rows, cols = tiles
    if rows < 2 or cols < 2:
        raise ValueError(f"tiles: each of (rows, cols) must be >= 2, got {tiles}")
    h, w = image.shape
    pixels_per_tile = math.ceil(h / rows) * math.ceil(w / cols)
    min_clip = math.ceil(pixels_per_tile / HIST_LEVELS)
    clip_counts = min_clip + round(clip_limit * (pixels_per_tile - min_clip))
    cv_clip = (clip_counts + 0.5) * HIST_LEVELS / pixels_per_tile  # +0.5: OpenCV truncates to an int
    equaliser = cv2.createCLAHE(clipLimit=cv_clip, tileGridSize=(cols, rows))
    return equaliser.apply(to_uint8(image)).astype(np.float32) / 255.0


def stretch_limits(image: np.ndarray, tol: float = 0.01) -> tuple[float, float]:
    """MATLAB `stretchlim(I, tol)`: the levels below which `tol` and above which `tol` of pixels lie.

    Computed on a 256-bin histogram; returns (0, 1) for a flat image, as MATLAB does.
    """
    if not 0.0 <= tol < 0.5:
        raise ValueError(f"tol: must lie in [0, 0.5), got {tol}")
    hist = np.bincount(to_uint8(image).ravel(), minlength=HIST_LEVELS)
    cdf = np.cumsum(hist) / hist.sum()
    low = int(np.argmax(cdf > tol))
    high = int(np.argmax(cdf >= 1.0 - tol))
    if low >= high:
        return 0.0, 1.0
    return low / (HIST_LEVELS - 1), high / (HIST_LEVELS - 1)


def imadjust(image: np.ndarray, low: float, high: float) -> np.ndarray:
    """MATLAB `imadjust(I, [low high])`: map [low, high] linearly onto [0, 1], saturating outside."""
    if not 0.0 <= low < high <= 1.0:
        raise ValueError(f"low, high: must satisfy 0 <= low < high <= 1, got {low}, {high}")
    return np.clip((np.asarray(image, dtype=np.float32) - low) / (high - low), 0.0, 1.0)


def saturate_percent(image: np.ndarray, tol: float = 0.01) -> np.ndarray:
    """`imadjust(I, stretchlim(I, tol))`: stretch so that `tol` of the pixels saturate at each end."""
    return imadjust(image, *stretch_limits(image, tol))


#: Above this scale (pixels) `gaussian` blurs a decimated copy: its kernel would be > 65 taps.
EXACT_GAUSSIAN_MAX_SIGMA_PX = 8.0


def decimate(image: np.ndarray, factor: int) -> np.ndarray:
    """Area-average `factor` x `factor` blocks of the image padded by replication with one block on
    every side (and up to a multiple of `factor`), so that `upsample` interpolates, never extrapolates."""
    img = np.asarray(image, dtype=np.float32)
    h, w = img.shape
    img = cv2.copyMakeBorder(img, factor, factor + (-h % factor), factor, factor + (-w % factor), cv2.BORDER_REPLICATE)
    return cv2.resize(img, (img.shape[1] // factor, img.shape[0] // factor), interpolation=cv2.INTER_AREA)


def upsample(small: np.ndarray, factor: int, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear inverse of `decimate`: back to full resolution, cropped to `shape`."""
    big = cv2.resize(small, (small.shape[1] * factor, small.shape[0] * factor), interpolation=cv2.INTER_LINEAR)
    return big[factor : factor + shape[0], factor : factor + shape[1]]


def gaussian(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """Gaussian low-pass (replicated borders), float32.

    For sigma_px > 8 the blur runs on a copy decimated by f = floor(sigma_px / 4) (the block average's
    own variance (f^2 - 1)/12 is deducted) and is interpolated back; on smooth fields, the only use of such
    wide blurs here, that is within 0.5 % of the exact blur and 10-30x faster.
    """
    if sigma_px <= 0:
        raise ValueError(f"sigma_px: must be > 0, got {sigma_px}")
    img = np.asarray(image, dtype=np.float32)
    if sigma_px <= EXACT_GAUSSIAN_MAX_SIGMA_PX:
        return cv2.GaussianBlur(img, (0, 0), sigma_px, borderType=cv2.BORDER_REPLICATE)
    factor = int(sigma_px // 4)
    residual = math.sqrt(sigma_px**2 - (factor**2 - 1) / 12) / factor
    small = cv2.GaussianBlur(decimate(img, factor), (0, 0), residual, borderType=cv2.BORDER_REPLICATE)
    return upsample(small, factor, img.shape)


def difference_of_gaussians(image: np.ndarray, sigma_small_px: float, sigma_large_px: float) -> np.ndarray:
    """G(sigma_small) * I - G(sigma_large) * I: a band-pass that keeps vein-sized structure (dark stays negative)."""
    if not 0 < sigma_small_px < sigma_large_px:
        raise ValueError(f"sigma_small_px, sigma_large_px: need 0 < small < large, got {sigma_small_px}, {sigma_large_px}")
    return gaussian(image, sigma_small_px) - gaussian(image, sigma_large_px)


def local_contrast_normalise(response: np.ndarray, sigma_px: float, floor: float = 0.25) -> np.ndarray:
    """Divide a non-negative response by its local Gaussian-weighted RMS (scale `sigma_px`).

    Strong and weak vessels then reach comparable levels; the divisor is at least `floor` times the
    global RMS, so that nearly empty background is not amplified into noise.
    """
    if not 0.0 < floor <= 1.0:
        raise ValueError(f"floor: must lie in (0, 1], got {floor}")
    r = np.asarray(response, dtype=np.float32)
    local_rms = np.sqrt(gaussian(r * r, sigma_px))
    global_rms = float(np.sqrt(np.mean(r * r))) or 1.0
    return r / np.maximum(local_rms, floor * global_rms)

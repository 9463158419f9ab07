"""Synthetic test images with known content: dark veins of known width on a brightness gradient."""
from __future__ import annotations

import numpy as np


def veins_on_gradient(shape: tuple[int, int] = (96, 128), seed: int = 0, noise_sd: float = 0.004) -> np.ndarray:
    """8-bit-quantised [0, 1] image: a left-to-right gradient (0.40..0.70) darkened by a vertical vein
    (Gaussian profile, sigma 2 px, 25 % deep) at x = w/3, a diagonal one (sigma 3.5 px, 20 %) and a
    horizontal one (sigma 1.2 px, 15 %) at y = 2h/3, plus seeded Gaussian noise of `noise_sd`."""
    h, w = shape
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    base = 0.40 + 0.30 * x / (w - 1) + 0.04 * np.sin(y / 11.0)
    veins = [
        (np.abs(x - w / 3), 2.0, 0.25),
        (np.abs((x - 0.25 * w) - 0.9 * (y - 0.1 * h)) / np.hypot(1.0, 0.9), 3.5, 0.20),
        (np.abs(y - 2 * h / 3), 1.2, 0.15),
    ]
    shade = np.ones_like(base)
    for distance, sigma, depth in veins:
        shade *= 1.0 - depth * np.exp(-(distance**2) / (2 * sigma**2))
    image = base * shade + np.random.default_rng(seed).normal(0.0, noise_sd, base.shape)
    return np.clip(np.round(image * 255.0) / 255.0, 0.0, 1.0)


def limb_on_background(shape: tuple[int, int] = (80, 96), seed: int = 0, background_px: int = 24) -> np.ndarray:
    """`veins_on_gradient` with its `background_px` leftmost columns a dark background (level 15 of 255,
    seeded noise): a raw frame for the pipelines that segment the limb themselves."""
    image = veins_on_gradient(shape, seed)
    noise = np.random.default_rng(seed + 1).normal(0.0, 1.0, (shape[0], background_px))
    image[:, :background_px] = np.clip(np.round(15.0 + noise), 0, 255) / 255.0
    return image


def flat_bands(shape: tuple[int, int], columns_widths: list[tuple[int, int]], background: int = 160,
               vein: int = 100) -> np.ndarray:
    """Noise-free 8-bit image: flat `background` level with vertical bands at level `vein`, given as
    (first column, width) pairs; returned as float levels / 255."""
    levels = np.full(shape, background, dtype=np.float64)
    for first, width in columns_widths:
        levels[:, first : first + width] = vein
    return levels / 255.0

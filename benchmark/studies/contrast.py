"""Vein contrast IC with its Monte Carlo standard error, and the vein SNR in sensor electrons.

Definitions (one image, vein pixels V from the geometric truth mask):
- Iv = the mean over V.
- Ib, the skin at the vein as it would be without it, one of:
  the mean over the background pixels B, the skin pixels at least `clearance_radii` (default 3)
  vein radii from the vein axis, i.e. at least (clearance - 1) radii from the vein mask's edge
  (`scipy.ndimage.distance_transform_edt`); or the mean over V of a twin render of the scene
  without the vein (same seed), which is exact also where the lighting is not uniform (a curved
  limb, light from the side). With B, any shading of the skin between the vein and B adds to IC:
  on the study's flat patch the LED bars leave IC = 0.007 on a vein-free render (measured, see the
  tests), the floor of that estimator.
- IC = |Iv - Ib| / (Iv + Ib) (0 when no light reaches the camera). Its standard error: with the
  render's independent passes (`BandImage.passes`), the spread of the IC computed per pass over
  sqrt(passes) (`pass_contrast_se`), which holds when the pixels of a pass are correlated (with the
  kernel estimator they share its tables) and keeps the twin's correlation with the image; else by
  first-order propagation, se = 2 sqrt((Ib se_v)^2 + (Iv se_b)^2) / (Iv + Ib)^2, from the per-pixel
  standard errors taken as independent.
- SNR = (Ib - Iv) / sigma in photo-electrons of one exposure, with Ib, Iv as above on the noise-free
  electrons (clipped at the full well) and sigma the EMVA 1288 temporal noise of one background
  pixel: sigma^2 = Ib + mu_dark t + sigma_read^2 + sigma_q^2 / (K g)^2, sigma_q^2 = 1/12 DN^2
  (fixed-pattern noise left out).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from render.sensors import EmvaParameters
from render.sensors.emva import QUANTISATION_VARIANCE_DN2

__all__ = ["VeinContrast", "background_mask", "masked_mean", "vein_contrast", "pass_contrast_se", "temporal_noise_e", "ElectronSnr",
           "electron_snr", "CLEARANCE_RADII"]

#: Background pixels lie at least this many vein radii from the vein axis.
CLEARANCE_RADII = 3.0


@dataclass(frozen=True)
class VeinContrast:
    """IC and its standard error, with the vein and background means (image units) and theirs."""

    ic: float
    ic_se: float
    vein_mean: float
    vein_se: float
    background_mean: float
    background_se: float


@dataclass(frozen=True)
class ElectronSnr:
    """SNR = (Ib − Iv)/σ with Ib, Iv in photo-electrons and σ the temporal noise (e⁻)."""

    snr: float
    background_e: float
    vein_e: float
    noise_e: float


def _check_masks(vein_mask: np.ndarray, roi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    vein, roi = np.asarray(vein_mask), np.asarray(roi)
    if vein.dtype != bool or roi.dtype != bool or vein.shape != roi.shape or vein.ndim != 2:
        raise ValueError(f"vein_mask/roi: must be boolean images of one shape, got {vein.dtype} {vein.shape} "
                         f"and {roi.dtype} {roi.shape}")
    if not (vein & roi).any():
        raise ValueError("vein_mask: no vein pixel inside the roi; the camera does not see the vein")
    return vein & roi, roi


def background_mask(vein_mask: np.ndarray, roi: np.ndarray, radius_px: float,
                    clearance_radii: float = CLEARANCE_RADII) -> np.ndarray:
    """Skin pixels at least `clearance_radii` vein radii (`radius_px` each) from the vein axis."""
    vein, roi = _check_masks(vein_mask, roi)
    if not radius_px > 0 or not clearance_radii >= 1:
        raise ValueError(f"radius_px/clearance_radii: must be > 0 px and >= 1, got {radius_px}, {clearance_radii}")
    from_edge = ndimage.distance_transform_edt(~vein)
    background = roi & (from_edge >= (clearance_radii - 1) * radius_px)
    if not background.any():
        raise ValueError(f"clearance_radii: no skin pixel lies {clearance_radii:g} vein radii from the vein; "
                         "widen the field of view")
    return background


def masked_mean(image: np.ndarray, stderr: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    """Mean of `image` over `mask` (Iv over V, Ib over B or over V of a twin) and its standard error
    from the per-pixel `stderr`."""
    mask = np.asarray(mask, bool)
    if not mask.any():
        raise ValueError("mask: no pixel to average")
    values, errors = np.asarray(image, float)[mask], np.asarray(stderr, float)[mask]
    return float(values.mean()), float(math.sqrt(np.sum(errors**2)) / values.size)


def vein_contrast(vein: tuple[float, float], background: tuple[float, float]) -> VeinContrast:
    """IC = |Iv - Ib|/(Iv + Ib) and its standard error from (Iv, se_v) and (Ib, se_b)."""
    (iv, sv), (ib, sb) = vein, background
    if iv < 0 or ib < 0:
        raise ValueError(f"vein/background: the means must be >= 0 to form a contrast, got {iv:g}, {ib:g}")
    total = iv + ib
    if total == 0:  # no light reaches the camera: nothing to see
        return VeinContrast(0.0, 0.0, iv, sv, ib, sb)
    ic = abs(iv - ib) / total
    se = 2 * math.hypot(ib * sv, iv * sb) / total**2
    return VeinContrast(ic, se, iv, sv, ib, sb)


def temporal_noise_e(signal_e: float, emva: EmvaParameters, exposure_s: float, gain: float) -> float:
    """EMVA 1288 temporal noise (e⁻) of one pixel holding `signal_e` photo-electrons."""
    quantisation_e2 = QUANTISATION_VARIANCE_DN2 / (emva.system_gain_dn_per_e * gain) ** 2
    return math.sqrt(max(signal_e, 0.0) + emva.dark_current_at() * exposure_s + emva.read_noise_e**2
                     + quantisation_e2)


def electron_snr(vein_e: float, background_e: float, emva: EmvaParameters, exposure_s: float,
                 gain: float) -> ElectronSnr:
    """(Ib - Iv)/sigma from the vein and background levels in photo-electrons (already clipped at
    the full well)."""
    sigma = temporal_noise_e(background_e, emva, exposure_s, gain)
    return ElectronSnr((background_e - vein_e) / sigma, background_e, vein_e, sigma)


def pass_contrast_se(vein_passes: np.ndarray | None, vein_mask: np.ndarray, reference_passes: np.ndarray | None,
                     reference_mask: np.ndarray) -> float:
    """Standard error of IC from n independent passes (n, H, W) of the image (averaged over
    `vein_mask`) and of the reference image (over `reference_mask`; the same array for the
    background reference): std over passes of the per-pass IC / sqrt(n). NaN without passes."""
    if vein_passes is None or reference_passes is None:
        return float("nan")
    if len(vein_passes) != len(reference_passes) or len(vein_passes) < 2:
        raise ValueError(f"passes: need >= 2 paired passes, got {len(vein_passes)} and {len(reference_passes)}")
    iv = np.asarray(vein_passes, float)[:, vein_mask].mean(axis=1)
    ib = np.asarray(reference_passes, float)[:, reference_mask].mean(axis=1)
    total = iv + ib
    ic = np.divide(np.abs(iv - ib), total, out=np.zeros_like(total), where=total > 0)
    return float(ic.std(ddof=1) / math.sqrt(len(ic)))

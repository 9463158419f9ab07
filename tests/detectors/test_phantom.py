"""The test phantom itself follows its physics: Beer-Lambert contrast, depth blur, exact truth."""
from __future__ import annotations

import cv2
import numpy as np
import pytest


def _clean(phantom, **kw):
    """No noise (a huge full well, no read noise), flat illumination, 16-bit output."""
    base = dict(full_well_e=1e12, read_noise_e=0.0, bits=16, illumination_falloff=0.0, illumination_tilt=0.0, background=False)
    return phantom.render_phantom(seed=5, **{**base, **kw})


def test_vein_axis_contrast_is_beer_lambert_along_the_chord(phantom):
    frame = _clean(phantom, psf_per_depth=1e-3, n_veins=1)  # (almost) no diffusion blur
    vein = frame.veins[0]
    x, y = vein.centreline_px[len(vein.centreline_px) // 2]
    axis = frame.image[int(round(y)) - 1 : int(round(y)) + 2, int(round(x))].min()
    skin = np.median(frame.image[~frame.truth])
    expected = np.exp(-phantom.BLOOD_CONTRAST_MM * 2 * vein.radius_mm)  # chord 2r through the axis
    assert axis / skin == pytest.approx(expected, rel=0.01)


def test_deeper_veins_are_fainter_and_wider(phantom):
    shallow = _clean(phantom, n_veins=1, depth_mm=(1.0, 1.0))
    deep = _clean(phantom, n_veins=1, depth_mm=(3.0, 3.0))
    contrast = [1 - f.image.min() / np.median(f.image) for f in (shallow, deep)]
    darkened = [(f.image < 0.99 * np.median(f.image)).sum() for f in (shallow, deep)]
    assert contrast[1] < 0.8 * contrast[0]
    assert darkened[1] > darkened[0]


def test_truth_is_the_tube_footprint(phantom):
    frame = _clean(phantom, n_veins=1)
    vein = frame.veins[0]  # runs along x
    x = frame.image.shape[1] // 4
    y_axis = float(np.interp(x, vein.centreline_px[:, 0], vein.centreline_px[:, 1]))
    column = frame.truth[:, x]
    top = bottom = int(round(y_axis))
    while column[top - 1]:
        top -= 1
    while column[bottom + 1]:
        bottom += 1
    slope = float(np.interp(x, vein.centreline_px[:, 0], np.gradient(vein.centreline_px[:, 1], vein.centreline_px[:, 0])))
    expected_px = 2 * vein.radius_mm / frame.pixel_mm * np.sqrt(1 + slope**2)  # vertical cut through a tilted tube
    assert bottom - top + 1 == pytest.approx(expected_px, abs=1.5)
    assert (top + bottom) / 2 == pytest.approx(y_axis, abs=1.0)


def test_sensor_noise_is_shot_plus_read_noise(phantom):
    frame = phantom.render_phantom(seed=11, full_well_e=20000.0, read_noise_e=20.0)
    far = cv2.distanceTransform((~frame.truth).astype(np.uint8), cv2.DIST_L2, 5) > 40
    far &= cv2.erode(frame.skin.astype(np.uint8), np.ones((41, 41), np.uint8)) > 0
    smooth = cv2.GaussianBlur(frame.image, (0, 0), 6.0)
    signal = smooth[far]
    residual = (frame.image - smooth)[far] / signal
    expected = np.sqrt(1 / (20000.0 * signal) + (20.0 / (20000.0 * signal)) ** 2)
    assert far.sum() > 5000
    assert residual.std() == pytest.approx(np.sqrt(np.mean(expected**2)), rel=0.1)
    assert np.array_equal(frame.image, phantom.render_phantom(seed=11).image)  # seeded

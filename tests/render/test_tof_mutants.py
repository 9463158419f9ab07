"""The AMCW TOF model's definitions checked from their stated laws (issue 16): the beam's half
angle, the SR4000 register law both ways, the confidence mapping and the input checks. The tests in
test_tof.py build their reference radiance with the preset's own `cos_exponent`, so a wrong exponent
passed them.
"""
import math

import numpy as np
import pytest
from pydantic import ValidationError

from render.sensors import load_sensor


@pytest.fixture(scope="module")
def tof():
    return load_sensor("sr4000")


@pytest.mark.parametrize("half_angle", [0.5, 10.0, 35.0, 60.0, 89.0])
def test_the_beam_falls_to_half_its_intensity_at_the_half_angle(tof, half_angle):
    """I(θ) = I0 cos^m θ with I(half angle) = I0/2 (guards m = ln ½ / ln cos θ½)."""
    illumination = type(tof.illumination)(spectrum=tof.illumination.spectrum, radiant_intensity_w_sr=1.0,
                                          half_angle_deg=half_angle)
    m = illumination.cos_exponent
    assert math.cos(math.radians(half_angle)) ** m == pytest.approx(0.5, rel=1e-12)


def test_nearest_register_inverts_the_integration_time_law(tof):
    """T = 0.300 ms + N·0.100 ms (SR4000 driver docs): the nearest register of T(N) is N, and of a
    time 0.04 ms past T(N) still N."""
    for register in (0, 1, 30, 82, 255):
        t = 0.300e-3 + register * 0.100e-3
        assert tof.integration_time_s(register) == pytest.approx(t, rel=1e-12)
        assert tof.nearest_integration_register(t) == register
        assert tof.nearest_integration_register(t + 0.04e-3) == register


def test_confidence_is_one_half_where_the_depth_noise_equals_its_scale(tof):
    """confidence = 1/(1 + (σ/σc)²): 1 for a noiseless pixel, ½ at σ = σc, → 0 for a noisy one;
    checked against the frame's own σ estimate over a range of brightness."""
    shape = (tof.camera.height, tof.camera.width)
    radiance = np.geomspace(1e-7, 1.5, shape[1])[None, :].repeat(shape[0], 0)
    phase = 2 * math.pi * tof.modulation_frequency_hz / 2.99792458e11 * 2000.0
    frame = tof.measure(radiance, radiance * math.cos(phase), radiance * math.sin(phase), [850.0], 30,
                        np.random.default_rng(3))
    ok = ~frame.saturated & (frame.amplitude_dn > 0)
    ratio = frame.depth_sigma_mm[ok] / tof.confidence_sigma_mm
    assert ratio.min() < 0.5 and ratio.max() > 2  # the range spans both sides of σc
    np.testing.assert_allclose(frame.confidence[ok], 1 / (1 + ratio**2), rtol=1e-12)
    assert np.all(frame.confidence[~ok] == 0)


def test_the_camera_is_frozen_and_mismatched_phasor_maps_are_refused(tof):
    """A validated camera cannot be changed in place (its modulation is checked against the allowed
    list only at construction); re or im of another shape than dc is refused on its own."""
    with pytest.raises(ValidationError):
        tof.modulation_frequency_mhz = 25.0
    shape = (tof.camera.height, tof.camera.width)
    dc = np.full(shape, 0.01)
    other = (shape[0] - 1, shape[1])
    for re, im in ((np.zeros(other), np.zeros(shape)), (np.zeros(shape), np.zeros(other))):
        with pytest.raises(ValueError, match="dc, re and im"):
            tof.measure(dc, re, im, [850.0], 30, np.random.default_rng(0))


def test_the_pixel_must_cover_every_integration_time_of_the_registers(tof):
    """Registers 0..255 give 0.3..25.8 ms: an EMVA exposure range that starts later or ends earlier is
    refused, one that matches exactly is accepted (guards both bounds and their 1e-9 slack)."""
    data = tof.model_dump()
    shortest, longest = 0.300e-3, 0.300e-3 + 255 * 0.100e-3
    exact = {**data, "emva": {**data["emva"], "exposure_min_s": shortest, "exposure_max_s": longest}}
    type(tof).model_validate(exact)
    for change in ({"exposure_min_s": shortest * 1.01}, {"exposure_max_s": longest * 0.99}):
        bad = {**data, "emva": {**data["emva"], "exposure_min_s": shortest, "exposure_max_s": longest, **change}}
        with pytest.raises(ValueError, match=r"emva: exposure_min_s..exposure_max_s must cover"):
            type(tof).model_validate(bad)


def test_a_histogram_and_edges_that_do_not_match_name_both_counts(tof):
    """The message says how many edges the bins need (bins + 1)."""
    from render.sensors import phasors_from_transient

    for hist in (np.ones(3), np.ones((5, 3))):  # one histogram, or one per pixel (..., bins)
        with pytest.raises(ValueError, match=r"bin_edges_mm must be 4 increasing path lengths \(mm\) for 3 bins"):
            phasors_from_transient(hist, np.array([1.0, 2.0]), tof.modulation_frequency_hz)


def flat(tof, radiance, distance_mm=1000.0):
    shape = (tof.camera.height, tof.camera.width)
    dc = np.full(shape, radiance)
    phase = 2 * math.pi * tof.modulation_frequency_hz / 2.99792458e11 * 2 * distance_mm
    return dc, dc * math.cos(phase), dc * math.sin(phase)


def test_the_depth_noise_estimate_holds_where_read_noise_dominates(tof):
    """A dim wall (read variance 2K²σ_d² ≈ 650 DN² against ≈ 440 DN² of shot noise per tap pair):
    the per-pixel σ estimate still predicts the scatter of the measured depth about the truth
    (test_tof.py checks it on bright walls, where the read term hardly counts)."""
    frame = tof.measure(*flat(tof, 3e-3), [850.0], 30, np.random.default_rng(21))
    block = np.s_[30:114, 40:136]
    z = (frame.distance_mm[block] - 1000.0) / frame.depth_sigma_mm[block]
    assert abs(z.mean()) < 4 / math.sqrt(z.size)
    assert z.std() == pytest.approx(1.0, abs=0.04)


def test_without_cos4_falloff_a_flat_wall_gives_the_same_amplitude_in_the_corner(tof):
    """cos⁴ falloff off: every pixel of a uniform wall collects alike; on: the corner amplitude is
    cos⁴ of its ray's angle times the centre's."""
    from render.sensors import pixel_rays

    off = type(tof).model_validate({**tof.model_dump(), "optics": {**tof.optics.model_dump(), "cos4_falloff": False}})
    dc, re, im = flat(tof, 0.05)
    corner, centre = np.s_[:12, :12], np.s_[66:78, 82:94]
    frames = {name: cam.measure(dc, re, im, [850.0], 30, np.random.default_rng(22)) for name, cam in
              (("off", off), ("on", tof))}
    for name, expected in (("off", 1.0), ("on", float(np.mean(pixel_rays(tof.camera)[corner][..., 2] ** 4)))):
        a = frames[name].amplitude_dn
        ratio = a[corner].mean() / a[centre].mean()
        se = ratio * math.hypot(a[corner].std() / a[corner].mean(), a[centre].std() / a[centre].mean()) / 12
        assert ratio == pytest.approx(expected, abs=4 * se + 0.01 * expected)
    assert not frames["off"].saturated.any()
    assert np.all(frames["off"].confidence > 0)


def test_negative_dc_is_refused(tof):
    """dc is a sum of radiance weights: any negative value is refused."""
    dc, re, im = flat(tof, 0.01)
    dc = dc.copy()
    dc[3, 4] = -1e-3
    with pytest.raises(ValueError, match="dc must be >= 0"):
        tof.measure(dc, re * 0, im * 0, [850.0], 30, np.random.default_rng(0))


def test_the_modulation_frequency_in_hz_is_exactly_the_mhz_setting(tof):
    """30 MHz is 3e7 Hz, and d_max = c/(2f) = 4996.54 mm (SR4000 manual: 5.0 m)."""
    assert tof.modulation_frequency_hz == 30e6
    assert tof.unambiguous_range_mm == pytest.approx(2.99792458e11 / 6e7, rel=1e-15)

"""AMCW TOF (SR4000 preset): unbiased depth, noise law, flying pixels, subsurface bias, encodings."""
import math

import numpy as np
import pytest

from render.sensors import (
    decode_distance_mm,
    integration_time_s,
    load_sensor,
    phasor_depth_mm,
    phasors_from_transient,
    pixel_rays,
    unambiguous_range_mm,
)
from render.sensors.quadrature import band_weights

C_MM_S = 2.99792458e11
ALBEDO = 0.9  # a white diffuse wall
BAND = [850.0]


@pytest.fixture(scope="module")
def tof():
    return load_sensor("sr4000")


def wavenumber(tof):
    return 2 * math.pi * tof.modulation_frequency_hz / C_MM_S  # rad per mm of optical path


def single_return(tof, path_mm, radiance):
    """(dc, re, im) of one return at optical path length `path_mm` (scalars or H×W arrays)."""
    shape = (tof.camera.height, tof.camera.width)
    dc = np.broadcast_to(np.asarray(radiance, float), shape)
    phase = wavenumber(tof) * np.broadcast_to(np.asarray(path_mm, float), shape)
    return dc, dc * np.cos(phase), dc * np.sin(phase)


def lambertian_radiance(tof, distance_mm, cos_angle=1.0):
    """Radiance of a white wall lit by the camera's co-located LED: ρ I cos^m θ cos θ / (π d²)."""
    ill = tof.illumination
    irradiance = ill.radiant_intensity_w_sr * cos_angle ** (ill.cos_exponent + 1) / (distance_mm / 1000.0) ** 2
    return ALBEDO * irradiance / math.pi


def analytic_sigma_mm(tof, radiance, register):
    """Shot + read + dark + quantisation noise of the 4-tap phase estimate on the optical axis."""
    e, t = tof.emva, tof.integration_time_s(register)
    w = band_weights(np.array(BAND), tof.illumination.spectrum, tof.filter, e.qe)[0]
    q = w * tof.optics.throughput_m2_sr() * t * radiance  # electrons, sum of a tap pair
    variance = q + 2 * e.dark_current_at() * t + 2 * e.read_noise_e**2 + 2 / 12 / e.system_gain_dn_per_e**2
    return tof.unambiguous_range_mm / (2 * math.pi) * math.sqrt(variance) / (tof.demodulation_contrast * q)


def test_integration_time_law_and_unambiguous_ranges():
    assert integration_time_s(0) == pytest.approx(0.300e-3)
    assert integration_time_s(82) == pytest.approx(8.5e-3)
    with pytest.raises(ValueError, match="integration_register"):
        integration_time_s(256)
    published_m = {30: 5.0, 15: 10.0, 10: 15.0, 60: 2.5, 29: 5.17, 31: 4.84, 14.5: 10.34, 15.5: 9.68}
    for mhz, d_max in published_m.items():
        assert unambiguous_range_mm(mhz * 1e6) == pytest.approx(d_max * 1000.0, rel=0.005)


def test_flat_white_target_at_1m_is_unbiased_within_noise(tof):
    dc, re, im = single_return(tof, 2000.0, lambertian_radiance(tof, 1000.0))
    frame = tof.measure(dc, re, im, BAND, 30, np.random.default_rng(11))
    d = frame.distance_mm
    assert not frame.saturated.any()
    assert abs(d.mean() - 1000.0) < 2 * d.std() / math.sqrt(d.size)
    centre = d[62:76, 81:95]
    assert centre.std() == pytest.approx(analytic_sigma_mm(tof, dc[0, 0], 30), rel=0.1)
    # the per-pixel noise estimate is calibrated: normalised residuals have unit spread
    assert np.std((d - 1000.0) / frame.depth_sigma_mm) == pytest.approx(1.0, rel=0.05)


def test_plane_at_1m_gives_z_1000_everywhere_through_the_distorted_rays(tof):
    cos_angle = pixel_rays(tof.camera)[..., 2]
    radial = 1000.0 / cos_angle
    dc, re, im = single_return(tof, 2 * radial, lambertian_radiance(tof, radial, cos_angle))
    frame = tof.measure(dc, re, im, BAND, 30, np.random.default_rng(12))
    z = frame.xyz_mm[..., 2]
    sigma_z = frame.depth_sigma_mm * cos_angle
    for block in (np.s_[:, :], np.s_[:12, :12], np.s_[-12:, -12:], np.s_[:12, -12:]):
        assert abs(z[block].mean() - 1000.0) < 3 * z[block].std() / math.sqrt(z[block].size)
    assert np.std((z - 1000.0) / sigma_z) == pytest.approx(1.0, rel=0.05)
    # lateral coordinates follow the rays: the corner pixel sees x/z = its undistorted normalised coordinate
    corner = frame.xyz_mm[0, 0]
    assert corner[0] / corner[2] == pytest.approx(pixel_rays(tof.camera)[0, 0, 0] / cos_angle[0, 0], rel=1e-9)


def test_mixed_pixel_returns_an_intermediate_flying_depth(tof):
    near, far = 900.0, 2400.0
    h, w = tof.camera.height, tof.camera.width
    fraction = np.zeros((h, w))
    fraction[:, : w // 2] = 1.0  # left half sees the near surface
    fraction[:, w // 2] = 0.5  # one column straddles the edge
    radiance = lambertian_radiance(tof, 1000.0)  # same radiance for both surfaces
    k = wavenumber(tof)
    dc = np.full((h, w), radiance)
    re = radiance * (fraction * np.cos(2 * k * near) + (1 - fraction) * np.cos(2 * k * far))
    im = radiance * (fraction * np.sin(2 * k * near) + (1 - fraction) * np.sin(2 * k * far))
    frame = tof.measure(dc, re, im, BAND, 30, np.random.default_rng(13))
    edge = frame.distance_mm[20:-20, w // 2]
    assert near + 100 < edge.mean() < far - 100
    assert edge.mean() == pytest.approx(0.5 * (near + far), abs=3 * edge.std() / math.sqrt(edge.size))
    # the two phasors partly cancel: amplitude drops by cos(Δφ/2)
    side = frame.amplitude_dn[20:-20, w // 2 - 3]
    expected = math.cos(k * (far - near))
    assert edge.size and frame.amplitude_dn[20:-20, w // 2].mean() / side.mean() == pytest.approx(expected, rel=0.03)


@pytest.mark.parametrize("mean_excess_mm", [5.0, 20.0])
def test_subsurface_path_tail_biases_depth_by_the_analytic_phase(tof, mean_excess_mm):
    # exponential excess path p(L) ∝ exp(−(L − L0)/ℓ): phasor e^{ikL0}/(1 − ikℓ) → bias atan(kℓ)/(2k)
    edges = np.arange(2000.0, 2000.0 + 25 * mean_excess_mm, 0.5)
    centres = 0.5 * (edges[1:] + edges[:-1])
    hist = np.exp(-(centres - 2000.0) / mean_excess_mm)
    dc, re, im = phasors_from_transient(hist, edges, tof.modulation_frequency_hz)
    k = wavenumber(tof)
    bias = phasor_depth_mm(re, im, tof.modulation_frequency_hz) - 1000.0
    assert bias == pytest.approx(math.atan(k * mean_excess_mm) / (2 * k), rel=2e-3)
    assert bias > 0.45 * mean_excess_mm  # about half the mean excess path: depth reads too far


def test_transient_bins_are_integrated_exactly(tof):
    fine_edges = np.linspace(1800.0, 2600.0, 8001)
    coarse_edges = np.array([1800.0, 2600.0])
    fine = phasors_from_transient(np.full(8000, 1.0 / 8000), fine_edges, tof.modulation_frequency_hz)
    coarse = phasors_from_transient(np.array([1.0]), coarse_edges, tof.modulation_frequency_hz)
    assert np.allclose(fine, coarse, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="bin_edges_mm"):
        phasors_from_transient(np.ones(3), np.array([1.0, 2.0]), tof.modulation_frequency_hz)


def test_phase_wraps_at_the_unambiguous_range_and_distance_encoding_round_trips(tof):
    d_max = tof.unambiguous_range_mm
    dc, re, im = single_return(tof, 2 * (d_max + 300.0), lambertian_radiance(tof, d_max + 300.0))
    frame = tof.measure(dc, re, im, BAND, 200, np.random.default_rng(14))
    assert np.median(frame.distance_mm) == pytest.approx(300.0, abs=10.0)
    decoded = decode_distance_mm(frame.distance_u16, tof.modulation_frequency_hz)
    assert np.max(np.abs(decoded - frame.distance_mm)) <= 0.5 * d_max / 0xFFFF + 1e-9


def test_distances_past_half_the_unambiguous_range_decode_to_themselves(tof):
    """d = c φ/(4π f) with φ wrapped to [0, 2π): a return from any distance in [0, d_max) decodes to
    that distance, the far half of the range included (a wrap modulo π would fold d past d_max/2
    onto d − d_max/2); and a white wall at 0.6 d_max measured through the 4 taps reads its distance
    within 3 standard errors of the frame median (the noise law's σ per pixel)."""
    d_max = tof.unambiguous_range_mm
    distance_mm = np.linspace(0.0, 0.999 * d_max, 1001)
    phase = wavenumber(tof) * 2 * distance_mm
    np.testing.assert_allclose(phasor_depth_mm(np.cos(phase), np.sin(phase), tof.modulation_frequency_hz),
                               distance_mm, rtol=0, atol=1e-6 * d_max)
    far_mm = 0.6 * d_max
    radiance = lambertian_radiance(tof, far_mm)
    frame = tof.measure(*single_return(tof, 2 * far_mm, radiance), BAND, 200, np.random.default_rng(17))
    centre = frame.distance_mm[52:86, 68:108]
    sigma_mm = analytic_sigma_mm(tof, radiance, 200)
    assert abs(np.median(centre) - far_mm) < 3 * 1.2533 * sigma_mm / math.sqrt(centre.size)


def test_close_bright_target_saturates_with_zero_confidence(tof):
    dc, re, im = single_return(tof, 400.0, lambertian_radiance(tof, 200.0))
    frame = tof.measure(dc, re, im, BAND, 255, np.random.default_rng(15))
    assert frame.saturated[60:80, 80:100].all()
    assert np.all(frame.confidence[frame.saturated] == 0) and np.all(frame.confidence_u16[frame.saturated] == 0)


def test_published_sr4000_repeatability_at_1p3m(tof):
    # Chiabrando et al.: σ ≈ 4.0 mm per pixel on a white wall at ≈ 1.3 m with IT = 8.5 ms (N = 82);
    # the preset's radiant intensity is calibrated to it, so this guards the whole noise chain.
    dc, re, im = single_return(tof, 2600.0, lambertian_radiance(tof, 1300.0))
    frame = tof.measure(dc, re, im, BAND, 82, np.random.default_rng(16))
    assert frame.distance_mm[52:86, 68:108].std() == pytest.approx(4.0, rel=0.1)


def test_tof_rejects_bad_input(tof):
    dc, re, im = single_return(tof, 2000.0, 0.01)
    with pytest.raises(ValueError, match="re² \\+ im² <= dc²"):
        tof.measure(dc, 2 * re + 0.02, im, BAND, 30, np.random.default_rng(0))
    with pytest.raises(ValueError, match="dc, re and im"):
        tof.measure(dc[:10], re[:10], im[:10], BAND, 30, np.random.default_rng(0))
    with pytest.raises(ValueError, match="modulation_frequency_mhz"):
        type(tof).model_validate({**tof.model_dump(), "modulation_frequency_mhz": 25.0})
    with pytest.raises(ValueError, match="demodulation_contrast"):
        type(tof).model_validate({**tof.model_dump(), "demodulation_contrast": 1.5})

"""EMVA 1288 edges that the statistical tests did not see (mutants that survived
`python -m benchmark.mutation` on render/sensors/emva.py, results/mutation.md): the exposure range
is inclusive up to a 1e-9 relative slack for exposures computed in floating point; the pattern
seed stays below 2^63 − 1 so that a stereo pair's right camera (seed + 1) is a valid int64 seed;
saturation starts at exactly the full-well count (a Poisson reference) or at the ADC's top code;
PRNU is a gain of mean 1 and relative spread `prnu_fraction`.
"""
import math

import numpy as np
import pytest

from render.sensors import EmvaParameters, load_sensor


@pytest.fixture(scope="module")
def emva() -> EmvaParameters:
    return load_sensor("goldeye_p032").emva


def test_exposure_limits_are_inclusive_within_the_floating_point_slack(emva):
    """Exposures 5e-10 (relative) outside [min, max] pass, 5e-9 outside are refused."""
    lo, hi, gain = emva.exposure_min_s, emva.exposure_max_s, emva.gain_min
    emva.check_exposure(lo * (1 - 5e-10), gain)
    emva.check_exposure(hi * (1 + 5e-10), gain)
    for exposure in (lo * (1 - 5e-9), hi * (1 + 5e-9)):
        with pytest.raises(ValueError, match=r"exposure_s must lie in"):
            emva.check_exposure(exposure, gain)


def test_pattern_seed_leaves_room_for_the_right_camera(emva):
    """2^63 − 2 is the largest seed (the right camera uses seed + 1 = 2^63 − 1, numpy's int64 max)."""
    base = emva.model_dump()
    assert EmvaParameters(**{**base, "pattern_seed": 2**63 - 2}).pattern_seed == 2**63 - 2
    with pytest.raises(ValueError, match="pattern_seed"):
        EmvaParameters(**{**base, "pattern_seed": 2**63 - 1})


def test_offset_must_stay_below_the_largest_digital_number_and_equal_ranges_are_allowed(emva):
    """offset_dn = 2^bits − 1 leaves no signal range and is refused (2^bits − 2 is allowed); a
    fixed exposure or gain (min = max) is a valid range."""
    base = emva.model_dump()
    top = (1 << emva.bit_depth) - 1
    assert EmvaParameters(**{**base, "offset_dn": top - 1}).offset_dn == top - 1
    with pytest.raises(ValueError, match="offset_dn: must be < 2"):
        EmvaParameters(**{**base, "offset_dn": top})
    fixed = EmvaParameters(**{**base, "exposure_max_s": emva.exposure_min_s, "gain_max": emva.gain_min})
    fixed.check_exposure(emva.exposure_min_s, emva.gain_min)


def _sensor(**update) -> EmvaParameters:
    """A test sensor: K = 1 DN/e⁻, 12 bits, no offset, no noise sources but shot noise (and `update`)."""
    base = load_sensor("goldeye_p032").emva.model_dump()
    base.update({"system_gain_dn_per_e": 1.0, "bit_depth": 12, "offset_dn": 0.0, "read_noise_e": 0.0,
                 "dsnu_e": 0.0, "prnu_fraction": 0.0, "dark_current_e_per_s": 0.0, "full_well_e": 1e4,
                 "gain_min": 1.0, "gain_max": 1.0})
    base.update(update)
    return EmvaParameters(**base)


def _frame(emva: EmvaParameters, electrons: float, shape=(256, 256), seed: int = 3):
    from render.sensors.emva import digitise

    return digitise(np.full(shape, electrons), emva, emva.exposure_min_s, 1.0, np.random.default_rng(seed))


def test_full_well_is_reached_at_exactly_the_full_well_count():
    """Full well 10 e⁻, mean 10 e⁻: a pixel is saturated when its Poisson count is ≥ 10, which
    happens with probability P(N ≥ 10 | 10) = 0.5421 (not P(N > 10) = 0.4170); 65536 pixels give
    a standard error of 0.002."""
    _, saturated = _frame(_sensor(full_well_e=10.0), 10.0)
    p_at_least = 1 - sum(math.exp(-10) * 10**k / math.factorial(k) for k in range(10))
    assert saturated.mean() == pytest.approx(p_at_least, abs=4 * math.sqrt(p_at_least * (1 - p_at_least) / saturated.size))


def test_a_pixel_at_the_largest_digital_number_is_saturated_below_full_well():
    """K = 1 DN/e⁻, 12 bits: 5000 e⁻ (half the full well) read out at 4095 DN, the ADC's top, and
    every such pixel is flagged."""
    dn, saturated = _frame(_sensor(), 5000.0)
    assert (dn == 4095).all() and saturated.all()


def test_prnu_is_a_gain_spread_of_prnu_fraction_about_one():
    """PRNU 0.2 at 2e5 e⁻ (shot noise 0.2 %): the frame's spatial mean is the signal within 0.5 % and
    its relative spatial spread is 0.2 within 3 % (EMVA 1288: the gain of each pixel is 1 + PRNU·z)."""
    emva = _sensor(prnu_fraction=0.2, full_well_e=1e7, bit_depth=16, system_gain_dn_per_e=0.05)
    dn, _ = _frame(emva, 2e5)
    signal = dn / (emva.system_gain_dn_per_e * 2e5)
    assert signal.mean() == pytest.approx(1.0, abs=0.005)
    assert signal.std() == pytest.approx(0.2, rel=0.03)


def test_quantisation_variance_is_that_of_rounding_a_uniform_signal():
    """EMVA 1288's σ_q² = 1/12 DN²: the variance of x − round(x) for x spread over many codes."""
    from render.sensors.emva import QUANTISATION_VARIANCE_DN2

    x = np.random.default_rng(5).uniform(0.0, 1000.0, 1_000_000)
    assert QUANTISATION_VARIANCE_DN2 == pytest.approx(np.var(x - np.rint(x)), rel=0.01)


def test_parameters_are_frozen_and_bad_electron_counts_are_refused(emva):
    """A sensor's parameters cannot change after validation (the fixed patterns and every cached
    render key depend on them); a NaN or a negative mean electron count is refused on its own."""
    from pydantic import ValidationError
    from render.sensors.emva import digitise

    with pytest.raises(ValidationError):
        emva.read_noise_e = 1.0
    rng = np.random.default_rng(0)
    for bad in (np.array([[1.0, np.nan]]), np.array([[1.0, -1.0]])):
        with pytest.raises(ValueError, match="electrons_mean must be finite and >= 0"):
            digitise(bad, emva, emva.exposure_min_s, emva.gain_min, rng)


def test_dark_pixels_clip_at_zero_and_extreme_prnu_keeps_gains_non_negative():
    """With offset 0 and read noise 5 e⁻, a dark frame's negative readings clip to 0 DN (never wrap
    round the unsigned range, never start at 1): about half the pixels read 0. PRNU 0.45 (the
    largest allowed) gives some pixels a gain below 0 before clipping; the frame is still valid."""
    dn, _ = _frame(_sensor(read_noise_e=5.0), 0.0)
    assert dn.min() == 0 and dn.max() < 100
    assert abs((dn == 0).mean() - 0.54) < 0.02  # P(5 e⁻ · z < 0.5 DN) = Φ(0.1) = 0.54
    dn, _ = _frame(_sensor(prnu_fraction=0.45), 1000.0)
    assert dn.min() == 0 and dn.max() < 4095

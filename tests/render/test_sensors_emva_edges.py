"""EMVA 1288 parameter edges that the statistical tests cannot see (mutants that survived
`python -m benchmark.mutation` on render/sensors/emva.py, results/mutation.md): the exposure range
is inclusive up to a 1e-9 relative slack for exposures computed in floating point, and the pattern
seed stays below 2^63 − 1 so that a stereo pair's right camera (seed + 1) is a valid int64 seed.
"""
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

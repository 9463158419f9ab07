"""Bootstrap intervals: coverage of a known mean, width, determinism, undefined values; the paired
interval of a difference (known answers, t-interval, coverage); bin labels and their order."""
import math

import numpy as np
import pytest
from scipy import stats

from benchmark.stats import (
    Interval,
    bin_label,
    bootstrap_ci,
    bootstrap_indices,
    interval_excludes_zero,
    label_sort_key,
    paired_difference,
    summarise,
)


def test_ci_covers_true_mean_in_about_95_percent_of_seeded_trials():
    # 200 samples of n = 40 from N(0.7, 0.1): nominal coverage 0.95; the percentile bootstrap
    # under-covers slightly at this n. Binomial s.d. of the rate over 200 trials is ~0.015.
    rng = np.random.default_rng(12345)
    hits = 0
    for trial in range(200):
        ci = bootstrap_ci(rng.normal(0.7, 0.1, 40), seed=trial, n_resamples=1000)
        hits += ci.low <= 0.7 <= ci.high
    assert 0.88 <= hits / 200 <= 0.99


def test_ci_half_width_matches_normal_theory():
    # For n = 400 the interval half-width approaches 1.96 sigma / sqrt(n) = 0.0098.
    values = np.random.default_rng(7).normal(0.5, 0.1, 400)
    ci = bootstrap_ci(values, seed=0)
    expected = 1.96 * values.std(ddof=1) / math.sqrt(values.size)
    assert ci.half_width == pytest.approx(expected, rel=0.12)
    assert ci.value == pytest.approx(values.mean(), abs=1e-15)


def test_same_seed_same_interval_other_seed_differs():
    values = np.random.default_rng(3).uniform(size=25)
    assert bootstrap_ci(values, seed=1) == bootstrap_ci(values, seed=1)
    assert bootstrap_ci(values, seed=1) != bootstrap_ci(values, seed=2)


def test_nan_values_are_dropped_and_counted_out():
    ci = bootstrap_ci([0.2, math.nan, 0.4, 0.6], seed=0)
    assert ci.n == 3 and ci.value == pytest.approx(0.4, abs=1e-15)
    assert 0.2 <= ci.low <= ci.value <= ci.high <= 0.6


def test_too_few_values_give_undefined_bounds():
    empty = bootstrap_ci([math.nan], seed=0)
    assert empty.n == 0 and math.isnan(empty.value)
    single = bootstrap_ci([0.3], seed=0)
    assert single.n == 1 and single.value == 0.3 and math.isnan(single.half_width)


def test_interval_json_round_trip_keeps_nan_as_none():
    iv = Interval(0.5, math.nan, math.nan, 1)
    data = iv.to_dict()
    assert data == {"value": 0.5, "low": None, "high": None, "n": 1}
    back = Interval.from_dict(data)
    assert back.value == 0.5 and math.isnan(back.low) and back.n == 1


def test_summarise_treats_missing_keys_as_undefined():
    out = summarise([{"a": 1.0, "b": 0.0}, {"a": 0.0}], seed=0)
    assert out["a"].n == 2 and out["a"].value == 0.5
    assert out["b"].n == 1 and out["b"].value == 0.0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="confidence"):
        bootstrap_ci([1.0, 2.0], seed=0, confidence=1.5)
    with pytest.raises(ValueError, match="n_resamples"):
        bootstrap_ci([1.0, 2.0], seed=0, n_resamples=10)


def test_bin_label_half_open_bins():
    edges = (0.0, 18.5, 25.0, 30.0, math.inf)
    assert bin_label(18.5, edges, "bmi") == "[18.5, 25)"
    assert bin_label(18.49, edges, "bmi") == "[0, 18.5)"
    assert bin_label(42.0, edges, "bmi") == "[30, inf)"
    with pytest.raises(ValueError, match="bmi must be in"):
        bin_label(-1.0, edges, "bmi")


def test_constant_offset_on_every_image_differs():
    base = np.random.default_rng(5).uniform(0.3, 0.9, 50)
    indices = bootstrap_indices(base.size, seed=0)
    diff = paired_difference(base + 0.01, base, indices)
    # every resample's mean difference is exactly the offset (to rounding): a degenerate interval
    assert diff.value == pytest.approx(0.01, abs=1e-12)
    assert diff.low == pytest.approx(0.01, abs=1e-12) and diff.high == pytest.approx(0.01, abs=1e-12)
    assert interval_excludes_zero(diff) and diff.n == 50
    # while the unpaired intervals of the two methods overlap almost entirely
    assert bootstrap_ci(base + 0.01, seed=0).low < bootstrap_ci(base, seed=0).high


def test_shuffled_copy_of_the_same_scores_does_not_differ():
    base = np.random.default_rng(6).uniform(0.3, 0.9, 60)
    shuffled = np.random.default_rng(7).permutation(base)
    diff = paired_difference(base, shuffled, bootstrap_indices(base.size, seed=1))
    assert diff.value == pytest.approx(0.0, abs=1e-12)
    assert diff.low < 0.0 < diff.high and not interval_excludes_zero(diff)


def test_paired_interval_matches_the_t_interval_of_the_differences():
    # Correlated normal scores (shared per-image difficulty z): the paired interval follows the spread
    # of a - b (sd 0.02 * sqrt 2), not of a or b (sd ~0.1). Percentile-bootstrap half-width vs the
    # t-interval: ~3 % apart at n = 400 (bootstrap 2000 resamples: ~2 % MC error on the width).
    rng = np.random.default_rng(11)
    z = rng.normal(0.6, 0.1, 400)
    a, b = z + rng.normal(0.0, 0.02, 400), z - 0.004 + rng.normal(0.0, 0.02, 400)
    diff = paired_difference(a, b, bootstrap_indices(400, seed=3))
    d = a - b
    t_half = stats.t.ppf(0.975, d.size - 1) * d.std(ddof=1) / math.sqrt(d.size)
    assert diff.value == pytest.approx(d.mean(), abs=1e-15)
    assert diff.half_width == pytest.approx(t_half, rel=0.12)
    assert (diff.low + diff.high) / 2 == pytest.approx(d.mean(), abs=0.25 * t_half)


def test_paired_interval_covers_the_true_difference_in_about_95_percent_of_trials():
    # n = 40 pairs per trial, true mean difference 0.01; binomial s.d. of the rate over 200 trials ~0.015
    rng = np.random.default_rng(99)
    hits = 0
    for trial in range(200):
        z = rng.normal(0.6, 0.1, 40)
        a, b = z + 0.01 + rng.normal(0.0, 0.03, 40), z + rng.normal(0.0, 0.03, 40)
        diff = paired_difference(a, b, bootstrap_indices(40, seed=trial, n_resamples=1000))
        hits += diff.low <= 0.01 <= diff.high
    assert 0.88 <= hits / 200 <= 0.99


def test_paired_difference_drops_images_undefined_for_either_method():
    a = [0.5, math.nan, 0.7, 0.9]
    b = [0.4, 0.6, math.nan, 0.7]
    diff = paired_difference(a, b, bootstrap_indices(4, seed=0))
    assert diff.n == 2 and diff.value == pytest.approx(0.15, abs=1e-12)
    assert 0.1 - 1e-12 <= diff.low <= diff.high <= 0.2 + 1e-12
    one = paired_difference([0.5, math.nan], [0.4, 0.3], bootstrap_indices(2, seed=0))
    assert one.n == 1 and math.isnan(one.low) and not interval_excludes_zero(one)


def test_paired_difference_refuses_mismatched_inputs():
    with pytest.raises(ValueError, match="same length"):
        paired_difference([0.1, 0.2], [0.1], bootstrap_indices(2, seed=0))
    with pytest.raises(ValueError, match="indices must be an"):
        paired_difference([0.1, 0.2], [0.1, 0.3], bootstrap_indices(3, seed=0))
    with pytest.raises(ValueError, match="n_resamples"):
        bootstrap_indices(5, seed=0, n_resamples=10)


def test_labels_sort_by_value():
    assert sorted(["[10, inf)", "[2, 3)", "[0, 1)"], key=label_sort_key) == ["[0, 1)", "[2, 3)", "[10, inf)"]
    assert sorted(["VI", "II", "IV", "I"], key=label_sort_key) == ["I", "II", "IV", "VI"]
    assert sorted(["1050.0", "940.0", "other"], key=label_sort_key) == ["940.0", "1050.0", "other"]

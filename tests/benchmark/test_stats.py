"""Bootstrap intervals: coverage of a known mean, width, determinism, undefined values; bin labels."""
import math

import numpy as np
import pytest

from benchmark.stats import Interval, bin_label, bootstrap_ci, summarise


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

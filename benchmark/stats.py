"""Summaries of per-image (or per-vein) scores: the mean with a seeded bootstrap confidence interval,
the paired bootstrap interval of the mean difference of two methods scored on the same images, and
the bin labels used to stratify scores by a continuous covariate (depth, diameter, BMI)."""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats


@dataclass(frozen=True)
class Interval:
    """Mean of the defined values with a bootstrap confidence interval.

    ``value`` is the mean of the ``n`` defined (non-NaN) values; ``low``/``high`` bound the interval.
    With ``n == 0`` every field is NaN; with ``n == 1`` the interval is undefined (NaN bounds).
    """

    value: float
    low: float
    high: float
    n: int

    @property
    def half_width(self) -> float:
        """Half the interval's width, NaN when the interval is undefined."""
        return (self.high - self.low) / 2.0

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON-ready form: NaN becomes ``None``."""
        return {
            "value": _json_float(self.value),
            "low": _json_float(self.low),
            "high": _json_float(self.high),
            "n": self.n,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, float | int | None]) -> Interval:
        """Inverse of :meth:`to_dict` (``None`` becomes NaN)."""
        return cls(
            value=_from_json_float(data["value"]),
            low=_from_json_float(data["low"]),
            high=_from_json_float(data["high"]),
            n=int(data["n"]),
        )


def bootstrap_ci(
    values: Iterable[float],
    *,
    seed: int,
    n_resamples: int = 2000,
    confidence: float = 0.95,
) -> Interval:
    """Mean of ``values`` with a percentile-bootstrap interval (``scipy.stats.bootstrap``).

    NaN entries are undefined scores (e.g. AUC on an image without vein pixels) and are dropped
    before resampling; ``n`` counts the rest. Resampling draws from ``numpy.random.default_rng(seed)``.
    """
    if n_resamples < 100:
        raise ValueError(f"n_resamples must be >= 100, got {n_resamples}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    data = np.asarray(list(values), dtype=float)
    if data.ndim != 1:
        raise ValueError(f"values must be one-dimensional, got shape {data.shape}")
    data = data[~np.isnan(data)]
    if data.size == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    mean = float(data.mean())
    if data.size == 1:
        return Interval(mean, math.nan, math.nan, 1)
    result = stats.bootstrap(
        (data,),
        np.mean,
        n_resamples=n_resamples,
        confidence_level=confidence,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    low, high = result.confidence_interval
    return Interval(mean, float(low), float(high), int(data.size))


def summarise(
    records: Sequence[Mapping[str, float]],
    *,
    seed: int,
    n_resamples: int = 2000,
    confidence: float = 0.95,
) -> dict[str, Interval]:
    """Bootstrap interval of every key found in ``records`` (one mapping of scores per image).

    A key missing from a record counts as undefined (NaN) for that record.
    """
    keys = sorted({key for record in records for key in record})
    return {
        key: bootstrap_ci(
            [record.get(key, math.nan) for record in records],
            seed=seed,
            n_resamples=n_resamples,
            confidence=confidence,
        )
        for key in keys
    }


def bootstrap_indices(n: int, *, seed: int, n_resamples: int = 2000) -> np.ndarray:
    """Resampled image indices, shape ``(n_resamples, n)``, drawn with replacement from
    ``numpy.random.default_rng(seed)``: one draw shared by every paired comparison of a leaderboard."""
    if n < 1:
        raise ValueError(f"n must be >= 1 image, got {n}")
    if n_resamples < 100:
        raise ValueError(f"n_resamples must be >= 100, got {n_resamples}")
    return np.random.default_rng(seed).integers(0, n, size=(n_resamples, n))


def paired_difference(
    a: Sequence[float],
    b: Sequence[float],
    indices: np.ndarray,
    *,
    confidence: float = 0.95,
) -> Interval:
    """Mean of ``a - b`` over the images where both are defined, with a paired percentile-bootstrap interval.

    ``a`` and ``b`` are the per-image scores of two methods on the same images (same order);
    ``indices`` (from :func:`bootstrap_indices`) are resampled image indices, the same rows for both
    methods, so the interval reflects the spread of the difference, not of each score. An image where
    either score is NaN is left out of every resample; ``n`` counts the images where both are defined.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(f"a and b must be one-dimensional and of the same length, got shapes {x.shape} and {y.shape}")
    draws = np.asarray(indices)
    if draws.ndim != 2 or draws.shape[1] != x.size or (draws.size and (draws.min() < 0 or draws.max() >= x.size)):
        raise ValueError(f"indices must be an (n_resamples, {x.size}) array of image indices, got shape {draws.shape}")
    diff = x - y
    defined = ~np.isnan(diff)
    n = int(defined.sum())
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    mean = float(diff[defined].mean())
    if n == 1:
        return Interval(mean, math.nan, math.nan, 1)
    counts = defined[draws].sum(axis=1)
    sums = np.where(defined, diff, 0.0)[draws].sum(axis=1)
    means = sums[counts > 0] / counts[counts > 0]
    tail = 50.0 * (1.0 - confidence)
    low, high = np.percentile(means, [tail, 100.0 - tail])
    return Interval(mean, float(low), float(high), n)


def interval_excludes_zero(interval: Interval) -> bool:
    """True when the interval is defined and lies wholly above or below 0."""
    return bool(interval.low > 0.0 or interval.high < 0.0)


def bin_label(value: float, edges: Sequence[float], field: str) -> str:
    """Label ``"[lo, hi)"`` of the half-open bin of ``edges`` (increasing) that holds ``value``.

    The last edge may be ``inf``; a value outside ``[edges[0], edges[-1])`` raises ``ValueError``
    naming ``field``.
    """
    bounds = np.asarray(edges, dtype=float)
    if bounds.ndim != 1 or bounds.size < 2 or np.any(np.diff(bounds) <= 0):
        raise ValueError(f"{field} bin edges must be >= 2 strictly increasing numbers, got {list(edges)}")
    if not bounds[0] <= value < bounds[-1]:
        raise ValueError(f"{field} must be in [{bounds[0]:g}, {bounds[-1]:g}), got {value}")
    index = int(np.searchsorted(bounds, value, side="right")) - 1
    return f"[{bounds[index]:g}, {bounds[index + 1]:g})"


_ROMAN = {"I": 1, "II": 2, "III": 3, "IV": 4, "V": 5, "VI": 6}


def label_sort_key(label: str) -> tuple[int, float, str]:
    """Order of stratum labels: bins ``"[lo, hi)"`` by ``lo``, numbers and Fitzpatrick numerals
    (I..VI) by value, anything else after them by name."""
    text = str(label)
    if text.startswith("[") and "," in text:
        text = text[1:].split(",")[0]
    if text in _ROMAN:
        return (0, float(_ROMAN[text]), str(label))
    try:
        return (0, float(text), str(label))
    except ValueError:
        return (1, 0.0, str(label))


def _json_float(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def _from_json_float(value: float | int | None) -> float:
    return math.nan if value is None else float(value)

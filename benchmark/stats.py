"""Summaries of per-image (or per-vein) scores: the mean with a seeded bootstrap confidence interval,
and the bin labels used to stratify scores by a continuous covariate (depth, diameter, BMI)."""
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


def _json_float(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def _from_json_float(value: float | int | None) -> float:
    return math.nan if value is None else float(value)

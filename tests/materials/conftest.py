"""Fixtures for the materials tests: perturb a loaded table to show that a physics check depends on it."""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from materials import tables


@pytest.fixture
def perturb_table(monkeypatch: pytest.MonkeyPatch) -> Callable[..., None]:
    """`perturb_table(name, column, factor, rows=None)`: scale a column of one table (optionally
    only the rows where `rows(table)` is True) for the rest of the test."""
    original = tables.load_table

    def perturb(name: str, column: str, factor: float,
                rows: Callable[[tables.Table], np.ndarray] | None = None) -> None:
        def patched(requested: str) -> tables.Table:
            table = dict(original(requested))
            if requested == name:
                values = np.array(table[column], dtype=float)
                mask = np.ones(values.shape, bool) if rows is None else rows(table)
                values[mask] *= factor
                table[column] = values
            return table

        monkeypatch.setattr(tables, "load_table", patched)

    return perturb

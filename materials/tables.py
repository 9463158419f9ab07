"""Read the published optics tables shipped in `materials/data/` (each cited in `data/SOURCES.md`).

Every CSV has one header row; numeric columns come back as float arrays (empty cells are NaN) and
text columns as lists of strings. Each file is read once and cached; callers get read-only arrays.
"""
from __future__ import annotations

import csv
import functools
from importlib import resources

import numpy as np

Table = dict[str, np.ndarray | list[str]]


@functools.cache
def load_table(name: str) -> Table:
    """Return the columns of `materials/data/<name>.csv` keyed by header name."""
    path = resources.files("materials") / "data" / f"{name}.csv"
    if not path.is_file():
        raise ValueError(f"table must name a CSV in materials/data, got {name!r}")
    with path.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    header, body = rows[0], rows[1:]
    columns: Table = {}
    for index, key in enumerate(header):
        cells = [row[index].strip() for row in body]
        try:
            values = np.array([float(cell) if cell else np.nan for cell in cells])
        except ValueError:
            columns[key] = cells
            continue
        values.flags.writeable = False
        columns[key] = values
    return columns


def spectrum(name: str, column: str, *, where: tuple[str, str] | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """(wavelength_nm, values) of one column, sorted by wavelength, duplicate wavelengths averaged.

    `where=(text_column, value)` keeps only the rows whose text column equals `value` (for
    tables that stack several layers or species).
    """
    table = load_table(name)
    wavelength = np.asarray(table["wavelength_nm"], dtype=float)
    values = np.asarray(table[column], dtype=float)
    if where is not None:
        keep = np.array([cell == where[1] for cell in table[where[0]]])
        wavelength, values = wavelength[keep], values[keep]
    unique, inverse = np.unique(wavelength, return_inverse=True)
    mean = np.bincount(inverse, weights=values) / np.bincount(inverse)
    return unique, mean


def row(name: str, key_column: str, key: str) -> dict[str, float | str]:
    """The one row of a table whose `key_column` (compared as text) equals `key`."""
    table = load_table(name)
    keys = table[key_column]
    texts = [f"{k:g}" for k in keys] if isinstance(keys, np.ndarray) else keys
    matches = [i for i, text in enumerate(texts) if text == key]
    if len(matches) != 1:
        raise ValueError(f"{key_column} must name exactly one row of {name}, got {key!r}")
    i = matches[0]
    return {column: (values[i] if isinstance(values, list) else float(values[i]))
            for column, values in table.items()}

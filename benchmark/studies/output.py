"""Atomic writers for study outputs: text, CSV tables and matplotlib figures (JSON: `render.io.write_json`).

Each file is written under a temporary name in its folder, then renamed over the target.
"""
from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any, Sequence

__all__ = ["write_text", "write_csv", "save_figure"]


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")


def write_text(path: str | Path, text: str) -> None:
    """UTF-8 text, atomically."""
    path = Path(path)
    tmp = _temporary(path)
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_csv(path: str | Path, records: Sequence[dict[str, Any]]) -> None:
    """Records (dicts with the same keys) as CSV with a header row, atomically; floats in repr form."""
    if not records:
        raise ValueError("records: nothing to write")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(records[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(records)
    write_text(path, buffer.getvalue())


def save_figure(figure, path: str | Path, dpi: int = 150) -> None:
    """A matplotlib figure as PNG (format from the suffix), atomically."""
    path = Path(path)
    tmp = _temporary(path)
    figure.savefig(tmp, dpi=dpi, bbox_inches="tight", metadata={"Software": None})
    os.replace(tmp, path)

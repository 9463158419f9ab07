"""The dataset manifest: one JSON line per finished sample, appended after the sample's folder is
in place, with the sha256 and size of every file.

Workers finish out of order, so the line order differs between runs; the dataset hash is therefore
taken over the samples sorted by id (each sample hashed over its files sorted by path). Timings and
the code version of the process that rendered a sample live only here, never in sample files.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Any

from .store import Store

__all__ = ["MANIFEST", "Record", "file_entry", "sample_hash", "dataset_hash", "read_manifest",
           "append_record", "rewrite_manifest"]

MANIFEST = "manifest.jsonl"


@dataclass(frozen=True)
class Record:
    """One manifest line. `status` is "ok" (the folder `id` holds `files`) or "skipped" (no
    realisable scene after `attempts` draws; `reason` says why). `parameters` are the drawn
    `--vary` values; `info` holds run facts that may differ between runs (seconds, code version)."""

    id: str
    index: int
    seed: int
    status: str
    parameters: dict[str, Any]
    attempts: int
    files: dict[str, dict[str, Any]] = field(default_factory=dict)
    reason: str | None = None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def sample_sha256(self) -> str:
        return sample_hash(self.files)

    def to_line(self) -> str:
        data = asdict(self) | {"sample_sha256": self.sample_sha256}
        return json.dumps(data, sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Record:
        fields = {k: data[k] for k in ("id", "index", "seed", "status", "parameters", "attempts")}
        return cls(**fields, files=data.get("files", {}), reason=data.get("reason"), info=data.get("info", {}))


def file_entry(data: bytes) -> dict[str, Any]:
    """Manifest entry of one file: its sha256 (hex) and size in bytes."""
    return {"sha256": hashlib.sha256(data).hexdigest(), "size": len(data)}


def sample_hash(files: dict[str, dict[str, Any]]) -> str:
    """sha256 over `path sha256 size` lines of a sample's files, sorted by path."""
    text = "".join(f"{p} {e['sha256']} {e['size']}\n" for p, e in sorted(files.items()))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def dataset_hash(records: list[Record]) -> str:
    """sha256 over `id sample_sha256` (or `id skipped`) lines sorted by id: independent of the
    order in which samples finished."""
    lines = sorted(f"{r.id} {r.sample_sha256 if r.status == 'ok' else 'skipped'}\n" for r in records)
    return hashlib.sha256("".join(lines).encode("utf-8")).hexdigest()


def read_manifest(store: Store) -> tuple[list[Record], list[str]]:
    """The records of `store`'s manifest and the problems met reading it (a line that is not a
    complete record, e.g. one cut short by a crash, is reported and left out)."""
    if not store.exists(MANIFEST):
        return [], []
    records, problems = [], []
    text = store.read_bytes(MANIFEST).decode("utf-8", errors="replace")
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    elif lines:
        problems.append(f"{MANIFEST} line {len(lines)}: incomplete (no newline at the end)")
    for number, line in enumerate(lines, 1):
        try:
            record = Record.from_dict(json.loads(line))
        except (ValueError, KeyError, TypeError) as err:
            if not (number == len(lines) and problems):
                problems.append(f"{MANIFEST} line {number}: not a manifest record ({err})")
            continue
        records.append(record)
    return records, problems


def append_record(store: Store, record: Record) -> None:
    """Append `record` as one line, flushed and fsynced."""
    store.append_line(MANIFEST, record.to_line())


def rewrite_manifest(store: Store, records: list[Record]) -> None:
    """Replace the manifest atomically by `records` (sorted by id)."""
    text = "".join(r.to_line() + "\n" for r in sorted(records, key=lambda r: r.id))
    store.write_bytes(MANIFEST, text.encode("utf-8"))

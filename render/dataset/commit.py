"""Putting a finished sample on disk, and cleaning up what an interrupted run left behind.

A sample folder is written under `.tmp-<id>-<pid>` and renamed to `<id>`; only then is its
manifest line appended. On resume a folder without a manifest line, or whose files do not match
their line, is deleted (its sample is redone), and so are leftover temporary folders.
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping

from .card import CARD
from .manifest import MANIFEST, Record, append_record, file_entry, read_manifest, rewrite_manifest
from .store import Store

__all__ = ["TEMP_PREFIX", "commit_sample", "file_problems", "recover"]

TEMP_PREFIX = ".tmp-"


def commit_sample(store: Store, record: Record, files: Mapping[str, bytes]) -> Record:
    """Write the folder of an "ok" `record` atomically, then append its manifest line (with the
    files' hashes filled in); a skipped record only gets its line. Returns the appended record."""
    if record.status == "ok":
        entries = {name: file_entry(data) for name, data in sorted(files.items())}
        record = dataclasses.replace(record, files=entries)
        store.write_tree(record.id, files, f"{TEMP_PREFIX}{record.id}-{os.getpid()}")
    append_record(store, record)
    return record


def file_problems(store: Store, record: Record) -> list[str]:
    """What is wrong with the folder of an "ok" record: missing, unexpected, resized or changed files."""
    if not store.isdir(record.id):
        return [f"{record.id}/: folder missing"]
    present = set(store.files(record.id))
    problems = [f"{record.id}/{name}: missing" for name in sorted(set(record.files) - present)]
    problems += [f"{record.id}/{name}: not in the manifest" for name in sorted(present - set(record.files))]
    for name in sorted(set(record.files) & present):
        rel, expected = f"{record.id}/{name}", record.files[name]
        size = store.size(rel)
        if size != expected["size"]:
            problems.append(f"{rel}: {size} bytes, the manifest says {expected['size']} (truncated or changed)")
        elif file_entry(store.read_bytes(rel))["sha256"] != expected["sha256"]:
            problems.append(f"{rel}: sha256 differs from the manifest")
    return problems


def recover(store: Store) -> dict[str, Record]:
    """Make the folder consistent before (re)starting: keep the samples whose folder matches its
    manifest line, drop the other lines (rewriting the manifest), delete every other folder.
    Returns the kept records by id."""
    records, problems = read_manifest(store)
    kept: dict[str, Record] = {}
    for record in records:
        if record.status == "ok" and file_problems(store, record):
            problems.append(record.id)
        else:
            kept[record.id] = record
    if problems or len(kept) != len(records):
        rewrite_manifest(store, list(kept.values()))
    for name in store.listdir():
        if name in (CARD, MANIFEST) or (name in kept and kept[name].status == "ok"):
            continue
        if store.isdir(name) or TEMP_PREFIX in name:
            store.remove(name)
    return kept

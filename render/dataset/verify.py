"""`verify`: check every file of a dataset against its manifest and the card's counts."""
from __future__ import annotations

import os
from collections import Counter

from .card import CARD, read_card
from .commit import file_problems
from .manifest import MANIFEST, read_manifest
from .seeds import sample_id
from .store import Store

__all__ = ["verify"]


def verify(url: str | os.PathLike) -> list[str]:
    """Every problem found in the dataset at `url` (empty when it is complete and intact): manifest
    lines that do not parse, missing/extra/truncated/changed files, folders the manifest does not
    list, samples missing from the requested count, or a card whose counts disagree."""
    store = Store(url)
    if not store.isdir(""):
        return [f"{store.url}: no such folder"]
    try:
        card = read_card(store)
    except ValueError as err:
        card, problems = None, [str(err)]
    else:
        problems = [] if card is not None else [f"{CARD}: missing"]
    records, manifest_problems = read_manifest(store)
    problems += manifest_problems
    repeated = sorted(i for i, n in Counter(r.id for r in records).items() if n > 1)
    problems += [f"{MANIFEST}: sample {i} listed more than once" for i in repeated]
    for record in records:
        if record.status == "ok":
            problems += file_problems(store, record)
        elif store.exists(record.id):
            problems.append(f"{record.id}/: present, but the manifest records the sample as skipped")
    listed = {r.id for r in records if r.status == "ok"}
    problems += [f"{name}: not in the manifest" for name in store.listdir()
                 if name not in (CARD, MANIFEST) and name not in listed]
    if card is not None:
        ids = {r.id for r in records}
        missing = [sample_id(i) for i in range(int(card.get("samples", 0))) if sample_id(i) not in ids]
        if missing:
            problems.append(f"{len(missing)} of {card['samples']} samples not generated yet "
                            f"(first: {missing[0]}); rerun the generate command to finish")
        counts = card.get("counts")
        found = dict(Counter(r.status for r in records))
        if counts is not None and {k: v for k, v in counts.items() if v} != found:
            problems.append(f"{CARD}: counts {counts} disagree with the manifest {found}")
    return problems

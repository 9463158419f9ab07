"""`dataset.json`: the card of a dataset (what made it, how samples are drawn, counts, licence).

The card holds no timestamp or host, so an interrupted-and-resumed run writes the same card as an
uninterrupted one. `settings` is what a rerun must repeat to resume the same dataset.
"""
from __future__ import annotations

import json
from typing import Any, Mapping

from .store import Store

__all__ = ["CARD", "FORMAT", "DEFAULT_LICENCE", "UNITS", "build_card", "read_card", "write_card",
           "check_resumable"]

CARD = "dataset.json"
FORMAT = "veinbench-dataset/1"
#: Licence of generated data unless `--licence` says otherwise (synthetic renders; an assumption
#: the project may change).
DEFAULT_LICENCE = "CC-BY-4.0"
UNITS = {
    "length": "mm", "wavelength": "nm", "time": "s", "radiance": "W m^-2 sr^-1",
    "frame": "DN (uint16 PNG; the sensor's bit depth is in sample.json)",
    "camera_frame": "OpenCV (x right, y down, z forward); extrinsics map world -> camera",
    "world_frame": "mm, skin surface through the origin, z up out of the skin",
}
SAMPLING = ("seed of sample i: numpy SeedSequence(master_seed, spawn_key=(i,)).generate_state(1, uint64) >> 1; "
            "vary values: uniform over each range (categorical: each value equally likely), drawn from "
            "default_rng([0x56415259, sample_seed]) in parameter-name order, redrawn (up to max_attempts) when "
            "the scene refuses them, i.e. uniform conditioned on a realisable scene; a sample with no "
            "realisable draw is recorded as skipped in the manifest")


def build_card(settings: Mapping[str, Any], samples: int, generator: Mapping[str, str], layout: Mapping[str, str],
               counts: Mapping[str, int] | None = None) -> dict[str, Any]:
    """The card's content; `counts` (ok / skipped) only once every sample is done."""
    return {
        "format": FORMAT,
        "generator": dict(generator),
        "settings": dict(settings),
        "licence": settings.get("licence"),
        "samples": samples,
        "sampling": SAMPLING,
        "units": UNITS,
        "layout": dict(layout),
        "counts": dict(counts) if counts is not None else None,
    }


def read_card(store: Store) -> dict[str, Any] | None:
    """The card, or None when the folder has none."""
    if not store.exists(CARD):
        return None
    try:
        return json.loads(store.read_bytes(CARD))
    except ValueError as err:
        raise ValueError(f"{CARD}: not valid JSON ({err})") from None


def write_card(store: Store, card: Mapping[str, Any]) -> None:
    store.write_bytes(CARD, (json.dumps(card, indent=2, sort_keys=True) + "\n").encode("utf-8"))


def check_resumable(existing: Mapping[str, Any], settings: Mapping[str, Any]) -> None:
    """Raise ValueError naming the first setting that differs from the dataset already in the folder."""
    if existing.get("format") != FORMAT:
        raise ValueError(f"out: the folder holds a {existing.get('format')!r} card, not {FORMAT!r}")
    old = json.loads(json.dumps(existing.get("settings", {}), sort_keys=True))
    new = json.loads(json.dumps(settings, sort_keys=True))
    for key in sorted(set(old) | set(new)):
        if old.get(key) != new.get(key):
            raise ValueError(f"{key}: the folder was generated with {old.get(key)!r}, this run asks for "
                             f"{new.get(key)!r}; use the same settings to resume, or another --out")

"""Shared fixtures for the scene tests: plain, mutable scene data to edit into bad inputs."""
from __future__ import annotations

import copy

import pytest

from scenes.presets import read_scene_data

_BENCH = read_scene_data("bench-small")


@pytest.fixture
def bench_data() -> dict:
    """A fresh deep copy of the bench-small preset's data."""
    return copy.deepcopy(_BENCH)


@pytest.fixture
def forearm_data() -> dict:
    """A forearm (R = 40 mm) scene with explicit layers 0.1 / 1.2 / 10 mm and one vein at depth 5 mm."""
    return {
        "name": "forearm-test",
        "site": {"kind": "forearm", "region": "forearm_anterior", "radius_mm": 40.0, "length_mm": 100.0},
        "demographics": {"fitzpatrick": 2, "bmi": 22.0},
        "layers": {
            "epidermis": {"thickness_mm": 0.1},
            "dermis": {"thickness_mm": 1.2},
            "subcutaneous_fat": {"thickness_mm": 10.0},
        },
        "veins": [{"name": "v", "points": [[24.0, -40.0, 5.0], [24.0, 40.0, 5.0]], "radius_mm": 1.0}],
    }

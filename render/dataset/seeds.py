"""Per-sample seeds and ids derived from a master seed.

Sample `index` gets `SeedSequence(master_seed, spawn_key=(index,))` (NumPy's documented way to
make independent child streams), reduced to one 63-bit integer, so a sample's seed depends only
on the master seed and its index, not on the sample count, the worker or the order of completion.
"""
from __future__ import annotations

import numpy as np

__all__ = ["sample_seed", "sample_id", "MAX_SEED"]

MAX_SEED = 2**63 - 1


def sample_seed(master_seed: int, index: int) -> int:
    """The 63-bit seed of sample `index` (>= 0) of a dataset with `master_seed` (0 .. 2**63 - 1)."""
    if not isinstance(master_seed, (int, np.integer)) or not 0 <= master_seed <= MAX_SEED:
        raise ValueError(f"seed: must be an integer in [0, 2**63 - 1], got {master_seed!r}")
    if not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"index: must be an integer >= 0, got {index!r}")
    state = np.random.SeedSequence(int(master_seed), spawn_key=(int(index),)).generate_state(1, np.uint64)
    return int(state[0]) >> 1


def sample_id(index: int) -> str:
    """Folder name of sample `index`: `s000000`, `s000001`, ..."""
    if index < 0:
        raise ValueError(f"index: must be >= 0, got {index}")
    return f"s{index:06d}"

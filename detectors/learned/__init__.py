"""The learned baseline: a small scikit-learn pixel classifier trained only on veinbench data.

On first use:  path = detectors.learned.ensure_weights(pairs, identity)  trains the weights from a
training set (e.g. the bench's train split) when they are not cached, and returns the cached file
(`$VEINBENCH_CACHE/detectors/learned_pixel-<key>.npz`, default cache ~/.cache/veinbench).
By hand:  python -m detectors.learned.train --source tests/detectors/phantom.py:training_pairs
(or `veinbench train-learned ...`) writes the default file `learned_pixel.npz`. The weights (a few kB
of NumPy arrays, no pickle) are a generated artefact, never committed; results record them by content
hash. Use:  detectors.get("learned_pixel", weights=PATH).
"""
from detectors.learned.cache import ensure_weights, weights_sha256

__all__ = ["ensure_weights", "weights_sha256"]

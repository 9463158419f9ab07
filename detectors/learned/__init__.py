"""The learned baseline: a small scikit-learn pixel classifier trained only on veinbench data.

Train:   python -m detectors.learned.train --source tests/detectors/phantom.py:training_pairs
(or `veinbench train-learned ...`); the weights (a few kB of NumPy arrays, no pickle) go to the cache,
`$VEINBENCH_CACHE/detectors/learned_pixel.npz` (default cache ~/.cache/veinbench), and are a
generated artefact, never committed. Use:  detectors.get("learned_pixel", weights=PATH).
"""

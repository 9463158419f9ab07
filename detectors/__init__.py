"""Vein extraction behind one registry: `detectors.available()`, `detectors.get(name, **params)`.

`get` returns a callable `detector(image, mask=None) -> VeinMap`; `image` is a 2-D float array in [0, 1],
`mask` an optional boolean region of interest. Third-party methods register through the entry-point
group `veinbench.detectors` (see `detectors.registry`).
"""
from detectors.registry import (
    ENTRY_POINT_GROUP,
    Detector,
    Method,
    Params,
    available,
    describe,
    get,
    plugin_errors,
    refresh,
)
from detectors.veinmap import VeinMap

__all__ = [
    "ENTRY_POINT_GROUP",
    "Detector",
    "Method",
    "Params",
    "VeinMap",
    "available",
    "describe",
    "get",
    "plugin_errors",
    "refresh",
]

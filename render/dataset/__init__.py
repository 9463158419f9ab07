"""Labelled datasets on disk: generation (local pool or Dask, resumable), layout, verify, loader.

`render.dataset.open(path)` gives a `Dataset` (iterable, `len`, indexing by position or id,
`hash`) of samples with lazy arrays; `generate(...)` renders one; `verify(path)` lists problems.
"""
from .generate import GenerationSummary, generate
from .loader import CameraView, Dataset, SampleView, open_dataset
from .verify import verify

open = open_dataset  # noqa: A001 - the documented entry point, `render.dataset.open(path)`

__all__ = ["CameraView", "Dataset", "GenerationSummary", "SampleView", "generate", "open", "open_dataset", "verify"]

"""What produced an output: the code version recorded next to every file veinbench writes."""
from __future__ import annotations

import functools
import importlib.metadata
import subprocess
from pathlib import Path


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The installed veinbench version, with `git describe --always --dirty` when run from a checkout."""
    try:
        version = importlib.metadata.version("veinbench")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    try:
        described = subprocess.run(
            ["git", "describe", "--always", "--dirty"], cwd=Path(__file__).parent,
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return version
    return f"{version}+git.{described}"

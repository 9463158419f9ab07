"""Shared fixtures of the vein-extraction tests: the phantom (exact ground truth) and helpers."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest


def load_helper(name: str) -> ModuleType:
    """Import tests/detectors/<name>.py (tests are not a package under --import-mode=importlib)."""
    module_name = f"veinbench_tests_detectors_{name}"
    if module_name not in sys.modules:
        spec = importlib.util.spec_from_file_location(module_name, Path(__file__).with_name(f"{name}.py"))
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        spec.loader.exec_module(module)
    return sys.modules[module_name]


@pytest.fixture(scope="session")
def phantom() -> ModuleType:
    return load_helper("phantom")


@pytest.fixture(scope="session")
def easy_scene(phantom: ModuleType):
    """A 636 x 508 frame (the SWIR camera's size) of shallow veins, contrast ~0.15, SNR ~100."""
    return phantom.render_phantom(seed=7)


@pytest.fixture(scope="session")
def miura_reference() -> ModuleType:
    return load_helper("miura2007_reference")

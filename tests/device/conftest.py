"""Shared fixtures: the forearm device preset and one render cache for the whole session.

The device tests run on the renders shipped in device/mock/cache; a missing one (after a change of
the scene, the tissue optics or the preset) fails fast instead of rendering for an hour: remake
them with `veinbench device cache chen2013-forearm-acf`."""
import os

import pytest

from device.config import load_config
from device.mock.render_cache import RENDER_ENV, RenderCache

PRESET = "chen2013-forearm-acf"
os.environ[RENDER_ENV] = "0"  # also for the CLI test, which builds its own cache


@pytest.fixture(scope="session")
def config():
    return load_config(PRESET)


@pytest.fixture(scope="session")
def cache():
    return RenderCache()

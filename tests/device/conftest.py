"""Shared fixtures: the forearm device preset and one render cache for the whole session."""
import pytest

from device.config import load_config
from device.mock.render_cache import RenderCache

PRESET = "chen2013-forearm-acf"


@pytest.fixture(scope="session")
def config():
    return load_config(PRESET)


@pytest.fixture(scope="session")
def cache():
    return RenderCache()

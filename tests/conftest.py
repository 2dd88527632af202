"""Shared test set-up: the tests folder on sys.path (for the scipy oracle, tests/oracle.py, and
tests/tinyset.py), and the tiny dataset (and its variant with race defects), written once per
session for every test that reads it."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from tinyset import located, tiny  # noqa: E402


@pytest.fixture(scope="session", autouse=True)
def _verify_cache(tmp_path_factory):
    """The sha256s of verified shards are remembered in a folder of the session's, not the
    user's cache."""
    import os

    old = os.environ.get("BRSBENCH_CACHE_DIR")
    os.environ["BRSBENCH_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if old is None:
        os.environ.pop("BRSBENCH_CACHE_DIR", None)
    else:
        os.environ["BRSBENCH_CACHE_DIR"] = old


@pytest.fixture(scope="session")
def tiny_dir(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny")
    tiny(path)
    return str(path)



@pytest.fixture(scope="session")
def located_dir(tmp_path_factory):
    """The tiny sweep with defects on the ball, the inner and the outer race (40 simulations)."""
    path = tmp_path_factory.mktemp("located")
    located(path)
    return str(path)

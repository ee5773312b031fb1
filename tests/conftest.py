"""Shared fixtures: paths of the test URDFs and a session-wide cache of loaded robots."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from rfel_pin import Robot, load_robot

DATA_DIR = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """Folder of the extra URDF fixtures (``tests/data``)."""
    return DATA_DIR


@pytest.fixture(scope="session")
def cached_robot() -> Callable[[str], Robot]:
    """``cached_robot(spec)`` loads a robot once per session (meshes make loading ~0.1-3 s).

    ``spec`` is a registry name or a file name in ``tests/data``.  Do not mutate the result:
    tests that need a changed robot must load or copy their own.
    """
    cache: dict[str, Robot] = {}

    def get(spec: str) -> Robot:
        if spec not in cache:
            cache[spec] = load_robot(DATA_DIR / spec if spec.endswith(".urdf") else spec)
        return cache[spec]

    return get

"""Shared test set-up: one Taichi runtime per test session (vesselnet.backend.init)."""
import os

import pytest

from vesselnet import backend

backend.init("cpu")

SHARED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "..", "shared")


@pytest.fixture
def shared_dir():
    """Path of ../shared (reference material), or skip when it is absent."""
    if not os.path.isdir(SHARED):
        pytest.skip("../shared is not present")
    return SHARED

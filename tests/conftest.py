from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "default", deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)
settings.register_profile(
    "thorough", deadline=None, max_examples=600, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture(scope="session")
def shared() -> Path:
    if not SHARED.is_dir():
        pytest.skip("../shared is not beside the checkout")
    return SHARED


_TESTS = Path(__file__).resolve().parent
NETWORK_DIRS = (
    _TESTS.parent.parent / "shared" / "data" / "networks",  # where the data comes from, when beside the checkout
    _TESTS.parent / "python" / "sdaas_fast" / "data" / "networks",  # the shipped Copenhagen networks
    _TESTS / "data" / "networks",  # Porto, copied with its attribution (README.md there)
)


def network_file(name: str) -> Path | None:
    """The first copy of a network file among NETWORK_DIRS (None if there is none)."""
    for d in NETWORK_DIRS:
        if (d / name).is_file():
            return d / name
    return None

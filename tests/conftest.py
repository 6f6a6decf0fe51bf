"""Shared fixtures: the default bird is loaded once per session (it is immutable)."""

from __future__ import annotations

import pytest

from ibis_pin.model import load_bird
from ibis_pin.params import DEFAULT_PARAMS_PATH, load_params


@pytest.fixture(scope="session")
def params():
    """Default Northern Bald Ibis parameters."""
    return load_params()


@pytest.fixture(scope="session")
def params_text() -> str:
    """Text of the default parameter file, for building broken variants."""
    return DEFAULT_PARAMS_PATH.read_text(encoding="utf-8")


@pytest.fixture(scope="session")
def bird():
    """Default bird, Euler floating base, calibrated muscles."""
    return load_bird()

"""Shared fixtures: the shipped vehicles and the atmosphere are built once per session."""

from pathlib import Path

import pytest

import eclimb

#: The project's reference data, beside the checkout (absent on a fresh machine).
SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture(scope="session")
def atmosphere():
    return eclimb.Atmosphere.us76()


@pytest.fixture(scope="session")
def ssto():
    return eclimb.load_vehicle("ssto")


@pytest.fixture(scope="session")
def f4():
    return eclimb.load_vehicle("f4")


@pytest.fixture(scope="session")
def shared_data():
    if not SHARED_DATA.is_dir():
        pytest.skip(f"the shared reference data is not here ({SHARED_DATA})")
    return SHARED_DATA

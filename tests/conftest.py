"""Shared fixtures: the shipped vehicles and the atmosphere are built once per session."""

from pathlib import Path

import pytest

import eclimb

#: The project's reference data, in the checkout (the vehicles are converted from it).
REFERENCE_DATA = Path(__file__).resolve().parents[1] / "pipeline" / "reference_data"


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
def gd_f4():
    """The F-4's shipped table ready to fly (modules may define their own)."""
    return eclimb.Guidance("f4")


@pytest.fixture(scope="session")
def gd_ssto():
    """The ssto's shipped table ready to fly (modules may define their own)."""
    return eclimb.Guidance("ssto")


@pytest.fixture(scope="session")
def reference_data():
    assert REFERENCE_DATA.is_dir(), f"the reference data is missing from the checkout ({REFERENCE_DATA})"
    return REFERENCE_DATA

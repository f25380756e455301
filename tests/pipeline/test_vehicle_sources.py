"""The shipped vehicle files are what the conversion of pipeline/reference_data gives today."""

from importlib import resources

import pytest

from eclimb.pipeline.vehicle_sources import dump_toml, write_vehicles
from eclimb.runtime.vehicle_file import parse_vehicle, tomllib


def test_shipped_vehicle_files_match_the_conversion(reference_data):
    texts = write_vehicles(reference_data, None)
    folder = resources.files("eclimb.runtime.vehicles")
    for name, text in texts.items():
        shipped = folder.joinpath(f"{name}.toml").read_text(encoding="utf-8")
        assert shipped == text, f"runtime/vehicles/{name}.toml is stale: rerun eclimb.pipeline.vehicle_sources"


def test_toml_writer_round_trips():
    doc = {"a": 1, "b": "x \"q\" \\ é", "c": [1.5, 2.0], "d": {"value": 1e-05, "units": "m"},
           "sec": {"e": [[1.0, 2.0], [3.0, 4.0]], "f": ["one", "two"], "sub": {"g": True}}}
    assert tomllib.loads(dump_toml(doc)) == doc
    with pytest.raises(ValueError, match="non-finite"):
        dump_toml({"x": float("nan")})


def test_conversions_validate(reference_data):
    for name, text in write_vehicles(reference_data, None).items():
        content = parse_vehicle(tomllib.loads(text), name)
        assert content["name"] == name

"""Vehicle files: every malformed input is refused with a precise message; sha256 identity.

The bad cases start from the shipped ``ssto.toml`` and ``f4.toml``: the file is parsed
with ``tomllib``, a deep copy is mutated, written back with the small TOML writer below
(:func:`dumps`) into ``tmp_path`` and loaded with :func:`load_vehicle`. Each case
asserts the error type, that the message names the field *and* says what is wrong or
expected, that it is a single line and that it names the file.
"""

from __future__ import annotations

import codecs
import copy
import dataclasses
import json
import math
import os
import re
import threading
import tomllib
from importlib import resources
from pathlib import Path

import pytest

from eclimb.runtime.errors import MissionError, SizingError, VehicleFileError
from eclimb.runtime.mission import load_mission
from eclimb.runtime.sizing import load_sizing
from eclimb.runtime.units import UNITS
from eclimb.runtime.vehicle import load_vehicle, shipped_vehicles
from eclimb.runtime.vehicle_file import MAX_TOML_BYTES

VEHICLES = resources.files("eclimb.runtime.vehicles")
TEXT = {name: VEHICLES.joinpath(f"{name}.toml").read_text(encoding="utf-8") for name in ("ssto", "f4", "f4_1969")}
BASE = {name: tomllib.loads(text) for name, text in TEXT.items()}

CL = "aerodynamics.lift_coefficient"
CD = "aerodynamics.drag_coefficient"
THRUST = "propulsion.airbreather.maximum_thrust"
HEX64 = re.compile(r"[0-9a-f]{64}")


# --------------------------------------------------------------------------------------
# A tiny TOML writer: every top-level key on one line, nested tables as inline tables.

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key, ensure_ascii=False)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # round-trips exactly; 'nan', 'inf', '-inf' are TOML literals too
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")


def dumps(doc: dict) -> str:
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in doc.items())


def write(tmp_path: Path, content: str | bytes, name: str = "vehicle.toml") -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


# --------------------------------------------------------------------------------------
# Mutations of a parsed document, addressed by dotted paths (list indices allowed).

def _parent(doc, dotted: str):
    *head, last = dotted.split(".")
    node = doc
    for k in head:
        node = node[int(k)] if isinstance(node, list) else node[k]
    return node, (int(last) if isinstance(node, list) else last)


def _get(doc, dotted: str):
    node, key = _parent(doc, dotted)
    return node[key]


def setv(dotted: str, value):
    def mutate(doc):
        node, key = _parent(doc, dotted)
        node[key] = copy.deepcopy(value)
    return mutate


def delete(dotted: str):
    def mutate(doc):
        node, key = _parent(doc, dotted)
        del node[key]
    return mutate


def rename(dotted: str, new_key: str):
    def mutate(doc):
        node, key = _parent(doc, dotted)
        node[new_key] = node.pop(key)
    return mutate


def duplicate(dotted: str, new_key: str):
    def mutate(doc):
        node, key = _parent(doc, dotted)
        node[new_key] = copy.deepcopy(node[key])
    return mutate


def swap(dotted: str, i: int, j: int):
    def mutate(doc):
        seq = _get(doc, dotted)
        seq[i], seq[j] = seq[j], seq[i]
    return mutate


def apply(dotted: str, fn):
    """Replace the value at ``dotted`` by ``fn(value)``."""
    def mutate(doc):
        node, key = _parent(doc, dotted)
        node[key] = fn(node[key])
    return mutate


# --------------------------------------------------------------------------------------
# Case builders: each returns a function tmp_path -> the argument for load_vehicle.

def edit(base: str, *mutations):
    def build(tmp_path):
        doc = copy.deepcopy(BASE[base])
        for mutate in mutations:
            mutate(doc)
        return write(tmp_path, dumps(doc))
    return build


def raw(content: str | bytes):
    return lambda tmp_path: write(tmp_path, content)


def arg(fn):
    return fn


def F(field: str, rest: str) -> str:
    """Regex: the message names ``field`` and then says ``rest`` (a regex)."""
    return "field '" + re.escape(field) + "'" + rest


def _truncate_thrust_altitudes(n: int):
    def mutate(doc):
        table = _get(doc, THRUST)
        table["axes"]["altitude"]["values"] = table["axes"]["altitude"]["values"][:n]
        table["values"] = [row[:n] for row in table["values"]]
    return mutate


def _one_point_mach_axis(doc):
    table = _get(doc, CL)
    table["axes"]["mach"]["values"] = table["axes"]["mach"]["values"][:1]
    table["values"] = table["values"][:1]


MISSING = " is missing"
UNKNOWN = ": unknown field; got .*, expected no such field"
POSITIVE = "; got .*, expected a positive value"
FINITE = "; got .*, expected a finite number \\(no NaN or infinity\\)"
NUMBER = "; got .*, expected a number$"
NOT_MONOTONIC = ": axis is not monotonic; got .*, expected strictly increasing values"
SHAPE_15_8 = ": shape does not match the axes; got .*, expected a table of shape \\(15, 8\\) \\(axes \\['mach', 'alpha'\\]\\)"
BRACKET = ": alpha range does not bracket zero; got .*, expected an angle-of-attack range that brackets zero: alpha_min < 0 < alpha_max"
LOAD_FACTOR = "; got .*, expected load_factor_min < 1 < load_factor_max"
EXTRAPOLATE = "; got True, expected false unless interpolation = 'cubic'"
OUT = ": out of range; "


def unit_error(dimension: str, got: str) -> str:
    allowed = ", ".join(re.escape(repr(u)) for u in UNITS[dimension])
    return f": unknown or wrong unit; got {re.escape(repr(got))}, expected a {dimension} unit: {allowed}$"


BAD = [
    # ---- missing required fields
    pytest.param(edit("ssto", delete("reference.area")), F("reference.area", MISSING), id="missing-reference.area"),
    pytest.param(edit("ssto", delete("mass.minimum")), F("mass.minimum", MISSING), id="missing-mass.minimum"),
    pytest.param(edit("ssto", delete("propulsion.rocket.vacuum_thrust")),
                 F("propulsion.rocket.vacuum_thrust", MISSING), id="missing-rocket.vacuum_thrust"),
    pytest.param(edit("f4", delete("mass.default.units")), F("mass.default.units", MISSING), id="missing-quantity-units"),
    pytest.param(edit("ssto", delete(f"{CL}.axes.alpha")), F(f"{CL}.axes.alpha", MISSING), id="missing-table-axis"),
    pytest.param(edit("f4", delete(f"{THRUST}.axis_order")), F(f"{THRUST}.axis_order", MISSING), id="missing-axis_order"),
    pytest.param(edit("f4", delete("limits")), F("limits", MISSING), id="missing-limits-section"),
    pytest.param(edit("ssto", rename("reference", "referance")), F("reference", MISSING), id="typo-referance-instead-of-reference"),
    # ---- unknown fields
    pytest.param(edit("ssto", duplicate("reference", "referance")), F("referance", UNKNOWN), id="unknown-top-level-referance"),
    pytest.param(edit("ssto", setv("mass.minimum.tolerance", 1.0)), F("mass.minimum.tolerance", UNKNOWN), id="unknown-key-in-quantity"),
    pytest.param(edit("f4", rename("reference.area.units", "unit")), F("reference.area.units", MISSING), id="typo-unit-in-quantity"),
    pytest.param(edit("ssto", setv(f"{CD}.extrapolate", True)), F(f"{CD}.extrapolate", UNKNOWN), id="unknown-key-in-table"),
    pytest.param(edit("ssto", setv(f"{CL}.axes.mach.unit", "1")), F(f"{CL}.axes.mach.unit", UNKNOWN), id="unknown-key-in-axis"),
    pytest.param(edit("ssto", setv(f"{CL}.axes.beta", {"values": [0.0, 1.0], "units": "rad"})),
                 F(f"{CL}.axes.beta", UNKNOWN), id="unknown-extra-axis"),
    pytest.param(edit("f4", setv("propulsion.ramjet", {"model": "x"})), F("propulsion.ramjet", UNKNOWN), id="unknown-propulsion-mode"),
    # ---- units
    pytest.param(edit("ssto", setv("mass.minimum.units", "m")), F("mass.minimum.units", unit_error("mass", "m")), id="mass-in-metres"),
    pytest.param(edit("ssto", setv("propulsion.rocket.vacuum_thrust.units", "kg")),
                 F("propulsion.rocket.vacuum_thrust.units", unit_error("force", "kg")), id="thrust-in-kg"),
    pytest.param(edit("ssto", setv("limits.altitude_max.units", "furlong")),
                 F("limits.altitude_max.units", unit_error("length", "furlong")), id="unknown-unit-furlong"),
    pytest.param(edit("f4", setv(f"{THRUST}.units", "kg")), F(f"{THRUST}.units", unit_error("force", "kg")), id="table-units-wrong"),
    pytest.param(edit("ssto", setv(f"{CL}.axes.alpha.units", "m")), F(f"{CL}.axes.alpha.units", unit_error("angle", "m")), id="axis-units-wrong"),
    pytest.param(edit("f4", setv("reference.area.units", 1)), F("reference.area.units", "; got 1, expected a unit string \\(area: "),
                 id="units-not-a-string"),
    # ---- axes
    pytest.param(edit("ssto", swap(f"{CL}.axes.mach.values", 2, 3)), F(f"{CL}.axes.mach.values", NOT_MONOTONIC), id="axis-mach-swapped"),
    pytest.param(edit("ssto", setv(f"{CL}.axes.mach.values.3", 0.7)), F(f"{CL}.axes.mach.values", NOT_MONOTONIC), id="axis-repeated-value"),
    pytest.param(edit("f4", apply(f"{THRUST}.axes.altitude.values", lambda v: v[::-1])),
                 F(f"{THRUST}.axes.altitude.values", NOT_MONOTONIC), id="axis-decreasing"),
    pytest.param(edit("ssto", _one_point_mach_axis),
                 F(f"{CL}.axes.mach.values", ": axis too short; got \\[0\\.0\\], expected an axis of at least 2 points"), id="axis-one-point"),
    pytest.param(edit("f4", _truncate_thrust_altitudes(3)),
                 F(f"{THRUST}.axes.altitude.values", ": axis too short; got .*, expected an axis of at least 4 points"),
                 id="cubic-axis-three-points"),
    pytest.param(edit("ssto", setv(f"{CL}.axes.mach.values", 0.5)), F(f"{CL}.axes.mach.values", "; got 0.5, expected a list of numbers"),
                 id="axis-not-a-list"),
    # ---- shapes
    pytest.param(edit("ssto", apply(f"{CL}.values", lambda v: v[:-1])), F(f"{CL}.values", SHAPE_15_8), id="shape-row-dropped"),
    pytest.param(edit("ssto", apply(f"{CL}.values.3", lambda row: row[:-1])), F(f"{CL}.values", SHAPE_15_8), id="shape-value-dropped"),
    pytest.param(edit("ssto", apply(f"{CD}.values", lambda v: v + [v[-1]])),
                 F(f"{CD}.values", ": shape does not match the axes; got .*, expected a table of shape \\(15, 8\\)"), id="shape-row-added"),
    pytest.param(edit("ssto", setv(f"{CD}.values", 0.01)),
                 F(f"{CD}.values", ": shape does not match the axes; got 0.01, expected a table of shape \\(15, 8\\)"), id="shape-scalar-table"),
    pytest.param(edit("f4", apply("aerodynamics.lift_curve_slope.values", lambda v: v + [2.0])),
                 F("aerodynamics.lift_curve_slope.values", ": shape does not match the axes; got .*, expected a table of shape \\(201,\\) \\(axes \\['mach'\\]\\)"),
                 id="shape-1d-too-long"),
    # ---- NaN and infinity
    pytest.param(edit("ssto", setv("reference.area.value", math.nan)), F("reference.area.value", FINITE), id="nan-scalar"),
    pytest.param(edit("ssto", setv("mass.maximum.value", math.inf)), F("mass.maximum.value", FINITE), id="inf-scalar"),
    pytest.param(edit("f4", setv("limits.alpha_min.value", -math.inf)), F("limits.alpha_min.value", FINITE), id="minus-inf-scalar"),
    pytest.param(edit("ssto", setv(f"{CD}.values.3.4", math.nan)), F(f"{CD}.values", FINITE), id="nan-in-table"),
    pytest.param(edit("f4", setv(f"{THRUST}.values.2.5", math.inf)), F(f"{THRUST}.values", FINITE), id="inf-in-table"),
    pytest.param(edit("ssto", setv(f"{CL}.axes.alpha.values.0", math.nan)), F(f"{CL}.axes.alpha.values", FINITE), id="nan-in-axis"),
    # ---- signs and zeros
    pytest.param(edit("ssto", setv("propulsion.airbreather.fuel_density.value", -70.85)),
                 F("propulsion.airbreather.fuel_density.value", "; got -70\\.85, expected a positive value"), id="negative-fuel-density"),
    pytest.param(edit("ssto", setv("propulsion.rocket.propellant_density.value", -361.33)),
                 F("propulsion.rocket.propellant_density.value", POSITIVE), id="negative-propellant-density"),
    pytest.param(edit("f4", setv("mass.minimum.value", -13000.0)), F("mass.minimum.value", "; got -13000\\.0, expected a positive value"),
                 id="negative-mass"),
    pytest.param(edit("ssto", setv("reference.area.value", 0.0)), F("reference.area.value", "; got 0\\.0, expected a positive value"),
                 id="zero-reference-area"),
    pytest.param(edit("ssto", setv(f"{CD}.values.5.2", -0.001)), F(f"{CD}.values", ": negative entry; got -0\\.001, expected values >= 0"),
                 id="negative-cd-entry"),
    pytest.param(edit("f4", setv("aerodynamics.zero_lift_drag.values.7", -0.013)),
                 F("aerodynamics.zero_lift_drag.values", ": negative entry; got -0\\.013, expected values >= 0"), id="negative-cd0-entry"),
    pytest.param(edit("ssto", setv("propulsion.rocket.nozzle_exit_area.value", -1.0)),
                 F("propulsion.rocket.nozzle_exit_area.value", "; got -1\\.0, expected a value >= 0"), id="negative-nozzle-exit-area"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.specific_impulse_phi_1.values.4", 0.0)),
                 F("propulsion.airbreather.specific_impulse_phi_1.values", "; got .*, expected positive values"), id="zero-isp-phi-1"),
    # ---- limits and ranges
    pytest.param(edit("ssto", setv("limits.alpha_min.value", 0.01)), F("limits.alpha_min", BRACKET), id="alpha-min-positive"),
    pytest.param(edit("f4", setv("limits.alpha_min.value", 0.0)), F("limits.alpha_min", BRACKET), id="alpha-min-zero"),
    pytest.param(edit("f4", setv("limits.alpha_max.value", -0.01)), F("limits.alpha_max", BRACKET), id="alpha-max-negative"),
    pytest.param(edit("f4", setv("limits.load_factor_max.value", 0.9)), F("limits.load_factor_max", LOAD_FACTOR),
                 id="load-factor-max-below-one"),
    pytest.param(edit("ssto", setv("mass.default.value", 200000.0)),
                 F("mass.default", "; got 200000\\.0, expected a mass within \\[63502\\.9, 190000\\.0\\] kg"), id="default-above-maximum"),
    pytest.param(edit("f4", setv("mass.default.value", 12000.0)),
                 F("mass.default", "; got 12000\\.0, expected a mass within \\[13000\\.0, 28000\\.0\\] kg"), id="default-below-minimum"),
    pytest.param(edit("f4", setv("mass.minimum.value", 28000.0)),
                 F("mass.maximum", "; got 28000\\.0, expected a mass above mass.minimum = 28000\\.0 kg"), id="minimum-equals-maximum"),
    pytest.param(edit("f4", setv("mass.minimum.value", 30000.0)),
                 F("mass.maximum", "; got 28000\\.0, expected a mass above mass.minimum = 30000\\.0 kg"), id="minimum-above-maximum"),
    pytest.param(edit("ssto", setv("limits.load_factor_min.value", 1.0)), F("limits.load_factor_min", LOAD_FACTOR), id="load-factor-min-one"),
    pytest.param(edit("f4", setv("limits.load_factor_min.value", 2.0)), F("limits.load_factor_min", LOAD_FACTOR), id="load-factor-min-two"),
    pytest.param(edit("ssto", setv("envelope.duct_pressure.heat_capacity_ratio.value", 2.5)),
                 F("envelope.duct_pressure.heat_capacity_ratio", "; got 2\\.5, expected a ratio of specific heats in \\(1, 2\\)"),
                 id="heat-capacity-ratio-out-of-range"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.low_speed_mode.mach_blend_end.value", 2.0)),
                 F("propulsion.airbreather.low_speed_mode.mach_blend_end", "; got 2\\.0, expected a Mach number above mach_blend_start"),
                 id="blend-end-not-above-start"),
    # ---- format and identity
    pytest.param(edit("ssto", setv("format", "eclimb-vehicles")), F("format", "; got 'eclimb-vehicles', expected 'eclimb-vehicle'$"),
                 id="wrong-format"),
    pytest.param(edit("ssto", setv("format_version", 2)), F("format_version", "; got 2, expected 1 \\(the only version"),
                 id="wrong-format-version"),
    pytest.param(edit("f4", setv("format_version", "1")), F("format_version", "; got '1', expected 1 \\(the only version"),
                 id="format-version-string"),
    pytest.param(edit("f4", setv("format_version", True)), F("format_version", "; got True, expected 1 \\(the only version"),
                 id="format-version-boolean"),
    pytest.param(edit("f4", setv("name", "F-4 Phantom")), F("name", "; got 'F-4 Phantom', expected a non-empty identifier"), id="bad-name"),
    pytest.param(edit("ssto", setv("aerodynamics.model", "tabular")),
                 F("aerodynamics.model", "; got 'tabular', expected one of 'table', 'polar'$"), id="unknown-aero-model"),
    # ---- not a vehicle file at all
    pytest.param(raw("this is not TOML at all {{{ ]]] ???\n"), "not valid TOML \\(.+\\)$", id="not-toml"),
    pytest.param(raw(b"\xff\xfe\x00\x81 binary"), "not UTF-8 text \\(.+\\)$", id="not-utf8"),
    pytest.param(raw(""), F("format", MISSING), id="empty-file"),
    pytest.param(raw(TEXT["ssto"][: len(TEXT["ssto"]) // 2]), "not valid TOML \\(.+\\)$", id="truncated-file"),
    pytest.param(arg(lambda tmp_path: tmp_path / "no_such_vehicle.toml"), ": no such vehicle file$", id="nonexistent-path"),
    pytest.param(arg(lambda tmp_path: str(tmp_path / "nowhere" / "ssto")), ": no such vehicle file$", id="nonexistent-path-str"),
    pytest.param(arg(lambda tmp_path: tmp_path), ": is a directory, not a vehicle file$", id="directory"),
    pytest.param(arg(lambda tmp_path: "concorde"),
                 "vehicle 'concorde' is neither a shipped vehicle \\(.*\\bssto\\b.*\\) nor an existing file", id="unknown-shipped-name"),
    # ---- propulsion
    pytest.param(edit("ssto", delete("propulsion.airbreather"), delete("propulsion.rocket")),
                 F("propulsion.airbreather", "; got None, expected at least one propulsion mode"), id="no-propulsion-mode"),
    pytest.param(edit("f4", delete("propulsion")), F("propulsion", MISSING), id="no-propulsion-section"),
    # ---- axis order
    pytest.param(edit("ssto", setv(f"{CL}.axis_order", ["alpha", "mach"])),
                 F(f"{CL}.axis_order", "; got \\['alpha', 'mach'\\], expected \\['mach', 'alpha'\\]$"), id="axis-order-swapped"),
    pytest.param(edit("f4", setv(f"{THRUST}.axis_order", ["mach", "height"])),
                 F(f"{THRUST}.axis_order", "; got \\['mach', 'height'\\], expected \\['mach', 'altitude'\\]$"), id="axis-order-wrong-name"),
    pytest.param(edit("f4", setv("aerodynamics.lift_curve_slope.axis_order", "mach")),
                 F("aerodynamics.lift_curve_slope.axis_order", "; got 'mach', expected \\['mach'\\]$"), id="axis-order-not-a-list"),
    # ---- extrapolation only with cubic interpolation
    pytest.param(edit("f4", setv("propulsion.airbreather.interpolation", "pchip")),
                 F("propulsion.airbreather.extrapolate", EXTRAPOLATE), id="extrapolate-with-pchip"),
    pytest.param(edit("f4", setv("propulsion.airbreather.interpolation", "linear")),
                 F("propulsion.airbreather.extrapolate", EXTRAPOLATE), id="extrapolate-with-linear"),
    pytest.param(edit("f4", setv("propulsion.airbreather.extrapolate", "yes")),
                 F("propulsion.airbreather.extrapolate", "; got 'yes', expected true or false$"), id="extrapolate-not-boolean"),
    # ---- wrong types
    pytest.param(edit("ssto", setv("reference.area.value", "334.73")), F("reference.area.value", "; got '334\\.73', expected a number$"),
                 id="string-for-number"),
    pytest.param(edit("ssto", setv("mass.minimum.value", True)), F("mass.minimum.value", "; got True, expected a number$"),
                 id="boolean-for-number"),
    pytest.param(edit("ssto", setv(f"{CL}.values.0.0", "-0.022")), F(f"{CL}.values", "; got '-0\\.022', expected a number$"),
                 id="string-in-table"),
    pytest.param(edit("f4", setv(f"{THRUST}.axes.altitude.values.0", False)), F(f"{THRUST}.axes.altitude.values", "; got False, expected a number$"),
                 id="boolean-in-axis"),
    pytest.param(edit("ssto", setv("reference.area", 334.73)), F("reference.area", "; got 334\\.73, expected a table"), id="quantity-without-units"),
    pytest.param(edit("f4", setv("mass", "heavy")), F("mass", "; got 'heavy', expected a table"), id="section-not-a-table"),
    pytest.param(edit("ssto", setv("propulsion.rocket.propellant", 42)), F("propulsion.rocket.propellant", "; got 42, expected a string$"),
                 id="number-for-string"),
    # ---- numbers that are finite in the file but not as numbers / in SI
    pytest.param(edit("ssto", setv("mass.maximum.value", 10**400)), F("mass.maximum.value", "; got .*, expected a finite number"),
                 id="integer-too-large-for-float"),
    pytest.param(edit("ssto", setv("mass.maximum", {"value": 1e308, "units": "t"})), F("mass.maximum.value", ": overflows; .*finite in SI"),
                 id="finite-value-overflows-in-si"),
    # ---- physical ranges (issue 17): finite numbers that make no sense
    pytest.param(edit("f4", setv("propulsion.thrust_vector_factor.value", 1e300)),
                 F("propulsion.thrust_vector_factor.value", OUT + "got 1e\\+300, expected a factor in \\(0, 1\\]"),
                 id="thrust-vector-factor-1e300"),
    pytest.param(edit("ssto", setv("propulsion.thrust_vector_factor.value", 1.25)),
                 F("propulsion.thrust_vector_factor.value", OUT + "got 1\\.25, expected a factor in \\(0, 1\\]"),
                 id="thrust-vector-factor-above-one"),
    pytest.param(edit("f4", setv("limits.alpha_max.value", 1000.0)),
                 F("limits.alpha_max.value", OUT + "got 1000\\.0, expected an angle of attack in \\[-pi/2, pi/2\\] rad \\(\\[-90, 90\\] deg\\)$"),
                 id="alpha-max-1000-rad"),
    pytest.param(edit("f4", setv("limits.alpha_min", {"value": -100.0, "units": "deg"})),
                 F("limits.alpha_min.value", ": out of range \\(-1\\.74533 rad\\); got -100\\.0, expected an angle of attack in \\[-pi/2, pi/2\\]"),
                 id="alpha-min-minus-100-deg"),
    pytest.param(edit("f4", setv("propulsion.airbreather.thrust_offset.value", 1e6)),
                 F("propulsion.airbreather.thrust_offset.value", OUT + "got 1000000\\.0, expected a thrust offset in \\[-pi/2, pi/2\\] rad"),
                 id="airbreather-thrust-offset-1e6-rad"),
    pytest.param(edit("ssto", setv("propulsion.rocket.thrust_offset.value", -2.0)),
                 F("propulsion.rocket.thrust_offset.value", OUT + "got -2\\.0, expected a thrust offset in \\[-pi/2, pi/2\\] rad"),
                 id="rocket-thrust-offset-minus-2-rad"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.specific_impulse.values.3", 0.0)),
                 F("propulsion.airbreather.specific_impulse.values",
                   ": entry not positive; got 0\\.0, expected specific impulses in \\(0, 100000\\] s"), id="airbreather-isp-table-zero"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.specific_impulse.values.0", 5e6)),
                 F("propulsion.airbreather.specific_impulse.values", ": entry out of range; got 5000000\\.0, expected specific impulses"),
                 id="airbreather-isp-table-huge"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.specific_impulse_phi_1.values.2", 1e7)),
                 F("propulsion.airbreather.specific_impulse_phi_1.values", ": entry out of range; got 10000000\\.0"),
                 id="airbreather-isp-phi-1-huge"),
    pytest.param(edit("f4", setv("propulsion.airbreather.specific_impulse.value", 1e9)),
                 F("propulsion.airbreather.specific_impulse.value", OUT + "got 1000000000\\.0, expected a specific impulse in \\(0, 100000\\] s"),
                 id="thrust-table-isp-1e9"),
    pytest.param(edit("ssto", setv("propulsion.rocket.vacuum_specific_impulse.value", 2e5)),
                 F("propulsion.rocket.vacuum_specific_impulse.value", OUT + "got 200000\\.0, expected a specific impulse"),
                 id="rocket-isp-2e5"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.low_speed_mode.specific_impulse.value", 1e300)),
                 F("propulsion.airbreather.low_speed_mode.specific_impulse.value", OUT + "got 1e\\+300"), id="low-speed-isp-1e300"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.fuel_density.value", 1e6)),
                 F("propulsion.airbreather.fuel_density.value", OUT + "got 1000000\\.0, expected a density in \\(0, 25000\\] kg/m\\^3"),
                 id="fuel-density-1e6"),
    pytest.param(edit("ssto", setv("propulsion.rocket.propellant_density", {"value": 2000.0, "units": "lb/ft^3"})),
                 F("propulsion.rocket.propellant_density.value", ": out of range \\(32036\\.9 kg/m\\^3\\); got 2000\\.0"),
                 id="propellant-density-in-lb-ft3-too-dense"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.stoichiometric_fuel_air_ratio.value", 1.5)),
                 F("propulsion.airbreather.stoichiometric_fuel_air_ratio.value", OUT + "got 1\\.5, expected a ratio in \\(0, 1\\]"),
                 id="fuel-air-ratio-above-one"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.fuel_capacity.value", 300000.0)),
                 F("propulsion.airbreather.fuel_capacity.value",
                   OUT + "got 300000\\.0, expected a mass in \\(0, 190000\\] kg: the fuel carried weighs no more than mass.maximum"),
                 id="fuel-capacity-above-maximum-mass"),
    pytest.param(edit("ssto", setv("propulsion.rocket.propellant_capacity", {"value": 500.0, "units": "t"})),
                 F("propulsion.rocket.propellant_capacity.value", ": out of range \\(500000 kg\\); got 500\\.0"),
                 id="propellant-capacity-above-maximum-mass"),
    pytest.param(edit("f4", setv("limits.altitude_max.value", 2.0e6)),
                 F("limits.altitude_max.value", OUT + "got 2000000\\.0, expected an altitude in \\(0, 1e\\+06\\] m"), id="altitude-max-2e6"),
    pytest.param(edit("ssto", setv("envelope.duct_pressure.compression_efficiency.value", 1.2)),
                 F("envelope.duct_pressure.compression_efficiency.value", OUT + "got 1\\.2, expected an efficiency in \\(0, 1\\]"),
                 id="compression-efficiency-above-one"),
    pytest.param(edit("ssto", setv("envelope.duct_pressure.psi_max.value", 0.5)),
                 F("envelope.duct_pressure.psi_max.value", OUT + "got 0\\.5, expected a compression ratio >= 1"), id="psi-max-below-one"),
    pytest.param(edit("f4", setv("aerodynamics.lift_curve_slope.axes.mach.values.0", -0.5)),
                 F("aerodynamics.lift_curve_slope.axes.mach.values", ": negative Mach number; got -0\\.5, expected Mach numbers >= 0"),
                 id="mach-axis-negative"),
    pytest.param(edit("ssto", setv("propulsion.rocket.vacuum_thrust.value", 1e300)),
                 F("propulsion.rocket.vacuum_thrust.value", OUT + "got 1e\\+300, expected a thrust of at most 6\\.22751e\\+08 N: a "
                   "thrust-to-weight ratio of at most 1000 at mass.minimum = 63502\\.9 kg"), id="rocket-thrust-1e300"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.low_speed_mode.sea_level_static_thrust.value", 1e12)),
                 F("propulsion.airbreather.low_speed_mode.sea_level_static_thrust.value", OUT + "got 1000000000000\\.0, expected a thrust"),
                 id="low-speed-thrust-1e12"),
    pytest.param(edit("f4", setv(f"{THRUST}.values.3.3", 1e20)),
                 F(f"{THRUST}.values", ": entry out of range; got 1e\\+20, expected a thrust of at most 1\\.27\\d*e\\+08 N"),
                 id="thrust-table-entry-1e20"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.equivalence_ratio.values.0", 50.0)),
                 F("propulsion.airbreather.equivalence_ratio.values", ": entry out of range; got 50\\.0, expected equivalence ratios in \\[0, 10\\]"),
                 id="equivalence-ratio-50"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.low_speed_mode.sea_level_pressure.value", 1e-300)),
                 F("propulsion.airbreather.low_speed_mode.sea_level_pressure.value", OUT + "got 1e-300, expected a sea-level pressure"),
                 id="sea-level-pressure-tiny"),
    pytest.param(edit("ssto", setv("propulsion.airbreather.low_speed_mode.sea_level_temperature.value", 28815.0)),
                 F("propulsion.airbreather.low_speed_mode.sea_level_temperature.value", OUT + "got 28815\\.0, expected a sea-level temperature"),
                 id="sea-level-temperature-100x"),
    pytest.param(edit("ssto", setv("reference.area.value", 1e300)),
                 F("reference.area", ": wing loading 6\\.35e-296\\.\\.1\\.9e-295 kg/m\\^2; got 1e\\+300, expected a reference area with a "
                   "wing loading in \\[0\\.1, 1e\\+06\\] kg/m\\^2"), id="reference-area-1e300"),
    pytest.param(edit("f4", setv("reference.area", {"value": 49.2386, "units": "ft^2"}), setv("mass.maximum.value", 2.8e7),
                      setv("mass.minimum.value", 1.3e7), setv("mass.default.value", 1.9e7)),
                 F("reference.area", ": wing loading 2\\.84e\\+06\\.\\.6\\.12e\\+06 kg/m\\^2; got 4\\.57"), id="reference-area-tiny"),
    # ---- consistency between fields (issue 17)
    pytest.param(edit("ssto", setv("envelope.q_min_airbreather.value", 100000.0)),
                 F("envelope.q_min_airbreather", "; got 100000\\.0, expected a dynamic pressure below envelope.q_max = 95760\\.5 Pa"),
                 id="q-min-above-q-max"),
    pytest.param(edit("ssto", setv("envelope.q_max.value", 23940.1)),
                 F("envelope.q_min_airbreather", "; got 23940\\.1, expected a dynamic pressure below envelope.q_max = 23940\\.1 Pa"),
                 id="q-min-equals-q-max"),
    pytest.param(edit("ssto", delete("propulsion.airbreather")),
                 F("envelope.q_min_airbreather", ": limit of an engine the vehicle does not have; got .*, expected no air-breather limit"),
                 id="q-min-without-airbreather"),
    pytest.param(edit("ssto", delete("propulsion.airbreather"), delete("envelope.q_min_airbreather")),
                 F("envelope.duct_pressure", ": limit of an engine the vehicle does not have"), id="duct-limit-without-airbreather"),
    pytest.param(edit("ssto", setv("limits.alpha_max.value", 0.3)),
                 F("limits.alpha_max", ": outside the aerodynamic table; got 0\\.3, expected an angle of attack within the alpha axis of "
                   "aerodynamics.lift_coefficient, \\[-0\\.017453, 0\\.20944\\] rad \\(the table is clamped"), id="alpha-max-beyond-aero-table"),
    pytest.param(edit("ssto", setv("limits.alpha_min.value", -0.1)),
                 F("limits.alpha_min", ": outside the aerodynamic table; got -0\\.1, expected an angle of attack within the alpha axis"),
                 id="alpha-min-beyond-aero-table"),
    pytest.param(edit("f4", setv("limits.mach_max.value", 2.5)),
                 F("limits.mach_max", ": outside the aerodynamic table; got 2\\.5, expected a Mach number within the mach axis of "
                   "aerodynamics.lift_curve_slope, up to 2"), id="mach-max-beyond-aero-table"),
]


@pytest.mark.parametrize("build, pattern", BAD)
def test_bad_vehicle_file_is_refused(tmp_path, build, pattern):
    target = build(tmp_path)
    with pytest.raises(VehicleFileError, match=pattern) as info:
        load_vehicle(target)
    message = str(info.value)
    assert "\n" not in message and "\r" not in message, message
    # the message names the file (or, for a name that is not shipped, that name)
    assert str(target) in message, message


def test_message_stays_one_line_for_a_key_with_a_newline(tmp_path):
    doc = copy.deepcopy(BASE["ssto"])
    doc["reference"]["bad\nkey"] = 1.0
    path = write(tmp_path, dumps(doc))
    with pytest.raises(VehicleFileError, match="unknown field") as info:
        load_vehicle(path)
    assert "\n" not in str(info.value), str(info.value)


def test_vehicle_file_error_is_a_value_error():
    assert issubclass(VehicleFileError, ValueError)


# --------------------------------------------------------------------------------------
# Positive tests

def test_shipped_list():
    assert {"ssto", "f4", "f4_1969"} <= set(shipped_vehicles())


@pytest.mark.parametrize("name", ["ssto", "f4", "f4_1969"])
def test_shipped_vehicle_loads(name):
    vehicle = load_vehicle(name)
    assert vehicle.name == name
    assert vehicle.title == BASE[name]["title"]
    assert Path(vehicle.source).name == f"{name}.toml"
    assert HEX64.fullmatch(vehicle.sha256), vehicle.sha256
    low, high = vehicle.mass_range
    assert 0.0 < low <= vehicle.default_mass <= high
    assert vehicle.content["format_version"] == 1
    assert vehicle.has_airbreather or vehicle.has_rocket
    # loading by path gives the same vehicle
    assert load_vehicle(Path(vehicle.source)).sha256 == vehicle.sha256


def test_shipped_propulsion_modes():
    ssto, f4 = load_vehicle("ssto"), load_vehicle("f4")
    assert ssto.has_airbreather and ssto.has_rocket
    assert f4.has_airbreather and not f4.has_rocket
    assert ssto.content["reference"]["area"] == 334.73


@pytest.mark.parametrize("name", ["ssto", "f4", "f4_1969"])
def test_sha256_stable_across_loads(tmp_path, name):
    first, second = load_vehicle(name), load_vehicle(name)
    assert first is not second
    assert first.sha256 == second.sha256
    copy_path = write(tmp_path, TEXT[name], f"copy_of_{name}.toml")
    assert load_vehicle(copy_path).sha256 == first.sha256


@pytest.mark.parametrize("name", ["ssto", "f4", "f4_1969"])
def test_writer_round_trips_and_keeps_sha256(tmp_path, name):
    text = dumps(BASE[name])
    assert tomllib.loads(text) == BASE[name]
    assert text != TEXT[name]
    assert load_vehicle(write(tmp_path, text)).sha256 == load_vehicle(name).sha256


def _reformat(text: str) -> str:
    """Same TOML data, other layout: indentation, blank lines, many comments."""
    out = ["# a comment before everything", ""]
    for line in text.splitlines():
        if line.startswith("#"):
            continue  # drop the original comments
        if line.startswith("["):
            out += ["", "", f"{line}   # section comment", "# another comment", ""]
        elif line.rstrip().endswith("}"):
            out.append(f"   {line}    # trailing comment")
        else:
            out.append(f"\t{line}")
    out += ["", "# the end", ""]
    return "\n".join(out)


@pytest.mark.parametrize("name", ["ssto", "f4"])
def test_sha256_ignores_whitespace_and_comments(tmp_path, name):
    text = _reformat(TEXT[name])
    assert text != TEXT[name]
    assert tomllib.loads(text) == BASE[name]
    assert load_vehicle(write(tmp_path, text)).sha256 == load_vehicle(name).sha256


def test_sha256_ignores_text_fields(tmp_path):
    doc = copy.deepcopy(BASE["ssto"])
    doc["title"] = "another title"
    doc["description"] = "another description"
    doc["provenance"] = {"sources": ["none"]}
    doc["mass"]["minimum"]["source"] = "another source"
    doc["reference"]["area"]["note"] = "a note"
    doc["aerodynamics"]["note"] = "another note"
    doc["aerodynamics"]["lift_coefficient"]["source"] = "another table source"
    vehicle = load_vehicle(write(tmp_path, dumps(doc)))
    assert vehicle.title == "another title"
    assert vehicle.sha256 == load_vehicle("ssto").sha256


# (base, mutation, dotted path of the normalised SI value that must not change)
SAME_SI = [
    pytest.param("ssto", setv("reference.area", {"value": 334.73 / 0.3048**2, "units": "ft^2"}), "reference.area", id="area-in-ft2"),
    pytest.param("ssto", setv("mass.maximum", {"value": 190.0, "units": "t"}), "mass.maximum", id="mass-in-tonnes"),
    pytest.param("ssto", setv("mass.default.value", 190000), "mass.default", id="integer-value"),
    pytest.param("ssto", setv("propulsion.rocket.thrust_offset.units", "deg"), "propulsion.rocket.thrust_offset", id="zero-angle-in-deg"),
    pytest.param("ssto", setv("propulsion.airbreather.low_speed_mode.sea_level_static_thrust", {"value": 1118.0, "units": "kN"}),
                 "propulsion.airbreather.low_speed_mode.sea_level_static_thrust", id="thrust-in-kN"),
    pytest.param("f4", setv("limits.altitude_max", {"value": 21.336, "units": "km"}), "limits.altitude_max", id="altitude-in-km"),
]


@pytest.mark.parametrize("base, mutate, si_path", SAME_SI)
def test_sha256_ignores_choice_of_units(tmp_path, base, mutate, si_path):
    doc = copy.deepcopy(BASE[base])
    mutate(doc)
    assert dumps(doc) != dumps(BASE[base])  # the file really differs (190000 == 190000.0 in Python)
    reference = load_vehicle(base)
    vehicle = load_vehicle(write(tmp_path, dumps(doc)))
    assert _get(vehicle.content, si_path) == _get(reference.content, si_path)
    assert vehicle.sha256 == reference.sha256


CHANGED = [
    pytest.param("ssto", setv("reference.area.value", 334.74), id="reference-area"),
    pytest.param("ssto", setv("mass.default.value", 180000.0), id="default-mass"),
    pytest.param("ssto", setv(f"{CL}.values.4.4", 0.134), id="lift-table-entry"),
    pytest.param("ssto", setv(f"{CL}.axes.alpha.values.7", 0.2095), id="axis-value"),
    pytest.param("ssto", setv("reference.area", {"value": 334.73, "units": "ft^2"}), id="same-number-other-units"),
    pytest.param("f4", setv(f"{THRUST}.values.0.0", 134380.775), id="thrust-table-entry"),
    pytest.param("f4", setv("propulsion.airbreather.extrapolate", False), id="extrapolate-flag"),
    pytest.param("f4", setv("aerodynamics.interpolation", "linear"), id="interpolation-method"),
    pytest.param("f4", setv("name", "f4_other"), id="name"),
]


@pytest.mark.parametrize("base, mutate", CHANGED)
def test_sha256_changes_when_the_model_changes(tmp_path, base, mutate):
    doc = copy.deepcopy(BASE[base])
    mutate(doc)
    vehicle = load_vehicle(write(tmp_path, dumps(doc)))
    assert HEX64.fullmatch(vehicle.sha256)
    assert vehicle.sha256 != load_vehicle(base).sha256


# --------------------------------------------------------------------------------------
# Input files (vehicle, mission and sizing files share one reader): a regular file of at
# most 1 MiB, UTF-8 with or without a byte-order mark

LOADERS = {
    "vehicle": (load_vehicle, VehicleFileError, "vehicle file", TEXT["ssto"]),
    "mission": (load_mission, MissionError, "mission file",
                resources.files("eclimb.runtime.missions").joinpath("f4.toml").read_text(encoding="utf-8")),
    "sizing": (load_sizing, SizingError, "sizing file", VEHICLES.joinpath("ssto.sizing.toml").read_text(encoding="utf-8")),
}
KINDS = sorted(LOADERS)


def _refused(kind: str, path, fragment: str) -> str:
    load, error, _, _ = LOADERS[kind]
    with pytest.raises(error) as info:
        load(path)
    message = str(info.value)
    assert type(info.value) is error and message.startswith(f"{path}: ") and fragment in message, message
    assert "\n" not in message
    return message


def _unblock_later(fifo: Path, seconds: float) -> threading.Timer:
    """Open ``fifo`` for writing after ``seconds``, so that a reader blocked in ``open`` (the
    bug this guards against) gets an empty file and the test fails instead of hanging."""
    def unblock():
        try:
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:  # no reader waiting: nothing to unblock
            pass
    timer = threading.Timer(seconds, unblock)
    timer.daemon = True
    timer.start()
    return timer


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
@pytest.mark.parametrize("kind", KINDS)
def test_a_fifo_is_refused_without_blocking(tmp_path, kind):
    fifo = tmp_path / f"pipe.{kind}.toml"
    os.mkfifo(fifo)
    timer = _unblock_later(fifo, 20.0)
    try:
        message = _refused(kind, fifo, f"is a FIFO (named pipe), not a regular file; expected a {LOADERS[kind][2]}: "
                                       "a regular file of at most 1 MiB")
    finally:
        timer.cancel()
    assert message.endswith("1 MiB")


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
@pytest.mark.parametrize("kind", KINDS)
def test_a_device_is_refused_before_it_is_read(kind):
    _refused(kind, Path("/dev/zero"), f"/dev/zero: is a character device, not a regular file; "
                                      f"expected a {LOADERS[kind][2]}: a regular file of at most 1 MiB")


@pytest.mark.parametrize("kind", KINDS)
def test_a_directory_is_refused(tmp_path, kind):
    folder = tmp_path / f"folder.{kind}.toml"
    folder.mkdir()
    _refused(kind, folder, f"is a directory, not a {LOADERS[kind][2]}")


@pytest.mark.parametrize("kind", KINDS)
def test_a_file_over_the_cap_is_refused_unread(tmp_path, kind):
    big = tmp_path / f"big.{kind}.toml"
    with open(big, "wb") as f:
        f.truncate(4 << 30)  # sparse: 4 GiB that take no space, and must not be read
    _refused(kind, big, f"is {4 << 30} bytes, over the 1 MiB limit; expected a {LOADERS[kind][2]}: "
                        "a regular file of at most 1 MiB")


@pytest.mark.parametrize("kind", KINDS)
def test_a_file_of_exactly_the_cap_is_read(tmp_path, kind):
    load, _, _, text = LOADERS[kind]
    padded = text.encode("utf-8") + b"#"
    padded += b"x" * (MAX_TOML_BYTES - len(padded) - 1) + b"\n"
    assert len(padded) == MAX_TOML_BYTES
    at_cap = tmp_path / f"at_cap.{kind}.toml"
    at_cap.write_bytes(padded)
    load(at_cap)
    over = tmp_path / f"over_cap.{kind}.toml"
    over.write_bytes(padded + b"\n")
    _refused(kind, over, f"is {MAX_TOML_BYTES + 1} bytes, over the 1 MiB limit")


def _same(kind: str, a, b) -> bool:
    if kind == "vehicle":
        return a.sha256 == b.sha256 and a.content == b.content and a.title == b.title
    if kind == "sizing":
        return dataclasses.replace(a, source="") == dataclasses.replace(b, source="")
    return a == b  # a Mission's source is not compared


@pytest.mark.parametrize("kind", KINDS)
def test_a_utf8_byte_order_mark_is_accepted(tmp_path, kind):
    """A Windows editor may begin a UTF-8 file with EF BB BF: the file loads as without it."""
    load, _, _, text = LOADERS[kind]
    plain, marked = tmp_path / f"plain.{kind}.toml", tmp_path / f"bom.{kind}.toml"
    plain.write_bytes(text.encode("utf-8"))
    marked.write_bytes(codecs.BOM_UTF8 + text.encode("utf-8"))
    assert _same(kind, load(marked), load(plain))


@pytest.mark.parametrize("kind", KINDS)
def test_after_a_byte_order_mark_errors_keep_the_files_positions(tmp_path, kind):
    load, error, _, text = LOADERS[kind]
    body = text.encode("utf-8")
    cut = body.index(b"\n") + 1  # a Latin-1 byte at the start of the second line
    bad = tmp_path / f"bad.{kind}.toml"
    bad.write_bytes(codecs.BOM_UTF8 + body[:cut] + b"\xe9" + body[cut:])
    with pytest.raises(error) as info:
        load(bad)
    assert f"at byte {3 + cut}" in str(info.value) or f"position {3 + cut}" in str(info.value), str(info.value)
    twice = tmp_path / f"twice.{kind}.toml"  # a second mark is not a mark but text: TOML refuses it
    twice.write_bytes(codecs.BOM_UTF8 * 2 + body)
    with pytest.raises(error, match="TOML"):
        load(twice)

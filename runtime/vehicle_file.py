"""Reading and validating vehicle files (TOML, format 1).

A vehicle file is human-editable TOML in which every quantity states its units:

* a quantity is an inline table ``{ value = 334.73, units = "m^2" }``, optionally
  with ``source`` / ``note`` strings;
* a table is ``{ axes = { mach = { values = [...], units = "1" }, ... },
  axis_order = ["mach", ...], values = [...], units = "..." }``; in a 2-D table
  ``values[i][j]`` is at (first axis[i], second axis[j]);
* text fields (``title``, ``description``, ``[provenance]``, ``source``) carry where
  the numbers come from.

:func:`read_vehicle_file` checks everything (missing and unknown fields, units,
axes, shapes, NaN and infinity, signs, limits) and returns the *normalised content*:
plain Python numbers and lists in SI units, with the text fields left out. That
content defines the vehicle: ``Vehicle.sha256`` hashes it, so two files that differ
only in comments, wording or the units chosen for the same numbers are the same
vehicle. The full schema is documented in ``runtime/vehicles/README.md``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, NamedTuple

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from .units import UNITS, to_si

__all__ = ["VehicleDocument", "VehicleFileError", "read_vehicle_file", "parse_vehicle"]

FORMAT = "eclimb-vehicle"
FORMAT_VERSION = 1
_TEXT_KEYS = ("source", "note")


class VehicleDocument(NamedTuple):
    """A read vehicle file: the normalised content and the text written for people."""

    content: dict
    title: str
    description: str
    provenance: dict


class VehicleFileError(ValueError):
    """A vehicle file is malformed; the message names the file, field, value and expectation."""


def show_value(value: Any) -> str:
    """A value for a one-line error message: its repr, shortened, without numpy's type
    names (``nan``, not ``np.float64(nan)``)."""
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
        value = value.item()
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."



class _Section:
    """One TOML table of the file, read field by field; unread fields are errors."""

    def __init__(self, file: str, data: Any, path: str):
        self.file = file
        self.path = path
        if not isinstance(data, dict):
            self.fail("", data, "a table (TOML [section] or { ... })")
        self.data = data
        self.used: set[str] = set()

    def where(self, key: str) -> str:
        if not key.isprintable():
            key = repr(key)  # keep every message on one line
        return f"{self.path}.{key}" if self.path and key else (self.path or key)

    def fail(self, key: str, value: Any, expected: str, problem: str = "") -> None:
        lead = f"{self.file}: field '{self.where(key)}'"
        if problem:
            lead += f": {problem}"
        raise VehicleFileError(f"{lead}; got {show_value(value)}, expected {expected}")

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, required: bool = True) -> Any:
        self.used.add(key)
        if key not in self.data:
            if required:
                raise VehicleFileError(f"{self.file}: field '{self.where(key)}' is missing")
            return None
        return self.data[key]

    def section(self, key: str, required: bool = True) -> "_Section | None":
        value = self.raw(key, required)
        if value is None:
            return None
        return _Section(self.file, value, self.where(key))

    def text(self, key: str, required: bool = True) -> str | None:
        value = self.raw(key, required)
        if value is None:
            return None
        if not isinstance(value, str):
            self.fail(key, value, "a string")
        return value

    def choice(self, key: str, options: tuple[str, ...], default: str | None = None) -> str:
        value = self.raw(key, default is None)
        if value is None:
            return default  # type: ignore[return-value]
        if value not in options:
            self.fail(key, value, "one of " + ", ".join(repr(o) for o in options))
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.raw(key, False)
        if value is None:
            return default
        if not isinstance(value, bool):
            self.fail(key, value, "true or false")
        return value

    def _number(self, key: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, value, "a number")
        try:
            value = float(value)
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            self.fail(key, value, "a finite number (no NaN or infinity)")
        return value

    def _units(self, key: str, value: Any, dimension: str) -> float:
        allowed = ", ".join(repr(u) for u in UNITS[dimension])
        if not isinstance(value, str):
            self.fail(key, value, f"a unit string ({dimension}: {allowed})")
        if value not in UNITS[dimension]:
            self.fail(key, value, f"a {dimension} unit: {allowed}", "unknown or wrong unit")
        return to_si(value, dimension)

    def quantity(self, key: str, dimension: str, *, required: bool = True, positive: bool = False,
                 nonnegative: bool = False, extra: tuple[str, ...] = ()) -> float | None:
        """Read ``{ value = x, units = "..." }`` and return x in SI."""
        sub = self.section(key, required)
        if sub is None:
            return None
        value = sub._number("value", sub.raw("value"))
        factor = sub._units("units", sub.raw("units"), dimension)
        si = value * factor
        if not math.isfinite(si):
            sub.fail("value", value, "a value that is finite in SI units", "overflows")
        if positive and not si > 0.0:
            sub.fail("value", value, "a positive value")
        if nonnegative and not si >= 0.0:
            sub.fail("value", value, "a value >= 0")
        for name in _TEXT_KEYS:
            sub.text(name, required=False)
        sub.used.update(extra)
        sub.finish()
        return si

    def table(self, key: str, axes: dict[str, str], dimension: str, *, required: bool = True,
              nonnegative: bool = False, min_points: int = 2) -> dict | None:
        """Read a 1-D or 2-D table; axes maps each axis name, in order, to its dimension."""
        sub = self.section(key, required)
        if sub is None:
            return None
        names = list(axes)
        order = sub.raw("axis_order")
        if order != names:
            sub.fail("axis_order", order, f"{names}")
        axes_sec = sub.section("axes")
        grid: dict[str, list[float]] = {}
        for name in names:
            ax = axes_sec.section(name)
            vals = ax.raw("values")
            if not isinstance(vals, list):
                ax.fail("values", vals, "a list of numbers")
            vals = [ax._number("values", v) for v in vals]
            factor = ax._units("units", ax.raw("units"), axes[name])
            vals = [v * factor for v in vals]
            if not all(math.isfinite(v) for v in vals):
                ax.fail("values", max(vals, key=abs), "values that are finite in SI units", "overflows")
            if len(vals) < min_points:
                ax.fail("values", vals, f"an axis of at least {min_points} points", "axis too short")
            if any(b <= a for a, b in zip(vals, vals[1:])):
                ax.fail("values", vals, "strictly increasing values", "axis is not monotonic")
            ax.text("note", required=False)
            ax.finish()
            grid[name] = vals
        axes_sec.finish()
        values = sub.raw("values")
        shape = tuple(len(grid[n]) for n in names)
        flat = _flatten(values, len(shape))
        if flat is None or _shape(values, len(shape)) != shape:
            sub.fail("values", values, f"a table of shape {shape} (axes {names})", "shape does not match the axes")
        factor = sub._units("units", sub.raw("units"), dimension)
        nums = [sub._number("values", v) * factor for v in flat]
        if not all(math.isfinite(v) for v in nums):
            sub.fail("values", max(flat, key=abs), "values that are finite in SI units", "overflows")
        if nonnegative and min(nums) < 0.0:
            sub.fail("values", min(nums), "values >= 0", "negative entry")
        for name in _TEXT_KEYS:
            sub.text(name, required=False)
        sub.finish()
        if len(shape) == 1:
            out_values: Any = nums
        else:
            n1 = shape[1]
            out_values = [nums[i * n1:(i + 1) * n1] for i in range(shape[0])]
        return {"axes": grid, "values": out_values}

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            key = unknown[0]
            self.fail(key, self.data[key], "no such field (known: " + ", ".join(sorted(self.used)) + ")", "unknown field")


def _shape(values: Any, ndim: int) -> tuple[int, ...] | None:
    if ndim == 1:
        return (len(values),) if isinstance(values, list) else None
    if not isinstance(values, list) or not values:
        return None
    inner = {_shape(v, ndim - 1) for v in values}
    if len(inner) != 1 or None in inner:
        return None
    return (len(values),) + inner.pop()


def _flatten(values: Any, ndim: int) -> list | None:
    if not isinstance(values, list):
        return None
    if ndim == 1:
        return values
    out: list = []
    for v in values:
        f = _flatten(v, ndim - 1)
        if f is None:
            return None
        out.extend(f)
    return out


_MACH = {"mach": "dimensionless"}


def _read_aerodynamics(sec: _Section) -> dict:
    model = sec.choice("model", ("table", "polar"))
    out: dict[str, Any] = {"model": model}
    if model == "table":
        out["interpolation"] = sec.choice("interpolation", ("pchip", "linear"), "pchip")
        ax = {"mach": "dimensionless", "alpha": "angle"}
        out["lift_coefficient"] = sec.table("lift_coefficient", ax, "dimensionless")
        out["drag_coefficient"] = sec.table("drag_coefficient", ax, "dimensionless", nonnegative=True)
    else:
        out["interpolation"] = sec.choice("interpolation", ("pchip", "linear"), "pchip")
        out["lift_curve_slope"] = sec.table("lift_curve_slope", _MACH, "per_angle")
        out["zero_lift_drag"] = sec.table("zero_lift_drag", _MACH, "dimensionless", nonnegative=True)
        out["induced_drag_factor"] = sec.table("induced_drag_factor", _MACH, "dimensionless", nonnegative=True)
    sec.text("note", required=False)
    sec.finish()
    return out


def _read_airbreather(sec: _Section) -> dict:
    model = sec.choice("model", ("thrust_table", "capture_area"))
    out: dict[str, Any] = {"model": model}
    out["fuel"] = sec.text("fuel")
    out["fuel_density"] = sec.quantity("fuel_density", "density", positive=True)
    out["fuel_capacity"] = sec.quantity("fuel_capacity", "mass", required=False, positive=True)
    out["thrust_offset"] = sec.quantity("thrust_offset", "angle")
    out["mach_max"] = sec.quantity("mach_max", "dimensionless", required=False, positive=True)
    if model == "thrust_table":
        # interpolation and extrapolation of the maximum-thrust table
        out["interpolation"] = sec.choice("interpolation", ("cubic", "pchip", "linear"))
        out["extrapolate"] = sec.boolean("extrapolate", False)
        if out["extrapolate"] and out["interpolation"] != "cubic":
            sec.fail("extrapolate", True, "false unless interpolation = 'cubic'")
        out["maximum_thrust"] = sec.table(
            "maximum_thrust", {"mach": "dimensionless", "altitude": "length"}, "force",
            min_points=4 if out["interpolation"] == "cubic" else 2)
        out["specific_impulse"] = sec.quantity("specific_impulse", "time", positive=True)
    else:
        out["interpolation"] = sec.choice("interpolation", ("pchip", "linear"), "pchip")
        out["stoichiometric_fuel_air_ratio"] = sec.quantity("stoichiometric_fuel_air_ratio", "dimensionless", positive=True)
        out["equivalence_ratio"] = sec.table("equivalence_ratio", _MACH, "dimensionless", nonnegative=True)
        out["specific_impulse"] = sec.table("specific_impulse", _MACH, "time", nonnegative=True)
        out["thrust_coefficient_phi_1"] = sec.table("thrust_coefficient_phi_1", _MACH, "area", nonnegative=True)
        out["specific_impulse_phi_1"] = sec.table("specific_impulse_phi_1", _MACH, "time", nonnegative=True)
        if min(out["specific_impulse_phi_1"]["values"]) <= 0.0:
            sec.fail("specific_impulse_phi_1.values", out["specific_impulse_phi_1"]["values"], "positive values")
        out["capture_area_alpha_coefficient"] = sec.quantity("capture_area_alpha_coefficient", "per_angle")
        ls = sec.section("low_speed_mode", required=False)
        if ls is not None:
            out["low_speed_mode"] = {
                "sea_level_static_thrust": ls.quantity("sea_level_static_thrust", "force", positive=True),
                "throttle_ratio": ls.quantity("throttle_ratio", "dimensionless", positive=True),
                "specific_impulse": ls.quantity("specific_impulse", "time", positive=True),
                "mach_blend_start": ls.quantity("mach_blend_start", "dimensionless", nonnegative=True),
                "mach_blend_end": ls.quantity("mach_blend_end", "dimensionless", positive=True),
                "sea_level_pressure": ls.quantity("sea_level_pressure", "pressure", positive=True),
                "sea_level_temperature": ls.quantity("sea_level_temperature", "temperature", positive=True),
            }
            m = out["low_speed_mode"]
            if not m["mach_blend_end"] > m["mach_blend_start"]:
                ls.fail("mach_blend_end", m["mach_blend_end"], f"a Mach number above mach_blend_start = {m['mach_blend_start']}")
            ls.text("lapse", required=False)
            ls.text("note", required=False)
            ls.finish()
        else:
            out["low_speed_mode"] = None
    sec.text("note", required=False)
    sec.finish()
    return out


def _read_rocket(sec: _Section) -> dict:
    out: dict[str, Any] = {"model": sec.choice("model", ("vacuum_thrust",))}
    out["propellant"] = sec.text("propellant")
    out["propellant_density"] = sec.quantity("propellant_density", "density", positive=True)
    out["propellant_capacity"] = sec.quantity("propellant_capacity", "mass", required=False, positive=True)
    out["vacuum_thrust"] = sec.quantity("vacuum_thrust", "force", positive=True)
    out["vacuum_specific_impulse"] = sec.quantity("vacuum_specific_impulse", "time", positive=True)
    out["nozzle_exit_area"] = sec.quantity("nozzle_exit_area", "area", nonnegative=True)
    out["thrust_offset"] = sec.quantity("thrust_offset", "angle")
    sec.text("note", required=False)
    sec.finish()
    return out


def _read_envelope(sec: _Section | None) -> dict:
    out: dict[str, Any] = {"q_max": None, "q_min_airbreather": None, "duct_pressure": None, "heating": None}
    if sec is None:
        return out
    out["q_max"] = sec.quantity("q_max", "pressure", required=False, positive=True)
    if sec.has("q_min_airbreather"):
        qmin = sec.section("q_min_airbreather")
        mach_from = qmin.raw("applies_from_mach", required=False)
        if mach_from is not None:
            mach_from = qmin._number("applies_from_mach", mach_from)
            if mach_from < 0:
                qmin.fail("applies_from_mach", mach_from, "a Mach number >= 0")
        value = sec.quantity("q_min_airbreather", "pressure", positive=True, extra=("applies_from_mach",))
        out["q_min_airbreather"] = {"value": value, "applies_from_mach": 0.0 if mach_from is None else mach_from}
        sec.used.add("q_min_airbreather")
    duct = sec.section("duct_pressure", required=False)
    if duct is not None:
        out["duct_pressure"] = {
            "limit": duct.quantity("limit", "pressure", positive=True),
            "psi_max": duct.quantity("psi_max", "dimensionless", positive=True),
            "compression_efficiency": duct.quantity("compression_efficiency", "dimensionless", positive=True),
            "heat_capacity_ratio": duct.quantity("heat_capacity_ratio", "dimensionless", positive=True),
        }
        if not 1.0 < out["duct_pressure"]["heat_capacity_ratio"] < 2.0:
            duct.fail("heat_capacity_ratio", out["duct_pressure"]["heat_capacity_ratio"], "a ratio of specific heats in (1, 2)")
        duct.text("model", required=False)
        duct.finish()
    heat = sec.section("heating", required=False)
    if heat is not None:
        out["heating"] = {
            "sutton_graves_constant": heat.quantity("sutton_graves_constant", "sutton_graves", positive=True),
            "nose_radius": heat.quantity("nose_radius", "length", positive=True),
            "limit": heat.quantity("limit", "heat_flux", positive=True),
        }
        heat.text("model", required=False)
        heat.finish()
    sec.text("note", required=False)
    sec.finish()
    return out


def parse_vehicle(data: dict, file: str = "<vehicle>") -> dict:
    """Validate a parsed vehicle document and return its normalised SI content."""
    top = _Section(file, data, "")
    fmt = top.raw("format")
    if fmt != FORMAT:
        top.fail("format", fmt, repr(FORMAT))
    version = top.raw("format_version")
    if isinstance(version, bool) or version != FORMAT_VERSION:
        top.fail("format_version", version, f"{FORMAT_VERSION} (the only version this eclimb reads)")
    name = top.text("name")
    if not name or not all(c.isalnum() or c in "_-" for c in name):
        top.fail("name", name, "a non-empty identifier of letters, digits, '_' and '-'")
    top.text("title")
    top.text("description", required=False)
    top.raw("provenance", required=False)  # free text for people; not part of the model

    out: dict[str, Any] = {"format_version": FORMAT_VERSION, "name": name}
    mass = top.section("mass")
    out["mass"] = {k: mass.quantity(k, "mass", positive=True) for k in ("minimum", "maximum", "default")}
    m = out["mass"]
    if not m["minimum"] < m["maximum"]:
        mass.fail("maximum", m["maximum"], f"a mass above mass.minimum = {m['minimum']} kg")
    if not m["minimum"] <= m["default"] <= m["maximum"]:
        mass.fail("default", m["default"], f"a mass within [{m['minimum']}, {m['maximum']}] kg")
    mass.finish()

    ref = top.section("reference")
    out["reference"] = {"area": ref.quantity("area", "area", positive=True)}
    ref.finish()

    out["aerodynamics"] = _read_aerodynamics(top.section("aerodynamics"))

    prop = top.section("propulsion")
    out["propulsion"] = {"thrust_vector_factor": prop.quantity("thrust_vector_factor", "dimensionless", positive=True)}
    ab = prop.section("airbreather", required=False)
    rk = prop.section("rocket", required=False)
    if ab is None and rk is None:
        prop.fail("airbreather", None, "at least one propulsion mode: [propulsion.airbreather] or [propulsion.rocket]")
    out["propulsion"]["airbreather"] = None if ab is None else _read_airbreather(ab)
    out["propulsion"]["rocket"] = None if rk is None else _read_rocket(rk)
    prop.finish()

    lim = top.section("limits")
    limits = {
        "alpha_min": lim.quantity("alpha_min", "angle"),
        "alpha_max": lim.quantity("alpha_max", "angle"),
        "load_factor_min": lim.quantity("load_factor_min", "dimensionless"),
        "load_factor_max": lim.quantity("load_factor_max", "dimensionless"),
        "altitude_max": lim.quantity("altitude_max", "length", positive=True),
        "mach_max": lim.quantity("mach_max", "dimensionless", required=False, positive=True),
    }
    if not limits["alpha_min"] < 0.0 < limits["alpha_max"]:
        lim.fail("alpha_min" if limits["alpha_min"] >= 0.0 else "alpha_max", (limits["alpha_min"], limits["alpha_max"]),
                 "an angle-of-attack range that brackets zero: alpha_min < 0 < alpha_max", "alpha range does not bracket zero")
    if not limits["load_factor_min"] < 1.0 < limits["load_factor_max"]:
        lim.fail("load_factor_min" if limits["load_factor_min"] >= 1.0 else "load_factor_max",
                 (limits["load_factor_min"], limits["load_factor_max"]),
                 "load_factor_min < 1 < load_factor_max (level flight must be possible)")
    out["limits"] = limits
    lim.finish()

    out["envelope"] = _read_envelope(top.section("envelope", required=False))
    top.finish()
    return out


def read_vehicle_file(path: str | Path) -> VehicleDocument:
    """Read, validate and normalise a vehicle file.

    Parameters
    ----------
    path : str or Path
        A TOML vehicle file.

    Returns
    -------
    VehicleDocument
        The normalised SI content (see the module docstring) and the text fields.

    Raises
    ------
    VehicleFileError
        For any problem, naming the file, the field, the value and what was expected.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise VehicleFileError(f"{path}: cannot read vehicle file ({exc.strerror})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise VehicleFileError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise VehicleFileError(f"{path}: not valid TOML ({exc})") from None
    content = parse_vehicle(data, str(path))
    provenance = data.get("provenance", {})
    return VehicleDocument(content, data["title"], data.get("description", ""),
                           provenance if isinstance(provenance, dict) else {"text": str(provenance)})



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
axes, shapes, NaN and infinity, signs, each field's physical range, and the fields'
consistency: minimum below maximum, q_min below q_max, the α and Mach limits inside the
aerodynamic tables) and returns the *normalised content*:
plain Python numbers and lists in SI units, with the text fields left out. That
content defines the vehicle: ``Vehicle.sha256`` hashes it, so two files that differ
only in comments, wording or the units chosen for the same numbers are the same
vehicle. The full schema is documented in ``runtime/vehicles/README.md``.
"""

from __future__ import annotations

import math
import os
import stat
import sys
from pathlib import Path
from typing import Any, NamedTuple

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from .constants import G_STANDARD
from .errors import VehicleFileError, show_value
from .units import UNITS, si_unit, to_si

__all__ = ["VehicleDocument", "VehicleFileError", "read_vehicle_file", "parse_vehicle", "read_input_file",
           "toml_text", "MAX_TOML_BYTES"]

FORMAT = "eclimb-vehicle"
FORMAT_VERSION = 1
_TEXT_KEYS = ("source", "note")

#: The largest TOML input (vehicle, mission or sizing file) read: the shipped vehicles are
#: about 20 kB, so 1 MiB is about fifty times that, and a device or a runaway file cannot fill
#: the memory. [bytes]
MAX_TOML_BYTES = 1 << 20

_FILE_TYPES = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
               (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def special_file_kind(path: str | os.PathLike) -> str | None:
    """What ``path`` is when it exists and is not a regular file ("a FIFO (named pipe)",
    "a character device", ...), else None (a regular file, or nothing there)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    if stat.S_ISREG(mode):
        return None
    return next((name for test, name in _FILE_TYPES if test(mode)), "not a regular file")


def _cap_text(cap: int) -> str:
    return f"{cap // (1 << 20)} MiB" if cap % (1 << 20) == 0 else f"{cap} bytes"


def read_input_file(path: str | os.PathLike, what: str, error: type[Exception], *, cap: int = MAX_TOML_BYTES,
                    source: str | None = None) -> bytes:
    """The bytes of a small input file, refused unless it is a regular file of at most ``cap`` bytes.

    One reader for vehicle, mission and sizing files: a FIFO, a device (``/dev/zero``), a
    socket or a directory is refused before anything is read (the file is opened without
    blocking, so a FIFO without a writer does not hang, and checked with ``fstat``), and
    no more than ``cap`` + 1 bytes are ever read.

    Parameters
    ----------
    path : str or path-like
    what : str
        What the file should be, for messages (``"vehicle file"``).
    error : type
        The exception raised (``VehicleFileError``, ``MissionError``, ``SizingError``).
    cap : int, optional
        The largest size accepted. [bytes]
    source : str, optional
        The name of the file in messages (default: ``path`` as given).

    Raises
    ------
    error
        ``<source>: no such <what>``, ``<source>: is a directory, not a <what>``, ``<source>:
        is a FIFO (named pipe), not a regular file; expected a <what>: a regular file of at
        most 1 MiB``, ``<source>: is N bytes, over the 1 MiB limit; ...`` or ``<source>:
        cannot read the <what> (<reason>)``.
    """
    name = str(path) if source is None else source
    limit = f"expected a {what}: a regular file of at most {_cap_text(cap)}"
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise error(f"{name}: no such {what}") from None
    except OSError as exc:
        if os.path.isdir(path):  # Windows refuses to open a directory
            raise error(f"{name}: is a directory, not a {what}") from None
        raise error(f"{name}: cannot read the {what} ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = next((text for test, text in _FILE_TYPES if test(info.st_mode)), "not a regular file")
            if kind == "a directory":
                raise error(f"{name}: is a directory, not a {what}")
            raise error(f"{name}: is {kind}, not a regular file; {limit}")
        if info.st_size > cap:
            raise error(f"{name}: is {info.st_size} bytes, over the {_cap_text(cap)} limit; {limit}")
        chunks, size = [], 0
        while size <= cap:  # st_size can be 0 for a file that is not (/proc) or grow while read
            try:
                chunk = os.read(fd, cap + 1 - size)
            except OSError as exc:
                raise error(f"{name}: cannot read the {what} ({exc.strerror or exc})") from None
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > cap:
            raise error(f"{name}: is over the {_cap_text(cap)} limit; {limit}")
        return b"".join(chunks)
    finally:
        os.close(fd)


def toml_text(raw: bytes) -> str:
    """UTF-8 text of a TOML file without its byte-order mark, if it has one.

    A Windows editor may write a UTF-8 byte-order mark (``EF BB BF``) first; TOML does
    not allow one, so it is dropped here. Decoding as UTF-8 before dropping it keeps the
    byte positions of a ``UnicodeDecodeError`` those of the file.
    """
    text = raw.decode("utf-8")
    return text[1:] if text.startswith("\ufeff") else text


class VehicleDocument(NamedTuple):
    """A read vehicle file: the normalised content and the text written for people."""

    content: dict
    title: str
    description: str
    provenance: dict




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
                 nonnegative: bool = False, within: tuple[float, float, str] | None = None,
                 extra: tuple[str, ...] = ()) -> float | None:
        """Read ``{ value = x, units = "..." }`` and return x in SI.

        ``within = (lo, hi, expected)``: the SI value must lie in [lo, hi] (after the sign
        checks, so a positive quantity with ``lo = 0`` is in (0, hi]); ``expected`` is what
        the message says was expected, with the range and why.
        """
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
        if within is not None and not within[0] <= si <= within[1]:
            sub.fail("value", value, within[2], "out of range" + ("" if factor == 1.0 else f" ({si:.6g} {si_unit(dimension)})"))
        for name in _TEXT_KEYS:
            sub.text(name, required=False)
        sub.used.update(extra)
        sub.finish()
        return si

    def table(self, key: str, axes: dict[str, str], dimension: str, *, required: bool = True,
              nonnegative: bool = False, positive: bool = False, within: tuple[float, float, str] | None = None,
              min_points: int = 2) -> dict | None:
        """Read a 1-D or 2-D table; axes maps each axis name, in order, to its dimension.

        Every value must be finite (and >= 0 with ``nonnegative``, > 0 with ``positive``);
        ``within = (lo, hi, expected)`` bounds every value in SI, as in :meth:`quantity`. A
        ``mach`` axis must not go below 0.
        """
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
            if name == "mach" and vals[0] < 0.0:
                ax.fail("values", vals[0], "Mach numbers >= 0", "negative Mach number")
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
        if positive and min(nums) <= 0.0:
            sub.fail("values", min(nums), "positive values" if within is None else within[2], "entry not positive")
        if within is not None:
            bad = [v for v in nums if not within[0] <= v <= within[1]]
            if bad:
                sub.fail("values", bad[0], within[2], "entry out of range")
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

# Physical ranges (SI), each with what the message says was expected and why.
_HALF_PI = math.pi / 2.0
#: Angles of attack and thrust offsets: beyond a right angle the model (thrust along the
#: flight path as T cos(α + ζ), lift from the aerodynamic tables) has no meaning.
ALPHA_RANGE = (-_HALF_PI, _HALF_PI, "an angle of attack in [-pi/2, pi/2] rad ([-90, 90] deg)")
OFFSET_RANGE = (-_HALF_PI, _HALF_PI, "a thrust offset in [-pi/2, pi/2] rad ([-90, 90] deg): the angle of the thrust line to the "
                "body axis")
#: f_V of the paper's Eq. 4 multiplies both thrust components.
THRUST_VECTOR_RANGE = (0.0, 1.0, "a factor in (0, 1]: the share of the engines' thrust the vehicle gets (f_V of Eq. 4)")
#: Specific impulses: hydrogen air-breathers reach about 8 000 s, chemical rockets 460 s.
ISP_MAX = 1.0e5
ISP_RANGE = (0.0, ISP_MAX, f"a specific impulse in (0, {ISP_MAX:g}] s (a hydrogen air-breather reaches about 8000 s, "
             "a chemical rocket 460 s)")
ISP_TABLE_RANGE = (0.0, ISP_MAX, f"specific impulses in (0, {ISP_MAX:g}] s: an engine that burns fuel "
                   "gives thrust (a hydrogen air-breather reaches about 8000 s)")
#: Fuel and propellant densities: nothing liquid or solid is denser than osmium (22 590 kg/m³).
DENSITY_MAX = 25_000.0
DENSITY_RANGE = (0.0, DENSITY_MAX, f"a density in (0, {DENSITY_MAX:g}] kg/m^3 (liquid hydrogen is 70.85, kerosene about "
                 "800; nothing is denser than osmium, 22590)")
FUEL_AIR_RANGE = (0.0, 1.0, "a ratio in (0, 1]: kg of fuel per kg of air at stoichiometry (hydrogen 0.0292, kerosene "
                  "0.068)")
#: The 1976 U.S. Standard Atmosphere ends at 1 000 km, as the missions' altitudes do.
ALTITUDE_MAX_RANGE = (0.0, 1.0e6, "an altitude in (0, 1e+06] m (the 1976 standard atmosphere ends at 1000 km)")
EFFICIENCY_RANGE = (0.0, 1.0, "an efficiency in (0, 1]")
PSI_MAX_RANGE = (1.0, math.inf, "a compression ratio >= 1 (psi = 1 + (gamma - 1)/2 M^2 is 1 at rest)")
#: Equivalence ratios: 1 is stoichiometric; a hydrogen engine runs fuel-rich to about 3 for cooling.
EQUIVALENCE_RANGE = (0.0, 10.0, "equivalence ratios in [0, 10] (1 is stoichiometric; hydrogen engines run to about 3)")
#: The low-speed lapse is normalised by these sea-level values (US76: 101325 Pa, 288.15 K).
SEA_LEVEL_PRESSURE_RANGE = (5.0e4, 2.0e5, "a sea-level pressure in [50000, 200000] Pa (US76: 101325 Pa)")
SEA_LEVEL_TEMPERATURE_RANGE = (150.0, 400.0, "a sea-level temperature in [150, 400] K (US76: 288.15 K)")
#: The largest thrust-to-weight ratio at mass.minimum: rockets lift off at 1.2 to 5, a
#: missile's boost reaches about 100.
THRUST_TO_WEIGHT_MAX = 1000.0
#: Wing loadings (mass over reference area) accepted: a human-powered aircraft has about
#: 2 kg/m^2, a re-entry capsule 300, a missile 20 000.
WING_LOADING_RANGE = (0.1, 1.0e6)


def _thrust_range(mass_min: float) -> tuple[float, float, str]:
    top = THRUST_TO_WEIGHT_MAX * G_STANDARD * mass_min
    return (-math.inf, top, f"a thrust of at most {top:.6g} N: a thrust-to-weight ratio of at most "
            f"{THRUST_TO_WEIGHT_MAX:g} at mass.minimum = {mass_min:g} kg")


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


def _capacity_range(mass_max: float) -> tuple[float, float, str]:
    return (0.0, mass_max, f"a mass in (0, {mass_max:g}] kg: the fuel carried weighs no more than mass.maximum")


def _read_airbreather(sec: _Section, mass: dict) -> dict:
    mass_max = mass["maximum"]
    model = sec.choice("model", ("thrust_table", "capture_area"))
    out: dict[str, Any] = {"model": model}
    out["fuel"] = sec.text("fuel")
    out["fuel_density"] = sec.quantity("fuel_density", "density", positive=True, within=DENSITY_RANGE)
    out["fuel_capacity"] = sec.quantity("fuel_capacity", "mass", required=False, positive=True,
                                        within=_capacity_range(mass_max))
    out["thrust_offset"] = sec.quantity("thrust_offset", "angle", within=OFFSET_RANGE)
    out["mach_max"] = sec.quantity("mach_max", "dimensionless", required=False, positive=True)
    if model == "thrust_table":
        # interpolation and extrapolation of the maximum-thrust table
        out["interpolation"] = sec.choice("interpolation", ("cubic", "pchip", "linear"))
        out["extrapolate"] = sec.boolean("extrapolate", False)
        if out["extrapolate"] and out["interpolation"] != "cubic":
            sec.fail("extrapolate", True, "false unless interpolation = 'cubic'")
        out["maximum_thrust"] = sec.table(
            "maximum_thrust", {"mach": "dimensionless", "altitude": "length"}, "force",
            within=_thrust_range(mass["minimum"]), min_points=4 if out["interpolation"] == "cubic" else 2)
        out["specific_impulse"] = sec.quantity("specific_impulse", "time", positive=True, within=ISP_RANGE)
    else:
        out["interpolation"] = sec.choice("interpolation", ("pchip", "linear"), "pchip")
        out["stoichiometric_fuel_air_ratio"] = sec.quantity("stoichiometric_fuel_air_ratio", "dimensionless", positive=True,
                                                            within=FUEL_AIR_RANGE)
        out["equivalence_ratio"] = sec.table("equivalence_ratio", _MACH, "dimensionless", nonnegative=True,
                                             within=EQUIVALENCE_RANGE)
        out["specific_impulse"] = sec.table("specific_impulse", _MACH, "time", positive=True, within=ISP_TABLE_RANGE)
        out["thrust_coefficient_phi_1"] = sec.table("thrust_coefficient_phi_1", _MACH, "area", nonnegative=True)
        out["specific_impulse_phi_1"] = sec.table("specific_impulse_phi_1", _MACH, "time", nonnegative=True)
        if min(out["specific_impulse_phi_1"]["values"]) <= 0.0:
            sec.fail("specific_impulse_phi_1.values", out["specific_impulse_phi_1"]["values"], "positive values")
        if max(out["specific_impulse_phi_1"]["values"]) > ISP_MAX:
            sec.fail("specific_impulse_phi_1.values", max(out["specific_impulse_phi_1"]["values"]), ISP_TABLE_RANGE[2],
                     "entry out of range")
        out["capture_area_alpha_coefficient"] = sec.quantity("capture_area_alpha_coefficient", "per_angle")
        ls = sec.section("low_speed_mode", required=False)
        if ls is not None:
            out["low_speed_mode"] = {
                "sea_level_static_thrust": ls.quantity("sea_level_static_thrust", "force", positive=True,
                                                       within=_thrust_range(mass["minimum"])),
                "throttle_ratio": ls.quantity("throttle_ratio", "dimensionless", positive=True),
                "specific_impulse": ls.quantity("specific_impulse", "time", positive=True, within=ISP_RANGE),
                "mach_blend_start": ls.quantity("mach_blend_start", "dimensionless", nonnegative=True),
                "mach_blend_end": ls.quantity("mach_blend_end", "dimensionless", positive=True),
                "sea_level_pressure": ls.quantity("sea_level_pressure", "pressure", positive=True,
                                                  within=SEA_LEVEL_PRESSURE_RANGE),
                "sea_level_temperature": ls.quantity("sea_level_temperature", "temperature", positive=True,
                                                     within=SEA_LEVEL_TEMPERATURE_RANGE),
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


def _read_rocket(sec: _Section, mass: dict) -> dict:
    mass_max = mass["maximum"]
    out: dict[str, Any] = {"model": sec.choice("model", ("vacuum_thrust",))}
    out["propellant"] = sec.text("propellant")
    out["propellant_density"] = sec.quantity("propellant_density", "density", positive=True, within=DENSITY_RANGE)
    out["propellant_capacity"] = sec.quantity("propellant_capacity", "mass", required=False, positive=True,
                                              within=_capacity_range(mass_max))
    out["vacuum_thrust"] = sec.quantity("vacuum_thrust", "force", positive=True, within=_thrust_range(mass["minimum"]))
    out["vacuum_specific_impulse"] = sec.quantity("vacuum_specific_impulse", "time", positive=True, within=ISP_RANGE)
    out["nozzle_exit_area"] = sec.quantity("nozzle_exit_area", "area", nonnegative=True)
    out["thrust_offset"] = sec.quantity("thrust_offset", "angle", within=OFFSET_RANGE)
    sec.text("note", required=False)
    sec.finish()
    return out


def _read_envelope(sec: _Section | None, has_airbreather: bool) -> dict:
    out: dict[str, Any] = {"q_max": None, "q_min_airbreather": None, "duct_pressure": None, "heating": None}
    if sec is None:
        return out
    out["q_max"] = sec.quantity("q_max", "pressure", required=False, positive=True)
    for key in ("q_min_airbreather", "duct_pressure"):
        if sec.has(key) and not has_airbreather:
            sec.fail(key, sec.data[key], "no air-breather limit on a vehicle without [propulsion.airbreather] "
                     "(it would be ignored)", "limit of an engine the vehicle does not have")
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
        if out["q_max"] is not None and not value < out["q_max"]:
            sec.fail("q_min_airbreather", value, f"a dynamic pressure below envelope.q_max = {out['q_max']:g} Pa (the "
                     "air-breather's corridor from q_min_airbreather to q_max would be empty)")
    duct = sec.section("duct_pressure", required=False)
    if duct is not None:
        out["duct_pressure"] = {
            "limit": duct.quantity("limit", "pressure", positive=True),
            "psi_max": duct.quantity("psi_max", "dimensionless", positive=True, within=PSI_MAX_RANGE),
            "compression_efficiency": duct.quantity("compression_efficiency", "dimensionless", positive=True,
                                                    within=EFFICIENCY_RANGE),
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


def _check_limits_inside_tables(lim: _Section, limits: dict, aero: dict) -> None:
    """The α and Mach limits inside the aerodynamic tables, which are clamped at their edges:
    beyond them the coefficients would be held at the edge's values, not modelled."""
    tables = [(name, aero[name]) for name in ("lift_coefficient", "drag_coefficient", "lift_curve_slope",
                                              "zero_lift_drag", "induced_drag_factor") if name in aero]
    for name, table in tables:
        where = f"aerodynamics.{name}"
        alpha = table["axes"].get("alpha")
        if alpha is not None:
            for key, inside in (("alpha_min", limits["alpha_min"] >= alpha[0]), ("alpha_max", limits["alpha_max"] <= alpha[-1])):
                if not inside:
                    lim.fail(key, limits[key], f"an angle of attack within the alpha axis of {where}, "
                             f"[{alpha[0]:g}, {alpha[-1]:g}] rad (the table is clamped at its edges, not extrapolated)",
                             "outside the aerodynamic table")
        mach = table["axes"]["mach"]
        if limits["mach_max"] is not None and limits["mach_max"] > mach[-1]:
            lim.fail("mach_max", limits["mach_max"], f"a Mach number within the mach axis of {where}, up to "
                     f"{mach[-1]:g} (the table is clamped at its edges, not extrapolated)", "outside the aerodynamic table")


def parse_vehicle(data: dict, file: str = "<vehicle>") -> dict:
    """Validate a parsed vehicle document and return its normalised SI content."""
    top = _Section(file, data, "")
    fmt = top.raw("format")
    if fmt != FORMAT:
        top.fail("format", fmt, repr(FORMAT))
    version = top.raw("format_version")
    if type(version) is not int or version != FORMAT_VERSION:  # not True (== 1 in Python), nor 1.0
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
    low, high = WING_LOADING_RANGE
    loading = (m["minimum"] / out["reference"]["area"], m["maximum"] / out["reference"]["area"])
    if not (low <= loading[0] and loading[1] <= high):
        ref.fail("area", out["reference"]["area"], f"a reference area with a wing loading in [{low:g}, {high:g}] kg/m^2 "
                 f"over mass.minimum..mass.maximum (a human-powered aircraft has about 2, a missile 20000)",
                 f"wing loading {loading[0]:.3g}..{loading[1]:.3g} kg/m^2")
    ref.finish()

    out["aerodynamics"] = _read_aerodynamics(top.section("aerodynamics"))

    prop = top.section("propulsion")
    out["propulsion"] = {"thrust_vector_factor": prop.quantity("thrust_vector_factor", "dimensionless", positive=True,
                                                               within=THRUST_VECTOR_RANGE)}
    ab = prop.section("airbreather", required=False)
    rk = prop.section("rocket", required=False)
    if ab is None and rk is None:
        prop.fail("airbreather", None, "at least one propulsion mode: [propulsion.airbreather] or [propulsion.rocket]")
    out["propulsion"]["airbreather"] = None if ab is None else _read_airbreather(ab, m)
    out["propulsion"]["rocket"] = None if rk is None else _read_rocket(rk, m)
    prop.finish()

    lim = top.section("limits")
    limits = {
        "alpha_min": lim.quantity("alpha_min", "angle", within=ALPHA_RANGE),
        "alpha_max": lim.quantity("alpha_max", "angle", within=ALPHA_RANGE),
        "load_factor_min": lim.quantity("load_factor_min", "dimensionless"),
        "load_factor_max": lim.quantity("load_factor_max", "dimensionless"),
        "altitude_max": lim.quantity("altitude_max", "length", positive=True, within=ALTITUDE_MAX_RANGE),
        "mach_max": lim.quantity("mach_max", "dimensionless", required=False, positive=True),
    }
    if not limits["alpha_min"] < 0.0 < limits["alpha_max"]:
        lim.fail("alpha_min" if limits["alpha_min"] >= 0.0 else "alpha_max", (limits["alpha_min"], limits["alpha_max"]),
                 "an angle-of-attack range that brackets zero: alpha_min < 0 < alpha_max", "alpha range does not bracket zero")
    if not limits["load_factor_min"] < 1.0 < limits["load_factor_max"]:
        lim.fail("load_factor_min" if limits["load_factor_min"] >= 1.0 else "load_factor_max",
                 (limits["load_factor_min"], limits["load_factor_max"]),
                 "load_factor_min < 1 < load_factor_max (level flight must be possible)")
    _check_limits_inside_tables(lim, limits, out["aerodynamics"])
    out["limits"] = limits
    lim.finish()

    out["envelope"] = _read_envelope(top.section("envelope", required=False), ab is not None)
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
        For any problem, naming the file, the field, the value and what was expected;
        also for a path that is not a regular file (a directory, FIFO or device) or is
        over 1 MiB (:func:`read_input_file`). A UTF-8 byte-order mark is allowed.
    """
    path = Path(path)
    raw = read_input_file(path, "vehicle file", VehicleFileError)
    try:
        data = tomllib.loads(toml_text(raw))
    except UnicodeDecodeError as exc:
        raise VehicleFileError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise VehicleFileError(f"{path}: not valid TOML ({exc})") from None
    content = parse_vehicle(data, str(path))
    provenance = data.get("provenance", {})
    return VehicleDocument(content, data["title"], data.get("description", ""),
                           provenance if isinstance(provenance, dict) else {"text": str(provenance)})



"""Sizing closure: the take-off gross mass of a vehicle, sized around its ascent.

The vehicle synthesis loop of the paper (Fig. 2) needs, for each candidate vehicle, the
fuel mass and volume of its ascent. Here that is one table flight, and the candidate's
gross mass W0 closes

    W0 = m_empty(W0, V_fuel) + m_payload + m_fuel(W0, K),
    m_empty = m_fixed + a W0 + b V_fuel + c V_payload,

with a the structure fraction, b the empty mass per m³ of propellant (tanks, insulation,
and the structure and thermal protection that grow with the wetted area around them) and
c the same per m³ of payload bay. The coefficients of a vehicle sit beside it in
``<vehicle>.sizing.toml`` with their sources.

Why one table serves every W0
-----------------------------
The candidates are the table's vehicle scaled at fixed wing loading W0/S and thrust
loading T/W0 (:func:`scaled_model`): S, the installed thrust, the engine flows and the
air-breather's capture area all grow by s = W0/W0_ref, with W0_ref the mission's take-off
mass. In the point-mass equations the vehicle appears only through forces per unit mass
and flows per unit mass, so the scaled vehicle at mass s·m has the same accelerations as
the table's at m, its fuel and volume flows are s times larger, and the same guidance
(indexed by m/s) flies the same trajectory. So the ascent's fuel and volume are s times
the reference flight's, at every W0: one flight per K, and the table needs no mass axis
beyond its own. ``tests/runtime/test_sizing.py`` checks this on the equations of motion.

What breaks it: anything that does not scale with S. The Sutton–Graves heating limit
depends on the nose radius, which is held at the vehicle file's value here (a nose
sized for its heating, not scaled with the body); a nose radius that grows with the
vehicle's length (√s) would lower the heating limit by s^(-1/4) and needs a table built
for each size. The payload volume adds empty mass but nothing to the drag (the reference
area scales with W0 alone).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from .errors import SizingError, VehicleFileError, show_value
from .vehicle import SIZING_SUFFIX, names_a_file
from .vehicle_file import _Section, read_input_file, toml_text
from .vehicle_model import VehicleModel

__all__ = ["CLOSURE_STATUS", "Sizing", "SizingError", "close_vehicle", "load_sizing", "scaled_model"]

FORMAT = "eclimb-sizing"
FORMAT_VERSION = 1

#: ``status`` of one K of a closure.
CLOSURE_STATUS = {
    "closed": "W0 found; the residual is below the tolerance",
    "does_not_close": "fuel fraction >= 1 - empty fraction: no W0 closes",
    "not_converged": "the iteration stopped at max_iterations above the tolerance",
    "ascent_failed": "the ascent did not reach its end (its reason in ascent_status)",
}


@dataclass(frozen=True)
class Sizing:
    """Empty-mass coefficients of a vehicle (a ``.sizing.toml`` file).

    Attributes
    ----------
    vehicle : str
        The vehicle they size (its table's ``vehicle``).
    fixed_mass : float
        Empty mass that does not scale. [kg]
    structure_fraction : float
        Empty mass per kg of take-off gross mass (a). [1]
    propellant_volume_mass : float
        Empty mass per m³ of propellant (b). [kg m-3]
    payload_volume_mass : float
        Empty mass per m³ of payload (c). [kg m-3]
    reference_payload_mass, reference_payload_volume : float
        The payload the coefficients were set with (the CLI's default). [kg], [m3]
    source : str
        Where they came from.
    """

    vehicle: str
    fixed_mass: float
    structure_fraction: float
    propellant_volume_mass: float
    payload_volume_mass: float
    reference_payload_mass: float
    reference_payload_volume: float
    source: str = "<sizing>"

    def empty_mass(self, gross_mass, fuel_volume, payload_volume):
        """m_empty = m_fixed + a W0 + b V_fuel + c V_payload. [kg]

        Parameters
        ----------
        gross_mass : array_like
            Take-off gross mass W0. [kg]
        fuel_volume : array_like
            Propellant volume of the ascent. [m3]
        payload_volume : array_like
            [m3]
        """
        return (self.fixed_mass + self.structure_fraction * np.asarray(gross_mass)
                + self.propellant_volume_mass * np.asarray(fuel_volume)
                + self.payload_volume_mass * np.asarray(payload_volume))


def _parse(data: dict, file: str) -> Sizing:
    sec = _Section(file, data, "")
    if sec.raw("format") != FORMAT:
        sec.fail("format", data.get("format"), repr(FORMAT))
    version = sec.raw("format_version")
    if type(version) is not int or version != FORMAT_VERSION:  # not True (== 1 in Python), nor 1.0
        sec.fail("format_version", version, f"{FORMAT_VERSION} (the only version this eclimb reads)")
    vehicle = sec.text("vehicle")
    sec.text("title", required=False)
    em = sec.section("empty_mass")
    fixed = em.quantity("fixed", "mass", nonnegative=True)
    a = em.quantity("structure_fraction", "dimensionless", nonnegative=True)
    if not a < 1.0:
        em.fail("structure_fraction", a, "a fraction below 1")
    b = em.quantity("propellant_volume", "density", nonnegative=True)
    c = em.quantity("payload_volume", "density", nonnegative=True)
    em.finish()
    pay = sec.section("reference_payload")
    pm = pay.quantity("mass", "mass", positive=True)
    pv = pay.quantity("volume", "volume", nonnegative=True)
    pay.finish()
    sec.finish()
    return Sizing(vehicle, fixed, a, b, c, pm, pv, file)


def load_sizing(name_or_path: str | Path) -> Sizing:
    """A vehicle's sizing coefficients: a shipped vehicle's (by name) or a file's.

    Parameters
    ----------
    name_or_path : str or Path
        A shipped vehicle's name (its ``<name>.sizing.toml``) or the path of a sizing file.

    Returns
    -------
    Sizing

    Raises
    ------
    SizingError
        No such file, or a malformed one (naming the field, the value and the expectation).
    """
    text = str(name_or_path)
    path = Path(text)
    if not names_a_file(name_or_path):
        folder = resources.files("eclimb.runtime.vehicles")
        shipped = sorted(p.name[:-len(SIZING_SUFFIX)] for p in folder.iterdir() if p.name.endswith(SIZING_SUFFIX))
        if text not in shipped:
            raise SizingError(f"vehicle {text!r} has no shipped sizing file (shipped: {', '.join(shipped)}); "
                              f"pass a sizing file's path")
        path = Path(str(folder.joinpath(text + SIZING_SUFFIX)))
    raw = read_input_file(path, "sizing file", SizingError)
    try:
        data = tomllib.loads(toml_text(raw))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise SizingError(f"{path}: not a valid TOML sizing file ({str(exc).splitlines()[0]})") from None
    try:
        return _parse(data, str(path))
    except VehicleFileError as exc:
        raise SizingError(str(exc)) from None


def scaled_model(model: VehicleModel, scale: float) -> VehicleModel:
    """The vehicle ``scale`` times the size at the same wing and thrust loading.

    Parameters
    ----------
    model : VehicleModel
    scale : float
        s = W0 / W0_ref, > 0. [1]

    Returns
    -------
    VehicleModel
        Reference area, air-breather thrust (table, capture area, low-speed thrust) and
        rocket thrust and exit area times s; everything per unit area or mass (aerodynamic
        coefficients, Isp, equivalence ratio, limits, nose radius) unchanged. At mass s·m
        it has the accelerations of ``model`` at m, and s times its flows.
    """
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0.0):
        raise SizingError(f"scale={show_value(scale)}: expected a finite number > 0")
    s = float(scale)

    def t1(t):
        return t._replace(y=t.y * s, d=t.d * s)

    def t2(t):
        return t._replace(values=t.values * s, dy=t.dy * s, coef=t.coef * s)

    return model._replace(area=model.area * s, ab_thrust=t2(model.ab_thrust),
                          ab_thrust_coefficient=t1(model.ab_thrust_coefficient), ls_thrust=model.ls_thrust * s,
                          rk_vacuum_thrust=model.rk_vacuum_thrust * s, rk_exit_area=model.rk_exit_area * s)


def _number(name: str, value: Any, expected: str, ok) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise SizingError(f"{name}={show_value(value)}: expected {expected}") from None
    if not (math.isfinite(x) and ok(x)):
        raise SizingError(f"{name}={show_value(value)}: expected {expected}")
    return x


def _K_values(K: Any, table: xr.Dataset) -> np.ndarray:
    try:
        k = np.atleast_1d(np.asarray(K, dtype=np.float64))
    except (TypeError, ValueError):
        raise SizingError(f"K={show_value(K)}: expected a number or an array of numbers [kg/m^3]") from None
    lo, hi = float(table["K"].values[0]), float(table["K"].values[-1])
    if k.ndim != 1 or k.size == 0:
        raise SizingError(f"K={show_value(K)}: expected a number or a 1-D array of numbers")
    bad = ~(np.isfinite(k) & (k >= lo) & (k <= hi))
    if bad.any():
        raise SizingError(f"K={show_value(k[bad][0])}: expected a value within the table's K range "
                          f"{lo:g}..{hi:g} kg/m^3")
    if np.unique(k).size != k.size:
        raise SizingError(f"K={show_value(K)}: expected distinct values")
    return k


def _solve(residual, W0: float, tolerance: float, max_iterations: int) -> tuple[float, float, int]:
    """Secant iteration on residual(W) = 0 from W0, its first step the fixed point
    W ← W + residual(W). Returns (W, residual, iterations)."""
    r0 = residual(W0)
    W1 = W0 + r0
    for it in range(1, max_iterations + 1):
        if not W1 > 0.0:
            return W1, math.nan, it
        r1 = residual(W1)
        if abs(r1) <= tolerance:
            return W1, r1, it
        slope = (r1 - r0) / (W1 - W0)
        W0, r0 = W1, r1
        W1 = W1 - r1 / slope if slope != 0.0 else W1 + r1
    return W0, r0, max_iterations  # the last iterate whose residual is known


def close_vehicle(table, payload_mass_kg: float, payload_volume_m3: float, K, sizing=None, *, mission=None,
                  tolerance: float = 0.1, max_iterations: int = 50, settings: dict | None = None) -> xr.Dataset:
    """Close the take-off gross mass of the table's vehicle, scaled, around a payload.

    For each K the vehicle's mission is flown with the table (the table's vehicle at the
    mission's take-off mass W0_ref); its fuel mass and volume per kg of take-off mass
    hold at any W0 (module docstring), and W0 is iterated (secant, from W0_ref) until
    ``W0 = m_empty + m_payload + m_fuel`` to within ``tolerance``.

    Parameters
    ----------
    table : str, path, xarray.Dataset or Guidance
        As for :func:`~eclimb.runtime.flight.fly`.
    payload_mass_kg : float
        Payload mass, > 0. [kg]
    payload_volume_m3 : float
        Payload volume, >= 0. [m3]
    K : float or array_like
        Fuel-volume weights to close at, within the table's K range. [kg m-3]
    sizing : Sizing, str or path, optional
        The empty-mass coefficients; by default the vehicle's shipped ``.sizing.toml``.
    mission : Mission, str, path or dict, optional
        The ascent (its K is replaced by each K); by default the vehicle's mission.
    tolerance : float, optional
        Largest |W0 − (m_empty + m_payload + m_fuel)| accepted, > 0. [kg]
    max_iterations : int, optional
    settings : dict, optional
        :class:`~eclimb.runtime.flight.FlightSettings` of the flights.

    Returns
    -------
    xarray.Dataset
        Over ``K``: ``gross_mass``, ``empty_mass``, ``fuel_mass``, ``fuel_volume``,
        ``iterations``, ``converged``, ``residual``, ``status`` (:data:`CLOSURE_STATUS`),
        ``ascent_status``, ``fuel_fraction``, ``empty_fraction`` (a + b V_fuel/W0),
        ``closure_margin`` (1 − fuel fraction − empty fraction; the vehicle closes only
        where it is > 0), ``scale`` (W0/W0_ref), ``reference_area`` and ``ascent_time``.
        NaN where the vehicle does not close. The inputs and coefficients in the attributes.

    Raises
    ------
    SizingError
        Bad inputs (naming the argument and the value), or a sizing file for another vehicle.
    MissionError, TableError
        As :func:`~eclimb.runtime.flight.fly` for the mission and the table.
    """
    from .flight import _as_mission, _prepare, fly_batch
    from .guide import Guidance

    gd = table if isinstance(table, Guidance) else Guidance(table)
    name = gd.table.attrs["vehicle"]
    payload = _number("payload_mass_kg", payload_mass_kg, "a payload mass > 0 [kg]", lambda x: x > 0.0)
    payload_volume = _number("payload_volume_m3", payload_volume_m3, "a payload volume >= 0 [m^3]", lambda x: x >= 0.0)
    tol = _number("tolerance", tolerance, "a mass tolerance > 0 [kg]", lambda x: x > 0.0)
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, int) or max_iterations < 1:
        raise SizingError(f"max_iterations={show_value(max_iterations)}: expected an integer >= 1")
    k = _K_values(K, gd.table)
    if sizing is None:
        sizing = load_sizing(name)
    elif not isinstance(sizing, Sizing):
        sizing = load_sizing(sizing)
    if sizing.vehicle != name:
        raise SizingError(f"{sizing.source}: vehicle={sizing.vehicle!r}: the table is for vehicle {name!r}")
    base = _as_mission(mission, gd.table)
    W_ref = base.start.mass_kg
    missions = [base.replace(K_kg_m3=float(x)) for x in k]
    # a mission, table or vehicle the flights refuse is an error of the call, not of each K
    _prepare(gd, missions[0], None, None, "auto", settings)
    flights = fly_batch(gd, missions, settings=settings)
    area_ref = gd.vehicle(name).model.area

    n = k.size
    out = {key: np.full(n, np.nan) for key in ("gross_mass", "empty_mass", "fuel_mass", "fuel_volume", "residual",
                                               "fuel_fraction", "empty_fraction", "closure_margin", "scale",
                                               "reference_area", "ascent_time")}
    iterations = np.zeros(n, dtype=np.int32)
    converged = np.zeros(n, dtype=bool)
    status = np.empty(n, dtype=object)
    ascent = np.asarray(flights["status"].values, dtype=object)
    for i in range(n):
        if ascent[i] != "ok":
            status[i] = "ascent_failed"
            continue
        f = float(flights["fuel_used"][i]) / W_ref  # fuel per kg of take-off mass [1]
        v = float(flights["fuel_volume_used"][i]) / W_ref  # propellant volume per kg [m3 kg-1]
        e = sizing.structure_fraction + sizing.propellant_volume_mass * v
        out["fuel_fraction"][i], out["empty_fraction"][i] = f, e
        out["closure_margin"][i] = 1.0 - f - e
        out["ascent_time"][i] = float(flights["final_time"][i])
        if not 1.0 - f - e > 0.0:
            status[i] = "does_not_close"
            continue

        def residual(W, f=f, v=v):
            return float(sizing.empty_mass(W, v * W, payload_volume)) + payload + f * W - W

        W, r, it = _solve(residual, W_ref, tol, max_iterations)
        iterations[i] = it
        out["residual"][i] = r
        if not abs(r) <= tol:
            status[i] = "not_converged"
            continue
        converged[i] = True
        status[i] = "closed"
        out["gross_mass"][i] = W
        out["fuel_mass"][i] = f * W
        out["fuel_volume"][i] = v * W
        out["empty_mass"][i] = float(sizing.empty_mass(W, v * W, payload_volume))
        out["scale"][i] = W / W_ref
        out["reference_area"][i] = area_ref * W / W_ref

    meta = {
        "gross_mass": ("kg", "take-off gross mass W0"),
        "empty_mass": ("kg", "empty mass m_fixed + a W0 + b V_fuel + c V_payload"),
        "fuel_mass": ("kg", "fuel (both engines' propellant) burnt on the ascent"),
        "fuel_volume": ("m3", "propellant volume of the ascent"),
        "residual": ("kg", "W0 - (empty + payload + fuel) at the last iterate"),
        "fuel_fraction": ("1", "ascent fuel per kg of take-off mass"),
        "empty_fraction": ("1", "a + b V_fuel / W0: the empty mass that grows with W0, per kg"),
        "closure_margin": ("1", "1 - fuel fraction - empty fraction (the vehicle closes only where > 0)"),
        "scale": ("1", "W0 / W0_ref: the factor on wing area and thrust"),
        "reference_area": ("m2", "reference (wing) area of the closed vehicle"),
        "ascent_time": ("s", "time of the ascent"),
    }
    data = {key: ("K", out[key], {"units": u, "long_name": ln}) for key, (u, ln) in meta.items()}
    data["iterations"] = ("K", iterations, {"units": "1", "long_name": "secant iterations on W0"})
    data["converged"] = ("K", converged, {"units": "1", "long_name": "closed to within the tolerance (1) or not (0)"})
    meanings = "; ".join(f"{key}: {text}" for key, text in CLOSURE_STATUS.items())
    data["status"] = ("K", status.astype(str), {"long_name": "closure status", "flag_meanings": meanings})
    data["ascent_status"] = ("K", ascent.astype(str), {"long_name": "status of the ascent flown (eclimb.fly)"})
    attrs = {
        "vehicle": name, "table_sha256": gd.table_sha256, "mission": base.source,
        "payload_mass": payload, "payload_volume": payload_volume, "reference_gross_mass": W_ref,
        "reference_area_at_reference_mass": area_ref, "tolerance": tol, "sizing": sizing.source,
        "fixed_mass": sizing.fixed_mass, "structure_fraction": sizing.structure_fraction,
        "propellant_volume_mass": sizing.propellant_volume_mass, "payload_volume_mass": sizing.payload_volume_mass,
    }
    # the CF global attributes, then these, each number with a <name>_units attribute
    from .outputs import CLOSURE_SUMMARY_UNITS, cf_attributes, with_units

    title = f"Closure of {name} around a {payload:g} kg, {payload_volume:g} m3 payload over K"
    attrs = {**cf_attributes(title, "eclimb.close_vehicle"), **with_units(attrs, CLOSURE_SUMMARY_UNITS)}
    return xr.Dataset(data, coords={"K": ("K", k, {"units": "kg m-3", "long_name": "fuel-volume weight"})},
                      attrs=attrs)

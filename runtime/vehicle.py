"""Vehicle model: aerodynamics, air-breather, rocket, limits (METHOD.md §4, §6).

A :class:`Vehicle` is loaded from a vehicle file (:func:`load_vehicle`) and holds, for
the numerical kernels, a :class:`VehicleModel`: a NamedTuple of floats, integer model
codes and table NamedTuples, with no Python objects inside. The physics functions of
this module take that model and arrays, so a JIT can compile them unchanged; the
``Vehicle`` methods only delegate to them.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .atmosphere import AtmosphereState
from .constants import G_STANDARD
from .interpolation import Table1D, Table2D, interp1d, interp2d, table1d, table2d
from .errors import VehicleFileError
from .vehicle_file import read_vehicle_file

__all__ = [
    "Vehicle",
    "VehicleModel",
    "load_vehicle",
    "shipped_vehicles",
    "aerodynamic_coefficients",
    "airbreather_max_thrust",
    "rocket_max_thrust",
    "duct_pressure",
    "stagnation_heating",
]

#: Model codes in VehicleModel.
AERO_TABLE, AERO_POLAR = 0, 1
NONE, AIRBREATHER_THRUST_TABLE, AIRBREATHER_CAPTURE_AREA = -1, 0, 1
ROCKET_VACUUM_THRUST = 0


class VehicleModel(NamedTuple):
    """Everything the kernels need about a vehicle, in SI (see the vehicle-file schema)."""

    area: float
    thrust_vector_factor: float
    aero_model: int
    lift: Table2D
    drag: Table2D
    lift_slope: Table1D
    zero_lift_drag: Table1D
    induced_drag: Table1D
    ab_model: int
    ab_thrust: Table2D
    ab_isp: float
    ab_equivalence: Table1D
    ab_isp_schedule: Table1D
    ab_thrust_coefficient: Table1D
    ab_isp_phi_1: Table1D
    ab_fuel_air: float
    ab_alpha_coefficient: float
    ab_low_speed: int
    ls_thrust: float
    ls_throttle_ratio: float
    ls_isp: float
    ls_mach_start: float
    ls_mach_end: float
    ls_pressure: float
    ls_temperature: float
    ab_offset: float
    ab_density: float
    ab_mach_max: float
    rk_model: int
    rk_vacuum_thrust: float
    rk_isp: float
    rk_exit_area: float
    rk_offset: float
    rk_density: float
    alpha_min: float
    alpha_max: float
    load_factor_min: float
    load_factor_max: float
    altitude_max: float
    mach_max: float
    q_max: float
    q_min: float
    q_min_mach: float
    duct_limit: float
    duct_psi_max: float
    duct_efficiency: float
    duct_gamma: float
    heat_constant: float
    heat_nose_radius: float
    heat_limit: float


# --------------------------------------------------------------------------------------
# Physics on a VehicleModel

def aerodynamic_coefficients(model: VehicleModel, mach, alpha):
    """Lift and drag coefficients.

    Parameters
    ----------
    model : VehicleModel
    mach : array_like
        Mach number. [1]
    alpha : array_like
        Angle of attack. [rad]

    Returns
    -------
    CL, CD : ndarray
        Lift and drag coefficients on the reference area. [1]

    Notes
    -----
    ``table`` model: CL(M, α), CD(M, α) interpolated (PCHIP axis by axis by default,
    clamped at the table's edges). ``polar`` model: CL = CLα(M) α and
    CD = CD0(M) + κ(M) CLα(M) α² (Bryson's F-4 form).
    """
    mach = np.asarray(mach, dtype=np.float64)
    alpha = np.asarray(alpha, dtype=np.float64)
    if model.aero_model == AERO_TABLE:
        return interp2d(model.lift, mach, alpha), interp2d(model.drag, mach, alpha)
    cla = interp1d(model.lift_slope, mach)
    cl = cla * alpha
    cd = interp1d(model.zero_lift_drag, mach) + interp1d(model.induced_drag, mach) * cla * alpha * alpha
    return cl, cd


def airbreather_max_thrust(model: VehicleModel, mach, V, h, alpha, atm: AtmosphereState):
    """Air-breather thrust and fuel flow at π_a = 1.

    Parameters
    ----------
    model : VehicleModel
    mach : array_like
        Mach number. [1]
    V : array_like
        Airspeed. [m s-1]
    h : array_like
        Altitude. [m]
    alpha : array_like
        Angle of attack. [rad]
    atm : AtmosphereState
        Ambient conditions at ``h``.

    Returns
    -------
    T_Ma : ndarray
        Maximum thrust, along the engine axis. [N]
    beta_a : ndarray
        Fuel mass flow at that thrust. [kg s-1]

    Notes
    -----
    ``thrust_table``: T(M, h) from the table (clipped at zero), β = T/(g_s Isp).
    ``capture_area`` (paper's model, METHOD §4): T = e(M) f_st ṁ_air Isp_a(M) g_s with
    ṁ_air = ρ V A_c and A_c = CT_φ1(M) V (1 + k_α α) / (2 f_st Isp_φ1(M) g_s); fuel
    flow β = e f_st ṁ_air. With a low-speed mode, below its blend the thrust is the
    turbojet lapse T_SLS·max(0, δ0 [1 − 0.3(θ0 − 1) − 0.1√M − 1.5 max(θ0 − TR, 0)/(1.5 + M)])
    (Mattingly Eq. 2.55a) and both are blended with w = s²(3 − 2s). Above the
    engine's Mach limit there is no thrust and no flow (the duct is closed).
    Returns zeros for a vehicle without an air-breather.
    """
    mach = np.asarray(mach, dtype=np.float64)
    V = np.asarray(V, dtype=np.float64)
    shape = np.broadcast_shapes(mach.shape, V.shape, np.shape(h), np.shape(alpha), np.shape(atm.density))
    if model.ab_model == NONE:
        return np.zeros(shape), np.zeros(shape)
    if model.ab_model == AIRBREATHER_THRUST_TABLE:
        thrust = np.maximum(interp2d(model.ab_thrust, mach, h), 0.0)
        flow = thrust / (G_STANDARD * model.ab_isp)
    else:
        f_st = model.ab_fuel_air
        isp1 = interp1d(model.ab_isp_phi_1, mach)
        capture = (interp1d(model.ab_thrust_coefficient, mach) * V
                   * (1.0 + model.ab_alpha_coefficient * np.asarray(alpha)) / (2.0 * f_st * isp1 * G_STANDARD))
        air = atm.density * V * np.maximum(capture, 0.0)
        flow = interp1d(model.ab_equivalence, mach) * f_st * air
        thrust = flow * interp1d(model.ab_isp_schedule, mach) * G_STANDARD
        if model.ab_low_speed:
            ram = 1.0 + 0.2 * mach * mach
            delta0 = atm.pressure / model.ls_pressure * ram**3.5
            theta0 = atm.temperature / model.ls_temperature * ram
            lapse = delta0 * (1.0 - 0.3 * (theta0 - 1.0) - 0.1 * np.sqrt(mach)
                              - 1.5 * np.maximum(theta0 - model.ls_throttle_ratio, 0.0) / (1.5 + mach))
            t_ls = model.ls_thrust * np.maximum(lapse, 0.0)
            s = np.clip((mach - model.ls_mach_start) / (model.ls_mach_end - model.ls_mach_start), 0.0, 1.0)
            w = s * s * (3.0 - 2.0 * s)
            thrust = (1.0 - w) * t_ls + w * thrust
            flow = (1.0 - w) * t_ls / (G_STANDARD * model.ls_isp) + w * flow
    off = mach > model.ab_mach_max
    # broadcast views, not copies: this sits in the right-hand side's hot path
    thrust = np.broadcast_to(np.where(off, 0.0, thrust), shape)
    flow = np.broadcast_to(np.where(off, 0.0, flow), shape)
    return thrust, flow


def rocket_max_thrust(model: VehicleModel, pressure):
    """Rocket thrust and propellant flow at π_r = 1.

    Parameters
    ----------
    model : VehicleModel
    pressure : array_like
        Ambient pressure. [Pa]

    Returns
    -------
    T_Mr : ndarray
        ``max(T_vac − p A_e, 0)``, along the nozzle axis. [N]
    beta_r : ndarray
        ``T_vac / (g_s Isp_vac)``, independent of altitude. [kg s-1]

    Returns zeros for a vehicle without a rocket.
    """
    pressure = np.asarray(pressure, dtype=np.float64)
    if model.rk_model == NONE:
        return np.zeros(pressure.shape), np.zeros(pressure.shape)
    thrust = np.maximum(model.rk_vacuum_thrust - pressure * model.rk_exit_area, 0.0)
    flow = np.full(pressure.shape, model.rk_vacuum_thrust / (G_STANDARD * model.rk_isp))
    return thrust, flow


def duct_pressure(model: VehicleModel, mach, pressure):
    """Combustor-entry pressure of the air-breather (METHOD §6).

    Parameters
    ----------
    model : VehicleModel
    mach : array_like
        Free-stream Mach number. [1]
    pressure : array_like
        Ambient pressure. [Pa]

    Returns
    -------
    ndarray
        ``p3 = p∞ [ψ/(ψ(1 − η_c) + η_c)]^(γ/(γ−1))``, ``ψ = min(1 + (γ−1)/2 M², ψ_max)``
        (Heiser & Pratt's inlet compression relation). Equal to p∞ for a vehicle
        without a duct-pressure limit (whose limit is then infinite). [Pa]
    """
    mach = np.asarray(mach, dtype=np.float64)
    g = model.duct_gamma
    psi = np.minimum(1.0 + 0.5 * (g - 1.0) * mach * mach, model.duct_psi_max)
    eta = model.duct_efficiency
    return np.asarray(pressure) * (psi / (psi * (1.0 - eta) + eta)) ** (g / (g - 1.0))


def stagnation_heating(model: VehicleModel, density, V):
    """Sutton–Graves stagnation-point convective heat flux ``q̇ = k √(ρ/r_n) V³`` (METHOD §6).

    Parameters
    ----------
    model : VehicleModel
    density : array_like
        Ambient density. [kg m-3]
    V : array_like
        Speed. [m s-1]

    Returns
    -------
    ndarray
        Heat flux; zero for a vehicle without a heating limit. [W m-2]
    """
    V = np.asarray(V, dtype=np.float64)
    return model.heat_constant * np.sqrt(np.asarray(density) / model.heat_nose_radius) * V**3


# --------------------------------------------------------------------------------------
# Building a model from normalised content

def _dummy1() -> Table1D:
    return table1d([0.0, 1.0], [0.0, 0.0], "linear")


def _dummy2() -> Table2D:
    return table2d([0.0, 1.0], [0.0, 1.0], np.zeros((2, 2)), "linear")


def _t1(spec: dict, axis: str, method: str) -> Table1D:
    return table1d(spec["axes"][axis], spec["values"], method)


def _t2(spec: dict, axes: tuple[str, str], method: str, extrapolate: bool = False) -> Table2D:
    return table2d(spec["axes"][axes[0]], spec["axes"][axes[1]], spec["values"], method, extrapolate)


def build_model(content: dict) -> VehicleModel:
    """Turn normalised vehicle content (:func:`read_vehicle_file`) into a VehicleModel."""
    inf = math.inf
    aero = content["aerodynamics"]
    kw: dict = {"area": content["reference"]["area"],
                "thrust_vector_factor": content["propulsion"]["thrust_vector_factor"]}
    d1, d2 = _dummy1(), _dummy2()
    if aero["model"] == "table":
        m = aero["interpolation"]
        kw.update(aero_model=AERO_TABLE,
                  lift=_t2(aero["lift_coefficient"], ("mach", "alpha"), m),
                  drag=_t2(aero["drag_coefficient"], ("mach", "alpha"), m),
                  lift_slope=d1, zero_lift_drag=d1, induced_drag=d1)
    else:
        m = aero["interpolation"]
        kw.update(aero_model=AERO_POLAR, lift=d2, drag=d2,
                  lift_slope=_t1(aero["lift_curve_slope"], "mach", m),
                  zero_lift_drag=_t1(aero["zero_lift_drag"], "mach", m),
                  induced_drag=_t1(aero["induced_drag_factor"], "mach", m))
    ab = content["propulsion"]["airbreather"]
    ab_kw = dict(ab_model=NONE, ab_thrust=d2, ab_isp=1.0, ab_equivalence=d1, ab_isp_schedule=d1,
                 ab_thrust_coefficient=d1, ab_isp_phi_1=d1, ab_fuel_air=1.0, ab_alpha_coefficient=0.0,
                 ab_low_speed=0, ls_thrust=0.0, ls_throttle_ratio=1.0, ls_isp=1.0, ls_mach_start=0.0,
                 ls_mach_end=1.0, ls_pressure=1.0, ls_temperature=1.0, ab_offset=0.0, ab_density=1.0,
                 ab_mach_max=inf)
    if ab is not None:
        ab_kw.update(ab_offset=ab["thrust_offset"], ab_density=ab["fuel_density"],
                     ab_mach_max=inf if ab["mach_max"] is None else ab["mach_max"])
        if ab["model"] == "thrust_table":
            ab_kw.update(ab_model=AIRBREATHER_THRUST_TABLE, ab_isp=ab["specific_impulse"],
                         ab_thrust=_t2(ab["maximum_thrust"], ("mach", "altitude"), ab["interpolation"], ab["extrapolate"]))
        else:
            m = ab["interpolation"]
            ab_kw.update(ab_model=AIRBREATHER_CAPTURE_AREA,
                         ab_equivalence=_t1(ab["equivalence_ratio"], "mach", m),
                         ab_isp_schedule=_t1(ab["specific_impulse"], "mach", m),
                         ab_thrust_coefficient=_t1(ab["thrust_coefficient_phi_1"], "mach", m),
                         ab_isp_phi_1=_t1(ab["specific_impulse_phi_1"], "mach", m),
                         ab_fuel_air=ab["stoichiometric_fuel_air_ratio"],
                         ab_alpha_coefficient=ab["capture_area_alpha_coefficient"])
            ls = ab["low_speed_mode"]
            if ls is not None:
                ab_kw.update(ab_low_speed=1, ls_thrust=ls["sea_level_static_thrust"],
                             ls_throttle_ratio=ls["throttle_ratio"], ls_isp=ls["specific_impulse"],
                             ls_mach_start=ls["mach_blend_start"], ls_mach_end=ls["mach_blend_end"],
                             ls_pressure=ls["sea_level_pressure"], ls_temperature=ls["sea_level_temperature"])
    kw.update(ab_kw)
    rk = content["propulsion"]["rocket"]
    if rk is None:
        kw.update(rk_model=NONE, rk_vacuum_thrust=0.0, rk_isp=1.0, rk_exit_area=0.0, rk_offset=0.0, rk_density=1.0)
    else:
        kw.update(rk_model=ROCKET_VACUUM_THRUST, rk_vacuum_thrust=rk["vacuum_thrust"],
                  rk_isp=rk["vacuum_specific_impulse"], rk_exit_area=rk["nozzle_exit_area"],
                  rk_offset=rk["thrust_offset"], rk_density=rk["propellant_density"])
    lim = content["limits"]
    kw.update(alpha_min=lim["alpha_min"], alpha_max=lim["alpha_max"],
              load_factor_min=lim["load_factor_min"], load_factor_max=lim["load_factor_max"],
              altitude_max=lim["altitude_max"], mach_max=inf if lim["mach_max"] is None else lim["mach_max"])
    env = content["envelope"]
    qmin = env["q_min_airbreather"]
    duct = env["duct_pressure"]
    heat = env["heating"]
    kw.update(q_max=inf if env["q_max"] is None else env["q_max"],
              q_min=0.0 if qmin is None else qmin["value"],
              q_min_mach=0.0 if qmin is None else qmin["applies_from_mach"],
              duct_limit=inf if duct is None else duct["limit"],
              duct_psi_max=1.0 if duct is None else duct["psi_max"],
              duct_efficiency=1.0 if duct is None else duct["compression_efficiency"],
              duct_gamma=1.4 if duct is None else duct["heat_capacity_ratio"],
              heat_constant=0.0 if heat is None else heat["sutton_graves_constant"],
              heat_nose_radius=1.0 if heat is None else heat["nose_radius"],
              heat_limit=inf if heat is None else heat["limit"])
    return VehicleModel(**kw)


def content_sha256(content: dict) -> str:
    """SHA-256 of normalised vehicle content (canonical JSON, sorted keys, repr floats)."""
    text = json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# --------------------------------------------------------------------------------------
# The Vehicle object: configures and delegates

@dataclass(frozen=True, eq=False)
class Vehicle:
    """A loaded, validated vehicle.

    Attributes
    ----------
    name : str
        Identifier (the shipped name, or the file's ``name``).
    title : str
        One-line description.
    source : str
        Where it was loaded from (a path).
    content : dict
        Normalised SI content of the file (what ``sha256`` hashes).
    model : VehicleModel
        The arrays the kernels take.
    """

    name: str
    title: str
    source: str
    content: dict = field(repr=False)
    model: VehicleModel = field(repr=False)
    provenance: dict = field(repr=False, default_factory=dict)

    @property
    def sha256(self) -> str:
        """SHA-256 of the normalised content: identifies the vehicle in tables."""
        return content_sha256(self.content)

    @property
    def mass_range(self) -> tuple[float, float]:
        """(minimum, maximum) mass [kg]."""
        return self.content["mass"]["minimum"], self.content["mass"]["maximum"]

    @property
    def default_mass(self) -> float:
        """Default (take-off) mass [kg]."""
        return self.content["mass"]["default"]

    @property
    def has_airbreather(self) -> bool:
        return self.content["propulsion"]["airbreather"] is not None

    @property
    def has_rocket(self) -> bool:
        return self.content["propulsion"]["rocket"] is not None

    def aerodynamic_coefficients(self, mach, alpha):
        """CL, CD at (Mach [1], α [rad]); see :func:`aerodynamic_coefficients`."""
        return aerodynamic_coefficients(self.model, mach, alpha)

    def airbreather_max_thrust(self, mach, V, h, alpha, atm: AtmosphereState):
        """Air-breather T_Ma [N] and β_a [kg s-1] at π_a = 1; see :func:`airbreather_max_thrust`."""
        return airbreather_max_thrust(self.model, mach, V, h, alpha, atm)

    def rocket_max_thrust(self, pressure):
        """Rocket T_Mr [N] and β_r [kg s-1] at π_r = 1; see :func:`rocket_max_thrust`."""
        return rocket_max_thrust(self.model, pressure)

    def table_ranges(self) -> list[tuple[str, str, float, float, int]]:
        """(table, axis, first, last, points) for every table of the vehicle."""
        rows: list[tuple[str, str, float, float, int]] = []

        def walk(node, path):
            if isinstance(node, dict):
                if "axes" in node and "values" in node:
                    for axis, vals in node["axes"].items():
                        rows.append((path, axis, vals[0], vals[-1], len(vals)))
                    return
                for key, sub in node.items():
                    walk(sub, f"{path}.{key}" if path else key)

        walk(self.content, "")
        return rows


#: A vehicle's sizing coefficients sit beside it as ``<name>.sizing.toml`` (runtime/sizing.py).
SIZING_SUFFIX = ".sizing.toml"


def shipped_vehicles() -> list[str]:
    """Names of the vehicles that ship with eclimb."""
    folder = resources.files("eclimb.runtime.vehicles")
    return sorted(p.name[:-5] for p in folder.iterdir()
                  if p.name.endswith(".toml") and not p.name.endswith(SIZING_SUFFIX))


def names_a_file(name_or_path: str | Path) -> bool:
    """Whether a vehicle (or sizing) argument is a file's path rather than a shipped
    name: a Path, a ``.toml`` name, something that exists, or anything with a ``/``."""
    text = str(name_or_path)
    return isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text or Path(text).exists()


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """Load a shipped vehicle by name, or a vehicle file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A shipped vehicle's name (``eclimb vehicles`` lists them) or the path of a TOML
        vehicle file.

    Returns
    -------
    Vehicle

    Raises
    ------
    VehicleFileError
        If the file is malformed, or the name is neither a shipped vehicle nor a file.
    """
    text = str(name_or_path)
    path = Path(text)
    if names_a_file(name_or_path):
        if not path.exists():  # a directory, FIFO or device is refused by read_vehicle_file, saying which
            raise VehicleFileError(f"{text}: no such vehicle file")
    else:
        names = shipped_vehicles()
        if text not in names:
            raise VehicleFileError(
                f"vehicle {text!r} is neither a shipped vehicle ({', '.join(names)}) nor an existing file")
        path = Path(str(resources.files("eclimb.runtime.vehicles").joinpath(f"{text}.toml")))
    doc = read_vehicle_file(path)
    return Vehicle(name=doc.content["name"], title=doc.title, source=str(path), content=doc.content,
                   model=build_model(doc.content), provenance=doc.provenance)

"""The vehicle as the kernels see it: :class:`VehicleModel` and its construction.

A :class:`VehicleModel` is a NamedTuple of floats, integer model codes and interpolation
tables (:class:`~.interpolation.Table1D`, :class:`~.interpolation.Table2D`), with no
Python objects inside, so that compiled kernels take it as it is. :func:`build_model`
makes one from a vehicle file's normalised content (:mod:`.vehicle_file`); the physics on
it sits in :mod:`.aerodynamics` and :mod:`.propulsion`, the loading in :mod:`.vehicle`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .interpolation import Table1D, Table2D, table1d, table2d

__all__ = [
    "AERO_TABLE",
    "AERO_POLAR",
    "NONE",
    "AIRBREATHER_THRUST_TABLE",
    "AIRBREATHER_CAPTURE_AREA",
    "ROCKET_VACUUM_THRUST",
    "VehicleModel",
    "build_model",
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


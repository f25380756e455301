"""Units accepted in vehicle files, by physical dimension, with their factor to SI.

Conversion happens once, at the door (when a file is read); inside the code every
quantity is SI.
"""

from __future__ import annotations

import math

__all__ = ["UNITS", "to_si", "si_unit"]

_LBF = 4.4482216152605
_FT = 0.3048

#: dimension -> {unit spelling: factor to the SI unit (the first entry)}
UNITS: dict[str, dict[str, float]] = {
    "dimensionless": {"1": 1.0},
    "length": {"m": 1.0, "km": 1000.0, "ft": _FT},
    "area": {"m^2": 1.0, "ft^2": _FT**2},
    "volume": {"m^3": 1.0, "ft^3": _FT**3},
    "mass": {"kg": 1.0, "t": 1000.0, "lb": 0.45359237},
    "time": {"s": 1.0},
    "force": {"N": 1.0, "kN": 1.0e3, "MN": 1.0e6, "lbf": _LBF},
    "pressure": {"Pa": 1.0, "kPa": 1.0e3, "atm": 101325.0, "psf": _LBF / _FT**2},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "per_angle": {"1/rad": 1.0, "1/deg": 180.0 / math.pi},
    "density": {"kg/m^3": 1.0, "lb/ft^3": 0.45359237 / _FT**3},
    "temperature": {"K": 1.0},
    "heat_flux": {"W/m^2": 1.0},
    # Sutton–Graves constant: q̇ = k sqrt(ρ/r_n) V³ with q̇ in W m-2.
    "sutton_graves": {"kg^0.5/m": 1.0},
}


def si_unit(dimension: str) -> str:
    """The SI spelling of ``dimension`` (the unit every value is converted to)."""
    return next(iter(UNITS[dimension]))


def to_si(units: str, dimension: str) -> float:
    """Factor that converts a value in ``units`` to SI.

    Raises
    ------
    KeyError
        If ``units`` is not an accepted spelling for ``dimension`` (the caller turns
        it into a message naming the field).
    """
    return UNITS[dimension][units]

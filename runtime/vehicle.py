"""Vehicles: loading a vehicle file into a :class:`Vehicle` (docs/method.md: Thrust, Constraints).

A :class:`Vehicle` is loaded from a vehicle file (:func:`load_vehicle`) and holds, for
the numerical kernels, a :class:`~.vehicle_model.VehicleModel` (a NamedTuple of floats,
integer model codes and tables). The physics on that model is in :mod:`.aerodynamics`
and :mod:`.propulsion` (compiled kernels and array loops over them); the ``Vehicle``
methods only delegate to the array functions.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path

from .aerodynamics import aerodynamic_coefficients
from .atmosphere import AtmosphereState
from .errors import VehicleFileError
from .propulsion import airbreather_max_thrust, rocket_max_thrust
from .vehicle_file import read_vehicle_file
from .vehicle_model import VehicleModel, build_model

__all__ = ["Vehicle", "load_vehicle", "shipped_vehicles"]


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

    @cached_property
    def sha256(self) -> str:
        """SHA-256 of the normalised content: identifies the vehicle in tables (computed
        once: a flight checks it against its table's and records it)."""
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

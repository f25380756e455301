"""eclimb: energy-state ascent guidance, precomputed as tables and flown fast.

The public API. Everything here comes from :mod:`eclimb.runtime` (which never imports
dask); the offline table builds live in :mod:`eclimb.pipeline`.
"""

from eclimb.runtime.atmosphere import Atmosphere, AtmosphereState
from eclimb.runtime.earth import (
    altitude_from_energy,
    coriolis_omega_gamma,
    energy_height,
    gravity,
    speed_from_energy,
)
from eclimb.runtime.eom import STATE_NAMES, eom_rhs, forces
from eclimb.runtime.errors import EclimbError, MissionError, OptionError, SizingError, TableError, VehicleFileError
from eclimb.runtime.mission import Mission, default_mission, load_mission, shipped_missions
from eclimb.runtime.sizing import Sizing, close_vehicle, load_sizing
from eclimb.runtime.table import lookup, open_table
from eclimb.runtime.transition import TransitionSpeed, crossing_angle, transition_speed
from eclimb.runtime.vehicle import Vehicle, load_vehicle, shipped_vehicles

__version__ = "0.1.0"

#: The vehicle the main job and the examples use when none is named.
DEFAULT_VEHICLE = "ssto"

#: Names served lazily by __getattr__: from eclimb.pipeline (which imports dask), the
#: flight runtime (its compiled guidance and integrator) and the Dymos bridge.
_LAZY = {
    "energy_state": "eclimb.pipeline.energy_state",
    "vertex_values": "eclimb.pipeline.energy_state",
    "build_table": "eclimb.pipeline.build",
    "write_table": "eclimb.pipeline.build",
    "transition_arcs": "eclimb.pipeline.arcs",
    "fly": "eclimb.runtime.flight",
    "fly_batch": "eclimb.runtime.flight",
    "fly_study": "eclimb.runtime.study",
    "Guidance": "eclimb.runtime.guide",
    # imports dymos and openmdao inside the call only (the dymos extra)
    "set_dymos_guess": "eclimb.runtime.dymos_bridge",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'eclimb' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names and the lazily imported ones (dir(), tab completion)."""
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "DEFAULT_VEHICLE",
    "STATE_NAMES",
    "Atmosphere",
    "AtmosphereState",
    "EclimbError",
    "Guidance",
    "Mission",
    "MissionError",
    "OptionError",
    "Sizing",
    "SizingError",
    "TableError",
    "TransitionSpeed",
    "Vehicle",
    "VehicleFileError",
    "build_table",
    "close_vehicle",
    "crossing_angle",
    "default_mission",
    "energy_state",
    "fly",
    "fly_batch",
    "fly_study",
    "load_mission",
    "load_sizing",
    "lookup",
    "open_table",
    "set_dymos_guess",
    "vertex_values",
    "write_table",
    "altitude_from_energy",
    "coriolis_omega_gamma",
    "energy_height",
    "eom_rhs",
    "forces",
    "gravity",
    "load_vehicle",
    "shipped_missions",
    "shipped_vehicles",
    "speed_from_energy",
    "transition_arcs",
    "transition_speed",
]

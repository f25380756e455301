"""Build grids and Earth models: the defaults of each shipped vehicle, and grid specs.

A grid spec on the command line is ``START:STOP:N`` (N points, evenly spaced),
``START:STOP:N:log`` (geometric spacing) or a comma-separated list of values.
"""

from __future__ import annotations

import math

import numpy as np

from eclimb.runtime.errors import OptionError

__all__ = ["VEHICLE_DEFAULTS", "GENERIC_DEFAULTS", "parse_grid", "grid_from_spec", "grid_size"]

#: Default build of each shipped vehicle. Energies in m, masses in kg, K in kg m-3.
#: ``earth``: "flat", or (latitude, azimuth) in degrees for the spherical rotating Earth.
VEHICLE_DEFAULTS = {
    # Bryson's F-4 minimum-time-to-climb problem is posed on a flat Earth. Its energy runs
    # from the Dymos start (about 1.0 km) to beyond the target (20 km at Mach 1, 24.4 km);
    # the F-4 can reach about 30 km of energy height at Mach 1.8.
    "f4": {"objective": "time", "earth": "flat",
           "energy": "500:30000:235", "mass": "13000:28000:7", "K": "0",
           "quick": {"energy": "500:30000:60", "mass": "13000:28000:3", "K": "0"}},
    "f4_1969": {"objective": "time", "earth": "flat",
                "energy": "500:30000:235", "mass": "13000:28000:7", "K": "0",
                "quick": {"energy": "500:30000:60", "mass": "13000:28000:3", "K": "0"}},
    # The SSTO: take-off energy about 1.8 km, orbit energy 2 872.8 km (100 km circular,
    # relative to the rotating Earth), eastward from the equator. Geometric energy spacing
    # keeps the relative resolution constant from the subsonic climb to orbit.
    "ssto": {"objective": "fuel", "earth": (0.0, 90.0),
             "energy": "1000:2900000:321:log", "mass": "63502.9:190000:7", "K": "0:100:11",
             "quick": {"energy": "1000:2900000:80:log", "mass": "63502.9:190000:3", "K": "0,50"}},
}

#: Defaults of a vehicle that does not ship with eclimb (energy: up to what it can reach).
GENERIC_DEFAULTS = {"objective": "fuel", "earth": (0.0, 90.0), "energy": None, "mass": None, "K": "0",
                    "quick": {"energy": None, "mass": None, "K": "0"}}


_EXPECTED = "expected START:STOP:N, START:STOP:N:log or a comma-separated list of numbers"


def _range_spec(spec, name: str) -> tuple[float, float, int, bool] | None:
    """``START:STOP:N[:log]`` checked, as (start, stop, n, log); None for another form."""
    if not isinstance(spec, str) or ":" not in spec:
        return None
    parts = spec.strip().split(":")
    log = len(parts) == 4 and parts[3].strip().lower() == "log"
    if len(parts) not in (3, 4) or (len(parts) == 4 and not log):
        raise OptionError(f"--{name} {spec!r}: {_EXPECTED}")
    try:
        start, stop = float(parts[0]), float(parts[1])
        n = int(parts[2])
    except ValueError:
        raise OptionError(f"--{name} {spec!r}: {_EXPECTED}") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise OptionError(f"--{name} {spec!r}: START and STOP must be finite")
    if n < 1:
        raise OptionError(f"--{name} {spec!r}: N={n} must be at least 1 (the grid is empty)")
    if n > 1 and stop <= start:
        raise OptionError(f"--{name} {spec!r}: STOP must be greater than START (the grid is reversed or empty)")
    if log and start <= 0:
        raise OptionError(f"--{name} {spec!r}: a log grid needs START > 0")
    return start, stop, n, log


def grid_size(spec, name: str) -> int:
    """The number of points of a grid spec, without making the grid (a ``START:STOP:N``
    spec may ask for more points than memory holds: the build checks the size first).

    Raises
    ------
    ValueError
        As :func:`parse_grid`, for a malformed spec.
    """
    r = _range_spec(spec, name)
    return r[2] if r is not None else int(parse_grid(spec, name).size)


def parse_grid(spec: str | float | list, name: str) -> np.ndarray:
    """Turn a grid spec into a 1-D float array.

    Parameters
    ----------
    spec : str, float or sequence
        ``START:STOP:N``, ``START:STOP:N:log``, ``a,b,c``, a number or a sequence.
    name : str
        The option's name, for error messages (``energy``, ``mass``, ``K``).

    Raises
    ------
    ValueError
        Naming the option, the spec and what was expected.
    """
    r = _range_spec(spec, name)
    if r is not None:
        start, stop, n, log = r
        return np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)
    if isinstance(spec, str):
        try:
            values = [float(x) for x in spec.strip().split(",") if x.strip()]
        except ValueError:
            raise OptionError(f"--{name} {spec!r}: {_EXPECTED}") from None
    else:
        values = list(np.atleast_1d(np.asarray(spec, dtype=np.float64)).ravel())
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        raise OptionError(f"--{name} {spec!r}: the grid is empty")
    if not np.all(np.isfinite(arr)):
        raise OptionError(f"--{name} {spec!r}: every value must be finite")
    if arr.size > 1 and not np.all(np.diff(arr) > 0):
        raise OptionError(f"--{name} {spec!r}: values must be strictly increasing")
    return arr


def grid_from_spec(spec, name: str) -> tuple[np.ndarray, str]:
    """The grid and the spec as text (kept in the table's build configuration)."""
    arr = parse_grid(spec, name)
    text = spec if isinstance(spec, str) else ",".join(repr(float(x)) for x in arr)
    return arr, text

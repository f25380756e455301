"""U.S. Standard Atmosphere 1976, tabulated once into a fast interpolant.

The profile comes from the maintained ``ussa1976`` package (the 1976 standard,
0–1000 km, geometric altitude); it is not re-derived here. Known upstream deviation:
above about 100 km that package's pressure and density exceed the published tables
(p +1.3 % and ρ +0.8 % at 120 km, p +2.5 % at 150 km; temperature is exact), which
this table inherits; it is immaterial for flight, where q is negligible there. :meth:`Atmosphere.us76`
samples it once on a uniform grid of geometric altitude (the default grid, 0-150 km every
25 m, ships with the package as ``us76.npz``, so that no process pays the computation at
start-up) and the evaluation is a
linear interpolation of log-pressure, log-density, temperature and speed of sound on
that grid: the compiled kernel :func:`atmosphere_s` (one altitude), which
:func:`atmosphere_state` loops over for arrays.

Outside the tabulated range
---------------------------
* **Below 0 m** (the table's bottom) the interpolant continues the first grid cell:
  log-pressure and log-density linearly, temperature and speed of sound linearly. That
  follows the standard's own troposphere (constant lapse rate) to within 0.05 % at
  -500 m and 0.2 % at -1 km; a vehicle that dips below the surface is not stopped by
  the atmosphere, and nothing flies there for long.
* **Above the top** (150 km by default) the atmosphere is continued isothermally: T
  and a are held at their top values, p and ρ decay exponentially with the scale
  heights of the last grid cell. Densities there are below 2e-9 kg m-3 and fall with a
  scale height of about 20 km, so aerodynamic forces vanish smoothly.

The 1976 standard defines the speed of sound only up to 86 km. Above it this module
uses ``a = sqrt(γ R* T / M(z))`` with γ = 1.4 and the standard's local mean molar mass
M(z) (from its number density), which equals the standard's value at 86 km.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .constants import AIR_HEAT_CAPACITY_RATIO, US76_GAS_CONSTANT
from .jit import flat_inputs, jit, kernel
from .errors import OptionError

_AVOGADRO = 6.02214076e23

__all__ = ["Atmosphere", "AtmosphereState", "AtmosphereTable", "atmosphere_s", "atmosphere_state"]


class AtmosphereState(NamedTuple):
    """Ambient conditions at a set of altitudes (all arrays of the query's shape)."""

    temperature: np.ndarray  #: [K]
    pressure: np.ndarray  #: [Pa]
    density: np.ndarray  #: [kg m-3]
    speed_of_sound: np.ndarray  #: [m s-1]


class AtmosphereTable(NamedTuple):
    """The arrays of a tabulated atmosphere, on a uniform grid of geometric altitude.

    This is what the numerical kernels take: floats and float arrays only.
    """

    h0: float  #: first altitude of the grid [m]
    dh: float  #: grid spacing [m]
    log_pressure: np.ndarray  #: ln(p / Pa)
    log_density: np.ndarray  #: ln(ρ / (kg m-3))
    temperature: np.ndarray  #: [K]
    speed_of_sound: np.ndarray  #: [m s-1]


@kernel
def atmosphere_s(table: AtmosphereTable, h: float) -> tuple:
    """(temperature [K], pressure [Pa], density [kg m-3], speed of sound [m s-1]) at one
    geometric altitude ``h`` [m]: the kernel of :func:`atmosphere_state` (NaN in, NaN out)."""
    n = table.temperature.shape[0]
    x = (h - table.h0) / table.dh
    top = float(n - 1)
    xc = top if x > top else x
    i = int(xc) if xc > 0.0 else 0  # floor, xc being in [0, top] here
    if i > n - 2:
        i = n - 2
    w = xc - i
    lp = table.log_pressure[i] * (1.0 - w) + table.log_pressure[i + 1] * w
    lr = table.log_density[i] * (1.0 - w) + table.log_density[i + 1] * w
    t = table.temperature[i] * (1.0 - w) + table.temperature[i + 1] * w
    a = table.speed_of_sound[i] * (1.0 - w) + table.speed_of_sound[i + 1] * w
    # isothermal continuation above the top: exponential decay at the top cell's slope
    extra = x - top if x > top else 0.0
    lp = lp + extra * (table.log_pressure[n - 1] - table.log_pressure[n - 2])
    lr = lr + extra * (table.log_density[n - 1] - table.log_density[n - 2])
    return t, math.exp(lp), math.exp(lr), a


@jit
def _atmosphere_loop(table: AtmosphereTable, h: np.ndarray, out: np.ndarray) -> None:
    for k in range(h.shape[0]):
        out[0, k], out[1, k], out[2, k], out[3, k] = atmosphere_s(table, h[k])


def atmosphere_state(table: AtmosphereTable, h) -> AtmosphereState:
    """Ambient temperature, pressure, density and speed of sound at altitude ``h``.

    Parameters
    ----------
    table : AtmosphereTable
        The tabulated atmosphere (``Atmosphere.table``).
    h : array_like
        Geometric altitude above the surface. [m]

    Returns
    -------
    AtmosphereState
        Temperature [K], pressure [Pa], density [kg m-3], speed of sound [m s-1], each
        with the shape of ``h``: :func:`atmosphere_s` at every altitude.

    Notes
    -----
    Linear interpolation of ln p, ln ρ, T and a on the uniform grid; below the grid the
    first cell is continued, above it the atmosphere is isothermal (module docstring).
    """
    shape, (fh,) = flat_inputs(h)
    out = np.empty((4, fh.shape[0]))
    _atmosphere_loop(table, fh, out)
    return AtmosphereState(*out.reshape((4,) + shape))


@dataclass(frozen=True)
class Atmosphere:
    """A tabulated model atmosphere.

    Build one with :meth:`us76` (the default everywhere) or :meth:`vacuum` (for
    validation problems without air). Evaluate with :meth:`__call__`.
    """

    name: str
    table: AtmosphereTable

    @classmethod
    def us76(cls, top: float = 150_000.0, step: float = 25.0) -> "Atmosphere":
        """U.S. Standard Atmosphere 1976 on 0–``top`` m, sampled every ``step`` m.

        Parameters
        ----------
        top : float, optional
            Top of the tabulated range, at most 1 000 000. [m]
        step : float, optional
            Grid spacing; 25 m keeps the interpolant within 4e-4 of the library (the
            largest errors sit at layer boundaries that fall between nodes). [m]

        Returns
        -------
        Atmosphere
            Tabulated once per (top, step) and process (tabulating takes tens of
            milliseconds); the arrays are read-only, so the copies handed out are shared.
        """
        if not (np.isfinite(top) and 1000.0 <= top <= 1_000_000.0):
            raise OptionError(f"top={top!r} m is outside the allowed range [1000, 1e6] m")
        if not (np.isfinite(step) and 0.0 < step <= 1000.0):
            raise OptionError(f"step={step!r} m must be in (0, 1000] m")
        return _us76(cls, float(top), float(step))

    @classmethod
    def _tabulate_us76(cls, top: float, step: float) -> "Atmosphere":
        columns = _us76_columns(top, step) if (top, step) != _SHIPPED_GRID else _shipped_us76_columns()
        for c in columns:
            c.setflags(write=False)
        table = AtmosphereTable(0.0, float(step), *columns)
        n = columns[0].shape[0] - 1
        return cls(f"US Standard Atmosphere 1976 (ussa1976), 0-{n * step:g} m every {step:g} m", table)

    @classmethod
    def vacuum(cls) -> "Atmosphere":
        """No air: zero pressure and density everywhere (for validation problems).

        Temperature and speed of sound are placeholders (1 K, 1 m s-1) so that Mach
        numbers stay finite; with zero density no force depends on them.
        """
        z = np.array([0.0, 1.0e6])
        # exp(-1000) underflows to exactly 0.0, while the logs stay finite.
        columns = [np.full(2, -1000.0), np.full(2, -1000.0), np.ones_like(z), np.ones_like(z)]
        for c in columns:  # read-only as us76's (one array type for numba)
            c.setflags(write=False)
        table = AtmosphereTable(0.0, 1.0e6, *columns)
        return cls("vacuum", table)

    def __call__(self, h) -> AtmosphereState:
        """Ambient state at geometric altitude ``h`` [m]; see :func:`atmosphere_state`."""
        return atmosphere_state(self.table, h)

    @property
    def top(self) -> float:
        """Top of the tabulated range [m]."""
        return self.table.h0 + self.table.dh * (self.table.temperature.shape[0] - 1)


@functools.lru_cache(maxsize=8)
def _us76(cls, top: float, step: float) -> Atmosphere:
    return cls._tabulate_us76(top, step)


# The default grid's columns ship with the package (``us76.npz``, written by
# :func:`write_shipped_us76`): computing them with ussa1976 takes about 0.5 s, most of
# a table build's start-up; ``tests/runtime/test_atmosphere.py`` holds the file equal
# to a fresh computation.
_SHIPPED_GRID = (150_000.0, 25.0)
_SHIPPED_FILE = Path(__file__).with_name("us76.npz")
_COLUMNS = ("log_pressure", "log_density", "temperature", "speed_of_sound")


def _us76_columns(top: float, step: float) -> list[np.ndarray]:
    """ln p [ln Pa], ln ρ [ln(kg m-3)], T [K] and a [m s-1] from ussa1976 on 0-``top`` m
    every ``step`` m."""
    import ussa1976  # imported here: only the tabulation needs it

    n = int(round(top / step))
    z = np.linspace(0.0, n * step, n + 1)
    ds = ussa1976.compute(z=z, variables=["t", "p", "rho", "n_tot", "cs"])
    t = ds["t"].values.astype(np.float64)
    p = ds["p"].values.astype(np.float64)
    rho = ds["rho"].values.astype(np.float64)
    molar_mass = rho / ds["n_tot"].values * _AVOGADRO  # [kg mol-1]
    a = np.sqrt(AIR_HEAT_CAPACITY_RATIO * US76_GAS_CONSTANT * t / molar_mass)
    cs = ds["cs"].values.astype(np.float64)
    a = np.where(np.isfinite(cs), cs, a)
    return [np.log(p), np.log(rho), t, a]


def _shipped_us76_columns() -> list[np.ndarray]:
    """The default grid's columns from the shipped file (computed where it is missing or
    holds another grid)."""
    n = int(round(_SHIPPED_GRID[0] / _SHIPPED_GRID[1])) + 1
    try:
        with np.load(_SHIPPED_FILE) as f:
            if (float(f["top"]), float(f["step"])) == _SHIPPED_GRID:
                columns = [np.array(f[name], dtype=np.float64) for name in _COLUMNS]
                if all(c.shape == (n,) for c in columns):
                    return columns
    except FileNotFoundError:
        pass
    return _us76_columns(*_SHIPPED_GRID)


def write_shipped_us76(path: str | Path = _SHIPPED_FILE) -> Path:
    """Compute the default grid's columns with ussa1976 and write them to ``path``
    (the package's ``us76.npz`` by default), atomically."""
    import ussa1976

    from .atomic import atomic_write

    columns = _us76_columns(*_SHIPPED_GRID)

    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            np.savez(f, **dict(zip(_COLUMNS, columns)), top=_SHIPPED_GRID[0], step=_SHIPPED_GRID[1],
                     ussa1976=getattr(ussa1976, "__version__", "unknown"))

    return atomic_write(path, write)

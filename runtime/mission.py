"""Mission files (TOML): where a flight starts, where it ends, which path limits it keeps.

A mission file is human-editable TOML whose keys carry their units in their names
(``altitude_m``, ``speed_m_s``, ``mass_kg``, ``flight_path_angle_deg``, ``K_kg_m3``)::

    vehicle = "f4"
    flat_earth = true
    [start]
    altitude_m = 100.0
    speed_m_s = 135.964
    mass_kg = 19030.468
    [end]
    altitude_m = 20000.0
    mach = 1.0
    [limits]
    min_altitude_m = 100.0
    max_mach = 1.8

The end is exactly one of: a target point (``altitude_m`` with ``speed_m_s`` or
``mach``, and ``flight_path_angle_deg``), an energy (``energy_m``) or a circular orbit
(``orbit_altitude_m``). The schema is documented in ``runtime/missions/README.md``.

:func:`load_mission` reads a file, :meth:`Mission.from_dict` takes the parsed form, and
constructing a :class:`Mission` directly validates the same way. Every refusal is a
:class:`MissionError` of one line: ``"<source>: <key path>=<value>: <what was expected>"``.
What needs a vehicle's table (the mass range, whether the fuel carried reaches the end)
is checked by the flight code, not here.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import os
import sys
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, NoReturn

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from .constants import EARTH_RADIUS, G_STANDARD
from .earth import coriolis_omega_gamma, energy_height
from .errors import MissionError, show_value
from .vehicle_file import read_input_file, toml_text

__all__ = [
    "MissionError",
    "Start",
    "End",
    "Limits",
    "Mission",
    "load_mission",
    "shipped_missions",
    "default_mission",
]

#: Allowed altitudes of a start or a target point [m].
ALTITUDE_MIN = -500.0
ALTITUDE_MAX = 1.0e6

_END_KINDS = ("point", "energy", "orbit")
_ONE_END = ("expected exactly one kind of end: a target point (altitude_m with speed_m_s or mach), "
            "energy_m alone, or orbit_altitude_m alone")


# --------------------------------------------------------------------------------------
# The mission


@dataclass(frozen=True)
class Start:
    """The state a flight starts from.

    Attributes
    ----------
    altitude_m : float
        Altitude h above the surface. [m]
    speed_m_s : float
        Speed V relative to the (rotating) Earth. [m s-1]
    flight_path_angle_deg : float
        Flight path angle γ. [deg]
    mass_kg : float
        Vehicle mass m. [kg]
    latitude_deg, azimuth_deg : float or None
        Launch latitude φ0 and heading azimuth A0 (from north towards east); both or
        neither. They fix Ω_γ (docs/method.md: Equations of motion). [deg]
    """

    altitude_m: float
    speed_m_s: float
    flight_path_angle_deg: float
    mass_kg: float
    latitude_deg: float | None = None
    azimuth_deg: float | None = None


@dataclass(frozen=True)
class End:
    """Where a flight ends: exactly one kind; the fields another kind uses are None.

    Attributes
    ----------
    kind : str
        ``"point"`` (reach ``altitude_m`` with ``speed_m_s`` or ``mach`` and
        ``flight_path_angle_deg``), ``"energy"`` (climb to ``energy_m``) or ``"orbit"``
        (the energy of a circular orbit at ``orbit_altitude_m``).
    altitude_m : float or None
        Target altitude. [m]
    speed_m_s : float or None
        Target speed relative to the Earth. [m s-1]
    mach : float or None
        Target Mach number (instead of ``speed_m_s``). [1]
    flight_path_angle_deg : float or None
        Target flight path angle; a point without one ends level (0). [deg]
    energy_m : float or None
        Target energy height. [m]
    orbit_altitude_m : float or None
        Altitude of the circular orbit. [m]
    """

    kind: str
    altitude_m: float | None = None
    speed_m_s: float | None = None
    mach: float | None = None
    flight_path_angle_deg: float | None = None
    energy_m: float | None = None
    orbit_altitude_m: float | None = None


@dataclass(frozen=True)
class Limits:
    """Path limits the guidance respects, on top of the vehicle's own.

    Attributes
    ----------
    min_altitude_m : float or None
        Lowest altitude allowed on the path. [m]
    max_mach : float or None
        Highest Mach number allowed on the path. [1]
    """

    min_altitude_m: float | None = None
    max_mach: float | None = None


_START_KEYS = tuple(f.name for f in dataclasses.fields(Start))
_END_KEYS = tuple(f.name for f in dataclasses.fields(End) if f.name != "kind")
_LIMIT_KEYS = tuple(f.name for f in dataclasses.fields(Limits))
_TOP_KEYS = ("vehicle", "flat_earth", "K_kg_m3", "start", "end", "limits")
_START_REQUIRED = ("altitude_m", "speed_m_s", "mass_kg")


@dataclass(frozen=True)
class Mission:
    """A validated mission: vehicle, start, end, path limits and Earth model.

    Attributes
    ----------
    vehicle : str
        The vehicle it is flown with; must match the table's vehicle (a shipped name or
        a vehicle file's ``name``).
    start : Start
    end : End
    limits : Limits
    flat_earth : bool
        Flat, non-rotating Earth (R → ∞, g = g_s), as in Bryson's F-4 problem.
    K_kg_m3 : float
        Weight K of the fuel volume in the cost (docs/method.md: Thrust), >= 0. [kg m-3]
    source : str
        Where the mission came from (a path), for messages; not compared.

    Notes
    -----
    Construction validates everything (see the module docstring) and normalises the
    numbers to float; a point end without a flight path angle ends level (0 deg).
    """

    vehicle: str
    start: Start
    end: End
    limits: Limits = Limits()
    flat_earth: bool = False
    K_kg_m3: float = 0.0
    source: str = field(default="<mission>", compare=False)

    def __post_init__(self) -> None:
        _validate(self)

    # ----------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict, source: str = "<mission>") -> "Mission":
        """Validate the nested-dict form of a mission file (what ``tomllib`` returns).

        Parameters
        ----------
        data : dict
            ``{"vehicle": ..., "start": {...}, "end": {...}, "limits": {...}, ...}``;
            a key whose value is None counts as absent.
        source : str, optional
            Name of the file or other origin, for messages.

        Returns
        -------
        Mission

        Raises
        ------
        MissionError
            Naming the source, the key path, the value and what was expected.
        """
        if not isinstance(data, dict):
            _fail(source, "mission", data, "expected a table of keys (vehicle, start, end, ...)")
        data = _present(data)
        _check_keys(source, "", data, _TOP_KEYS)
        if "vehicle" not in data:
            _missing(source, "vehicle", "expected the name of the vehicle the mission is flown with")
        start = _section(source, data, "start", required=True)
        end = _section(source, data, "end", required=True)
        limits = _section(source, data, "limits", required=False)
        _check_keys(source, "start", start, _START_KEYS)
        _check_keys(source, "end", end, _END_KEYS)
        _check_keys(source, "limits", limits, _LIMIT_KEYS)
        for key in _START_REQUIRED:
            if key not in start:
                _missing(source, f"start.{key}", f"a [start] needs {', '.join(_START_REQUIRED)}")
        kind = _end_kind(source, end)
        if kind == "point":
            end.setdefault("flight_path_angle_deg", 0.0)
        return cls(
            vehicle=data["vehicle"],
            start=Start(altitude_m=start["altitude_m"], speed_m_s=start["speed_m_s"],
                        flight_path_angle_deg=start.get("flight_path_angle_deg", 0.0), mass_kg=start["mass_kg"],
                        latitude_deg=start.get("latitude_deg"), azimuth_deg=start.get("azimuth_deg")),
            end=End(kind=kind, **end),
            limits=Limits(**limits),
            flat_earth=data.get("flat_earth", False),
            K_kg_m3=data.get("K_kg_m3", 0.0),
            source=source,
        )

    def to_dict(self) -> dict:
        """The nested-dict form of the mission file (None fields left out).

        ``Mission.from_dict(m.to_dict()) == m``. Every value is a str, bool or float, so
        the result can be written as TOML.

        Returns
        -------
        dict
        """
        def fields_of(obj, names):
            return {n: getattr(obj, n) for n in names if getattr(obj, n) is not None}

        return {
            "vehicle": self.vehicle,
            "flat_earth": self.flat_earth,
            "K_kg_m3": self.K_kg_m3,
            "start": fields_of(self.start, _START_KEYS),
            "end": fields_of(self.end, _END_KEYS),
            "limits": fields_of(self.limits, _LIMIT_KEYS),
        }

    def replace(self, **changes: Any) -> "Mission":
        """A copy with some fields changed (:func:`dataclasses.replace`), validated again.

        Parameters
        ----------
        **changes
            Fields of :class:`Mission` (``start=``, ``end=``, ``K_kg_m3=``, ...).

        Returns
        -------
        Mission
        """
        return dataclasses.replace(self, **changes)

    # ----------------------------------------------------------------------------------
    @property
    def omega_gamma(self) -> float:
        """Coriolis term Ω_γ = ω_E cos φ0 sin A0 of the γ equation (docs/method.md: Equations of motion). [rad s-1]

        0 on a flat Earth, and on a spherical Earth without a launch latitude and
        azimuth (which is then taken not to rotate).
        """
        s = self.start
        if self.flat_earth or s.latitude_deg is None or s.azimuth_deg is None:
            return 0.0
        return float(coriolis_omega_gamma(math.radians(s.latitude_deg), math.radians(s.azimuth_deg)))

    def start_energy(self) -> float:
        """Energy height of the start, ``E = h R/(R+h) + V²/(2 g_s)`` (``h + V²/(2 g_s)`` flat). [m]"""
        return float(energy_height(self.start.altitude_m, self.start.speed_m_s, flat_earth=self.flat_earth))

    def end_speed(self, atmosphere=None) -> float | None:
        """Speed at the end: the target point's, or the orbit's circular speed. [m s-1]

        Parameters
        ----------
        atmosphere : Atmosphere, optional
            Converts a target ``mach`` to a speed with its speed of sound at the target
            altitude; default :meth:`Atmosphere.us76`.

        Returns
        -------
        float or None
            None for an ``energy_m`` end (it fixes no speed). For an orbit, the circular
            speed relative to the rotating Earth, ``sqrt(μ/r) − Ω_γ r`` (see
            :meth:`end_energy`).
        """
        end = self.end
        if end.kind == "energy":
            return None
        if end.kind == "orbit":
            radius = EARTH_RADIUS + end.orbit_altitude_m
            return math.sqrt(G_STANDARD * EARTH_RADIUS**2 / radius) - self.omega_gamma * radius
        if end.speed_m_s is not None:
            return end.speed_m_s
        if atmosphere is None:
            from .atmosphere import Atmosphere  # tabulated on demand: only a Mach target needs it

            atmosphere = Atmosphere.us76()
        return end.mach * float(atmosphere(end.altitude_m).speed_of_sound)

    def end_energy(self, atmosphere=None) -> float:
        """Energy height of the end. [m]

        Parameters
        ----------
        atmosphere : Atmosphere, optional
            For a target given as Mach: the speed of sound at the target altitude comes
            from it; default :meth:`Atmosphere.us76` (U.S. Standard Atmosphere 1976).

        Returns
        -------
        float
            A point: ``E(h, V)`` with this mission's Earth model. ``energy_m``: that
            value. An orbit: ``E(h_o, V_c − Ω_γ (R + h_o))`` with the circular speed
            ``V_c = sqrt(μ/(R + h_o))``, ``μ = g_s R²``.

        Notes
        -----
        E is reckoned with the speed relative to the rotating Earth (docs/method.md: Conventions), so the
        orbit's speed is the inertial circular speed less the Earth's rotation along the
        flight path, ``V_c − Ω_γ (R + h_o)`` (exact for the along-track component on the
        launch great circle): eastward from the equator at 100 km, 7 844 − 472 m/s, and
        E about 2.869e6 m (3.235e6 m for the inertial speed).
        """
        end = self.end
        if end.kind == "energy":
            return end.energy_m
        altitude = end.orbit_altitude_m if end.kind == "orbit" else end.altitude_m
        return float(energy_height(altitude, self.end_speed(atmosphere), flat_earth=self.flat_earth))


# --------------------------------------------------------------------------------------
# Validation


def _name(key: Any) -> str:
    key = str(key)
    return key if key.isprintable() and key else repr(key)  # keep every message on one line


def _fail(source: str, path: str, value: Any, expected: str) -> NoReturn:
    raise MissionError(f"{source}: {path}={show_value(value)}: {expected}")


def _missing(source: str, path: str, expected: str) -> NoReturn:
    raise MissionError(f"{source}: {path} is missing: {expected}")


def _present(data: dict) -> dict:
    return {k: v for k, v in data.items() if v is not None}


def _check_keys(source: str, prefix: str, data: dict, known: tuple[str, ...]) -> None:
    for key, value in data.items():
        if key in known:
            continue
        name = _name(key)
        close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        where = f"[{prefix}] " if prefix else ""
        _fail(source, f"{prefix}.{name}" if prefix else name, value,
              f"unknown key{hint} (known {where}keys: {', '.join(known)})")


def _section(source: str, data: dict, key: str, *, required: bool) -> dict:
    if key not in data:
        if required:
            _missing(source, key, f"expected the [{key}] table")
        return {}
    value = data[key]
    if not isinstance(value, dict):
        _fail(source, key, value, f"expected a table ([{key}] section)")
    return _present(value)


def _end_kind(source: str, given: dict) -> str:
    """Which kind of end the keys present (non-None) make; raises unless exactly one."""
    point = [k for k in ("altitude_m", "speed_m_s", "mach") if k in given]
    alone = [k for k in ("energy_m", "orbit_altitude_m") if k in given]
    if "flight_path_angle_deg" in given and not point and alone:
        _fail(source, "end.flight_path_angle_deg", given["flight_path_angle_deg"],
              f"only a target point takes a flight path angle; {alone[0]} stands alone")
    kinds = (["point"] if point or "flight_path_angle_deg" in given else []) + [
        "energy" if k == "energy_m" else "orbit" for k in alone]
    if not kinds:
        _fail(source, "end", given, _ONE_END)
    if len(kinds) > 1:
        _fail(source, "end", given, f"several kinds of end ({', '.join(kinds)}); " + _ONE_END)
    if kinds[0] == "point":
        if "altitude_m" not in given:
            _missing(source, "end.altitude_m", "a target point needs altitude_m with speed_m_s or mach")
        if "speed_m_s" in given and "mach" in given:
            _fail(source, "end.mach", given["mach"], "expected speed_m_s or mach, not both")
        if "speed_m_s" not in given and "mach" not in given:
            _missing(source, "end.speed_m_s or end.mach", "a target point needs speed_m_s or mach with altitude_m")
    return kinds[0]


def _number(source: str, path: str, value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        _fail(source, path, value, f"expected a number: {what}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        _fail(source, path, value, f"expected a finite number (no NaN or infinity): {what}")
    return number


def _altitude(source: str, path: str, value: Any) -> float:
    h = _number(source, path, value, "an altitude in m")
    if not ALTITUDE_MIN <= h <= ALTITUDE_MAX:
        _fail(source, path, value, f"expected an altitude from {ALTITUDE_MIN:g} to {ALTITUDE_MAX:g} m")
    return h


def _path_angle(source: str, path: str, value: Any) -> float:
    gamma = _number(source, path, value, "a flight path angle in deg")
    if not abs(gamma) <= 90.0:
        _fail(source, path, value, "expected a flight path angle from -90 to 90 deg")
    return gamma


def _positive(source: str, path: str, value: Any, what: str) -> float:
    x = _number(source, path, value, what)
    if not x > 0.0:
        _fail(source, path, value, f"expected {what} > 0")
    return x


def _validate(m: Mission) -> None:
    """Check every field of ``m`` and normalise its numbers to float (in place: frozen)."""
    src = m.source if isinstance(m.source, str) else str(m.source)
    if not isinstance(m.vehicle, str) or not m.vehicle.strip():
        _fail(src, "vehicle", m.vehicle, "expected a non-empty string: a shipped vehicle's name or a vehicle's name")
    if not isinstance(m.flat_earth, bool):
        _fail(src, "flat_earth", m.flat_earth, "expected true or false")
    K = _number(src, "K_kg_m3", m.K_kg_m3, "a fuel-volume weight in kg/m^3")
    if not K >= 0.0:
        _fail(src, "K_kg_m3", m.K_kg_m3, "expected a fuel-volume weight >= 0 kg/m^3")

    s = m.start
    if not isinstance(s, Start):
        _fail(src, "start", s, "expected a Start (Mission.from_dict takes the dict form)")
    start = Start(
        altitude_m=_altitude(src, "start.altitude_m", s.altitude_m),
        speed_m_s=_positive(src, "start.speed_m_s", s.speed_m_s, "a speed in m/s"),
        flight_path_angle_deg=_path_angle(src, "start.flight_path_angle_deg", s.flight_path_angle_deg),
        mass_kg=_positive(src, "start.mass_kg", s.mass_kg, "a mass in kg"),
        latitude_deg=None if s.latitude_deg is None else _number(src, "start.latitude_deg", s.latitude_deg,
                                                                 "a latitude in deg"),
        azimuth_deg=None if s.azimuth_deg is None else _number(src, "start.azimuth_deg", s.azimuth_deg,
                                                               "an azimuth in deg from north towards east"),
    )
    if m.flat_earth and (start.latitude_deg is not None or start.azimuth_deg is not None):
        key, value = ("latitude_deg", s.latitude_deg) if s.latitude_deg is not None else ("azimuth_deg", s.azimuth_deg)
        _fail(src, f"start.{key}", value,
              "a flat Earth does not rotate: remove latitude_deg and azimuth_deg, or set flat_earth = false")
    if start.latitude_deg is not None and start.azimuth_deg is None:
        _missing(src, "start.azimuth_deg", "latitude_deg and azimuth_deg go together: give both or neither")
    if start.azimuth_deg is not None and start.latitude_deg is None:
        _missing(src, "start.latitude_deg", "latitude_deg and azimuth_deg go together: give both or neither")
    if start.latitude_deg is not None and not -90.0 <= start.latitude_deg <= 90.0:
        _fail(src, "start.latitude_deg", s.latitude_deg, "expected a latitude from -90 to 90 deg")

    e = m.end
    if not isinstance(e, End):
        _fail(src, "end", e, "expected an End (Mission.from_dict takes the dict form)")
    given = {k: getattr(e, k) for k in _END_KEYS if getattr(e, k) is not None}
    kind = _end_kind(src, given)
    if e.kind != kind:
        expected = (f"expected {kind!r} for the keys given ({', '.join(given)})" if e.kind in _END_KINDS
                    else f"expected one of {', '.join(repr(k) for k in _END_KINDS)}")
        _fail(src, "end.kind", e.kind, expected)
    if kind == "point":
        end = End(
            kind=kind,
            altitude_m=_altitude(src, "end.altitude_m", e.altitude_m),
            speed_m_s=None if e.speed_m_s is None else _positive(src, "end.speed_m_s", e.speed_m_s, "a speed in m/s"),
            mach=None if e.mach is None else _positive(src, "end.mach", e.mach, "a Mach number"),
            flight_path_angle_deg=_path_angle(src, "end.flight_path_angle_deg",
                                              0.0 if e.flight_path_angle_deg is None else e.flight_path_angle_deg),
        )
    elif kind == "energy":
        end = End(kind=kind, energy_m=_number(src, "end.energy_m", e.energy_m, "an energy height in m"))
    else:
        h = _positive(src, "end.orbit_altitude_m", e.orbit_altitude_m, "an orbit altitude in m")
        if h > ALTITUDE_MAX:
            _fail(src, "end.orbit_altitude_m", e.orbit_altitude_m, f"expected an orbit altitude of at most {ALTITUDE_MAX:g} m")
        if m.flat_earth:
            _fail(src, "end.orbit_altitude_m", e.orbit_altitude_m, "a flat Earth has no orbits: set flat_earth = false")
        end = End(kind=kind, orbit_altitude_m=h)

    lim = m.limits
    if not isinstance(lim, Limits):
        _fail(src, "limits", lim, "expected a Limits (Mission.from_dict takes the dict form)")
    limits = Limits(
        min_altitude_m=None if lim.min_altitude_m is None else _number(src, "limits.min_altitude_m", lim.min_altitude_m,
                                                                       "an altitude in m"),
        max_mach=None if lim.max_mach is None else _positive(src, "limits.max_mach", lim.max_mach, "a Mach number"),
    )

    for name, value in (("start", start), ("end", end), ("limits", limits), ("K_kg_m3", K), ("source", src)):
        object.__setattr__(m, name, value)
    E_start, E_end = m.start_energy(), m.end_energy()
    if not E_end > E_start:
        path, value = {"point": ("end", given), "energy": ("end.energy_m", e.energy_m),
                       "orbit": ("end.orbit_altitude_m", e.orbit_altitude_m)}[kind]
        _fail(src, path, value, f"end energy {E_end:.7g} m is not above the start energy {E_start:.7g} m")
    _check_limits_against_ends(m, s, e)


#: A start or end Mach number this close above ``limits.max_mach`` is taken as on it (the
#: tabulated speed of sound is within 4e-4 of the standard's). [1]
_MACH_RTOL = 1e-6


def _speed_of_sound(h: float) -> float:
    from .atmosphere import Atmosphere  # tabulated on demand, once per process

    return float(Atmosphere.us76()(h).speed_of_sound)


def _check_limits_against_ends(m: Mission, s: Start, e: End) -> None:
    """Refuse path limits that the start or the end already breaks (a flight cannot keep them).

    ``s`` and ``e`` are the start and end as given, for the values in the messages; ``m``
    holds them validated.
    """
    src, lim, start, end = m.source, m.limits, m.start, m.end
    if lim.min_altitude_m is not None:
        floor = f"limits.min_altitude_m={show_value(m.limits.min_altitude_m)}"
        if start.altitude_m < lim.min_altitude_m:
            _fail(src, "start.altitude_m", s.altitude_m,
                  f"expected a start at or above {floor} m: the flight would start below its own altitude limit")
        for key in ("altitude_m", "orbit_altitude_m"):
            h = getattr(end, key)
            if h is not None and h < lim.min_altitude_m:
                _fail(src, f"end.{key}", getattr(e, key),
                      f"expected an end at or above {floor} m: the flight would have to end below its own altitude limit")
    if lim.max_mach is not None:
        mach0 = start.speed_m_s / _speed_of_sound(start.altitude_m)
        if mach0 > lim.max_mach * (1.0 + _MACH_RTOL):
            _fail(src, "limits.max_mach", lim.max_mach,
                  f"expected a Mach limit at or above the start's Mach {mach0:.6g} (start.speed_m_s="
                  f"{show_value(s.speed_m_s)} at start.altitude_m={show_value(s.altitude_m)}, US76): the flight would "
                  "start above its own Mach limit")
        if end.kind == "point":
            if end.mach is not None:
                mach1, given = end.mach, f"end.mach={show_value(e.mach)}"
            else:
                mach1 = end.speed_m_s / _speed_of_sound(end.altitude_m)
                given = (f"end.speed_m_s={show_value(e.speed_m_s)} at end.altitude_m={show_value(e.altitude_m)}, US76")
            if mach1 > lim.max_mach * (1.0 + _MACH_RTOL):
                _fail(src, "limits.max_mach", lim.max_mach,
                      f"expected a Mach limit at or above the end's Mach {mach1:.6g} ({given}): the flight would have to "
                      f"end above its own Mach limit")


# --------------------------------------------------------------------------------------
# Files


def load_mission(path: str | os.PathLike) -> Mission:
    """Read and validate a mission file.

    Parameters
    ----------
    path : str or path-like
        A TOML mission file (schema: ``runtime/missions/README.md``).

    Returns
    -------
    Mission
        With ``source`` the path as given.

    Raises
    ------
    MissionError
        If the file is missing, not a regular file (a directory, FIFO or device), over
        1 MiB, unreadable, not TOML, or not a valid mission; the message names the file.
        A UTF-8 byte-order mark at the start is allowed (and dropped).
    """
    source = os.fspath(path) if isinstance(path, os.PathLike) else str(path)
    raw = read_input_file(path, "mission file", MissionError, source=source)
    try:
        text = toml_text(raw)
    except UnicodeDecodeError as exc:
        raise MissionError(f"{source}: not a TOML file (not UTF-8 text: {exc.reason} at byte {exc.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        reason = " ".join(str(exc).split())
        raise MissionError(f"{source}: not a TOML file ({reason})") from None
    return Mission.from_dict(data, source=source)


def shipped_missions() -> list[str]:
    """Names of the vehicles that have a default mission shipped with eclimb."""
    folder = resources.files("eclimb.runtime.missions")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def default_mission(vehicle_name: str) -> Mission:
    """The default mission shipped for a vehicle (``runtime/missions/<name>.toml``).

    Parameters
    ----------
    vehicle_name : str
        A vehicle with a shipped mission (:func:`shipped_missions`).

    Returns
    -------
    Mission

    Raises
    ------
    MissionError
        If no mission ships for that vehicle.
    """
    names = shipped_missions()
    if not isinstance(vehicle_name, str) or vehicle_name not in names:
        raise MissionError(
            f"no shipped mission for vehicle {vehicle_name!r} (missions ship for: {', '.join(names)}); "
            "write a mission file (schema: runtime/missions/README.md) and load it with load_mission")
    resource = resources.files("eclimb.runtime.missions").joinpath(f"{vehicle_name}.toml")
    with resources.as_file(resource) as path:
        mission = load_mission(path)
    if mission.vehicle != vehicle_name:
        raise MissionError(f"{mission.source}: vehicle={mission.vehicle!r}: expected {vehicle_name!r}, "
                           "the vehicle this shipped mission is named after")
    return mission

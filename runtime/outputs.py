"""What the files eclimb writes for other tools have in common: CF global attributes,
units on every summary number, and the CSV layout (issue 16).

netCDF files (a trajectory, a closure, a study) keep CF/UDUNITS unit spellings
("m s-1", "kg m-3", "1"); a summary number kept in the global attributes (a flight's
``final_time``, a closure's ``payload_mass``) has a companion ``<name>_units``
attribute. CSV files spell units as Aviary's and OpenMDAO's files do ("m/s",
"kg/m**3", "unitless"), in a ``name (units)`` header row, with the summary and the
legend of a label column (a flight's ``phase``) as ``#`` comment lines above it::

    # title: Trajectory of f4 ...
    # final_time: 321.5 s
    # phase: branch = ..., departure = ..., rejoin = ..., terminal = ...
    t (s),h (m),V (m/s),...,phase
    0,100,135.964,...,branch

Numeric columns come first and text columns (``phase``, ``status``) last. Readers:
``pandas.read_csv(path, comment="#")``; numpy, skipping the comment lines itself
(``skiprows`` counts them)::

    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    data = np.loadtxt(lines, delimiter=",", skiprows=1, usecols=range(n_numeric))

where ``n_numeric`` is given in the ``# columns:`` comment line.
"""

from __future__ import annotations

import datetime as _dt
import math
import re

import numpy as np
import xarray as xr

from .errors import OptionError

__all__ = ["REFERENCES", "aviary_units", "cf_attributes", "cost_units", "flight_summary_units", "with_units",
           "write_csv"]

#: The paper the method is from (the tables' ``references`` too).
REFERENCES = "Ardema, Bowles, Terjesen & Whittaker, Approximate Altitude Transitions for High-Speed Aircraft"

#: Units (CF) of the summary numbers a flight keeps in its attributes (``cost`` and
#: ``energy_state_cost`` by objective: :func:`cost_units`).
FLIGHT_SUMMARY_UNITS = {
    "final_time": "s",
    "fuel_used": "kg",
    "fuel_volume_used": "m3",
    "K": "kg m-3",
    "out_of_table": "1",
    "out_of_table_time": "s",
    "out_of_table_energy": "m",
    "end_error_altitude": "m",
    "end_error_speed": "m s-1",
    "end_error_flight_path_angle": "rad",
    "end_error_energy": "m",
    "insertion_altitude_remaining": "m",
    "insertion_speed_remaining": "m s-1",
    "insertion_flight_path_angle": "rad",
    "energy_state_time": "s",
    "energy_state_fuel": "kg",
    "transitions_flown": "1",
    "jumps_tracked_through": "1",
    "searches": "1",
    "rejoin_dh_max": "m",
}

#: Units (CF) of a closure's (:func:`~eclimb.runtime.sizing.close_vehicle`) attributes.
CLOSURE_SUMMARY_UNITS = {
    "payload_mass": "kg",
    "payload_volume": "m3",
    "reference_gross_mass": "kg",
    "reference_area_at_reference_mass": "m2",
    "tolerance": "kg",
    "fixed_mass": "kg",
    "structure_fraction": "1",
    "propellant_volume_mass": "kg m-3",
    "payload_volume_mass": "kg m-3",
}


def cf_attributes(title: str, command: str | None = None) -> dict:
    """The CF global attributes of a file eclimb writes (as a table's).

    Parameters
    ----------
    title : str
        What the file holds (one line).
    command : str, optional
        What wrote it: a command line (``"eclimb fly f4 --out x.nc"``) or the API call
        (``"eclimb.fly"``); recorded in ``history`` after the time (UTC).

    Returns
    -------
    dict
        ``Conventions`` ("CF-1.8"), ``title``, ``history``, ``source`` (eclimb and its
        version) and ``references`` (the paper).
    """
    from eclimb import __version__

    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    history = f"{now}: written by eclimb {__version__}" + (f" ({command})" if command else "")
    return {"Conventions": "CF-1.8", "title": str(title), "history": history, "source": f"eclimb {__version__}",
            "references": REFERENCES}


def cost_units(objective: str) -> str:
    """Units (CF) of a flight's cost: kg for the fuel objective (fuel + K x volume), s for time."""
    return "s" if objective == "time" else "kg"


def flight_summary_units(objective: str) -> dict:
    """:data:`FLIGHT_SUMMARY_UNITS` with the cost's units of the objective."""
    u = cost_units(objective)
    return {**FLIGHT_SUMMARY_UNITS, "cost": u, "energy_state_cost": u}


def with_units(attrs: dict, units: dict) -> dict:
    """``attrs`` with a ``<name>_units`` attribute after each number of ``units`` it holds."""
    out = {}
    for key, value in attrs.items():
        out[key] = value
        if key in units:
            out[f"{key}_units"] = units[key]
    return out


_TOKEN = re.compile(r"^([A-Za-z]+)(-?\d+)?$")


def aviary_units(units: str | None) -> str:
    """A CF/UDUNITS unit string as Aviary's and OpenMDAO's files spell it: "m s-1" ->
    "m/s", "kg m-3" -> "kg/m**3", "m3" -> "m**3", "1" (or none) -> "unitless"."""
    if units is None or str(units).strip() in ("", "1"):
        return "unitless"
    num, den = [], []
    for token in str(units).split():
        m = _TOKEN.match(token)
        if m is None:
            return str(units)  # not a product of powers: as it is
        base, power = m.group(1), int(m.group(2) or 1)
        (num if power > 0 else den).append(base if abs(power) == 1 else f"{base}**{abs(power)}")
    return "*".join(num or ["1"]) + "".join(f"/{d}" for d in den)


def _labels(da: xr.DataArray) -> np.ndarray | None:
    """A flag variable's values as their ``flag_meanings`` (a text column), else None."""
    meanings = da.attrs.get("flag_meanings")
    values = da.attrs.get("flag_values")
    if meanings is None or values is None or da.dtype.kind not in "iu":
        return None
    names = dict(zip(np.asarray(values).tolist(), str(meanings).split()))
    return np.array([names.get(int(x), "") for x in da.values], dtype=object)


def _text(value) -> str:
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.10g}"
    return " ".join(str(value).split())  # one line


#: What a flight's phases mean (the CSV's legend of the ``phase`` column).
PHASE_LEGEND = {
    "branch": "tracking the energy-state path",
    "departure": "a transition's first arc (load factor n1), from the departure energy",
    "rejoin": "its second arc (load factor n2), to the rejoin of the path",
    "terminal": "the terminal manoeuvre (the zoom to a target point)",
}


def write_csv(ds: xr.Dataset, path) -> None:
    """A one-dimensional Dataset as CSV: the global attributes (the summary, each number
    with its units) and the legend of each label column as ``#`` lines, then a
    ``name (units)`` header (Aviary/OpenMDAO unit spellings) and one row per point; the
    dimension's coordinate first, numbers next, text columns (flag variables written as
    their labels, e.g. ``phase``; ``status``) last.

    Raises
    ------
    ValueError
        A Dataset with more than one dimension, or a variable on another.
    """
    import csv

    if len(ds.dims) != 1:
        raise OptionError(f"CSV: expected a Dataset with one dimension, got {dict(ds.sizes)} (write .nc instead)")
    dim = next(iter(ds.dims))
    numeric, text = [], []
    names = ([dim] if dim in ds.coords else []) + [n for n in ds.data_vars]
    for name in names:
        da = ds[name]
        if da.dims != (dim,):
            raise OptionError(f"CSV: variable {name!r} is over {da.dims}, not ({dim!r},) (write .nc instead)")
        labels = _labels(da)
        if labels is not None:
            text.append((name, labels, da))
        elif da.dtype.kind in "fiub":
            numeric.append((f"{name} ({aviary_units(da.attrs.get('units'))})", da.values.astype(np.float64)))
        else:
            text.append((name, da.values.astype(str), da))
    attrs = ds.attrs
    comments = []
    for key, value in attrs.items():
        if key.endswith("_units") and key[:-6] in attrs:
            continue
        unit = attrs.get(f"{key}_units")
        unit = f" {aviary_units(unit)}" if unit is not None and aviary_units(unit) != "unitless" else ""
        comments.append(f"{key}: {_text(value)}{unit}")
    for name, _, da in text:
        legend = PHASE_LEGEND if name == "phase" else None
        meanings = da.attrs.get("flag_meanings")
        if legend is not None:
            comments.append(f"{name}: " + "; ".join(f"{k} = {v}" for k, v in legend.items()))
        elif meanings is not None:
            comments.append(f"{name}: {_text(meanings)}")
    comments.append(f"columns: {len(numeric)} numeric" + (f", then {len(text)} text ("
                                                           f"{', '.join(n for n, _, _ in text)})" if text else ""))
    with open(path, "w", newline="") as f:
        for line in comments:
            f.write(f"# {line}\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow([h for h, _ in numeric] + [n for n, _, _ in text])
        cols = [c for _, c in numeric] + [c for _, c, _ in text]
        for row in zip(*cols):
            w.writerow([x if isinstance(x, str) else ("nan" if not math.isfinite(x) else f"{x:.10g}") for x in row])

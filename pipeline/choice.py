"""The build's choice at each jump: whether the runtime's law does better flying the best
transition pair or tracking the path straight through (the table's ``track_cost`` and
``pair_cost``, which ``transitions="auto"`` reads), measured by flying both with the
runtime's own flight (:mod:`eclimb.runtime.flight`).
"""

from __future__ import annotations

import math
import os

import numpy as np
import xarray as xr

from eclimb.runtime.atmosphere import Atmosphere
from eclimb.runtime.constants import EARTH_RADIUS, G_STANDARD
from eclimb.runtime.flight import FlightSettings, _climb, law_params
from eclimb.runtime.guidance import END, R_COST, ZOOM_SIZE, guide_at
from eclimb.runtime.guide import resolve_guide
from eclimb.runtime.schema import CHOICE_VARIABLES
from eclimb.runtime.table_vehicle import check_vehicle_sha256, table_vehicle
from eclimb.runtime.vehicle import Vehicle

__all__ = ["transition_choice"]


def transition_choice(table: xr.Dataset, dt: float = 1.0, *,
                      vehicle: Vehicle | str | os.PathLike | None = None) -> dict:
    """For each jump of a table, the cost of flying through it with the runtime's law
    (:mod:`eclimb.runtime.flight`): tracking h* straight through, against flying the best
    pair (the lookup behind ``transitions="auto"``). The table build calls this and
    stores the result (:data:`~eclimb.runtime.schema.CHOICE_VARIABLES`).

    Both flights start on the path (h*, V*, γ*) at the same energy before the best
    pair's departure and stop at the same energy after its rejoin, with room for the
    tracking law to close the rejoin's altitude offset: ``E0 = E_d − 0.1 (Ē − E_d)``,
    ``E1 = Ē + 3 (Ē − E0)``, within the neighbouring jumps and the energy axis.

    Parameters
    ----------
    table : xarray.Dataset
        A table with its transitions (every variable but these two).
    dt : float
        Step of both flights. [s]
    vehicle : Vehicle, str or path, optional
        The table's vehicle; by default
        :func:`~eclimb.runtime.table_vehicle.table_vehicle` (during a build: the file
        being built).

    Returns
    -------
    dict
        ``track_cost``, ``pair_cost`` [kg, or s for the time objective], ``choice_E0``,
        ``choice_E1`` [m]: arrays (jump, mass, K), NaN where the jump has no flown pair
        or a flight did not reach E1.

    Raises
    ------
    TableError
        If the vehicle is not the table's (``vehicle_sha256``), or none is found.
    """
    v = table_vehicle(table, vehicle)  # not checked_table_vehicle: the table is being built, not complete yet
    check_vehicle_sha256(table, v)
    atm = Atmosphere.us76()
    flat = table.attrs["earth_model"] == "flat"
    shape = table["jump_E"].shape
    out = {name: np.full(shape, np.nan) for name in CHOICE_VARIABLES}
    energy, masses, Ks = table["energy"].values, table["mass"].values, table["K"].values
    gd = np.zeros(9)
    fixed = FlightSettings(search=False)  # the table's departures: what it stores is compared
    for k, K in enumerate(Ks):
        guide = resolve_guide(table, float(K), None, "table")
        p = law_params(fixed, objective=table.attrs["objective"], omega_gamma=float(table.attrs["omega_gamma"]),
                       flat_earth=flat, K=float(K), dt=dt, mass_min=float(v.mass_range[0]))
        for j, m in enumerate(masses):
            col = table["jump_E"].values[:, j, k]
            order = np.argsort(np.where(np.isfinite(col), col, np.inf))
            for rank, s in enumerate(order):
                Ebar = col[s]
                b1, b2 = table["best_n1"].values[s, j, k], table["best_n2"].values[s, j, k]
                if not (np.isfinite(Ebar) and np.isfinite(b1)):
                    continue
                hit = np.argwhere((table["transition_n1"].values[s, :, :, j, k] == b1)
                                  & (table["transition_n2"].values[s, :, :, j, k] == b2))[0]
                E_d = float(table["depart_E"].values[s, hit[0], hit[1], j, k])
                lower = col[order[rank - 1]] if rank > 0 else energy[0]
                upper = col[order[rank + 1]] if rank + 1 < col.size and np.isfinite(col[order[rank + 1]]) \
                    else energy[-1]
                E0 = max(E_d - 0.1 * (Ebar - E_d), 0.5 * (lower + E_d) if rank > 0 else energy[0])
                E1 = min(Ebar + 3.0 * (Ebar - E0), 0.5 * (Ebar + upper) if upper < energy[-1] else energy[-1])
                if not guide_at(guide, E0, float(m), 0, gd):
                    continue
                h = gd[0]
                pot = h if flat else h * EARTH_RADIUS / (EARTH_RADIUS + h)
                V = math.sqrt(max(2.0 * G_STANDARD * (E0 - pot), 1.0))
                gamma = math.asin(min(max(gd[1] * gd[2] / V, -1.0), 1.0))
                y0 = np.array([h, V, gamma, float(m), 0.0, 0.0, 0.0])
                costs = []
                for fly_pair in (False, True):
                    q = p._replace(fly_transitions=fly_pair)
                    rec, n, reason, _, _, _ = _climb(guide, v.model, atm, q, y0, E1, np.zeros(ZOOM_SIZE), fixed)
                    costs.append(rec[n - 1, R_COST] if reason == END else np.nan)
                out["track_cost"][s, j, k], out["pair_cost"][s, j, k] = costs
                out["choice_E0"][s, j, k], out["choice_E1"][s, j, k] = E0, E1
    return out

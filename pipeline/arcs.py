"""The trajectories of a table's transitions, flown again from the table.

A table keeps each transition's end points (departure, Ē, hand-over to the tracking law)
and its costs, not its path. :func:`transition_arcs` flies them again the way the build
does (:func:`~eclimb.pipeline.choice.fly_window`: the runtime's flight, searches off,
over the jump's stored window ``choice_E0``..``choice_E1``) and returns each
transition's steps, from its departure to its hand-over; the end points and costs are
the table's (tested).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from eclimb.runtime.atmosphere import Atmosphere
from eclimb.runtime.errors import OptionError, show_value
from eclimb.runtime.guidance import DEPARTURE, R_E, R_GAMMA, R_H, R_M, R_N, R_PHASE, R_T, R_V
from eclimb.runtime.guide import resolve_guide
from eclimb.runtime.schema import TRANSITION_STATUS
from eclimb.runtime.table_vehicle import checked_table_vehicle
from eclimb.runtime.vehicle import Vehicle

from .choice import fly_window, pair_guide, transition_span, window_params

__all__ = ["transition_arcs"]

#: Columns of a flight's record kept: t, h, V, γ, m, E, the load factor.
_REC = {"t": R_T, "h": R_H, "V": R_V, "gamma": R_GAMMA, "m": R_M, "E": R_E, "n": R_N}


def _node(table: xr.Dataset, axis: str, value: float) -> int:
    nodes = table[axis].values
    hit = np.flatnonzero(np.isclose(nodes, value, rtol=1e-12, atol=0.0))
    if hit.size != 1:
        raise OptionError(f"{axis}={show_value(value)}: expected one of the table's nodes "
                          f"{', '.join(f'{x:g}' for x in nodes)}")
    return int(hit[0])


def transition_arcs(table: xr.Dataset, mass: float, K: float, jump: int = 0, pairs=None, *,
                    vehicle: Vehicle | str | None = None) -> xr.Dataset:
    """Fly again the transitions a table stores at one jump, keeping their trajectories.

    Parameters
    ----------
    table : xarray.Dataset
        A table (:func:`~eclimb.open_table`).
    mass, K : float
        The column: a node of the table's mass and K axes. [kg], [kg m-3]
    jump : int, optional
        Which jump of the column, counted upwards in energy (0: the first the ascent meets).
    pairs : sequence of (float, float), optional
        The (n1, n2) pairs to fly, values of the table's ``n1``, ``n2`` axes; by default
        every pair whose ``transition_status`` is ``ok``.
    vehicle : Vehicle, str or path, optional
        The table's vehicle (default: the one it is flown with,
        :func:`~eclimb.runtime.table_vehicle.table_vehicle`); its sha256 must be the table's.

    Returns
    -------
    xarray.Dataset
        Over ``(pair, step)``, one row per step from the departure to the hand-over:
        ``t`` [s] from the departure, ``h``, ``V``, ``gamma``, ``m``, ``E``, the load
        factor ``n`` and ``arc`` (1 on n1 from the departure through Ē, 2 on the rejoin
        arc, −1 after the pair's end; NaN states there); over ``pair``: ``n1``, ``n2`` (as
        flown) and the table's ``V_bar``, ``depart_E``, ``h_bar``, ``rejoin_E``,
        ``transition_time``, ``transition_fuel``. The jump's ``E_bar``, ``kind``, the column
        and the window flown (``choice_E0``, ``choice_E1``) in the attributes.

    Raises
    ------
    ValueError
        A mass or K that is not a node, no such jump, or a pair not in the table or not
        flown there (naming its status).
    TableError
        A vehicle that is not the table's.
    """
    vehicle = checked_table_vehicle(table, vehicle)
    j, k = _node(table, "mass", mass), _node(table, "K", K)
    col = table.isel(mass=j, K=k)
    slots = np.flatnonzero(np.isfinite(col.jump_E.values))
    slots = slots[np.argsort(col.jump_E.values[slots])]
    if not (isinstance(jump, (int, np.integer)) and 0 <= jump < slots.size):
        raise OptionError(f"jump={show_value(jump)}: expected 0..{slots.size - 1} (the column at {mass:g} kg, "
                          f"K {K:g} has {slots.size} jump(s))")
    slot = int(slots[jump])
    c = col.isel(jump=slot)
    n1_axis, n2_axis = table.n1.values, table.n2.values
    if pairs is None:
        index = [(a, b) for a in range(n1_axis.size) for b in range(n2_axis.size)
                 if int(c.transition_status[a, b]) == 0]
    else:
        index = []
        for pair in pairs:
            try:
                p1, p2 = (float(x) for x in pair)
            except (TypeError, ValueError):
                raise OptionError(f"pairs: {show_value(pair)}: expected (n1, n2) numbers") from None
            a = np.flatnonzero(np.isclose(n1_axis, p1))
            b = np.flatnonzero(np.isclose(n2_axis, p2))
            if a.size != 1 or b.size != 1:
                raise OptionError(f"pairs: {show_value(pair)}: expected n1 in {list(n1_axis)} and n2 in {list(n2_axis)}")
            status = int(c.transition_status[a[0], b[0]])
            if status != 0:
                raise OptionError(f"pairs: {show_value(pair)}: the table does not fly it at this jump "
                                  f"({TRANSITION_STATUS[status]})")
            index.append((int(a[0]), int(b[0])))

    def pick(name):
        return np.array([float(c[name][a, b]) for a, b in index])

    E0, E1 = float(c.choice_E0), float(c.choice_E1)
    p = window_params(table, float(table.K[k]))
    track = resolve_guide(table, float(table.K[k]), None, "track")
    atm = Atmosphere.us76()
    rows = []
    for a, b in index:
        rec, _ = fly_window(pair_guide(track, table, k, slot, a, b), vehicle, atm, p, E0, E1, float(table.mass[j]))
        d, _, hand = transition_span(rec, slot)
        span = rec[d:hand + 1]
        steps = {name: span[:, col] for name, col in _REC.items()}
        steps["t"] = steps["t"] - span[0, R_T]
        steps["arc"] = np.where(span[:, R_PHASE] == DEPARTURE, 1, 2)
        steps["arc"][-1] = steps["arc"][-2]  # the hand-over's row ends the rejoin arc
        rows.append(steps)
    L = len(index)
    n_step = max(len(r["t"]) for r in rows) if rows else 0
    data = {name: np.full((L, n_step), np.nan) for name in _REC}
    arc_code = np.full((L, n_step), -1, dtype=np.int8)
    for lane, r in enumerate(rows):
        for name in _REC:
            data[name][lane, :len(r["t"])] = r[name]
        arc_code[lane, :len(r["t"])] = r["arc"]
    dims = ("pair", "step")
    out = xr.Dataset(
        {"t": (dims, data["t"], {"units": "s", "long_name": "time from the departure"}),
         "arc": (dims, arc_code, {"long_name": "arc: 1 at n1 from the departure through E bar, 2 the rejoin arc, "
                                               "-1 after the end"}),
         "h": (dims, data["h"], {"units": "m"}), "V": (dims, data["V"], {"units": "m s-1"}),
         "gamma": (dims, data["gamma"], {"units": "rad"}), "m": (dims, data["m"], {"units": "kg"}),
         "E": (dims, data["E"], {"units": "m", "long_name": "energy height"}),
         "n": (dims, data["n"], {"units": "1", "long_name": "load factor (L + T_gamma)/(m g) flown"}),
         "n1": ("pair", pick("transition_n1")), "n2": ("pair", pick("transition_n2"))},
        attrs={"E_bar": float(c.jump_E), "kind": {1: "dive", 2: "climb"}.get(int(c.jump_kind), "?"),
               "mass": float(table.mass[j]), "K": float(table.K[k]), "jump": int(jump), "choice_E0": E0,
               "choice_E1": E1})
    for name in ("V_bar", "depart_E", "h_bar", "rejoin_E", "transition_time", "transition_fuel"):
        out[name] = ("pair", pick(name), dict(table[name].attrs))
    return out

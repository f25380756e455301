"""The trajectories of a table's transitions, flown again from the table.

A table keeps each transition's end points (departure, V̄ at Ē, rejoin) and its costs,
not its path. :func:`transition_arcs` flies the two arcs again with the build's own code
(:func:`~eclimb.pipeline.transitions.fly_arc_paths`: the same kernel, a flight's RK4
steps, every step's state kept), from the branch state the build departs from, and
returns them; the end points and costs are the table's to rounding (tested).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from eclimb.runtime.earth import energy_height
from eclimb.runtime.errors import OptionError, show_value
from eclimb.runtime.integrator import ARC_RECORD
from eclimb.runtime.schema import TRANSITION_STATUS
from eclimb.runtime.table_vehicle import checked_table_vehicle
from eclimb.runtime.vehicle import Vehicle

from .build import table_column_inputs
from .energy_state import make_problem
from .transitions import ARC_STATUS, _lane_interp, _side_nodes, fly_arc_paths, node_branch_state

__all__ = ["transition_arcs"]

#: Columns of an arc's record kept: t, h, V, γ, m (runtime.integrator.ARC_RECORD).
_REC = [ARC_RECORD.index(name) for name in ("t", "h", "V", "gamma", "m")]


def _node(table: xr.Dataset, axis: str, value: float) -> int:
    nodes = table[axis].values
    hit = np.flatnonzero(np.isclose(nodes, value, rtol=1e-12, atol=0.0))
    if hit.size != 1:
        raise OptionError(f"{axis}={show_value(value)}: expected one of the table's nodes "
                          f"{', '.join(f'{x:g}' for x in nodes)}")
    return int(hit[0])


def transition_arcs(table: xr.Dataset, mass: float, K: float, jump: int = 0, pairs=None, *,
                    vehicle: Vehicle | str | None = None, max_steps: int = 2000) -> xr.Dataset:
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
    max_steps : int, optional
        Steps of 1 s allowed per arc.

    Returns
    -------
    xarray.Dataset
        Over ``(pair, step)``: ``t`` [s] from the departure, ``h``, ``V``, ``gamma``, ``m``,
        ``E`` and ``arc`` (1 before Ē, 2 after, −1 after the pair's end; NaN states there);
        over ``pair``: ``n1``, ``n2`` (as flown) and the table's ``V_bar``, ``depart_E``,
        ``rejoin_E``, ``h_bar``, ``transition_time``, ``transition_fuel``. The jump's ``E_bar``,
        ``kind`` and the column in the attributes.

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

    flat = table.attrs["earth_model"] == "flat"
    pb = make_problem(vehicle, objective=table.attrs["objective"], omega_gamma=float(table.attrs["omega_gamma"]),
                      flat_earth=flat)
    energy = table.energy.values
    vals, _ = table_column_inputs(table, j)
    L = len(index)
    lanes = np.arange(L)
    column = {name: np.repeat(v[:, k, :][None], L, axis=0) for name, v in vals.items()}  # (lane, energy, branch)
    E_bar = np.full(L, float(c.jump_E))
    before = _side_nodes(energy, column, E_bar, before=True)
    after = _side_nodes(energy, column, E_bar, before=False)

    def pick(name):
        return np.array([float(c[name][a, b]) for a, b in index])

    n1, n2, E_d = pick("transition_n1"), pick("transition_n2"), pick("depart_E")
    h, V, gamma, m, pa1, pr1 = node_branch_state(pb, energy, before, np.full(L, float(table.mass[j])))(E_d, lanes)
    # arc 1 up to Ē; arc 2 with the joined branch's throttles until γ crosses its path angle
    pa2 = np.round(_lane_interp((energy, after["pi_a"]), lanes, E_bar * (1 + 1e-9)))
    pr2 = np.round(_lane_interp((energy, after["pi_r"]), lanes, E_bar * (1 + 1e-9)))
    r1, path1, k1 = fly_arc_paths(pb, h, V, gamma, m, n1, pa1, pr1, stop_E=E_bar, max_steps=max_steps)
    r2, path2, k2 = fly_arc_paths(pb, r1.h, r1.V, r1.gamma, r1.m, n2, pa2, pr2, stop_gamma=(energy, after["gamma"]),
                                  max_steps=max_steps)
    for arc, r in ((1, r1), (2, r2)):
        if np.any(r.status == ARC_STATUS.index("time_limit")):
            raise OptionError(f"arc {arc} did not end within max_steps={max_steps}")
        if np.any(r.status != 0):
            raise OptionError(f"arc {arc} stopped short (status {r.status.tolist()}): not the table's transition")
    # each pair's rows (t, arc, h, V, γ, m): arc 1's, then arc 2's after its start (arc 1's
    # end, at Ē), its time running on from there
    rows = []
    for i in lanes:
        one = path1[i, :k1[i]][:, _REC]
        two = path2[i, 1:k2[i]][:, _REC]
        two[:, 0] += r1.t[i]
        steps = np.concatenate([one, two])
        arc = np.r_[np.ones(len(one)), np.full(len(two), 2.0)]
        rows.append(np.c_[steps[:, :1], arc, steps[:, 1:]])
    n_step = max(len(r) for r in rows) if rows else 0
    data = np.full((6, L, n_step), np.nan)
    for lane, r in enumerate(rows):
        data[:, lane, :len(r)] = r.T
    arc_code = np.where(np.isfinite(data[1]), data[1], -1).astype(np.int8)
    E = energy_height(data[2], data[3], flat_earth=flat)
    dims = ("pair", "step")
    out = xr.Dataset(
        {"t": (dims, data[0], {"units": "s", "long_name": "time from the departure"}),
         "arc": (dims, arc_code, {"long_name": "arc: 1 at n1 up to E bar, 2 at n2 to the rejoin, -1 after the end"}),
         "h": (dims, data[2], {"units": "m"}), "V": (dims, data[3], {"units": "m s-1"}),
         "gamma": (dims, data[4], {"units": "rad"}), "m": (dims, data[5], {"units": "kg"}),
         "E": (dims, E, {"units": "m", "long_name": "energy height"}),
         "n1": ("pair", n1), "n2": ("pair", n2)},
        attrs={"E_bar": float(c.jump_E), "kind": {1: "dive", 2: "climb"}.get(int(c.jump_kind), "?"),
               "mass": float(table.mass[j]), "K": float(table.K[k]), "jump": int(jump)})
    for name in ("V_bar", "depart_E", "rejoin_E", "h_bar", "transition_time", "transition_fuel"):
        out[name] = ("pair", pick(name), dict(table[name].attrs))
    return out

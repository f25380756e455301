"""A table turned into the guidance the kernels fly: resolved at one fuel-volume weight K
(:func:`resolve_guide`), and :class:`Guidance`, a table ready to fly that keeps what it
resolved for the next flight.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict

import numpy as np
import xarray as xr

from .atmosphere import Atmosphere
from .branch import LABEL_VARIABLES, jump_energies_at_k, k_cell, resolve_nodes
from .errors import MissionError, OptionError, TableError, show_value
from .file_hash import table_sha256
from .guidance import GUIDE_VARIABLES, Guide
from .schema import FLOWN_AXES
from .table import check_table, open_table
from .table_vehicle import checked_table_vehicle, table_vehicle
from .vehicle import Vehicle

__all__ = ["Guidance", "resolve_guide"]


def _pair_index(table: xr.Dataset, n1, n2) -> tuple[int, int] | None:
    for name, value in (("n1", n1), ("n2", n2)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                                                      np.floating))):
            raise TypeError(f"{name}={show_value(value)}: expected a load factor (a number) or None "
                            f"(got {type(value).__name__})")
    if n1 is None and n2 is None:
        return None
    if n1 is None or n2 is None:
        raise OptionError(f"n1={n1!r}, n2={n2!r}: give both load factors of the transition, or neither")
    out = []
    for name, value in (("n1", n1), ("n2", n2)):
        grid = table[name].values
        hit = np.flatnonzero(np.isclose(grid, float(value), rtol=0, atol=1e-9))
        if hit.size == 0:
            raise OptionError(f"{name}={value!r} is not a tabulated load factor; the table has "
                              f"{', '.join(f'{x:g}' for x in grid)} (dives; a climb flies the swapped pair)")
        out.append(int(hit[0]))
    return out[0], out[1]


def resolve_guide(table: xr.Dataset, K: float, pair: tuple[int, int] | None, mode: str,
                  names: tuple[str, ...] = GUIDE_VARIABLES) -> Guide:
    """The table at the fuel-volume weight K, as the kernels read it.

    Between two K nodes each node's value is interpolated linearly in K on the maximum
    that lies on the same stretch of path (counted by the jumps below it, with the jump
    energies themselves interpolated in K); throttles come from the nearer K node
    (:func:`~eclimb.runtime.branch.resolve_node`). Each jump's transition (the table's
    best pair, or ``pair`` as grid indices) comes from the nearer K node: with ``mode``
    "table" wherever that pair flies, with "auto" only where the table's comparison
    (``pair_cost`` < ``track_cost``) says it beats tracking through, with "track"
    nowhere. ``names``: the branch variables of the Guide's values, starting with
    :data:`~eclimb.runtime.guidance.GUIDE_VARIABLES` (which the flights read).
    """
    if tuple(names[:len(GUIDE_VARIABLES)]) != GUIDE_VARIABLES:
        raise OptionError(f"names={names!r}: expected {GUIDE_VARIABLES!r} first")
    Ks = table["K"].values
    energy = table["energy"].values.astype(np.float64)
    masses = table["mass"].values
    ka, kb, wk = k_cell(Ks.astype(np.float64), float(K))
    near = kb if wk >= 0.5 else ka
    jE = np.ascontiguousarray(table["jump_E"].values, dtype=np.float64)  # (slot, mass, K)
    Ebar = np.empty(jE.shape[:2])
    jump_energies_at_k(jE, ka, kb, wk, Ebar)
    # the two K nodes only (one where K is a node of a one-K table)
    ks = [ka] if ka == kb else [ka, kb]
    raw = np.stack([table[n].values[..., ks].astype(np.float64) for n in names])  # (var, branch, E, mass, k)
    values = np.empty((len(names), 2, energy.size, masses.size))
    resolve_nodes(raw, np.array([n in LABEL_VARIABLES for n in names]), np.ascontiguousarray(jE[:, :, ks]), energy, 0,
                  len(ks) - 1, wk, values)
    # the transition of each jump, from the nearer K node
    n_slot = jE.shape[0]
    pairs = np.zeros((n_slot, masses.size, 4))
    if n_slot and mode != "track":
        # numpy arrays at the nearer K node, taken once (an xarray lookup per element was
        # most of a resolution's 40-60 ms)
        # (pair_cost and track_cost only for "auto": a table being built has no choice yet)
        at = {name: table[name].values[..., near] for name in
              ("transition_status", "transition_n1", "transition_n2", "depart_E")
              + (("best_n1", "best_n2") if pair is None else ()) + (("pair_cost", "track_cost") if mode == "auto" else ())}
        st, tn1, tn2 = at["transition_status"], at["transition_n1"], at["transition_n2"]  # (slot, n1, n2, mass)
        for s in range(n_slot):
            for j in range(masses.size):
                if pair is None:
                    b1 = at["best_n1"][s, j]
                    b2 = at["best_n2"][s, j]
                    hit = np.argwhere((tn1[s, :, :, j] == b1) & (tn2[s, :, :, j] == b2))
                    if not np.isfinite(b1) or hit.size == 0:
                        continue
                    a, b = hit[0]
                else:
                    a, b = pair
                if st[s, a, b, j] != 0:
                    continue
                if mode == "auto" and not (at["pair_cost"][s, j] < at["track_cost"][s, j]):
                    continue  # tracking straight through it was cheaper (or the comparison failed)
                pairs[s, j] = (1.0, float(tn1[s, a, b, j]), float(tn2[s, a, b, j]), float(at["depart_E"][s, a, b, j]))
    kind = table["jump_kind"].values[:, :, near].astype(np.int64)
    guide = Guide(energy, (1.0 / masses)[::-1].copy(), values, Ebar[:, ::-1].copy(), kind[:, ::-1].copy(),
                  pairs[:, ::-1].copy())
    return guide


class _Resolved:
    """What a :class:`Guidance` finds and resolves from its table, shared by the Guidance
    objects of the same table and vehicle (:mod:`eclimb.runtime.prepared`): the vehicle
    (the one given, or found at the first flight) and the guides resolved, the most
    recently used last."""

    def __init__(self, vehicle: Vehicle | None):
        self.vehicle = vehicle
        self.guides: "OrderedDict[tuple, Guide]" = OrderedDict()
        self.lock = threading.Lock()


class Guidance:
    """A table ready to fly: opened once, with its vehicle, the atmosphere and the table
    resolved at each K asked for (kept for the next flight at that K).

    Parameters
    ----------
    table : str, path or xarray.Dataset
        A table file, a shipped vehicle's name, or what :func:`~eclimb.open_table` returned.
    vehicle : Vehicle, str or path, optional
        The vehicle to fly (a :class:`~eclimb.Vehicle`, a vehicle file or a shipped
        vehicle's name), used as given and refused here if it is not the table's
        (``vehicle_sha256``). By default the table's own
        (:func:`~eclimb.runtime.table_vehicle.table_vehicle`: the file it was built from
        while unchanged, else the shipped vehicle of its name), found at the first
        flight, which refuses it if it is not the table's.

    Raises
    ------
    TableError
        If the table's energy or mass axis has one node (a flight moves along both), or
        ``vehicle`` is not the table's (``vehicle_sha256``).
    VehicleFileError
        If ``vehicle`` does not load.

    Notes
    -----
    :func:`~eclimb.fly` given a table (not a Guidance) reuses the Guidance of an earlier
    call with the same table and vehicle (:mod:`eclimb.runtime.prepared`).
    """

    def __init__(self, table, vehicle: Vehicle | str | os.PathLike | None = None):
        # checked once (open_table, or check_table: remembered per Dataset), not per flight
        table = check_table(table) if isinstance(table, xr.Dataset) else open_table(_table_argument(table))
        for axis, why in FLOWN_AXES.items():
            n = table.sizes[axis]
            if n < 2:
                raise TableError(f"{table.attrs.get('path', '<table>')}: axis {axis!r} has {n} node "
                                 f"({table[axis].values[0]:g}); expected at least 2 to fly ({why})")
        # a vehicle given is refused now if it is not the table's, before any mission
        self._bind(table, _Resolved(None if vehicle is None else checked_table_vehicle(table, vehicle)))

    def _bind(self, table: xr.Dataset, resolved: _Resolved) -> None:
        self.table = table
        self.atmosphere = Atmosphere.us76()
        self.table_sha256 = table_sha256(table)
        self._resolved = resolved

    @classmethod
    def _sharing(cls, table: xr.Dataset, resolved: _Resolved) -> "Guidance":
        """A Guidance of ``table`` (checked before) sharing what another Guidance of the
        same table and vehicle resolved."""
        gd = cls.__new__(cls)
        gd._bind(table, resolved)
        return gd

    def vehicle(self, name: str | None = None) -> Vehicle:
        """The vehicle this table is flown with (the one given, else
        :func:`~eclimb.runtime.table_vehicle.table_vehicle`, found once and kept).

        Parameters
        ----------
        name : str, optional
            The vehicle's name as a mission gives it: must be the table's.

        Returns
        -------
        Vehicle

        Raises
        ------
        MissionError
            A ``name`` that is not the table's vehicle.
        TableError
            No vehicle given and none found (:func:`~eclimb.runtime.table_vehicle.table_vehicle`).
        """
        table_name = self.table.attrs["vehicle"]
        if name is not None and name != table_name:
            raise MissionError(f"vehicle={name!r}: the table is for vehicle {table_name!r}")
        if self._resolved.vehicle is None:
            self._resolved.vehicle = table_vehicle(self.table)
        return self._resolved.vehicle

    #: Resolved tables kept (the most recently used; one per K, pair and mode).
    GUIDES_KEPT = 32

    def guide(self, K: float, pair, mode: str) -> Guide:
        """The table at ``K`` with the transitions of ``pair`` and ``mode``
        (:func:`resolve_guide`), resolved once and kept (thread-safe)."""
        key = (float(K), pair, mode)
        kept = self._resolved
        with kept.lock:
            if key in kept.guides:
                kept.guides.move_to_end(key)
                return kept.guides[key]
        guide = resolve_guide(self.table, K, pair, mode)  # outside the lock: other threads fly meanwhile
        with kept.lock:
            guide = kept.guides.setdefault(key, guide)
            while len(kept.guides) > self.GUIDES_KEPT:
                kept.guides.popitem(last=False)
        return guide

    def fly(self, mission=None, n1: float | None = None, n2: float | None = None, *, transitions: str = "auto",
            settings: dict | None = None) -> xr.Dataset:
        """:func:`~eclimb.fly` with this table and its vehicle."""
        from .flight import fly

        return fly(self, mission, n1, n2, transitions=transitions, settings=settings)


def _table_argument(table):
    """``table`` if it is something :func:`~eclimb.open_table` takes (a path or a name),
    else a one-line TypeError."""
    if isinstance(table, (str, os.PathLike)):
        return table
    raise TypeError(f"table={show_value(table)}: expected a table file's path, a shipped vehicle's name, an "
                    f"opened table (xarray.Dataset) or a Guidance (got {type(table).__name__})")

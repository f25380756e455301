"""Energy-state tables: open and check a netCDF table, and look the guidance up in it.

The lookup is branch-aware: it never averages across a jump. At a query (E, m, K) it
counts the jumps below E at that mass and K (jump energies interpolated between the
neighbouring columns); on each neighbouring grid column and energy node it then takes
the maximum that belongs to the same stretch of the path (branch 0 where the column
has the same number of jumps below the node, branch 1, the other maximum, where it has
one more or one fewer), and interpolates linearly between those. Where that maximum
does not exist at a node (it has ceased to exist inside a jump cell), the two nodes on
the query's own side of the jump are extrapolated instead.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from .vehicle_file import show_value

__all__ = ["TABLE_FORMAT", "REQUIRED_VARIABLES", "TableError", "open_table", "lookup", "table_encoding"]

#: Version of the table layout written by the pipeline and read here.
TABLE_FORMAT = 1

REQUIRED_VARIABLES = ("V", "h", "mach", "alpha", "pi_a", "pi_r", "T_V", "D", "P", "Phi", "P_over_Phi", "q",
                      "constraint", "valid", "jump_E", "jump_V1", "jump_V2", "jump_h1", "jump_h2", "jump_gamma1",
                      "jump_gamma2", "jump_kind", "jump_count", "fuel_flow", "V_bar", "depart_E", "rejoin_E",
                      "transition_status", "best_n1", "best_n2", "transition_n1", "transition_n2", "track_cost",
                      "pair_cost")
#: Variables that label a discrete choice: taken from the nearest node, never interpolated.
LABELS = ("pi_a", "pi_r", "constraint", "valid")

REQUIRED_ATTRS = ("vehicle", "vehicle_sha256", "objective", "earth_model", "omega_gamma", "build_config")


class TableError(ValueError):
    """A file that is not a usable energy-state table."""


def table_encoding(ds: xr.Dataset) -> dict:
    """netCDF encoding of a table: zlib compression on every data variable."""
    return {name: {"zlib": True, "complevel": 4} for name in ds.data_vars}


def open_table(path: str | os.PathLike) -> xr.Dataset:
    """Open an energy-state table and check it.

    Parameters
    ----------
    path : str or path-like
        A netCDF file written by ``eclimb build`` (or a shipped vehicle's name, whose
        table ships in :mod:`eclimb.tables`).

    Returns
    -------
    xarray.Dataset
        The table, loaded into memory (the file is closed).

    Raises
    ------
    TableError
        If the file is missing, is not netCDF, is truncated, is not a table of this
        format, lacks an attribute or a variable, has an energy, mass or K axis that is
        not finite and strictly increasing, or a value that is not finite at a node
        whose ``valid`` flag is 1. The message is one line naming the file.
    """
    p = Path(path)
    if not p.exists() and "/" not in str(path) and not str(path).endswith(".nc"):
        from importlib import resources

        shipped = Path(str(resources.files("eclimb.tables").joinpath(f"{path}.nc")))
        if not shipped.is_file():
            raise TableError(f"{path}: no such table file, and no shipped table of that name")
        p = shipped
    if p.is_dir():
        raise TableError(f"{p}: is a directory, not a table file")
    if not p.is_file():
        raise TableError(f"{p}: no such table file")
    try:
        with xr.open_dataset(p, engine="netcdf4") as src:
            ds = src.load()
    except Exception as exc:  # netCDF4 raises OSError, RuntimeError or ValueError for bad files
        reason = " ".join(str(exc).split())  # one line
        raise TableError(f"{p}: not a readable netCDF table ({type(exc).__name__}: {reason})") from None
    fmt = ds.attrs.get("table_format")
    if fmt is None:
        raise TableError(f"{p}: not an eclimb energy-state table (no table_format attribute)")
    if isinstance(fmt, (np.generic, np.ndarray)) and np.size(fmt) == 1:
        fmt = np.ravel(fmt)[0].item()  # netCDF attributes come back as numpy scalars or 1-element arrays
    if isinstance(fmt, bool) or not isinstance(fmt, (int, float)) or fmt != TABLE_FORMAT:
        raise TableError(f"{p}: table_format={show_value(fmt)}; expected {TABLE_FORMAT}, the format this eclimb reads")
    for name in REQUIRED_ATTRS:
        if name not in ds.attrs:
            raise TableError(f"{p}: attribute {name!r} is missing")
    for name in REQUIRED_VARIABLES:
        if name not in ds.variables:
            raise TableError(f"{p}: variable {name!r} is missing")
    for axis in ("energy", "mass", "K"):
        if axis not in ds.variables:  # a dimension without its coordinate would read as 0, 1, 2, ...
            raise TableError(f"{p}: variable {axis!r} (the {axis} axis) is missing")
        values = ds[axis].values
        if values.size == 0:
            raise TableError(f"{p}: axis {axis!r} is empty; expected at least one value")
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = int(bad[0])
            raise TableError(f"{p}: axis {axis!r} has {show_value(values[i])} at index {i}; expected finite values")
        bad = np.flatnonzero(np.diff(values) <= 0)
        if bad.size:
            i = int(bad[0])
            raise TableError(f"{p}: axis {axis!r} has {show_value(values[i + 1])} at index {i + 1} after "
                             f"{show_value(values[i])}; expected strictly increasing values")
    _check_finite_where_valid(p, ds)
    ds.attrs["path"] = str(p)
    return ds


def _check_finite_where_valid(p: Path, ds: xr.Dataset) -> None:
    """Every float branch variable is finite wherever ``valid`` says the node has an optimum."""
    dims = ds["valid"].dims
    valid = ds["valid"].values > 0
    for name in REQUIRED_VARIABLES:
        da = ds[name]
        if da.dims != dims or da.dtype.kind != "f":
            continue
        bad = np.argwhere(valid & ~np.isfinite(da.values))
        if bad.size:
            at = dict(zip(dims, (int(i) for i in bad[0])))
            where = ", ".join(f"{d}={ds[d].values[i]:.6g}" if d in ds.variables else f"{d}[{i}]" for d, i in at.items())
            raise TableError(f"{p}: variable {name!r} is {show_value(da.values[tuple(bad[0])])} at {where}, where "
                             f"valid=1; expected a finite value wherever valid is 1")


def _bracket(axis: np.ndarray, q: np.ndarray):
    """Lower index and weight of linear interpolation on ``axis`` (clamped)."""
    if axis.size == 1:
        return np.zeros(q.shape, dtype=np.int64), np.zeros(q.shape)
    i = np.clip(np.searchsorted(axis, q, side="right") - 1, 0, axis.size - 2)
    w = np.clip((q - axis[i]) / (axis[i + 1] - axis[i]), 0.0, 1.0)
    return i, w


def _lagrange(q: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Lagrange weights (k, N) of the k nodes (k, N) at q (N,)."""
    k = nodes.shape[0]
    w = np.ones(nodes.shape)
    for a in range(k):
        for b in range(k):
            if a != b:
                w[a] *= (q - nodes[b]) / (nodes[a] - nodes[b])
    return w


def _axis_weights(axis: np.ndarray, q: np.ndarray, cubic: bool):
    """Node indices (k, N) and weights (k, N) on an axis: cubic Lagrange on the four
    nodes around q where the axis has them, else linear; q is clamped to the axis."""
    n = axis.size
    if n == 1:
        return np.zeros((1, q.size), dtype=np.int64), np.ones((1, q.size))
    q = np.clip(q, axis[0], axis[-1])
    i, t = _bracket(axis, q)
    if not cubic or n < 4:
        return np.stack([i, i + 1]), np.stack([1.0 - t, t])
    idx = np.clip(i - 1, 0, n - 4)[None, :] + np.arange(4)[:, None]
    return idx, _lagrange(q, axis[idx])


def lookup(table: xr.Dataset, E, m, K=0.0, variables=("V", "h", "P_over_Phi", "pi_a", "pi_r", "alpha")) -> dict:
    """Branch-aware guidance at (E, m, K), never averaging across a jump.

    Parameters
    ----------
    table : xarray.Dataset
        From :func:`open_table`.
    E, m, K : array_like
        Energy [m], mass [kg] and fuel-volume weight [kg m-3], broadcast together.
    variables : sequence of str
        Branch variables to return.

    Returns
    -------
    dict
        ``name -> ndarray`` of the broadcast shape; also ``"jumps_below"``, the number of
        jumps below E on the query's path.

    Notes
    -----
    Energy: cubic Lagrange on the four nodes around E where all four carry the query's
    maximum, else linear between the two (or extrapolated from the query's side of a
    jump). Mass: cubic Lagrange in 1/m (P = V (T_V − D)/(m g_s) is about ∝ 1/m). K:
    linear. P/Φ is the ratio of the interpolated P (nearly independent of K at fixed V)
    and Φ (linear in K at fixed V), far closer than interpolating the ratio. Throttles
    and the constraint flag are labels from the nearest node, never averaged.
    """
    E, m, K = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (E, m, K)))
    shape = E.shape
    wanted = list(variables)
    names = list(dict.fromkeys(wanted + (["P", "Phi"] if "P_over_Phi" in wanted else [])))
    E, m, K = E.ravel(), m.ravel(), K.ravel()
    energy = table["energy"].values
    u_axis = -1.0 / table["mass"].values  # increasing with mass
    Ks = table["K"].values
    arrays = {name: table[name].values for name in set(names) | {"valid", "constraint", "pi_a", "pi_r"}}
    jE = table["jump_E"].values  # (jump, mass, K)
    u = -1.0 / m
    # Jump energies at the query's mass and K: linear between the columns that have them.
    jm, wm = _bracket(u_axis, np.clip(u, u_axis[0], u_axis[-1]))
    jk, wk = _bracket(Ks, np.clip(K, Ks[0], Ks[-1]))
    n_jump = jE.shape[0]
    if n_jump:
        num = np.zeros((n_jump, E.size))
        den = np.zeros((n_jump, E.size))
        for dm in (0, 1):
            for dk in (0, 1):
                jj = np.minimum(jm + dm, u_axis.size - 1)
                kk = np.minimum(jk + dk, Ks.size - 1)
                w = (wm if dm else 1.0 - wm) * (wk if dk else 1.0 - wk)
                e = jE[:, jj, kk]
                has = np.isfinite(e)
                num += np.where(has, e, 0.0) * w
                den += has * w
        with np.errstate(invalid="ignore", divide="ignore"):
            Ebar_q = np.where(den >= 0.5, num / den, np.nan)
        below_q = np.sum(Ebar_q <= E[None, :], axis=0)
    else:
        Ebar_q = np.zeros((0, E.size))
        below_q = np.zeros(E.size, dtype=np.int64)
    m_idx, m_w = _axis_weights(u_axis, u, cubic=True)
    k_idx, k_w = _axis_weights(Ks, K, cubic=False)
    # linear weights on the same mass columns, for where the cubic is not safe
    m_lin = np.zeros(m_w.shape)
    for a in range(m_idx.shape[0]):
        m_lin[a] = np.where(m_idx[a] == jm, 1.0 - wm, 0.0) + np.where(m_idx[a] == jm + 1, wm, 0.0)
    out = {name: np.zeros(E.size) for name in names}
    wsum = {name: np.zeros(E.size) for name in names}
    dropped = {name: np.zeros(E.size, dtype=bool) for name in names}
    best_w = np.full(E.size, -np.inf)
    one_vertex = np.ones(E.size, dtype=bool)  # every node used has the same throttle vertex
    first_vertex = None
    for b in range(k_idx.shape[0]):
        cols = [_column_values(arrays, names, E, energy, m_idx[a], k_idx[b], Ebar_q, jE)
                for a in range(m_idx.shape[0])]
        # cubic in mass only where the columns agree on the vertex and the active constraint
        labels = np.stack([c["_label"] for c in cols])
        smooth = np.all(labels == labels[:1], axis=0)
        for a, col in enumerate(cols):
            w = np.where(smooth, m_w[a], m_lin[a]) * k_w[b]
            first_vertex = col["_vertex"] if first_vertex is None else first_vertex
            one_vertex &= (w == 0.0) | (col["_vertex"] == first_vertex)
            nearest = np.abs(w) > best_w
            best_w = np.where(nearest, np.abs(w), best_w)
            for name in names:
                if name in LABELS:  # labels come from the nearest column, never averaged
                    out[name] = np.where(nearest, col[name], out[name])
                else:
                    has = (w != 0.0) & np.isfinite(col[name])
                    out[name] = out[name] + np.where(has, w * col[name], 0.0)
                    wsum[name] = wsum[name] + np.where(has, w, 0.0)
                    dropped[name] |= (w != 0.0) & ~has
    for name in names:
        if name not in LABELS:
            # a column without the query's maximum (another count of jumps below E, no
            # second maximum there): the others, renormalised, rather than NaN
            with np.errstate(invalid="ignore", divide="ignore"):
                out[name] = np.where(dropped[name], np.where(wsum[name] != 0.0, out[name] / wsum[name], np.nan),
                                     out[name])
    if "P_over_Phi" in wanted:
        # where a throttle vertex changes among the nodes Phi jumps: interpolate the ratio
        out["P_over_Phi"] = np.where(one_vertex, out["P"] / out["Phi"], out["P_over_Phi"])
    result = {name: out[name].reshape(shape) for name in wanted}
    result["jumps_below"] = below_q.reshape(shape)
    return result


def _column_values(arrays, names, E, energy, jj, kk, Ebar_q, jE):
    """Values on column (jj, kk) of the maximum the query is on, interpolated in E.

    A slot of the jump dimension is the same jump in every column. Only the jumps this
    column has are counted, on both sides: those below the node, against those whose
    energy at the query's mass and K (``Ebar_q``; the column's own where the query has
    no such jump) lies below the query's energy.
    """
    n_e = energy.size
    valid = arrays["valid"]
    col_E = jE[:, jj, kk]  # (jump, N)
    has = np.isfinite(col_E)
    if jE.shape[0]:
        ref = np.where(np.isfinite(Ebar_q), Ebar_q, col_E)
        below_q = np.sum(has & (ref <= E[None, :]), axis=0)
    else:
        below_q = np.zeros(E.size, dtype=np.int64)

    def node(idx):
        """(idx, branch, ok) of the query's maximum at energy node idx: branch 0 where the
        column has as many jumps below the node as the query below E, 1 where one more
        or fewer (the other maximum), none otherwise."""
        if jE.shape[0]:
            below = np.sum(has & (col_E <= energy[idx][None, :]), axis=0)
        else:
            below = np.zeros(idx.shape, dtype=np.int64)
        diff = np.abs(below - below_q)
        b = np.where(diff == 1, 1, 0)
        ok = (diff <= 1) & (valid[b, idx, jj, kk] > 0)
        return idx, b, ok

    def value(name, nd):
        idx, b, ok = nd
        return np.where(ok, arrays[name][b, idx, jj, kk].astype(np.float64), np.nan)

    def label(nd):
        """Vertex and active constraint at a node, as one number (NaN where missing)."""
        return value("constraint", nd) * 4.0 + vertex(nd)

    def vertex(nd):
        return value("pi_a", nd) * 2.0 + value("pi_r", nd)

    Eq = np.clip(E, energy[0], energy[-1])
    i0, t = _bracket(energy, Eq)
    i1 = np.minimum(i0 + 1, n_e - 1)
    ip = np.maximum(i0 - 1, 0)
    inx = np.minimum(i1 + 1, n_e - 1)
    n0, n1, n_prev, n_next = node(i0), node(i1), node(ip), node(inx)
    vert0, vert1 = vertex(n0), vertex(n1)
    out = {"_label": np.where(t < 0.5, label(n0), label(n1)),
           "_vertex": np.where((vert0 == vert1) | np.isnan(vert1), vert0, np.where(np.isnan(vert0), vert1, -1.0))}
    quad = n_e >= 4
    if quad:
        idx4 = np.clip(i0 - 1, 0, n_e - 4)[None, :] + np.arange(4)[:, None]
        w4 = _lagrange(Eq, energy[idx4])
        n4 = [node(idx4[a]) for a in range(4)]
        lab4 = np.stack([label(nd) for nd in n4])
        smooth4 = np.all(lab4 == lab4[:1], axis=0)  # same vertex and constraint: no kink inside
    de_prev = np.where(ip == i0, 1.0, energy[i0] - energy[ip])
    de_next = np.where(inx == i1, 1.0, energy[inx] - energy[i1])
    for name in names:
        v0 = value(name, n0)
        v1 = value(name, n1)
        if name in LABELS:
            out[name] = np.where(t < 0.5, np.where(np.isnan(v0), v1, v0), np.where(np.isnan(v1), v0, v1))
            continue
        lin = v0 + t * (v1 - v0)
        # a missing end: extrapolate from the two nodes on the side that has the maximum
        left = np.isnan(v1) & ~np.isnan(v0)
        right = np.isnan(v0) & ~np.isnan(v1)
        if left.any():
            vp = value(name, n_prev)
            slope = np.where(np.isnan(vp) | (ip == i0), 0.0, (v0 - vp) / de_prev)
            lin = np.where(left, v0 + slope * (E - energy[i0]), lin)
        if right.any():
            vn = value(name, n_next)
            slope = np.where(np.isnan(vn) | (inx == i1), 0.0, (vn - v1) / de_next)
            lin = np.where(right, v1 + slope * (E - energy[i1]), lin)
        if quad:
            v4 = np.stack([value(name, nd) for nd in n4])
            full = np.all(np.isfinite(v4), axis=0) & smooth4
            lin = np.where(full, np.sum(w4 * np.where(full, v4, 0.0), axis=0), lin)
        out[name] = lin
    return out

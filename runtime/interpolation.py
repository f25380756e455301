"""Interpolants of vehicle tables: 1-D and 2-D on rectilinear grids.

Construction (:func:`table1d`, :func:`table2d`) runs once, when a vehicle is loaded,
and precomputes everything that does not depend on the query (PCHIP node slopes along
the last axis, the piecewise-polynomial coefficients of a tensor cubic spline).
Evaluation (:func:`interp1d`, :func:`interp2d`) is plain array arithmetic on the
NamedTuples of arrays these return, so a JIT can compile it unchanged.

Methods
-------
``"linear"``
    Piecewise linear (bilinear in 2-D). Kept as a reference option: it leaves slope
    corners at the nodes, which make false local maxima in an energy-state optimum.
``"pchip"``
    Fritsch–Carlson monotone piecewise-cubic Hermite (C1), axis by axis: along the
    second axis at each node of the first, then along the first axis through the
    values so obtained. Identical to scipy's ``PchipInterpolator`` in 1-D and to
    ``RegularGridInterpolator(method="pchip")`` in 2-D (the node slopes along the
    first axis depend on the query, so they are computed per query from the four
    neighbouring nodes). Queries outside the axes are clamped to them.
``"cubic"``
    Tensor-product cubic spline with not-a-knot ends (scipy's ``CubicSpline`` along
    each axis), stored as bicubic polynomial patches. Outside the axes it either clamps
    or continues the end patches (``extrapolate=True``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["METHODS", "Table1D", "Table2D", "table1d", "table2d", "interp1d", "interp2d", "pchip_slopes"]

#: Interpolation methods by name, with the integer code kernels branch on.
METHODS = {"linear": 0, "pchip": 1, "cubic": 2}


class Table1D(NamedTuple):
    """A 1-D table ready for evaluation."""

    x: np.ndarray  #: strictly increasing nodes
    y: np.ndarray  #: values at the nodes
    d: np.ndarray  #: slopes dy/dx at the nodes (Hermite form; secant slopes for linear)
    method: int  #: METHODS code (0 linear, 1 pchip)


class Table2D(NamedTuple):
    """A 2-D table over (x, y) ready for evaluation; ``values[i, j]`` is at (x[i], y[j])."""

    x: np.ndarray
    y: np.ndarray
    values: np.ndarray
    dy: np.ndarray  #: PCHIP slopes along y at every node (pchip), else zeros
    coef: np.ndarray  #: (4, nx-1, 4, ny-1) bicubic patch coefficients (cubic), else empty
    method: int  #: METHODS code
    extrapolate: bool  #: continue the end patches outside the axes (cubic only)


# --------------------------------------------------------------------------------------
# PCHIP node slopes (scipy's PchipInterpolator rules, reproduced).

def _edge_slope(h0, h1, m0, m1):
    """Three-point, shape-preserving slope at an end node (scipy's ``_edge_case``)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    d = np.where(np.sign(d) != np.sign(m0), 0.0, d)
    d = np.where((np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0)), 3.0 * m0, d)
    return d


def _interior_slope(h_prev, h_next, m_prev, m_next):
    """Weighted harmonic mean of the two secants; zero at a local extremum."""
    flat = (np.sign(m_prev) != np.sign(m_next)) | (m_prev == 0.0) | (m_next == 0.0)
    w1 = 2.0 * h_next + h_prev
    w2 = h_next + 2.0 * h_prev
    safe_prev = np.where(flat, 1.0, m_prev)
    safe_next = np.where(flat, 1.0, m_next)
    return np.where(flat, 0.0, (w1 + w2) / (w1 / safe_prev + w2 / safe_next))


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """PCHIP slopes at the nodes along the last axis of ``y``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Strictly increasing nodes, n >= 2.
    y : ndarray, shape (..., n)
        Values.

    Returns
    -------
    ndarray, shape (..., n)
        dy/dx at each node, as scipy's ``PchipInterpolator`` computes them.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    h = np.diff(x)
    m = np.diff(y, axis=-1) / h
    d = np.empty_like(y)
    if x.size == 2:
        d[..., 0] = m[..., 0]
        d[..., 1] = m[..., 0]
        return d
    d[..., 1:-1] = _interior_slope(h[:-1], h[1:], m[..., :-1], m[..., 1:])
    d[..., 0] = _edge_slope(h[0], h[1], m[..., 0], m[..., 1])
    d[..., -1] = _edge_slope(h[-1], h[-2], m[..., -1], m[..., -2])
    return d


# --------------------------------------------------------------------------------------
# Construction

def table1d(x, y, method: str = "pchip") -> Table1D:
    """Prepare a 1-D table. ``method`` is ``"linear"`` or ``"pchip"``; queries clamp."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    if method == "pchip":
        d = pchip_slopes(x, y)
    elif method == "linear":
        d = np.zeros_like(y)
    else:
        raise ValueError(f"method={method!r} is not a 1-D interpolation method; expected 'linear' or 'pchip'")
    return Table1D(x, y, d, METHODS[method])


def table2d(x, y, values, method: str = "pchip", extrapolate: bool = False) -> Table2D:
    """Prepare a 2-D table over (x, y) with ``values[i, j]`` at (x[i], y[j])."""
    from scipy.interpolate import CubicSpline  # construction only

    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    values = np.ascontiguousarray(values, dtype=np.float64)
    if method not in METHODS:
        raise ValueError(f"method={method!r} is not an interpolation method; expected one of {sorted(METHODS)}")
    if extrapolate and method != "cubic":
        raise ValueError(f"extrapolate=True needs method='cubic', not {method!r}")
    dy = pchip_slopes(y, values) if method == "pchip" else np.zeros_like(values)
    if method == "cubic":
        if x.size < 4 or y.size < 4:
            raise ValueError(f"method='cubic' needs at least 4 nodes per axis, got {x.size} x {y.size}")
        along_y = CubicSpline(y, values, axis=1).c  # (4, ny-1, nx)
        coef = CubicSpline(x, along_y, axis=2).c  # (4, nx-1, 4, ny-1)
        coef = np.ascontiguousarray(coef)
    else:
        coef = np.zeros((4, 0, 4, 0))
    return Table2D(x, y, values, dy, coef, METHODS[method], bool(extrapolate))


# --------------------------------------------------------------------------------------
# Evaluation

def _cell(x: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Index i of the cell [x[i], x[i+1]] holding q, clipped to the table."""
    return np.clip(np.searchsorted(x, q, side="right") - 1, 0, x.shape[0] - 2)


def _hermite(t, h, y0, y1, d0, d1):
    t2 = t * t
    t3 = t2 * t
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * h * d0
            + (-2.0 * t3 + 3.0 * t2) * y1 + (t3 - t2) * h * d1)


def interp1d(table: Table1D, q):
    """Evaluate a 1-D table at ``q`` (clamped to the nodes)."""
    q = np.clip(np.asarray(q, dtype=np.float64), table.x[0], table.x[-1])
    i = _cell(table.x, q)
    x0 = table.x[i]
    h = table.x[i + 1] - x0
    if table.method == 0:
        w = (q - x0) / h
        return table.y[i] * (1.0 - w) + table.y[i + 1] * w
    return _hermite((q - x0) / h, h, table.y[i], table.y[i + 1], table.d[i], table.d[i + 1])


def _row_values(table: Table2D, row, j, v, w):
    """Values of the 2-D table along y at query (row, cell j, fraction w, offset v)."""
    y0 = table.values[row, j]
    y1 = table.values[row, j + 1]
    if table.method == 0:
        return y0 * (1.0 - w) + y1 * w
    hy = table.y[j + 1] - table.y[j]
    return _hermite(w, hy, y0, y1, table.dy[row, j], table.dy[row, j + 1])


def interp2d(table: Table2D, qx, qy):
    """Evaluate a 2-D table at (qx, qy), broadcasting the two."""
    qx, qy = np.broadcast_arrays(np.asarray(qx, dtype=np.float64), np.asarray(qy, dtype=np.float64))
    x, y = table.x, table.y
    if table.method == 2:
        if not table.extrapolate:
            qx = np.clip(qx, x[0], x[-1])
            qy = np.clip(qy, y[0], y[-1])
        i = _cell(x, qx)
        j = _cell(y, qy)
        u = qx - x[i]
        v = qy - y[j]
        c = table.coef
        out = np.zeros(qx.shape)
        for a in range(4):
            inner = np.zeros(qx.shape)
            for b in range(4):
                inner = inner * v + c[a, i, b, j]
            out = out * u + inner
        return out
    qx = np.clip(qx, x[0], x[-1])
    qy = np.clip(qy, y[0], y[-1])
    i = _cell(x, qx)
    j = _cell(y, qy)
    w = (qy - y[j]) / (y[j + 1] - y[j])
    f1 = _row_values(table, i, j, qy, w)
    f2 = _row_values(table, i + 1, j, qy, w)
    hx = x[i + 1] - x[i]
    t = (qx - x[i]) / hx
    if table.method == 0:
        return f1 * (1.0 - t) + f2 * t
    n = x.shape[0]
    if n == 2:
        slope = (f2 - f1) / hx
        return _hermite(t, hx, f1, f2, slope, slope)
    # PCHIP along x through the column values at rows i-1 .. i+2 (clipped).
    im1 = np.maximum(i - 1, 0)
    ip2 = np.minimum(i + 2, n - 1)
    f0 = _row_values(table, im1, j, qy, w)
    f3 = _row_values(table, ip2, j, qy, w)
    h_prev = np.where(i > 0, x[i] - x[im1], 1.0)
    h_next = np.where(i + 2 < n, x[ip2] - x[i + 1], 1.0)
    m_prev = (f1 - f0) / h_prev
    m_mid = (f2 - f1) / hx
    m_next = (f3 - f2) / h_next
    d1 = np.where(i == 0, _edge_slope(hx, h_next, m_mid, m_next), _interior_slope(h_prev, hx, m_prev, m_mid))
    d2 = np.where(i + 2 >= n, _edge_slope(hx, h_prev, m_mid, m_prev), _interior_slope(hx, h_next, m_mid, m_next))
    return _hermite(t, hx, f1, f2, d1, d2)

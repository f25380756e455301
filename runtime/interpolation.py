"""Interpolants of vehicle tables: 1-D and 2-D on rectilinear grids.

Construction (:func:`table1d`, :func:`table2d`) runs once, when a vehicle is loaded,
and precomputes everything that does not depend on the query (PCHIP node slopes along
the last axis, the piecewise-polynomial coefficients of a tensor cubic spline).
Evaluation has one implementation: the compiled kernels :func:`interp1d_s` and
:func:`interp2d_s` (one point, on the NamedTuples of arrays these return), which the
flight integrator calls directly; :func:`interp1d` and :func:`interp2d`, which take
arrays, are compiled loops over them.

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
    each axis, solved here: :func:`not_a_knot_coefficients`), stored as bicubic
    polynomial patches. Outside the axes it either clamps or continues the end patches
    (``extrapolate=True``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import OptionError
from .jit import flat_inputs, jit, kernel

__all__ = ["METHODS", "Table1D", "Table2D", "table1d", "table2d", "interp1d", "interp2d", "interp1d_s", "interp2d_s",
           "pchip_slopes"]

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
        raise OptionError(f"method={method!r} is not a 1-D interpolation method; expected 'linear' or 'pchip'")
    return Table1D(x, y, d, METHODS[method])


def not_a_knot_coefficients(x, y, axis: int = 0) -> np.ndarray:
    """Piecewise-polynomial coefficients of the cubic spline with not-a-knot ends through
    ``y`` along ``axis`` at the nodes ``x`` (increasing, at least 4).

    Returns
    -------
    ndarray, shape (4, len(x) − 1) + the other axes of ``y``
        ``c[k, i]`` multiplies ``(q − x[i])**(3 − k)`` on [x[i], x[i+1]]: the layout (and
        the spline) of scipy's ``CubicSpline(x, y, axis=axis).c``, to rounding. The node
        slopes solve the n × n system of C2 continuity at the interior nodes and equal
        third derivatives across the second and the last-but-one node (a dense solve:
        vehicle tables have tens of nodes).
    """
    x = np.asarray(x, dtype=np.float64)
    yy = np.moveaxis(np.asarray(y, dtype=np.float64), axis, 0)
    rest = yy.shape[1:]
    yy = yy.reshape(x.size, -1)
    n = x.size
    h = np.diff(x)
    m = np.diff(yy, axis=0) / h[:, None]
    A = np.zeros((n, n))
    B = np.empty((n, yy.shape[1]))
    i = np.arange(1, n - 1)
    A[i, i - 1] = h[1:]
    A[i, i] = 2.0 * (h[:-1] + h[1:])
    A[i, i + 1] = h[:-1]
    B[1:-1] = 3.0 * (h[1:, None] * m[:-1] + h[:-1, None] * m[1:])
    A[0, 0], A[0, 1] = h[1], h[0] + h[1]
    B[0] = ((h[0] + 2.0 * (h[0] + h[1])) * h[1] * m[0] + h[0] ** 2 * m[1]) / (h[0] + h[1])
    A[-1, -1], A[-1, -2] = h[-2], h[-2] + h[-1]
    B[-1] = (h[-1] ** 2 * m[-2] + (2.0 * (h[-2] + h[-1]) + h[-1]) * h[-2] * m[-1]) / (h[-2] + h[-1])
    d = np.linalg.solve(A, B)
    t = (d[:-1] + d[1:] - 2.0 * m) / h[:, None]
    c = np.stack([t / h[:, None], (m - d[:-1]) / h[:, None] - t, d[:-1], yy[:-1]])
    return c.reshape((4, n - 1) + rest)


def table2d(x, y, values, method: str = "pchip", extrapolate: bool = False) -> Table2D:
    """Prepare a 2-D table over (x, y) with ``values[i, j]`` at (x[i], y[j])."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    values = np.ascontiguousarray(values, dtype=np.float64)
    if method not in METHODS:
        raise OptionError(f"method={method!r} is not an interpolation method; expected one of {sorted(METHODS)}")
    if extrapolate and method != "cubic":
        raise OptionError(f"extrapolate=True needs method='cubic', not {method!r}")
    dy = pchip_slopes(y, values) if method == "pchip" else np.zeros_like(values)
    if method == "cubic":
        if x.size < 4 or y.size < 4:
            raise OptionError(f"method='cubic' needs at least 4 nodes per axis, got {x.size} x {y.size}")
        along_y = not_a_knot_coefficients(y, values, axis=1)  # (4, ny-1, nx)
        coef = not_a_knot_coefficients(x, along_y, axis=2)  # (4, nx-1, 4, ny-1)
        coef = np.ascontiguousarray(coef)
    else:
        coef = np.zeros((4, 0, 4, 0))
    return Table2D(x, y, values, dy, coef, METHODS[method], bool(extrapolate))


# --------------------------------------------------------------------------------------
# Evaluation: one point (the kernels)

@kernel
def _cell_s(x: np.ndarray, q: float) -> int:
    """Index i of the cell [x[i], x[i+1]] holding q, clipped to [0, len(x) − 2].

    Same as ``clip(searchsorted(x, q, side="right") - 1, 0, len(x) - 2)``.
    """
    lo = 0
    hi = x.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if x[mid] <= q:
            lo = mid
        else:
            hi = mid
    return lo


@kernel
def _clip_s(q: float, lo: float, hi: float) -> float:
    if q < lo:
        return lo
    if q > hi:
        return hi
    return q


@kernel
def _hermite_s(t: float, h: float, y0: float, y1: float, d0: float, d1: float) -> float:
    t2 = t * t
    t3 = t2 * t
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + t) * h * d0
            + (-2.0 * t3 + 3.0 * t2) * y1 + (t3 - t2) * h * d1)


@kernel
def _sign_s(x: float) -> float:
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x  # NaN, as np.sign


@kernel
def _edge_slope_s(h0: float, h1: float, m0: float, m1: float) -> float:
    """Three-point shape-preserving end slope (as :func:`_edge_slope` on arrays)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if _sign_s(d) != _sign_s(m0):
        d = 0.0
    if _sign_s(m0) != _sign_s(m1) and abs(d) > 3.0 * abs(m0):
        d = 3.0 * m0
    return d


@kernel
def _interior_slope_s(h_prev: float, h_next: float, m_prev: float, m_next: float) -> float:
    """Weighted harmonic mean of two secants, 0 at an extremum (as :func:`_interior_slope` on arrays)."""
    if _sign_s(m_prev) != _sign_s(m_next) or m_prev == 0.0 or m_next == 0.0:
        return 0.0
    w1 = 2.0 * h_next + h_prev
    w2 = h_next + 2.0 * h_prev
    return (w1 + w2) / (w1 / m_prev + w2 / m_next)


@kernel
def interp1d_s(table: Table1D, q: float) -> float:
    """Evaluate a 1-D table at one point; the kernel of :func:`interp1d`.

    Parameters
    ----------
    table : Table1D
        Linear (method 0) or PCHIP (method 1) table.
    q : float
        Query, clamped to the nodes. [unit of ``table.x``]

    Returns
    -------
    float
        Interpolated value. [unit of ``table.y``]
    """
    x = table.x
    q = _clip_s(q, x[0], x[x.shape[0] - 1])
    i = _cell_s(x, q)
    x0 = x[i]
    h = x[i + 1] - x0
    if table.method == 0:
        w = (q - x0) / h
        return table.y[i] * (1.0 - w) + table.y[i + 1] * w
    return _hermite_s((q - x0) / h, h, table.y[i], table.y[i + 1], table.d[i], table.d[i + 1])


@kernel
def _row_value_s(table: Table2D, row: int, j: int, w: float) -> float:
    """Value along y of row ``row`` at cell j, fraction w."""
    y0 = table.values[row, j]
    y1 = table.values[row, j + 1]
    if table.method == 0:
        return y0 * (1.0 - w) + y1 * w
    hy = table.y[j + 1] - table.y[j]
    return _hermite_s(w, hy, y0, y1, table.dy[row, j], table.dy[row, j + 1])


@kernel
def interp2d_s(table: Table2D, qx: float, qy: float) -> float:
    """Evaluate a 2-D table at one point; the kernel of :func:`interp2d`.

    Parameters
    ----------
    table : Table2D
        Linear (bilinear), PCHIP (axis by axis) or cubic (bicubic patches) table.
    qx, qy : float
        Query. Clamped to the axes, except for a cubic table built with
        ``extrapolate=True``, whose end patches continue. [units of ``table.x``, ``table.y``]

    Returns
    -------
    float
        Interpolated value. [unit of ``table.values``]
    """
    x = table.x
    y = table.y
    nx = x.shape[0]
    ny = y.shape[0]
    if table.method == 2:
        if not table.extrapolate:
            qx = _clip_s(qx, x[0], x[nx - 1])
            qy = _clip_s(qy, y[0], y[ny - 1])
        i = _cell_s(x, qx)
        j = _cell_s(y, qy)
        u = qx - x[i]
        v = qy - y[j]
        c = table.coef
        out = 0.0
        for a in range(4):
            inner = 0.0
            for b in range(4):
                inner = inner * v + c[a, i, b, j]
            out = out * u + inner
        return out
    qx = _clip_s(qx, x[0], x[nx - 1])
    qy = _clip_s(qy, y[0], y[ny - 1])
    i = _cell_s(x, qx)
    j = _cell_s(y, qy)
    w = (qy - y[j]) / (y[j + 1] - y[j])
    f1 = _row_value_s(table, i, j, w)
    f2 = _row_value_s(table, i + 1, j, w)
    hx = x[i + 1] - x[i]
    t = (qx - x[i]) / hx
    if table.method == 0:
        return f1 * (1.0 - t) + f2 * t
    if nx == 2:
        slope = (f2 - f1) / hx
        return _hermite_s(t, hx, f1, f2, slope, slope)
    # PCHIP along x through the column values at rows i-1 .. i+2 (clipped).
    im1 = i - 1 if i > 0 else 0
    ip2 = i + 2 if i + 2 < nx else nx - 1
    f0 = _row_value_s(table, im1, j, w)
    f3 = _row_value_s(table, ip2, j, w)
    h_prev = x[i] - x[im1] if i > 0 else 1.0
    h_next = x[ip2] - x[i + 1] if i + 2 < nx else 1.0
    m_prev = (f1 - f0) / h_prev
    m_mid = (f2 - f1) / hx
    m_next = (f3 - f2) / h_next
    if i == 0:
        d1 = _edge_slope_s(hx, h_next, m_mid, m_next)
    else:
        d1 = _interior_slope_s(h_prev, hx, m_prev, m_mid)
    if i + 2 >= nx:
        d2 = _edge_slope_s(hx, h_prev, m_mid, m_prev)
    else:
        d2 = _interior_slope_s(hx, h_next, m_mid, m_next)
    return _hermite_s(t, hx, f1, f2, d1, d2)


# --------------------------------------------------------------------------------------
# Evaluation: arrays (compiled loops over the kernels)

@jit
def _interp1d_loop(table: Table1D, q: np.ndarray, out: np.ndarray) -> None:
    for k in range(q.shape[0]):
        out[k] = interp1d_s(table, q[k])


@jit
def _interp2d_loop(table: Table2D, qx: np.ndarray, qy: np.ndarray, out: np.ndarray) -> None:
    for k in range(qx.shape[0]):
        out[k] = interp2d_s(table, qx[k], qy[k])


def interp1d(table: Table1D, q):
    """Evaluate a 1-D table at ``q`` (any shape; clamped to the nodes): :func:`interp1d_s`
    at every point."""
    shape, (fq,) = flat_inputs(q)
    out = np.empty(fq.shape[0])
    _interp1d_loop(table, fq, out)
    return out.reshape(shape)


def interp2d(table: Table2D, qx, qy):
    """Evaluate a 2-D table at (qx, qy), broadcasting the two: :func:`interp2d_s` at every
    point."""
    shape, (fx, fy) = flat_inputs(qx, qy)
    out = np.empty(fx.shape[0])
    _interp2d_loop(table, fx, fy, out)
    return out.reshape(shape)

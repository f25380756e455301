"""Tests of eclimb.runtime.interpolation (1-D and 2-D table interpolants).

Order: agreement with the reference definitions (scipy's PchipInterpolator,
RegularGridInterpolator(method="pchip"), RectBivariateSpline, numpy.interp) and the
defining properties (node values, monotonicity, clamping, extrapolation) first, then bad
input.

The PCHIP references are the Fritsch–Carlson / Fritsch–Butland rules as implemented by
scipy (Fritsch & Carlson, SIAM J. Numer. Anal. 17 (1980) 238; Moler, "Numerical
Computing with MATLAB", §3.4, for the end slopes); the cubic reference is the
interpolating bicubic spline of FITPACK (Dierckx, "Curve and Surface Fitting with
Splines", 1993), which for s = 0 has not-a-knot ends.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
import pytest
from scipy.interpolate import (
    CubicSpline,
    PchipInterpolator,
    RectBivariateSpline,
    RegularGridInterpolator,
)

from eclimb.runtime.interpolation import interp1d, interp2d, not_a_knot_coefficients, table1d, table2d

# Agreement with scipy's PCHIP: the same formulas evaluated in a different order, so
# only round-off separates them (observed ~1e-15 relative to the data scale); 1e-12
# leaves a margin of 1000 and still catches any wrong slope rule (errors of order 1e-2).
PCHIP_TOL = 1e-12
# Agreement with FITPACK's bicubic spline: a B-spline solve instead of our piecewise
# polynomial, whose conditioning on random non-uniform grids costs a few digits
# (observed ~5e-13 relative to the data scale); 1e-9 is still 1e6 below any wrong end
# condition (natural vs not-a-knot differ at order 1e-2).
CUBIC_TOL = 1e-9
# Node values: Hermite / polynomial evaluation at t = 0 or 1 (or u = h) reproduces the
# stored value up to a few ulp.
NODE_TOL = 1e-12


def random_axis(rng, n, lo=0.0, hi=10.0):
    """Strictly increasing, non-uniform nodes."""
    steps = rng.uniform(0.2, 2.0, n - 1)
    return lo + np.concatenate(([0.0], np.cumsum(steps))) * (hi - lo) / steps.sum()


def data_sets_1d(rng):
    """(x, y) pairs: random, flat segments, sign changes, monotone, and short tables."""
    out = []
    for n in (2, 3, 4, 7, 25):
        x = random_axis(rng, n)
        out.append((x, rng.normal(size=n)))
    x = random_axis(rng, 12)
    # Flat segments (repeated values, zero secants) and plateaus at extrema.
    out.append((x, np.array([1.0, 1.0, 1.0, 2.0, 2.0, 0.5, 0.5, 0.5, 3.0, -1.0, -1.0, -1.0])))
    # Sign changes of the data and of the secants at every node.
    out.append((x, np.array([1.0, -1.0, 2.0, -2.0, 0.0, 0.0, 3.0, -3.0, 1e-3, -1e-3, 5.0, -5.0])))
    # Steep then flat, and negative monotone.
    out.append((x, np.cumsum(rng.uniform(0.0, 1.0, 12) ** 4)))
    out.append((x, -np.exp(x)))
    # End-slope cases of the three-point formula (sign flip and 3*m0 limiter).
    out.append((np.array([0.0, 1.0, 3.0, 3.5]), np.array([0.0, 1.0, -4.0, -4.5])))
    out.append((np.array([0.0, 2.0, 2.1, 5.0]), np.array([0.0, 1.0, 5.0, 4.0])))
    return out


@pytest.fixture
def rng():
    return np.random.default_rng(31415)


# --------------------------------------------------------------------------------------
# 1-D

def test_1d_pchip_matches_scipy(rng):
    for x, y in data_sets_1d(rng):
        q = np.concatenate((rng.uniform(x[0], x[-1], 500), x, 0.5 * (x[1:] + x[:-1])))
        ref = PchipInterpolator(x, y)(q)
        got = interp1d(table1d(x, y, "pchip"), q)
        scale = max(1.0, np.max(np.abs(y)))
        np.testing.assert_allclose(got, ref, rtol=0.0, atol=PCHIP_TOL * scale, err_msg=f"x={x}, y={y}")


def test_1d_pchip_node_slopes_match_scipy(rng):
    # The stored Hermite slopes are scipy's derivative at the nodes.
    for x, y in data_sets_1d(rng):
        d_ref = PchipInterpolator(x, y).derivative()(x)
        scale = max(1.0, np.max(np.abs(d_ref)))
        np.testing.assert_allclose(table1d(x, y, "pchip").d, d_ref, rtol=0.0, atol=PCHIP_TOL * scale)


def test_1d_linear_matches_numpy_interp(rng):
    for x, y in data_sets_1d(rng):
        # Queries inside and outside: numpy.interp also clamps to the end values.
        q = rng.uniform(x[0] - 3.0, x[-1] + 3.0, 500)
        got = interp1d(table1d(x, y, "linear"), q)
        # Same formula up to the order of operations: a few ulp.
        np.testing.assert_allclose(got, np.interp(q, x, y), rtol=0.0, atol=1e-13 * max(1.0, np.max(np.abs(y))))


@pytest.mark.parametrize("method", ["linear", "pchip"])
def test_1d_clamps_outside_the_nodes(rng, method):
    x = random_axis(rng, 6)
    y = rng.normal(size=6)
    t = table1d(x, y, method)
    below = np.array([x[0] - 1e3, x[0] - 1.0, x[0] - 1e-9])
    above = np.array([x[-1] + 1e-9, x[-1] + 1.0, x[-1] + 1e3])
    # Clamping evaluates exactly at the end node: the stored value, bit for bit.
    np.testing.assert_array_equal(interp1d(t, below), np.full(3, interp1d(t, x[0])))
    np.testing.assert_array_equal(interp1d(t, above), np.full(3, interp1d(t, x[-1])))
    assert interp1d(t, x[0]) == pytest.approx(y[0], abs=NODE_TOL)
    assert interp1d(t, x[-1]) == pytest.approx(y[-1], abs=NODE_TOL)


@pytest.mark.parametrize("method", ["linear", "pchip"])
def test_1d_reproduces_node_values(rng, method):
    for x, y in data_sets_1d(rng):
        np.testing.assert_allclose(interp1d(table1d(x, y, method), x), y, rtol=0.0, atol=NODE_TOL * max(1.0, np.max(np.abs(y))))


def test_1d_shapes(rng):
    x = random_axis(rng, 5)
    t = table1d(x, rng.normal(size=5))
    assert np.shape(interp1d(t, 1.0)) == ()
    assert interp1d(t, np.ones((3, 4))).shape == (3, 4)


def test_1d_pchip_is_monotone_without_overshoot(rng):
    x = random_axis(rng, 15)
    q = np.linspace(x[0], x[-1], 20_001)
    # Increasing data (with flat stretches and sharp jumps) give a non-decreasing
    # interpolant; PCHIP's slopes are bounded by 3x the secant (Fritsch-Carlson), so
    # not even round-off violates it beyond 1e-12 of the data scale.
    y = np.cumsum(np.where(rng.uniform(size=15) < 0.3, 0.0, rng.exponential(size=15) ** 3))
    f = interp1d(table1d(x, y), q)
    assert np.all(np.diff(f) >= -1e-12 * y.max())
    f_dec = interp1d(table1d(x, -y), q)
    assert np.all(np.diff(f_dec) <= 1e-12 * y.max())
    # No overshoot for arbitrary data: inside each cell the interpolant stays between
    # the two node values (so never beyond the node extremes). The cubic spline on the
    # same data does overshoot, which shows the check has teeth.
    y = rng.normal(size=15)
    f = interp1d(table1d(x, y), q)
    i = np.clip(np.searchsorted(x, q, side="right") - 1, 0, 13)
    lo = np.minimum(y[i], y[i + 1])
    hi = np.maximum(y[i], y[i + 1])
    assert np.all(f >= lo - 1e-12) and np.all(f <= hi + 1e-12)
    spline = CubicSpline(x, y)(q)
    assert np.any(spline > hi + 1e-3) or np.any(spline < lo - 1e-3)


# --------------------------------------------------------------------------------------
# 2-D: PCHIP

GRID_SHAPES = [(4, 4), (5, 7), (9, 4), (4, 11), (12, 9)]


def random_grid(rng, nx, ny, kind="normal"):
    x = random_axis(rng, nx, 0.0, 5.0)
    y = random_axis(rng, ny, -2.0, 30.0)
    if kind == "normal":
        v = rng.normal(size=(nx, ny))
    else:  # plateaus and sign changes: small integers give many zero secants
        v = rng.integers(-2, 3, size=(nx, ny)).astype(float)
    return x, y, v


@pytest.mark.parametrize("shape", GRID_SHAPES)
@pytest.mark.parametrize("kind", ["normal", "integer"])
def test_2d_pchip_matches_regular_grid_interpolator(rng, shape, kind):
    x, y, v = random_grid(rng, *shape, kind=kind)
    qx = np.concatenate((rng.uniform(x[0], x[-1], 400), np.repeat(x, 3)))
    qy = np.concatenate((rng.uniform(y[0], y[-1], 400), np.tile(y[[0, 1, -1]], x.size)))
    ref = RegularGridInterpolator((x, y), v, method="pchip")(np.column_stack((qx, qy)))
    got = interp2d(table2d(x, y, v, "pchip"), qx, qy)
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=PCHIP_TOL * max(1.0, np.abs(v).max()))


def explicit_pchip_2d(x, y, v, qx, qy):
    """The definition: PCHIP along y at each x node, then PCHIP along x of those values."""
    cols = PchipInterpolator(y, v, axis=1)(qy)  # (nx, nq): every row at every qy
    # Column k holds the values for query k; evaluate each column's interpolant at its
    # own qx (the diagonal of the all-pairs evaluation).
    return np.diagonal(PchipInterpolator(x, cols, axis=0)(qx))


@pytest.mark.parametrize("shape", [(3, 5), (3, 3), (2, 6), (5, 3), (2, 2)])
def test_2d_pchip_small_grids_match_definition(rng, shape):
    # RegularGridInterpolator(method="pchip") needs 4 nodes per axis; below that the
    # explicit definition is the reference.
    for kind in ("normal", "integer"):
        x, y, v = random_grid(rng, *shape, kind=kind)
        qx = rng.uniform(x[0], x[-1], 150)
        qy = rng.uniform(y[0], y[-1], 150)
        got = interp2d(table2d(x, y, v, "pchip"), qx, qy)
        np.testing.assert_allclose(got, explicit_pchip_2d(x, y, v, qx, qy), rtol=0.0,
                                   atol=PCHIP_TOL * max(1.0, np.abs(v).max()))


def test_2d_linear_matches_bilinear(rng):
    x, y, v = random_grid(rng, 6, 5)
    qx = rng.uniform(x[0], x[-1], 300)
    qy = rng.uniform(y[0], y[-1], 300)
    ref = RegularGridInterpolator((x, y), v, method="linear")(np.column_stack((qx, qy)))
    # Same bilinear formula up to the order of operations: a few ulp.
    np.testing.assert_allclose(interp2d(table2d(x, y, v, "linear"), qx, qy), ref, rtol=0.0, atol=1e-13 * np.abs(v).max())


@pytest.mark.parametrize("method", ["linear", "pchip"])
def test_2d_clamps_outside_the_axes(rng, method):
    x, y, v = random_grid(rng, 5, 6)
    t = table2d(x, y, v, method)
    qy = rng.uniform(y[0], y[-1], 20)
    qx = rng.uniform(x[0], x[-1], 20)
    # Beyond an axis the value is that at the axis end, bit for bit.
    np.testing.assert_array_equal(interp2d(t, x[-1] + 7.0, qy), interp2d(t, x[-1], qy))
    np.testing.assert_array_equal(interp2d(t, x[0] - 7.0, qy), interp2d(t, x[0], qy))
    np.testing.assert_array_equal(interp2d(t, qx, y[0] - 1.0), interp2d(t, qx, y[0]))
    np.testing.assert_array_equal(interp2d(t, qx, y[-1] + 1.0), interp2d(t, qx, y[-1]))
    assert interp2d(t, x[0] - 1.0, y[-1] + 1.0) == pytest.approx(v[0, -1], abs=NODE_TOL)


def test_2d_pchip_is_monotone_without_overshoot(rng):
    nx, ny = 8, 9
    x = random_axis(rng, nx)
    y = random_axis(rng, ny)
    # Increasing in both axes (sums of non-negative increments, with plateaus).
    inc_x = np.where(rng.uniform(size=(nx, ny)) < 0.3, 0.0, rng.exponential(size=(nx, ny)) ** 2)
    v = np.cumsum(np.cumsum(inc_x, axis=0), axis=1)
    t = table2d(x, y, v, "pchip")
    scale = v.max()
    qx = np.linspace(x[0], x[-1], 2001)
    qy = np.linspace(y[0], y[-1], 2003)
    # Along every grid line the 2-D interpolant reduces to a 1-D PCHIP of monotone data,
    # so it is monotone there (round-off only: 1e-12 of the data scale). Off the grid
    # lines the axis-by-axis definition is not monotone in general (see the next test).
    along_y = interp2d(t, x[:, None], qy[None, :])  # (nx, 2003)
    along_x = interp2d(t, qx[:, None], y[None, :])  # (2001, ny)
    assert np.all(np.diff(along_y, axis=1) >= -1e-12 * scale)
    assert np.all(np.diff(along_x, axis=0) >= -1e-12 * scale)
    # Arbitrary data: never beyond the node extremes.
    x, y, v = random_grid(rng, 7, 6)
    f = interp2d(table2d(x, y, v, "pchip"), np.linspace(x[0], x[-1], 301)[:, None], np.linspace(y[0], y[-1], 299)[None, :])
    assert f.min() >= v.min() - 1e-12 and f.max() <= v.max() + 1e-12


def test_2d_pchip_off_grid_lines_follows_the_definition_not_monotonicity():
    # Data increasing along both axes. Along y, row 0 (0, 1, 1, 1) has a zero slope at
    # y = 1 (local plateau) while row 1 (0, 1, 2, 2) has slope 1 there, so at y = 0.5
    # row 0 is 0.5 + (1.5 - 0)/8 = 0.6875 and row 1 is 0.5 + (1 - 1)/8 = 0.5 (Hermite
    # midpoint formula with the end slopes 1.5 and 1). The axis-by-axis PCHIP therefore
    # DEcreases along x at y = 0.5 although every column of nodes increases: the
    # documented definition (and scipy's RegularGridInterpolator "pchip") is monotone
    # only along grid lines. This pins that behaviour so that a change is noticed.
    x = np.arange(4.0)
    y = np.arange(4.0)
    v = np.array([[0, 1, 1, 1], [0, 1, 2, 2], [1, 2, 3, 3], [2, 3, 4, 4]], dtype=float)
    assert np.all(np.diff(v, axis=0) >= 0) and np.all(np.diff(v, axis=1) >= 0)
    t = table2d(x, y, v, "pchip")
    assert interp2d(t, 0.0, 0.5) == pytest.approx(0.6875, abs=NODE_TOL)
    assert interp2d(t, 1.0, 0.5) == pytest.approx(0.5, abs=NODE_TOL)
    q = np.linspace(0.0, 3.0, 31)
    ref = RegularGridInterpolator((x, y), v, method="pchip")(np.column_stack((q, np.full_like(q, 0.5))))
    np.testing.assert_allclose(interp2d(t, q, 0.5), ref, rtol=0.0, atol=PCHIP_TOL * 4.0)


# --------------------------------------------------------------------------------------
# 2-D: cubic

@pytest.mark.parametrize("shape", GRID_SHAPES)
def test_2d_cubic_matches_rect_bivariate_spline(rng, shape):
    x, y, v = random_grid(rng, *shape)
    qx = rng.uniform(x[0], x[-1], 500)
    qy = rng.uniform(y[0], y[-1], 500)
    ref = RectBivariateSpline(x, y, v, kx=3, ky=3, s=0).ev(qx, qy)
    got = interp2d(table2d(x, y, v, "cubic"), qx, qy)
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=CUBIC_TOL * np.abs(v).max())


@pytest.mark.parametrize("n", [4, 5, 9, 16])
@pytest.mark.parametrize("axis", [0, 1])
def test_not_a_knot_coefficients_are_scipys(rng, n, axis):
    # The spline's own solve (scipy is not imported at run time): the layout and the
    # values of CubicSpline(...).c. Node spacings within a factor 3 of each other, as
    # vehicle tables; 1e-13 of the coefficients' scale is round-off (observed ~1e-15).
    x = np.cumsum(rng.uniform(1.0, 3.0, n))
    y = rng.normal(size=(n, 3)) * 1e4
    y = y if axis == 0 else y.T
    got = not_a_knot_coefficients(x, y, axis=axis)
    ref = CubicSpline(x, y, axis=axis).c
    assert got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=1e-13 * np.abs(ref).max())


def test_2d_cubic_reproduces_polynomials_exactly(rng):
    # A not-a-knot cubic spline is exact on cubics, so the tensor spline reproduces any
    # bicubic polynomial: an independent closed-form check of the end conditions.
    # Values up to ~1e4 here; 1e-9 relative is round-off with a wide margin.
    x = random_axis(rng, 6, 0.0, 3.0)
    y = random_axis(rng, 5, -1.0, 2.0)

    def p(a, b):
        return 1.0 + 2.0 * a - a**2 + 0.5 * a**3 * b - b**3 + 3.0 * a**2 * b**2 + a**3 * b**3

    t = table2d(x, y, p(x[:, None], y[None, :]), "cubic")
    qx = rng.uniform(x[0], x[-1], 300)
    qy = rng.uniform(y[0], y[-1], 300)
    np.testing.assert_allclose(interp2d(t, qx, qy), p(qx, qy), rtol=1e-9, atol=1e-9)


def test_2d_cubic_extrapolate_continues_the_end_patches(rng):
    x, y, v = random_grid(rng, 6, 7)
    t = table2d(x, y, v, "cubic", extrapolate=True)
    # Reference: the tensor spline is separable, so CubicSpline along y (extrapolating),
    # then CubicSpline along x through those values (extrapolating) is the same surface.
    qx = np.concatenate((rng.uniform(x[0] - 1.0, x[0], 50), rng.uniform(x[-1], x[-1] + 1.0, 50), rng.uniform(x[0], x[-1], 50)))
    qy = np.concatenate((rng.uniform(y[-1], y[-1] + 5.0, 50), rng.uniform(y[0] - 5.0, y[0], 50), rng.uniform(y[0] - 5, y[-1] + 5, 50)))
    ref = np.diagonal(CubicSpline(x, CubicSpline(y, v, axis=1)(qy), axis=0)(qx))
    # 1e-9: the extrapolated cubic grows (|values| up to ~1e3 here), and the two
    # evaluation orders differ by round-off of that size.
    np.testing.assert_allclose(interp2d(t, qx, qy), ref, rtol=1e-9, atol=1e-9 * np.abs(v).max())
    # Continuous at the edges, with a continuous slope: one-sided differences across
    # x[-1] and y[0]. Step 1e-6: value jump ~ slope * 1e-6, slope mismatch ~ curvature
    # * 1e-6; the tolerances are 100 times those.
    e = 1e-6
    b = 0.5 * (y[2] + y[3])
    inside, edge, outside = interp2d(t, np.array([x[-1] - e, x[-1], x[-1] + e]), b)
    assert outside == pytest.approx(edge, abs=1e-4 * max(1.0, abs(edge)))
    assert (outside - edge) / e == pytest.approx((edge - inside) / e, abs=1e-3 * max(1.0, abs((edge - inside) / e)))
    a = 0.5 * (x[1] + x[2])
    inside, edge, outside = interp2d(t, a, np.array([y[0] + e, y[0], y[0] - e]))
    assert outside == pytest.approx(edge, abs=1e-4 * max(1.0, abs(edge)))
    # Extrapolating really leaves the clamped value behind (the test is not vacuous).
    far = interp2d(t, x[-1] + 1.0, b)
    assert abs(far - interp2d(t, x[-1], b)) > 1e-6


def test_2d_cubic_without_extrapolation_clamps(rng):
    x, y, v = random_grid(rng, 5, 6)
    t = table2d(x, y, v, "cubic", extrapolate=False)
    qx = np.concatenate((rng.uniform(x[0] - 3.0, x[0], 30), rng.uniform(x[-1], x[-1] + 3.0, 30)))
    qy = rng.uniform(y[0] - 10.0, y[-1] + 10.0, 60)
    got = interp2d(t, qx, qy)
    # Bit for bit the value at the clamped point...
    np.testing.assert_array_equal(got, interp2d(t, np.clip(qx, x[0], x[-1]), np.clip(qy, y[0], y[-1])))
    # ...which is also what FITPACK's evaluator does outside the knots.
    ref = RectBivariateSpline(x, y, v, kx=3, ky=3, s=0).ev(qx, qy)
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=CUBIC_TOL * np.abs(v).max())


@pytest.mark.parametrize("method", ["linear", "pchip", "cubic"])
def test_2d_reproduces_node_values(rng, method):
    for shape in GRID_SHAPES:
        x, y, v = random_grid(rng, *shape)
        t = table2d(x, y, v, method)
        got = interp2d(t, x[:, None], y[None, :])
        assert got.shape == v.shape
        np.testing.assert_allclose(got, v, rtol=0.0, atol=NODE_TOL * max(1.0, np.abs(v).max()))


def test_2d_broadcast_shapes(rng):
    x, y, v = random_grid(rng, 4, 5)
    for method in ("linear", "pchip", "cubic"):
        t = table2d(x, y, v, method)
        assert np.shape(interp2d(t, 1.0, 3.0)) == ()
        assert interp2d(t, np.ones((3, 1)), np.ones((1, 4))).shape == (3, 4)


# --------------------------------------------------------------------------------------
# Bad input

@pytest.mark.parametrize("method", ["quadratic", "Pchip", "nearest", ""])
def test_unknown_method_raises(method):
    x = np.arange(5.0)
    with pytest.raises(ValueError, match=f"method={method!r}"):
        table1d(x, x**2, method)
    with pytest.raises(ValueError, match=f"method={method!r}"):
        table2d(x, x, np.outer(x, x), method)


def test_cubic_is_not_a_1d_method():
    x = np.arange(5.0)
    with pytest.raises(ValueError, match="method='cubic'"):
        table1d(x, x**2, "cubic")


@pytest.mark.parametrize("method", ["linear", "pchip"])
def test_extrapolate_needs_cubic(method):
    x = np.arange(5.0)
    with pytest.raises(ValueError, match=f"extrapolate=True needs method='cubic', not {method!r}"):
        table2d(x, x, np.outer(x, x), method, extrapolate=True)


@pytest.mark.parametrize("nx, ny", [(3, 5), (5, 3), (2, 2), (3, 3)])
def test_cubic_needs_four_nodes(nx, ny):
    with pytest.raises(ValueError, match=rf"at least 4 nodes per axis, got {nx} x {ny}"):
        table2d(np.arange(float(nx)), np.arange(float(ny)), np.zeros((nx, ny)), "cubic")


# --------------------------------------------------------------------------------------
# eclimb.lookup (runtime/table.py): a query outside the table is refused, never clamped
# or extrapolated (issue 17). The shipped f4 table: energies, masses, K = 0 only.


@pytest.fixture(scope="module")
def f4_table():
    import eclimb

    return eclimb.open_table("f4")


def _lookup_refused(table, E, m, K, *fragments):
    import eclimb

    with pytest.raises(eclimb.OptionError) as info:
        eclimb.lookup(table, E, m, K)
    assert type(info.value) is eclimb.OptionError  # a query refused; the table is fine: not a TableError
    message = str(info.value)
    assert message.splitlines() == [message]
    assert message.startswith("lookup: ") and message.endswith(f"({table.attrs['path']})"), message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_lookup_answers_on_the_edges_of_the_table(f4_table):
    import eclimb

    e, ms, Ks = f4_table.energy.values, f4_table.mass.values, f4_table.K.values
    r = eclimb.lookup(f4_table, [e[0], e[-1], e[len(e) // 2]], [ms[0], ms[-1], ms[1]], Ks[0])
    assert r["V"].shape == (3,)
    assert np.all(np.isfinite(r["V"][np.isfinite(r["h"])]))


def test_lookup_returns_a_labelled_dataset(f4_table):
    """What lookup answers carries its units and the query: a Dataset over the query's
    shape, with energy, mass and K as coordinates."""
    import eclimb

    e, ms = f4_table.energy.values, f4_table.mass.values
    r = eclimb.lookup(f4_table, np.linspace(e[3], e[-3], 5), ms[1], 0.0)
    assert isinstance(r, xr.Dataset) and r["V"].dims == ("point",) and r.sizes["point"] == 5
    assert r["V"].attrs["units"] == f4_table["V"].attrs["units"] and r["h"].attrs["units"] == "m"
    np.testing.assert_array_equal(r["energy"].values, np.linspace(e[3], e[-3], 5))
    assert np.all(r["mass"].values == ms[1]) and r["jumps_below"].dtype.kind == "i"
    grid = eclimb.lookup(f4_table, np.full((2, 3), e[5]), ms[1], 0.0)
    assert grid["V"].dims == ("dim_0", "dim_1")
    one = eclimb.lookup(f4_table, e[5], ms[1], 0.0)
    assert one["V"].dims == () and np.isfinite(float(one["V"]))


@pytest.mark.parametrize("which, value, fragment", [
    ("E", -5e5, "E=-500000.0: outside the table's energies "),
    ("E", "low", "E=%r: outside the table's energies "),
    ("E", "high", "E=%r: outside the table's energies "),
    ("m", "low", "m=%r: outside the table's masses "),
    ("m", "high", "m=%r: outside the table's masses "),
    ("K", 5.0, "K=5.0: outside the table's K 0..0 kg/m3 (the table's one node: it answers there only)"),
    ("K", -1.0, "K=-1.0: outside the table's K "),
    ("E", np.nan, "E=nan: expected a finite value within the table's energies "),
    ("m", np.inf, "m=inf: expected a finite value within the table's masses "),
    ("K", np.nan, "K=nan: expected a finite value within the table's K "),
])
def test_lookup_refuses_a_query_outside_the_table(f4_table, which, value, fragment):
    e, ms = f4_table.energy.values, f4_table.mass.values
    edges = {"E": (e[0], e[-1]), "m": (ms[0], ms[-1])}
    if value in ("low", "high"):
        lo, hi = edges[which]
        value = float(lo * (1 - 1e-6) if value == "low" else hi * (1 + 1e-6))
        fragment = fragment % value
    q = {"E": e[3], "m": ms[2], "K": 0.0, which: value}
    unit = {"E": " m (", "m": " kg (", "K": " kg/m3"}[which]
    _lookup_refused(f4_table, q["E"], q["m"], q["K"], fragment, unit)


def test_lookup_names_the_first_bad_element_of_an_array(f4_table):
    e, ms = f4_table.energy.values, f4_table.mass.values
    E = np.full((2, 3), e[5])
    E[1, 2] = -5e5
    _lookup_refused(f4_table, E, ms[1], 0.0, "E[1, 2]=-500000.0: outside the table's energies")
    _lookup_refused(f4_table, e[5], [ms[1], np.nan], 0.0, "m[1]=nan: expected a finite value")


def test_lookup_refuses_an_unknown_variable(f4_table):
    import eclimb

    with pytest.raises(ValueError, match=r"^lookup: variables: 'jump_E' is not a branch variable of the table; "
                                         r"expected some of V, h, "):
        eclimb.lookup(f4_table, 5000.0, 20000.0, 0.0, variables=("V", "jump_E"))
    r = eclimb.lookup(f4_table, 5000.0, 20000.0, 0.0, variables="mach")  # one name: as a list of one
    assert set(r) == {"mach", "jumps_below"}

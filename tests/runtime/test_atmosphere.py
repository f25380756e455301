"""Tests of eclimb.runtime.atmosphere (the tabulated U.S. Standard Atmosphere 1976).

Order: published values and closed forms of the standard first, then cross-checks
against the ``ussa1976`` library and structural properties (extrapolation, shapes,
vacuum), then bad input.

Reference: U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562 / NASA-TM-X-74335
(below: "US76"). Its tables below 86 km are indexed by GEOPOTENTIAL altitude H; our
model takes GEOMETRIC altitude z, related by z = r0 H / (r0 - H), r0 = 6 356 766 m
(US76 eq. 18). Its tables above 86 km are indexed by geometric altitude.
"""

from __future__ import annotations

import numpy as np
import pytest

from eclimb.runtime.atmosphere import Atmosphere, AtmosphereState
from eclimb.runtime.constants import AIR_HEAT_CAPACITY_RATIO, US76_GAS_CONSTANT

# US76 defining constants (Table 2 of the standard).
R0 = 6_356_766.0  # effective Earth radius for geopotential altitude [m]
G0 = 9.80665  # [m s-2]
M0 = 0.0289644  # sea-level mean molar mass [kg mol-1]
R_STAR = 8.31432  # [J mol-1 K-1]
LAPSE_TROPOSPHERE = 0.0065  # [K m-1]

# Our accuracy requirement against the published tables: 0.1 %. Every published figure
# used below has at least 4 significant digits, so its rounding (<= 2.3e-4 relative for
# 2.222e-8) stays below that and the requirement applies unchanged.
PUBLISHED_RTOL = 1e-3


def geometric_from_geopotential(H):
    """z = r0 H / (r0 - H) (US76 eq. 18 inverted)."""
    return R0 * H / (R0 - H)


def geopotential_from_geometric(z):
    """H = r0 z / (r0 + z) (US76 eq. 18)."""
    return R0 * z / (R0 + z)


def troposphere_closed_form(z):
    """US76 layer 0 (eqs. 23 and 33a): T, p, rho, a at geometric altitude z."""
    H = geopotential_from_geometric(np.asarray(z, dtype=float))
    T = 288.15 - LAPSE_TROPOSPHERE * H
    p = 101_325.0 * (T / 288.15) ** (G0 * M0 / (R_STAR * LAPSE_TROPOSPHERE))
    rho = p * M0 / (R_STAR * T)
    a = np.sqrt(AIR_HEAT_CAPACITY_RATIO * R_STAR * T / M0)
    return T, p, rho, a


@pytest.fixture(scope="module")
def atm() -> Atmosphere:
    return Atmosphere.us76()


# --------------------------------------------------------------------------------------
# Published values

# (H geopotential [m], T [K], p [Pa], rho [kg m-3], a [m s-1] or None): US76 Table I
# (geopotential-altitude section) and the layer-base values of US76 Table 4.
PUBLISHED_GEOPOTENTIAL = [
    (0.0, 288.15, 101_325.0, 1.225, 340.29),
    (11_000.0, 216.65, 22_632.0, 0.36391, None),
    (20_000.0, 216.65, 5_474.9, 0.088035, None),
    (50_000.0, 270.65, 75.944, 9.7752e-4, None),
]


@pytest.mark.parametrize("H, T, p, rho, a", PUBLISHED_GEOPOTENTIAL, ids=lambda v: f"{v:g}" if isinstance(v, float) else None)
def test_published_values_at_geopotential_levels(atm, H, T, p, rho, a):
    # The standard lists these at geopotential H; we query the corresponding geometric z.
    z = geometric_from_geopotential(H)
    s = atm(z)
    np.testing.assert_allclose(s.temperature, T, rtol=PUBLISHED_RTOL)
    np.testing.assert_allclose(s.pressure, p, rtol=PUBLISHED_RTOL)
    np.testing.assert_allclose(s.density, rho, rtol=PUBLISHED_RTOL)
    if a is not None:
        np.testing.assert_allclose(s.speed_of_sound, a, rtol=PUBLISHED_RTOL)


def test_published_mesosphere_at_80km_geopotential(atm):
    # H = 80 km' (geometric 81.02 km) lies in US76 layer 6, whose base (Table 4) is
    # H = 71 km', T_M = 214.65 K, p = 3.9564 Pa, L = -2.0 K/km'. Eq. 33a then gives the
    # value the standard tabulates: T_M = 196.65 K, p = 0.88627 Pa, rho = p M0/(R* T_M)
    # = 1.5700e-5 kg m-3.
    H = 80_000.0
    T_b, p_b, L = 214.65, 3.9564, -0.002
    T_m = T_b + L * (H - 71_000.0)
    p = p_b * (T_b / T_m) ** (G0 * M0 / (R_STAR * L))
    rho = p * M0 / (R_STAR * T_m)
    assert T_m == pytest.approx(196.65, abs=1e-9)  # the closed form itself, exact
    assert p == pytest.approx(0.88627, rel=1e-5)  # 5 published digits
    assert rho == pytest.approx(1.5700e-5, rel=1e-4)  # 5 published digits
    s = atm(geometric_from_geopotential(H))
    # Kinetic T = T_M M/M0 differs from T_M by < 1e-4 at 81 km (US76 Table 8), well
    # inside the 0.1 % requirement.
    np.testing.assert_allclose(s.temperature, T_m, rtol=PUBLISHED_RTOL)
    np.testing.assert_allclose(s.pressure, p, rtol=PUBLISHED_RTOL)
    np.testing.assert_allclose(s.density, rho, rtol=PUBLISHED_RTOL)


# US76 Table I, geometric-altitude section (the standard's upper tables are geometric):
# z = 120 km: T = 360.00 K, p = 2.5381e-3 Pa, rho = 2.222e-8 kg m-3.
#
# Known upstream deviation: ussa1976 0.3.4 carries about 7 % too much atomic oxygen
# above 86 km, so its pressure is +0.26 % at 100 km, +1.29 % at 120 km and +2.45 % at
# 150 km against the published tables (density +0.78 % at 120 km); temperature is
# exact. Our table follows the library (the requirement is to match it within 0.1 %,
# tested below), so here the published p and ρ are held to 1.5 %: enough for the
# known deviation, small enough to catch a wrong layer or a unit slip. At 120 km
# q and the air-breather are negligible, so the deviation does not move a trajectory.
UPPER_RTOL = {"temperature": PUBLISHED_RTOL, "pressure": 0.015, "density": 0.015}


@pytest.mark.parametrize("field, value", [("temperature", 360.0), ("pressure", 2.5381e-3), ("density", 2.222e-8)])
def test_published_values_at_120km_geometric(atm, field, value):
    s = atm(120_000.0)
    np.testing.assert_allclose(getattr(s, field), value, rtol=UPPER_RTOL[field])


def test_sea_level_state_exact(atm):
    # The table's first node is z = 0 itself, so the sea-level values come out of the
    # library unchanged: only exp(log(.)) round-off (a few ulp) separates them.
    s = atm(0.0)
    assert s.temperature == pytest.approx(288.15, rel=1e-12)
    assert s.pressure == pytest.approx(101_325.0, rel=1e-12)
    # US76 Table I lists rho0 = 1.2250 kg m-3 (5 digits: rounding <= 4.1e-5). The library
    # derives rho via the number density (Boltzmann and Avogadro constants), so it is not
    # bit-equal to p M0/(R* T); 5e-5 is the published figure's own precision.
    assert s.density == pytest.approx(1.2250, rel=5e-5)


# --------------------------------------------------------------------------------------
# Cross-checks against the library the table is built from

def test_matches_ussa1976_on_random_altitudes(atm):
    import ussa1976

    rng = np.random.default_rng(1976)
    z = rng.uniform(0.0, 150_000.0, 5000)
    ref = ussa1976.compute(z=z, variables=["t", "p", "rho", "cs"])
    s = atm(z)
    # 1e-3: our requirement. The 25 m linear table is observed within ~4e-4 of the
    # library (worst at the layer kinks and at the library's own 0.04 % temperature
    # step at 86 km), so a table off by one cell (~1e-3 in ln p) would be caught.
    np.testing.assert_allclose(s.temperature, ref["t"].values, rtol=1e-3)
    np.testing.assert_allclose(s.pressure, ref["p"].values, rtol=1e-3)
    np.testing.assert_allclose(s.density, ref["rho"].values, rtol=1e-3)
    cs = ref["cs"].values
    finite = np.isfinite(cs)
    # The library defines the speed of sound only below 86 km.
    assert finite.sum() > 2500 and np.all(z[finite] <= 86_000.0)
    np.testing.assert_allclose(s.speed_of_sound[finite], cs[finite], rtol=1e-3)


def test_speed_of_sound_above_86km_finite_and_continuous(atm):
    z = np.linspace(86_000.0, 150_000.0, 2001)
    a = atm(z).speed_of_sound
    assert np.all(np.isfinite(a)) and np.all(a > 0.0)
    below = atm(86_000.0 - 1e-3).speed_of_sound
    above = atm(86_000.0 + 1e-3).speed_of_sound
    # Over 2 mm the speed of sound changes by ~3e-6 m/s; 1e-5 relative (~3 mm/s) would
    # still reveal any jump between the library's cs and sqrt(gamma R* T / M).
    assert above == pytest.approx(below, rel=1e-5)
    # Above 86 km a = sqrt(gamma R* T / M(z)) with M the local molar mass, so it must
    # exceed the value with the sea-level molar mass M0 (M < M0 above 80 km)...
    a_m0 = np.sqrt(AIR_HEAT_CAPACITY_RATIO * US76_GAS_CONSTANT * atm(z).temperature / M0)
    assert np.all(a[z > 86_000.0] > a_m0[z > 86_000.0])
    # ...and varies smoothly: between neighbouring 32 m samples it changes by at most
    # 0.5 m/s (the steepest gradient, at 110-120 km where T rises 12 K/km, is ~9 m/s per
    # km, i.e. 0.3 m/s per sample; switching between M and M0 would jump by ~10 m/s).
    assert np.max(np.abs(np.diff(a))) < 0.5


def test_isothermal_continuation_above_top(atm):
    assert atm.top == 150_000.0
    z = np.linspace(atm.top, 1_000_000.0, 4001)
    s = atm(z)
    top = atm(atm.top)
    # T and a are held at their top values exactly (same arithmetic, no round-off).
    np.testing.assert_array_equal(s.temperature, np.full_like(z, top.temperature))
    np.testing.assert_array_equal(s.speed_of_sound, np.full_like(z, top.speed_of_sound))
    for v in (s.pressure, s.density):
        assert np.all(np.isfinite(v)) and np.all(v > 0.0)
        assert np.all(np.diff(v) < 0.0)
    # Density just above the top follows the library's own profile: over 500 m the
    # isothermal continuation departs from it by ~3e-5 in ln rho; 1e-3 is our requirement.
    import ussa1976

    ref = ussa1976.compute(z=np.array([150_500.0]), variables=["p", "rho"])
    np.testing.assert_allclose(atm(150_500.0).density, ref["rho"].values, rtol=1e-3)
    np.testing.assert_allclose(atm(150_500.0).pressure, ref["p"].values, rtol=1e-3)


def test_continuous_at_top(atm):
    below = atm(atm.top - 1e-3)
    above = atm(atm.top + 1e-3)
    # Over 2 mm ln p and ln rho change by ~1e-7 (scale height ~ 20 km). 1e-6 is far
    # tighter than the 1e-3 requirement yet far looser than round-off; an off-by-one-cell
    # continuation would jump by ~1e-3.
    for f in AtmosphereState._fields:
        assert getattr(above, f) == pytest.approx(getattr(below, f), rel=1e-6), f


@pytest.mark.parametrize("z, rtol", [(-500.0, 5e-4), (-1000.0, 2e-3)])
def test_below_sea_level_follows_troposphere(atm, z, rtol):
    # Documented behaviour: within 0.05 % at -500 m and 0.2 % at -1 km of the US76
    # troposphere closed form (the log-linear continuation misses the curvature of
    # ln p, ~1.3e-3 at -1 km and a quarter of that at -500 m).
    T, p, rho, a = troposphere_closed_form(z)
    s = atm(z)
    np.testing.assert_allclose(s.temperature, T, rtol=rtol)
    np.testing.assert_allclose(s.pressure, p, rtol=rtol)
    np.testing.assert_allclose(s.density, rho, rtol=rtol)
    np.testing.assert_allclose(s.speed_of_sound, a, rtol=rtol)


def test_below_sea_level_monotone(atm):
    z = np.linspace(-1000.0, 0.0, 201)
    s = atm(z)
    # Going down (z decreasing) p, rho and T increase strictly.
    assert np.all(np.diff(s.pressure) < 0.0)
    assert np.all(np.diff(s.density) < 0.0)
    assert np.all(np.diff(s.temperature) < 0.0)
    assert s.pressure[0] > 101_325.0


# --------------------------------------------------------------------------------------
# Shapes and the vacuum model

@pytest.mark.parametrize("shape", [(), (7,), (3, 4)])
def test_vectorised_shapes(atm, shape):
    rng = np.random.default_rng(0)
    z = rng.uniform(-1000.0, 300_000.0, shape) if shape else 12_345.0
    s = atm(z)
    for f in AtmosphereState._fields:
        assert np.shape(getattr(s, f)) == shape, f
    # Elementwise: an array gives the numbers its elements give one by one.
    flat = np.ravel(z)
    for k in range(flat.size):
        one = atm(float(flat[k]))
        assert np.ravel(s.pressure)[k] == one.pressure
        assert np.ravel(s.temperature)[k] == one.temperature


def test_vacuum_is_exactly_empty():
    vac = Atmosphere.vacuum()
    z = np.array([-5000.0, 0.0, 1.0, 11_000.0, 500_000.0, 1.0e6, 5.0e6])
    s = vac(z)
    np.testing.assert_array_equal(s.pressure, 0.0)
    np.testing.assert_array_equal(s.density, 0.0)
    for f in AtmosphereState._fields:
        v = getattr(s, f)
        assert not np.any(np.isnan(v)), f
        assert v.shape == z.shape
    # Placeholders keep Mach numbers finite.
    assert np.all(s.speed_of_sound > 0.0) and np.all(np.isfinite(s.speed_of_sound))


def test_the_shipped_default_grid_is_what_ussa1976_computes(atm):
    """The default grid is read from the package's us76.npz (computing it takes about
    0.5 s of every process's start); it must be what ussa1976 gives today. Relative
    1e-13, not bit-for-bit: libm's log and exp may differ in the last bit between
    machines. A failure here means: run
    ``python -c "from eclimb.runtime.atmosphere import write_shipped_us76; write_shipped_us76()"``."""
    from eclimb.runtime.atmosphere import _SHIPPED_FILE, _us76_columns

    assert _SHIPPED_FILE.is_file()
    fresh = _us76_columns(150_000.0, 25.0)
    shipped = [atm.table.log_pressure, atm.table.log_density, atm.table.temperature, atm.table.speed_of_sound]
    for name, a, b in zip(("ln p", "ln rho", "T", "a"), shipped, fresh):
        assert a.shape == b.shape, name
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=0.0, err_msg=name)
    assert atm.table.dh == 25.0 and atm.top == 150_000.0


def test_another_grid_is_computed(atm):
    coarse = Atmosphere.us76(top=150_000.0, step=50.0)
    assert coarse.table.temperature.shape[0] == 3001
    np.testing.assert_allclose(coarse.table.log_density, atm.table.log_density[::2], rtol=1e-13)


# --------------------------------------------------------------------------------------
# Bad input

@pytest.mark.parametrize("top", [999.0, 1_000_001.0, -1.0, float("nan"), float("inf")])
def test_bad_top_raises(top):
    with pytest.raises(ValueError, match=r"top="):
        Atmosphere.us76(top=top)


@pytest.mark.parametrize("step", [0.0, -25.0, 1000.5, float("nan"), float("inf")])
def test_bad_step_raises(step):
    with pytest.raises(ValueError, match=r"step="):
        Atmosphere.us76(step=step)

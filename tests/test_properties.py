"""Property-based tests (hypothesis) of the physics, the transition formula and the lookup.

Random valid inputs never give NaN, and the invariants hold:

* ``transition_speed``: dives and climbs give a finite V̄ > 0; swapping the ends
  (V1, n1, γ1) <-> (V2, n2, γ2) gives the same V̄; with level branches, no rotation and a
  flat Earth it is Eq. 20 (a weighted geometric mean of V1 and V2); both arcs meet at one
  crossing angle; the exact-cos γ variant is finite too; bad inputs raise ValueError.
* ``energy_height`` / ``altitude_from_energy`` / ``speed_from_energy`` round trips.
* ``eom_rhs`` on both shipped vehicles: finite, the energy identity
  ``dE/dt = V (T_V − D)/(m g_s)``, mass rate ≤ 0.
* ``lookup`` in the shipped ssto table: finite V, h inside the table wherever the nodes
  around the query are valid (columns with other jumps below E included).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

import eclimb
from eclimb.runtime.constants import EARTH_RADIUS, EARTH_ROTATION_RATE, G_STANDARD

R = EARTH_RADIUS
G = G_STANDARD

FAST = settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def finite(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


# --------------------------------------------------------------------------------------
# Transition speed (runtime/transition.py)

#: Two branches at the same energy: V1 from 50 to 5000 m/s, the other branch's altitude
#: from 50 m to 60 km below (a dive goes down to the faster branch). Above about 5 km/s
#: with steep branches the exact-cos γ variant may have no real crossing (documented NaN).
@st.composite
def dives(draw):
    V1 = draw(finite(50.0, 5000.0))
    dh = draw(finite(50.0, 60_000.0))
    V2 = math.sqrt(V1 * V1 + 2.0 * G * dh)
    n1 = draw(finite(-1.0, 0.95))
    n2 = draw(finite(1.05, 4.0))
    g1 = draw(finite(-0.35, 0.35))
    g2 = draw(finite(-0.35, 0.35))
    omega = draw(st.sampled_from([0.0, EARTH_ROTATION_RATE, -EARTH_ROTATION_RATE]) | finite(-1e-4, 1e-4))
    radius = draw(st.none() | finite(R, R + 100_000.0))
    g = draw(st.just(G) | finite(9.5, 9.81))
    return dict(V1=V1, V2=V2, n1=n1, n2=n2, gamma1=g1, gamma2=g2, omega_gamma=omega, radius=radius, g=g)


def swapped(kw):
    """The same transition read from the other end: a dive's ends swapped are a climb."""
    return dict(kw, V1=kw["V2"], V2=kw["V1"], n1=kw["n2"], n2=kw["n1"], gamma1=kw["gamma2"], gamma2=kw["gamma1"])


@FAST
@given(dives(), st.booleans())
def test_transition_speed_finite_positive(kw, climb):
    if climb:
        kw = swapped(kw)  # n1 > 1 > n2, V1 > V2
    vb = float(eclimb.transition_speed(**kw))
    assert math.isfinite(vb) and vb > 0.0
    res = eclimb.transition_speed(**kw, method="exact")
    assert float(res.eq19) == vb
    assert math.isfinite(float(res.exact)) and float(res.exact) > 0.0


@FAST
@given(dives())
def test_transition_speed_symmetric_under_swapping_the_ends(kw):
    a = float(eclimb.transition_speed(**kw))
    b = float(eclimb.transition_speed(**swapped(kw)))
    assert b == pytest.approx(a, rel=1e-12)
    ea = float(eclimb.transition_speed(**kw, method="exact").exact)
    eb = float(eclimb.transition_speed(**swapped(kw), method="exact").exact)
    assert eb == pytest.approx(ea, rel=1e-9)


@FAST
@given(dives(), st.booleans())
def test_level_flat_non_rotating_is_eq20(kw, climb):
    kw = dict(kw, gamma1=0.0, gamma2=0.0, omega_gamma=0.0, radius=None)
    if climb:
        kw = swapped(kw)
    V1, V2, n1, n2 = kw["V1"], kw["V2"], kw["n1"], kw["n2"]
    eq20 = (V2 ** (n2 - 1) / V1 ** (n1 - 1)) ** (1 / (n2 - n1))
    vb = float(eclimb.transition_speed(V1, V2, n1, n2))
    assert vb == pytest.approx(eq20, rel=1e-12)
    # a geometric mean of V1 and V2 with the weights (1 − n1)/(n2 − n1), (n2 − 1)/(n2 − n1)
    lo, hi = min(V1, V2), max(V1, V2)
    assert lo * (1 - 1e-12) <= vb <= hi * (1 + 1e-12)


@FAST
@given(dives())
def test_both_arcs_meet_at_one_crossing_angle(kw):
    """Eq. 19 is Eq. 17 + Eq. 18: γ̄² from arc 1 (from branch 1) equals arc 2's (from branch 2)."""
    vb = eclimb.transition_speed(**kw)
    common = dict(omega_gamma=kw["omega_gamma"], radius=kw["radius"], g=kw["g"])
    gb1 = float(eclimb.crossing_angle(kw["V1"], vb, kw["n1"], kw["gamma1"], **common))
    gb2 = float(eclimb.crossing_angle(kw["V2"], vb, kw["n2"], kw["gamma2"], **common))
    if math.isnan(gb1) or math.isnan(gb2):  # no real crossing: both, up to round-off at γ̄ = 0
        assert math.isnan(gb1) and math.isnan(gb2) or abs(gb1 if math.isnan(gb2) else gb2) < 1e-6
        return
    scale = kw["gamma1"] ** 2 + kw["gamma2"] ** 2 + abs(math.log(kw["V2"] / kw["V1"])) * 10.0 + 1e-12
    assert abs(gb1 * gb1 - gb2 * gb2) <= 1e-9 * scale
    if float(vb) > kw["V1"]:
        assert gb1 <= 1e-9  # speeding up from branch 1: going down through Ē


@FAST
@given(finite(1.0, 5000.0), finite(1.0, 5000.0), finite(-2.0, 4.0), finite(-2.0, 4.0), finite(-0.35, 0.35),
       finite(-0.35, 0.35))
@example(300.0, 500.0, 2.0, 2.0, 0.0, 0.0)  # n1 == n2
@example(300.0, 500.0, 0.5, 0.5, 0.0, 0.0)
@example(300.0, 500.0, 1.5, 0.5, 0.0, 0.0)  # climb load factors with dive speeds
@example(500.0, 300.0, 0.5, 2.0, 0.0, 0.0)  # dive load factors with climb speeds
@example(300.0, 300.0, 0.5, 2.0, 0.0, 0.0)  # equal speeds
@example(300.0, 500.0, 1.0, 2.0, 0.0, 0.0)  # n1 == 1
@example(300.0, 500.0, 0.5, 0.9, 0.0, 0.0)  # both below 1
def test_load_factors_and_speeds_either_a_transition_or_an_error(V1, V2, n1, n2, g1, g2):
    """Any (V1, V2, n1, n2): a dive or a climb gives a number (never NaN), anything else
    raises ValueError, with either method."""
    dive = n1 < 1.0 < n2 and V1 < V2
    climb = n1 > 1.0 > n2 and V1 > V2
    for method in ("eq19", "exact"):
        if not (dive or climb):
            with pytest.raises(ValueError):
                eclimb.transition_speed(V1, V2, n1, n2, g1, g2, method=method)
            continue
        with np.errstate(over="ignore"):
            res = eclimb.transition_speed(V1, V2, n1, n2, g1, g2, method=method)
        vb = float(res if method == "eq19" else res.eq19)
        assert not math.isnan(vb) and vb >= 0.0
        if abs(n1 - 1.0) >= 0.05 and abs(n2 - 1.0) >= 0.05:
            assert math.isfinite(vb) and vb > 0.0
        if method == "exact":  # flat Earth: always a number, though not always a positive one
            assert math.isfinite(float(res.exact))


@FAST
@given(dives(), st.sampled_from(["V1", "V2"]), st.sampled_from([0.0, -1.0, -300.0, math.nan, math.inf, -math.inf]))
def test_bad_speeds_raise(kw, which, bad):
    kw = dict(kw, **{which: bad})
    for method in ("eq19", "exact"):
        with pytest.raises(ValueError):
            eclimb.transition_speed(**kw, method=method)


@FAST
@given(dives(), st.integers(0, 3), st.sampled_from(["equal_n", "negative_V", "order"]))
def test_one_bad_element_of_an_array_raises(kw, where, fault):
    """One bad element among good ones: ValueError, not a NaN in the result."""
    V1, V2, n1, n2 = (np.full(4, kw[k]) for k in ("V1", "V2", "n1", "n2"))
    if fault == "equal_n":
        n2[where] = n1[where]
    elif fault == "negative_V":
        V1[where] = -V1[where]
    else:
        V1[where] = 1.5 * V2[where]
    with pytest.raises(ValueError):
        eclimb.transition_speed(V1, V2, n1, n2)


@FAST
@given(dives(), st.sampled_from([0.0, -1.0, math.nan, math.inf]))
def test_bad_radius_gravity_omega_raise(kw, bad):
    with pytest.raises(ValueError):
        eclimb.transition_speed(**dict(kw, radius=bad))
    with pytest.raises(ValueError):
        eclimb.transition_speed(**dict(kw, g=bad))
    if not math.isfinite(bad):
        with pytest.raises(ValueError):
            eclimb.transition_speed(**dict(kw, omega_gamma=bad))


# --------------------------------------------------------------------------------------
# Energy height (runtime/earth.py)

altitudes = finite(-500.0, 300_000.0)
speeds = finite(10.0, 11_000.0)


@FAST
@given(altitudes, speeds, st.booleans())
def test_energy_round_trips(h, V, flat):
    """E(h, V) back to h and to V, to 1e-9 relative (h to 1e-9 of |h| + V²/(2 g_s): the
    cancellation E − V²/(2 g_s) loses digits relative to h itself, not to its parts)."""
    E = float(eclimb.energy_height(h, V, flat_earth=flat))
    assert math.isfinite(E)
    h2 = float(eclimb.altitude_from_energy(E, V, flat_earth=flat))
    V2 = float(eclimb.speed_from_energy(E, h, flat_earth=flat))
    assert abs(h2 - h) <= 1e-9 * (abs(h) + V * V / (2 * G))
    assert V2 == pytest.approx(V, rel=1e-9)
    assert float(eclimb.energy_height(h2, V, flat_earth=flat)) == pytest.approx(E, rel=1e-9)
    assert float(eclimb.energy_height(h, V2, flat_earth=flat)) == pytest.approx(E, rel=1e-9)


@FAST
@given(st.lists(st.tuples(altitudes, speeds), min_size=1, max_size=20), st.booleans())
def test_energy_round_trips_on_arrays(pairs, flat):
    h = np.array([p[0] for p in pairs])
    V = np.array([p[1] for p in pairs])
    E = eclimb.energy_height(h, V, flat_earth=flat)
    assert np.all(np.isfinite(E))
    h2 = eclimb.altitude_from_energy(E, V, flat_earth=flat)
    V2 = eclimb.speed_from_energy(E, h, flat_earth=flat)
    assert np.all(np.abs(h2 - h) <= 1e-9 * (np.abs(h) + V * V / (2 * G)))
    np.testing.assert_allclose(V2, V, rtol=1e-9, atol=0)


@FAST
@given(altitudes, speeds)
def test_spherical_energy_below_flat(h, V):
    """h − h R/(R+h) = h²/(R+h) ≥ 0: the spherical energy never exceeds the flat one."""
    Es = float(eclimb.energy_height(h, V))
    Ef = float(eclimb.energy_height(h, V, flat_earth=True))
    assert Es <= Ef + 1e-12 * (abs(h) + V * V / (2 * G))
    assert Ef - Es == pytest.approx(h * h / (R + h), rel=1e-6, abs=1e-9 * (abs(h) + V * V / (2 * G)))


# --------------------------------------------------------------------------------------
# Equations of motion (runtime/eom.py)

@functools.lru_cache(maxsize=None)
def _vehicle(name):
    return eclimb.load_vehicle(name)


@functools.lru_cache(maxsize=None)
def _atmosphere():
    return eclimb.Atmosphere.us76()


def _mach_top(name):
    """Highest Mach number of every table of the vehicle (the tightest range)."""
    return min(last for _, axis, _, last, _ in _vehicle(name).table_ranges() if axis == "mach")


#: Altitude ranges flown (the f4's thrust table ends at 21 336 m).
H_TOP = {"ssto": 40_000.0, "f4": 20_000.0}


@st.composite
def states(draw, name):
    v = _vehicle(name)
    model = v.model
    h = draw(finite(0.0, H_TOP[name]))
    a = float(_atmosphere()(h).speed_of_sound)
    mach = draw(finite(50.0 / a, _mach_top(name)))
    V = mach * a
    lo, hi = v.mass_range
    m = draw(finite(lo, hi))
    gamma = draw(finite(-1.4, 1.4))
    alpha = draw(finite(model.alpha_min, model.alpha_max))
    pi_a = draw(st.sampled_from([0.0, 1.0])) if v.has_airbreather else 0.0
    pi_r = draw(st.sampled_from([0.0, 1.0]) | finite(0.0, 1.0)) if v.has_rocket else 0.0
    flat = draw(st.booleans())
    omega = 0.0 if flat else draw(st.just(0.0) | finite(-EARTH_ROTATION_RATE, EARTH_ROTATION_RATE))
    K = draw(st.just(0.0) | finite(0.0, 100.0))
    objective = draw(st.sampled_from(["fuel", "time"]))
    return dict(h=h, V=V, gamma=gamma, m=m, alpha=alpha, pi_a=pi_a, pi_r=pi_r, flat=flat, omega=omega, K=K,
                objective=objective)


def _check_eom(name, s):
    v = _vehicle(name)
    atm = _atmosphere()
    state = np.array([s["h"], s["V"], s["gamma"], s["m"], 0.0, 0.0, 0.0])
    d = eclimb.eom_rhs(state, s["alpha"], s["pi_a"], s["pi_r"], vehicle=v, atmosphere=atm, omega_gamma=s["omega"],
                       flat_earth=s["flat"], K=s["K"], objective=s["objective"])
    assert d.shape == (7,)
    assert np.all(np.isfinite(d)), d
    f = eclimb.forces(v.model, atm.table, s["h"], s["V"], s["m"], s["alpha"], s["pi_a"], s["pi_r"],
                      flat_earth=s["flat"])
    assert all(np.all(np.isfinite(x)) for x in f)
    # dE/dt from dh/dt and dV/dt: E = h R/(R+h) + V²/(2 g_s), or h + V²/(2 g_s) flat
    dEdh = 1.0 if s["flat"] else (R / (R + s["h"])) ** 2
    potential = dEdh * d[0]
    kinetic = s["V"] * d[1] / G
    expect = s["V"] * (float(f.thrust_along) - float(f.drag)) / (s["m"] * G)
    scale = abs(potential) + abs(kinetic) + abs(expect)
    assert abs(potential + kinetic - expect) <= 1e-9 * scale, (potential + kinetic, expect)
    # and the same through energy_height: a central difference along the derivative
    # (exact for the kinetic part, which is quadratic; the potential's third derivative
    # is ~1e-20 per m^3), so that the identity is about the E of earth.py
    dt = 1e-2
    E = [float(eclimb.energy_height(s["h"] + c * dt * d[0], s["V"] + c * dt * d[1], flat_earth=s["flat"]))
         for c in (-1.0, 1.0)]
    assert (E[1] - E[0]) / (2 * dt) == pytest.approx(expect, rel=1e-7, abs=1e-13 * max(map(abs, E)) / dt + 1e-12)
    # mass and fuel
    assert d[3] <= 0.0
    assert d[5] >= 0.0
    if s["objective"] == "fuel":
        assert d[6] == pytest.approx(-d[3] + s["K"] * d[5], rel=1e-12, abs=1e-300)
    else:
        assert d[6] == 1.0


@SLOW
@given(states("ssto"))
def test_eom_ssto(s):
    _check_eom("ssto", s)


@SLOW
@given(states("f4"))
def test_eom_f4(s):
    _check_eom("f4", s)


# --------------------------------------------------------------------------------------
# Guidance lookup (runtime/table.py)

@functools.lru_cache(maxsize=None)
def _table():
    return eclimb.open_table("ssto")


def _lower(axis, q):
    return int(np.clip(np.searchsorted(axis, q, side="right") - 1, 0, axis.size - 2))


def _nodes_valid(E, m, K):
    """Branch 0 valid at the eight nodes around (E, m, K)."""
    t = _table()
    e, ms, Ks = t["energy"].values, t["mass"].values, t["K"].values
    i, j = _lower(e, E), _lower(ms, m)
    k = _lower(Ks, K) if Ks.size > 1 else 0
    valid = t["valid"].values[0]
    return bool(np.all(valid[i:i + 2, j:j + 2, k:k + 2] > 0))


@st.composite
def queries(draw):
    t = _table()
    e, ms, Ks = t["energy"].values, t["mass"].values, t["K"].values
    E = math.exp(draw(finite(math.log(e[0]), math.log(e[-1]))))
    E = min(max(E, e[0]), e[-1])
    m = draw(finite(ms[0], ms[-1]) | st.sampled_from(list(ms)))
    K = draw(finite(Ks[0], Ks[-1]) | st.sampled_from(list(Ks)))
    return E, m, K


@SLOW
@given(queries())
def test_lookup_finite_inside_the_table(q):
    E, m, K = q
    assume(_nodes_valid(E, m, K))
    r = eclimb.lookup(_table(), E, m, K)
    for name in ("V", "h", "alpha", "P_over_Phi"):
        assert np.isfinite(r[name]), (name, q)
    assert float(r["V"]) > 0.0
    assert float(r["h"]) >= -1000.0
    # the guidance is a point at that energy
    assert float(eclimb.energy_height(r["h"], r["V"])) == pytest.approx(E, rel=0.05, abs=50.0)
    assert float(r["pi_a"]) in (0.0, 1.0)


def test_lookup_finite_beside_a_column_with_extra_jumps():
    """Every branch-0 node around this query is valid, and the nearest mass column
    (168 917 kg, weight 0.97) has the maximum; the flight's guide_at there gives h* ≈
    8 298 m. The (190 000 kg, K 80/90) columns have two jumps fewer below E and no
    second maximum: lookup renormalises over the columns that have it (their NaN, times
    a weight of about 0.03, used to poison the sum)."""
    E, m, K = 21358.316430927156, 169375.46364353615, 87.42767276049645
    assert _nodes_valid(E, m, K)
    r = eclimb.lookup(_table(), E, m, K)
    assert np.isfinite(r["h"]) and np.isfinite(r["V"])
    assert float(r["h"]) == pytest.approx(8298.0, abs=30.0)

"""The transition speed V̄ (corrected Eq. 19, Eq. 20, the exact-cos γ variant)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import eclimb
from eclimb.runtime.transition import crossing_angle, transition_speed

G = 9.80665
FT = 0.3048


def test_closed_form_n1_0_n2_2_is_the_geometric_mean():
    V1 = np.array([150.0, 280.0, 900.0])
    V2 = np.array([300.0, 560.0, 1300.0])
    np.testing.assert_allclose(transition_speed(V1, V2, 0.0, 2.0), np.sqrt(V1 * V2), rtol=1e-14)


def test_eq20_closed_form():
    V1, V2, n1, n2 = 280.0, 570.0, 0.5, 2.5
    expected = (V2 ** (n2 - 1) / V1 ** (n1 - 1)) ** (1 / (n2 - n1))
    assert float(transition_speed(V1, V2, n1, n2)) == pytest.approx(expected, rel=1e-14)


def test_swapping_the_ends_gives_the_same_speed():
    """(V1, n1, γ1) <-> (V2, n2, γ2): a dive read backwards is a climb with the same V̄."""
    rng = np.random.default_rng(1)
    V1 = rng.uniform(100, 3000, 50)
    V2 = V1 * rng.uniform(1.05, 2.0, 50)
    n1 = rng.uniform(0.0, 0.9, 50)
    n2 = rng.uniform(1.1, 3.0, 50)
    g1 = rng.uniform(-0.2, 0.3, 50)
    g2 = rng.uniform(-0.2, 0.3, 50)
    kw = {"omega_gamma": 7.29e-5, "radius": 6.38e6}
    a = transition_speed(V1, V2, n1, n2, g1, g2, **kw)
    b = transition_speed(V2, V1, n2, n1, g2, g1, **kw)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    ea = transition_speed(V1, V2, n1, n2, g1, g2, method="exact", **kw).exact
    eb = transition_speed(V2, V1, n2, n1, g2, g1, method="exact", **kw).exact
    np.testing.assert_allclose(ea, eb, rtol=1e-9)


def test_eq19_tends_to_eq20():
    V1, V2, n1, n2 = 280.0, 570.0, 0.5, 2.5
    v20 = float(transition_speed(V1, V2, n1, n2))
    for R, tol in ((1e9, 1e-4), (1e12, 1e-7), (1e15, 1e-10)):
        assert float(transition_speed(V1, V2, n1, n2, 1e-9, 1e-9, omega_gamma=1e-15, radius=R)) == pytest.approx(
            v20, rel=tol)


def test_eq19_matches_the_small_angle_arcs_it_comes_from():
    """V̄ satisfies Eq. 17 and Eq. 18 together: the two arcs meet at one γ̄."""
    V1, V2, n1, n2, g1, g2, om, R = 300.0, 520.0, 0.4, 2.2, 0.05, 0.02, 7.29e-5, 6.38e6
    vb = float(transition_speed(V1, V2, n1, n2, g1, g2, omega_gamma=om, radius=R))
    gb1 = float(crossing_angle(V1, vb, n1, g1, omega_gamma=om, radius=R))
    # arc 2 backwards from branch 2 to V̄ (Eq. 18 with the roles of the ends swapped)
    gb2 = float(crossing_angle(V2, vb, n2, g2, omega_gamma=om, radius=R))
    assert abs(gb1) == pytest.approx(abs(gb2), rel=1e-10)
    assert gb1 < 0  # a dive


def test_exact_variant_matches_an_integration_of_the_constant_energy_arcs():
    """Integrate dc/dV = (n − c)/V + V c/(g R') + 2Ω/g (c = cos γ) along both arcs from
    the exact V̄: they meet branch 2's path angle."""
    V1, V2, n1, n2, g1, g2, om, R = 290.0, 480.0, 0.5, 2.0, 0.0, 0.0, 7.29e-5, 6.38e6
    res = transition_speed(V1, V2, n1, n2, g1, g2, omega_gamma=om, radius=R, method="exact")

    def rhs(n):
        return lambda V, c: (n - c) / V + V * c / (G * R) + 2 * om / G

    arc1 = solve_ivp(rhs(n1), (V1, float(res.exact)), [np.cos(g1)], rtol=1e-12, atol=1e-14)
    arc2 = solve_ivp(rhs(n2), (float(res.exact), V2), [arc1.y[0, -1]], rtol=1e-12, atol=1e-14)
    assert arc2.y[0, -1] == pytest.approx(np.cos(g2), abs=1e-9)
    # and it differs from Eq. 19 by the small-angle error (γ̄ about 35 degrees here)
    print(f"\nEq. 19 {float(res.eq19):.2f} m/s, exact {float(res.exact):.2f} m/s "
          f"({100 * (float(res.exact) / float(res.eq19) - 1):+.2f} %)")
    assert 0.0 < float(res.exact) / float(res.eq19) - 1 < 0.05


def test_paper_transonic_example(atmosphere):
    """43 000 ft slightly below Mach 1 to 3 000 ft at Mach 1.7 at the same energy, US76,
    n1 = 0.5, n2 = 2.5: the paper reports M̄ ≈ 1.55.

    What we get: taking the energy from the lower state (3 000 ft, M 1.7), branch 1 is at
    M 1.009 and Eq. 20 gives V̄ = 486 m/s, M̄ = 1.53 at 5.6 km; Eq. 19 with R' = R + h1
    moves that by 0.001 in Mach; the exact-cos γ variant gives M̄ = 1.57. Taking it from
    the upper state (43 000 ft, M 0.95) the lower one is M 1.67 and Eq. 20 gives M̄ = 1.49.
    The paper's 1.55 lies between: its end states are rounded ("about 43 000 ft", "slightly
    below Mach 1"), and its vehicle's branches are not level (γ1, γ2 ≠ 0 enter Eq. 19),
    while the crossing angle, about 40 degrees, is far from the small angles Eq. 19
    assumes, which is what the exact variant's +3 % shows.
    """
    h1, h2 = 43000 * FT, 3000 * FT
    a1, a2 = atmosphere(np.array([h1, h2])).speed_of_sound
    V2 = 1.7 * a2
    E = h2 + V2**2 / (2 * G)
    V1 = np.sqrt(2 * G * (E - h1))
    res = transition_speed(V1, V2, 0.5, 2.5, method="exact")
    r19 = transition_speed(V1, V2, 0.5, 2.5, radius=6_371_000.0 + h1)

    def mach(V):
        h = E - V**2 / (2 * G)
        return float(V / atmosphere(np.array([h])).speed_of_sound[0])

    assert V1 / a1 == pytest.approx(1.0, abs=0.02)  # "slightly below Mach 1"
    m20, m19, mex = mach(res.eq19), mach(r19), mach(res.exact)
    print(f"\nM1 {V1 / a1:.3f}, M2 1.7: Eq. 20 M_bar {m20:.3f}, Eq. 19 {m19:.3f}, exact {mex:.3f} (paper 1.55)")
    assert m20 == pytest.approx(1.55, abs=0.04)
    assert m19 == pytest.approx(m20, abs=2e-3)
    assert m20 < 1.55 < mex + 0.02
    assert float(np.degrees(crossing_angle(V1, res.eq19, 0.5))) == pytest.approx(-40.0, abs=2.0)


@pytest.mark.parametrize("args, match", [
    ((0.0, 500.0, 0.5, 2.0), "V1=0.0"),
    ((300.0, -5.0, 0.5, 2.0), "V2=-5.0"),
    ((300.0, 500.0, 2.0, 2.0), "n1 = n2"),
    ((300.0, 500.0, 1.5, 0.5), "neither a dive"),  # climb load factors with dive speeds
    ((500.0, 300.0, 0.5, 2.0), "neither a dive"),  # dive load factors with climb speeds
    ((300.0, 500.0, 0.5, 0.9), "neither a dive"),  # both below 1
    ((np.nan, 500.0, 0.5, 2.0), "V1=nan"),
])
def test_bad_input_is_an_error(args, match):
    with pytest.raises(ValueError, match=match):
        transition_speed(*args)


def test_bad_method_and_radius():
    with pytest.raises(ValueError, match="method='eq20'"):
        transition_speed(300.0, 500.0, 0.5, 2.0, method="eq20")
    with pytest.raises(ValueError, match="radius=-1.0"):
        transition_speed(300.0, 500.0, 0.5, 2.0, radius=-1.0)


def test_climb_transition():
    """n1 > 1 > n2 from a fast low branch to a slow high one."""
    vb = float(transition_speed(600.0, 400.0, 1.8, 0.4))
    assert 400.0 < vb < 600.0
    assert float(crossing_angle(600.0, vb, 1.8)) > 0.0  # climbing at the crossing


def test_public_api():
    assert eclimb.transition_speed is transition_speed

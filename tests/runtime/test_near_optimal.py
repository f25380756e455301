"""Near-optimal flights (issue 15): the terminal manoeuvre, the rejoin and the departure
from the aircraft's own state (docs/method.md §8).

The F-4's target points and start masses are held within 2 % of their minimum times to
climb by direct optimal control (``tests/data/f4_min_time_optima.json``, solved with
Dymos by ``benchmarks/bench_fidelity.py --write-reference``: Radau 15 x 3, SLSQP, which
puts the standard case at 325.1 s where Dymos' finer solve gives 321.0 s, held
separately in test_flight.py), arriving within 50 m,
2 m/s and 0.5°; the ssto's transonic dive is flown as a transition that crosses Mach 1
in its departure or rejoin and ends on the joined branch; the laws behind them are
checked against their closed forms.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import eclimb
from eclimb.runtime.constants import G_STANDARD
from eclimb.runtime.guidance import PHASES, arc_load_factor, rejoin_load_factor, smoothed_branch
from eclimb.runtime.mission import End

OPTIMA = json.loads((Path(__file__).parents[1] / "data" / "f4_min_time_optima.json").read_text())

#: The arrival tolerances of a target point (issue 15). [m, m s-1, deg]
END_TOLERANCES = (50.0, 2.0, 0.5)


def _arrives(a):
    dh, dV, dg = END_TOLERANCES
    assert a["status"] == "ok", a["status"]
    assert abs(a["end_error_altitude"]) <= dh
    assert abs(a["end_error_speed"]) <= dV
    assert abs(math.degrees(a["end_error_flight_path_angle"])) <= dg


def _case_id(case):
    return f"{case['end_altitude_m']:.0f}m-M{case['end_mach']:g}-{case['end_flight_path_angle_deg']:g}deg-" \
           f"{case['mass_kg']:.0f}kg"


@pytest.mark.parametrize("case", OPTIMA["cases"], ids=_case_id)
def test_f4_within_two_percent_of_optimal_control(gd_f4, case):
    mission = eclimb.default_mission("f4")
    mission = mission.replace(end=End("point", altitude_m=case["end_altitude_m"], mach=case["end_mach"],
                                      flight_path_angle_deg=case["end_flight_path_angle_deg"]))
    assert case["converged"], case["name"]  # a reference from a failed solve is no reference
    a = eclimb.fly(gd_f4, mission, mass=case["mass_kg"]).attrs
    _arrives(a)
    over = a["final_time"] / case["optimal_time_s"] - 1.0
    print(f"\n{_case_id(case)}: {a['final_time']:.2f} s against {case['optimal_time_s']:.2f} s ({100 * over:+.2f} %)")
    assert over < 0.02
    assert a["final_time"] > a["energy_state_time"]


@pytest.mark.parametrize("end", [(20000.0, 1.0, 10.0), (18000.0, 1.2, 20.0), (18000.0, 1.2, -5.0),
                                 (12000.0, 1.6, 0.0), (10000.0, 1.2, 0.0)])
def test_f4_target_points_with_a_path_angle(gd_f4, end):
    h, mach, gamma = end
    mission = eclimb.default_mission("f4").replace(end=End("point", altitude_m=h, mach=mach,
                                                               flight_path_angle_deg=gamma))
    for settings in (None, {"search": False}):
        _arrives(eclimb.fly(gd_f4, mission, settings=settings).attrs)


def test_a_zoom_at_the_edge_of_reach_is_solved_at_the_flights_own_step(gd_f4):
    """The zoom's start is searched at search_dt (1 s) and solved again at the flight's
    0.5 s. A heavy F-4 (21 t) aiming at 12 km, Mach 0.8, just past the dive's Ē, is at the
    edge of what the zoom reaches: there the coarse root once led the fine solve astray (a
    615 s flight 3.9 km off). The full scan at 0.5 s then takes over and every flight
    arrives at the altitude in about 140-150 s, whatever the transition.

    With the table's pair at this mass (n1 0.5, n2 1.5: the least excess over the instant
    jump, flown to the hand-over) the dive ends too low and slow for the zoom: the speed
    is missed by 10-25 m/s. The gentler pair (0.7, 2.0), which the table also flies there,
    meets the target with or without the searches."""
    mission = eclimb.default_mission("f4").replace(end=End("point", altitude_m=12000.0, mach=0.8,
                                                               flight_path_angle_deg=0.0))
    runs = {}
    for pair in ((None, None), (0.7, 2.0)):
        for settings in ({}, {"search": False}, {"search": False, "search_dt": 0.5}):
            a = eclimb.fly(gd_f4, mission, *pair, mass=21000.0, settings=settings).attrs
            assert abs(a["end_error_altitude"]) < 1.0 and abs(a["end_error_speed"]) < 30.0, a
            assert 130.0 < a["final_time"] < 160.0, a["final_time"]
            runs[pair, str(settings)] = a
    for settings in ({}, {"search": False}):
        _arrives(runs[(0.7, 2.0), str(settings)])
    print("\n" + "\n".join(f"{pair} {settings}: {a['status']} {a['final_time']:.2f} s, speed miss "
                           f"{a['end_error_speed']:.2f} m/s" for (pair, settings), a in runs.items()))


def test_the_searches_never_lose_and_say_what_they_chose(gd_f4):
    searched = eclimb.fly(gd_f4)
    fixed = eclimb.fly(gd_f4, settings={"search": False})
    _arrives(fixed.attrs)
    # the fixed laws are among the candidates the searches try
    assert searched.attrs["final_time"] <= fixed.attrs["final_time"] + 0.05
    assert searched.attrs["searches"] == 1 and fixed.attrs["searches"] == 0
    assert "from the aircraft's state" in searched.attrs["departure"]
    assert "the paper's V-bar matching" in fixed.attrs["departure"]
    assert "cheapest of" in searched.attrs["terminal"]
    assert "no search" in fixed.attrs["terminal"]
    # the terminal manoeuvre is the last phase, and the transition is flown before it
    phase = searched.phase.values
    assert phase[-1] == PHASES.index("terminal")
    assert np.flatnonzero(phase == 1)[0] < np.flatnonzero(phase == 2)[0] < np.flatnonzero(phase == 3)[0]


@pytest.mark.parametrize("overrides", [{}, {"mass": 185000.0}, {"speed": 170.0}], ids=["default", "185t", "170ms"])
@pytest.mark.parametrize("search", [True, False], ids=["search", "fixed"])
def test_ssto_crosses_mach_1_in_its_transition_and_rejoins(gd_ssto, overrides, search):
    ds = eclimb.fly(gd_ssto, settings={"search": search}, **overrides)
    a = ds.attrs
    assert a["status"] == "ok" and a["transitions_flown"] == 1
    i = np.flatnonzero(ds.mach.values >= 1.0)[0]
    assert PHASES[int(ds.phase.values[i])] in ("departure", "rejoin")
    assert abs(a["rejoin_dh_max"]) <= 300.0


# --------------------------------------------------------------------------------------
# The laws against their closed forms


def _fly_balanced_arc(V, gamma, n, t_end, dt=0.05):
    """The point-mass equations with thrust = drag on a flat, non-rotating Earth, load
    factor n held (RK4): dV/dt = −g sin γ, dγ/dt = g (n − cos γ)/V, dh/dt = V sin γ."""
    g = G_STANDARD

    def f(y):
        return np.array([-g * math.sin(y[1]), g * (n - math.cos(y[1])) / y[0], y[0] * math.sin(y[1])])

    y = np.array([V, gamma, 0.0])
    out = [y]
    for _ in range(int(t_end / dt)):
        k1 = f(y)
        k2 = f(y + 0.5 * dt * k1)
        k3 = f(y + 0.5 * dt * k2)
        k4 = f(y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(y)
    return np.array(out)


@pytest.mark.parametrize("start, end", [((400.0, 0.6), (295.0, 0.0)), ((420.0, -0.2), (440.0, 0.05)),
                                        ((350.0, 0.3), (320.0, 0.1))])
def test_the_arc_load_factor_reaches_its_end(start, end):
    """V (cos γ − n) is invariant where thrust balances drag: the arc of the load factor
    it gives reaches the end's path angle at the end's speed."""
    (V0, g0), (V1, g1) = start, end
    n = arc_load_factor(V0, g0, V1, g1)
    y = _fly_balanced_arc(V0, g0, n, 120.0)
    inv = y[:, 0] * (np.cos(y[:, 1]) - n)
    np.testing.assert_allclose(inv, inv[0], rtol=1e-9)
    i = np.argmin(np.abs(y[:, 1] - g1) + (np.arange(len(y)) == 0) * 1e9)
    assert y[i, 0] == pytest.approx(V1, abs=0.05)


def test_the_rejoin_load_factor_levels_at_the_branch():
    """From 9 km diving at 10°, the arc that joins a branch at 7.5 km, climbing at 2°,
    ends there (energy conserved)."""
    h0, V0, g0 = 9000.0, 400.0, math.radians(-10.0)
    hb, gb = 7500.0, math.radians(2.0)
    n = rejoin_load_factor(h0, V0, g0, hb, gb, G_STANDARD)
    assert n > 1.0
    y = _fly_balanced_arc(V0, g0, n, 120.0)
    i = np.flatnonzero(y[:, 1] >= gb)[0]
    assert h0 + y[i, 2] == pytest.approx(hb, abs=2.0)
    assert y[i, 0] == pytest.approx(math.sqrt(V0 ** 2 + 2 * G_STANDARD * (h0 - hb)), abs=0.05)


def test_smoothing_never_reaches_across_a_jump(gd_f4):
    """The averaging window shrinks to half the distance to the nearest jump (and to
    nothing below a metre): h* is averaged on the query's own branch only."""
    from eclimb.runtime.guidance import guide_at, next_jump

    guide = gd_f4.guide(0.0, None, "auto")
    m = 1.0 / float(guide.inv_mass[-1])
    slot, Ebar, _, _ = next_jump(guide, m, 0)
    assert slot >= 0
    gd, scratch = np.zeros(9), np.zeros(9)
    for E in (Ebar - 3000.0, Ebar - 300.0, Ebar - 1.5):
        assert guide_at(guide, E, m, 0, gd)
        h, slope = smoothed_branch(guide, E, m, 0, 500.0, gd[0], gd[1], scratch)
        w = min(500.0, 0.5 * (Ebar - E))
        if w < 1.0:
            assert (h, slope) == (gd[0], gd[1])
            continue
        side = []
        for Eq in (E - w, E + w):
            assert guide_at(guide, Eq, m, 0, scratch) and scratch[7] == 0  # no jump below: the same branch
            side.append(scratch[0])
        assert h == pytest.approx(0.25 * side[0] + 0.5 * gd[0] + 0.25 * side[1], rel=1e-12)
        assert slope == pytest.approx((side[1] - side[0]) / (2 * w), rel=1e-12)

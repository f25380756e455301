"""eclimb.set_dymos_guess: a flown trajectory as the initial guess of a Dymos phase.

On Dymos' own minimum-time-climb example (its ODE, imported from dymos) on a small grid:
the guess lands at the phase's nodes in the phase's units, and SLSQP converges from it
to Dymos' optimum (about 321 s; benchmarks/bench_dymos.py solves the full grid).
"""

import contextlib
import importlib
import warnings

import numpy as np
import pytest

import eclimb
from eclimb.runtime.dymos_bridge import openmdao_units

#: Dymos' name -> eclimb's trajectory variable.
STATES = {"r": "range", "h": "h", "v": "V", "gam": "gamma", "m": "m"}
CONTROLS = {"alpha": "alpha"}
#: OpenMDAO's warnings about this problem that say nothing about the guess (see benchmarks/bench_dymos.py).
pytestmark = [pytest.mark.filterwarnings(f"ignore:{m}") for m in (
    "The INF_BOUND sentinel", "The top level group has a nonlinear solver",
    "The following constraints or objectives cannot be impacted")]
#: The small grid: Radau, 4 segments of order 5 (Dymos' example uses 15 of order 3).
GRID = (4, 5)


def _dymos():
    with warnings.catch_warnings():  # Dymos' import warns (INF_BOUND): OpenMDAO's import puts its filters first
        try:
            importlib.import_module("openmdao.api")
            warnings.simplefilter("ignore")
            import dymos
        except ImportError:
            pytest.skip("dymos is not installed (pip install '.[dymos]')")
    return dymos


def min_time_climb(segments, order):
    """Dymos' minimum-time-climb example (with SLSQP), set up: (problem, phase)."""
    _dymos()
    from eclimb.runtime.dymos_bridge import min_time_climb_problem

    return min_time_climb_problem("radau", segments, order, maxiter=200, tol=1e-5)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """OpenMDAO writes its output folders (coloring files) into the working directory."""
    return tmp_path_factory.mktemp("dymos")


@pytest.fixture(autouse=True)
def _in_workdir(workdir, monkeypatch):
    monkeypatch.chdir(workdir)


#: The flight given as the guess: the table's own (searches off). From the searched flight
#: (n1 0.4 chosen at run time around the table's 0.5) SLSQP stops infeasible on this
#: problem, on this grid and on Dymos' 15 x 3 (benchmarks/bench_dymos.py prints both).
FIXED = {"search": False}


@pytest.fixture(scope="module")
def trajectory():
    tr = eclimb.fly("f4", settings=FIXED)
    assert tr.attrs["status"] == "ok"
    return tr


@pytest.fixture(scope="module")
def guessed(workdir, trajectory):
    """The small problem with eclimb's guess set: (problem, phase)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(workdir)
        p, phase = min_time_climb(*GRID)
        eclimb.set_dymos_guess(phase, trajectory, states=STATES, controls=CONTROLS)
        p.final_setup()  # values set after setup are read back after final_setup (OpenMDAO < 3.4x)
    return p, phase


@pytest.fixture(scope="module")
def fresh(workdir):
    """A problem on a tiny grid without a guess: (problem, phase)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(workdir)
        return min_time_climb(2, 3)


def _node_times(phase, subset, t0, duration):
    gd = phase.options["transcription"].grid_data
    return t0 + 0.5 * (gd.node_ptau[gd.subset_node_indices[subset]] + 1.0) * duration


def test_the_guess_is_the_trajectory_at_the_phase_nodes_in_the_phase_units(guessed, trajectory):
    _, phase = guessed
    t = trajectory["t"].values
    assert phase.get_val("t_initial", units="s")[0] == pytest.approx(t[0])
    assert phase.get_val("t_duration", units="s")[0] == pytest.approx(t[-1] - t[0])
    states = _node_times(phase, "state_input", t[0], t[-1] - t[0])
    for name, var in STATES.items():
        want = np.interp(states, t, trajectory[var].values)  # SI: m, m/s, rad, kg are the phase's units
        lower, upper = phase.state_options[name]["lower"], phase.state_options[name]["upper"]
        want = np.clip(want, -np.inf if lower is None else lower, np.inf if upper is None else upper)
        got = phase.get_val(f"states:{name}", units=phase.state_options[name]["units"])[:, 0]
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9, err_msg=name)
    # alpha: rad in the trajectory, deg in the phase
    controls = _node_times(phase, "control_input", t[0], t[-1] - t[0])
    want = np.degrees(np.interp(controls, t, trajectory["alpha"].values))
    got = phase.get_val("controls:alpha", units="deg")[:, 0]
    assert phase.control_options["alpha"]["units"] == "deg"
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    # the fixed start is eclimb's (the f4 mission starts where Dymos' example does)
    assert phase.get_val("states:v", units="m/s")[0, 0] == pytest.approx(135.964)
    assert phase.get_val("states:m", units="kg")[0, 0] == pytest.approx(19030.468)


def _one_blas_thread():
    """SLSQP's small dense BLAS calls: OpenBLAS' threads make them 10-20 times slower on a
    busy machine (2 s against 30-50 s for this solve on 2 loaded cores)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")


def test_the_guess_is_inside_the_phase_bounds(guessed, trajectory):
    """The flight arrives a few mm above the 20 km bound on h; the guess is clipped to it."""
    _, phase = guessed
    assert float(trajectory.h[-1]) > 20000.0
    h = phase.get_val("states:h", units="m")[:, 0]
    assert h.max() == phase.state_options["h"]["upper"] == 20000.0


def test_slsqp_converges_from_the_guess(guessed):
    p, _ = guessed
    with _one_blas_thread():
        p.run_driver()
    assert not p.driver.fail
    assert p.get_val("traj.phase0.timeseries.time")[-1, 0] == pytest.approx(321.0, rel=0.02)


@pytest.mark.parametrize("states, controls, match", [
    ({"h": "altitude"}, {}, r"state 'h' \(from 'altitude'\): 'altitude' is not a variable of the trajectory"),
    ({"x": "h"}, {}, r"state 'x': phase 'traj.phases.phase0' has no such state \(its states: r, h, v, gam, m\)"),
    ({}, {"beta": "alpha"}, r"control 'beta': phase .* has no such control \(its controls: alpha\)"),
    ({"h": "V"}, {}, r"state 'h' \(from 'V'\): the trajectory's units 'm s-1' do not convert to the phase's 'm'"),
])
def test_bad_names_are_refused_in_one_line_and_nothing_is_set(fresh, trajectory, states, controls, match):
    _, phase = fresh
    before = phase.get_val("states:h").copy()
    with pytest.raises(ValueError, match=match) as info:
        eclimb.set_dymos_guess(phase, trajectory, states=states, controls=controls)
    assert "\n" not in str(info.value)
    np.testing.assert_array_equal(phase.get_val("states:h"), before)
    assert phase.get_val("t_duration")[0] != pytest.approx(float(trajectory["t"][-1]))


def test_a_trajectory_without_t_or_a_phase_not_set_up_is_refused(trajectory):
    dm = _dymos()
    with pytest.raises(ValueError, match=r"^trajectory has no 't'"):
        eclimb.set_dymos_guess(None, trajectory.drop_vars("t"), states=STATES)
    from dymos.examples.min_time_climb.min_time_climb_ode import MinTimeClimbODE

    phase = dm.Phase(ode_class=MinTimeClimbODE, transcription=dm.Radau(num_segments=2, order=3))
    with pytest.raises(RuntimeError, match="after problem.setup()"):
        eclimb.set_dymos_guess(phase, trajectory, states=STATES)


def test_a_case_of_fly_batch_is_a_trajectory(workdir, trajectory):
    """One case of fly_batch (t over step, padded with NaN past a shorter case's end)."""
    _dymos()
    mission = eclimb.default_mission("f4")
    batch = eclimb.fly_batch("f4", [mission], settings=FIXED)
    case = batch.isel(case=0)
    padded = case.pad(step=(0, 5))  # NaN rows, as a shorter case of a batch has
    p, phase = min_time_climb(2, 3)
    eclimb.set_dymos_guess(phase, padded, states=STATES, controls=CONTROLS)
    p.final_setup()
    t = trajectory["t"].values
    assert phase.get_val("t_duration", units="s")[0] == pytest.approx(t[-1])
    nodes = _node_times(phase, "state_input", 0.0, t[-1])
    np.testing.assert_allclose(phase.get_val("states:h")[:, 0],
                               np.minimum(np.interp(nodes, t, trajectory["h"].values), 20000.0), rtol=1e-9)


def test_openmdao_units():
    assert openmdao_units("m s-1") == "m/s"
    assert openmdao_units("kg m-3") == "kg/m**3"
    assert openmdao_units("m3") == "m**3"
    assert openmdao_units("m^2 s-2") == "m**2/s**2"
    assert openmdao_units("s-1") == "1/s"
    assert openmdao_units("rad") == "rad"
    assert openmdao_units("1") is None
    assert openmdao_units(None) is None
    assert openmdao_units("m/s") == "m/s"

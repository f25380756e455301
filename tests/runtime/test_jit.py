"""The kernels compiled and as plain Python (runtime/jit.py).

The physics has one implementation, numba-compiled kernels; ``ECLIMB_NO_JIT=1`` runs the
same code in the interpreter. A subprocess evaluates the array API (compiled loops over
the kernels: atmosphere, aerodynamics, propulsion, gravity, forces, the equations of
motion, both α solvers) at a few states of each shipped vehicle without numba, and the
numbers must be those of the compiled code: this catches code that only one of the two
accepts, and a compiler that changes results.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from eclimb.runtime import jit
from eclimb.runtime.eom import rhs_s

#: Run in both modes: ``outputs()`` gives every vehicle's outputs at the same states
#: (as JSON-ready lists); run as a script, it prints them.
_SCRIPT = r"""
import json
import numpy as np
import eclimb
from eclimb.pipeline.energy_state import make_problem, solve_alpha
from eclimb.runtime import jit
from eclimb.runtime.aerodynamics import aerodynamic_coefficients
from eclimb.runtime.alpha import alpha_for_load_factor_s
from eclimb.runtime.atmosphere import AtmosphereTable
from eclimb.runtime.constants import EARTH_RADIUS, EARTH_ROTATION_RATE
from eclimb.runtime.eom import forces
from eclimb.runtime.propulsion import airbreather_max_thrust, rocket_max_thrust


def _atmosphere():
    # made up, on 0-200 km: tabulating US76 would take most of the run
    z = np.linspace(0.0, 200_000.0, 201)
    t = np.maximum(288.15 - 6.5e-3 * z, 216.65) + 1e-3 * np.maximum(z - 50_000.0, 0.0)
    p = 101_325.0 * np.exp(-z / 7_200.0)
    columns = [np.log(p), np.log(p / (287.05 * t)), t, np.sqrt(1.4 * 287.05 * t)]
    for c in columns:
        c.setflags(write=False)
    return eclimb.Atmosphere("made up", AtmosphereTable(0.0, 1_000.0, *columns))


def outputs():
    atm = _atmosphere()
    out = {"jit": jit.JIT_ENABLED}
    for name in eclimb.shipped_vehicles():
        v = eclimb.load_vehicle(name)
        model = v.model
        rng = np.random.default_rng(3)
        n = 12
        h = np.concatenate([rng.uniform(-500.0, 40_000.0, n), [0.0, 155_000.0]])
        mach = np.concatenate([rng.uniform(0.1, 3.0 if name.startswith("f4") else 12.0, n), [0.0, 30.0]])
        a = atm(h)
        V = np.maximum(mach, 0.05) * a.speed_of_sound
        alpha = rng.uniform(model.alpha_min - 0.05, model.alpha_max + 0.05, n + 2)
        m = rng.uniform(*v.mass_range, n + 2)
        pi_a = np.resize([1.0, 0.0, 1.0], n + 2) if v.has_airbreather else np.zeros(n + 2)
        pi_r = np.resize([0.0, 1.0, 0.4], n + 2) if v.has_rocket else np.zeros(n + 2)
        state = np.array([h, V, rng.uniform(-0.5, 0.5, n + 2), m, 0 * h, 0 * h, 0 * h])
        r = {"atmosphere": list(a), "aero": aerodynamic_coefficients(model, mach, alpha),
             "airbreather": airbreather_max_thrust(model, mach, V, h, alpha, a),
             "rocket": rocket_max_thrust(model, a.pressure), "gravity": eclimb.gravity(h),
             "forces": list(forces(model, atm.table, h, V, m, alpha, pi_a, pi_r)),
             "rhs": eclimb.eom_rhs(state, alpha, pi_a, pi_r, vehicle=v, atmosphere=atm,
                                   omega_gamma=0.5 * EARTH_ROTATION_RATE, K=40.0),
             "rhs_flat_time": eclimb.eom_rhs(state, alpha, pi_a, pi_r, vehicle=v, atmosphere=atm, flat_earth=True,
                                             objective="time")}
        load = rng.uniform(-1.0, 4.0, n + 2)
        r["alpha_for_load_factor"] = [
            list(alpha_for_load_factor_s(model, atm.table, h[k], V[k], m[k], pi_a[k], pi_r[k], load[k], EARTH_RADIUS,
                                         False)) for k in range(n + 2)]
        r["solve_alpha"] = solve_alpha(make_problem(v, atmosphere=atm), h, V, m, pi_a, pi_r)
        out[name] = {k: np.asarray(x, dtype=float).tolist() for k, x in r.items()}
    return out


if __name__ == "__main__":
    print(json.dumps(outputs()))
"""


def _plain_python() -> dict:
    env = dict(os.environ, ECLIMB_NO_JIT="1")
    proc = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _compiled() -> dict:
    namespace = {"__name__": "compiled"}
    exec(_SCRIPT, namespace)
    return json.loads(json.dumps(namespace["outputs"]()))


def test_jit_mode_matches_environment():
    flag = os.environ.get("ECLIMB_NO_JIT", "")
    if flag not in ("", "0"):
        assert not jit.JIT_ENABLED
        assert not hasattr(rhs_s, "py_func")
        assert jit.jit(len) is len and jit.kernel(len) is len
    else:
        assert jit.JIT_ENABLED == (importlib.util.find_spec("numba") is not None)
        assert hasattr(rhs_s, "py_func") == jit.JIT_ENABLED


def test_flat_inputs_broadcasts_and_flattens():
    shape, (a, b) = jit.flat_inputs(np.arange(6.0).reshape(2, 3)[:, ::2], 7)
    assert shape == (2, 2)
    np.testing.assert_array_equal(a, [0.0, 2.0, 3.0, 5.0])
    np.testing.assert_array_equal(b, [7.0] * 4)
    assert a.flags.c_contiguous and b.flags.c_contiguous and a.dtype == b.dtype == np.float64


@pytest.mark.skipif(not jit.JIT_ENABLED, reason="the kernels are not compiled here: nothing to compare")
def test_plain_python_equals_compiled():
    py = _plain_python()
    compiled = _compiled()
    assert py.pop("jit") is False and compiled.pop("jit") is True
    assert py.keys() == compiled.keys() and len(py) >= 3
    for name, outputs in compiled.items():
        for what, values in outputs.items():
            np.testing.assert_allclose(py[name][what], values, rtol=1e-13, atol=0.0, err_msg=f"{name} {what}")
        assert np.isfinite(outputs["rhs"]).all(), name

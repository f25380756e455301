"""The energy-state optimum at given energies and masses (paper Eqs. 5, 7, 8, 9; docs/method.md:
Thrust, Energy-state optimum, Constraints).

At a fixed energy E the candidate speeds run from V(h = h_top) to V(h = 0). For each
candidate and each throttle vertex (π_a, π_r) ∈ {(1, 0), (0, 1), (1, 1)} the vehicle has,
the angle of attack comes from Eq. 7 (normal force balance with γ = 0) by a bracketed,
vectorised root find; the objective is P/Φ (fuel) or P (time). The maxima over V come
from a grid search and a bracketed refinement of every local maximum: golden section
inside, bisection onto the edge of the feasible set where a constraint binds. The best
two separated maxima are kept (``branch`` 0 and 1).

Everything here works on whole arrays of points at once: the values at a speed and a
vertex are one compiled loop over the runtime's one-point kernels (:func:`_values_loop`),
and the only Python loops are over iterations of the root finders and over the (at most
three) vertices.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import xarray as xr

from eclimb.runtime.aerodynamics import aero_s, stagnation_heating_s
from eclimb.runtime.alpha import lowest_alpha_root_s, normal_force_terms_s
from eclimb.runtime.atmosphere import Atmosphere, AtmosphereTable, atmosphere_s
from eclimb.runtime.constants import EARTH_RADIUS, G_STANDARD
from eclimb.runtime.earth import gravity, gravity_s
from eclimb.runtime.eom import OBJECTIVES
from eclimb.runtime.jit import flat_inputs, jit
from eclimb.runtime.propulsion import airbreather_s, duct_pressure_s, rocket_s
from eclimb.runtime.vehicle import Vehicle
from eclimb.runtime.vehicle_model import VehicleModel
from eclimb.runtime.schema import BRANCH_VARIABLES, CONSTRAINTS, flag_attrs
from eclimb.runtime.errors import OptionError

__all__ = [
    "BRANCH_VARIABLES",
    "CONSTRAINTS",
    "DEFAULT_SETTINGS",
    "VERTICES",
    "Maxima",
    "Problem",
    "branch_values",
    "check_inputs",
    "energy_state",
    "make_problem",
    "maximise",
    "solve_alpha",
    "speed_range",
    "vertex_values",
]

#: Throttle vertices (π_a, π_r), in the order of their index.
VERTICES = ((1.0, 0.0), (0.0, 1.0), (1.0, 1.0))

_CODE = {name: i for i, name in enumerate(CONSTRAINTS)}

#: Default numerical settings (kept in the table's build configuration).
DEFAULT_SETTINGS = {
    "speed_points": 201,  # grid over V at each energy
    "alpha_scan_step": 0.0873,  # [rad] spacing (at most) of the scan of Eq. 7 that brackets the root
    "alpha_iterations": 30,  # cap on the Illinois iterations of the alpha root find
    "golden_iterations": 26,  # on a two-cell bracket: V to about 1e-8 relative
    "edge_iterations": 22,  # bisection onto a constraint edge inside one cell
    "same_maximum_rtol": 2e-3,  # two refined maxima closer than this in V are one maximum
    "jump_rtol": 2e-7,  # final bracket of a jump energy, relative in E
    "jump_window_points": 41,  # grid over each tracked branch's window of speeds
    "jump_slope_altitude_step": 100.0,  # [m] half-width in altitude of the stencil of a branch slope at a jump
    "energy_block": 64,  # energies per task of a table build
}


class Problem(NamedTuple):
    """What the kernels need: the vehicle's arrays, the atmosphere and the Earth model."""

    model: VehicleModel
    atmosphere: AtmosphereTable
    radius: float
    flat_earth: bool
    omega_gamma: float
    objective: int
    vertices: tuple  # indices into VERTICES that the vehicle has


def make_problem(vehicle: Vehicle, *, objective: str = "fuel", omega_gamma: float = 0.0,
                 flat_earth: bool = False, radius: float = EARTH_RADIUS,
                 atmosphere: Atmosphere | None = None) -> Problem:
    """Check the options and bundle them with the vehicle's arrays.

    Raises
    ------
    ValueError
        For an unknown objective, a non-finite Ω_γ, or Ω_γ ≠ 0 on a flat Earth.
    """
    if objective not in OBJECTIVES:
        raise OptionError(f"objective={objective!r} is not an objective; expected 'fuel' or 'time'")
    if not np.isfinite(omega_gamma):
        raise OptionError(f"omega_gamma={omega_gamma!r} rad/s must be finite")
    if flat_earth and omega_gamma != 0.0:
        raise OptionError(f"omega_gamma={omega_gamma!r} rad/s must be 0 on a flat Earth")
    if not (np.isfinite(radius) and radius > 0):
        raise OptionError(f"radius={radius!r} m must be a positive finite number")
    atm = atmosphere if atmosphere is not None else Atmosphere.us76()
    verts = []
    for i, (pa, pr) in enumerate(VERTICES):
        if pa and not vehicle.has_airbreather:
            continue
        if pr and not vehicle.has_rocket:
            continue
        verts.append(i)
    return Problem(vehicle.model, atm.table, float(radius), bool(flat_earth), float(omega_gamma),
                   OBJECTIVES[objective], tuple(verts))


# --------------------------------------------------------------------------------------
# Geometry of one energy level

def _altitude(pb: Problem, E, V):
    y = E - V * V / (2.0 * G_STANDARD)
    if pb.flat_earth:
        return y
    return y * pb.radius / (pb.radius - y)


def _potential(pb: Problem, h):
    return h if pb.flat_earth else h * pb.radius / (pb.radius + h)


def speed_range(pb: Problem, E):
    """Candidate speeds at energy E: (V at h_top, V at h = 0, whether h_top is the ceiling).

    h_top is the vehicle's altitude limit where E reaches above it, else the altitude of
    V = 0 (then the lower speed is a small positive number, since Eq. 7 divides by V).
    """
    E = np.asarray(E, dtype=np.float64)
    v_hi = np.sqrt(2.0 * G_STANDARD * np.maximum(E, 0.0))
    above = E > _potential(pb, pb.model.altitude_max)
    kin = np.maximum(E - _potential(pb, pb.model.altitude_max), 0.0)
    v_lo = np.where(above, np.sqrt(2.0 * G_STANDARD * kin), 1e-3 * v_hi)
    return v_lo, v_hi, above


# --------------------------------------------------------------------------------------
# Eq. 7 and the values at one vertex

def _normal_force_needed(pb: Problem, h, V, m, g):
    if pb.flat_earth:
        return m * g
    return m * (g - V * V / (pb.radius + h) - 2.0 * pb.omega_gamma * V)


def _gravity(pb: Problem, h):
    return gravity(h, radius=pb.radius, flat_earth=pb.flat_earth)


#: Width of the final bracket of the α root of the energy-state solve. [rad]
ALPHA_ROOT_TOLERANCE = 1e-9


def solve_alpha(pb: Problem, h, V, m, pi_a, pi_r, *, scan_step: float = 0.0873, iterations: int = 30,
                load_factor=None):
    """Angle of attack from Eq. 7: ``T_γ(α) + L(α) = m (g − V²/(R+h) − 2 Ω_γ V)``.

    With ``load_factor`` n instead: ``T_γ(α) + L(α) = n m g`` (a commanded load factor,
    as on the arcs of a transition).

    Parameters
    ----------
    pb : Problem
    h, V, m : array_like
        Altitude [m], speed [m s-1], mass [kg] (broadcast together).
    pi_a, pi_r : array_like
        Throttles. [1]
    scan_step : float
        Largest spacing of the coarse scan over [α_min, α_max] that brackets the lowest
        root (at least the two limits and their midpoint are scanned). [rad]
    iterations : int
        Cap on the Illinois (modified regula falsi) iterations.
    load_factor : array_like, optional
        Commanded load factor n; default: the force balance of Eq. 7. [1]

    Returns
    -------
    alpha : ndarray
        The lowest α in [α_min, α_max] that balances the normal forces; NaN where none. [rad]

    Notes
    -----
    One compiled loop over :func:`~eclimb.runtime.alpha.lowest_alpha_root_s`, the
    runtime's own normal-force residual: a scan brackets the lowest crossing from below,
    Illinois iterations refine it to 1e-9 rad. The air-breather's thrust is affine in α
    in both engine models (capture area ∝ 1 + k_α α, or independent of α), so it is
    evaluated at the two α limits once and interpolated; the aerodynamics are evaluated
    at every iterate.
    """
    h, V, m, pi_a, pi_r = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (h, V, m, pi_a, pi_r)))
    if load_factor is None:
        need = _normal_force_needed(pb, h, V, m, _gravity(pb, h))
    else:
        need = np.asarray(load_factor, dtype=np.float64) * m * _gravity(pb, h)
    need = np.broadcast_to(need, h.shape)
    flat = [np.ascontiguousarray(x, dtype=np.float64).ravel() for x in (h, V, m, pi_a, pi_r, need)]
    out = np.empty(flat[0].shape[0])
    _alpha_loop(pb.model, pb.atmosphere, *flat, float(scan_step), int(iterations), out)
    return out.reshape(h.shape)


@jit
def _alpha_loop(model, atm_table, h, V, m, pi_a, pi_r, need, scan_step, iterations, out):
    for k in range(h.shape[0]):
        mach, q_s, t_a0, t_a1, t_r = normal_force_terms_s(model, atm_table, h[k], V[k], pi_a[k], pi_r[k])
        out[k] = lowest_alpha_root_s(model, mach, q_s, t_a0, t_a1, t_r, need[k], scan_step, iterations,
                                     ALPHA_ROOT_TOLERANCE)


class VertexValues(NamedTuple):
    """Values at a speed and a throttle vertex (arrays of the broadcast shape)."""

    h: np.ndarray  #: [m]
    alpha: np.ndarray  #: [rad], NaN where Eq. 7 has no solution
    mach: np.ndarray  #: [1]
    q: np.ndarray  #: [Pa]
    T_V: np.ndarray  #: thrust along the velocity [N]
    D: np.ndarray  #: drag [N]
    P: np.ndarray  #: specific excess power dE/dt [m s-1]
    beta_a: np.ndarray  #: [kg s-1]
    beta_r: np.ndarray  #: [kg s-1]
    code: np.ndarray  #: 0 feasible, else the CONSTRAINTS code that is violated


_GROUND, _ALTITUDE_MAX, _MACH_MAX, _Q_MAX, _HEATING, _AB_MACH_MAX, _Q_MIN, _DUCT, _ALPHA_LIMIT, _NO_POWER = (
    _CODE[name] for name in ("ground", "altitude_max", "mach_max", "q_max", "heating", "airbreather_mach_max",
                             "q_min", "duct", "alpha_limit", "no_excess_power"))


@jit
def _values_loop(model, atm_table, E, V, m, pi_a, pi_r, radius, flat_earth, omega_gamma, scan_step, iterations,
                 out, code):
    """:func:`_values` at every point: ``out`` (9, N) receives h, α, M, q, T_V, D, P, β_a, β_r
    (the fields of :class:`VertexValues`), ``code`` (N,) the first constraint violated."""
    for k in range(E.shape[0]):
        Ek, Vk, mk, pa, pr = E[k], V[k], m[k], pi_a[k], pi_r[k]
        y = Ek - Vk * Vk / (2.0 * G_STANDARD)  # Eq. 2, as _altitude
        h = y if flat_earth else y * radius / (radius - y)
        g = gravity_s(h, radius, flat_earth)
        need = mk * g if flat_earth else mk * (g - Vk * Vk / (radius + h) - 2.0 * omega_gamma * Vk)  # Eq. 7
        mach, q_s, t_a0, t_a1, t_r0 = normal_force_terms_s(model, atm_table, h, Vk, pa, pr)
        alpha = lowest_alpha_root_s(model, mach, q_s, t_a0, t_a1, t_r0, need, scan_step, iterations,
                                    ALPHA_ROOT_TOLERANCE)
        temperature, pressure, density, sound = atmosphere_s(atm_table, h)
        mach = Vk / sound
        q = 0.5 * density * Vk * Vk
        a = 0.0 if math.isnan(alpha) else alpha
        cd = aero_s(model, mach, a)[1]
        D = q * model.area * cd
        t_a, b_a = airbreather_s(model, mach, Vk, h, a, temperature, pressure, density, sound)
        t_r, b_r = rocket_s(model, pressure)
        T_V = model.thrust_vector_factor * (pa * t_a * math.cos(a + model.ab_offset)
                                            + pr * t_r * math.cos(a + model.rk_offset))
        P = Vk * (T_V - D) / (mk * G_STANDARD)
        breathing = pa > 0.0
        c = 0
        if h < -1e-9 * max(Ek, 1.0):
            c = _GROUND
        elif h > model.altitude_max * (1 + 1e-12) + 1e-9:
            c = _ALTITUDE_MAX
        elif mach > model.mach_max:
            c = _MACH_MAX
        elif q > model.q_max:
            c = _Q_MAX
        elif stagnation_heating_s(model, density, Vk) > model.heat_limit:
            c = _HEATING
        elif breathing and mach > model.ab_mach_max:
            c = _AB_MACH_MAX
        elif breathing and mach >= model.q_min_mach and q < model.q_min:
            c = _Q_MIN
        elif breathing and duct_pressure_s(model, mach, pressure) > model.duct_limit:
            c = _DUCT
        elif math.isnan(alpha):
            c = _ALPHA_LIMIT
        elif not P > 0.0:
            c = _NO_POWER
        out[0, k], out[1, k], out[2, k], out[3, k], out[4, k] = h, alpha, mach, q, T_V
        out[5, k], out[6, k], out[7, k], out[8, k] = D, P, pa * b_a, pr * b_r
        code[k] = c


def _values(pb: Problem, E, V, m, pi_a, pi_r, settings) -> VertexValues:
    """h, α (Eq. 7), M, q, forces, P and flows at energies E, speeds V, masses m and
    throttles (π_a, π_r) (broadcast together), with the first constraint each violates:
    one compiled loop (:func:`_values_loop`)."""
    shape, flat = flat_inputs(E, V, m, pi_a, pi_r)
    n = flat[0].shape[0]
    out = np.empty((9, n))
    code = np.empty(n, dtype=np.int8)
    _values_loop(pb.model, pb.atmosphere, *flat, pb.radius, pb.flat_earth, pb.omega_gamma,
                 float(settings["alpha_scan_step"]), int(settings["alpha_iterations"]), out, code)
    return VertexValues(*out.reshape((9,) + shape), code.reshape(shape))


def _weights(model: VehicleModel, K):
    return 1.0 + K / model.ab_density, 1.0 + K / model.rk_density


def _phi(pb: Problem, vals: VertexValues, K):
    """Cost rate Φ = β_a (1 + K/ρ_a) + β_r (1 + K/ρ_r) (fuel), or 1 (time). [kg s-1 or 1]"""
    if pb.objective == OBJECTIVES["time"]:
        return np.ones_like(vals.P)
    w_a, w_r = _weights(pb.model, K)
    return vals.beta_a * w_a + vals.beta_r * w_r


def _objective(pb: Problem, vals: VertexValues, K):
    """J = P/Φ (fuel) or P (time); −inf where infeasible."""
    if pb.objective == OBJECTIVES["time"]:
        J = vals.P
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            J = vals.P / _phi(pb, vals, K)
    return np.where(vals.code == 0, J, -np.inf)


def vertex_values(vehicle: Vehicle, E, V, m, K=0.0, *, objective: str = "fuel", omega_gamma: float = 0.0,
                  flat_earth: bool = False, atmosphere: Atmosphere | None = None) -> xr.Dataset:
    """P, Φ and P/Φ at given speeds for every throttle vertex (the map behind Fig. 5).

    Parameters
    ----------
    vehicle : Vehicle
    E, V, m, K : array_like
        Energy height [m], speed [m s-1], mass [kg], fuel-volume weight [kg m-3]; broadcast.
    objective, omega_gamma, flat_earth, atmosphere
        As for :func:`energy_state`.

    Returns
    -------
    xarray.Dataset
        Over a ``vertex`` dimension and the broadcast shape (dims ``dim_0``…):
        ``h``, ``alpha``, ``mach``, ``q``, ``T_V``, ``D``, ``P``, ``Phi``, ``objective_value``
        (P/Φ or P; NaN where infeasible) and ``constraint`` (the violated constraint's code).
    """
    pb = make_problem(vehicle, objective=objective, omega_gamma=omega_gamma, flat_earth=flat_earth,
                      atmosphere=atmosphere)
    E, V, m, K = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (E, V, m, K)))
    check_inputs(vehicle, E, m, K)
    out = []
    for iv in pb.vertices:
        pa, pr = VERTICES[iv]
        vals = _values(pb, E, V, m, pa, pr, DEFAULT_SETTINGS)
        J = _objective(pb, vals, K)
        out.append((vals, J, _phi(pb, vals, K)))
    dims = ("vertex",) + tuple(f"dim_{i}" for i in range(E.ndim))
    data = {name: (dims, np.stack([getattr(v, name) for v, _, _ in out]))
            for name in ("h", "alpha", "mach", "q", "T_V", "D", "P")}
    data["Phi"] = (dims, np.stack([p for _, _, p in out]))
    data["objective_value"] = (dims, np.stack([np.where(np.isfinite(J), J, np.nan) for _, J, _ in out]))
    data["constraint"] = (dims, np.stack([v.code for v, _, _ in out]))
    ds = xr.Dataset(data, coords={"vertex": list(pb.vertices),
                                  "pi_a": ("vertex", [VERTICES[i][0] for i in pb.vertices]),
                                  "pi_r": ("vertex", [VERTICES[i][1] for i in pb.vertices])})
    return ds


# --------------------------------------------------------------------------------------
# Maximisation over V

class Maxima(NamedTuple):
    """The best two separated maxima at each point (arrays with a trailing axis of 2)."""

    V: np.ndarray  #: [m s-1], NaN where absent
    J: np.ndarray  #: objective value, −inf where absent
    vertex: np.ndarray  #: index into VERTICES, −1 where absent
    constraint: np.ndarray  #: CONSTRAINTS code of the edge the maximum sits on (0 interior)


def _distinct(*columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of equal 1-D ``columns`` that differ in some column: indices of one row of
    each, and for every row the position of its own among them (NaN equals nothing)."""
    order = np.lexsort(columns[::-1])
    new = np.ones(order.size, dtype=bool)
    for c in columns:
        sc = c[order]
        new[1:] &= sc[1:] == sc[:-1]
    new[1:] = ~new[1:]
    inverse = np.empty(order.size, dtype=np.intp)
    inverse[order] = np.cumsum(new) - 1
    return order[new], inverse


def _eval_J(pb, E, V, m, K, vertex, settings):
    """The objective (and the constraint code) at speeds V on the given vertices.

    The points of a golden section or an edge bisection come once per K (the rows of
    :func:`maximise` are (point, K)), mostly at the same speeds: the physics, which does
    not depend on K, is evaluated once per distinct (E, V, m, vertex). With a single K
    there are no repeats to find (the F-4's build): the points go straight through."""
    E, V, m, vertex = np.broadcast_arrays(E, V, m, vertex)
    K = np.asarray(K)
    if K.size < 2 or K.min() == K.max():
        first, inverse = slice(None), slice(None)
    else:
        first, inverse = _distinct(E, V, m, vertex)
    pa = np.asarray(VERTICES, dtype=np.float64)[vertex[first], 0]
    pr = np.asarray(VERTICES, dtype=np.float64)[vertex[first], 1]
    vals = VertexValues(*(x[inverse] for x in _values(pb, E[first], V[first], m[first], pa, pr, settings)))
    return _objective(pb, vals, K), vals.code


def _edge(pb, E, m, K, vertex, v_in, v_out, settings):
    """Bisect between a feasible speed and an infeasible one onto the feasible edge."""
    a, b = v_in.copy(), v_out.copy()
    for _ in range(settings["edge_iterations"]):
        c = 0.5 * (a + b)
        J, _ = _eval_J(pb, E, c, m, K, vertex, settings)
        ok = np.isfinite(J)
        a = np.where(ok, c, a)
        b = np.where(ok, b, c)
    _, code_out = _eval_J(pb, E, b, m, K, vertex, settings)
    return a, code_out


def _golden(pb, E, m, K, vertex, a, b, settings):
    """Golden-section maximisation of J on [a, b] (J −inf where infeasible)."""
    r = 0.5 * (np.sqrt(5.0) - 1.0)
    c = b - r * (b - a)
    d = a + r * (b - a)
    fc, _ = _eval_J(pb, E, c, m, K, vertex, settings)
    fd, _ = _eval_J(pb, E, d, m, K, vertex, settings)
    for _ in range(settings["golden_iterations"]):
        keep_left = fc >= fd  # the maximum is in [a, d]
        b = np.where(keep_left, d, b)
        a = np.where(keep_left, a, c)
        c_new = np.where(keep_left, b - r * (b - a), d)
        d_new = np.where(keep_left, c, a + r * (b - a))
        f_new, _ = _eval_J(pb, E, np.where(keep_left, c_new, d_new), m, K, vertex, settings)
        fc, fd = np.where(keep_left, f_new, fd), np.where(keep_left, fc, f_new)
        c, d = c_new, d_new
    take_c = fc >= fd
    return np.where(take_c, c, d), np.where(take_c, fc, fd)


def maximise(pb: Problem, E, m, K, v_lo, v_hi, settings=None, n_grid: int | None = None,
             window: bool = False) -> Maxima:
    """Best two separated local maxima of the objective over V ∈ [v_lo, v_hi].

    Parameters
    ----------
    pb : Problem
    E, m : ndarray, shape (N,)
        Energy [m] and mass [kg] of each point.
    K : ndarray, shape (N,) or (N, nK)
        Fuel-volume weight(s) [kg m-3] of each point; with several, the speed grid is
        solved once and shared by them.
    v_lo, v_hi : ndarray, shape (N,)
        Speed interval searched at each point. [m s-1]
    settings : dict, optional
        Numerical settings (:data:`DEFAULT_SETTINGS`).
    n_grid : int, optional
        Grid points over V (default ``settings["speed_points"]``).
    window : bool, optional
        The interval is a window inside the speed range (tracking one branch): a maximum
        on an end of the window that is not an end of the range is not a maximum.

    Returns
    -------
    Maxima
        Arrays of shape (N, 2), or (N·nK, 2) with rows ordered point-major for 2-D K: the
        global maximum first, then the second-best maximum that is separated from it
        (more than ``same_maximum_rtol`` apart in V).
    """
    s = dict(DEFAULT_SETTINGS if settings is None else settings)
    n = int(s["speed_points"] if n_grid is None else n_grid)
    K = np.asarray(K, dtype=np.float64)
    K2 = K[:, None] if K.ndim == 1 else K
    nK = K2.shape[1]
    frac = np.linspace(0.0, 1.0, n)
    Vg0 = v_lo[:, None] + (v_hi - v_lo)[:, None] * frac[None, :]
    # The grid stage (Eq. 7 at every speed and vertex) does not depend on K: solve it once
    # per point and evaluate the objective for every K; from here on, one row per (point, K).
    grid_J = []
    for iv in pb.vertices:
        vals = _values(pb, E[:, None], Vg0, m[:, None], VERTICES[iv][0], VERTICES[iv][1], s)
        expand = vals._replace(P=vals.P[:, None], beta_a=vals.beta_a[:, None], beta_r=vals.beta_r[:, None],
                               code=vals.code[:, None])
        J = np.broadcast_to(_objective(pb, expand, K2[:, :, None]), (E.shape[0], nK, n))
        grid_J.append(J.reshape(-1, n))
    E = np.repeat(E, nK)
    m = np.repeat(m, nK)
    K = K2.ravel()
    Vg = np.repeat(Vg0, nK, axis=0)
    N = E.shape[0]
    cand_p, cand_v, cand_lo, cand_hi, cand_lo_in, cand_hi_in, cand_i = [], [], [], [], [], [], []
    for iv, J in zip(pb.vertices, grid_J):
        pad = np.full((N, 1), -np.inf)
        left = np.concatenate([pad, J[:, :-1]], axis=1)
        right = np.concatenate([J[:, 1:], pad], axis=1)
        peak = np.isfinite(J) & (J >= left) & (J > right)
        # plateaus: J == right counts once, at the right end of the run (J > right there)
        p, i = np.nonzero(peak)
        il = np.maximum(i - 1, 0)
        ir = np.minimum(i + 1, n - 1)
        cand_p.append(p)
        cand_v.append(np.full(p.shape, iv))
        cand_lo.append(Vg[p, il])
        cand_hi.append(Vg[p, ir])
        cand_lo_in.append((i > 0) & np.isfinite(J[p, il]))
        cand_hi_in.append((i < n - 1) & np.isfinite(J[p, ir]))
        cand_i.append(Vg[p, i])
    p = np.concatenate(cand_p)
    vert = np.concatenate(cand_v)
    lo = np.concatenate(cand_lo)
    hi = np.concatenate(cand_hi)
    lo_in = np.concatenate(cand_lo_in)
    hi_in = np.concatenate(cand_hi_in)
    v_peak = np.concatenate(cand_i)
    Ep, mp, Kp = E[p], m[p], K[p]
    # Edges: where the neighbour is infeasible, bisect onto the feasible edge.
    code_lo = np.zeros(p.shape, dtype=np.int8)
    code_hi = np.zeros(p.shape, dtype=np.int8)
    at_lo_end = ~lo_in & (lo == v_peak)  # the peak is the first grid point: the range end is the edge
    at_hi_end = ~hi_in & (hi == v_peak)
    need = ~lo_in & ~at_lo_end
    if need.any():
        e, c = _edge(pb, Ep[need], mp[need], Kp[need], vert[need], v_peak[need], lo[need], s)
        lo[need] = e
        code_lo[need] = c
    need = ~hi_in & ~at_hi_end
    if need.any():
        e, c = _edge(pb, Ep[need], mp[need], Kp[need], vert[need], v_peak[need], hi[need], s)
        hi[need] = e
        code_hi[need] = c
    # range ends: the ceiling (or V -> 0) at the low-speed end, the ground at the high-speed end
    r_lo, r_hi, ceiling = speed_range(pb, Ep)
    code_lo[at_lo_end] = np.where(ceiling[at_lo_end], _CODE["altitude_max"], _CODE["alpha_limit"])
    code_hi[at_hi_end] = _CODE["ground"]
    if window:  # an end of the window inside the range: no maximum there
        code_lo[at_lo_end & (lo > r_lo * (1 + 1e-12))] = -1
        code_hi[at_hi_end & (hi < r_hi * (1 - 1e-12))] = -1
    edge_lo = ~lo_in
    edge_hi = ~hi_in
    v_in, j_in = _golden(pb, Ep, mp, Kp, vert, lo, hi, s)
    v_best, j_best, code = v_in, j_in, np.zeros(p.shape, dtype=np.int8)
    for is_edge, v_e, c_e in ((edge_lo, lo, code_lo), (edge_hi, hi, code_hi)):
        if is_edge.any():
            j_e = np.full(p.shape, -np.inf)
            j_e[is_edge], _ = _eval_J(pb, Ep[is_edge], v_e[is_edge], mp[is_edge], Kp[is_edge], vert[is_edge], s)
            # the edge wins unless the interior maximum is clearly better
            better = is_edge & (j_e >= j_best - 1e-9 * np.abs(j_best))
            v_best = np.where(better, v_e, v_best)
            j_best = np.where(better, j_e, j_best)
            code = np.where(better, c_e, code)
    j_best = np.where(code < 0, -np.inf, j_best)
    return _select(pb, E, m, K, p, vert, v_best, j_best, code, s)


def _select(pb, E, m, K, p, vert, V, J, code, s) -> Maxima:
    """Keep maxima of the envelope over vertices; merge duplicates; take the best two."""
    N = E.shape[0]
    ok = np.isfinite(J)
    # A vertex's maximum is a maximum of the envelope only if no other vertex beats it there.
    for iv in pb.vertices:
        other = vert != iv
        if not (other & ok).any():
            continue
        idx = np.flatnonzero(other & ok)
        Jo, _ = _eval_J(pb, E[p[idx]], V[idx], m[p[idx]], K[p[idx]], np.full(idx.shape, iv), s)
        beaten = Jo > J[idx] * (1.0 + 1e-9) + 1e-300
        ok[idx[beaten]] = False
    p, vert, V, J, code = p[ok], vert[ok], V[ok], J[ok], code[ok]
    order = np.lexsort((-J, p))
    p, vert, V, J, code = p[order], vert[order], V[order], J[order], code[order]
    out_V = np.full((N, 2), np.nan)
    out_J = np.full((N, 2), -np.inf)
    out_vert = np.full((N, 2), -1, dtype=np.int8)
    out_code = np.zeros((N, 2), dtype=np.int8)
    if p.size == 0:
        return Maxima(out_V, out_J, out_vert, out_code)
    first = np.r_[True, p[1:] != p[:-1]]
    start = np.flatnonzero(first)
    group_start = np.repeat(start, np.diff(np.r_[start, p.size]))
    best = group_start
    out_V[p[first], 0] = V[first]
    out_J[p[first], 0] = J[first]
    out_vert[p[first], 0] = vert[first]
    out_code[p[first], 0] = code[first]
    separated = np.abs(V - V[best]) > s["same_maximum_rtol"] * V[best]
    second = separated & ~first
    # the first separated candidate of each group (candidates are sorted by J within the group)
    cand = np.flatnonzero(second)
    if cand.size:
        gp = p[cand]
        firsts = np.r_[True, gp[1:] != gp[:-1]]
        cand = cand[firsts]
        out_V[p[cand], 1] = V[cand]
        out_J[p[cand], 1] = J[cand]
        out_vert[p[cand], 1] = vert[cand]
        out_code[p[cand], 1] = code[cand]
    return Maxima(out_V, out_J, out_vert, out_code)


def branch_values(pb: Problem, E, m, K, mx: Maxima, settings) -> dict[str, np.ndarray]:
    """Every branch variable at the maxima ``mx`` (shape (N, 2)), NaN where absent."""
    valid = mx.vertex >= 0
    vert = np.where(valid, mx.vertex, pb.vertices[0])
    v_lo, v_hi, _ = speed_range(pb, E)
    Vs = np.where(valid, mx.V, 0.5 * (v_lo + v_hi)[:, None])  # any feasible-looking speed; masked below
    pa = np.asarray(VERTICES)[vert, 0]
    pr = np.asarray(VERTICES)[vert, 1]
    vals = _values(pb, E[:, None], Vs, m[:, None], pa, pr, settings)
    phi = _phi(pb, vals, K[:, None])
    out = {"V": mx.V, "h": vals.h, "mach": vals.mach, "alpha": vals.alpha, "pi_a": pa, "pi_r": pr,
           "T_V": vals.T_V, "D": vals.D, "P": vals.P, "Phi": phi, "P_over_Phi": vals.P / phi, "q": vals.q,
           "fuel_flow": vals.beta_a + vals.beta_r}
    nan = np.nan
    out = {k: np.where(valid, np.asarray(v, dtype=np.float64), nan) for k, v in out.items()}
    out["constraint"] = np.where(valid, mx.constraint, 0).astype(np.int8)
    out["valid"] = valid
    return out


def variable_attrs(name: str, units: str, long_name: str) -> dict:
    attrs = {"units": units, "long_name": long_name}
    if name == "constraint":
        attrs.update(flag_attrs(CONSTRAINTS))
        del attrs["units"]
    if name == "valid":
        del attrs["units"]
    return attrs


def energy_state(vehicle: Vehicle, E, m, K=0.0, objective: str = "fuel", omega_gamma: float = 0.0,
                 flat_earth: bool = False, *, atmosphere: Atmosphere | None = None,
                 settings: dict | None = None) -> xr.Dataset:
    """The energy-state optimum (Eq. 8) at energies ``E`` and masses ``m``.

    Parameters
    ----------
    vehicle : Vehicle, str or path
        A vehicle, a shipped vehicle's name or a vehicle file.
    E : array_like
        Energy height (Eq. 2). [m]
    m : array_like
        Vehicle mass, within the vehicle's mass range. [kg]
    K : array_like, optional
        Fuel-volume weight of the cost (Eq. 3), ≥ 0. [kg m-3]
    objective : {"fuel", "time"}
        Maximise P/Φ with Φ = β_a (1 + K/ρ_a) + β_r (1 + K/ρ_r), or P (Φ = 1).
    omega_gamma : float
        Coriolis term Ω_γ of Eq. 7. [rad s-1]
    flat_earth : bool
        R → ∞, g = g_s (validation problems).
    atmosphere : Atmosphere, optional
        Default US 1976.
    settings : dict, optional
        Numerical settings: changes to :data:`DEFAULT_SETTINGS` (an unknown key is an error).

    Returns
    -------
    xarray.Dataset
        Dimension ``branch`` (0: the global maximum over V; 1: the second-best separated
        local maximum) and the broadcast dims of the inputs (their own dims if they are
        DataArrays, else ``dim_0``…), holding the :data:`BRANCH_VARIABLES`. Where a
        branch does not exist (no feasible speed, or a single maximum) ``valid`` is False
        and the values are NaN.

    Raises
    ------
    ValueError
        For E ≤ 0, a mass outside the vehicle's range, K < 0 or bad options (an unknown
        settings key).
    TypeError
        For a ``vehicle`` or ``settings`` of the wrong kind.
    """
    import os

    from eclimb.runtime.vehicle import load_vehicle

    if isinstance(vehicle, (str, os.PathLike)):  # a shipped name or a file, as build_table takes
        vehicle = load_vehicle(vehicle)
    elif not isinstance(vehicle, Vehicle):
        raise TypeError(f"vehicle={vehicle!r:.80}: expected a Vehicle (eclimb.load_vehicle), a vehicle file's path "
                        f"or a shipped vehicle's name (got {type(vehicle).__name__})")
    if settings is not None and not isinstance(settings, dict):
        raise TypeError(f"settings={settings!r:.80}: expected a dict of some of {sorted(DEFAULT_SETTINGS)} "
                        f"(got {type(settings).__name__})")
    unknown = sorted(set(settings or ()) - set(DEFAULT_SETTINGS))
    if unknown:
        raise OptionError(f"settings: unknown keys {unknown}; expected some of {sorted(DEFAULT_SETTINGS)}")
    settings = {**DEFAULT_SETTINGS, **(settings or {})}
    pb = make_problem(vehicle, objective=objective, omega_gamma=omega_gamma, flat_earth=flat_earth,
                      atmosphere=atmosphere)
    if any(isinstance(x, xr.DataArray) for x in (E, m, K)):
        Ea, ma, Ka = xr.broadcast(*(x if isinstance(x, xr.DataArray) else xr.DataArray(x) for x in (E, m, K)))
        dims, coords = Ea.dims, Ea.coords
        E, m, K = (np.asarray(x.values, dtype=np.float64) for x in (Ea, ma, Ka))
    else:
        E, m, K = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (E, m, K)))
        dims, coords = tuple(f"dim_{i}" for i in range(E.ndim)), {}
    check_inputs(vehicle, E, m, K)
    shape = E.shape
    Ef, mf, Kf = (np.ascontiguousarray(x).ravel() for x in (E, m, K))
    v_lo, v_hi, _ = speed_range(pb, Ef)
    mx = maximise(pb, Ef, mf, Kf, v_lo, v_hi, settings)
    vals = branch_values(pb, Ef, mf, Kf, mx, settings)
    data = {}
    for name, (units, long_name) in BRANCH_VARIABLES.items():
        arr = np.moveaxis(vals[name].reshape(shape + (2,)), -1, 0)
        data[name] = (("branch",) + tuple(dims), arr, variable_attrs(name, units, long_name))
    ds = xr.Dataset(data, coords=dict(coords))
    ds = ds.assign_coords(branch=("branch", np.array([0, 1]), {"long_name": "0: global maximum, 1: second maximum"}))
    if "energy" not in ds.coords and "energy" not in ds.dims:  # the energy of each point (E broadcast)
        ds = ds.assign_coords(energy=(tuple(dims), E, {"units": "m", "long_name": "energy height E = h R/(R+h) + "
                                                                                 "V^2/(2 g_s)"}))
    ds.attrs.update(vehicle=vehicle.name, vehicle_sha256=vehicle.sha256, objective=objective,
                    omega_gamma=float(omega_gamma), flat_earth=int(bool(flat_earth)))
    return ds


def check_inputs(vehicle: Vehicle, E, m, K) -> None:
    """Refuse E ≤ 0, a mass outside the vehicle's range and K < 0, naming the value."""
    if not np.all(np.isfinite(E)) or np.any(E <= 0.0):
        bad = float(E[~(np.isfinite(E) & (E > 0.0))].ravel()[0])
        raise OptionError(f"E={bad!r} m: energies must be finite and > 0")
    lo, hi = vehicle.mass_range
    bad = ~(np.isfinite(m) & (m >= lo) & (m <= hi))
    if bad.any():
        raise OptionError(f"m={float(m[bad].ravel()[0])!r} kg is outside the mass range of vehicle "
                          f"{vehicle.name!r}: expected {lo:g} to {hi:g} kg")
    bad = ~(np.isfinite(K) & (K >= 0.0))
    if bad.any():
        raise OptionError(f"K={float(K[bad].ravel()[0])!r} kg/m3 must be a finite number >= 0")

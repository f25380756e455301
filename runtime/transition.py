"""The transition speed V̄ of matched boundary layers (paper Eqs. 17–20; docs/method.md: Jumps, Transitions).

An instantaneous energy-state jump from branch 1 (speed V1, path angle γ1) to branch 2
(V2, γ2) at the energy Ē is replaced by two constant-energy arcs: load factor n1 from
branch 1 to the crossing speed V̄, then n2 on to branch 2. On such an arc the thrust
balances the drag, so ``dV/dt = −g sin γ`` and

    dγ/dV = −[(g/V)(n − cos γ) + (V/R') cos γ + 2 Ω_γ] / (g sin γ).

With small angles (sin γ ≈ γ, n − cos γ ≈ n − 1) this integrates to Eq. 17 (arc 1) and
Eq. 18 (arc 2); adding the two eliminates γ̄ and gives the corrected Eq. 19:

    V̄ = [exp((V2² − V1²)/(2 R' g)) · exp(2 Ω_γ (V2 − V1)/g) · exp((γ2² − γ1²)/2)
         · V2^k2 / V1^k1]^(1/(k2 − k1)),   k_i = n_i − 1,

which for R' → ∞, Ω_γ = 0 and γ1 = γ2 = 0 is Eq. 20. Keeping cos γ exact instead, the
equation is linear in c = cos γ: ``dc/dV + c (1/V − V/(g R')) = n/V + 2 Ω_γ/g``, whose
integrating factor ``μ = V exp(−V²/(2 g R'))`` gives V̄ in closed form through erf⁻¹
(``method="exact"``). The two differ where the crossing angle γ̄ is not small.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .constants import G_STANDARD
from .errors import OptionError

__all__ = ["TransitionSpeed", "transition_speed", "crossing_angle"]


class TransitionSpeed(NamedTuple):
    """Eq. 19 and its exact-cos γ variant, side by side. [m s-1]"""

    eq19: np.ndarray
    exact: np.ndarray


def _check(V1, V2, n1, n2, gamma1, gamma2, omega_gamma, radius, g):
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (V1, V2, n1, n2, gamma1, gamma2)))
    V1, V2, n1, n2, gamma1, gamma2 = arrays
    for name, x in (("V1", V1), ("V2", V2), ("n1", n1), ("n2", n2), ("gamma1", gamma1), ("gamma2", gamma2)):
        if not np.all(np.isfinite(x)):
            raise OptionError(f"{name}={float(x[~np.isfinite(x)].ravel()[0])!r}: expected a finite number")
    for name, x in (("V1", V1), ("V2", V2)):
        if np.any(x <= 0.0):
            raise OptionError(f"{name}={float(x[x <= 0].ravel()[0])!r} m/s: speeds must be > 0")
    same = n1 == n2
    if np.any(same):
        raise OptionError(f"n1 = n2 = {float(n1[same].ravel()[0])!r}: the two arcs need different load factors")
    dive = (n1 < 1.0) & (1.0 < n2) & (V1 < V2)
    climb = (n1 > 1.0) & (1.0 > n2) & (V1 > V2)
    bad = ~(dive | climb)
    if np.any(bad):
        i = np.flatnonzero(bad.ravel())[0]
        raise OptionError(
            f"n1={n1.ravel()[i]!r}, n2={n2.ravel()[i]!r} with V1={V1.ravel()[i]!r}, V2={V2.ravel()[i]!r} m/s is "
            "neither a dive (n1 < 1 < n2 with V1 < V2) nor a climb (n1 > 1 > n2 with V1 > V2)")
    if not np.isfinite(omega_gamma):
        raise OptionError(f"omega_gamma={omega_gamma!r} rad/s: expected a finite number")
    if radius is not None and not (np.all(np.isfinite(radius)) and np.all(np.asarray(radius) > 0)):
        raise OptionError(f"radius={radius!r} m: expected a positive number (R + h at the transition), or None")
    if not (np.all(np.isfinite(g)) and np.all(np.asarray(g) > 0)):
        raise OptionError(f"g={g!r} m/s2: expected a positive number")
    return V1, V2, n1, n2, gamma1, gamma2


def _eq19(V1, V2, n1, n2, gamma1, gamma2, omega_gamma, radius, g):
    k1, k2 = n1 - 1.0, n2 - 1.0
    log = k2 * np.log(V2) - k1 * np.log(V1) + 0.5 * (gamma2**2 - gamma1**2) + 2.0 * omega_gamma * (V2 - V1) / g
    if radius is not None:
        log = log + (V2**2 - V1**2) / (2.0 * radius * g)
    return np.exp(log / (k2 - k1))


def _exact(V1, V2, n1, n2, gamma1, gamma2, omega_gamma, radius, g):
    c1, c2 = np.cos(gamma1), np.cos(gamma2)
    if radius is None:
        # c V − n V − (Ω/g) V² is constant on an arc
        rhs = (c2 - n2) * V2 - (c1 - n1) * V1 - omega_gamma / g * (V2**2 - V1**2)
        return rhs / (n1 - n2)
    # imported here: scipy.special costs a quarter of a second of every start-up, and
    # only this case (method="exact" with a finite radius) needs it
    from scipy.special import erf, erfinv

    a = 1.0 / (2.0 * g * radius)
    scale = np.sqrt(np.pi / (4.0 * a))

    def S(V):  # ∫ exp(−a V²) dV
        return scale * erf(np.sqrt(a) * V)

    def mu(V):
        return V * np.exp(-a * V * V)

    # Ω term: ∫ (2Ω/g) V exp(−aV²) dV between V1 and V2, without cancellation for small a
    omega_term = -(omega_gamma / (g * a)) * np.exp(-a * V1 * V1) * np.expm1(-a * (V2 * V2 - V1 * V1))
    rhs = c2 * mu(V2) - c1 * mu(V1) - n2 * S(V2) + n1 * S(V1) - omega_term
    target = rhs / (n1 - n2)  # = S(V̄)
    arg = target / scale
    with np.errstate(invalid="ignore"):
        return np.where(np.abs(arg) < 1.0, erfinv(np.clip(arg, -1.0, 1.0)) / np.sqrt(a), np.nan)


def transition_speed(V1, V2, n1, n2, gamma1=0.0, gamma2=0.0, omega_gamma: float = 0.0, radius: float | None = None,
                     g: float = G_STANDARD, method: str = "eq19"):
    """Crossing speed V̄ of a two-arc altitude transition (corrected Eq. 19).

    Parameters
    ----------
    V1, V2 : array_like
        Speeds of the branch left and of the branch joined, at Ē. [m s-1]
    n1, n2 : array_like
        Load factors of the two arcs: a dive has n1 < 1 < n2 (and V1 < V2), a climb
        n1 > 1 > n2 (and V1 > V2). [1]
    gamma1, gamma2 : array_like, optional
        Flight-path angles of the two branches at Ē. [rad]
    omega_gamma : float, optional
        Coriolis term Ω_γ. [rad s-1]
    radius : float, array_like or None, optional
        R' = R + h at the transition; None for R' → ∞. [m]
    g : float or array_like, optional
        Gravity at the transition. [m s-2]
    method : {"eq19", "exact"}
        ``"eq19"``: V̄ by Eq. 19. ``"exact"``: a :class:`TransitionSpeed` with Eq. 19 and
        the exact-cos γ variant beside it (NaN where that variant has no real crossing).

    Returns
    -------
    ndarray or TransitionSpeed
        V̄ [m s-1], broadcast over the inputs.

    Raises
    ------
    ValueError
        For non-positive or non-finite speeds, n1 = n2, or load factors and speeds that
        are neither a dive nor a climb.

    Examples
    --------
    n1 = 0, n2 = 2 on a flat Earth with level branches gives the geometric mean:

    >>> round(float(transition_speed(200.0, 450.0, 0.0, 2.0)), 9)
    300.0
    """
    if method not in ("eq19", "exact"):
        raise OptionError(f"method={method!r}: expected 'eq19' or 'exact'")
    args = _check(V1, V2, n1, n2, gamma1, gamma2, omega_gamma, radius, g)
    if radius is not None:
        radius = np.asarray(radius, dtype=np.float64)
    g = np.asarray(g, dtype=np.float64)
    v19 = _eq19(*args, float(omega_gamma), radius, g)
    if method == "eq19":
        return v19
    return TransitionSpeed(v19, _exact(*args, float(omega_gamma), radius, g))


def crossing_angle(V1, V_bar, n1, gamma1=0.0, omega_gamma: float = 0.0, radius: float | None = None,
                   g: float = G_STANDARD):
    """Flight-path angle γ̄ at the crossing from Eq. 17 (arc 1 from branch 1 to V̄).

    ``γ̄² = γ1² − 2 k1 ln(V̄/V1) − (V̄² − V1²)/(g R') − 4 Ω_γ (V̄ − V1)/g``, negative for a
    dive (V̄ > V1), positive for a climb; NaN where the right side is negative (the arc
    cannot reach V̄). [rad]
    """
    V1, V_bar, n1, gamma1 = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (V1, V_bar, n1, gamma1)))
    sq = gamma1**2 - 2.0 * (n1 - 1.0) * np.log(V_bar / V1) - 4.0 * omega_gamma * (V_bar - V1) / g
    if radius is not None:
        sq = sq - (V_bar**2 - V1**2) / (g * radius)
    with np.errstate(invalid="ignore"):
        return np.where(sq >= 0.0, -np.sign(V_bar - V1) * np.sqrt(sq), np.nan)

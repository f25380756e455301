"""The energy-state table's layout, defined once: the format version, the dimensions, the
variables (with the units and long names the build writes) and the flags' meanings.

The build (:mod:`eclimb.pipeline.build`) writes a table with these names; the runtime
checks (:func:`eclimb.runtime.table.check_table`) and flies (:mod:`eclimb.runtime.guide`)
it with the same ones. A change here is a change of the file format
(:data:`TABLE_FORMAT`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["TABLE_FORMAT", "BRANCH_DIMS", "JUMP_DIMS", "TRANSITION_DIMS", "AXES", "FLOWN_AXES", "CONSTRAINTS",
           "JUMP_KINDS", "TRANSITION_STATUS", "EARTH_MODELS", "BRANCH_VARIABLES", "JUMP_VARIABLES",
           "DEPARTURE_VARIABLES", "FLOWN_VARIABLES", "TRANSITION_VARIABLES", "CHOICE_VARIABLES", "LAYOUT",
           "REQUIRED_VARIABLES", "LABELS", "REQUIRED_ATTRS", "flag_attrs"]

#: Version of the table layout written by the pipeline and read by the runtime.
TABLE_FORMAT = 2

# --------------------------------------------------------------------------------------
# Dimensions

#: Dimensions of a branch variable: the two stored maxima over the grid.
BRANCH_DIMS = ("branch", "energy", "mass", "K")
#: Dimensions of a jump variable: a jump slot (one physical jump) at each mass and K.
JUMP_DIMS = ("jump", "mass", "K")
#: Dimensions of a transition variable: each jump flown with each (n1, n2) pair.
TRANSITION_DIMS = ("jump", "n1", "n2", "mass", "K")
#: The axes (coordinates over their own dimension): finite and strictly increasing.
AXES = ("energy", "mass", "K", "n1", "n2")
#: Axes a flight moves along, and why: each needs two nodes at least (a one-node K axis
#: flies its K). The build refuses such grids, the runtime such tables.
FLOWN_AXES = {"energy": "a flight changes its energy", "mass": "a flight burns fuel"}

# --------------------------------------------------------------------------------------
# Flags: the meaning of each code, in order (code i means FLAGS[i])

#: ``constraint``, ``jump_constraint1/2``: 0 means the optimum is interior; the others
#: name the edge of the feasible set the optimum sits on.
CONSTRAINTS = (
    "none",
    "q_min",
    "q_max",
    "duct",
    "heating",
    "alpha_limit",
    "mach_max",
    "altitude_max",
    "ground",
    "airbreather_mach_max",
    "no_excess_power",
)
#: ``jump_kind``: 0 no jump in this slot, 1 dive (h1 > h2), 2 climb (h1 < h2).
JUMP_KINDS = ("none", "dive", "climb")
#: ``transition_status``: whether the transition was flown (0), or why not (-1: no jump).
TRANSITION_STATUS = ("ok", "no_departure", "alpha_limit", "no_rejoin", "ground", "load_factor_limit",
                     "jump_unresolved", "dynamic_pressure_limit", "steep_path", "not_flown")
#: The ``earth_model`` attribute.
EARTH_MODELS = ("flat", "spherical")


def flag_attrs(meanings: tuple[str, ...]) -> dict:
    """The CF attributes of a flag variable whose code i means ``meanings[i]``."""
    return {"flag_values": np.arange(len(meanings), dtype=np.int8), "flag_meanings": " ".join(meanings)}


# --------------------------------------------------------------------------------------
# Variables: units and long name

#: Variables of a branch (over :data:`BRANCH_DIMS`; the energy-state solution uses the
#: same names).
BRANCH_VARIABLES = {
    "V": ("m s-1", "energy-state speed V*"),
    "h": ("m", "energy-state altitude h*"),
    "mach": ("1", "Mach number at the optimum"),
    "alpha": ("rad", "angle of attack from the normal force balance (Eq. 7)"),
    "pi_a": ("1", "air-breather throttle (1: admissible equivalence ratio, 0: duct closed)"),
    "pi_r": ("1", "rocket throttle"),
    "T_V": ("N", "thrust along the velocity"),
    "D": ("N", "drag"),
    "P": ("m s-1", "specific excess power dE/dt"),
    "Phi": ("kg s-1", "cost rate: fuel flow weighted by 1 + K/rho (fuel objective), or 1 (time)"),
    "P_over_Phi": ("m kg-1", "energy gained per unit cost, P/Phi (fuel objective) or P (time)"),
    "q": ("Pa", "dynamic pressure"),
    "fuel_flow": ("kg s-1", "fuel flow of both engines, beta_a + beta_r"),
    "constraint": ("1", "edge of the feasible set the optimum sits on"),
    "valid": ("1", "whether this maximum exists"),
}

#: Jump variables (over :data:`JUMP_DIMS`) besides the flags ``jump_kind``,
#: ``jump_constraint1/2``, the best pair and :data:`CHOICE_VARIABLES`.
JUMP_VARIABLES = {
    "jump_E": ("m", "energy of the jump, where the two maxima are equal (E bar)"),
    "jump_V1": ("m s-1", "speed of the branch flown before the jump"),
    "jump_V2": ("m s-1", "speed of the branch flown after the jump"),
    "jump_h1": ("m", "altitude of the branch flown before the jump"),
    "jump_h2": ("m", "altitude of the branch flown after the jump"),
    "jump_gamma1": ("rad", "flight-path angle of the branch before the jump, sin(gamma) = (dh/dE) P / V "
                           "(NaN where that exceeds 1: the path is steeper than vertical)"),
    "jump_gamma2": ("rad", "flight-path angle of the branch after the jump"),
    "jump_P_over_Phi1": ("m kg-1", "objective of the branch before the jump at E bar (P/Phi, or P for time)"),
    "jump_P_over_Phi2": ("m kg-1", "objective of the branch after the jump at E bar"),
}

#: Transition variables (over :data:`TRANSITION_DIMS`) of the departure search
#: (:func:`eclimb.pipeline.transitions.column_departures`), besides ``transition_status``.
DEPARTURE_VARIABLES = {
    "transition_n1": ("1", "load factor of the first arc, from the departure through E bar"),
    "transition_n2": ("1", "load factor the rejoin arc onto the new branch is started at"),
    "V_bar": ("m s-1", "crossing speed at E bar by Eq. 19"),
    "depart_E": ("m", "departure energy: the first arc from the branch here crosses E bar at V_bar"),
}

#: Transition variables of each pair flown from its departure by the runtime's own flight,
#: searches off (:func:`eclimb.pipeline.choice.flown_transitions`): what ``fly`` flies.
FLOWN_VARIABLES = {
    "gamma_bar": ("rad", "flight-path angle flown at E bar"),
    "h_bar": ("m", "altitude flown at E bar"),
    "rejoin_E": ("m", "energy where the rejoin hands over to the tracking law"),
    "rejoin_dh": ("m", "altitude above the joined branch at the hand-over (left to the tracking law)"),
    "rejoin_dgamma": ("rad", "path angle minus the joined branch's at the hand-over"),
    "transition_time": ("s", "time from departure to the hand-over"),
    "transition_fuel": ("kg", "fuel burned from departure to the hand-over"),
    "transition_cost": ("kg", "cost from departure to the hand-over (fuel + K volume; time in s for the time "
                              "objective)"),
    "excess_time": ("s", "transition time minus the energy-state path's over the same energies (instant jump)"),
    "excess_fuel": ("kg", "transition fuel minus the energy-state path's over the same energies"),
    "excess_cost": ("kg", "transition cost minus the energy-state path's (s for the time objective)"),
    "transition_q_peak": ("Pa", "largest dynamic pressure flown from departure to the hand-over"),
    "transition_alpha_peak": ("rad", "largest |angle of attack| flown from departure to the hand-over"),
    "transition_n_low": ("1", "smallest load factor (L + T_gamma)/(m g) flown from departure to the hand-over"),
    "transition_n_high": ("1", "largest load factor flown from departure to the hand-over"),
    "choice_cost": ("kg", "cost from choice_E0 to choice_E1 flying this pair (s for the time objective): the "
                          "best pair is the least"),
}

#: Every transition variable besides ``transition_status``.
TRANSITION_VARIABLES = {**DEPARTURE_VARIABLES, **FLOWN_VARIABLES}

#: The build's comparison of each jump flown through both ways with the runtime's law
#: (:func:`eclimb.pipeline.choice.flown_transitions`; over :data:`JUMP_DIMS`).
CHOICE_VARIABLES = {
    "track_cost": ("kg", "cost from choice_E0 to choice_E1 tracking h* straight through the jump with the runtime's "
                         "law (s for the time objective)"),
    "pair_cost": ("kg", "the same flying the best pair's transition (the runtime flies it where this is less)"),
    "choice_E0": ("m", "energy where the comparison's flights start, on the path"),
    "choice_E1": ("m", "energy where they stop"),
}

#: The dimensions of each variable (those of :data:`REQUIRED_VARIABLES` must be present;
#: the others are checked where present).
LAYOUT = {
    **{name: BRANCH_DIMS for name in BRANCH_VARIABLES},
    **{name: JUMP_DIMS for name in (*JUMP_VARIABLES, "jump_kind", "jump_constraint1", "jump_constraint2", "best_n1",
                                    "best_n2", *CHOICE_VARIABLES)},
    **{name: TRANSITION_DIMS for name in (*TRANSITION_VARIABLES, "transition_status")},
    "jump_count": ("mass", "K"),
}

#: Variables a table must hold to be checked and flown.
REQUIRED_VARIABLES = ("V", "h", "mach", "alpha", "pi_a", "pi_r", "T_V", "D", "P", "Phi", "P_over_Phi", "q",
                      "constraint", "valid", "jump_E", "jump_V1", "jump_V2", "jump_h1", "jump_h2", "jump_gamma1",
                      "jump_gamma2", "jump_kind", "jump_count", "fuel_flow", "V_bar", "depart_E", "rejoin_E",
                      "transition_status", "best_n1", "best_n2", "transition_n1", "transition_n2", "track_cost",
                      "pair_cost")

#: Branch variables that label a discrete choice: taken from the nearest node, never interpolated.
LABELS = ("pi_a", "pi_r", "constraint", "valid")

#: Global attributes a table must have.
REQUIRED_ATTRS = ("vehicle", "vehicle_sha256", "objective", "earth_model", "omega_gamma", "build_config")

"""The shipped tables (tables/) are what the pipeline builds today, for today's vehicles."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import eclimb
from eclimb.pipeline.build import build_table, default_build
from eclimb.pipeline.energy_state import DEFAULT_SETTINGS
from eclimb.runtime.schema import BRANCH_VARIABLES, CHOICE_VARIABLES, LABELS

SHIPPED = ["f4", "ssto"]
#: The slice rebuilt per vehicle: one (mass, K) column over the whole energy grid.
SLICE = {"f4": (3, 0), "ssto": (6, 10)}


def _path(name: str) -> Path:
    return Path(str(resources.files("eclimb.tables").joinpath(f"{name}.nc")))


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_table_is_for_the_shipped_vehicle(name):
    table = eclimb.open_table(name)
    vehicle = eclimb.load_vehicle(name)
    assert table.attrs["vehicle"] == name
    assert table.attrs["vehicle_sha256"] == vehicle.sha256, (
        f"tables/{name}.nc was built for another version of the {name} vehicle: rebuild it with "
        f"`eclimb build {name} --out tables/{name}.nc`")
    cfg = json.loads(table.attrs["build_config"])
    defaults = default_build(vehicle)
    assert cfg["objective"] == defaults["objective"]
    assert (cfg["energy"], cfg["mass"], cfg["K"]) == (defaults["energy"], defaults["mass"], defaults["K"])
    assert cfg["settings"] == DEFAULT_SETTINGS, "the shipped table was built with other numerical settings"
    size = _path(name).stat().st_size
    print(f"\n{name}: {size / 1e6:.2f} MB, {table.sizes['energy']} x {table.sizes['mass']} x {table.sizes['K']}")
    assert size < 2e6


def test_shipped_earth_models():
    f4 = eclimb.open_table("f4")
    assert f4.attrs["earth_model"] == "flat" and f4.attrs["objective"] == "time"
    ssto = eclimb.open_table("ssto")
    assert ssto.attrs["earth_model"] == "spherical" and ssto.attrs["objective"] == "fuel"
    assert ssto.attrs["latitude_deg"] == 0.0 and ssto.attrs["azimuth_deg"] == 90.0
    assert ssto.attrs["omega_gamma"] == pytest.approx(7.292115e-5, rel=1e-12)


@pytest.mark.parametrize("name", SHIPPED)
def test_a_rebuilt_slice_equals_the_shipped_table(name):
    table = eclimb.open_table(name)
    j, k = SLICE[name]
    mass = float(table.mass.values[j])
    K = float(table.K.values[k])
    cfg = json.loads(table.attrs["build_config"])
    earth = cfg["earth"]
    kwargs = {"flat_earth": True} if earth["model"] == "flat" else {
        "latitude": earth["latitude_deg"], "azimuth": earth["azimuth_deg"]}
    # with the mass node below: a flight from this column's mass burns towards it, so the
    # build's transition flights see the same two nodes as in the shipped table
    rebuilt = build_table(name, objective=table.attrs["objective"], energy=table.energy.values,
                          mass=[float(table.mass.values[j - 1]), mass], K=[K], local_scheduler="synchronous",
                          progress=False, **kwargs).isel(mass=[1])
    shipped = table.isel(mass=[j], K=[k])
    # On this machine the rebuild is bit-identical. Elsewhere numpy's vectorised exp/sin
    # may differ in the last bit, which can flip a golden-section or bisection step at
    # its final tolerance: 1e-6 relative is far inside any change of the physics and
    # far outside that noise. Labels (vertex, constraint, validity) must match exactly.
    for var in BRANCH_VARIABLES:
        a, b = rebuilt[var].values, shipped[var].values
        if var in LABELS:
            np.testing.assert_array_equal(a, b, err_msg=var)
        else:
            np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6, equal_nan=True, err_msg=var)
    n = int(shipped.jump_count.values[0, 0])
    assert int(rebuilt.jump_count.values[0, 0]) == n
    # the slice has its own slots: compare its jumps with the shipped column's, in energy order
    mine = np.flatnonzero(np.isfinite(rebuilt.jump_E.values[:, 0, 0]))
    theirs = np.flatnonzero(np.isfinite(shipped.jump_E.values[:, 0, 0]))
    mine = mine[np.argsort(rebuilt.jump_E.values[mine, 0, 0])]
    theirs = theirs[np.argsort(shipped.jump_E.values[theirs, 0, 0])]
    assert mine.size == theirs.size == n
    np.testing.assert_array_equal(rebuilt.jump_kind.values[mine, 0, 0], shipped.jump_kind.values[theirs, 0, 0])
    for var in ("best_n1", "best_n2"):
        np.testing.assert_array_equal(rebuilt[var].values[mine, 0, 0], shipped[var].values[theirs, 0, 0], err_msg=var)
    for var in ("jump_E", "jump_V1", "jump_V2", "jump_h1", "jump_h2"):
        np.testing.assert_allclose(rebuilt[var].values[mine, 0, 0], shipped[var].values[theirs, 0, 0], rtol=1e-6,
                                   err_msg=var)
    # γ1, γ2 come from the implicit derivative dV*/dE = -J_VE/J_VV on a stencil that does
    # not depend on where golden section stopped (pipeline/jumps.py, _branch_slope): with
    # numpy's AVX-512 and AVX2 kernels disabled they move by 3e-12 relative. What the
    # physics allows is looser than 1e-6: γ enters V̄ through exp((γ2² − γ1²)/2) (Eq. 19),
    # so 1e-6 of γ ≈ 0.1 rad moves V̄ by 1e-8, far inside the departure's 0.05 m/s.
    for var in ("jump_gamma1", "jump_gamma2"):
        np.testing.assert_allclose(rebuilt[var].values[mine, 0, 0], shipped[var].values[theirs, 0, 0], rtol=1e-6,
                                   atol=1e-9, err_msg=var)
    # the transitions of those jumps: the same outcome for every pair, the same numbers
    # within the departure search's own tolerance (it stops when all lanes of a task are
    # within 0.05 m/s, so a task with other lanes may stop an iteration earlier or later);
    # the flights on from the departures move with it
    np.testing.assert_array_equal(rebuilt.transition_status.values[mine, :, :, 0, 0],
                                  shipped.transition_status.values[theirs, :, :, 0, 0])
    np.testing.assert_allclose(rebuilt.V_bar.values[mine, :, :, 0, 0], shipped.V_bar.values[theirs, :, :, 0, 0],
                               rtol=1e-6, equal_nan=True)
    for var in ("depart_E", "rejoin_E", "transition_time", "choice_cost"):
        np.testing.assert_allclose(rebuilt[var].values[mine, :, :, 0, 0], shipped[var].values[theirs, :, :, 0, 0],
                                   rtol=2e-3, equal_nan=True, err_msg=var)


@pytest.mark.parametrize("name", SHIPPED)
def test_jump_slots_are_one_physical_jump_each(name):
    """Along mass at fixed K a slot's jump moves smoothly (no slot mixes two jumps)."""
    table = eclimb.open_table(name)
    E = table.jump_E.values  # (slot, mass, K)
    h1 = table.jump_h1.values
    for s in range(E.shape[0]):
        for k in range(E.shape[2]):
            e = E[s, :, k]
            ok = np.isfinite(e)
            if ok.sum() > 1:
                assert np.all(np.abs(np.diff(np.log(e[ok]))) < 0.3), (s, k, e)
                assert np.all(np.abs(np.diff(h1[s, ok, k])) < 3000.0), (s, k, h1[s, :, k])
        kinds = table.jump_kind.values[s][np.isfinite(E[s])]
        assert np.unique(kinds).size == 1


def test_ssto_dive_transitions_are_reported_honestly():
    """The ssto's transonic dive at 190 t: what each (n1, n2) pair gives, and a status
    (with no numbers) for each pair that cannot fly it."""
    from eclimb.runtime.schema import TRANSITION_STATUS

    t = eclimb.open_table("ssto").sel(mass=190000.0, K=0.0)
    slot = int(np.nanargmin(np.where(t.jump_kind.values == 1, t.jump_E.values, np.nan)))
    st = t.transition_status.values[slot]
    ex = t.excess_fuel.values[slot]
    assert (st == 0).any(), "at least one pair flies the ssto's dive"
    assert np.all(np.isfinite(ex[st == 0])) and np.all(np.isnan(ex[st != 0]))
    assert np.all(np.isnan(t.depart_E.values[slot][st == TRANSITION_STATUS.index("no_departure")]))
    print(f"\nssto dive at E bar {float(t.jump_E[slot]):.0f} m, 190 t, K = 0: excess fuel [kg] / status")
    for a, n1 in enumerate(t.n1.values):
        cells = [f"{ex[a, b]:7.1f}" if st[a, b] == 0 else f"{TRANSITION_STATUS[st[a, b]]:>12}"
                 for b in range(t.sizes["n2"])]
        print(f"  n1 {n1:.1f}: " + "  ".join(cells))
    best = float(t.best_n1[slot]), float(t.best_n2[slot])
    print(f"  best pair {best}")


def test_the_ssto_climbs_say_why_they_are_not_flown():
    """The ssto's climbs: the small high-K ones near Mach 1.7 leave a branch that climbs at
    23-26 deg (Eq. 19 rests on small angles; docs/method.md: Flying names this as the usual
    cause of no departure), and most find no departure; the 1373 km climb off the heating
    limit finds none. A few fly (at 168.9 t, K = 100). Each that does not says why and
    carries no departure."""
    from eclimb.runtime.schema import TRANSITION_STATUS

    t = eclimb.open_table("ssto")
    climb = np.broadcast_to((t.jump_kind.values == 2)[:, None, None], t.transition_status.shape)
    st = t.transition_status.values[climb]
    assert st.size > 0
    assert 0 < np.sum(st == 0) < 0.1 * st.size
    assert set(TRANSITION_STATUS[c] for c in np.unique(st)) <= {"ok", "no_departure", "no_rejoin"}
    assert np.all(np.isnan(t.depart_E.values[climb][st == TRANSITION_STATUS.index("no_departure")]))
    steep = t.jump_gamma1.values[(t.jump_kind.values == 2) & (t.jump_E.values < 1e5)]
    assert np.all(steep > np.radians(20.0))
    high = np.broadcast_to((t.jump_E.values > 1e5)[:, None, None], t.transition_status.shape)
    assert high.any() and np.all(t.transition_status.values[high] == TRANSITION_STATUS.index("no_departure"))
    print("\nssto climbs, status counts: " + ", ".join(
        f"{TRANSITION_STATUS[c]} {n}" for c, n in zip(*np.unique(st, return_counts=True))))


@pytest.mark.parametrize("name", SHIPPED)
def test_every_stored_transition_stays_inside_the_envelope(name):
    """Along every transition the table stores (departure to hand-over, as the flight
    flies it), the load factor flown, (L + T_γ)/(m g) from the forces, is n1 from the
    departure (less where α is at its limit) and the rejoin arc's, which reaches n2 and
    pulls no harder than its cap, 1 + (n2 − 1)(1 + the rejoin's margin); all inside the
    vehicle's limits, as are |α| and the dynamic pressure. Failed pairs hold no numbers."""
    from eclimb.runtime.guidance import _REJOIN_MARGIN

    t = eclimb.open_table(name)
    v = eclimb.load_vehicle(name)
    st = t.transition_status.values
    ok = st == 0
    assert ok.any()
    n1, n2 = t.transition_n1.values[ok], t.transition_n2.values[ok]
    lo, hi = t.transition_n_low.values[ok], t.transition_n_high.values[ok]
    cap = 1.0 + (n2 - 1.0) * (1.0 + _REJOIN_MARGIN)
    dive = n1 < 1.0
    assert np.all(lo[dive] <= n1[dive] + 1e-9) and np.all(hi[dive] >= n2[dive]) and np.all(hi[dive] <= cap[dive] + 1e-9)
    assert np.all(hi[~dive] <= n1[~dive] + 1e-9) and np.all(lo[~dive] <= n2[~dive]) and np.all(lo[~dive] >= cap[~dive] - 1e-9)
    assert np.all(lo >= v.model.load_factor_min - 1e-6) and np.all(hi <= v.model.load_factor_max + 1e-6)
    assert np.all(t.transition_alpha_peak.values[ok] <= max(abs(v.model.alpha_min), abs(v.model.alpha_max)) + 1e-9)
    assert np.all(t.transition_q_peak.values[ok] <= v.model.q_max)
    for var in ("transition_n_low", "transition_q_peak", "rejoin_E", "excess_cost", "choice_cost"):
        assert np.all(np.isnan(t[var].values[~ok])), var
    print(f"\n{name}: {ok.sum()} transitions flown; load factor {lo.min():.2f}..{hi.max():.2f}, "
          f"|alpha| <= {np.degrees(t.transition_alpha_peak.values[ok].max()):.1f} deg, "
          f"q <= {t.transition_q_peak.values[ok].max() / 1e3:.1f} kPa")


@pytest.mark.parametrize("name", SHIPPED)
def test_the_auto_choice_is_what_the_runtime_flies_today(name):
    """The flown transitions, the best pair and track_cost / pair_cost (the lookup behind
    transitions="auto") are today's runtime flight from each departure and through each
    jump both ways; where a pair flies, flying it beat tracking through on both vehicles
    almost everywhere (docs/method.md: Flying: by several seconds on the F-4)."""
    from eclimb.pipeline.choice import flown_transitions
    from eclimb.runtime.schema import FLOWN_VARIABLES

    table = eclimb.open_table(name)
    again = flown_transitions(table)
    np.testing.assert_array_equal(again["status"], table.transition_status.values)
    for var in (*CHOICE_VARIABLES, *FLOWN_VARIABLES, "best_n1", "best_n2"):
        np.testing.assert_allclose(again[var], table[var].values, rtol=1e-6, equal_nan=True, err_msg=var)
    flown = np.isfinite(table.best_n1.values)
    both = np.isfinite(table.track_cost.values) & np.isfinite(table.pair_cost.values)
    assert np.all(both[flown])
    gain = table.track_cost.values[both] - table.pair_cost.values[both]
    assert np.mean(gain > 0) > 0.8
    unit = "s" if table.attrs["objective"] == "time" else "kg"
    print(f"\n{name}: {both.sum()} jumps compared; the pair is cheaper at {np.sum(gain > 0)}, "
          f"by {np.median(gain):.2f} {unit} (median)")

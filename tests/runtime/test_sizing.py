"""Sizing closure (runtime/sizing.py): the similarity it rests on, the balance it closes,
the K study it exists for, and the inputs it refuses."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import eclimb
from eclimb import cli
from eclimb.runtime.eom import eom_rhs
from eclimb.runtime.errors import SizingError
from eclimb.runtime.sizing import CLOSURE_STATUS, _solve, close_vehicle, load_sizing, scaled_model

PAYLOAD, PAYLOAD_VOLUME = 11_340.0, 150.0


@pytest.fixture(scope="module")
def guidance():
    return eclimb.Guidance("ssto")


@pytest.fixture(scope="module")
def sizing():
    return load_sizing("ssto")


@pytest.fixture(scope="module")
def sweep(guidance, sizing):
    """The K study of the issue: 0..100 kg/m^3 in 11 values (the table's K nodes)."""
    return close_vehicle(guidance, PAYLOAD, PAYLOAD_VOLUME, np.linspace(0.0, 100.0, 11), sizing)


# --------------------------------------------------------------------------------------
# The similarity: one table for every W0

@pytest.mark.parametrize("scale", [0.4, 1.0, 2.7])
@pytest.mark.parametrize("name", ["ssto", "f4"])
def test_a_scaled_vehicle_flies_like_the_table_vehicle(name, scale, atmosphere):
    """At fixed wing and thrust loading, the vehicle s times the size at mass s·m has the
    accelerations of the table's vehicle at m, and s times its flows: the reason one
    table (indexed by m/s) and one flight serve every W0."""
    v = eclimb.load_vehicle(name)
    rng = np.random.default_rng(7)
    n = 400
    lo, hi = v.mass_range
    state = np.array([rng.uniform(0.0, 40_000.0, n), rng.uniform(80.0, 2_500.0, n), rng.uniform(-0.5, 0.5, n),
                      rng.uniform(lo, hi, n), np.zeros(n), np.zeros(n), np.zeros(n)])
    alpha = rng.uniform(-0.01, 0.2, n)
    pi_a = rng.integers(0, 2, n).astype(float)
    pi_r = rng.uniform(0.0, 1.0, n)
    kw = dict(atmosphere=atmosphere, omega_gamma=7.29e-5, K=40.0)
    ref = eom_rhs(state, alpha, pi_a, pi_r, vehicle=v.model, **kw)
    big = state.copy()
    big[3] *= scale
    out = eom_rhs(big, alpha, pi_a, pi_r, vehicle=scaled_model(v.model, scale), **kw)
    np.testing.assert_allclose(out[[0, 1, 2, 4]], ref[[0, 1, 2, 4]], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[[3, 5, 6]], scale * ref[[3, 5, 6]], rtol=1e-12, atol=1e-12)
    assert np.any(ref[3] != 0.0)  # flows were exercised


def test_scaled_model_refuses_a_bad_scale(ssto):
    for bad in (0.0, -1.0, math.nan, math.inf, "2"):
        with pytest.raises(SizingError, match="scale="):
            scaled_model(ssto.model, bad)


# --------------------------------------------------------------------------------------
# The closure

def test_the_closure_balances(sweep, sizing, guidance):
    """W0 = empty + payload + fuel to the tolerance; the empty mass is the documented
    formula; fuel and volume are the flight's per kg of take-off mass times W0."""
    m_ref = eclimb.default_mission("ssto").start.mass_kg
    ok = sweep.converged.values
    assert ok.sum() >= 9
    W, E, F, V = (sweep[n].values[ok] for n in ("gross_mass", "empty_mass", "fuel_mass", "fuel_volume"))
    np.testing.assert_allclose(W, E + PAYLOAD + F, atol=sweep.attrs["tolerance"], rtol=0)
    np.testing.assert_allclose(E, sizing.fixed_mass + sizing.structure_fraction * W + sizing.propellant_volume_mass * V
                               + sizing.payload_volume_mass * PAYLOAD_VOLUME, rtol=1e-12)
    for k, w, f, vol in zip(sweep.K.values[ok][[0, 4, 8]], W[[0, 4, 8]], F[[0, 4, 8]], V[[0, 4, 8]]):
        flight = guidance.fly(eclimb.default_mission("ssto").replace(K_kg_m3=float(k)))
        assert f / w == pytest.approx(flight.attrs["fuel_used"] / m_ref, rel=1e-12)
        assert vol / w == pytest.approx(flight.attrs["fuel_volume_used"] / m_ref, rel=1e-12)
    np.testing.assert_allclose(sweep.reference_area.values[ok], sweep.scale.values[ok] * 334.73, rtol=1e-12)
    assert np.all(np.abs(sweep.residual.values[ok]) <= sweep.attrs["tolerance"])
    # the residual is linear in W0 under the similarity: the secant lands in two steps
    assert np.all(sweep.iterations.values[ok] == 2)
    assert set(sweep.status.values) <= set(CLOSURE_STATUS)


def test_the_table_vehicle_closes_at_its_own_mass_at_K0(sweep):
    """The structure fraction is calibrated on the table's vehicle (190 t, reference
    payload, K = 0); a changed ascent at K = 0 shows here first."""
    assert float(sweep.gross_mass.sel(K=0.0)) == pytest.approx(190_000.0, rel=2e-3)


def test_the_K_study_has_an_interior_minimum_of_gross_mass(sweep, sizing):
    """The paper's finding (Fig. 2): weighting the fuel volume pays, up to a point. The
    grid reaches 3 b; the least W0 lies inside it, near 1.5-3 b (the issue's check of
    this vehicle), and the empty mass is not least at the same K."""
    b = sizing.propellant_volume_mass
    K = sweep.K.values
    assert K.max() >= 3 * b
    W = sweep.gross_mass.values
    i = int(np.nanargmin(W))
    assert 0 < i < np.flatnonzero(np.isfinite(W)).max()
    assert 1.5 * b <= K[i] <= 3.0 * b
    saving_gross = 1 - W[i] / W[0]
    saving_empty = 1 - np.nanmin(sweep.empty_mass.values) / sweep.empty_mass.values[0]
    assert 0.02 < saving_gross < 0.2 and saving_empty > saving_gross
    assert int(np.nanargmin(sweep.empty_mass.values)) != i
    print(f"\nleast W0 {W[i]:.0f} kg at K = {K[i]:g} ({100 * saving_gross:.1f} % below K = 0), "
          f"least empty mass {100 * saving_empty:.1f} % below K = 0")


def test_without_a_volume_term_weighting_volume_only_loses(guidance, sizing):
    """b = c = 0: the empty mass no longer sees the volume, so K > 0 (more fuel mass for
    less volume) can only make the vehicle heavier."""
    flat = dataclasses.replace(sizing, propellant_volume_mass=0.0, payload_volume_mass=0.0, structure_fraction=0.25)
    ds = close_vehicle(guidance, PAYLOAD, PAYLOAD_VOLUME, [0.0, 20.0, 50.0, 80.0], flat)
    assert ds.converged.all()
    assert np.all(np.diff(ds.gross_mass.values) > 0.0)


def test_K_acts_through_where_the_rocket_is_lit_beside_the_air_breather():
    """The check the issue reports: the shipped ssto table keeps the both-engines vertex,
    and a larger K lights the rocket beside the air-breather at a lower energy (its LOX/LH2
    is denser than the air-breather's LH2), while the path's altitude stays put."""
    from eclimb.pipeline.energy_state import VERTICES

    assert (1.0, 1.0) in VERTICES
    t = eclimb.open_table("ssto").isel(branch=0).sel(mass=190_000.0)
    E = t.energy.values
    lit = []
    for K in t.K.values:
        s = t.sel(K=K)
        both = (s.valid.values == 1) & (s.pi_a.values > 0.5) & (s.pi_r.values > 0.5) & (E > 1e5)
        lit.append(E[np.flatnonzero(both)[0]])
    assert np.all(np.diff(lit) <= 0.0) and lit[-1] < 0.85 * lit[0]
    h = t.h.sel(energy=slice(3e5, 7e5)).values
    np.testing.assert_allclose(h, np.broadcast_to(h[:, :1], h.shape), rtol=1e-3)


def test_a_vehicle_that_does_not_close_says_so(guidance, sizing):
    heavy = dataclasses.replace(sizing, structure_fraction=0.30)
    ds = close_vehicle(guidance, PAYLOAD, PAYLOAD_VOLUME, [0.0, 50.0], heavy)
    assert list(ds.status.values) == ["does_not_close"] * 2
    assert not ds.converged.any() and np.isnan(ds.gross_mass.values).all()
    assert np.all(ds.closure_margin.values <= 0.0)
    np.testing.assert_allclose(ds.fuel_fraction + ds.empty_fraction + ds.closure_margin, 1.0)


def test_a_closure_stopped_short_is_not_converged(guidance):
    ds = close_vehicle(guidance, PAYLOAD, PAYLOAD_VOLUME, [0.0, 50.0], max_iterations=1)
    assert list(ds.status.values) == ["not_converged"] * 2 and not ds.converged.any()
    assert np.all(np.abs(ds.residual.values) > ds.attrs["tolerance"]) and np.isnan(ds.gross_mass.values).all()
    assert list(ds.iterations.values) == [1, 1]


def test_an_ascent_that_fails_is_reported(sweep):
    """At K 90 and 100 the ssto's ascent burns below the table's lowest mass."""
    fail = sweep.sel(K=[90.0, 100.0])
    assert list(fail.status.values) == ["ascent_failed"] * 2
    assert list(fail.ascent_status.values) == ["fuel_exhausted"] * 2
    assert np.isnan(fail.gross_mass.values).all() and not fail.converged.any()


def test_a_single_K_and_the_default_sizing(guidance):
    ds = close_vehicle(guidance, PAYLOAD, PAYLOAD_VOLUME, 35.0)
    assert ds.sizes["K"] == 1 and ds.converged.item()
    assert ds.attrs["sizing"].endswith("ssto.sizing.toml")


def test_the_secant_solves_a_nonlinear_residual():
    """The iteration is a real solver, not tied to the linear case it meets here."""
    W, r, it = _solve(lambda W: 5e4 + 0.2 * W + 3e2 * math.sqrt(W) - W, 1e5, 1e-6, 50)
    assert abs(r) <= 1e-6 and 2 <= it < 20
    assert W == pytest.approx(5e4 + 0.2 * W + 3e2 * math.sqrt(W), abs=1e-5)
    f = lambda W: 1e5 + 10.0 * math.sin(W / 1e3) - W  # noqa: E731
    W, r, it = _solve(f, 2e5, 1e-12, 2)
    assert it == 2 and r == f(W) and abs(r) > 1e-12  # stopped short: the iterate and its own residual


def test_a_larger_payload_makes_a_larger_vehicle(guidance):
    ds = [close_vehicle(guidance, p, PAYLOAD_VOLUME, 50.0) for p in (8_000.0, 11_340.0, 15_000.0)]
    W = [float(d.gross_mass[0]) for d in ds]
    assert W[0] < W[1] < W[2]
    # and W0 is linear in the payload under the similarity
    assert (W[2] - W[1]) / (15_000 - 11_340) == pytest.approx((W[1] - W[0]) / (11_340 - 8_000), rel=1e-9)


# --------------------------------------------------------------------------------------
# Bad input

@pytest.mark.parametrize("kwargs, fragment", [
    (dict(payload_mass_kg=0.0), "payload_mass_kg=0.0"),
    (dict(payload_mass_kg=-5.0), "payload_mass_kg=-5.0"),
    (dict(payload_mass_kg=math.nan), "payload_mass_kg=nan"),
    (dict(payload_mass_kg="heavy"), "payload_mass_kg='heavy'"),
    (dict(payload_volume_m3=-1.0), "payload_volume_m3=-1.0"),
    (dict(K=120.0), "K=120.0: expected a value within the table's K range 0..100"),
    (dict(K=[0.0, -1.0]), "K=-1.0"),
    (dict(K=[math.nan]), "K=nan"),
    (dict(K=[10.0, 10.0]), "distinct"),
    (dict(K="ten"), "K='ten'"),
    (dict(K=[]), "K=[]"),
    (dict(tolerance=0.0), "tolerance=0.0"),
    (dict(max_iterations=0), "max_iterations=0"),
    (dict(max_iterations=2.5), "max_iterations=2.5"),
])
def test_bad_closure_inputs(guidance, kwargs, fragment):
    args = dict(payload_mass_kg=PAYLOAD, payload_volume_m3=PAYLOAD_VOLUME, K=50.0)
    args.update(kwargs)
    with pytest.raises(SizingError) as info:
        close_vehicle(guidance, **args)
    msg = str(info.value)
    assert fragment in msg and "\n" not in msg and "expected" in msg


def test_a_mission_the_flights_refuse_is_an_error_of_the_call(guidance):
    """Not a per-K "ascent_failed": the mission is wrong for every K."""
    with pytest.raises(eclimb.MissionError, match=r"vehicle='f4': the table is for vehicle 'ssto'"):
        close_vehicle(guidance, PAYLOAD, PAYLOAD_VOLUME, [0.0, 50.0], mission=eclimb.default_mission("f4"))
    heavy = eclimb.default_mission("ssto")
    heavy = heavy.replace(start=dataclasses.replace(heavy.start, mass_kg=250_000.0))
    with pytest.raises(eclimb.MissionError, match="250000"):
        close_vehicle(guidance, PAYLOAD, PAYLOAD_VOLUME, 0.0, mission=heavy)


def test_sizing_for_another_vehicle_is_refused():
    with pytest.raises(SizingError, match=r"vehicle 'f4' has no shipped sizing file \(shipped: ssto\)"):
        close_vehicle("f4", PAYLOAD, PAYLOAD_VOLUME, 0.0)
    with pytest.raises(SizingError, match=r"ssto.sizing.toml: vehicle='ssto': the table is for vehicle 'f4'"):
        close_vehicle("f4", PAYLOAD, PAYLOAD_VOLUME, 0.0, sizing="ssto")


SIZING_TEXT = Path(load_sizing("ssto").source).read_text()


@pytest.mark.parametrize("edit, fragment", [
    (("structure_fraction = { value = 0.1528,", "structure_fraction = { value = 1.2,"),
     "field 'empty_mass.structure_fraction'; got 1.2, expected a fraction below 1"),
    (('propellant_volume = { value = 22.0, units = "kg/m^3"', 'propellant_volume = { value = 22.0, units = "kg"'),
     "field 'empty_mass.propellant_volume.units': unknown or wrong unit; got 'kg', expected a density unit"),
    (('fixed = { value = 0.0,', 'fixed = { value = -3.0,'), "field 'empty_mass.fixed.value'; got -3.0, expected a value >= 0"),
    (('volume = { value = 150.0, units = "m^3"', 'volume = { value = 150.0, units = "litre"'),
     "field 'reference_payload.volume.units'"),
    (('format = "eclimb-sizing"', 'format = "eclimb-vehicle"'), "field 'format'; got 'eclimb-vehicle', expected 'eclimb-sizing'"),
    (('vehicle = "ssto"', 'vehicle = "ssto"\ncolour = "red"'), "field 'colour': unknown field"),
    (('[reference_payload]', '[reference_payloads]'), "field 'reference_payload' is missing"),
    (('format_version = 1', 'format_version = = 1'), "not a valid TOML sizing file"),
    # a boolean is no number (True == 1 in Python), nor is 1.0 the integer version
    (('format_version = 1', 'format_version = true'),
     "field 'format_version'; got True, expected 1 (the only version this eclimb reads)"),
    (('format_version = 1', 'format_version = 1.0'), "field 'format_version'; got 1.0, expected 1"),
    (('format_version = 1', 'format_version = 2'), "field 'format_version'; got 2, expected 1"),
    (('fixed = { value = 0.0,', 'fixed = { value = false,'), "field 'empty_mass.fixed.value'; got False, expected a number"),
    (('structure_fraction = { value = 0.1528,', 'structure_fraction = { value = true,'),
     "field 'empty_mass.structure_fraction.value'; got True, expected a number"),
    (('mass = { value = 11340.0,', 'mass = { value = true,'), "field 'reference_payload.mass.value'; got True, expected a number"),
    (('format_version = 1', 'format_version = 1\nformat_version = 1'), "not a valid TOML sizing file (Cannot overwrite"),
])
def test_bad_sizing_files(tmp_path, edit, fragment):
    old, new = edit
    assert old in SIZING_TEXT
    path = tmp_path / "bad.sizing.toml"
    path.write_text(SIZING_TEXT.replace(old, new, 1))
    with pytest.raises(SizingError) as info:
        load_sizing(path)
    msg = str(info.value)
    assert fragment in msg and str(path) in msg and "\n" not in msg


def test_a_missing_sizing_file(tmp_path):
    path = tmp_path / "none.sizing.toml"
    with pytest.raises(SizingError, match=f"^{path}: no such sizing file$"):
        load_sizing(path)


def test_a_sizing_file_with_a_byte_order_mark_loads_as_without(tmp_path):
    path = tmp_path / "bom.sizing.toml"
    path.write_bytes(b"\xef\xbb\xbf" + SIZING_TEXT.encode("utf-8"))
    assert dataclasses.replace(load_sizing(path), source="x") == dataclasses.replace(load_sizing("ssto"), source="x")



def test_the_sizing_file_is_not_a_vehicle():
    assert "ssto.sizing" not in eclimb.shipped_vehicles()
    assert "ssto" in eclimb.shipped_vehicles()


# --------------------------------------------------------------------------------------
# The command line

def test_cli_close_sweeps_K(tmp_path, capsys):
    csv, nc, png = tmp_path / "c.csv", tmp_path / "c.nc", tmp_path / "c.png"
    assert cli.main(["close", "ssto", "--K", "0:80:5", "--out", str(csv), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "payload     11340 kg, 150 m^3" in out
    assert "<- least W0" in out and "least W0 at K = " in out
    rows = [line.split() for line in out.splitlines() if line[:9].strip().replace(".", "").isdigit()]
    assert [float(r[0]) for r in rows] == [0.0, 20.0, 40.0, 60.0, 80.0]
    assert all(r[8] == "closed" and abs(float(r[7])) <= 0.1 for r in rows)  # status, residual [kg]
    header = next(line for line in csv.read_text().splitlines() if not line.startswith("#")).split(",")
    assert header[:3] == ["K (kg/m**3)", "gross_mass (kg)", "empty_mass (kg)"] and "status" in header
    assert png.stat().st_size > 10_000
    assert cli.main(["close", "ssto", "--K", "30", "--payload-mass", "9000", "--payload-volume", "80",
                     "--out", str(nc)]) == 0
    import xarray as xr

    with xr.open_dataset(nc) as ds:
        assert ds.attrs["payload_mass"] == 9000.0 and bool(ds.converged[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.csv", "c.nc", "c.png"]


def test_cli_close_that_never_closes_exits_1(tmp_path, capsys):
    path = tmp_path / "heavy.sizing.toml"
    path.write_text(SIZING_TEXT.replace("structure_fraction = { value = 0.1528,", "structure_fraction = { value = 0.4,"))
    assert cli.main(["close", "ssto", "--K", "0:20:3", "--sizing", str(path)]) == 1
    out = capsys.readouterr().out
    assert out.count("does_not_close (fuel fraction >= 1 - empty fraction)") == 3


@pytest.mark.parametrize("argv, fragment", [
    (["close", "ssto", "--payload-mass", "-1"], "payload_mass_kg=-1.0"),
    (["close", "ssto", "--K", "0:500:3"], "K=250.0"),
    (["close", "ssto", "--K", "a:b"], "error: --K 'a:b': expected START:STOP:N"),  # the option named once
    (["close", "f4"], "has no shipped sizing file"),
    (["close", "ssto", "--out", "x.txt"], "expected a .nc or .csv file"),
    (["close", "ssto", "--sizing", "nowhere.sizing.toml"], "nowhere.sizing.toml: no such sizing file"),
    (["close", "ssto", "--sizing", "/dev/zero"], "/dev/zero: is a character device, not a regular file; expected a sizing "
     "file: a regular file of at most 1 MiB"),
    (["close", "ssto", "--sizing", "."], ".: is a directory, not a sizing file"),
])
def test_cli_close_errors(argv, fragment, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("eclimb: error: ") and fragment in err and "\n" not in err
    assert list(tmp_path.iterdir()) == []

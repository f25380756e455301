"""Vehicle models against their sources: the F-4 tables, the ssto's engine formulas."""

import json
import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator, RectBivariateSpline, RegularGridInterpolator

import eclimb
from eclimb.runtime.constants import G_STANDARD


# ---- F-4 (Bryson minimum-time-to-climb, Dymos tabulation) -------------------------------

def test_f4_thrust_reproduces_table_nodes(f4, reference_data, atmosphere):
    """At every node of the Dymos 10 x 10 table the bicubic gives the tabulated thrust."""
    t = json.loads((reference_data / "f4" / "f4.json").read_text())["thrust_dymos"]
    M, H = np.meshgrid(t["axes"]["mach"], t["axes"]["altitude"], indexing="ij")
    T, _ = f4.airbreather_max_thrust(M, M * 300.0, H, 0.0, atmosphere(H))
    expected = np.maximum(np.array(t["values"]), 0.0)  # negative table thrust is clipped
    np.testing.assert_allclose(T, expected, rtol=1e-10, atol=1e-6)


def test_f4_thrust_between_nodes_is_the_tensor_spline(f4, reference_data, atmosphere):
    """Between nodes: scipy's interpolating bicubic spline of the same data (not-a-knot)."""
    t = json.loads((reference_data / "f4" / "f4.json").read_text())["thrust_dymos"]
    spline = RectBivariateSpline(t["axes"]["mach"], t["axes"]["altitude"], np.array(t["values"]), kx=3, ky=3, s=0)
    rng = np.random.default_rng(0)
    M = rng.uniform(0.1, 1.8, 400)
    H = rng.uniform(0.0, 18_000.0, 400)
    T, flow = f4.airbreather_max_thrust(M, M * 300.0, H, 0.0, atmosphere(H))
    ref = np.maximum(spline.ev(M, H), 0.0)
    np.testing.assert_allclose(T, ref, rtol=1e-9, atol=1e-3)  # two evaluations of one polynomial
    np.testing.assert_allclose(flow, T / (G_STANDARD * 1600.0), rtol=1e-14)


def _dymos_fit(params, M):
    """The Dymos closed-form fits (Bryson 1999), from their parameters in f4.json."""
    ms = params["M_switch"]
    p = params["CLa"]
    sech2 = lambda x: 1.0 / np.cosh(x) ** 2  # noqa: E731
    cla = np.where(M < ms, p["base"] + sech2((M - p["peak_center"]) / p["width"]),
                   p["base"] + sech2((ms - p["peak_center"]) / p["width"]) + p["slope_high"] * (M - ms))
    p = params["CD0"]
    cd0 = np.where(M < ms, p["base"] + p["amp"] * (1 + np.tanh((M - p["center"]) / p["width"])),
                   p["base"] + p["amp"] * (1 + np.tanh((ms - p["center"]) / p["width"])) + p["slope_high"] * (M - ms))
    p = params["kappa"]
    kap = np.where(M < ms, p["base"] + p["amp"] * (1 + np.tanh((M - p["center"]) / p["width"])),
                   p["base"] + p["amp"] * (1 + np.tanh((ms - p["center"]) / p["width"])) + p["slope_high"] * (M - ms))
    return cla, cd0, kap


def test_f4_aero_reproduces_the_dymos_fits(f4, reference_data):
    """At the samples exactly; between them within 5e-4 of the closed forms (PCHIP of 0.01-Mach samples)."""
    fit = json.loads((reference_data / "f4" / "f4.json").read_text())["aero_dymos_fit"]
    alpha = 0.07
    M_nodes = np.array(fit["sampled"]["CLa"]["axes"]["mach"])
    CL, CD = f4.aerodynamic_coefficients(M_nodes, alpha)
    cla = np.array(fit["sampled"]["CLa"]["values"])
    cd0 = np.array(fit["sampled"]["CD0"]["values"])
    kap = np.array(fit["sampled"]["kappa"]["values"])
    np.testing.assert_allclose(CL, cla * alpha, rtol=1e-14)
    np.testing.assert_allclose(CD, cd0 + kap * cla * alpha**2, rtol=1e-14)
    M = np.random.default_rng(1).uniform(0.0, 1.8, 2000)
    a, b, c = _dymos_fit(fit["params"], M)
    CL, CD = f4.aerodynamic_coefficients(M, alpha)
    # the sech² peak of CLα (width 0.06) is the sharpest feature, and PCHIP is only
    # second-order accurate at extrema: on 0.01-Mach samples it stays within 5e-4
    # relative of the closed form there (4.5e-4 seen), far closer elsewhere. The fits
    # themselves stand for the 1969 data only to a few per cent.
    np.testing.assert_allclose(CL, a * alpha, rtol=5e-4)
    np.testing.assert_allclose(CD, b + c * a * alpha**2, rtol=5e-4)


def test_f4_has_no_rocket_and_mach_limit(f4, atmosphere):
    T, beta = f4.rocket_max_thrust(atmosphere(np.array([0.0, 1e4])).pressure)
    np.testing.assert_array_equal(T, 0.0)
    np.testing.assert_array_equal(beta, 0.0)
    assert not f4.has_rocket and f4.has_airbreather
    assert f4.model.mach_max == 1.8
    assert f4.mass_range == (13_000.0, 28_000.0)


# ---- ssto --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ssto_json(reference_data):
    return json.loads((reference_data / "ssto" / "ssto.json").read_text())


def _p(table):
    return PchipInterpolator(table["axes"]["mach"], table["values"], extrapolate=False)


def test_ssto_airbreather_is_the_four_factor_product(ssto, ssto_json, atmosphere):
    """Above the low-speed blend, T_Ma = e f_st ṁ_air Isp_a g_s with ṁ_air = ρ V A_c (docs/method.md: Thrust)."""
    ab = ssto_json["airbreather"]
    f_st = ab["stoichiometric_fuel_air_ratio"]["value"]
    rng = np.random.default_rng(2)
    h = rng.uniform(10_000.0, 40_000.0, 300)
    atm = atmosphere(h)
    M = rng.uniform(3.0, 24.0, 300)
    V = M * atm.speed_of_sound
    alpha = rng.uniform(-0.01, 0.2, 300)
    capture = _p(ab["thrust_coefficient_phi_1"])(M) * V / (2 * f_st * _p(ab["isp_phi_1"])(M) * G_STANDARD)
    air = atm.density * V * capture
    e = _p(ab["equivalence_ratio_pi_a_1"])(M)
    T_ref = e * f_st * air * _p(ab["isp_pi_a_1"])(M) * G_STANDARD
    T, beta = ssto.airbreather_max_thrust(M, V, h, alpha, atm)
    np.testing.assert_allclose(T, T_ref, rtol=1e-12)   # same formula, independent interpolants
    np.testing.assert_allclose(beta, e * f_st * air, rtol=1e-12)
    # the paper's reading of the same product: T = q CT_φ1 e Isp_a / Isp_φ1
    q = 0.5 * atm.density * V**2
    np.testing.assert_allclose(T, q * _p(ab["thrust_coefficient_phi_1"])(M) * e
                               * _p(ab["isp_pi_a_1"])(M) / _p(ab["isp_phi_1"])(M), rtol=1e-12)


def test_ssto_low_speed_mode(ssto, atmosphere):
    """Below M 2 the turbojet lapse alone: sea-level static T_SLS; README: lapse 1.07 at 190 m/s, sea level."""
    atm = atmosphere(np.array([0.0, 0.0]))
    V = np.array([0.0, 190.0])
    M = V / atm.speed_of_sound
    T, beta = ssto.airbreather_max_thrust(M, V, 0.0, 0.0, atm)
    assert T[0] == pytest.approx(1.118e6, rel=1e-12)
    assert T[1] / 1.118e6 == pytest.approx(1.07, abs=0.01)  # the data README's 1.07, to its 2 digits
    np.testing.assert_allclose(beta, T / (G_STANDARD * 3600.0), rtol=1e-14)
    # at the end of the blend (M 3) the deck alone; above the engine's M 25 no thrust
    T3, _ = ssto.airbreather_max_thrust(np.array([26.0]), np.array([7000.0]), 40_000.0, 0.0, atmosphere(40_000.0))
    assert T3[0] == 0.0


def test_ssto_rocket(ssto, atmosphere):
    """RS-25 class: 2.0907 MN in vacuum, 1.668 MN at sea level (published 470 000 / 375 000 lbf)."""
    T, beta = ssto.rocket_max_thrust(np.array([101_325.0, 0.0]))
    assert T[1] == pytest.approx(2_090_664.0, rel=1e-12)
    assert T[0] == pytest.approx(1_668_083.0, rel=1e-5)  # A_e was rounded to 4.1706 m² in the data
    np.testing.assert_allclose(beta, 2_090_664.0 / (G_STANDARD * 452.3), rtol=1e-14)


def test_ssto_aero_is_pchip_of_the_data_with_the_transonic_variant(ssto, ssto_json):
    """CL, CD: PCHIP axis by axis of the data, with the variant's rows at M 1.05 and 1.2 (data README)."""
    aero = ssto_json["aerodynamics"]
    mach = list(aero["CL"]["axes"]["mach"])
    alpha = aero["CL"]["axes"]["alpha"]
    cl = np.array(aero["CL"]["values"])
    cd = np.array(aero["CD"]["values"])
    i09, i15 = mach.index(0.9), mach.index(1.5)
    rows_m, rows_cl, rows_cd = [], [], []
    for m_new in (1.05, 1.2):
        w = (m_new - 0.9) / (1.5 - 0.9)
        rows_m.append(m_new)
        rows_cl.append((1 - w) * cl[i09] + w * cl[i15])
        rows_cd.append(cd[i15])
    m_all = np.array(mach[:i15] + rows_m + mach[i15:])
    cl_all = np.vstack([cl[:i15], rows_cl, cl[i15:]])
    cd_all = np.vstack([cd[:i15], rows_cd, cd[i15:]])
    rng = np.random.default_rng(4)
    M = rng.uniform(0.0, 25.0, 3000)
    A = rng.uniform(alpha[0], alpha[-1], 3000)
    CL, CD = ssto.aerodynamic_coefficients(M, A)
    # the variant's CL rows were rounded to 12 digits in the vehicle file
    np.testing.assert_allclose(CL, RegularGridInterpolator((m_all, alpha), cl_all, method="pchip")(np.c_[M, A]),
                               rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(CD, RegularGridInterpolator((m_all, alpha), cd_all, method="pchip")(np.c_[M, A]),
                               rtol=1e-10, atol=1e-13)
    # drag divergence is complete by M 1.05 (the point of the variant)
    assert ssto.aerodynamic_coefficients(1.05, 0.0)[1] == pytest.approx(cd[i15][1], rel=1e-12)


def test_ssto_masses_and_limits(ssto):
    assert ssto.mass_range == (63_502.9, 190_000.0)
    assert ssto.default_mass == 190_000.0
    assert ssto.model.alpha_min == pytest.approx(math.radians(-1), rel=1e-4)
    assert ssto.model.q_max == pytest.approx(95_760.5)
    assert ssto.has_rocket and ssto.has_airbreather


def test_shipped_vehicles():
    assert eclimb.shipped_vehicles() == ["f4", "f4_1969", "ssto"]
    assert eclimb.DEFAULT_VEHICLE in eclimb.shipped_vehicles()


def _on_q_max(vehicle, atmosphere, mach):
    from scipy.optimize import brentq

    def excess(h):
        a = atmosphere(h)
        return 0.5 * a.density * (mach * a.speed_of_sound) ** 2 - vehicle.model.q_max

    h = brentq(excess, 0.0, 80_000.0, xtol=1e-6)
    a = atmosphere(h)
    return a, mach * a.speed_of_sound


def test_ssto_envelope_limits_bind_where_the_data_says(ssto, atmosphere):
    """Data README: on q_max the duct limit binds at about M 4.1-6.85 and heating takes over at M 12."""
    from eclimb.runtime.aerodynamics import stagnation_heating
    from eclimb.runtime.propulsion import duct_pressure

    m = ssto.model
    ratio = {}
    for mach in (3.9, 4.3, 6.6, 7.1):
        a, _ = _on_q_max(ssto, atmosphere, mach)
        ratio[mach] = float(duct_pressure(m, mach, a.pressure) / m.duct_limit)
    assert ratio[3.9] < 1.0 < ratio[4.3] and ratio[6.6] > 1.0 > ratio[7.1], ratio
    a, V = _on_q_max(ssto, atmosphere, 12.0)
    # q̇_max was chosen as the flux on q_max at M 12; 1 % covers the data's rounding to 1.84 MW/m²
    assert stagnation_heating(m, a.density, V) / m.heat_limit == pytest.approx(1.0, abs=0.01)


def test_envelope_formulas_closed_forms(ssto, f4):
    from eclimb.runtime.aerodynamics import stagnation_heating
    from eclimb.runtime.propulsion import duct_pressure

    m = ssto.model
    # below the ψ cap the compression is the isentropic-with-efficiency relation; at M 0 no compression
    assert duct_pressure(m, 0.0, 1000.0) == pytest.approx(1000.0, rel=1e-15)
    psi = 1.0 + 0.2 * 9.0
    assert duct_pressure(m, 3.0, 1000.0) == pytest.approx(1000.0 * (psi / (psi * 0.1 + 0.9)) ** 3.5, rel=1e-14)
    # above the cap ψ = 7 whatever the Mach number
    assert duct_pressure(m, 20.0, 1000.0) == duct_pressure(m, 10.0, 1000.0)
    assert stagnation_heating(m, 0.3, 1000.0) == pytest.approx(1.7415e-4 * np.sqrt(0.3 / 0.3) * 1e9, rel=1e-14)
    # the F-4 has no envelope limits: infinite limits, zero heating
    assert f4.model.q_max == math.inf and f4.model.duct_limit == math.inf and f4.model.heat_limit == math.inf
    assert stagnation_heating(f4.model, 1.2, 500.0) == 0.0

"""Convert the project's reference data (``pipeline/reference_data``) into shipped vehicle files.

The shipped vehicles in ``runtime/vehicles/`` were made once by this module from the
JSON data sets and their READMEs (which say where every number comes from); the
project owns the result. ``tests/pipeline/test_vehicle_sources.py`` re-runs the
conversion and checks the shipped files are what it gives today. Run it from a
checkout as::

    python -m eclimb.pipeline.vehicle_sources pipeline/reference_data runtime/vehicles

(``pipeline/reference_data/README.md`` says where each data set comes from.)

The decisions taken on top of the data (the ssto README's "How the project uses this
data", the F-4 source choice) are written into each file's ``[provenance]``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from eclimb.runtime.errors import OptionError

__all__ = ["convert_f4", "convert_f4_1969", "convert_ssto", "dump_toml", "write_vehicles"]


# --------------------------------------------------------------------------------------
# A small TOML writer for the vehicle documents (nested dicts, numbers, strings, lists).

def _scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise OptionError(f"cannot write non-finite number {v!r}")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    raise TypeError(f"cannot write {type(v).__name__} {v!r} as a TOML scalar")


def _inline(d: dict) -> str:
    return "{ " + ", ".join(f"{k} = {_value(v, 0)}" for k, v in d.items()) + " }"


def _value(v, indent: int) -> str:
    if isinstance(v, dict):
        return _inline(v)
    if isinstance(v, list):
        if not v:
            return "[]"
        if all(isinstance(x, list) for x in v):
            rows = ",\n".join(" " * (indent + 4) + _value(x, indent + 4) for x in v)
            return "[\n" + rows + ",\n" + " " * indent + "]"
        if all(isinstance(x, str) for x in v) and sum(len(x) for x in v) > 60:
            rows = ",\n".join(" " * (indent + 4) + _scalar(x) for x in v)
            return "[\n" + rows + ",\n" + " " * indent + "]"
        items = [_scalar(x) for x in v]
        if len(items) <= 10:
            return "[" + ", ".join(items) + "]"
        lines = [", ".join(items[i:i + 10]) for i in range(0, len(items), 10)]
        return "[\n" + ",\n".join(" " * (indent + 4) + ln for ln in lines) + ",\n" + " " * indent + "]"
    return _scalar(v)


def _is_section(v) -> bool:
    return isinstance(v, dict) and not ("value" in v and "units" in v) and not ("values" in v and "units" in v and len(v) <= 3)


def dump_toml(doc: dict, header: str = "") -> str:
    """Write a vehicle document as TOML: quantities inline, tables and groups as sections."""
    out: list[str] = [header] if header else []

    def emit(path: list[str], d: dict) -> None:
        plain = [(k, v) for k, v in d.items() if not _is_section(v)]
        subs = [(k, v) for k, v in d.items() if _is_section(v)]
        if path and (plain or not subs):
            out.append(f"\n[{'.'.join(path)}]")
        for k, v in plain:
            out.append(f"{k} = {_value(v, 0)}")
        for k, v in subs:
            emit(path + [k], v)

    emit([], doc)
    return "\n".join(out).lstrip("\n") + "\n"


# --------------------------------------------------------------------------------------
# Helpers

def _q(value: float, units: str, source: str | None = None) -> dict:
    d = {"value": float(value), "units": units}
    if source:
        d["source"] = source
    return d


def _axis(values, units: str) -> dict:
    return {"values": [float(v) for v in values], "units": units}


def _table1(src: dict, axis: str, axis_units: str, units: str, source: str | None = None) -> dict:
    t = {"axis_order": [axis], "units": units, "values": [float(v) for v in src["values"]]}
    if source:
        t["source"] = source
    t["axes"] = {axis: _axis(src["axes"][axis], axis_units)}
    return t


def _table2(axes: dict, values, units: str, source: str | None = None) -> dict:
    t = {"axis_order": list(axes), "units": units, "values": [[float(x) for x in row] for row in values]}
    if source:
        t["source"] = source
    t["axes"] = {name: _axis(v, u) for name, (v, u) in axes.items()}
    return t


def _header(name: str, origin: str) -> str:
    return (f"# eclimb vehicle file (format 1): {name}.\n"
            f"# Generated from {origin} by eclimb.pipeline.vehicle_sources; edit that module, not this file.\n"
            "# Schema: runtime/vehicles/README.md. Every quantity states its units.")


def _source(d: dict) -> str | None:
    return d.get("source")


# --------------------------------------------------------------------------------------
# SSTO

def _transonic_variant(cl: dict, cd: dict, variant: dict) -> tuple[list, list, list]:
    """Insert the variant's rows: CD equal to the M 1.5 row, CL linear between M 0.9 and 1.5."""
    mach = list(cl["axes"]["mach"])
    cl_rows = [list(r) for r in cl["values"]]
    cd_rows = [list(r) for r in cd["values"]]
    m_ref = variant["extra_rows"]["CD_equals_row_at_mach"]
    lo = max(i for i, m in enumerate(mach) if m < variant["extra_rows"]["mach"][0])
    cl_lo, cl_ref, cd_ref = cl_rows[lo], cl_rows[mach.index(m_ref)], cd_rows[mach.index(m_ref)]
    for m_new in variant["extra_rows"]["mach"]:
        k = next(i for i, m in enumerate(mach) if m > m_new)
        w = (m_new - mach[lo]) / (m_ref - mach[lo])
        # rounded to 12 significant digits: the data have 3, the rest is float noise
        cl_new = [float(f"{(1.0 - w) * a + w * b:.12g}") for a, b in zip(cl_lo, cl_ref)]
        mach.insert(k, m_new)
        cl_rows.insert(k, cl_new)
        cd_rows.insert(k, list(cd_ref))
    return mach, cl_rows, cd_rows


def convert_ssto(data: dict) -> dict:
    """The shipped ``ssto`` from ``reference_data/ssto/ssto.json`` (version 2) and its README."""
    aero, ab, rk, prop, mass, env = (data[k] for k in ("aerodynamics", "airbreather", "rocket", "propellant", "mass", "envelope"))
    variant = aero["transonic_drag_rise_variant"]
    mach, cl, cd = _transonic_variant(aero["CL"], aero["CD"], variant)
    alpha = aero["CL"]["axes"]["alpha"]
    ls = ab["low_speed_mode"]
    duct = env["duct_pressure"]
    heat = env["heating"]
    return {
        "format": "eclimb-vehicle",
        "format_version": 1,
        "name": "ssto",
        "title": "Generic dual-mode SSTO (winged-cone airframe, TBCC LH2 air-breather, RS-25-class LOX/LH2 rocket)",
        "description": data["description"],
        "provenance": {
            "converted_from": f"shared/data/ssto/ssto.json, version {data['version']} ({data['name']})",
            "sources": list(data["sources"]),
            "decisions": [
                "Transonic drag: the data set's transonic_drag_rise_variant is APPLIED (it is off by default in the data): "
                "rows at M 1.05 and 1.2 with CD equal to the M 1.5 row, CL linear between M 0.9 and 1.5. The source has no "
                "aerodynamics between M 0.9 and 1.5; this is the more physical fill, and it makes the transonic dive appear.",
                "Air-breather: version 2 of the data (low_speed_mode, a TBCC turbojet mode below M 2 blended into the "
                "TM-102610 deck over M 2-3). The version-1 file (ssto_tm102610_lowspeed.json) is not shipped.",
                "Interpolation: PCHIP in each axis for the aerodynamic tables and the 1-D engine tables, clamped at the edges.",
                "Masses: minimum = the report's burnout mass 63.5 t; maximum = default = the 190 t take-off mass "
                "(the README's 170-190 t take-off range, default 190 t).",
                "The air-breather has no thrust and no fuel flow above its deck's end (mach_max = 25).",
                "Every number marked MODELLING CHOICE in the data set has no source (see the data set's README).",
            ],
            "modelling_notes": data["notes"],
        },
        "mass": {
            "minimum": _q(mass["burnout"]["value"], "kg", _source(mass["burnout"])),
            "maximum": _q(mass["max_takeoff"]["value"], "kg", _source(mass["max_takeoff"])),
            "default": _q(mass["max_takeoff"]["value"], "kg", "default take-off mass (README: 170-190 t, default 190 t)"),
        },
        "reference": {"area": _q(data["reference"]["area"]["value"], "m^2", _source(data["reference"]["area"]))},
        "aerodynamics": {
            "model": "table",
            "interpolation": "pchip",
            "note": aero["model"] + ". " + variant["description"],
            "lift_coefficient": _table2({"mach": (mach, "1"), "alpha": (alpha, "rad")}, cl, "1",
                                        aero["CL"]["source"] + "; rows at M 1.05, 1.2 from the transonic variant"),
            "drag_coefficient": _table2({"mach": (mach, "1"), "alpha": (alpha, "rad")}, cd, "1",
                                        aero["CD"]["source"] + "; rows at M 1.05, 1.2 from the transonic variant"),
        },
        "propulsion": {
            "thrust_vector_factor": _q(prop["f_V"]["value"], "1", _source(prop["f_V"])),
            "airbreather": {
                "model": "capture_area",
                "note": ab["model"],
                "fuel": ab["fuel"],
                "fuel_density": _q(prop["rho_airbreather_fuel"]["value"], "kg/m^3", _source(prop["rho_airbreather_fuel"])),
                "fuel_capacity": _q(mass["airbreather_lh2_capacity"]["value"], "kg", _source(mass["airbreather_lh2_capacity"])),
                "thrust_offset": _q(ab["thrust_offset_zeta_a"]["value"], "rad", _source(ab["thrust_offset_zeta_a"])),
                "mach_max": _q(ab["mach_max"]["value"], "1", _source(ab["mach_max"])),
                "interpolation": "pchip",
                "stoichiometric_fuel_air_ratio": _q(ab["stoichiometric_fuel_air_ratio"]["value"], "1",
                                                    _source(ab["stoichiometric_fuel_air_ratio"])),
                "capture_area_alpha_coefficient": _q(ab["capture_area"]["alpha_dependence"]["value"], "1/rad",
                                                     ab["capture_area"]["alpha_dependence"]["source"]),
                "equivalence_ratio": _table1(ab["equivalence_ratio_pi_a_1"], "mach", "1", "1", ab["equivalence_ratio_pi_a_1"]["source"]),
                "specific_impulse": _table1(ab["isp_pi_a_1"], "mach", "1", "s", ab["isp_pi_a_1"]["source"]),
                "thrust_coefficient_phi_1": _table1(ab["thrust_coefficient_phi_1"], "mach", "1", "m^2",
                                                    ab["thrust_coefficient_phi_1"]["source"]),
                "specific_impulse_phi_1": _table1(ab["isp_phi_1"], "mach", "1", "s", ab["isp_phi_1"]["source"]),
                "low_speed_mode": {
                    "lapse": ls["model"],
                    "note": ls["lapse_source"] + " Blend: " + ls["blend"],
                    "sea_level_static_thrust": _q(ls["sea_level_static_thrust"]["value"], "N", _source(ls["sea_level_static_thrust"])),
                    "throttle_ratio": _q(ls["throttle_ratio_TR"]["value"], "1", _source(ls["throttle_ratio_TR"])),
                    "specific_impulse": _q(ls["isp"]["value"], "s", _source(ls["isp"])),
                    "mach_blend_start": _q(ls["mach_blend_start"]["value"], "1"),
                    "mach_blend_end": _q(ls["mach_blend_end"]["value"], "1"),
                    "sea_level_pressure": _q(ls["p_sl"]["value"], "Pa"),
                    "sea_level_temperature": _q(ls["T_sl"]["value"], "K"),
                },
            },
            "rocket": {
                "model": "vacuum_thrust",
                "note": rk["model"],
                "propellant": rk["propellants"],
                "propellant_density": _q(prop["rho_rocket_net"]["value"], "kg/m^3", _source(prop["rho_rocket_net"])),
                "propellant_capacity": _q(mass["rocket_propellant_capacity"]["value"], "kg", _source(mass["rocket_propellant_capacity"])),
                "vacuum_thrust": _q(rk["vacuum_thrust"]["value"], "N", _source(rk["vacuum_thrust"])),
                "vacuum_specific_impulse": _q(rk["vacuum_isp"]["value"], "s", _source(rk["vacuum_isp"])),
                "nozzle_exit_area": _q(rk["nozzle_exit_area"]["value"], "m^2", _source(rk["nozzle_exit_area"])),
                "thrust_offset": _q(rk["thrust_offset_zeta_r"]["value"], "rad", _source(rk["thrust_offset_zeta_r"])),
            },
        },
        "limits": {
            "alpha_min": _q(env["alpha_min"]["value"], "rad", _source(env["alpha_min"])),
            "alpha_max": _q(env["alpha_max"]["value"], "rad", _source(env["alpha_max"])),
            "load_factor_min": _q(env["load_factor_min"]["value"], "1", _source(env["load_factor_min"])),
            "load_factor_max": _q(env["load_factor_max"]["value"], "1", _source(env["load_factor_max"])),
            "altitude_max": _q(env["h_max"]["value"], "m", _source(env["h_max"])),
        },
        "envelope": {
            "q_max": _q(env["q_max"]["value"], "Pa", _source(env["q_max"])),
            "q_min_airbreather": {**_q(env["q_min_airbreather"]["value"], "Pa", _source(env["q_min_airbreather"])),
                                  "applies_from_mach": float(env["q_min_airbreather"]["applies_from_mach"])},
            "duct_pressure": {
                "model": duct["model"],
                "limit": _q(duct["p3_max"]["value"], "Pa", _source(duct["p3_max"])),
                "psi_max": _q(duct["psi_max"]["value"], "1"),
                "compression_efficiency": _q(duct["eta_c"]["value"], "1"),
                "heat_capacity_ratio": _q(duct["gamma"]["value"], "1"),
            },
            "heating": {
                "model": heat["model"],
                "sutton_graves_constant": _q(heat["k"]["value"], "kg^0.5/m", _source(heat["k"])),
                "nose_radius": _q(heat["nose_radius"]["value"], "m", _source(heat["nose_radius"])),
                "limit": _q(heat["qdot_max"]["value"], "W/m^2", _source(heat["qdot_max"])),
            },
        },
    }


# --------------------------------------------------------------------------------------
# F-4

_F4_MASS = {
    "minimum": (13000.0, "MODELLING CHOICE: about the F-4E's empty mass (13.8 t), rounded down"),
    "maximum": (28000.0, "MODELLING CHOICE: about the F-4E's maximum take-off mass (28.0 t)"),
}
_F4_FUEL = (770.0, "MODELLING CHOICE: JP-4, mid-range of its specified 751-802 kg/m^3 at 15 C (the sources give no density)")
_F4_LOAD = ((-3.0, "MODELLING CHOICE: the F-4's published symmetric limit of about -3 g (the Bryson problem has none)"),
            (7.33, "MODELLING CHOICE: the F-4's published symmetric limit of +7.33 g at basic design mass"))


def _f4_common(data: dict, name: str, title: str, alpha_key: str, decisions: list[str]) -> dict:
    alpha = data[alpha_key]
    return {
        "format": "eclimb-vehicle",
        "format_version": 1,
        "name": name,
        "title": title,
        "description": data["name"] + ". " + data["notes"]["aero_model"] + " " + data["notes"]["thrust_model"],
        "provenance": {
            "converted_from": "shared/data/f4/f4.json",
            "sources": [data["source"]],
            "decisions": decisions,
            "gravity_note": data["notes"]["gravity"],
        },
        "mass": {
            "minimum": _q(_F4_MASS["minimum"][0], "kg", _F4_MASS["minimum"][1]),
            "maximum": _q(_F4_MASS["maximum"][0], "kg", _F4_MASS["maximum"][1]),
            "default": _q(data["initial_mass_dymos"]["value"], "kg", "initial mass of the Dymos minimum-time-to-climb problem (41 955 lb)"),
        },
        "reference": {"area": _q(data["reference_area"]["value"], "m^2", "530 ft^2, both sources")},
        "limits": {
            "alpha_min": _q(alpha["lower"], "rad", alpha.get("note", alpha_key)),
            "alpha_max": _q(alpha["upper"], "rad", alpha.get("note", alpha_key)),
            "load_factor_min": _q(_F4_LOAD[0][0], "1", _F4_LOAD[0][1]),
            "load_factor_max": _q(_F4_LOAD[1][0], "1", _F4_LOAD[1][1]),
            "altitude_max": _q(21336.0, "m", "top of the thrust table (70 000 ft)"),
            "mach_max": _q(1.8, "1", "end of the thrust table: a hard vehicle limit (the Dymos path constraint M <= 1.8)"),
        },
    }


def _f4_airbreather(data: dict, thrust_key: str, note: str) -> dict:
    t = data[thrust_key]
    return {
        "model": "thrust_table",
        "note": data["notes"]["thrust_model"] + " " + note,
        "fuel": "JP-4",
        "fuel_density": _q(_F4_FUEL[0], "kg/m^3", _F4_FUEL[1]),
        "thrust_offset": _q(0.0, "rad", "thrust along the body x-axis (both sources)"),
        "interpolation": "cubic",
        "extrapolate": True,
        "specific_impulse": _q(data["specific_impulse"]["value"], "s", data["specific_impulse"]["note"]),
        "maximum_thrust": _table2({"mach": (t["axes"]["mach"], "1"), "altitude": (t["axes"]["altitude"], "m")},
                                  t["values"], "N", t["note"]),
    }


def convert_f4(data: dict) -> dict:
    """The shipped ``f4``: Bryson's F-4 as Dymos tabulates it (fits and 10 x 10 thrust)."""
    fit = data["aero_dymos_fit"]
    s = fit["sampled"]
    doc = _f4_common(data, "f4", "F-4 Phantom (two J79), Bryson minimum-time-to-climb, Dymos tabulation", "alpha_limits_dymos", [
        "Aerodynamics: the Dymos closed-form fits (Bryson 1999), taken as their samples every 0.01 Mach on 0-2 "
        "and interpolated by PCHIP (within 1e-6 of the closed forms).",
        "Thrust: the Dymos 10 x 10 full-throttle table, interpolated by a tensor-product not-a-knot cubic spline "
        "with extrapolation on, as Dymos's 'cubic' structured metamodel does. Negative table thrust is clipped to 0.",
        "Angle of attack within +/-8 deg (the Dymos bounds); Mach <= 1.8 is a hard vehicle limit (the table's end).",
        "Mass range: about the F-4E's empty to maximum take-off mass; default the Dymos initial mass.",
        "Fuel density and load-factor limits are MODELLING CHOICES (not part of the problem).",
    ])
    doc["aerodynamics"] = {
        "model": "polar",
        "interpolation": "pchip",
        "note": fit["note"],
        "lift_curve_slope": _table1(s["CLa"], "mach", "1", "1/rad", "Dymos fit: " + fit["CLa"]["M_lt_1.15"] + " | " + fit["CLa"]["M_ge_1.15"]),
        "zero_lift_drag": _table1(s["CD0"], "mach", "1", "1", "Dymos fit: " + fit["CD0"]["M_lt_1.15"] + " | " + fit["CD0"]["M_ge_1.15"]),
        "induced_drag_factor": _table1(s["kappa"], "mach", "1", "1", "Dymos fit: " + fit["kappa"]["M_lt_1.15"] + " | " + fit["kappa"]["M_ge_1.15"]),
    }
    doc["propulsion"] = {"thrust_vector_factor": _q(1.0, "1", "thrust components handled by cos/sin(alpha)"),
                         "airbreather": _f4_airbreather(data, "thrust_dymos", data["notes"]["interpolation_dymos"])}
    return doc


def convert_f4_1969(data: dict) -> dict:
    """Variant ``f4_1969``: the 1969 aerodynamic and thrust tables as GPOPS-II uses them."""
    a = data["aero_bryson1969"]
    doc = _f4_common(data, "f4_1969", "F-4 Phantom (two J79), Bryson-Desai-Hoffman 1969 tables (GPOPS-II)", "alpha_limits_gpops", [
        "Aerodynamics: the 1969 9-point tables CLa, CD0, kappa, interpolated by PCHIP (GPOPS-II uses piecewise "
        "polynomials from a file that is not public; PCHIP is this project's choice).",
        "Thrust: the 1969 table with GPOPS-II's filled-in entries, tensor-product not-a-knot cubic spline "
        "(MATLAB interp2 'spline'), extrapolation on. Negative thrust is clipped to 0.",
        "Angle of attack within +/-45 deg (the GPOPS-II bounds); Mach <= 1.8 is a hard vehicle limit.",
        "Mass range, fuel density and load-factor limits as the f4 vehicle.",
    ])
    doc["aerodynamics"] = {
        "model": "polar",
        "interpolation": "pchip",
        "note": a["note"],
        "lift_curve_slope": _table1(a["CLa"], "mach", "1", "1/rad", "Bryson, Desai & Hoffman 1969"),
        "zero_lift_drag": _table1(a["CD0"], "mach", "1", "1", "Bryson, Desai & Hoffman 1969"),
        "induced_drag_factor": _table1(a["kappa"], "mach", "1", "1", "Bryson, Desai & Hoffman 1969 (GPOPS-II: eta)"),
    }
    doc["propulsion"] = {"thrust_vector_factor": _q(1.0, "1", "thrust components handled by cos/sin(alpha)"),
                         "airbreather": _f4_airbreather(data, "thrust_bryson1969", data["notes"]["interpolation_gpops"])}
    return doc


def write_vehicles(shared_data: str | Path, out_dir: str | Path) -> dict[str, str]:
    """Convert every vehicle; return {name: TOML text} and write ``out_dir/NAME.toml`` if given."""
    shared_data = Path(shared_data)
    f4 = json.loads((shared_data / "f4" / "f4.json").read_text(encoding="utf-8"))
    ssto = json.loads((shared_data / "ssto" / "ssto.json").read_text(encoding="utf-8"))
    docs = {
        "f4": (convert_f4(f4), "shared/data/f4/f4.json"),
        "f4_1969": (convert_f4_1969(f4), "shared/data/f4/f4.json"),
        "ssto": (convert_ssto(ssto), "shared/data/ssto/ssto.json"),
    }
    texts = {name: dump_toml(doc, _header(name, origin)) for name, (doc, origin) in docs.items()}
    if out_dir is not None:
        out_dir = Path(out_dir)
        for name, text in texts.items():
            tmp = out_dir / f".{name}.toml.tmp"
            tmp.write_text(text, encoding="utf-8")
            tmp.replace(out_dir / f"{name}.toml")
    return texts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("shared_data", help="the reference data folder (holds f4/ and ssto/): pipeline/reference_data")
    parser.add_argument("out_dir", help="where to write NAME.toml (runtime/vehicles)")
    args = parser.parse_args(argv)
    for name in write_vehicles(args.shared_data, args.out_dir):
        print(f"wrote {Path(args.out_dir) / (name + '.toml')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The ``eclimb`` command line.

argparse (standard library) is enough for a handful of subcommands and adds no
dependency. Errors in the user's input are one line on stderr and exit status 2;
``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Sequence

from eclimb import DEFAULT_VEHICLE, __version__
from eclimb.runtime.vehicle import Vehicle, load_vehicle, shipped_vehicles


def _modes(v: Vehicle) -> str:
    prop = v.content["propulsion"]
    modes = []
    if prop["airbreather"] is not None:
        modes.append(f"air-breather ({prop['airbreather']['fuel']}, {prop['airbreather']['model']})")
    if prop["rocket"] is not None:
        modes.append(f"rocket ({prop['rocket']['propellant']})")
    return " + ".join(modes)


def _fmt(x: float | None, unit: str = "", scale: float = 1.0, digits: int = 6) -> str:
    if x is None or (isinstance(x, float) and math.isinf(x)):
        return "none"
    return f"{x / scale:.{digits}g}{(' ' + unit) if unit else ''}"


def cmd_vehicles(args: argparse.Namespace) -> int:
    for name in shipped_vehicles():
        v = load_vehicle(name)
        lo, hi = v.mass_range
        default = "  [default]" if name == DEFAULT_VEHICLE else ""
        print(f"{name:<9} {v.title} | {_modes(v)} | mass {lo / 1000:g}-{hi / 1000:g} t{default}")
    return 0


def cmd_vehicle_show(args: argparse.Namespace) -> int:
    v = load_vehicle(args.vehicle)
    c = v.content
    deg = math.pi / 180.0
    lines = [
        f"vehicle     {v.name}: {v.title}",
        f"file        {v.source}",
        f"sha256      {v.sha256}",
        "",
        "masses",
        f"  minimum   {_fmt(c['mass']['minimum'], 'kg')}",
        f"  maximum   {_fmt(c['mass']['maximum'], 'kg')}",
        f"  default   {_fmt(c['mass']['default'], 'kg')}",
        f"  reference area {_fmt(c['reference']['area'], 'm^2')}",
        "",
        "propulsion modes",
    ]
    ab = c["propulsion"]["airbreather"]
    rk = c["propulsion"]["rocket"]
    if ab is not None:
        lines.append(f"  air-breather  model {ab['model']}, fuel {ab['fuel']} at {_fmt(ab['fuel_density'], 'kg/m^3')}, "
                     f"capacity {_fmt(ab['fuel_capacity'], 'kg')}, Mach limit {_fmt(ab['mach_max'])}")
        if ab["model"] == "thrust_table":
            lines.append(f"                Isp {_fmt(ab['specific_impulse'], 's')}, thrust table {ab['interpolation']}"
                         f"{' with extrapolation' if ab['extrapolate'] else ''}")
        elif ab["low_speed_mode"] is not None:
            ls = ab["low_speed_mode"]
            lines.append(f"                low-speed mode T_SLS {_fmt(ls['sea_level_static_thrust'], 'MN', 1e6)}, "
                         f"Isp {_fmt(ls['specific_impulse'], 's')}, blended over Mach "
                         f"{ls['mach_blend_start']:g}-{ls['mach_blend_end']:g}")
    else:
        lines.append("  air-breather  none")
    if rk is not None:
        lines.append(f"  rocket        {rk['propellant']} at {_fmt(rk['propellant_density'], 'kg/m^3')}, "
                     f"T_vac {_fmt(rk['vacuum_thrust'], 'MN', 1e6)}, Isp_vac {_fmt(rk['vacuum_specific_impulse'], 's')}, "
                     f"exit area {_fmt(rk['nozzle_exit_area'], 'm^2')}, capacity {_fmt(rk['propellant_capacity'], 'kg')}")
    else:
        lines.append("  rocket        none")
    lim = c["limits"]
    env = c["envelope"]
    lines += [
        "",
        "limits and envelope",
        f"  angle of attack  {lim['alpha_min'] / deg:.4g} to {lim['alpha_max'] / deg:.4g} deg",
        f"  load factor      {lim['load_factor_min']:g} to {lim['load_factor_max']:g}",
        f"  altitude max     {_fmt(lim['altitude_max'], 'm')}",
        f"  Mach max         {_fmt(lim['mach_max'])}",
        f"  q max            {_fmt(env['q_max'], 'kPa', 1e3)}",
    ]
    qmin = env["q_min_airbreather"]
    lines.append("  q min            " + ("none" if qmin is None else
                 f"{qmin['value'] / 1e3:.5g} kPa (air-breather, from Mach {qmin['applies_from_mach']:g})"))
    duct = env["duct_pressure"]
    lines.append("  duct pressure    " + ("none" if duct is None else f"{duct['limit'] / 1e3:.5g} kPa (air-breather)"))
    heat = env["heating"]
    lines.append("  heating          " + ("none" if heat is None else
                 f"{heat['limit'] / 1e6:.4g} MW/m^2 (Sutton-Graves, nose radius {heat['nose_radius']:g} m)"))
    lines += ["", "tables (axis: first .. last, points)"]
    for table, axis, first, last, n in v.table_ranges():
        lines.append(f"  {table:<48} {axis:<9} {first:>10.5g} .. {last:<10.5g} {n:>4}")
    print("\n".join(lines))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="eclimb", description="Energy-state ascent guidance tables and flights.")
    parser.add_argument("--version", action="version", version=f"eclimb {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    p = sub.add_parser("vehicles", help="list the shipped vehicles, one line each")
    p.set_defaults(func=cmd_vehicles)
    p = sub.add_parser("vehicle", help="inspect a vehicle")
    vsub = p.add_subparsers(dest="vehicle_command", metavar="ACTION")
    vsub.required = True
    show = vsub.add_parser("show", help="masses, propulsion modes, envelope limits and table ranges of a vehicle")
    show.add_argument("vehicle", metavar="NAME_OR_PATH", help="a shipped vehicle's name or a vehicle file")
    show.set_defaults(func=cmd_vehicle_show)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eclimb`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as exc:
        if args.debug:
            raise
        print(f"eclimb: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())

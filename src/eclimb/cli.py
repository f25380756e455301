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

from eclimb import DEFAULT_VEHICLE, EclimbError, __version__
from eclimb.runtime.errors import OptionError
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


class Terminated(BaseException):
    """SIGTERM received during a build (raised in the main thread, so that the build's
    worker processes and temporary file are cleaned up on the way out)."""


class _terminate_as_exception:
    """While a build runs, SIGTERM raises :class:`Terminated` (in the main thread only;
    elsewhere nothing changes). The previous handler comes back afterwards."""

    def __enter__(self):
        import signal
        import threading

        self.previous = None
        if threading.current_thread() is threading.main_thread():
            def handler(signum, frame):
                raise Terminated()

            self.previous = signal.signal(signal.SIGTERM, handler)
        return self

    def __exit__(self, *exc):
        import signal

        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)
        return False


def cmd_build(args: argparse.Namespace) -> int:
    from pathlib import Path

    from eclimb.pipeline.build import build_table, check_table_path, write_table

    # the output is checked before the build, which takes minutes: .nc, not a directory,
    # in a folder that exists and is writable
    out = check_table_path(Path(args.out) if args.out else Path(f"{Path(args.vehicle).stem}.nc"))
    with _terminate_as_exception():
        ds = build_table(args.vehicle, objective=args.objective, energy=args.energy, mass=args.mass, K=args.K,
                         flat_earth=True if args.flat_earth else None, latitude=args.latitude,
                         azimuth=args.azimuth, quick=args.quick, scheduler=args.scheduler,
                         local_scheduler=args.local_scheduler, progress=False if args.quiet else None,
                         require_flyable=True)
        ds.attrs["history"] += f"; command: eclimb {' '.join(args.argv)}"
        write_table(ds, out)
    if not args.quiet:
        print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB): {ds.sizes['energy']} energies x "
              f"{ds.sizes['mass']} masses x {ds.sizes['K']} K, {int(ds.jump_count.max())} jumps at most per column")
    return 0


def _printable(text) -> str:
    """Text from a table as info prints it: control and formatting characters (escape
    sequences, newlines, carriage returns, bidirectional overrides, line separators)
    shown escaped as repr shows them (``\\x1b``, ``\\n``, ``\\u202e``), so that a table
    can neither clear the screen nor forge lines; other characters as they are."""
    import unicodedata

    out = []
    for c in str(text):
        if unicodedata.category(c)[0] in "CZ" and c != " ":  # Cc Cf Cs Co Cn, Zl Zp Zs (but the space)
            r = repr(c)[1:-1]
            out.append(r if r.startswith("\\") else f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return "".join(out)


def cmd_info(args: argparse.Namespace) -> int:
    import json

    from eclimb.runtime.table import open_table

    ds = open_table(args.table)  # checked: the attributes read below have their types and values
    cfg = json.loads(ds.attrs["build_config"])
    a = ds.attrs
    e, m, k = ds["energy"].values, ds["mass"].values, ds["K"].values
    text = _printable

    def number(value, fmt):
        return "?" if value is None else format(value, fmt)

    if a["earth_model"] == "flat":  # the attributes a flight reads (open_table checked build_config agrees)
        where = "flat Earth"
    else:
        earth = cfg.get("earth") if isinstance(cfg.get("earth"), dict) else {}
        lat, az = a.get("latitude_deg", earth.get("latitude_deg")), a.get("azimuth_deg", earth.get("azimuth_deg"))
        where = (f"spherical rotating Earth, launch latitude {number(lat, 'g')} deg, azimuth {number(az, 'g')} deg"
                 f" (Omega_gamma {float(a['omega_gamma']):.6g} rad/s)")
    lines = [
        f"table       {text(a['path'])}",
        f"vehicle     {text(a['vehicle'])} (sha256 {text(a['vehicle_sha256'][:16])}...)",
        f"objective   {text(a['objective'])}",
        f"earth       {where}",
        f"built       {text(a.get('history', ''))}",
        f"energy      {e[0]:.6g} .. {e[-1]:.6g} m, {e.size} points ({text(cfg.get('energy', '?'))})",
        f"mass        {m[0]:.6g} .. {m[-1]:.6g} kg, {m.size} points ({text(cfg.get('mass', '?'))})",
        f"K           {k[0]:.6g} .. {k[-1]:.6g} kg/m^3, {k.size} points ({text(cfg.get('K', '?'))})",
        f"valid       {100 * float(ds.valid.isel(branch=0).mean()):.1f} % of (energy, mass, K) have a feasible optimum",
        "jumps at K = {:g} (E bar, h1 -> h2, kind):".format(k[0]),
    ]
    kinds = {1: "dive", 2: "climb"}
    for j, mass in enumerate(m):
        slots = [i for i in range(ds.sizes["jump"]) if math.isfinite(ds.jump_E.values[i, j, 0])]
        slots.sort(key=lambda i: ds.jump_E.values[i, j, 0])
        def best(i):
            n1, n2 = ds.best_n1.values[i, j, 0], ds.best_n2.values[i, j, 0]
            return f", flown best with n1 {n1:g}, n2 {n2:g}" if math.isfinite(n1) else ", no pair flies it"

        items = [f"{ds.jump_E.values[i, j, 0] / 1e3:.4g} km: {ds.jump_h1.values[i, j, 0] / 1e3:.3g} -> "
                 f"{ds.jump_h2.values[i, j, 0] / 1e3:.3g} km {kinds.get(int(ds.jump_kind.values[i, j, 0]), '?')}"
                 f"{best(i)}" for i in slots]
        lines.append(f"  {mass:>10.6g} kg  " + ("; ".join(items) if items else "none"))
    lines.append(f"settings    {text(json.dumps(cfg.get('settings', {}), sort_keys=True))}")
    print("\n".join(lines))
    return 0


def _write_csv(ds, path) -> None:
    """A Dataset's variables along its one dimension as CSV: the summary and the legend as
    ``#`` lines, a ``name (units)`` header row (as Aviary's data files), text columns
    (phase labels, a closure's status) last (:func:`eclimb.runtime.outputs.write_csv`)."""
    from eclimb.runtime.outputs import write_csv

    write_csv(ds, path)


def _record_command(ds, args: argparse.Namespace) -> None:
    """``ds``'s ``history``: now, and the command line that wrote it."""
    import shlex

    from eclimb.runtime.outputs import cf_attributes

    ds.attrs["history"] = cf_attributes("", f"eclimb {shlex.join(args.argv)}")["history"]


def _check_outputs(out, plot) -> None:
    """Refuse an output in a missing folder, and --plot without matplotlib, before work starts."""
    from pathlib import Path

    if out is not None and out.suffix not in (".nc", ".csv"):
        raise OptionError(f"--out {str(out)!r}: expected a .nc or .csv file")
    for opt, path in (("--out", out), ("--plot", plot)):
        if path is not None and not (path.parent if str(path.parent) else Path(".")).is_dir():
            raise OptionError(f"{opt} {str(path)!r}: folder {str(path.parent)!r} does not exist")
    if plot is not None:
        import importlib.util

        if importlib.util.find_spec("matplotlib") is None:
            raise OptionError("--plot needs matplotlib: pip install 'eclimb[plot]'")


def _write_outputs(ds, out, plot, draw) -> list[str]:
    """Write ``ds`` to ``out`` (.nc or .csv) and ``draw(path, format)`` to ``plot``, each
    through :func:`~eclimb.runtime.atomic.atomic_write` (whole or not at all, with the mode
    the umask implies). Returns the "wrote" lines."""
    from eclimb.runtime.atomic import atomic_write

    lines = []
    if out is not None:
        atomic_write(out, (lambda tmp: _write_csv(ds, tmp)) if out.suffix == ".csv" else ds.to_netcdf)
        lines.append(f"wrote       {out}")
    if plot is not None:
        atomic_write(plot, lambda tmp: draw(tmp, plot.suffix[1:] or "png"))
        lines.append(f"wrote       {plot}")
    return lines


#: ``eclimb fly``'s overrides of the mission: (the name, its metavar, what it sets).
FLY_OVERRIDES = (("mass", "KG", "start mass"), ("K", "KG_M3", "fuel-volume weight K"),
                 ("altitude", "M", "start altitude"), ("speed", "M_S", "start speed"),
                 ("end_energy", "M", "end: this energy height"), ("end_orbit_altitude", "M", "end: a circular orbit"),
                 ("end_altitude", "M", "end: a target point at this altitude (with --end-speed or --end-mach, or the "
                  "mission's own target speed)"), ("end_speed", "M_S", "... at this speed"),
                 ("end_mach", "MACH", "... at this Mach number"))


def _override_grids(args: argparse.Namespace) -> dict:
    """The overrides given, each as its grid (a one-value grid sets the field)."""
    from eclimb.pipeline.grids import parse_grid

    return {name: parse_grid(getattr(args, name), name.replace("_", "-"))
            for name, _, _ in FLY_OVERRIDES if getattr(args, name) is not None}


def _fly_study(args: argparse.Namespace, guidance, grids: dict, out, plot) -> int:
    """``eclimb fly`` with a grid on some overrides: every combination flown, one line each."""
    from eclimb.runtime.study import fly_study, option, study_points

    if plot is not None:
        points = math.prod(g.size for g in grids.values())
        raise OptionError(f"--plot {str(plot)!r}: draws one flight; a study flies {points}"
                          " points (write them with --out, or give each option one value)")
    if args.trajectories and out is not None and out.suffix == ".csv":
        raise OptionError(f"--out {str(out)!r} with --trajectories: a CSV file holds one row per point; "
                          "write the trajectories to a .nc file")
    swept = {k: v for k, v in grids.items() if v.size > 1}
    ds = fly_study(guidance, args.mission, args.n1, args.n2, transitions=args.transitions, scheduler=args.scheduler,
                   trajectories=args.trajectories, **{k: (v if v.size > 1 else float(v[0])) for k, v in grids.items()})
    _record_command(ds, args)
    points = study_points(ds)
    status = [str(x) for x in points.status.values]
    errors = list(dict.fromkeys(x for x in status if x.startswith("error: ")))
    fixed = " ".join(f"{option(k)} {float(v[0]):g}" for k, v in grids.items() if v.size == 1)
    cost_units = ds["cost"].attrs.get("units", "")
    lines = [f"mission     {ds.attrs['mission']}{(' with ' + fixed) if fixed else ''}",
             f"vehicle     {ds.attrs['vehicle']} (table {guidance.table.attrs['path']}, objective "
             f"{ds.attrs['objective']})",
             f"study       {' x '.join(f'{option(k)} ({v.size})' for k, v in swept.items())} = {len(status)} points: "
             f"{status.count('ok')} ok",
             ""]
    width = {k: max(len(option(k)) + 2, 10) for k in swept}
    head = "".join(f"{option(k):>{width[k]}}" for k in swept)
    lines.append(f"{head} {'time s':>9} {'fuel kg':>10} {'cost ' + cost_units:>11} {'E-S cost':>11}  status")
    for i, st in enumerate(status):
        row = "".join(f"{float(points[k].values[i]):>{width[k]}.6g}" for k in swept)
        shown = f"error [{errors.index(st) + 1}]" if st in errors else st
        lines.append(f"{row} {float(points.final_time.values[i]):>9.2f} {float(points.fuel_used.values[i]):>10.1f} "
                     f"{float(points.cost.values[i]):>11.6g} {float(points.energy_state_cost.values[i]):>11.6g}  {shown}")
    for j, text in enumerate(errors):
        lines.append(f"[{j + 1}] {text}")
    lines += _write_outputs(points if out is not None and out.suffix == ".csv" else ds, out, None, None)
    print("\n".join(lines))
    return 0 if all(x == "ok" for x in status) else 1


def cmd_fly(args: argparse.Namespace) -> int:
    from pathlib import Path

    from eclimb.runtime.flight import fly
    from eclimb.runtime.guide import Guidance

    out = Path(args.out) if args.out else None
    plot = Path(args.plot) if args.plot else None
    _check_outputs(out, plot)
    if args.transitions == "track" and (args.n1 is not None or args.n2 is not None):
        raise OptionError("--n1/--n2 with --transitions track: tracking flies no transition; "
                          "drop --n1/--n2 or use --transitions auto/table")
    grids = _override_grids(args)
    guidance = Guidance(args.table, vehicle=args.vehicle)
    if any(v.size > 1 for v in grids.values()):
        return _fly_study(args, guidance, grids, out, plot)
    ds = fly(guidance, args.mission, args.n1, args.n2, transitions=args.transitions,
             **{k: float(v[0]) for k, v in grids.items()})
    _record_command(ds, args)
    a = ds.attrs
    lines = [f"mission     {a['mission']}",
             f"vehicle     {a['vehicle']} (table {guidance.table.attrs['path']}, objective {a['objective']}, K {a['K']:g})",
             f"status      {a['status']}",
             f"time        {a['final_time']:.2f} s (energy-state path: {a['energy_state_time']:.2f} s)",
             f"fuel        {a['fuel_used']:.1f} kg, {a['fuel_volume_used']:.3f} m^3 "
             f"(energy-state path: {a['energy_state_fuel']:.1f} kg)",
             f"cost        {a['cost']:.6g} {a['cost_units']} (energy-state path: {a['energy_state_cost']:.6g} "
             f"{a['cost_units']})",
             f"transitions {a['transitions_flown']} flown, {a['jumps_tracked_through']} jump(s) tracked through "
             f"({a['transitions']})"]
    for key in sorted(k for k in a if k.startswith(("end_error", "insertion")) and not k.endswith("_units")):
        unit = "deg" if "angle" in key else ("m/s" if "speed" in key else "m")
        value = math.degrees(a[key]) if unit == "deg" else a[key]
        lines.append(f"{key:<11} {value:.4g} {unit}" if len(key) < 12 else f"{key} {value:.4g} {unit}")
    if a["out_of_table"]:
        lines.append(f"warning     left the table's range at t = {a['out_of_table_time']:.1f} s "
                     f"(E = {a['out_of_table_energy']:.0f} m)")

    def draw(path, format):
        from eclimb.runtime.plot import plot_flight

        plot_flight(ds, guidance, path, format)

    lines += _write_outputs(ds, out, plot, draw)
    print("\n".join(lines))
    return 0 if a["status"] == "ok" else 1


def cmd_close(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np

    from eclimb.pipeline.grids import parse_grid
    from eclimb.runtime.guide import Guidance
    from eclimb.runtime.sizing import close_vehicle, load_sizing

    out = Path(args.out) if args.out else None
    plot = Path(args.plot) if args.plot else None
    _check_outputs(out, plot)
    guidance = Guidance(args.table, vehicle=args.vehicle)
    name = guidance.table.attrs["vehicle"]
    sizing = load_sizing(args.sizing if args.sizing else name)
    K = guidance.table["K"].values if args.K is None else parse_grid(args.K, "K")
    payload = sizing.reference_payload_mass if args.payload_mass is None else args.payload_mass
    volume = sizing.reference_payload_volume if args.payload_volume is None else args.payload_volume
    ds = close_vehicle(guidance, payload, volume, K, sizing, mission=args.mission)
    _record_command(ds, args)
    a = ds.attrs
    lines = [f"vehicle     {name} (table {guidance.table.attrs['path']}), mission {a['mission']}",
             f"sizing      {a['sizing']}: empty = {a['fixed_mass']:g} kg + {a['structure_fraction']:g} W0 "
             f"+ {a['propellant_volume_mass']:g} kg/m^3 x V_fuel + {a['payload_volume_mass']:g} kg/m^3 x V_payload",
             f"payload     {payload:g} kg, {volume:g} m^3; wing and thrust loading of {a['reference_gross_mass']:g} kg "
             f"on {a['reference_area_at_reference_mass']:g} m^2",
             "",
             f"{'K kg/m^3':>9} {'W0 kg':>10} {'empty kg':>10} {'fuel kg':>10} {'fuel m^3':>9} {'margin':>7} "
             f"{'iter':>4} {'resid. kg':>9}  status"]
    W = ds.gross_mass.values
    best = int(np.nanargmin(W)) if np.isfinite(W).any() else -1
    for i, k in enumerate(ds.K.values):
        st = str(ds.status.values[i])
        if st == "ascent_failed":
            st += f" ({ds.ascent_status.values[i]})"
        elif st == "does_not_close":
            st += " (fuel fraction >= 1 - empty fraction)"
        mark = ("  <- least W0" + (" (at the edge of the sweep)" if best in (0, W.size - 1) and W.size > 1 else "")
                if i == best else "")
        row = [ds[v].values[i] for v in ("gross_mass", "empty_mass", "fuel_mass", "fuel_volume", "closure_margin")]
        lines.append(f"{k:>9.4g} {row[0]:>10.0f} {row[1]:>10.0f} {row[2]:>10.0f} {row[3]:>9.1f} {row[4]:>7.4f} "
                     f"{int(ds.iterations.values[i]):>4} {ds.residual.values[i]:>9.1e}  {st}{mark}")
    if "ascent_failed" in ds.status.values:
        lines.append("            (an ascent that fails at this K cannot be sized with this table: "
                     "fuel_exhausted means it burns below the table's lowest mass)")
    if best >= 0 and ds.K.values[0] == 0.0 and np.isfinite(W[0]):
        lines.append(f"least W0 at K = {ds.K.values[best]:g} kg/m^3: {W[best]:.0f} kg, "
                     f"{100 * (1 - W[best] / W[0]):.1f} % below K = 0; empty mass {ds.empty_mass.values[best]:.0f} kg, "
                     f"{100 * (1 - ds.empty_mass.values[best] / ds.empty_mass.values[0]):.1f} % below K = 0")

    def draw(path, format):
        from eclimb.runtime.plot import plot_closure

        plot_closure(ds, path, format)

    lines += _write_outputs(ds, out, plot, draw)
    print("\n".join(lines))
    return 0 if best >= 0 else 1


#: Help of ``--vehicle`` (fly, close).
VEHICLE_HELP = ("the table's vehicle: a vehicle file or a shipped name (default: the file the table was built "
                "from, if unchanged, else the shipped vehicle of the table's name)")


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
    p = sub.add_parser("build", help="build the energy-state table of a vehicle (dask)")
    p.add_argument("vehicle", metavar="VEHICLE", help="a shipped vehicle's name or a vehicle file")
    p.add_argument("--objective", choices=("fuel", "time"), help="default per vehicle (f4: time, ssto: fuel)")
    p.add_argument("--energy", metavar="START:STOP:N", help="energy grid [m] (START:STOP:N[:log] or a list)")
    p.add_argument("--mass", metavar="START:STOP:N", help="mass grid [kg]")
    p.add_argument("--K", metavar="START:STOP:N", help="fuel-volume weight grid [kg/m^3]")
    p.add_argument("--out", metavar="PATH", help="output netCDF file (default VEHICLE.nc here)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this dask.distributed scheduler")
    p.add_argument("--local-scheduler", choices=("processes", "threads", "synchronous"), default="processes",
                   help="local dask scheduler when no --scheduler is given (default processes)")
    p.add_argument("--quick", action="store_true", help="a coarse grid for tests and demos")
    p.add_argument("--flat-earth", action="store_true", help="flat Earth (R -> infinity, g = g_s)")
    p.add_argument("--latitude", type=float, metavar="DEG", help="launch latitude of the rotating Earth (default 0)")
    p.add_argument("--azimuth", type=float, metavar="DEG", help="launch azimuth from north (default 90, east)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    p.set_defaults(func=cmd_build)
    p = sub.add_parser("info", help="what a table holds and how it was built")
    p.add_argument("table", metavar="TABLE", help="a table file, or a shipped vehicle's name")
    p.set_defaults(func=cmd_info)
    p = sub.add_parser("fly", help="fly a mission with a table on the full equations and print its summary")
    p.add_argument("table", metavar="TABLE_OR_VEHICLE", help="a table file, or a shipped vehicle's name")
    p.add_argument("--mission", metavar="FILE", help="a mission file (default: the vehicle's shipped mission)")
    p.add_argument("--out", metavar="PATH", help="write the trajectory (.nc or .csv)")
    p.add_argument("--plot", metavar="PNG", help="draw altitude against Mach and the throttles (needs matplotlib)")
    p.add_argument("--n1", type=float, help="fly every transition with this first load factor (with --n2)")
    p.add_argument("--n2", type=float, help="... and this second one")
    p.add_argument("--transitions", choices=("auto", "table", "track"), default="auto",
                   help="fly the tabulated transitions, or track through every jump (default auto)")
    p.add_argument("--vehicle", metavar="NAME_OR_PATH", help=VEHICLE_HELP)
    for name, metavar, what in FLY_OVERRIDES:
        p.add_argument("--" + name.replace("_", "-"), dest=name, metavar=metavar,
                       help=f"override the mission's {what}; a grid (START:STOP:N[:log] or a,b,c) flies a study")
    p.add_argument("--trajectories", action="store_true", help="a study: keep each point's trajectory (.nc)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a study: fly its points on this dask.distributed scheduler")
    p.set_defaults(func=cmd_fly)
    p = sub.add_parser("close", help="size the vehicle around a payload at each K and print W0 and the empty mass")
    p.add_argument("table", metavar="TABLE_OR_VEHICLE", help="a table file, or a shipped vehicle's name")
    p.add_argument("--payload-mass", type=float, metavar="KG", help="payload mass (default: the sizing file's)")
    p.add_argument("--payload-volume", type=float, metavar="M3", help="payload volume (default: the sizing file's)")
    p.add_argument("--K", metavar="START:STOP:N", help="fuel-volume weights [kg/m^3] (default: the table's K axis)")
    p.add_argument("--sizing", metavar="FILE", help="a sizing file (default: the vehicle's shipped .sizing.toml)")
    p.add_argument("--mission", metavar="FILE", help="the ascent (default: the vehicle's shipped mission)")
    p.add_argument("--out", metavar="PATH", help="write the closure over K (.nc or .csv)")
    p.add_argument("--plot", metavar="PNG", help="draw W0 and the empty mass against K (needs matplotlib)")
    p.add_argument("--vehicle", metavar="NAME_OR_PATH", help=VEHICLE_HELP)
    p.set_defaults(func=cmd_close)
    return parser


def _stdout_to_devnull() -> None:
    """Point stdout at os.devnull, so that the flush at exit raises no second
    BrokenPipeError (https://docs.python.org/3/library/signal.html#note-on-sigpipe)."""
    import os

    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a file (captured output)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eclimb`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        status = args.func(args)
        sys.stdout.flush()  # a reader gone shows here, not at exit
        return status
    except BrokenPipeError:  # eclimb ... | head: the reader has gone; quietly, as Python's docs advise
        _stdout_to_devnull()
        return 128 + 13  # as if killed by SIGPIPE (what a shell reports for yes | head)
    # eclimb.EclimbError: the base of every domain error (a table, mission, vehicle or sizing
    # file refused, an option out of its range); any other exception is a defect, with its traceback
    except (EclimbError, OSError) as exc:
        if args.debug:
            raise
        print(f"eclimb: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        if args.debug:
            raise
        print(f"eclimb: error: out of memory in eclimb {args.command}: use smaller inputs (coarser grids)",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: what was running has cleaned up on the way here
        if args.debug:
            raise
        print("eclimb: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        if args.debug:
            raise
        print("eclimb: terminated (SIGTERM)", file=sys.stderr)
        return 128 + 15


if __name__ == "__main__":
    raise SystemExit(main())

"""Figures of a flight (matplotlib, the optional ``plot`` extra; imported only here)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .constants import EARTH_RADIUS, G_STANDARD

__all__ = ["energy_state_path", "flight_jumps", "plot_closure", "plot_flight"]

FT = 0.3048  # [m]
LB = 0.45359237  # [kg]


def energy_state_path(ds: xr.Dataset, guidance) -> tuple[np.ndarray, np.ndarray]:
    """The table's energy-state path (instantaneous jumps) at the energies and masses a
    flight passed through: altitude [m] and Mach [1], NaN where the table has none."""
    from .guidance import guide_at

    guide = guidance.guide(ds.attrs["K"], None, "track")
    flat = guidance.table.attrs["earth_model"] == "flat"
    out = np.zeros(9)
    h = np.full(ds.sizes["t"], np.nan)
    for i, (E, m) in enumerate(zip(ds["E"].values, ds["m"].values)):
        if guide_at(guide, float(E), float(m), 0, out):
            h[i] = out[0]
    pot = h if flat else h * EARTH_RADIUS / (EARTH_RADIUS + h)
    V = np.sqrt(np.maximum(2.0 * G_STANDARD * (ds["E"].values - pot), 0.0))
    a = guidance.atmosphere(np.where(np.isfinite(h), h, 0.0)).speed_of_sound
    return h, np.where(np.isfinite(h), V / a, np.nan)


#: How each guidance phase (:data:`~eclimb.runtime.guidance.PHASES`) is drawn on the
#: flown path: (code, colour, line style, label). Phase 0 (branch) is the flown path itself.
PHASE_STYLES = ((1, "C3", "-", "departure: transition's n1 arc"),
                (2, "C2", (0, (4, 1.5, 1, 1.5)), "rejoin: transition's n2 arc"),
                (3, "C1", (0, (3, 1.5)), "terminal manoeuvre"))


def _mach_at(guidance, h, E, flat):
    """Mach at altitude h [m] on the energy height E [m] (NaN where E is below h's)."""
    pot = h if flat else h * EARTH_RADIUS / (EARTH_RADIUS + h)
    V2 = 2.0 * G_STANDARD * (E - pot)
    V = np.sqrt(np.where(V2 >= 0.0, V2, np.nan))
    return V / guidance.atmosphere(h).speed_of_sound


def flight_jumps(ds: xr.Dataset, guidance) -> list[dict]:
    """The table's jumps the flight passed, at its K and at its mass when it reached each
    Ē (the table's ``jump_E`` interpolated in 1/m): dicts of ``E_bar`` [m], ``mass`` [kg],
    ``h1``, ``h2`` [m] (the path's altitude just below and above Ē), ``kind`` ("dive",
    "climb") and ``row`` (the first row at or above Ē), in order of energy."""
    from .guidance import guide_at

    guide = guidance.guide(ds.attrs["K"], None, "track")
    E, m = ds["E"].values, ds["m"].values
    out = np.zeros(9)
    jumps = []
    for s in range(guide.jump_E.shape[0]):
        col = guide.jump_E[s]
        ok = np.isfinite(col)
        if not ok.any():
            continue
        Ebar_rows = np.interp(1.0 / m, guide.inv_mass[ok], col[ok])
        hit = np.flatnonzero(E >= Ebar_rows)
        if hit.size == 0 or hit[0] == 0:
            continue
        i = int(hit[0])
        Ebar, mass = float(Ebar_rows[i]), float(m[i])
        h = []
        for E_q in (Ebar * (1.0 - 1e-6), Ebar * (1.0 + 1e-6)):
            h.append(out[0] if guide_at(guide, E_q, mass, 0, out) else np.nan)
        j = int(np.argmin(np.where(ok, np.abs(guide.inv_mass - 1.0 / mass), np.inf)))  # nearest node with it
        kind = {1: "dive", 2: "climb"}.get(int(guide.jump_kind[s, j]), "jump")
        jumps.append({"E_bar": Ebar, "mass": mass, "h1": h[0], "h2": h[1], "kind": kind, "row": i})
    return sorted(jumps, key=lambda d: d["E_bar"])


def _envelope(ax, guidance, vehicle, h_top):
    """The vehicle's envelope on altitude against Mach: q_max, q_min (air-breather, from
    its Mach), the heating limit, the Mach and altitude limits; each only where the
    vehicle has it (finite)."""
    model = vehicle.model
    h = np.linspace(0.0, h_top, 400)
    atm = guidance.atmosphere(h)
    rho, a = atm.density, atm.speed_of_sound

    def mach_of_q(q):
        return np.sqrt(2.0 * q / rho) / a

    if math.isfinite(model.q_max) and model.q_max > 0:
        ax.plot(mach_of_q(model.q_max), h / 1e3, color="firebrick", lw=1.1, ls="-.",
                label=f"q max {model.q_max / 1e3:.4g} kPa")
    if model.q_min > 0 and math.isfinite(model.q_min):
        M = mach_of_q(model.q_min)
        M = np.where(M >= model.q_min_mach, M, np.nan)
        ax.plot(M, h / 1e3, color="darkorange", lw=1.1, ls="-.",
                label=f"q min {model.q_min / 1e3:.4g} kPa (air-breather, M \u2265 {model.q_min_mach:g})")
    if math.isfinite(model.heat_limit) and model.heat_constant > 0:
        V = (model.heat_limit / (model.heat_constant * np.sqrt(rho / model.heat_nose_radius))) ** (1.0 / 3.0)
        ax.plot(V / a, h / 1e3, color="purple", lw=1.1, ls=(0, (5, 2, 1, 2, 1, 2)),
                label=f"heating {model.heat_limit / 1e6:.3g} MW/m$^2$")
    if math.isfinite(model.mach_max):
        ax.axvline(model.mach_max, color="firebrick", lw=1.0, ls=":", label=f"Mach limit {model.mach_max:g}")
    lo, hi = ax.get_ylim()
    if math.isfinite(model.altitude_max) and lo <= model.altitude_max / 1e3 <= hi:
        ax.axhline(model.altitude_max / 1e3, color="0.35", lw=1.0, ls=":",
                   label=f"altitude limit {model.altitude_max / 1e3:.4g} km")


def plot_flight(ds: xr.Dataset, guidance, path=None, format: str | None = None):
    """The figure of a flight for a report: altitude against Mach (the flown path, the
    table's energy-state path with its jumps at Ē, the transitions and the terminal
    manoeuvre by phase, the target, the vehicle's envelope), and below it, against the
    same Mach, the throttles of the engines the vehicle has and the load factor.

    Parameters
    ----------
    ds : xarray.Dataset
        What :func:`~eclimb.fly` returned.
    guidance : Guidance
        The table it was flown with.
    path : str or path, optional
        A file matplotlib writes (any ``format`` it writes; by default the one the
        extension names); without it the figure is returned open.

    Returns
    -------
    matplotlib.figure.Figure or None
        The figure when ``path`` is None.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vehicle = guidance.vehicle(ds.attrs["vehicle"])
    flat = guidance.table.attrs["earth_model"] == "flat"
    a = ds.attrs
    mach, h, E = ds["mach"].values, ds["h"].values, ds["E"].values
    phase = ds["phase"].values
    h_es, mach_es = energy_state_path(ds, guidance)
    jumps = flight_jumps(ds, guidance)
    for jmp in jumps:  # the energy-state path jumps: no line across
        h_es = h_es.copy()
        h_es[jmp["row"] - 1:jmp["row"]] = np.nan
    # the target: a point, or the end energy
    target = None
    if "end_error_altitude" in a:
        h_t = float(h[-1] - a["end_error_altitude"])
        V_t = float(ds["V"].values[-1] - a["end_error_speed"])
        target = (V_t / float(guidance.atmosphere(np.array([h_t])).speed_of_sound[0]), h_t)
    E_end = float(E[-1] - a["end_error_energy"]) if "end_error_energy" in a else None

    fig, (ax, tx, nx) = plt.subplots(3, 1, figsize=(8.5, 10.5), sharex=True,
                                     gridspec_kw={"height_ratios": [3.2, 1.0, 1.0]})
    ax.plot(mach_es, h_es / 1e3, "--", color="0.45", lw=1.3, label="energy-state path (instantaneous jumps)")
    ax.plot(mach, h / 1e3, color="C0", lw=1.7, label="flown (full equations)")
    for code, colour, style, label in PHASE_STYLES:
        sel = phase == code
        if sel.any():
            grow = sel | np.r_[sel[1:], False]  # and the row before each run: the segments join the path
            ax.plot(np.where(grow, mach, np.nan), np.where(grow, h, np.nan) / 1e3, color=colour, ls=style, lw=3.2,
                    label=label)
            nx.plot(np.where(grow, mach, np.nan), np.where(grow, ds["n"].values, np.nan), color=colour, ls=style,
                    lw=2.6)
    for k, jmp in enumerate(jumps):
        hh = np.linspace(jmp["h1"], jmp["h2"], 60)
        ax.plot(_mach_at(guidance, hh, jmp["E_bar"], flat), hh / 1e3, ":", color="k", lw=1.3,
                label="jump at \u0112 (constant energy)" if k == 0 else None)
        ends = _mach_at(guidance, np.array([jmp["h1"], jmp["h2"]]), jmp["E_bar"], flat)
        ax.plot(ends, np.array([jmp["h1"], jmp["h2"]]) / 1e3, "o", color="k", ms=4, mfc="white")
        ax.annotate(f"\u0112 = {jmp['E_bar'] / 1e3:.4g} km ({jmp['kind']})", (ends[0], jmp["h1"] / 1e3),
                    xytext=(12, -4), textcoords="offset points", fontsize=8)
    if target is not None:
        ax.plot([target[0]], [target[1] / 1e3], "*", color="k", ms=14, zorder=5,
                label=f"target: {target[1] / 1e3:.4g} km, Mach {target[0]:.3g}")
    # the view: the paths and the target, with a margin; the envelope drawn across it
    xs = np.concatenate([mach, mach_es[np.isfinite(mach_es)]] + ([[target[0]]] if target else []))
    ys = np.concatenate([h, h_es[np.isfinite(h_es)]] + ([[target[1]]] if target else [])) / 1e3
    x_lo, x_hi = float(np.nanmin(xs)), float(np.nanmax(xs))
    y_lo, y_hi = float(np.nanmin(ys)), float(np.nanmax(ys))
    dx, dy = 0.06 * (x_hi - x_lo) or 0.1, 0.06 * (y_hi - y_lo) or 1.0
    if E_end is not None:
        hh = np.linspace(max(0.0, (y_lo - dy) * 1e3), (y_hi + dy) * 1e3, 100)
        ax.plot(_mach_at(guidance, hh, E_end, flat), hh / 1e3, color="k", lw=1.0, ls=(0, (1, 1)),
                label=f"end energy {E_end / 1e3:.4g} km")
    ax.set_xlim(max(0.0, x_lo - dx), x_hi + dx)
    ax.set_ylim(y_lo - dy, y_hi + dy)
    _envelope(ax, guidance, vehicle, min(1.5 * (y_hi + dy) * 1e3, 150e3))
    ax.set_xlim(max(0.0, x_lo - dx), x_hi + dx)
    ax.set_ylim(y_lo - dy, y_hi + dy)
    ax.set_ylabel("altitude [km]")
    sec = ax.secondary_yaxis("right", functions=(lambda km: km / FT, lambda kft: kft * FT))
    sec.set_ylabel("altitude [1000 ft]")
    unit = "s" if a["objective"] == "time" else "kg"
    ax.set_title(f"{a['vehicle']}: {a['status']}, {a['final_time']:.1f} s, fuel {a['fuel_used']:.0f} kg, "
                 f"cost {a['cost']:.6g} {unit} (energy-state path {a['energy_state_time']:.1f} s, "
                 f"{a['energy_state_fuel']:.0f} kg)", fontsize=9.5)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="best", framealpha=0.85)
    if vehicle.has_airbreather:
        tx.plot(mach, ds["pi_a"], color="C0", lw=1.2, label="air-breather throttle")
    if vehicle.has_rocket:
        tx.plot(mach, ds["pi_r"], color="C5", lw=1.2, label="rocket throttle")
    tx.set_ylim(-0.05, 1.08)
    tx.set_ylabel("throttle [1]")
    tx.grid(alpha=0.3)
    tx.legend(fontsize=8, loc="best")
    nx.plot(mach, ds["n"], color="0.2", lw=0.9, label="load factor", zorder=1)
    n = ds["n"].values
    if np.isfinite(n).any():
        nx.set_ylim(min(-0.1, float(np.nanmin(n)) - 0.2), max(1.2, float(np.nanmax(n)) + 0.2))
    nx.set_ylabel("load factor n [1]")
    nx.set_xlabel("Mach")
    nx.grid(alpha=0.3)
    nx.legend(fontsize=8, loc="best")
    fig.tight_layout()
    if path is None:
        return fig
    fig.savefig(path, dpi=110, format=format)
    plt.close(fig)
    return None


def plot_closure(ds: xr.Dataset, path=None, format: str | None = None):
    """Take-off gross mass and empty mass of a sizing closure against K (the paper's
    Fig. 2 form), each with its least value marked (as "least at the edge of the sweep"
    where that is the first or last K: no interior minimum); written to ``path`` if given.

    Parameters
    ----------
    ds : xarray.Dataset
        What :func:`~eclimb.runtime.sizing.close_vehicle` returned.
    path : str or path, optional
        A file matplotlib writes; without it the figure is returned open.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    K = ds["K"].values
    fig, axes = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    for ax, name, label in ((axes[0], "gross_mass", "take-off gross mass W0"), (axes[1], "empty_mass", "empty mass")):
        y = ds[name].values
        ax.plot(K, y / 1e3, "o-", color="C0", label=label)
        if np.isfinite(y).any():
            i = int(np.nanargmin(y))
            if K.size > 1 and i in (0, K.size - 1):  # no interior minimum: the sweep's end, not an optimum
                ax.plot(K[i], y[i] / 1e3, ">" if i else "<", ms=11, color="C1",
                        label=f"least at the edge of the sweep: {y[i] / 1e3:.1f} t at K = {K[i]:g} kg/m$^3$")
            else:
                ax.plot(K[i], y[i] / 1e3, "*", ms=14, color="C3",
                        label=f"least: {y[i] / 1e3:.1f} t at K = {K[i]:g} kg/m$^3$")
        failed = ~np.isfinite(y)
        if failed.any():
            lo = np.nanmin(y) / 1e3 if np.isfinite(y).any() else 0.0
            ax.plot(K[failed], np.full(failed.sum(), lo), "x", color="0.4", label="not closed (see status)")
        ax.set_ylabel(f"{label} [t]")
        sec = ax.secondary_yaxis("right", functions=(lambda t: t * 1e3 / LB / 1e3, lambda klb: klb * 1e3 * LB / 1e3))
        sec.set_ylabel("[1000 lb]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=9)
    axes[1].set_xlabel("fuel-volume weight K [kg/m$^3$]")
    a = ds.attrs
    axes[0].set_title(f"{a['vehicle']} closed around {a['payload_mass'] / 1e3:g} t, {a['payload_volume']:g} m$^3$ "
                      f"(a = {a['structure_fraction']:g}, b = {a['propellant_volume_mass']:g} kg/m$^3$)", fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110, format=format)
        plt.close(fig)
    return fig

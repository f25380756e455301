"""Figures of a flight (matplotlib, the optional ``plot`` extra; imported only here)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .constants import EARTH_RADIUS, G_STANDARD

__all__ = ["energy_state_path", "plot_closure", "plot_flight"]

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


def plot_flight(ds: xr.Dataset, guidance, path, format: str | None = None) -> None:
    """Altitude against Mach (flown, and the energy-state path), and the throttles and
    load factor against time; written to ``path`` (any ``format`` matplotlib writes; by
    default the one its extension names)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h_es, mach_es = energy_state_path(ds, guidance)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 9), gridspec_kw={"height_ratios": [3, 1.4]})
    ax.plot(mach_es, h_es / 1e3, "--", color="0.45", lw=1.2, label="energy-state path (instant jumps)")
    ax.plot(ds["mach"], ds["h"] / 1e3, color="C0", lw=1.6, label="flown (full equations)")
    phase = ds["phase"].values
    for code, colour, label in ((1, "C3", "transition: n1 arc"), (2, "C2", "transition: n2 arc"),
                                (3, "C1", "terminal manoeuvre")):
        sel = phase == code
        if sel.any():
            ax.plot(ds["mach"].values[sel], ds["h"].values[sel] / 1e3, ".", ms=2.5, color=colour, label=label)
    ax.set_xlabel("Mach")
    ax.set_ylabel("altitude [km]")
    sec = ax.secondary_yaxis("right", functions=(lambda km: km * 1e3 / FT / 1e3, lambda kft: kft * 1e3 * FT / 1e3))
    sec.set_ylabel("altitude [1000 ft]")
    a = ds.attrs
    ax.set_title(f"{a['vehicle']}: {a['status']}, {a['final_time']:.1f} s, fuel {a['fuel_used']:.0f} kg "
                 f"(energy-state {a['energy_state_time']:.1f} s, {a['energy_state_fuel']:.0f} kg)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    t = ds["t"].values
    bx.step(t, ds["pi_a"], where="post", label="air-breather throttle")
    bx.step(t, ds["pi_r"], where="post", label="rocket throttle")
    bx.plot(t, ds["n"], lw=0.8, color="0.3", label="load factor")
    bx.set_xlabel("time [s]")
    bx.set_ylabel("throttle, load factor")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8, loc="upper right")
    if math.isfinite(float(np.nanmax(ds["n"].values))):
        bx.set_ylim(min(-0.1, float(np.nanmin(ds["n"].values)) - 0.1), max(1.1, float(np.nanmax(ds["n"].values)) + 0.1))
    fig.tight_layout()
    fig.savefig(path, dpi=110, format=format)
    plt.close(fig)


def plot_closure(ds: xr.Dataset, path=None, format: str | None = None):
    """Take-off gross mass and empty mass of a sizing closure against K (the paper's
    Fig. 2 form), each with its least value marked; written to ``path`` if given.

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

"""Figures of a flight and of a closure (matplotlib, Agg): the axes, labels and legend
entries a report needs, and no curve for an engine the vehicle lacks."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import eclimb

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from eclimb.runtime.plot import flight_jumps, plot_closure, plot_flight  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def f4():
    guidance = eclimb.Guidance("f4")
    return eclimb.fly(guidance), guidance


def _legend(ax) -> list[str]:
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


def test_flight_figure_axes_and_legend(f4):
    ds, guidance = f4
    fig = plot_flight(ds, guidance)
    try:
        path_ax, throttle_ax, n_ax = fig.axes[:3]
        assert path_ax.get_ylabel() == "altitude [km]" and n_ax.get_xlabel() == "Mach"
        assert throttle_ax.get_ylabel() == "throttle [1]" and n_ax.get_ylabel() == "load factor n [1]"
        assert path_ax.get_shared_x_axes().joined(path_ax, n_ax)  # the same abscissa
        labels = _legend(path_ax)
        for fragment in ("energy-state path", "flown", "departure", "rejoin", "terminal", "jump at",
                         "target: 20 km, Mach 1", "Mach limit 1.8"):
            assert any(fragment in label for label in labels), (fragment, labels)
        assert not any(label.startswith(("q max", "q min", "heating")) for label in labels)  # the f4 has none
        assert any("(dive)" in t.get_text() for t in path_ax.texts)  # E bar annotated
        # the f4 has no rocket: no rocket throttle
        assert _legend(throttle_ax) == ["air-breather throttle"]
        assert [line.get_label() for line in throttle_ax.get_lines()] == ["air-breather throttle"]
    finally:
        plt.close(fig)


def test_flight_jumps_at_the_flights_mass(f4):
    ds, guidance = f4
    jumps = flight_jumps(ds, guidance)
    assert len(jumps) == 1
    j = jumps[0]
    assert j["kind"] == "dive" and j["h1"] > j["h2"]
    assert float(ds.m.min()) <= j["mass"] <= float(ds.m.max())
    assert 1e4 < j["E_bar"] < 2e4


def test_flight_figure_written(f4, tmp_path):
    ds, guidance = f4
    path = tmp_path / "f.png"
    assert plot_flight(ds, guidance, path) is None
    assert path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 10_000


def _closure(W):
    K = np.array([0.0, 20.0, 40.0, 60.0])
    W = np.asarray(W, dtype=float)
    return xr.Dataset({"gross_mass": ("K", W), "empty_mass": ("K", 0.4 * W)}, coords={"K": K},
                      attrs={"vehicle": "ssto", "payload_mass": 11340.0, "payload_volume": 150.0,
                             "structure_fraction": 0.15, "propellant_volume_mass": 20.0})


@pytest.mark.parametrize("W, fragment", [([300e3, 280e3, 270e3, 275e3], "least: 270.0 t at K = 40"),
                                         ([300e3, 290e3, 280e3, 270e3], "least at the edge of the sweep: 270.0 t")])
def test_closure_marks_an_edge_minimum_as_an_edge(W, fragment):
    fig = plot_closure(_closure(W))
    try:
        labels = _legend(fig.axes[0])
        assert any(fragment in label for label in labels), labels
        assert not ("edge" in fragment and any(label.startswith("least:") for label in labels))
    finally:
        plt.close(fig)

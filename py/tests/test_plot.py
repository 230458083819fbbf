"""The plotting helpers draw one labelled line per scenario (matplotlib, Agg backend)."""

from __future__ import annotations

import pytest

import eaplan
from eaplan.plot import plot_lifetime, plot_sweep

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")


def test_plot_sweep_and_lifetime(tmp_path):
    ax = plot_sweep(eaplan.sweep(speed_kmh=range(60, 141, 10)), y="total_endurance_h")
    labels = [line.get_label() for line in ax.get_lines() if not line.get_label().startswith("_")]
    assert labels == ["linear", "sqrt", "sqrt-exp"]
    assert ax.get_xlabel() == "cruise speed (km/h)"
    assert ax.get_ylabel() == "total lifetime endurance (h)"
    ax.figure.savefig(tmp_path / "sweep.png")
    assert (tmp_path / "sweep.png").stat().st_size > 1000
    ax = plot_lifetime(eaplan.lifetime(speed_kmh=100, scenario="sqrt"), y="soh")
    assert ax.get_ylabel() == "state of health" and ax.get_xlabel() == "cycle"
    with pytest.raises(ValueError, match="no column"):
        plot_sweep({"scenario": []}, y="nope")

"""Plotting helpers (``pip install eaplan[plot]``): matplotlib is imported only when called.

Each takes a result of :func:`eaplan.sweep` or :func:`eaplan.lifetime` (a dict of arrays, or a
``pandas.DataFrame`` of one) and draws one line per scenario on ``ax`` (a new figure if
``None``); it returns the axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["plot_lifetime", "plot_sweep"]

_LABELS = {
    "total_endurance_h": "total lifetime endurance (h)",
    "total_range_km": "total lifetime range (km)",
    "cycles": "cycles to end of life",
    "capacity_ah": "capacity (Ah)",
    "soh": "state of health",
    "endurance_h": "endurance per cycle (h)",
    "range_km": "range per cycle (km)",
    "cum_endurance_h": "cumulative endurance (h)",
    "cum_range_km": "cumulative range (km)",
    "dod": "depth of discharge",
    "stress": "fade stress",
}


def _axes(ax: Any) -> Any:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots()
    return ax


def _lines(result: Mapping[str, Any], x: str, y: str, ax: Any) -> Any:
    if x not in result or y not in result:
        raise ValueError(f"result has no column {x if x not in result else y}")
    ax = _axes(ax)
    scen = np.asarray(result["scenario"])
    xs, ys = np.asarray(result[x]), np.asarray(result[y])
    for name in dict.fromkeys(scen.tolist()):
        m = scen == name
        ax.plot(xs[m], ys[m], label=str(name))
    ax.set_xlabel(_LABELS.get(x, x) if x != "speed_kmh" else "cruise speed (km/h)")
    ax.set_ylabel(_LABELS.get(y, y))
    ax.legend(title="fade scenario")
    return ax


def plot_sweep(result: Mapping[str, Any], y: str = "total_range_km", ax: Any = None) -> Any:
    """Lifetime totals versus speed (the paper's Figs. 2 and 4), best speed marked."""
    ax = _lines(result, "speed_kmh", y, ax)
    scen = np.asarray(result["scenario"])
    xs, ys = np.asarray(result["speed_kmh"]), np.asarray(result[y])
    for name in dict.fromkeys(scen.tolist()):
        m = np.flatnonzero(scen == name)
        best = m[np.argmax(ys[m])]
        ax.plot([xs[best]], [ys[best]], "k.")
    return ax


def plot_lifetime(result: Mapping[str, Any], y: str = "capacity_ah", ax: Any = None) -> Any:
    """A per-cycle history versus cycle number (the paper's Figs. 3 and 5), or a per-flight one
    versus flight number (a fixed-leg or segments lifetime, Fig. 6b with ``y="dod"``)."""
    x = "cycle" if "cycle" in result else "flight"
    ax = _lines(result, x, y, ax)
    ax.set_xlabel(x)
    return ax

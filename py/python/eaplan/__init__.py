"""eaplan: battery-life planning for electric aircraft, from Python.

The functions mirror the ``eaplan`` command line (same inputs, same results, same error
messages) and run the Rust core with the GIL released:

* :func:`lifetime` -- the life of every scenario at one speed, cycle by cycle
  (``eaplan lifetime``);
* :func:`sweep` -- lifetimes over speeds x scenarios (``eaplan sweep``);
* :func:`optimize` -- the best speed: most lifetime endurance or range, or, on the fixed leg,
  most flights per battery and speed with the crossovers (``eaplan optimize``);
* :func:`uam` / :func:`uam_lifetime` -- deprecated aliases of ``optimize`` / ``lifetime`` with
  a fixed-leg ``mission`` (they emit a ``DeprecationWarning``; removed in the next release);
* :func:`discharge_fit` / :func:`discharge_simulate` -- Traub constant-power discharge from
  constant-current curves (``eaplan discharge fit|simulate``);
* :func:`fade_fit` -- capacity-fade and resistance-growth laws fitted to capacity checks and
  resistance measurements, their flights to end of life with a P10--P90 band, or
  (``format="toml"``) the fitted ``[[fade]]`` block for a scenario (``eaplan fade fit``);
* :func:`charge_fit` -- the charge resistance from timed CC-CV charges (``records=``, ``cell=``)
  or the charge exponent of the fade from cells charged at different rates (``cells=``), or
  (``format="toml"``) their scenario-file line (``eaplan charge fit``);
* :func:`fleet_simulate` / :func:`fleet_optimize` / :func:`fleet_compare` -- a whole fleet over
  years: packs, spares, cost per km; the cost-optimal speed per route and battery per group; two
  plans side by side (``eaplan fleet``); :func:`fleet_report` -- the fleet report, one
  self-contained HTML file, byte for byte the one of ``eaplan fleet report``;
  :func:`fleet_update` -- a fleet that learns: capacity checks per tail, each tail's first
  pack's retirement band and the replan (``eaplan fleet update``);
* ``lifetime`` / ``sweep`` / ``optimize`` / ``fleet_simulate`` with ``draws=N, seed=S`` --
  P10/P50/P90 bands from the scenario's ``uncertainty`` tables (the CLI's ``--draws N --seed
  S``), as ``{"study", "draws", "bands": {row: {metric: {"p10", "p50", "p90"}}},
  "probabilities", "warnings"}``; ``optimize(mission=..., draws=N, draw_window_kmh=W)``
  narrows the fixed-leg grid (``--draw-window``); ``fleet_optimize(spares_for=P, draws=N)`` the
  smallest spares pool with P(no flight lost) >= P (``--spares-for``). Ctrl-C
  (``KeyboardInterrupt``) stops a run before its next draw. :func:`montecarlo_stats` /
  :func:`montecarlo_merge` / :func:`montecarlo_report` / :func:`montecarlo_warnings` are the
  mergeable pieces that :func:`eaplan.dask.run_montecarlo` spreads over a cluster;
* :func:`presets`, :func:`default_config`, :func:`to_toml` -- scenarios.

Every study takes ``mission=``: ``None`` or ``"full-discharge"`` (fly every cycle to an empty
pack), or a dict ``{"kind": "fixed-leg", "leg_km": 50, "dod_max": 0.5, "dod_ref": "design"}``
(the UAM-like mission; ``dod_max`` and ``dod_ref`` optional), the CLI's ``--mission``.

Tabular results are a ``dict`` of equal-length numpy arrays named like the CLI's columns, so
``pandas.DataFrame(eaplan.sweep())`` just works. Arguments carry their unit in their name
(``speed_kmh``, ``capacity_ah``). ``config`` is a dict with the schema of the scenario TOML
file (see :func:`default_config`) or the path of such a file. Bad input raises ``ValueError``
with the library's message, the one the CLI prints (``TypeError`` for arguments of the wrong
type); a mission no speed can fly raises :class:`InfeasibleMissionError`. An answer that hit a
cap, a bound, an extrapolation or a validity envelope emits an :class:`EaplanWarning` (a
``UserWarning``) with the text of the CLI's ``warning:`` line; a Monte Carlo result, a
fixed-leg ``optimize`` and ``fleet_optimize(spares_for=)`` also list them under ``warnings``.
"""

from ._eaplan import (
    DEFAULT_MAX_CYCLES,
    DEFAULT_STEPS_PER_HOUR,
    EaplanWarning,
    InfeasibleMissionError,
    __version__,
    charge_fit,
    default_config,
    discharge_fit,
    discharge_simulate,
    fade_fit,
    fleet_compare,
    fleet_optimize,
    fleet_report,
    fleet_simulate,
    fleet_update,
    lifetime,
    montecarlo_merge,
    montecarlo_report,
    montecarlo_stats,
    montecarlo_warnings,
    optimize,
    presets,
    sweep,
    to_toml,
    uam,
    uam_lifetime,
)

__all__ = [
    "DEFAULT_MAX_CYCLES",
    "DEFAULT_STEPS_PER_HOUR",
    "EaplanWarning",
    "InfeasibleMissionError",
    "__version__",
    "charge_fit",
    "default_config",
    "discharge_fit",
    "discharge_simulate",
    "fade_fit",
    "fleet_compare",
    "fleet_optimize",
    "fleet_report",
    "fleet_simulate",
    "fleet_update",
    "lifetime",
    "montecarlo_merge",
    "montecarlo_report",
    "montecarlo_stats",
    "montecarlo_warnings",
    "optimize",
    "presets",
    "sweep",
    "to_toml",
    "uam",
    "uam_lifetime",
]

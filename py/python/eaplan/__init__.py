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


# The public functions are plain Python: their typed signature (``inspect.signature``,
# ``help()``, mypy) and their documentation live here, once. Each passes its arguments as they
# were given (``locals()``: the parameters, ``None`` for "not given") to a native function of
# ``eaplan._eaplan``, which reads them into the library's option structs, runs the library with
# the GIL released (Ctrl-C stops a Monte Carlo run) and maps its errors, words unchanged.
# The types are spelt out in each signature (``help()`` shows them as written); the names
# they use are imported at run time too, so that ``typing.get_type_hints`` resolves them
# (numpy is a dependency, and every table this package returns is numpy arrays).

from __future__ import annotations

import os
import warnings as _warnings
from collections.abc import Mapping, Sequence
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

from . import _eaplan
from ._eaplan import (
    DEFAULT_MAX_CYCLES,
    DEFAULT_STEPS_PER_HOUR,
    EaplanWarning,
    InfeasibleMissionError,
    __version__,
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


def _require(func: str, **given: Any) -> None:
    """A ``TypeError`` for a required keyword given as ``None`` (Python's words for a missing
    one)."""
    for name, value in given.items():
        if value is None:
            raise TypeError(f"{func}() missing 1 required keyword-only argument: '{name}'")


# --------------------------------------------------------------------------------------------
# Scenarios


def presets() -> dict[str, list[str]]:
    """The built-in presets by kind: ``{"aircraft": [...], "battery": [...], "fade": [...],
    "cell": [...]}``."""
    return _eaplan.presets()


def default_config() -> dict[str, Any]:
    """The built-in scenario (E-Fan, 80 Ah pack, the paper's three fade laws) as a dict with the
    schema of the scenario TOML file (``eaplan config --default``)."""
    return _eaplan.default_config()


def to_toml(config: dict[str, Any] | str | os.PathLike[str] | None = None) -> str:
    """A scenario (a dict, partial as a file may be, or a TOML file path; default: the built-in
    one) as TOML text that ``eaplan --config`` and ``config=`` accept."""
    return _eaplan.to_toml(config)


# --------------------------------------------------------------------------------------------
# Studies


def lifetime(
    *,
    speed_kmh: float | None = None,
    mission: dict[str, Any] | str | None = None,
    scenario: str | Sequence[str] | None = None,
    battery: str | Sequence[str] | None = None,
    capacity_ah: float | None = None,
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    max_cycles: int | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
) -> dict[str, npt.NDArray[Any]] | dict[str, Any]:
    """The life of every scenario at one speed, cycle by cycle (``eaplan lifetime``).

    Full discharge: columns ``scenario, cycle, capacity_ah, soh, endurance_h, range_km,
    cum_endurance_h, cum_range_km``; the fixed leg: columns ``scenario, flight, capacity_ah,
    soh, dod, stress`` (:class:`InfeasibleMissionError` when the speed cannot fly the leg); a
    segments mission: one row per flight with its lowest voltage (``speed_kmh`` only for cruise
    segments without their own).

    ``exact=True`` (the CLI's ``--exact``, on ``sweep`` and ``optimize`` too): a segments
    mission on a pack flies every flight by the quadrature, no table of flights. With
    ``draws=N``: the bands, as :func:`sweep`.
    """
    return _eaplan.study("lifetime", locals())


def sweep(
    *,
    speed_kmh: float | Sequence[float] | npt.NDArray[np.float64] | None = None,
    mission: dict[str, Any] | str | None = None,
    scenario: str | Sequence[str] | None = None,
    battery: str | Sequence[str] | None = None,
    capacity_ah: float | Sequence[float] | npt.NDArray[np.float64] | None = None,
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    max_cycles: int | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
    power_scale: tuple[float, float] | tuple[float, float, float] | None = None,
) -> dict[str, npt.NDArray[Any]] | dict[str, Any]:
    """Lifetimes over speeds x scenarios (x capacities) (``eaplan sweep``).

    Full discharge: columns ``scenario, capacity_ah, speed_kmh, current_a, c_rate, cycles,
    total_endurance_h, total_range_km, end_reason``; the fixed leg (``eaplan sweep --mission
    uam``): columns ``scenario, capacity_ah, speed_kmh, leg_km, dod_max, flights, distance_km,
    end_reason, first_dod, last_dod``; a segments mission: its lives per speed, or per power
    factor with ``power_scale=(start, end[, step])`` (``eaplan sweep --power-scale``). Default
    speeds: the library's grid for the mission.

    With ``draws=N`` (``eaplan sweep --draws N --seed S``): the bands of every row from the
    scenario's uncertainty tables, ``{"study", "draws", "bands": {"SCENARIO@SPEED": {metric:
    {"p10", "p50", "p90"}}}, "probabilities": {"cycle_cap:SCENARIO@SPEED": p, ...},
    "warnings"}``.
    """
    return _eaplan.study("sweep", locals())


def optimize(
    *,
    objective: Literal["endurance", "range", "flights"] | str | None = None,
    speed_kmh: (
        tuple[float, float] | tuple[float, float, float] | float | Sequence[float]
        | npt.NDArray[np.float64] | None
    ) = None,
    mission: dict[str, Any] | str | None = None,
    scenario: str | Sequence[str] | None = None,
    battery: str | Sequence[str] | None = None,
    capacity_ah: float | Sequence[float] | npt.NDArray[np.float64] | None = None,
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    max_cycles: int | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
    draw_window_kmh: float | None = None,
) -> dict[str, Any]:
    """The best cruise speed (``eaplan optimize``).

    Full discharge: the speed of most lifetime endurance or range per scenario (``objective``,
    default ``"range"``), ``speed_kmh`` the bounds ``(min, max[, step])``, columns as
    :func:`sweep` plus ``objective, at_bound``. A fixed leg or a segments mission (``eaplan
    optimize --mission uam``): the battery and speed of most flights, ``{"mission",
    "per_speed", "crossovers", "best", "best_per_scenario", "warnings"}``; ``speed_kmh`` a range
    ``(min, max[, step])`` as a tuple, or the speeds themselves as a list or an array.

    With ``draws=N``: the bands, as :func:`sweep`; on a fixed leg or a segments mission,
    ``draw_window_kmh=W`` flies each draw only at the speeds within ``W`` km/h of the nominal
    optimum (``--draw-window``; a warning says how many draws found their best on the window's
    edge).
    """
    return _eaplan.study("optimize", locals())


# --------------------------------------------------------------------------------------------
# Monte Carlo chunks (eaplan.dask)


def montecarlo_stats(
    study: Literal["lifetime", "sweep", "optimize", "fleet"] | str,
    *,
    draws: int,
    seed: int | None = None,
    first_draw: int | None = None,
    speed_kmh: (
        float | Sequence[float] | tuple[float, float, float] | npt.NDArray[np.float64] | None
    ) = None,
    objective: Literal["endurance", "range", "flights"] | str | None = None,
    draw_window_kmh: float | None = None,
    mission: dict[str, Any] | str | None = None,
    scenario: str | Sequence[str] | None = None,
    capacity_ah: float | None = None,
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    max_cycles: int | None = None,
) -> str:
    """The mergeable statistics of draws ``first_draw .. first_draw + draws`` of ``study``
    (``"lifetime"``, ``"sweep"``, ``"optimize"`` or ``"fleet"``), serialised (JSON text): what
    :mod:`eaplan.dask` sends from a worker. Merge with :func:`montecarlo_merge`, read with
    :func:`montecarlo_report`; :func:`montecarlo_warnings` gives the warnings of the merged
    run. Ctrl-C stops the run."""
    _require("montecarlo_stats", draws=draws)
    kw = locals()
    return _eaplan.montecarlo_stats(kw.pop("study"), kw)


def montecarlo_merge(parts: Sequence[str]) -> str:
    """Merges serialised statistics of chunks of one run (any order: the result is the same)."""
    return _eaplan.montecarlo_merge(parts)


def montecarlo_report(stats: str) -> dict[str, Any]:
    """The bands and probabilities of serialised statistics: ``{"study", "draws", "bands": {row:
    {metric: {"p10", "p50", "p90"}}}, "probabilities": {event: p}}``."""
    return _eaplan.montecarlo_report(stats)


def montecarlo_warnings(
    study: Literal["lifetime", "sweep", "optimize", "fleet"] | str,
    stats: str,
    *,
    speed_kmh: (
        float | Sequence[float] | tuple[float, float, float] | npt.NDArray[np.float64] | None
    ) = None,
    objective: Literal["endurance", "range", "flights"] | str | None = None,
    draw_window_kmh: float | None = None,
    mission: dict[str, Any] | str | None = None,
    scenario: str | Sequence[str] | None = None,
    capacity_ah: float | None = None,
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    max_cycles: int | None = None,
) -> list[str]:
    """The warnings of a (merged) run of ``study`` with the same arguments as
    :func:`montecarlo_stats` (without the draws): the nominal answer's, then those of the
    draws, the CLI's text."""
    kw = locals()
    return _eaplan.montecarlo_warnings(kw.pop("study"), kw.pop("stats"), kw)


# --------------------------------------------------------------------------------------------
# Deprecated aliases (one release)


def uam(
    *,
    leg_km: float,
    speed_kmh: float | Sequence[float] | npt.NDArray[np.float64] | None = None,
    dod_max: float | None = None,
    dod_ref: Literal["design", "first-flight"] | str | None = None,
    scenario: str | Sequence[str] | None = None,
    capacity_ah: float | None = None,
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    max_cycles: int | None = None,
) -> dict[str, Any]:
    """Deprecated: ``optimize(mission={"kind": "fixed-leg", "leg_km": ...})``.

    ``speed_kmh`` is the speeds themselves (a tuple too). Emits a ``DeprecationWarning``;
    removed in the next release."""
    _require("uam", leg_km=leg_km)
    kw = locals()
    _warnings.warn(
        'eaplan.uam is deprecated: use eaplan.optimize(mission={"kind": "fixed-leg", '
        '"leg_km": ...})',
        DeprecationWarning,
        stacklevel=2,
    )
    return _eaplan.study("optimize", kw)


def uam_lifetime(
    *,
    leg_km: float,
    speed_kmh: float,
    dod_max: float | None = None,
    dod_ref: Literal["design", "first-flight"] | str | None = None,
    scenario: str | Sequence[str] | None = None,
    capacity_ah: float | None = None,
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    max_cycles: int | None = None,
) -> dict[str, npt.NDArray[Any]]:
    """Deprecated: ``lifetime(mission={"kind": "fixed-leg", "leg_km": ...}, speed_kmh=...)``.

    Emits a ``DeprecationWarning``; removed in the next release."""
    _require("uam_lifetime", leg_km=leg_km, speed_kmh=speed_kmh)
    kw = locals()
    _warnings.warn(
        'eaplan.uam_lifetime is deprecated: use eaplan.lifetime(mission={"kind": '
        '"fixed-leg", "leg_km": ...}, speed_kmh=...)',
        DeprecationWarning,
        stacklevel=2,
    )
    return _eaplan.study("lifetime", kw)


# --------------------------------------------------------------------------------------------
# Cells: discharge, fade and charge fits


def discharge_fit(
    *,
    curves: str | os.PathLike[str],
    n: float | None = None,
    model: Literal["auto", "rational", "monotone"] | str = "auto",
) -> dict[str, Any]:
    """Fits a Traub cell to constant-current curves in a CSV file (``eaplan discharge fit``):
    the cell file's content (the CLI's JSON) as a dict, which ``discharge_simulate(cell=...)``
    takes. The fit's warnings (a rejected rational form, a rate-dependent capacity...) are
    raised as :class:`EaplanWarning`."""
    return _eaplan.discharge_fit(locals())


def discharge_simulate(
    *,
    power_w: float,
    cell: dict[str, Any] | str | os.PathLike[str] | None = None,
    preset: str | None = None,
    steps_per_hour: int = DEFAULT_STEPS_PER_HOUR,
    cutoff_voltage_v: float | None = None,
    rate: Literal["auto", "plain"] | str = "auto",
) -> dict[str, Any]:
    """Constant-power discharge of a Traub cell (``eaplan discharge simulate``): ``{"summary":
    {...}, "results": {step, time_h, current_a, voltage_v, discharged_mah}}`` (columns)."""
    return _eaplan.discharge_simulate(locals())


@overload
def fade_fit(
    *,
    capacity: str | os.PathLike[str] | None = None,
    resistance: str | os.PathLike[str] | None = None,
    x: str | None = None,
    y: str | None = None,
    resistance_y: str | None = None,
    eol_soh: float = 0.8,
    stress: float | None = None,
    c_rate: Sequence[float] | None = None,
    dod: Sequence[float] | None = None,
    format: Literal["json"] = "json",
    pooled: bool = False,
    cell_col: str | None = None,
    covariates: Sequence[str] | None = None,
    covariate_at: Mapping[str, float] | None = None,
) -> dict[str, Any]: ...
@overload
def fade_fit(
    *,
    capacity: str | os.PathLike[str] | None = None,
    resistance: str | os.PathLike[str] | None = None,
    x: str | None = None,
    y: str | None = None,
    resistance_y: str | None = None,
    eol_soh: float = 0.8,
    stress: float | None = None,
    c_rate: Sequence[float] | None = None,
    dod: Sequence[float] | None = None,
    format: Literal["toml"],
    pooled: bool = False,
    cell_col: str | None = None,
    covariates: Sequence[str] | None = None,
    covariate_at: Mapping[str, float] | None = None,
) -> str: ...
def fade_fit(
    *,
    capacity: str | os.PathLike[str] | None = None,
    resistance: str | os.PathLike[str] | None = None,
    x: str | None = None,
    y: str | None = None,
    resistance_y: str | None = None,
    eol_soh: float = 0.8,
    stress: float | None = None,
    c_rate: Sequence[float] | None = None,
    dod: Sequence[float] | None = None,
    format: str = "json",
    pooled: bool = False,
    cell_col: str | None = None,
    covariates: Sequence[str] | None = None,
    covariate_at: Mapping[str, float] | None = None,
) -> dict[str, Any] | str:
    """Fits capacity-fade laws to capacity checks and/or resistance-growth laws to resistance
    measurements (``eaplan fade fit``).

    ``format="json"``: the CLI's JSON document without its ``schema_version`` and ``command``
    (``inputs``, ``laws``, ``chosen``, ``prediction``, ``envelope``, ``resistance``,
    ``warnings``) as a dict; ``format="toml"``: the fitted ``[[fade]]`` block, the text the CLI
    prints with ``--format toml``. Warnings are also raised as :class:`EaplanWarning`.

    ``pooled=True`` fits the pooled model across the cells of the ``capacity`` file (a cell
    column ``cell_col``, default ``cell``; ``ea_fit::pooled``): the CLI's ``fade fit --pooled``
    document (``laws``, ``chosen``, ``population``, ``packs``, ``envelope``) or its
    ``[[fade]]`` block. ``covariates=["load_a", ...]`` are per-cell covariate columns of a
    pooled fit (the CLI's ``--covariate``), ``covariate_at={"load_a": 14.0}`` their reference
    values (``--covariate-at``).
    """
    return _eaplan.fade_fit(locals())


@overload
def charge_fit(
    *,
    records: str | os.PathLike[str] | None = None,
    cell: str | os.PathLike[str] | None = None,
    cells: str | os.PathLike[str] | None = None,
    full_voltage_v: float = 4.2,
    one_c_a: float | None = None,
    c_ref: float = 1.0,
    format: Literal["json"] = "json",
) -> dict[str, Any]: ...
@overload
def charge_fit(
    *,
    records: str | os.PathLike[str] | None = None,
    cell: str | os.PathLike[str] | None = None,
    cells: str | os.PathLike[str] | None = None,
    full_voltage_v: float = 4.2,
    one_c_a: float | None = None,
    c_ref: float = 1.0,
    format: Literal["toml"],
) -> str: ...
def charge_fit(
    *,
    records: str | os.PathLike[str] | None = None,
    cell: str | os.PathLike[str] | None = None,
    cells: str | os.PathLike[str] | None = None,
    full_voltage_v: float = 4.2,
    one_c_a: float | None = None,
    c_ref: float = 1.0,
    format: str = "json",
) -> dict[str, Any] | str:
    """Fits the charge resistance ``R_ch`` to timed CC-CV charges of one cell (``records=`` with
    ``cell=``, a cell file of ``discharge fit``) or the charge exponent ``k`` of the fade to the
    capacity checks of cells charged at different rates (``cells=``), as ``eaplan charge fit``.

    ``format="json"``: the CLI's JSON document without its ``schema_version`` and ``command``
    (``inputs``, ``fit``, ``results``, ``warnings``) as a dict; ``format="toml"``: the
    scenario-file line the CLI prints with ``--format toml``. Warnings are also raised as
    :class:`EaplanWarning`.
    """
    return _eaplan.charge_fit(locals())


# --------------------------------------------------------------------------------------------
# Fleets


def fleet_simulate(
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    *,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
) -> dict[str, Any]:
    """A whole fleet over years (``eaplan fleet simulate``): ``{"summary": dict, "cost_split":
    dict, "per_year": columns, "groups": columns, "routes": columns, "packs": columns, "tails":
    columns}``, ``"turnaround": columns`` when the file states a charge, ``ground_min`` or an
    operating day, and ``"bases": columns`` when it has ``[[base]]`` chargers; a value that is
    none (a pack still in service at the end has no ``retired_day``, a fleet whose packs do not
    retire no ``mean_pack_flights``) is NaN (the CLI's JSON ``null``). ``config``: a fleet file
    (path), a dict with its schema, or ``None`` for the built-in example (``eaplan fleet
    init``).

    With ``draws=N`` (``eaplan fleet simulate --draws N --seed S``): the bands of the fleet's
    packs bought, replacements, flights lost, cost per km, ... (row ``fleet``) and of each year
    (rows ``year N``) over N draws of the file's uncertainty tables and pack-to-pack variation,
    and the probability ``no_flight_lost``: ``{"study", "draws", "bands", "probabilities",
    "warnings"}`` (Ctrl-C stops the run).

    ``exact=True`` (the CLI's ``--exact``) flies every flight of every pack; the default jumps
    the stretches of days in which no pack can stop (every pack ends for the same reason, each
    retired pack's life within +-1 flight of the exact engine's; ``ea_fleet::Engine``). The
    same keyword, with the same meaning, on every fleet function.
    """
    return _eaplan.fleet_simulate(config, exact, {"draws": draws, "seed": seed})


def fleet_update(
    fleet: dict[str, Any] | str | os.PathLike[str],
    checks: str | os.PathLike[str],
    *,
    draws: int | None = None,
    seed: int | None = None,
    today_day: int | None = None,
    today: str | None = None,
    noise_soh: float | None = None,
    exact: bool = False,
) -> dict[str, Any]:
    """A fleet that learns (``eaplan fleet update --fleet F --checks C``).

    Each checked tail's latest checked pack's (its first, or a replacement ``<tail>#<n>``) fade
    factor from its capacity checks (CSV: ``tail`` or ``pack``, ``capacity_ah`` or ``soh``,
    ``flights`` and/or ``date`` (YYYY-MM-DD), optional ``dcir_mohm``), and the replan: the keys
    of :func:`fleet_simulate` plus ``"retirement": columns`` (per tail: the pack, its checks,
    its factor's and its retirement P10/P50/P90; NaN where the CLI's JSON has ``null``) and
    ``"update": {"checks", "today_day", "noise_soh"}`` (and ``"today_date"`` with ``[fleet]
    start_date``, whose retirement columns then add ``retire_date_p10/p50/p90``, None beyond
    the horizon). ``"rotations"``: columns of the rotations the rule proposes (``tail_from``,
    ``tail_to``, ``saving_usd``, ...; empty columns when none) and ``"rotations_note"``, the
    rule's finding in words.

    With ``draws=N``: the bands of ``fleet_simulate(draws=N)`` with the learned packs, and
    ``"retirement"``. ``today_day`` (default the day of the latest check), ``today`` (a date
    ``"YYYY-MM-DD"``, needs ``[fleet] start_date``) and ``noise_soh`` (default 0.01) as
    ``--today-day``, ``--today`` and ``--noise-soh``; ``exact`` as in :func:`fleet_simulate`.
    """
    kw = locals()
    return _eaplan.fleet_update(kw.pop("fleet"), kw.pop("checks"), kw.pop("exact"), kw)


def fleet_optimize(
    config: dict[str, Any] | str | os.PathLike[str] | None = None,
    *,
    speed_kmh: tuple[float, float] | tuple[float, float, float] | None = None,
    batteries: str | Sequence[str] | None = None,
    policy: str | Sequence[str] | None = None,
    spares: tuple[int, int] | tuple[int, int, int] | None = None,
    spares_for: float | None = None,
    service: float | None = None,
    confidence: float | None = None,
    draws: int | None = None,
    seed: int | None = None,
    charge_rate: str | tuple[float, float] | tuple[float, float, float] | None = None,
    cv: str | tuple[float, float] | tuple[float, float, float] | None = None,
    exact: bool = False,
) -> dict[str, Any]:
    """The cruise speed per route and the battery per group that minimise the fleet's cost per
    km (``eaplan fleet optimize``): ``{"routes": columns, "groups": columns,
    "file_cost_per_km_usd", "best_cost_per_km_usd", "saving_usd_per_km", "evaluations"}``.
    ``speed_kmh`` is a ``(min, max[, step])`` grid, default ``(60, 200, 1)`` as ``eaplan fleet
    optimize``.

    With ``spares_for=P`` (``eaplan fleet optimize --spares-for P --draws N --seed S``): the
    smallest initial spares count per pack type with P(no flight lost) >= P over ``draws``
    draws (default 1000, the CLI's); with ``service=F`` (and ``confidence=C``, default 0.9:
    ``--service F --confidence C``) the smallest whose fleet flies at least F of its scheduled
    flights on at least C of the draws; ``{"spares", "probability", "probability_one_fewer",
    "evaluations", "draws", "seed", "warnings"}`` (Ctrl-C stops the search); with
    ``policy="on-retirement,forecast"`` (``--policy``) the smallest spares of each policy, the
    chosen ``"policy"`` and ``"policies"`` (columns) beside them.

    ``policy=`` (names or a comma list) and ``spares=(min, max[, step])`` (whole packs) search
    the ``[spares]`` policy and initial spares beside the speeds and batteries (``--policy``,
    ``--spares``); the answer then has ``"spares"``: ``{policy, best_policy, spares,
    best_spares, policies_searched, spares_searched}``, and ``groups`` their ``best_policy`` /
    ``best_spares``.

    With ``charge_rate="0.5..3:0.25"`` (C; or ``(min, max[, step])``) and optionally
    ``cv="4.0..4.2:0.05"`` (V per cell), instead of the speed search (``--charge-rate``,
    ``--cv``): per route with a charge, the fleet at every charge (``ea_fleet::charge_rates``),
    ``{"rows": columns, "best": [dict], "objective", "absent": {key: why}, "evaluations",
    "warnings"}``; with ``draws=`` (and ``seed=``) each row's ``p_no_flight_lost``. ``exact``
    as in :func:`fleet_simulate`.
    """
    kw = locals()
    return _eaplan.fleet_optimize(kw.pop("config"), kw.pop("exact"), kw)


def fleet_compare(
    a: dict[str, Any] | str | os.PathLike[str],
    b: dict[str, Any] | str | os.PathLike[str],
    *,
    exact: bool = False,
) -> dict[str, Any]:
    """Two plans side by side (``eaplan fleet compare --fleet a --fleet b``): ``{"headline":
    columns (metric, a, b, difference, change_pct), "per_year": columns (year, a_cost_usd,
    b_cost_usd, cost_difference_usd, ...), "warnings"}``; a figure one plan does not have is NaN
    (the CLI's JSON ``null``). ``exact`` as in :func:`fleet_simulate`."""
    return _eaplan.fleet_compare(a, b, exact)


def fleet_report(
    fleet: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    compare: str | os.PathLike[str] | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
) -> str:
    """Writes the fleet report of the fleet file ``fleet`` to ``out`` (``eaplan fleet report
    --fleet FLEET --out OUT [--compare COMPARE] [--draws N --seed S]``): one self-contained
    HTML page, byte for byte the CLI's, written atomically (a failed run leaves no file).
    Returns the page's headline, the CLI's first line. Warnings go to Python's ``warnings``;
    Ctrl-C stops a run with draws. ``exact=True``: both plans flown by the exact engine
    (``--exact``; see :func:`fleet_simulate`)."""
    return _eaplan.fleet_report(fleet, out, compare, exact, {"draws": draws, "seed": seed})

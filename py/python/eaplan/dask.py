"""Monte Carlo runs of eaplan, serially or spread over a ``dask.distributed`` cluster.

:func:`run_montecarlo` is the library's Monte Carlo (the CLI's ``--draws N --seed S``): it
splits the draw numbers ``0 .. draws`` into ranges, has each worker compute the mergeable
statistics of its range (:func:`eaplan.montecarlo_stats`: quantile sketches and event counts,
a few kB whatever the range), gathers and merges them (:func:`eaplan.montecarlo_merge`) and
returns the bands (:func:`eaplan.montecarlo_report`). Draw ``k`` depends only on the scenario,
the seed and ``k``, and merging is exact, so the answer equals the serial run's, bit for bit,
whatever the ranges or the cluster::

    bands = eaplan.dask.run_montecarlo("lifetime", 100_000, seed=1, speed_kmh=100.0,
                                       config="scenario.toml", client=client)

The older path below (:func:`sample_draws` → :func:`run_batch` → :func:`eaplan.lifetime_batch`,
one row per draw with numpy's generator) is deprecated in favour of it and will be removed in
the next release.

A batch is a table of *draws*, one lifetime each: a fade law and its coefficients, the pack
capacity and the cruise speed, and for the UAM fixed-leg mission the leg and its DOD limit (see
:func:`sample_draws`). :func:`run_batch` cuts it into chunks
and makes one Rust call (:func:`eaplan.lifetime_batch`, itself parallel over the draws of the
chunk) per chunk, on the workers of a Dask cluster when a client is given, else in this
process; the rows come back in draw order as a ``pandas.DataFrame``, the same whatever the
chunking or the cluster.

On a real cluster, install the same ``eaplan`` wheel on every worker, then::

    from distributed import Client
    client = Client("tcp://scheduler.example:8786")   # the scheduler's address
    df = eaplan.dask.run_batch(eaplan.dask.sample_draws(100_000, seed=1), client=client,
                               chunk_size=5_000)

(or ``Client(scheduler_file=...)``, or any ``dask_jobqueue``/``dask_kubernetes`` cluster's
``Client(cluster)``). ``dask``, ``distributed`` and ``pandas`` are needed only here: install
``eaplan[dask]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from . import _eaplan
from ._fleet_split import gather_fleet, run_fleet, split_fleet

if TYPE_CHECKING:  # pragma: no cover
    import pandas

__all__ = [
    "COLUMNS",
    "gather_fleet",
    "run_batch",
    "run_chunk",
    "run_fleet",
    "run_montecarlo",
    "sample_draws",
    "split_fleet",
]

#: The columns of a table of draws, as :func:`eaplan.lifetime_batch` takes them.
COLUMNS = (
    "law", "name", "alpha", "alpha_exp", "beta", "capacity_ah", "speed_kmh", "leg_km", "dod_max",
)

_Draws = Mapping[str, Any]


def sample_draws(
    n: int,
    seed: int,
    *,
    spread: float = 0.1,
    speed_kmh: tuple[float, float] = (60.0, 140.0),
    capacity_ah: tuple[float, float] | None = None,
    leg_km: tuple[float, float] | None = None,
    dod_max: tuple[float, float] | None = None,
    config: Mapping[str, Any] | None = None,
) -> dict[str, npt.NDArray[Any]]:
    """``n`` draws from a seeded ``numpy.random.Generator``.

    Each draw picks one fade scenario of ``config`` (default: the paper's three), multiplies its
    ``alpha`` and ``alpha_exp`` by independent log-normal factors of sigma ``spread`` (``beta``
    is kept), and draws a cruise speed uniformly in ``speed_kmh`` and, if ``capacity_ah`` is
    given, a capacity uniformly in it. With ``leg_km`` the draws are of the UAM fixed-leg
    mission: a leg uniformly in ``leg_km`` and, if ``dod_max`` is given, a DOD limit uniformly in
    it (else the default 50 %). The same ``seed`` gives the same draws.
    """
    if n < 0:
        raise ValueError(f"invalid n = {n}: expected an integer >= 0")
    if not (np.isfinite(spread) and spread >= 0):
        raise ValueError(f"invalid spread = {spread}: expected a finite number >= 0")
    fades = list((config or _eaplan.default_config())["fade"])
    if not fades:
        raise ValueError("invalid fade: at least one [[fade]] scenario is required")
    rng = np.random.default_rng(seed)
    pick = rng.integers(0, len(fades), size=n)
    f_alpha = rng.lognormal(0.0, spread, size=n)
    f_exp = rng.lognormal(0.0, spread, size=n)
    lo, hi = speed_kmh
    speeds = rng.uniform(lo, hi, size=n)
    caps = (
        rng.uniform(capacity_ah[0], capacity_ah[1], size=n)
        if capacity_ah is not None
        else np.full(n, np.nan)
    )
    legs = rng.uniform(leg_km[0], leg_km[1], size=n) if leg_km is not None else None
    dods = rng.uniform(dod_max[0], dod_max[1], size=n) if dod_max is not None else None
    if dods is not None and legs is None:
        raise ValueError("dod_max applies only to the fixed-leg mission: give leg_km too")
    law = np.array([fades[i]["law"] for i in pick], dtype=object)
    name = np.array([fades[i]["name"] for i in pick], dtype=object)
    alpha = np.array([fades[i]["alpha"] for i in pick], dtype=float) * f_alpha
    alpha_exp = np.array([fades[i].get("alpha_exp", np.nan) for i in pick], dtype=float) * f_exp
    beta = np.array([fades[i].get("beta", np.nan) for i in pick], dtype=float)
    draws = {
        "law": law,
        "name": name,
        "alpha": alpha,
        "alpha_exp": alpha_exp,
        "beta": beta,
        "capacity_ah": caps,
        "speed_kmh": speeds,
    }
    if legs is not None:
        draws["leg_km"] = legs
    if dods is not None:
        draws["dod_max"] = dods
    return draws


def _columns(draws: _Draws) -> dict[str, npt.NDArray[Any]]:
    missing = [c for c in ("law", "alpha", "speed_kmh") if c not in draws]
    if missing:
        raise ValueError(f"invalid draws: missing column(s) {', '.join(missing)}")
    out: dict[str, npt.NDArray[Any]] = {}
    for c in COLUMNS:
        if c in draws:
            dtype = object if c in ("law", "name") else float
            out[c] = np.asarray(draws[c], dtype=dtype)
    n = len(out["law"])
    for c, v in out.items():
        if v.ndim != 1 or len(v) != n:
            raise ValueError(f"invalid draws: column {c} has {len(v)} values, law has {n}")
    return out


def run_chunk(
    draws: _Draws,
    *,
    offset: int = 0,
    dod_ref: str = "design",
    config: Mapping[str, Any] | str | None = None,
    max_cycles: int = _eaplan.DEFAULT_MAX_CYCLES,
) -> dict[str, npt.NDArray[Any]]:
    """One Rust call for one chunk of draws; ``draw`` numbers start at ``offset``."""
    cols = _columns(draws)
    return _eaplan.lifetime_batch(
        **cols,
        dod_ref=dod_ref,
        config=dict(config) if isinstance(config, Mapping) else config,
        max_cycles=max_cycles,
        draw_offset=offset,
    )


def run_batch(
    draws: _Draws,
    *,
    client: Any = None,
    chunk_size: int = 100,
    dod_ref: str = "design",
    config: Mapping[str, Any] | str | None = None,
    max_cycles: int = _eaplan.DEFAULT_MAX_CYCLES,
) -> pandas.DataFrame:
    """Every draw's lifetime as a ``pandas.DataFrame`` in draw order.

    ``client``: a ``distributed.Client`` (one task per chunk of ``chunk_size`` draws, gathered
    back here), or ``None`` to run the chunks one after the other in this process. The result is
    the same either way.
    """
    import pandas as pd

    if chunk_size < 1:
        raise ValueError(f"invalid chunk_size = {chunk_size}: expected an integer >= 1")
    cols = _columns(draws)
    n = len(cols["law"])
    chunks: Sequence[tuple[int, dict[str, npt.NDArray[Any]]]] = [
        (i, {k: v[i : i + chunk_size] for k, v in cols.items()}) for i in range(0, n, chunk_size)
    ]
    cfg = dict(config) if isinstance(config, Mapping) else config
    if client is None:
        parts = [
            run_chunk(c, offset=i, dod_ref=dod_ref, config=cfg, max_cycles=max_cycles)
            for i, c in chunks
        ]
    else:
        futures = [
            client.submit(
                run_chunk,
                c,
                offset=i,
                dod_ref=dod_ref,
                config=cfg,
                max_cycles=max_cycles,
                pure=False,
            )
            for i, c in chunks
        ]
        parts = client.gather(futures)
    if not parts:
        return pd.DataFrame(run_chunk(cols, dod_ref=dod_ref, config=cfg, max_cycles=max_cycles))
    return pd.DataFrame({k: np.concatenate([p[k] for p in parts]) for k in parts[0]})


def _stats_chunk(study: str, first: int, count: int, seed: int, kwargs: dict[str, Any]) -> str:
    """The serialised statistics of draws ``first .. first + count`` (runs on a worker)."""
    return _eaplan.montecarlo_stats(study, draws=count, seed=seed, first_draw=first, **kwargs)


def run_montecarlo(
    study: str,
    draws: int,
    *,
    seed: int = 0,
    client: Any = None,
    chunk_size: int = 1000,
    **kwargs: Any,
) -> dict[str, Any]:
    """The bands of ``study`` (``"lifetime"`` or ``"optimize"``) over ``draws`` draws.

    ``kwargs`` are those of :func:`eaplan.montecarlo_stats` (``speed_kmh``, ``mission``,
    ``config``, ...; the scenario must carry ``uncertainty`` tables). ``client``: a
    ``distributed.Client`` (one task per range of ``chunk_size`` draws), or ``None`` to run the
    ranges in this process. The result is :func:`eaplan.montecarlo_report`'s dict, identical
    either way.
    """
    if not isinstance(draws, int) or isinstance(draws, bool) or draws < 1:
        raise ValueError(f"invalid draws = {draws}: expected an integer >= 1")
    if not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"invalid chunk_size = {chunk_size}: expected an integer >= 1")
    if isinstance(kwargs.get("config"), Mapping):
        kwargs["config"] = dict(kwargs["config"])
    ranges = [(i, min(chunk_size, draws - i)) for i in range(0, draws, chunk_size)]
    if client is None:
        parts = [_stats_chunk(study, i, n, seed, kwargs) for i, n in ranges]
    else:
        futures = [
            client.submit(_stats_chunk, study, i, n, seed, kwargs, pure=False) for i, n in ranges
        ]
        parts = client.gather(futures)
    return dict(_eaplan.montecarlo_report(_eaplan.montecarlo_merge(parts)))

"""Monte Carlo runs of eaplan, serially or spread over a ``dask.distributed`` cluster.

:func:`run_montecarlo` is the library's Monte Carlo (the CLI's ``--draws N --seed S``): it
splits the draw numbers ``0 .. draws`` into ranges, has each worker compute the mergeable
statistics of its range (:func:`eaplan.montecarlo_stats`: quantile sketches and event counts,
a few kB whatever the range), gathers and merges them (:func:`eaplan.montecarlo_merge`) and
returns the bands (:func:`eaplan.montecarlo_report`) with the run's warnings
(:func:`eaplan.montecarlo_warnings`). Draw ``k`` depends only on the scenario (or fleet), the
seed and ``k``, and merging is exact, so the answer equals the serial run's, bit for bit,
whatever the ranges or the cluster::

    bands = eaplan.dask.run_montecarlo("lifetime", 100_000, seed=1, speed_kmh=100.0,
                                       config="scenario.toml", client=client)
    fleet = eaplan.dask.run_montecarlo("fleet", 1_000, seed=1, config="fleet.toml",
                                       client=client)   # = eaplan.fleet_simulate(..., draws=)

On a real cluster, install the same ``eaplan`` wheel on every worker, then pass
``client=Client("tcp://scheduler.example:8786")`` (or ``Client(scheduler_file=...)``, or any
``dask_jobqueue``/``dask_kubernetes`` cluster's ``Client(cluster)``). :func:`run_fleet` splits
one fleet by group instead (see :mod:`eaplan._fleet_split`). ``dask`` and ``distributed`` are
needed only for a client: install ``eaplan[dask]``.

The older per-draw path (``sample_draws`` -> ``run_batch`` -> ``eaplan.lifetime_batch``, one
row per draw from numpy's generator) was removed: see the CHANGELOG.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import eaplan

from ._fleet_split import gather_fleet, run_fleet, split_fleet

__all__ = [
    "gather_fleet",
    "run_fleet",
    "run_montecarlo",
    "split_fleet",
]


def _stats_chunk(study: str, first: int, count: int, seed: int, kwargs: dict[str, Any]) -> str:
    """The serialised statistics of draws ``first .. first + count`` (runs on a worker)."""
    return eaplan.montecarlo_stats(study, draws=count, seed=seed, first_draw=first, **kwargs)


def run_montecarlo(
    study: str,
    draws: int,
    *,
    seed: int = 0,
    client: Any = None,
    chunk_size: int = 1000,
    **kwargs: Any,
) -> dict[str, Any]:
    """The bands of ``study`` over ``draws`` draws: ``"lifetime"``, ``"sweep"``, ``"optimize"``
    (a scenario with ``uncertainty`` tables) or ``"fleet"`` (a fleet file's draws, as
    ``eaplan.fleet_simulate(config, draws=, seed=)``).

    ``kwargs`` are those of :func:`eaplan.montecarlo_stats` (``speed_kmh``, ``mission``,
    ``draw_window_kmh``, ``config``, ...). ``client``: a ``distributed.Client`` (one task per
    range of ``chunk_size`` draws), or ``None`` to run the ranges in this process. The result is
    :func:`eaplan.montecarlo_report`'s dict with the run's ``warnings`` (also emitted as
    :class:`eaplan.EaplanWarning`), identical either way and equal to the serial call's.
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
    merged = eaplan.montecarlo_merge(parts)
    report = dict(eaplan.montecarlo_report(merged))
    report["warnings"] = list(eaplan.montecarlo_warnings(study, merged, **kwargs))
    for w in report["warnings"]:
        warnings.warn(w, eaplan.EaplanWarning, stacklevel=2)
    return report

"""eaplan: battery-life planning for electric aircraft, from Python.

The functions mirror the ``eaplan`` command line (same inputs, same results, same error
messages) and run the Rust core with the GIL released:

* :func:`lifetime` -- per-cycle history at constant speed (``eaplan lifetime``);
* :func:`sweep` -- lifetime totals over speeds x scenarios (``eaplan sweep``);
* :func:`optimize` -- the speed of most lifetime endurance or range (``eaplan optimize``);
* :func:`uam` / :func:`uam_lifetime` -- the fixed-leg UAM mission: most flights per battery and
  speed, crossovers, per-flight history (``eaplan optimize|lifetime --mission uam``);
* :func:`discharge_fit` / :func:`discharge_simulate` -- Traub constant-power discharge from
  constant-current curves (``eaplan discharge fit|simulate``);
* :func:`lifetime_batch` -- one lifetime per draw of fade law, capacity and speed (Monte Carlo;
  :mod:`eaplan.dask` spreads it over a cluster);
* :func:`presets`, :func:`default_config`, :func:`to_toml` -- scenarios.

Tabular results are a ``dict`` of equal-length numpy arrays named like the CLI's columns, so
``pandas.DataFrame(eaplan.sweep())`` just works. Arguments carry their unit in their name
(``speed_kmh``, ``capacity_ah``). ``config`` is a dict with the schema of the scenario TOML
file (see :func:`default_config`) or the path of such a file. Bad input raises ``ValueError``
with the CLI's message (``TypeError`` for arguments of the wrong type).
"""

from ._eaplan import (
    DEFAULT_MAX_CYCLES,
    DEFAULT_STEPS_PER_HOUR,
    InfeasibleMissionError,
    __version__,
    default_config,
    discharge_fit,
    discharge_simulate,
    lifetime,
    lifetime_batch,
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
    "InfeasibleMissionError",
    "__version__",
    "default_config",
    "discharge_fit",
    "discharge_simulate",
    "lifetime",
    "lifetime_batch",
    "optimize",
    "presets",
    "sweep",
    "to_toml",
    "uam",
    "uam_lifetime",
]

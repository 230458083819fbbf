"""Type stubs of the extension module ``eaplan._eaplan`` (checked with ``mypy.stubtest``).

The native half of ``eaplan``: the public functions, their signatures and their documentation
are in ``eaplan/__init__.py``; each passes its keywords to one of these as a dict (``None``:
not given), read by the library's option structs.
"""

import os
from collections.abc import Sequence
from typing import Any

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
    "montecarlo_merge",
    "montecarlo_report",
    "montecarlo_stats",
    "montecarlo_warnings",
    "presets",
    "study",
    "to_toml",
]
__version__: str
DEFAULT_MAX_CYCLES: int
DEFAULT_STEPS_PER_HOUR: int

class InfeasibleMissionError(ValueError):
    """No cruise speed can fly the mission (the CLI's exit code 3)."""

class EaplanWarning(UserWarning):
    """An answer that hit a cap, a bound, an extrapolation or a validity envelope."""

_Kw = dict[str, Any] | None
_Fleet = dict[str, Any] | str | os.PathLike[str]

def presets() -> dict[str, list[str]]: ...
def default_config() -> dict[str, Any]: ...
def to_toml(config: Any) -> str: ...
def study(study: str, kw: _Kw) -> Any: ...
def montecarlo_stats(study: str, kw: _Kw) -> str: ...
def montecarlo_warnings(study: str, stats: str, kw: _Kw) -> list[str]: ...
def montecarlo_merge(parts: Sequence[str]) -> str: ...
def montecarlo_report(stats: str) -> dict[str, Any]: ...
def discharge_fit(kw: _Kw) -> dict[str, Any]: ...
def discharge_simulate(kw: _Kw) -> dict[str, Any]: ...
def fade_fit(kw: _Kw) -> Any: ...
def charge_fit(kw: _Kw) -> Any: ...
def fleet_simulate(config: _Fleet | None, exact: Any, kw: _Kw) -> dict[str, Any]: ...
def fleet_update(fleet: _Fleet, checks: Any, exact: Any, kw: _Kw) -> dict[str, Any]: ...
def fleet_optimize(config: _Fleet | None, exact: Any, kw: _Kw) -> dict[str, Any]: ...
def fleet_compare(a: _Fleet, b: _Fleet, exact: Any) -> dict[str, Any]: ...
def fleet_report(fleet: Any, out: Any, compare: Any, exact: Any, kw: _Kw) -> str: ...

"""Type stubs of the extension module ``eaplan._eaplan`` (checked with ``mypy.stubtest``)."""

import os
from collections.abc import Mapping, Sequence
from typing import Any, Literal, overload

import numpy as np
import numpy.typing as npt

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
__version__: str
DEFAULT_MAX_CYCLES: int
DEFAULT_STEPS_PER_HOUR: int

class InfeasibleMissionError(ValueError):
    """No cruise speed can fly the mission (the CLI's exit code 3)."""

class EaplanWarning(UserWarning):
    """An answer that hit a cap, a bound, an extrapolation or a validity envelope."""

_Floats = float | Sequence[float] | npt.NDArray[np.float64]
_Names = str | Sequence[str]
_Config = dict[str, Any] | str | os.PathLike[str]
_Columns = dict[str, npt.NDArray[Any]]
_Path = str | os.PathLike[str]
# None or "full-discharge", or a dict with the MissionSpec schema:
# {"kind": "fixed-leg", "leg_km": 50.0, "dod_max": 0.5, "dod_ref": "design"}.
_Mission = dict[str, Any] | Literal["full-discharge"] | str | None

def presets() -> dict[str, list[str]]: ...
def default_config() -> dict[str, Any]: ...
def to_toml(config: _Config | None = None) -> str: ...
def lifetime(
    *,
    speed_kmh: float | None = None,
    mission: _Mission = None,
    scenario: _Names | None = None,
    battery: _Names | None = None,
    capacity_ah: float | None = None,
    config: _Config | None = None,
    max_cycles: int | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
) -> _Columns | dict[str, Any]: ...
def sweep(
    *,
    speed_kmh: _Floats | None = None,
    mission: _Mission = None,
    scenario: _Names | None = None,
    battery: _Names | None = None,
    capacity_ah: _Floats | None = None,
    config: _Config | None = None,
    max_cycles: int | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
    power_scale: tuple[float, float] | tuple[float, float, float] | None = None,
) -> _Columns | dict[str, Any]: ...
def optimize(
    *,
    objective: Literal["endurance", "range", "flights"] | str | None = None,
    speed_kmh: tuple[float, float] | tuple[float, float, float] | _Floats | None = None,
    mission: _Mission = None,
    scenario: _Names | None = None,
    battery: _Names | None = None,
    capacity_ah: _Floats | None = None,
    config: _Config | None = None,
    max_cycles: int | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
    draw_window_kmh: float | None = None,
) -> dict[str, Any]: ...
_Study = Literal["lifetime", "sweep", "optimize", "fleet"] | str
_McSpeeds = float | tuple[float, float] | tuple[float, float, float] | _Floats | None
def montecarlo_stats(
    study: _Study,
    *,
    draws: int,
    seed: int | None = None,
    first_draw: int | None = None,
    speed_kmh: _McSpeeds = None,
    objective: Literal["endurance", "range", "flights"] | str | None = None,
    draw_window_kmh: float | None = None,
    mission: _Mission = None,
    scenario: _Names | None = None,
    capacity_ah: float | None = None,
    config: _Config | None = None,
    max_cycles: int | None = None,
) -> str: ...
def montecarlo_merge(parts: Sequence[str]) -> str: ...
def montecarlo_report(stats: str) -> dict[str, Any]: ...
def montecarlo_warnings(
    study: _Study,
    stats: str,
    *,
    speed_kmh: _McSpeeds = None,
    objective: Literal["endurance", "range", "flights"] | str | None = None,
    draw_window_kmh: float | None = None,
    mission: _Mission = None,
    scenario: _Names | None = None,
    capacity_ah: float | None = None,
    config: _Config | None = None,
    max_cycles: int | None = None,
) -> list[str]: ...
# Deprecated aliases (one release): optimize(mission={"kind": "fixed-leg", ...}) and
# lifetime(mission={"kind": "fixed-leg", ...}); they emit a DeprecationWarning.
def uam(
    *,
    leg_km: float,
    speed_kmh: _Floats | None = None,
    dod_max: float | None = None,
    dod_ref: Literal["design", "first-flight"] | str | None = None,
    scenario: _Names | None = None,
    capacity_ah: float | None = None,
    config: _Config | None = None,
    max_cycles: int | None = None,
) -> dict[str, Any]: ...
def uam_lifetime(
    *,
    leg_km: float,
    speed_kmh: float,
    dod_max: float | None = None,
    dod_ref: Literal["design", "first-flight"] | str | None = None,
    scenario: _Names | None = None,
    capacity_ah: float | None = None,
    config: _Config | None = None,
    max_cycles: int | None = None,
) -> _Columns: ...
def discharge_fit(
    *,
    curves: _Path,
    n: float | None = None,
    model: Literal["auto", "rational", "monotone"] | str = "auto",
) -> dict[str, Any]: ...
def discharge_simulate(
    *,
    power_w: float,
    cell: dict[str, Any] | _Path | None = None,
    preset: str | None = None,
    steps_per_hour: int = 180,
    cutoff_voltage_v: float | None = None,
    rate: Literal["auto", "plain"] | str = "auto",
) -> dict[str, Any]: ...

@overload
def charge_fit(
    *,
    records: _Path | None = None,
    cell: _Path | None = None,
    cells: _Path | None = None,
    full_voltage_v: float = 4.2,
    one_c_a: float | None = None,
    c_ref: float = 1.0,
    format: Literal["json"] = "json",
) -> dict[str, Any]: ...
@overload
def charge_fit(
    *,
    records: _Path | None = None,
    cell: _Path | None = None,
    cells: _Path | None = None,
    full_voltage_v: float = 4.2,
    one_c_a: float | None = None,
    c_ref: float = 1.0,
    format: Literal["toml"],
) -> str: ...

@overload
def fade_fit(
    *,
    capacity: _Path | None = None,
    resistance: _Path | None = None,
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
    capacity: _Path | None = None,
    resistance: _Path | None = None,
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

def fleet_simulate(
    config: dict[str, Any] | _Path | None = None,
    *,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
) -> dict[str, Any]: ...
def fleet_update(
    fleet: dict[str, Any] | _Path,
    checks: _Path,
    *,
    draws: int | None = None,
    seed: int | None = None,
    today_day: int | None = None,
    today: str | None = None,
    noise_soh: float | None = None,
    exact: bool = False,
) -> dict[str, Any]: ...
def fleet_compare(
    a: dict[str, Any] | _Path,
    b: dict[str, Any] | _Path,
    *,
    exact: bool = False,
) -> dict[str, Any]: ...
def fleet_report(
    fleet: _Path,
    out: _Path,
    *,
    compare: _Path | None = None,
    draws: int | None = None,
    seed: int | None = None,
    exact: bool = False,
) -> str: ...
def fleet_optimize(
    config: dict[str, Any] | _Path | None = None,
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
) -> dict[str, Any]: ...

//! The fleet planner (`eaplan fleet simulate | update | optimize | compare`): a fleet file, dict
//! or the built-in example and the keywords (read by serde into `ea_fleet::options`) → one
//! library call (`ea_fleet::answer`) → its answer rendered by [`answer`], the same for all.

use ea_fleet::answer::{FleetAnswer, Section};
use ea_fleet::options::{FleetOptimizeOptions, FleetSimulateOptions, FleetUpdateOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{self, given};
use crate::{Failure, interruptible, json_to_py};

/// The Python exception of a fleet error: the class from its kind, the message unchanged.
pub fn error(e: ea_fleet::Error) -> PyErr {
    failure(e).into_err()
}

/// A fleet error while the GIL is released.
pub fn failure(e: ea_fleet::Error) -> Failure {
    Failure(e.kind(), e.to_string())
}

/// A fleet spec from `None` (the built-in example of `eaplan fleet init`), a dict with the fleet
/// file's schema, or the path of a fleet TOML file.
pub fn spec(config: Option<&Bound<'_, PyAny>>) -> PyResult<ea_fleet::FleetSpec> {
    match given(config) {
        None => ea_fleet::FleetSpec::from_toml(ea_fleet::EXAMPLE_TOML, "fleet init").map_err(error),
        Some(c) if c.is_instance_of::<PyDict>() => {
            ea_fleet::FleetSpec::from_value(args::dict_value("config", c)?, "config").map_err(error)
        }
        Some(c) => {
            let path = args::path("config", c)?;
            ea_fleet::FleetSpec::from_file(&path).map_err(error)
        }
    }
}

/// [`spec`] flown by the exact engine when `exact` (`exact=True`, the CLI's `--exact`), else by
/// the default jumps ([`ea_fleet::Engine`]: every pack ends for the same reason, each retired
/// pack's life within ±1 flight of the exact engine's).
pub fn spec_for(config: Option<&Bound<'_, PyAny>>, exact: bool) -> PyResult<ea_fleet::FleetSpec> {
    let mut s = spec(config)?;
    s.engine = ea_fleet::Engine::exact_if(exact);
    Ok(s)
}

/// A fleet answer ([`ea_fleet::answer::FleetAnswer`]) as Python's dict, the one rendering of
/// every fleet function: its warnings to Python's `warnings` first, then each section in order
/// (a row table as numpy columns, a figures map with NaN for none, any other value as JSON
/// has it, `None` for `null`; `warnings` the list).
fn answer<'py>(py: Python<'py>, a: FleetAnswer) -> PyResult<Bound<'py, PyDict>> {
    crate::warn_all(py, &a.warnings)?;
    let d = PyDict::new(py);
    for (k, s) in a.sections {
        match s {
            Section::Value(v) => d.set_item(k, json_to_py(py, &v)?)?,
            Section::Rows(t) => d.set_item(k, crate::columns::dict(py, t)?)?,
            Section::Warnings => d.set_item(k, &a.warnings)?,
            Section::Figures(v) => {
                let f = json_to_py(py, &v)?.cast_into::<PyDict>()?;
                let none: Vec<_> = f.iter().filter(|(_, x)| x.is_none()).collect();
                for (name, _) in none {
                    f.set_item(name, f64::NAN)?;
                }
                d.set_item(k, f)?;
            }
        }
    }
    Ok(d)
}

/// A whole fleet over years (`eaplan fleet simulate`): `{"summary": dict, "cost_split": dict,
/// "per_year": columns, "groups": columns, "routes": columns, "packs": columns, "tails":
/// columns}`, `"turnaround": columns` when the file states a charge, `ground_min` or an
/// operating day, and `"bases": columns` when it has `[[base]]` chargers; a value that is none (a pack still in service at the end has no `retired_day`, a
/// fleet whose packs do not retire no `mean_pack_flights`) is NaN (the CLI's JSON `null`).
///
/// With `draws=N` (`eaplan fleet simulate --draws N --seed S`): the bands of the fleet's packs
/// bought, replacements, flights lost, cost per km, … (row `fleet`) and of each year (rows
/// `year N`) over N draws of the file's uncertainty tables and pack-to-pack variation, and the
/// probability `no_flight_lost`: `{"study", "draws", "bands", "probabilities", "warnings"}`
/// (Ctrl-C stops the run).
///
/// `exact=True` (the CLI's `--exact`) flies every flight of every pack; the default jumps the
/// stretches of days in which no pack can stop (every pack ends for the same reason, each
/// retired pack's life within ±1 flight of the exact engine's; `ea_fleet::Engine`). The same
/// keyword, with the same meaning, on every fleet function.
#[pyfunction]
#[pyo3(signature = (config=None, *, draws=None, seed=None, exact=false))]
pub fn fleet_simulate<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    exact: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_for(config, exact)?;
    let o: FleetSimulateOptions =
        args::kwargs(py, "fleet_simulate", &[("draws", draws), ("seed", seed)])?;
    // On a worker thread, so that Ctrl-C stops a long fleet between its blocks of days.
    let a = interruptible(py, |p| o.run(&spec, p).map_err(failure))?;
    answer(py, a)
}

/// A fleet that learns (`eaplan fleet update --fleet F --checks C`): each checked tail's
/// latest checked pack's (its first, or a replacement `<tail>#<n>`) fade factor from its
/// capacity checks (CSV: `tail` or `pack`, `capacity_ah` or `soh`, `flights` and/or `date`,
/// optional `dcir_mohm`), and the replan: the keys of [`fleet_simulate`] plus
/// `"retirement": columns` (per tail: the pack, its checks, its factor's and its retirement
/// P10/P50/P90; NaN where the CLI's JSON has `null`) and `"update": {"checks", "today_day",
/// "noise_soh"}` (and `"today_date"` with `[fleet] start_date`, whose retirement columns then
/// add `retire_date_p10/p50/p90`, None beyond the horizon). With `draws=N`: the bands of
/// [`fleet_simulate`]`(draws=N)` with the learned packs, and `"retirement"`. `today_day`
/// (default the day of the latest check), `today` (a date `"YYYY-MM-DD"`, needs `[fleet]
/// start_date`) and `noise_soh` (default 0.01) as `--today-day`, `--today` and `--noise-soh`.
/// The checks may give `date` (YYYY-MM-DD) instead of or beside `flights`. `"rotations"`:
/// columns of the rotations the rule proposes (`tail_from`, `tail_to`, `saving_usd`, …; empty
/// columns when none) and `"rotations_note"`, the rule's finding in words.
#[pyfunction]
#[pyo3(signature = (fleet, checks, *, draws=None, seed=None, today_day=None, today=None, noise_soh=None, exact=false))]
#[allow(clippy::too_many_arguments)]
pub fn fleet_update<'py>(
    py: Python<'py>,
    fleet: &Bound<'py, PyAny>,
    checks: &Bound<'py, PyAny>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    today_day: Option<&Bound<'py, PyAny>>,
    today: Option<&Bound<'py, PyAny>>,
    noise_soh: Option<&Bound<'py, PyAny>>,
    exact: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_for(Some(fleet), exact)?;
    let path = args::path("checks", checks)?;
    let o: FleetUpdateOptions = args::kwargs(
        py,
        "fleet_update",
        &[
            ("draws", draws),
            ("seed", seed),
            ("today_day", today_day),
            ("today", today),
            ("noise_soh", noise_soh),
        ],
    )?;
    let a = interruptible(py, |p| o.run(&spec, &path, p).map_err(failure))?;
    answer(py, a)
}

/// The cruise speed per route and the battery per group that minimise the fleet's cost per km
/// (`eaplan fleet optimize`): `{"routes": columns, "groups": columns, "file_cost_per_km_usd",
/// "best_cost_per_km_usd", "saving_usd_per_km", "evaluations"}`. `speed_kmh` is a
/// `(min, max[, step])` grid, default `(60, 200, 1)` as `eaplan fleet optimize`.
///
/// With `spares_for=P` (`eaplan fleet optimize --spares-for P --draws N --seed S`): the smallest
/// initial spares count per pack type with P(no flight lost) ≥ P over `draws` draws (default
/// 1000, the CLI's); with `service=F` (and `confidence=C`, default 0.9: `--service F
/// --confidence C`) the smallest whose fleet flies at least F of its scheduled flights on at
/// least C of the draws; `{"spares", "probability", "probability_one_fewer", "evaluations",
/// "draws", "seed", "warnings"}` (Ctrl-C stops the search); with `policy="on-retirement,forecast"`
/// (`--policy`) the smallest spares of each policy, the chosen `"policy"` and `"policies"`
/// (columns) beside them.
///
/// `policy=` (names or a comma list) and `spares=(min, max[, step])` (whole packs) search the
/// `[spares]` policy and initial spares beside the speeds and batteries (`--policy`,
/// `--spares`); the answer then has `"spares"`: `{policy, best_policy, spares, best_spares,
/// policies_searched, spares_searched}`, and `groups` their `best_policy` / `best_spares`.
///
/// With `charge_rate="0.5..3:0.25"` (C; or `(min, max[, step])`) and optionally
/// `cv="4.0..4.2:0.05"` (V per cell), instead of the speed search (`--charge-rate`, `--cv`):
/// per route with a charge, the fleet at every charge (`ea_fleet::charge_rates`),
/// `{"rows": columns, "best": [dict], "objective", "absent": {key: why}, "evaluations",
/// "warnings"}`; with `draws=` (and `seed=`) each row's `p_no_flight_lost`.
#[pyfunction]
#[pyo3(signature = (config=None, *, speed_kmh=None, batteries=None, policy=None, spares=None, spares_for=None, service=None, confidence=None, draws=None, seed=None, charge_rate=None, cv=None, exact=false))]
#[allow(clippy::too_many_arguments)]
pub fn fleet_optimize<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    batteries: Option<&Bound<'py, PyAny>>,
    policy: Option<&Bound<'py, PyAny>>,
    spares: Option<&Bound<'py, PyAny>>,
    spares_for: Option<&Bound<'py, PyAny>>,
    service: Option<&Bound<'py, PyAny>>,
    confidence: Option<&Bound<'py, PyAny>>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    charge_rate: Option<&Bound<'py, PyAny>>,
    cv: Option<&Bound<'py, PyAny>>,
    exact: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_for(config, exact)?;
    let o: FleetOptimizeOptions = args::kwargs(
        py,
        "fleet_optimize",
        &[
            ("speed_kmh", speed_kmh),
            ("batteries", batteries),
            ("policy", policy),
            ("spares", spares),
            ("spares_for", spares_for),
            ("service", service),
            ("confidence", confidence),
            ("draws", draws),
            ("seed", seed),
            ("charge_rate", charge_rate),
            ("cv", cv),
        ],
    )?;
    let a = interruptible(py, |p| o.run(&spec, p).map_err(failure))?;
    answer(py, a)
}

/// Two plans side by side (`eaplan fleet compare --fleet a --fleet b`): `{"headline": columns
/// (metric, a, b, difference, change_pct), "per_year": columns (year, a_cost_usd, b_cost_usd,
/// cost_difference_usd, …), "warnings"}`; a figure one plan does not have is NaN (the CLI's
/// JSON `null`).
#[pyfunction]
#[pyo3(signature = (a, b, *, exact=false))]
pub fn fleet_compare<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    exact: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let (sa, sb) = (spec_for(Some(a), exact)?, spec_for(Some(b), exact)?);
    let c = py
        .detach(|| ea_fleet::answer::compare(&sa, &sb))
        .map_err(error)?;
    answer(py, c)
}

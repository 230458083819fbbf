//! The fleet planner (`eaplan fleet simulate | optimize`): a fleet file, dict or the built-in
//! example → `ea_fleet` → Python values.

use ea_fleet::options::{FleetOptimizeCall as Call, FleetOptimizeOptions};
use ea_sweep::montecarlo::Draws;
use ea_sweep::table::Table;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{self, given};
use crate::{Failure, interruptible, json_to_py, lib_error};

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
            let v = args::dict_value("config", c)?;
            let mut spec: ea_fleet::FleetSpec =
                ea_sweep::config::from_toml_value(v.clone(), "config").map_err(lib_error)?;
            spec.read_uncertainty(&v);
            spec.resolve_cell(None).map_err(error)?;
            spec.validate().map_err(error)?;
            Ok(spec)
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

fn columns<'py, T: serde::Serialize>(py: Python<'py>, rows: &[T]) -> PyResult<Bound<'py, PyDict>> {
    let t = Table::new(rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    crate::columns::dict(py, t)
}

/// The summary as a dict: a value that is none (the mean pack life of a fleet whose packs do
/// not retire; the CLI's JSON `null`) is NaN, as in the columns.
fn summary<'py>(py: Python<'py>, s: &ea_fleet::report::Summary) -> PyResult<Bound<'py, PyAny>> {
    let d = json_to_py(py, s)?;
    for k in ["mean_pack_flights", "mean_pack_days"] {
        if d.get_item(k).is_ok_and(|x| x.is_none()) {
            d.set_item(k, f64::NAN)?;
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
) -> PyResult<Bound<'py, PyAny>> {
    let spec = spec_for(config, exact)?;
    if let Some(d) = args::draws(draws, seed)? {
        let stats = interruptible(py, |p| {
            ea_fleet::montecarlo::simulate_draws(&spec, &d, p).map_err(failure)
        })?;
        let mut v = stats.report_value();
        v["warnings"] = Vec::<String>::new().into();
        return json_to_py(py, &v);
    }
    // On a worker thread, so that Ctrl-C stops a long fleet between its blocks of days.
    let r = interruptible(py, |p| {
        ea_fleet::simulate_with_progress(&spec, p).map_err(failure)
    })?;
    crate::warn_all(py, &r.warnings)?;
    let d = report_dict(py, &r)?;
    d.set_item("warnings", r.warnings.clone())?;
    Ok(d.into_any())
}

/// A fleet report's sections as the dict of [`fleet_simulate`] (its `warnings` left to the
/// caller, which may add keys of its own before them): `summary`, `cost_split`, the row tables
/// as columns, and `turnaround` and `bases` when the fleet has them.
fn report_dict<'py>(
    py: Python<'py>,
    r: &ea_fleet::report::FleetReport,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("summary", summary(py, &r.summary)?)?;
    d.set_item("cost_split", json_to_py(py, &r.cost_split)?)?;
    d.set_item("per_year", columns(py, &r.per_year)?)?;
    d.set_item("groups", columns(py, &r.groups)?)?;
    d.set_item("routes", columns(py, &r.routes)?)?;
    d.set_item("packs", columns(py, &r.packs)?)?;
    d.set_item("tails", columns(py, &r.tails)?)?;
    if !r.turnaround.is_empty() {
        d.set_item("turnaround", columns(py, &r.turnaround)?)?;
    }
    if !r.bases.is_empty() {
        d.set_item("bases", columns(py, &r.bases)?)?;
    }
    Ok(d)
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
    today_day: Option<u32>,
    today: Option<String>,
    noise_soh: Option<f64>,
    exact: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = spec_for(Some(fleet), exact)?;
    let path = args::path("checks", checks)?;
    let d = args::draws(draws, seed)?;
    let checks =
        ea_io::load_fleet_checks_file(&path).map_err(|e| error(ea_fleet::Error::from(e)))?;
    let opts = ea_fleet::update::UpdateOptions {
        noise_soh: noise_soh.unwrap_or(ea_fleet::update::DEFAULT_NOISE_SOH),
        today_day,
        today_date: today,
    };
    let u = interruptible(py, |_| {
        ea_fleet::update::update(&spec, &checks, &opts).map_err(failure)
    })?;
    let mut warnings = u.warnings.clone();
    warnings.extend(u.report.warnings.iter().cloned());
    crate::warn_all(py, &warnings)?;
    let meta = serde_json::json!({
        "checks": u.checks,
        "today_day": u.today_day,
        "noise_soh": opts.noise_soh,
    });
    let mut meta = meta;
    if let Some(d) = &u.today_date {
        meta["today_date"] = serde_json::Value::from(d.as_str());
    }
    if let Some(d) = d {
        let stats = interruptible(py, |p| {
            ea_fleet::montecarlo::simulate_draws_learned(&spec, &d, p, &u).map_err(failure)
        })?;
        let mut v = stats.report_value();
        v["warnings"] = warnings.into();
        v["update"] = meta;
        let out = json_to_py(py, &v)?;
        out.set_item("retirement", columns(py, &u.tails)?)?;
        out.set_item("rotations", columns(py, &u.rotations)?)?;
        out.set_item("rotations_note", &u.rotations_note)?;
        return Ok(out);
    }
    let d = report_dict(py, &u.report)?;
    d.set_item("retirement", columns(py, &u.tails)?)?;
    d.set_item("rotations", columns(py, &u.rotations)?)?;
    d.set_item("rotations_note", &u.rotations_note)?;
    d.set_item("update", json_to_py(py, &meta)?)?;
    d.set_item("warnings", warnings)?;
    Ok(d.into_any())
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
    let out = PyDict::new(py);
    let spares = |out: &Bound<'py, PyDict>, a: &ea_fleet::montecarlo::SparesAnswer, d: &Draws| {
        out.set_item("spares", a.spares)?;
        out.set_item("probability", a.probability)?;
        out.set_item("probability_one_fewer", a.probability_one_fewer)?;
        out.set_item("evaluations", a.evaluations)?;
        out.set_item("draws", d.count)?;
        out.set_item("seed", d.seed)
    };
    use ea_fleet::montecarlo as mc;
    match o.call().map_err(error)? {
        Call::ChargeRates(opts) => {
            let t = py
                .detach(|| ea_fleet::charge_rates::charge_rates(&spec, &opts))
                .map_err(error)?;
            crate::warn_all(py, &t.warnings)?;
            out.set_item("rows", columns(py, &t.rows)?)?;
            out.set_item("best", json_to_py(py, &t.best)?)?;
            out.set_item("objective", t.objective)?;
            out.set_item("absent", json_to_py(py, &t.absent)?)?;
            out.set_item("evaluations", t.evaluations)?;
            out.set_item("warnings", t.warnings)?;
        }
        Call::SparesByPolicy {
            policies,
            target,
            service,
            draws: d,
        } => {
            let ans = interruptible(py, |p| {
                mc::spares_by_policy(&spec, &policies, target, service, &d, p).map_err(failure)
            })?;
            crate::warn_all(py, &ans.warnings)?;
            out.set_item("policy", ans.policy)?;
            spares(&out, &ans.spares, &d)?;
            out.set_item("policies", columns(py, &ans.policies)?)?;
            out.set_item("warnings", ans.warnings)?;
        }
        Call::SparesFor { target, draws: d } => {
            let a = interruptible(py, |p| {
                mc::spares_for(&spec, target, &d, p).map_err(failure)
            })?;
            spares(&out, &a, &d)?;
            out.set_item("warnings", Vec::<String>::new())?;
        }
        Call::SparesForService {
            service,
            confidence,
            draws: d,
        } => {
            let a = interruptible(py, |p| {
                mc::spares_for_service(&spec, service, confidence, &d, p).map_err(failure)
            })?;
            spares(&out, &a, &d)?;
            out.set_item("warnings", Vec::<String>::new())?;
        }
        Call::Optimize(opts) => {
            let r = py
                .detach(|| ea_fleet::optimize(&spec, &opts))
                .map_err(error)?;
            out.set_item("routes", columns(py, &r.routes)?)?;
            out.set_item("groups", columns(py, &r.groups)?)?;
            if let Some(sp) = &r.spares {
                out.set_item("spares", json_to_py(py, sp)?)?;
            }
            out.set_item("file_cost_per_km_usd", r.file_cost_per_km_usd)?;
            out.set_item("best_cost_per_km_usd", r.best_cost_per_km_usd)?;
            out.set_item("saving_usd_per_km", r.saving_usd_per_km)?;
            out.set_item("evaluations", r.evaluations)?;
            out.set_item("warnings", r.warnings)?;
        }
    }
    Ok(out)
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
        .detach(|| ea_fleet::compare::compare(&sa, &sb))
        .map_err(error)?;
    crate::warn_all(py, &c.warnings)?;
    let d = PyDict::new(py);
    d.set_item("headline", columns(py, &c.headline)?)?;
    d.set_item("per_year", columns(py, &c.per_year)?)?;
    d.set_item("warnings", c.warnings.clone())?;
    Ok(d)
}

//! The fleet planner (`eaplan fleet simulate | optimize`): a fleet file, dict or the built-in
//! example → `ea_fleet` → Python values.

use ea_sweep::table::Table;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{self, given};
use crate::{Failure, interruptible, json_to_py, lib_error, value_error};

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
    let mut v = serde_json::to_value(s).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    if let Some(o) = v.as_object_mut() {
        for k in ["mean_pack_flights", "mean_pack_days"] {
            if o.get(k).is_some_and(|x| x.is_null()) {
                o.remove(k);
            }
        }
    }
    let d = json_to_py(py, &v)?;
    for (k, x) in [
        ("mean_pack_flights", s.mean_pack_flights),
        ("mean_pack_days", s.mean_pack_days),
    ] {
        if x.is_none() {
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
    if let Some(d) = args::draws(draws, seed, None)? {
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
    let d = args::draws(draws, seed, None)?;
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
    if let Some(c) = given(charge_rate) {
        if [speed_kmh, batteries, policy, spares, spares_for, service]
            .into_iter()
            .any(|o| given(o).is_some())
        {
            return Err(value_error(
                "charge_rate tabulates the fleet as it flies, one route's charge at a time: drop \
                 speed_kmh, batteries, policy, spares, spares_for and service",
            ));
        }
        return charge_rates(py, &spec, c, cv, draws, seed);
    }
    if given(cv).is_some() {
        return Err(value_error("cv applies only with charge_rate"));
    }
    if given(service).is_some() && given(spares_for).is_some() {
        return Err(value_error(
            "give spares_for (P(no flight lost)) or service (fraction of scheduled flights flown), \
             not both",
        ));
    }
    if given(confidence).is_some() && given(service).is_none() {
        return Err(value_error("confidence applies only with service"));
    }
    let svc = match given(service) {
        Some(s) => Some((
            args::number("service", s)?,
            match given(confidence) {
                Some(c) => args::number("confidence", c)?,
                None => 0.9,
            },
        )),
        None => None,
    };
    if let Some(target) = given(spares_for).or(given(service)) {
        let target = args::number("spares_for", target)?;
        if given(speed_kmh).is_some() || given(batteries).is_some() || given(spares).is_some() {
            return Err(value_error(
                "spares_for searches the spares count of the fleet as it flies: drop speed_kmh, \
                 batteries and spares",
            ));
        }
        let thousand = 1000_u32.into_pyobject(py)?.into_any();
        let d = args::draws(Some(given(draws).unwrap_or(&thousand)), seed, None)?
            .ok_or_else(|| value_error("invalid draws: required"))?;
        if given(policy).is_some() {
            let pols = policies(policy)?;
            let (t, f) = match svc {
                Some((s, c)) => (c, Some(s)),
                None => (target, None),
            };
            let ans = interruptible(py, |p| {
                ea_fleet::montecarlo::spares_by_policy(&spec, &pols, t, f, &d, p).map_err(failure)
            })?;
            crate::warn_all(py, &ans.warnings)?;
            let out = PyDict::new(py);
            out.set_item("policy", ans.policy)?;
            out.set_item("spares", ans.spares.spares)?;
            out.set_item("probability", ans.spares.probability)?;
            out.set_item("probability_one_fewer", ans.spares.probability_one_fewer)?;
            out.set_item("evaluations", ans.spares.evaluations)?;
            out.set_item("policies", columns(py, &ans.policies)?)?;
            out.set_item("draws", d.count)?;
            out.set_item("seed", d.seed)?;
            out.set_item("warnings", ans.warnings.clone())?;
            return Ok(out);
        }
        let ans = interruptible(py, |p| {
            match svc {
                Some((s, c)) => ea_fleet::montecarlo::spares_for_service(&spec, s, c, &d, p),
                None => ea_fleet::montecarlo::spares_for(&spec, target, &d, p),
            }
            .map_err(failure)
        })?;
        let out = PyDict::new(py);
        out.set_item("spares", ans.spares)?;
        out.set_item("probability", ans.probability)?;
        out.set_item("probability_one_fewer", ans.probability_one_fewer)?;
        out.set_item("evaluations", ans.evaluations)?;
        out.set_item("draws", d.count)?;
        out.set_item("seed", d.seed)?;
        out.set_item("warnings", Vec::<String>::new())?;
        return Ok(out);
    }
    if given(draws).is_some() {
        return Err(value_error(
            "draws applies to fleet_optimize only with spares_for (the speed and battery search \
             is deterministic)",
        ));
    }
    let batteries = match given(batteries) {
        None => vec!["all".to_string()],
        b => args::names("batteries", b)?,
    };
    let d = ea_fleet::OptimizeOptions::default();
    let (lo, hi, step) = match given(speed_kmh) {
        Some(s) => args::speed_range("speed_kmh", s, d.speed_step_kmh)?,
        None => (d.speed_min_kmh, d.speed_max_kmh, d.speed_step_kmh),
    };
    let opts = ea_fleet::OptimizeOptions {
        speed_min_kmh: lo,
        speed_max_kmh: hi,
        speed_step_kmh: step,
        batteries,
        policies: policies(policy)?,
        spares: spares_range(spares)?,
    };
    let r = py
        .detach(|| ea_fleet::optimize(&spec, &opts))
        .map_err(error)?;
    let d = PyDict::new(py);
    d.set_item("routes", columns(py, &r.routes)?)?;
    d.set_item("groups", columns(py, &r.groups)?)?;
    if let Some(sp) = &r.spares {
        d.set_item("spares", json_to_py(py, sp)?)?;
    }
    d.set_item("file_cost_per_km_usd", r.file_cost_per_km_usd)?;
    d.set_item("best_cost_per_km_usd", r.best_cost_per_km_usd)?;
    d.set_item("saving_usd_per_km", r.saving_usd_per_km)?;
    d.set_item("evaluations", r.evaluations)?;
    d.set_item("warnings", r.warnings.clone())?;
    Ok(d)
}

/// `charge_rate=` / `cv=`: a string of `--charge-rate`'s syntax, or `(min, max[, step])`.
fn charge_axis(
    field: &str,
    obj: &Bound<'_, PyAny>,
    unit: &str,
    step: f64,
) -> PyResult<(f64, f64, f64)> {
    if let Ok(s) = obj.extract::<String>() {
        return ea_fleet::charge_rates::parse_range(field, &s, unit, step).map_err(error);
    }
    let bad = || {
        value_error(format!(
            "invalid {field}: expected a range string \"MIN..MAX[:STEP]\" or a tuple (min, max[, \
             step]) of numbers in {unit}"
        ))
    };
    let t = obj.cast::<pyo3::types::PyTuple>().map_err(|_| bad())?;
    let v: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, x)| args::number(&format!("{field}[{i}]"), &x))
        .collect::<PyResult<_>>()?;
    match v[..] {
        [lo, hi] => Ok((lo, hi, step)),
        [lo, hi, st] => Ok((lo, hi, st)),
        _ => Err(bad()),
    }
}

/// `fleet_optimize(charge_rate=…)`: the charge table ([`fleet_optimize`]).
fn charge_rates<'py>(
    py: Python<'py>,
    spec: &ea_fleet::FleetSpec,
    rate: &Bound<'py, PyAny>,
    cv: Option<&Bound<'py, PyAny>>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = ea_fleet::charge_rates::ChargeRateOptions {
        c_rate: charge_axis("charge_rate", rate, "C", 0.25)?,
        cv_voltage_v: given(cv)
            .map(|c| charge_axis("cv", c, "V", 0.05))
            .transpose()?,
        draws: args::draws(draws, seed, None)?,
    };
    let t = py
        .detach(|| ea_fleet::charge_rates::charge_rates(spec, &opts))
        .map_err(error)?;
    crate::warn_all(py, &t.warnings)?;
    let d = PyDict::new(py);
    d.set_item("rows", columns(py, &t.rows)?)?;
    d.set_item("best", json_to_py(py, &t.best)?)?;
    d.set_item("objective", t.objective)?;
    d.set_item("absent", json_to_py(py, &t.absent)?)?;
    d.set_item("evaluations", t.evaluations)?;
    d.set_item("warnings", t.warnings.clone())?;
    Ok(d)
}

/// `policy=`: `"on-retirement,forecast"` or a list of names (as `--policy`); none: the file's.
fn policies(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<ea_fleet::Policy>> {
    if given(obj).is_none() {
        return Ok(Vec::new());
    }
    args::names("policy", obj)?
        .iter()
        .map(|n| ea_fleet::Policy::from_name(n).map_err(error))
        .collect()
}

/// `spares=`: `(min, max)` or `(min, max, step)` whole packs (as `--spares MIN..MAX:STEP`).
fn spares_range(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(u32, u32, u32)>> {
    let Some(obj) = given(obj) else {
        return Ok(None);
    };
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .and_then(|it| it.collect::<PyResult<Vec<_>>>())
        .map_err(|_| {
            value_error("invalid spares: expected (min, max) or (min, max, step) packs")
        })?;
    let n = |o: &Bound<'_, PyAny>| -> PyResult<u32> {
        let max = u64::from(ea_fleet::montecarlo::MAX_SPARES);
        Ok(args::whole("spares", o, 0, max, &format!("0 to {max} packs"))? as u32)
    };
    match items.as_slice() {
        [a, b] => Ok(Some((n(a)?, n(b)?, 1))),
        [a, b, c] => Ok(Some((n(a)?, n(b)?, n(c)?))),
        _ => Err(value_error(
            "invalid spares: expected (min, max) or (min, max, step) packs",
        )),
    }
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

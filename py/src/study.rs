//! The studies (`lifetime`, `sweep`, `optimize`, their Monte Carlo chunks): keyword arguments →
//! the library's `Request` and `Question` → one [`Study`] → its [`Answer`] as Python values. The
//! refusals, the words and the numbers are the library's, the same as the CLI's.

use ea_model::mission::{DodRef, FixedLegSpec, MissionSpec};
use ea_sweep::montecarlo::{Draws, McStats, Silent};
use ea_sweep::optimize::Objective;
use ea_sweep::request::defaults::{self, Study as DefaultFor};
use ea_sweep::study::{Answer, Axis, Content, PythonView, Question, Study};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

use crate::args::{self, given};
use crate::{Failure, detached, interruptible, json_to_py, lib_error, value_error, warn_all};

/// The default speed step of a question (the range tuple's step when left out).
fn default_step(study: DefaultFor, mission: &MissionSpec) -> f64 {
    defaults::speeds(study, mission.kind()).2
}

/// `objective=`: `"endurance"`, `"range"` or `"flights"`.
fn objective(obj: Option<&str>) -> PyResult<Option<Objective>> {
    obj.map(|o| match o {
        "endurance" => Ok(Objective::Endurance),
        "range" => Ok(Objective::Range),
        "flights" => Ok(Objective::Flights),
        other => Err(value_error(format!(
            "invalid objective \"{}\": expected one of endurance, range, flights",
            ea_sweep::words::shorten(other)
        ))),
    })
    .transpose()
}

/// The answer as Python values: with draws, the bands' report; else the primary table's
/// columns or the dict of sections, as the answer says; its warnings emitted as
/// `EaplanWarning`s.
pub fn answer<'py>(py: Python<'py>, a: Answer) -> PyResult<Bound<'py, PyAny>> {
    warn_all(py, &a.warnings)?;
    if let Some(b) = &a.bands {
        let mut v = report_value(&b.stats);
        v["warnings"] = Value::from(a.warnings.clone());
        return json_to_py(py, &v);
    }
    match a.python {
        PythonView::Columns => {
            let t = a
                .sections
                .into_iter()
                .find(|s| s.name == a.primary)
                .and_then(|s| match s.content {
                    Content::Table(t) => Some(t),
                    Content::Value(_) => None,
                })
                .unwrap_or_default();
            Ok(crate::columns::dict(py, t)?.into_any())
        }
        PythonView::Sections => {
            let d = PyDict::new(py);
            for s in a.sections {
                let Some(key) = s.python else { continue };
                match s.content {
                    Content::Table(t) => d.set_item(key, crate::columns::dict(py, t)?)?,
                    Content::Value(v) => d.set_item(key, json_to_py(py, &v)?)?,
                }
            }
            d.set_item("warnings", a.warnings)?;
            Ok(d.into_any())
        }
    }
}

/// Asks `question` of `request` (with `draws`) and answers in Python: the GIL released, a Monte
/// Carlo run interruptible by Ctrl-C.
pub fn ask<'py>(
    py: Python<'py>,
    request: ea_sweep::request::Request,
    question: Question,
    draws: Option<Draws>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = match draws {
        None => detached(py, || {
            let study = Study::new(request.resolve()?, question, None)?;
            Ok(study.run(&Silent)?)
        })?,
        Some(d) => interruptible(py, |p| {
            let study = Study::new(request.resolve()?, question, Some(d))?;
            Ok(study.run(p)?)
        })?,
    };
    answer(py, a)
}

/// A run's statistics as the dict of `eaplan.montecarlo_report`: `{"study", "draws", "bands":
/// {row: {metric: {"p10", "p50", "p90"} | None}}, "probabilities": {event: p}}`.
pub fn report_value(stats: &McStats) -> Value {
    let r = stats.report();
    let mut bands = serde_json::Map::new();
    for row in &r.rows {
        let mut m = serde_json::Map::new();
        for (metric, b) in &row.bands {
            m.insert(
                metric.clone(),
                b.map_or(
                    Value::Null,
                    |b| serde_json::json!({"p10": b.p10, "p50": b.p50, "p90": b.p90}),
                ),
            );
        }
        bands.insert(row.row.clone(), Value::Object(m));
    }
    let probabilities: serde_json::Map<String, Value> = r
        .events
        .iter()
        .map(|e| (e.name.clone(), Value::from(e.probability)))
        .collect();
    serde_json::json!({
        "study": r.study,
        "draws": r.draws,
        "bands": bands,
        "probabilities": probabilities,
    })
}

/// The life of every scenario at one speed, cycle by cycle (`eaplan lifetime`): full
/// discharge, columns `scenario, cycle, capacity_ah, soh, endurance_h, range_km,
/// cum_endurance_h, cum_range_km`; the fixed leg, columns `scenario, flight, capacity_ah, soh,
/// dod, stress` (`InfeasibleMissionError` when the speed cannot fly the leg); a segments
/// mission, one row per flight with its lowest voltage (`speed_kmh` only for cruise segments
/// without their own).
#[pyfunction]
#[pyo3(signature = (*, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None))]
#[allow(clippy::too_many_arguments)]
pub fn lifetime<'py>(
    py: Python<'py>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    battery: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: Option<&Bound<'py, PyAny>>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let cap = single_capacity(capacity_ah)?;
    let scenario = args::battery_types(battery, scenario)?;
    let request = args::request(mission, scenario, cap, config, max_cycles)?;
    let d = args::draws(draws, seed, None)?;
    let question = Question::Lifetime {
        speed_kmh: args::speed(speed_kmh)?,
    };
    ask(py, request, question, d)
}

/// Lifetimes over speeds × scenarios (× capacities) (`eaplan sweep`): full discharge, columns
/// `scenario, capacity_ah, speed_kmh, current_a, c_rate, cycles, total_endurance_h,
/// total_range_km, end_reason`; the fixed leg (`eaplan sweep --mission uam`), columns
/// `scenario, capacity_ah, speed_kmh, leg_km, dod_max, flights, distance_km, end_reason,
/// first_dod, last_dod`; a segments mission, its lives per speed, or per power factor with
/// `power_scale=(start, end[, step])` (`eaplan sweep --power-scale`). Default speeds: the
/// library's grid for the mission.
///
/// With `draws=N` (`eaplan sweep --draws N --seed S`): the bands of every row from the
/// scenario's uncertainty tables, `{"study", "draws", "bands": {"SCENARIO@SPEED": {metric:
/// {"p10", "p50", "p90"}}}, "probabilities": {"cycle_cap:SCENARIO@SPEED": p, …}, "warnings"}`.
#[pyfunction]
#[pyo3(signature = (*, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, power_scale=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    battery: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: Option<&Bound<'py, PyAny>>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    power_scale: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (cap, caps) = args::capacities(capacity_ah)?;
    let scenario = args::battery_types(battery, scenario)?;
    let request = args::request(mission, scenario, cap, config, max_cycles)?;
    let d = args::draws(draws, seed, None)?;
    let axis = match given(power_scale) {
        Some(p) => Axis::PowerScale {
            scales: args::speed_range("power_scale", p, 0.1)?,
            speed_kmh: args::speed(speed_kmh)?,
        },
        None => Axis::Speed(args::speeds(
            speed_kmh,
            default_step(DefaultFor::Sweep, &request.mission),
        )?),
    };
    let question = Question::Sweep {
        axis,
        capacities_ah: caps,
    };
    ask(py, request, question, d)
}

/// The best cruise speed (`eaplan optimize`). Full discharge: the speed of most lifetime
/// endurance or range per scenario (`objective`, default `"range"`), `speed_kmh` the bounds
/// `(min, max[, step])`, columns as `sweep` plus `objective, at_bound`. A fixed leg or a
/// segments mission (`eaplan optimize --mission uam`): the battery and speed of most flights,
/// `{"mission", "per_speed", "crossovers", "best", "best_per_scenario", "warnings"}`;
/// `speed_kmh` a range `(min, max[, step])` as a tuple, or the speeds themselves as a list or an
/// array.
#[pyfunction]
#[pyo3(signature = (*, objective=None, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, draw_window_kmh=None))]
#[allow(clippy::too_many_arguments)]
pub fn optimize<'py>(
    py: Python<'py>,
    objective: Option<&str>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    battery: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: Option<&Bound<'py, PyAny>>,
    draws: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    draw_window_kmh: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (cap, caps) = args::capacities(capacity_ah)?;
    let scenario = args::battery_types(battery, scenario)?;
    let request = args::request(mission, scenario, cap, config, max_cycles)?;
    let d = args::draws(draws, seed, None)?;
    let question = optimize_question(&request, objective, speed_kmh, caps, draw_window_kmh)?;
    ask(py, request, question, d)
}

fn optimize_question(
    request: &ea_sweep::request::Request,
    objective: Option<&str>,
    speed_kmh: Option<&Bound<'_, PyAny>>,
    capacities_ah: Vec<f64>,
    draw_window_kmh: Option<&Bound<'_, PyAny>>,
) -> PyResult<Question> {
    Ok(Question::Optimize {
        objective: self::objective(objective)?,
        speeds: args::speeds(
            speed_kmh,
            default_step(DefaultFor::Optimize, &request.mission),
        )?,
        capacities_ah,
        draw_window_kmh: given(draw_window_kmh)
            .map(|w| args::number("draw_window_kmh", w))
            .transpose()?,
    })
}

/// One capacity (the studies that take no capacity axis).
fn single_capacity(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    given(obj)
        .map(|c| args::number("capacity_ah", c))
        .transpose()
}

// ---------------------------------------------------------------------------------------------
// Monte Carlo chunks (eaplan.dask)

/// What `montecarlo_stats` / `montecarlo_warnings` run: a study, or a fleet's draws.
enum Run {
    Study(Box<Study>),
    Fleet(Box<ea_fleet::FleetSpec>),
}

#[allow(clippy::too_many_arguments)]
fn run_of(
    py: Python<'_>,
    study: &str,
    d: Draws,
    speed_kmh: Option<&Bound<'_, PyAny>>,
    objective: Option<&str>,
    draw_window_kmh: Option<&Bound<'_, PyAny>>,
    mission: Option<&Bound<'_, PyAny>>,
    scenario: Option<&Bound<'_, PyAny>>,
    capacity_ah: Option<&Bound<'_, PyAny>>,
    config: Option<&Bound<'_, PyAny>>,
    max_cycles: Option<&Bound<'_, PyAny>>,
) -> PyResult<Run> {
    if study == "fleet" {
        if given(speed_kmh).is_some()
            || objective.is_some()
            || given(draw_window_kmh).is_some()
            || given(mission).is_some()
            || given(scenario).is_some()
            || given(capacity_ah).is_some()
        {
            return Err(value_error(
                "the fleet study takes only config (a fleet file, dict or None for the built-in \
                 example): its missions, batteries and capacities are in the fleet file",
            ));
        }
        return Ok(Run::Fleet(Box::new(crate::fleet::spec(config)?)));
    }
    let cap = single_capacity(capacity_ah)?;
    let request = args::request(mission, scenario, cap, config, max_cycles)?;
    let question = match study {
        "lifetime" => Question::Lifetime {
            speed_kmh: args::speed(speed_kmh)?,
        },
        "sweep" => Question::Sweep {
            axis: Axis::Speed(args::speeds(
                speed_kmh,
                default_step(DefaultFor::Sweep, &request.mission),
            )?),
            capacities_ah: Vec::new(),
        },
        "optimize" => {
            optimize_question(&request, objective, speed_kmh, Vec::new(), draw_window_kmh)?
        }
        other => {
            return Err(value_error(format!(
                "invalid study \"{}\": expected lifetime, sweep, optimize or fleet",
                ea_sweep::words::shorten(other)
            )));
        }
    };
    let s = detached(py, || {
        Ok(Study::new(request.resolve()?, question, Some(d))?)
    })?;
    Ok(Run::Study(Box::new(s)))
}

/// The mergeable statistics of draws `first_draw .. first_draw + draws` of `study`
/// (`"lifetime"`, `"sweep"`, `"optimize"` or `"fleet"`), serialised (JSON text): what
/// `eaplan.dask` sends from a worker. Merge with `montecarlo_merge`, read with
/// `montecarlo_report`; `montecarlo_warnings` gives the warnings of the merged run.
#[pyfunction]
#[pyo3(signature = (study, *, draws, seed=None, first_draw=None, speed_kmh=None, objective=None, draw_window_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=None))]
#[allow(clippy::too_many_arguments)]
pub fn montecarlo_stats<'py>(
    py: Python<'py>,
    study: &str,
    draws: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
    first_draw: Option<&Bound<'py, PyAny>>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    objective: Option<&str>,
    draw_window_kmh: Option<&Bound<'py, PyAny>>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: Option<&Bound<'py, PyAny>>,
) -> PyResult<String> {
    let d = args::draws(Some(draws), seed, first_draw)?
        .ok_or_else(|| value_error("invalid draws: required"))?;
    let run = run_of(
        py,
        study,
        d,
        speed_kmh,
        objective,
        draw_window_kmh,
        mission,
        scenario,
        capacity_ah,
        config,
        max_cycles,
    )?;
    let stats = interruptible(py, |p| match &run {
        Run::Study(s) => {
            let nominal = s.nominal()?;
            Ok(s.stats(&nominal, &d, p)?)
        }
        Run::Fleet(spec) => {
            ea_fleet::montecarlo::simulate_draws(spec, &d, p).map_err(crate::fleet::failure)
        }
    })?;
    serde_json::to_string(&stats)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
}

/// The warnings of a (merged) run of `study` with the same arguments as `montecarlo_stats`
/// (without the draws): the nominal answer's, then those of the draws, the CLI's text.
#[pyfunction]
#[pyo3(signature = (study, stats, *, speed_kmh=None, objective=None, draw_window_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=None))]
#[allow(clippy::too_many_arguments)]
pub fn montecarlo_warnings<'py>(
    py: Python<'py>,
    study: &str,
    stats: &str,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    objective: Option<&str>,
    draw_window_kmh: Option<&Bound<'py, PyAny>>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<String>> {
    let stats = read_stats("stats", stats)?;
    let d = Draws::new(stats.draws.max(1), 0);
    let run = run_of(
        py,
        study,
        d,
        speed_kmh,
        objective,
        draw_window_kmh,
        mission,
        scenario,
        capacity_ah,
        config,
        max_cycles,
    )?;
    match run {
        Run::Fleet(_) => Ok(Vec::new()),
        Run::Study(s) => detached(py, || {
            let nominal = s.nominal()?;
            Ok(s.banded(nominal, d, stats).warnings)
        }),
    }
}

/// Serialised statistics read back; `field` names the argument they came in.
fn read_stats(field: &str, text: &str) -> PyResult<McStats> {
    McStats::from_json(field, text).map_err(lib_error)
}

/// Merges serialised statistics of chunks of one run (any order: the result is the same).
#[pyfunction]
pub fn montecarlo_merge(py: Python<'_>, parts: Vec<String>) -> PyResult<String> {
    let mut it = parts.iter();
    let first = it
        .next()
        .ok_or_else(|| lib_error(ea_sweep::Error::invalid("parts", "nothing to merge")))?;
    let mut acc = read_stats("parts", first)?;
    let rest: Vec<McStats> = it
        .map(|p| read_stats("parts", p))
        .collect::<PyResult<_>>()?;
    detached(py, || {
        for p in &rest {
            acc.merge(p)?;
        }
        serde_json::to_string(&acc).map_err(|e| Failure::Internal(e.to_string()))
    })
}

/// The bands and probabilities of serialised statistics: `{"study", "draws", "bands": {row:
/// {metric: {"p10", "p50", "p90"}}}, "probabilities": {event: p}}`.
#[pyfunction]
pub fn montecarlo_report<'py>(py: Python<'py>, stats: &str) -> PyResult<Bound<'py, PyAny>> {
    json_to_py(py, &report_value(&read_stats("stats", stats)?))
}

// ---------------------------------------------------------------------------------------------
// Deprecated aliases (one release)

fn deprecated(py: Python<'_>, message: &std::ffi::CStr) -> PyResult<()> {
    PyErr::warn(
        py,
        &py.get_type::<pyo3::exceptions::PyDeprecationWarning>(),
        message,
        1,
    )
}

/// The fixed-leg mission of the deprecated aliases' keywords.
fn leg_request(
    leg_km: f64,
    dod_max: Option<f64>,
    dod_ref: Option<&str>,
    scenario: Option<&Bound<'_, PyAny>>,
    capacity_ah: Option<&Bound<'_, PyAny>>,
    config: Option<&Bound<'_, PyAny>>,
    max_cycles: Option<&Bound<'_, PyAny>>,
) -> PyResult<ea_sweep::request::Request> {
    let d = FixedLegSpec::default();
    let mut r = args::request(
        None,
        scenario,
        single_capacity(capacity_ah)?,
        config,
        max_cycles,
    )?;
    r.mission = MissionSpec::FixedLeg(FixedLegSpec {
        leg_km,
        dod_max: dod_max.unwrap_or(d.dod_max),
        dod_ref: match dod_ref {
            Some(s) => s.parse::<DodRef>().map_err(lib_error)?,
            None => d.dod_ref,
        },
    });
    r.mission_from_file = false;
    Ok(r)
}

/// Deprecated: `optimize(mission={"kind": "fixed-leg", "leg_km": …})`.
#[pyfunction]
#[pyo3(signature = (*, leg_km, speed_kmh=None, dod_max=None, dod_ref=None, scenario=None, capacity_ah=None, config=None, max_cycles=None))]
#[allow(clippy::too_many_arguments)]
pub fn uam<'py>(
    py: Python<'py>,
    leg_km: f64,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    dod_max: Option<f64>,
    dod_ref: Option<&str>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    deprecated(
        py,
        c"eaplan.uam is deprecated: use eaplan.optimize(mission={\"kind\": \"fixed-leg\", \
          \"leg_km\": ...})",
    )?;
    let r = leg_request(
        leg_km,
        dod_max,
        dod_ref,
        scenario,
        capacity_ah,
        config,
        max_cycles,
    )?;
    let q = optimize_question(&r, None, speed_kmh, Vec::new(), None)?;
    ask(py, r, q, None)
}

/// Deprecated: `lifetime(mission={"kind": "fixed-leg", "leg_km": …}, speed_kmh=…)`.
#[pyfunction]
#[pyo3(signature = (*, leg_km, speed_kmh, dod_max=None, dod_ref=None, scenario=None, capacity_ah=None, config=None, max_cycles=None))]
#[allow(clippy::too_many_arguments)]
pub fn uam_lifetime<'py>(
    py: Python<'py>,
    leg_km: f64,
    speed_kmh: &Bound<'py, PyAny>,
    dod_max: Option<f64>,
    dod_ref: Option<&str>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    deprecated(
        py,
        c"eaplan.uam_lifetime is deprecated: use eaplan.lifetime(mission={\"kind\": \
          \"fixed-leg\", \"leg_km\": ...}, speed_kmh=...)",
    )?;
    let r = leg_request(
        leg_km,
        dod_max,
        dod_ref,
        scenario,
        capacity_ah,
        config,
        max_cycles,
    )?;
    let q = Question::Lifetime {
        speed_kmh: args::speed(Some(speed_kmh))?,
    };
    ask(py, r, q, None)
}

//! The studies (`lifetime`, `sweep`, `optimize`, their Monte Carlo chunks, the deprecated
//! aliases): keyword arguments → the library's [`StudyOptions`] (read by serde, [`args::options`])
//! → its `Request`, `Question` and draws ([`StudyOptions::call`]) → one [`Study`] → its
//! [`Answer`] as Python values. The refusals, the words and the numbers are the library's, the
//! same as the CLI's.

use ea_sweep::front::{Returned, merge_chunks};
use ea_sweep::montecarlo::{Draws, McStats, Silent};
use ea_sweep::options::StudyOptions;
use ea_sweep::study::{Answer, Content, Study};
use pyo3::exceptions::{PyDeprecationWarning, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args;
use crate::{Failure, detached, interruptible, json_to_py, lib_error, warn_all};

/// The keywords every study function takes.
const STUDY: [&str; 10] = [
    "speed_kmh",
    "mission",
    "scenario",
    "battery",
    "capacity_ah",
    "config",
    "max_cycles",
    "draws",
    "seed",
    "exact",
];
/// The keywords of a Monte Carlo chunk's study (`montecarlo_stats`, `montecarlo_warnings`).
const CHUNK: [&str; 8] = [
    "speed_kmh",
    "objective",
    "draw_window_kmh",
    "mission",
    "scenario",
    "capacity_ah",
    "config",
    "max_cycles",
];
/// The keywords of the deprecated aliases.
const ALIAS: [&str; 8] = [
    "leg_km",
    "speed_kmh",
    "dod_max",
    "dod_ref",
    "scenario",
    "capacity_ah",
    "config",
    "max_cycles",
];

/// `func`'s keyword arguments (`takes`), those in `required` present and not `None`.
fn read(
    py: Python<'_>,
    func: &str,
    kw: Option<&Bound<'_, PyDict>>,
    takes: &[&[&str]],
    required: &[&str],
) -> PyResult<StudyOptions> {
    for r in required {
        if args::given(kw.and_then(|d| d.get_item(r).ok().flatten()).as_ref()).is_none() {
            return Err(PyTypeError::new_err(format!(
                "{func}() missing 1 required keyword-only argument: '{r}'"
            )));
        }
    }
    args::options(py, func, kw, &takes.concat())
}

/// The answer as Python values ([`Answer::returned`]: with draws, the bands' report; else the
/// primary table's columns or the dict of sections), its warnings emitted as `EaplanWarning`s.
pub fn answer<'py>(py: Python<'py>, a: Answer) -> PyResult<Bound<'py, PyAny>> {
    warn_all(py, &a.warnings)?;
    Ok(match a.returned() {
        Returned::Value(v) => json_to_py(py, &v)?,
        Returned::Columns(t) => crate::columns::dict(py, t)?.into_any(),
        Returned::Sections { sections, warnings } => {
            let d = PyDict::new(py);
            for (key, content) in sections {
                match content {
                    Content::Table(t) => d.set_item(key, crate::columns::dict(py, t)?)?,
                    Content::Value(v) => d.set_item(key, json_to_py(py, &v)?)?,
                }
            }
            d.set_item("warnings", warnings)?;
            d.into_any()
        }
    })
}

/// Asks `study` with the options `o` and answers in Python: the GIL released, a Monte Carlo
/// run interruptible by Ctrl-C.
fn ask<'py>(py: Python<'py>, study: &str, o: StudyOptions) -> PyResult<Bound<'py, PyAny>> {
    let c = o.call(study).map_err(lib_error)?;
    let (request, question) = (c.request, c.question);
    let a = match c.draws {
        // The wheel returns the tables and the warnings, not the inputs: not built.
        None => detached(py, || {
            Ok(Study::new(request.resolve()?, question, None)?
                .without_inputs()
                .run(&Silent)?)
        })?,
        Some(d) => interruptible(py, |p| {
            Ok(Study::new(request.resolve()?, question, Some(d))?
                .without_inputs()
                .run(p)?)
        })?,
    };
    answer(py, a)
}

/// A study function of keyword arguments (`text_signature` its signature in `help()`): the
/// study's keywords and `extra`, asked as the study of its name .
macro_rules! study_fn {
    ($(#[$doc:meta])* fn $name:ident($sig:literal, [$($extra:literal),*]);) => {
        $(#[$doc])*
        #[pyfunction]
        #[pyo3(signature = (**kw), text_signature = $sig)]
        pub fn $name<'py>(
            py: Python<'py>,
            kw: Option<&Bound<'py, PyDict>>,
        ) -> PyResult<Bound<'py, PyAny>> {
            let name = stringify!($name);
            ask(py, name, read(py, name, kw, &[&STUDY, &[$($extra),*]], &[])?)
        }
    };
}

study_fn! {
    /// The life of every scenario at one speed, cycle by cycle (`eaplan lifetime`): full
    /// discharge, columns `scenario, cycle, capacity_ah, soh, endurance_h, range_km,
    /// cum_endurance_h, cum_range_km`; the fixed leg, columns `scenario, flight, capacity_ah, soh,
    /// dod, stress` (`InfeasibleMissionError` when the speed cannot fly the leg); a segments
    /// mission, one row per flight with its lowest voltage (`speed_kmh` only for cruise segments
    /// without their own). `exact=True` (the CLI's `--exact`, on `sweep` and `optimize` too):
    /// a segments mission on a pack flies every flight by the quadrature, no table of flights.
    fn lifetime("(*, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, exact=False)", []);
}

study_fn! {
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
    fn sweep("(*, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, exact=False, power_scale=None)", ["power_scale"]);
}

study_fn! {
    /// The best cruise speed (`eaplan optimize`). Full discharge: the speed of most lifetime
    /// endurance or range per scenario (`objective`, default `"range"`), `speed_kmh` the bounds
    /// `(min, max[, step])`, columns as `sweep` plus `objective, at_bound`. A fixed leg or a
    /// segments mission (`eaplan optimize --mission uam`): the battery and speed of most flights,
    /// `{"mission", "per_speed", "crossovers", "best", "best_per_scenario", "warnings"}`;
    /// `speed_kmh` a range `(min, max[, step])` as a tuple, or the speeds themselves as a list or an
    /// array.
    fn optimize("(*, objective=None, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, exact=False, draw_window_kmh=None)", ["objective", "draw_window_kmh"]);
}

// ---------------------------------------------------------------------------------------------
// Monte Carlo chunks (eaplan.dask)

/// What `montecarlo_stats` / `montecarlo_warnings` run: a study, or a fleet's draws.
enum Run {
    Study(Box<Study>),
    Fleet(Box<ea_fleet::FleetSpec>),
}

fn run_of(
    py: Python<'_>,
    study: &str,
    kw: Option<&Bound<'_, PyDict>>,
    o: &StudyOptions,
    d: Draws,
) -> PyResult<Run> {
    match detached(py, || Ok(o.chunk(study, d)?))? {
        Some(s) => Ok(Run::Study(Box::new(s))),
        None => {
            let config = kw.and_then(|d| d.get_item("config").ok().flatten());
            Ok(Run::Fleet(Box::new(crate::fleet::spec(config.as_ref())?)))
        }
    }
}

/// The mergeable statistics of draws `first_draw .. first_draw + draws` of `study`
/// (`"lifetime"`, `"sweep"`, `"optimize"` or `"fleet"`), serialised (JSON text): what
/// `eaplan.dask` sends from a worker. Merge with `montecarlo_merge`, read with
/// `montecarlo_report`; `montecarlo_warnings` gives the warnings of the merged run.
#[pyfunction]
#[pyo3(
    signature = (study, **kw),
    text_signature = "(study, *, draws, seed=None, first_draw=None, speed_kmh=None, objective=None, draw_window_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=None)"
)]
pub fn montecarlo_stats(
    py: Python<'_>,
    study: &str,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let func = "montecarlo_stats";
    let o = read(
        py,
        func,
        kw,
        &[&CHUNK, &["draws", "seed", "first_draw"]],
        &["draws"],
    )?;
    let d = o.chunk_draws().map_err(lib_error)?;
    let run = run_of(py, study, kw, &o, d)?;
    let stats = interruptible(py, |p| match &run {
        Run::Study(s) => Ok(s.stats(&s.nominal()?, &d, p)?),
        Run::Fleet(spec) => {
            ea_fleet::montecarlo::simulate_draws(spec, &d, p).map_err(crate::fleet::failure)
        }
    })?;
    serde_json::to_string(&stats).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The warnings of a (merged) run of `study` with the same arguments as `montecarlo_stats`
/// (without the draws): the nominal answer's, then those of the draws, the CLI's text.
#[pyfunction]
#[pyo3(
    signature = (study, stats, **kw),
    text_signature = "(study, stats, *, speed_kmh=None, objective=None, draw_window_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=None)"
)]
pub fn montecarlo_warnings(
    py: Python<'_>,
    study: &str,
    stats: &str,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<String>> {
    let o = read(py, "montecarlo_warnings", kw, &[&CHUNK], &[])?;
    let stats = McStats::from_json("stats", stats).map_err(lib_error)?;
    let d = Draws::new(stats.draws.max(1), 0);
    match run_of(py, study, kw, &o, d)? {
        Run::Fleet(_) => Ok(Vec::new()),
        Run::Study(s) => detached(py, || Ok(s.banded(s.nominal()?, d, stats).warnings)),
    }
}

/// Merges serialised statistics of chunks of one run (any order: the result is the same).
#[pyfunction]
pub fn montecarlo_merge(py: Python<'_>, parts: Vec<String>) -> PyResult<String> {
    detached(py, || {
        serde_json::to_string(&merge_chunks(&parts)?).map_err(Failure::internal)
    })
}

/// The bands and probabilities of serialised statistics: `{"study", "draws", "bands": {row:
/// {metric: {"p10", "p50", "p90"}}}, "probabilities": {event: p}}`.
#[pyfunction]
pub fn montecarlo_report<'py>(py: Python<'py>, stats: &str) -> PyResult<Bound<'py, PyAny>> {
    let stats = McStats::from_json("stats", stats).map_err(lib_error)?;
    json_to_py(py, &stats.report_value())
}

// ---------------------------------------------------------------------------------------------
// Deprecated aliases (one release)

fn deprecated(py: Python<'_>, message: &std::ffi::CStr) -> PyResult<()> {
    PyErr::warn(py, &py.get_type::<PyDeprecationWarning>(), message, 1)
}

/// Deprecated: `optimize(mission={"kind": "fixed-leg", "leg_km": …})`.
#[pyfunction]
#[pyo3(
    signature = (**kw),
    text_signature = "(*, leg_km, speed_kmh=None, dod_max=None, dod_ref=None, scenario=None, capacity_ah=None, config=None, max_cycles=None)"
)]
pub fn uam<'py>(py: Python<'py>, kw: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyAny>> {
    let o = read(py, "uam", kw, &[&ALIAS], &["leg_km"])?;
    deprecated(
        py,
        c"eaplan.uam is deprecated: use eaplan.optimize(mission={\"kind\": \"fixed-leg\", \
          \"leg_km\": ...})",
    )?;
    ask(py, "optimize", o)
}

/// Deprecated: `lifetime(mission={"kind": "fixed-leg", "leg_km": …}, speed_kmh=…)`.
#[pyfunction]
#[pyo3(
    signature = (**kw),
    text_signature = "(*, leg_km, speed_kmh, dod_max=None, dod_ref=None, scenario=None, capacity_ah=None, config=None, max_cycles=None)"
)]
pub fn uam_lifetime<'py>(
    py: Python<'py>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let o = read(py, "uam_lifetime", kw, &[&ALIAS], &["leg_km", "speed_kmh"])?;
    deprecated(
        py,
        c"eaplan.uam_lifetime is deprecated: use eaplan.lifetime(mission={\"kind\": \
          \"fixed-leg\", \"leg_km\": ...}, speed_kmh=...)",
    )?;
    ask(py, "lifetime", o)
}

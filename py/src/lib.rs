//! `eaplan._eaplan`: the Python extension module of eaplan.
//!
//! A thin layer over `ea-model` and `ea-sweep`, like the CLI: it converts Python arguments into
//! the library's [`Request`] (the one place that resolves the scenario source, the selection,
//! the capacity, the pack, the mission and the default speeds), runs the study with the GIL
//! released ([`Python::detach`]), and converts the results into a `dict` of equal-length numpy
//! arrays named like the CLI's columns. No physics, no defaults and no error wording live here.
//!
//! Errors map by the library's [`ErrorKind`], with its message unchanged (the one the CLI
//! prints after `error: `): bad input → `ValueError`, a mission no speed can fly →
//! `InfeasibleMissionError` (a `ValueError`), a bug → `RuntimeError`. Arguments of the wrong
//! Python type raise `TypeError`.
//!
//! One function per study (`lifetime`, `sweep`, `optimize`), each with a `mission=` argument:
//! `None` or `"full-discharge"` (the paper's full discharge), or a dict with the serde schema of
//! [`MissionSpec`] (`{"kind": "fixed-leg", "leg_km": 50, "dod_max": 0.5, "dod_ref": "design"}`).
//! `uam` and `uam_lifetime` are deprecated aliases of `optimize`/`lifetime` on the fixed leg.
#![warn(missing_docs)]

mod columns;

use std::path::PathBuf;

use ea_model::discharge::{
    CellSpec, DEFAULT_STEPS_PER_HOUR, MarchOptions, RateBehaviour, presets as cell_presets,
};
use ea_model::error::{Expected, out_of_range, positive};
use ea_model::lifetime::DEFAULT_MAX_CYCLES;
use ea_model::mission::{DodRef, FixedLegSpec, MissionKind, MissionSpec};
use ea_model::params::{ScenarioSpec, presets as model_presets};
use ea_sweep::ErrorKind;
use ea_sweep::discharge::{FitOptions, ModelChoice, fit_cell, read_cell_spec, write_cell_spec};
use ea_sweep::optimize::{Objective, SpeedBounds};
use ea_sweep::request::defaults::{self, SpeedGrid, Study};
use ea_sweep::request::{Request, Resolved, ScenarioSource};
use ea_sweep::sweep::{SweepTable, sweep_mission};
use ea_sweep::uam::{optimize_uam, uam_history};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyDeprecationWarning, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyList, PyString, PyTuple};
use serde::Serialize;
use serde_json::Value;

use crate::columns::Table;

// ---------------------------------------------------------------------------------------------
// Errors

create_exception!(
    eaplan,
    InfeasibleMissionError,
    PyValueError,
    "No cruise speed can fly the mission (the CLI's exit code 3); a ValueError."
);

create_exception!(
    eaplan,
    EaplanWarning,
    pyo3::exceptions::PyUserWarning,
    "An answer that hit a cap, a bound, an extrapolation or a validity envelope: the CLI's \
     `warning:` lines, word for word (also in the `warnings` list of a Monte Carlo result)."
);

/// The Python exception of a library error: the class from its [`ErrorKind`] (the CLI's exit
/// code), the message unchanged.
fn lib_error(e: impl Into<ea_sweep::Error>) -> PyErr {
    let e = e.into();
    let message = e.to_string();
    match e.kind() {
        ErrorKind::BadInput => PyValueError::new_err(message),
        ErrorKind::Infeasible => InfeasibleMissionError::new_err(message),
        ErrorKind::Internal => PyRuntimeError::new_err(message),
        ErrorKind::Interrupted => pyo3::exceptions::PyKeyboardInterrupt::new_err(message),
    }
}

/// A `ValueError` for a Python argument the library never sees in this form (a tuple of the
/// wrong length, a keyword that does not apply to the mission…).
fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// A failure while the GIL is released, turned into a Python exception after.
enum Failure {
    /// A library error.
    Lib(ea_sweep::Error),
    /// Results that cannot become columns (a bug).
    Internal(String),
    /// A fleet error.
    Fleet(ea_fleet::Error),
}

impl<E: Into<ea_sweep::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Lib(e.into())
    }
}

impl Failure {
    fn into_err(self) -> PyErr {
        match self {
            Failure::Lib(e) => lib_error(e),
            Failure::Internal(m) => PyRuntimeError::new_err(m),
            Failure::Fleet(e) => fleet_error(e),
        }
    }
}

/// Columns of serde rows, a failure being a bug.
fn table<T: Serialize>(rows: &[T]) -> Result<Table, Failure> {
    Table::new(rows).map_err(Failure::Internal)
}

/// Runs `f` with the GIL released.
fn detached<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce() -> Result<T, Failure> + Send,
    T: Send,
{
    py.detach(f).map_err(Failure::into_err)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// Emits a `DeprecationWarning` pointing at the caller.
fn deprecated(py: Python<'_>, message: &std::ffi::CStr) -> PyResult<()> {
    PyErr::warn(py, &py.get_type::<PyDeprecationWarning>(), message, 1)
}

// ---------------------------------------------------------------------------------------------
// Arguments: Python values → the library's request

fn given<'a, 'py>(obj: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    obj.filter(|o| !o.is_none())
}

/// A finite positive number in the unit named by `field`'s suffix.
fn positive_arg(field: &str, v: f64, unit: &'static str) -> PyResult<f64> {
    positive(field, v, unit).map_err(lib_error)
}

/// A speed, checked by the library's rule under its Python name (`speed_kmh`, `speed_kmh[3]`).
fn speed_arg(field: &str, v: f64) -> PyResult<f64> {
    ea_sweep::study::check_speed(field, v).map_err(lib_error)
}

/// A float or a 1-D sequence / numpy array of floats.
fn floats(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().to_vec());
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(vec![v]);
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a number or a sequence of numbers, not str"
        )));
    }
    obj.extract::<Vec<f64>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a number or a sequence of numbers, not {}",
            type_name(obj)
        ))
    })
}

/// Explicit speeds (a number, a sequence or a numpy array), each checked by the library's rule
/// under its index; an empty list is the library's to refuse.
fn speed_list(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let v = floats("speed_kmh", obj)?;
    for (i, &x) in v.iter().enumerate() {
        speed_arg(&format!("speed_kmh[{i}]"), x)?;
    }
    Ok(v)
}

/// A speed range `(min, max[, step])`, km/h, as the CLI's `--speed MIN..MAX[:STEP]`; the step
/// defaults to the library's for `study` on a mission of `kind`.
fn speed_range(obj: &Bound<'_, PyAny>, study: Study, kind: MissionKind) -> PyResult<SpeedGrid> {
    let v: Vec<f64> = if obj.is_instance_of::<PyString>() {
        Err(())
    } else {
        obj.extract().map_err(|_| ())
    }
    .map_err(|_| {
        PyTypeError::new_err(format!(
            "speed_kmh must be a tuple (min, max[, step]) of numbers, not {}",
            type_name(obj)
        ))
    })?;
    match v[..] {
        [lo, hi] => Ok((lo, hi, defaults::speeds(study, kind).2)),
        [lo, hi, step] => Ok((lo, hi, step)),
        _ => Err(value_error(format!(
            "invalid speed_kmh: {} values: expected (min, max) or (min, max, step) in km/h",
            v.len()
        ))),
    }
}

/// `"all"`, `"sqrt"`, `"linear,sqrt"` (as on the command line) or a list of names.
fn scenario_names(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(obj) = given(obj) else {
        return Ok(Request::default().scenarios);
    };
    if let Ok(s) = obj.extract::<String>() {
        return Ok(s.split(',').map(|p| p.trim().to_string()).collect());
    }
    obj.extract::<Vec<String>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "scenario must be a str or a sequence of str, not {}",
            type_name(obj)
        ))
    })
}

/// Where the scenario comes from: the defaults, a dict with the TOML schema, or a TOML file
/// (str or PathLike). The library reads and validates it.
fn config_source(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ScenarioSource> {
    let Some(obj) = given(obj) else {
        return Ok(ScenarioSource::Defaults);
    };
    if obj.is_instance_of::<PyDict>() {
        // A dict has no line numbers: the structural error names the key (`unknown field
        // `cd_0`, expected one of …`).
        let spec: ScenarioSpec = pythonize::depythonize(obj)
            .map_err(|e| value_error(format!("config: {}", e.to_string().replace('\n', " "))))?;
        return Ok(ScenarioSource::Spec(Box::new(spec)));
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "config must be a dict, a str or an os.PathLike, not {}",
            type_name(obj)
        ))
    })?;
    Ok(ScenarioSource::File(path))
}

/// The mission: `None` or `"full-discharge"`, or a dict with the schema of [`MissionSpec`].
fn mission_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<MissionSpec> {
    let Some(obj) = given(obj) else {
        return Ok(MissionSpec::FullDischarge);
    };
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_str()?;
        return match s {
            "full-discharge" => Ok(MissionSpec::FullDischarge),
            other => Err(value_error(format!(
                "invalid mission \"{}\": expected None, \"full-discharge\", or a dict such as \
                 {{\"kind\": \"fixed-leg\", \"leg_km\": 50}}",
                ea_sweep::request::shorten(other)
            ))),
        };
    }
    if obj.is_instance_of::<PyDict>() {
        return pythonize::depythonize(obj)
            .map_err(|e| value_error(format!("mission: {}", e.to_string().replace('\n', " "))));
    }
    Err(PyTypeError::new_err(format!(
        "mission must be None, a str or a dict, not {}",
        type_name(obj)
    )))
}

/// The cycle cap: a Python int the library validates (a negative one is refused with the
/// library's wording, since its type cannot hold it).
fn max_cycles_arg(max_cycles: i64) -> PyResult<u64> {
    u64::try_from(max_cycles).map_err(|_| {
        lib_error(out_of_range(
            "max_cycles",
            max_cycles as f64,
            "cycles",
            Expected::Positive,
        ))
    })
}

/// A capacity, or a list of capacities for `sweep`/`optimize` (the library's capacity axis).
fn capacities(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(Option<f64>, Vec<f64>)> {
    let Some(o) = given(obj) else {
        return Ok((None, Vec::new()));
    };
    match o.extract::<f64>() {
        Ok(c) => Ok((Some(c), Vec::new())),
        Err(_) => {
            let v = floats("capacity_ah", o)?;
            if v.is_empty() {
                return Err(value_error(
                    "invalid capacity_ah: at least one capacity is required",
                ));
            }
            Ok((None, v))
        }
    }
}

/// The arguments every study shares, converted.
struct Common {
    request: Request,
}

impl Common {
    fn new(
        mission: Option<&Bound<'_, PyAny>>,
        scenario: Option<&Bound<'_, PyAny>>,
        capacity_ah: Option<f64>,
        config: Option<&Bound<'_, PyAny>>,
        max_cycles: i64,
    ) -> PyResult<Self> {
        Ok(Self {
            request: Request {
                source: config_source(config)?,
                scenarios: scenario_names(scenario)?,
                capacity_ah,
                pack: None,
                max_cycles: max_cycles_arg(max_cycles)?,
                mission_from_file: mission.is_none(),
                mission: mission_arg(mission)?,
            },
        })
    }

    fn with_mission(mut self, mission: MissionSpec) -> Self {
        self.request.mission = mission;
        self.request.mission_from_file = false;
        self
    }

    /// Resolves the request (reads files, validates everything) with the GIL released.
    fn resolve(self, py: Python<'_>) -> PyResult<Resolved> {
        detached(py, || Ok(self.request.resolve()?))
    }
}

fn json_to_py<'py, T: Serialize>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, x).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

// ---------------------------------------------------------------------------------------------
// Scenarios

// The `max_cycles=1000000` defaults below are literals so that Python sees them in the
// signatures (and stubtest can check them); they are the library's default.
const _: () = assert!(DEFAULT_MAX_CYCLES == 1_000_000);

/// The built-in presets by kind: `{"aircraft": [...], "battery": [...], "fade": [...], "cell": [...]}`.
#[pyfunction]
fn presets(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("aircraft", PyList::new(py, model_presets::AIRCRAFT)?)?;
    d.set_item("battery", PyList::new(py, model_presets::BATTERIES)?)?;
    d.set_item("fade", PyList::new(py, model_presets::FADES)?)?;
    d.set_item("cell", PyList::new(py, cell_presets::CELLS)?)?;
    Ok(d)
}

/// The built-in scenario (E-Fan, 80 Ah pack, the paper's three fade laws) as a dict with the
/// schema of the scenario TOML file (`eaplan config --default`).
#[pyfunction]
fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    json_to_py(py, &ScenarioSpec::default())
}

/// A scenario (dict or TOML file path; default: the built-in one) as TOML text that
/// `eaplan --config` and `config=` accept.
#[pyfunction]
#[pyo3(signature = (config=None))]
fn to_toml(py: Python<'_>, config: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let r = Common::new(None, None, None, config, DEFAULT_MAX_CYCLES as i64)?.resolve(py)?;
    Ok(ea_sweep::config::to_toml(&r.spec))
}

// ---------------------------------------------------------------------------------------------
// Studies

/// The lifetime of every scenario at one speed, cycle by cycle (`eaplan lifetime`): full
/// discharge, columns `scenario, cycle, capacity_ah, soh, endurance_h, range_km,
/// cum_endurance_h, cum_range_km`; the fixed leg, columns `scenario, flight, capacity_ah, soh,
/// dod, stress` (`InfeasibleMissionError` when the speed cannot fly the leg).
#[pyfunction]
#[pyo3(signature = (*, speed_kmh, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000, draws=None, seed=0))]
#[allow(clippy::too_many_arguments)]
fn lifetime<'py>(
    py: Python<'py>,
    speed_kmh: f64,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
    draws: Option<i64>,
    seed: i64,
) -> PyResult<Bound<'py, PyAny>> {
    let common = Common::new(mission, scenario, capacity_ah, config, max_cycles)?;
    if let Some(n) = draws {
        let d = draws_arg(n, seed, 0)?;
        let speed = PyFloat::new(py, speed_kmh).into_any();
        let plan = scenario_plan(py, "lifetime", common, Some(&speed), None, None)?;
        return plan.report(py, d);
    }
    Ok(history(py, common, speed_kmh)?.into_any())
}

// ---------------------------------------------------------------------------------------------
// Monte Carlo

/// `draws`, `seed` and `first_draw` checked into the library's [`ea_sweep::montecarlo::Draws`].
fn draws_arg(draws: i64, seed: i64, first: i64) -> PyResult<ea_sweep::montecarlo::Draws> {
    let max = ea_sweep::montecarlo::MAX_DRAWS;
    let count = u64::try_from(draws)
        .ok()
        .filter(|&n| (1..=max).contains(&n))
        .ok_or_else(|| {
            value_error(format!(
                "invalid draws = {draws}: expected 1 to {max} Monte Carlo draws"
            ))
        })?;
    let seed = u64::try_from(seed)
        .map_err(|_| value_error(format!("invalid seed = {seed}: expected an integer >= 0")))?;
    let first = u64::try_from(first).map_err(|_| {
        value_error(format!(
            "invalid first_draw = {first}: expected an integer >= 0"
        ))
    })?;
    let d = ea_sweep::montecarlo::Draws { count, seed, first };
    d.validate().map_err(lib_error)?;
    Ok(d)
}

/// A run's statistics as the dict of `eaplan.montecarlo_report`: `{"study", "draws", "bands":
/// {row: {metric: {"p10", "p50", "p90"} | None}}, "probabilities": {event: p}}`.
fn report_value(stats: &ea_sweep::montecarlo::McStats) -> Value {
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

fn report_to_py<'py>(
    py: Python<'py>,
    stats: &ea_sweep::montecarlo::McStats,
) -> PyResult<Bound<'py, PyAny>> {
    json_to_py(py, &report_value(stats))
}

/// How often a Monte Carlo run called from Python looks for a pending `KeyboardInterrupt`.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// The stop flag of a Monte Carlo run called from Python, set by the signal watcher of
/// [`interruptible`] and polled by the library before every draw.
struct PyStop(std::sync::atomic::AtomicBool);

impl ea_sweep::montecarlo::Progress for PyStop {
    fn cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Runs `f` (a Monte Carlo run) with the GIL released on a worker thread while the calling
/// thread runs Python's signal handlers every [`SIGNAL_POLL`] (`Python::check_signals`, as the
/// CLI's Ctrl-C handler sets its flag): a `KeyboardInterrupt` (Ctrl-C on the main thread) sets
/// the stop flag, the run stops before its next draw, and the `KeyboardInterrupt` is raised.
fn interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce(&dyn ea_sweep::montecarlo::Progress) -> Result<T, Failure> + Send,
    T: Send,
{
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = PyStop(AtomicBool::new(false));
    let (result, signal) = py.detach(|| {
        let me = std::thread::current();
        let stop = &stop;
        std::thread::scope(|s| {
            let worker = s.spawn(move || {
                let r = f(stop);
                me.unpark();
                r
            });
            let mut signal: Option<PyErr> = None;
            while !worker.is_finished() {
                std::thread::park_timeout(SIGNAL_POLL);
                if signal.is_none()
                    && !worker.is_finished()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    stop.0.store(true, Ordering::Relaxed);
                    signal = Some(e);
                }
            }
            (worker.join(), signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    match result {
        Ok(r) => r.map_err(Failure::into_err),
        Err(_) => Err(PyRuntimeError::new_err(
            "a Monte Carlo run panicked (a bug)",
        )),
    }
}

/// Emits each warning as an [`EaplanWarning`] pointing at the caller.
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    for w in warnings {
        let text = std::ffi::CString::new(w.replace('\0', " "))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        PyErr::warn(py, &py.get_type::<EaplanWarning>(), &text, 1)?;
    }
    Ok(())
}

/// A Monte Carlo study, resolved and checked, with the nominal answer's warnings: what
/// `lifetime`, `sweep`, `optimize` and `fleet_simulate` run with `draws=`, and what
/// `montecarlo_stats` runs on a chunk of draws.
enum Plan {
    /// Bands on every scenario's life at one speed.
    Lifetime {
        r: Resolved,
        speed_kmh: f64,
        warnings: Vec<String>,
    },
    /// Bands on the life of a segments mission (`speed_kmh` for its cruise, if it has one).
    SegmentsLifetime { r: Resolved, speed_kmh: Option<f64> },
    /// Bands on every row of a sweep.
    Sweep {
        r: Resolved,
        speeds_kmh: Vec<f64>,
        warnings: Vec<String>,
    },
    /// The full-discharge optimum's bands.
    Optimize {
        r: Resolved,
        objective: Objective,
        bounds: SpeedBounds,
        warnings: Vec<String>,
    },
    /// The fixed-leg optimum's bands over `grid` (the speeds, or a window of them).
    OptimizeLeg {
        r: Resolved,
        mission: FixedLegSpec,
        grid: Vec<f64>,
        best_kmh: f64,
        warnings: Vec<String>,
    },
    /// Bands of a whole fleet.
    Fleet(Box<ea_fleet::FleetSpec>),
}

/// A fleet error while the GIL is released, worded as the CLI's.
fn fleet_failure(e: ea_fleet::Error) -> Failure {
    match e {
        ea_fleet::Error::Sweep(s) => Failure::Lib(s),
        other => Failure::Fleet(other),
    }
}

impl Plan {
    /// Runs draws `d`.
    fn run(
        &self,
        d: &ea_sweep::montecarlo::Draws,
        p: &dyn ea_sweep::montecarlo::Progress,
    ) -> Result<ea_sweep::montecarlo::McStats, Failure> {
        use ea_sweep::montecarlo as mc;
        Ok(match self {
            Plan::Lifetime { r, speed_kmh, .. } => mc::lifetimes(r, *speed_kmh, d, p)?,
            Plan::SegmentsLifetime { r, speed_kmh } => mc::segments_lifetimes(r, *speed_kmh, d, p)?,
            Plan::Sweep { r, speeds_kmh, .. } => ea_sweep::sweep_bands::sweep(r, speeds_kmh, d, p)?,
            Plan::Optimize {
                r,
                objective,
                bounds,
                ..
            } => mc::optimize_full_discharge(r, *objective, bounds, d, p)?,
            Plan::OptimizeLeg {
                r,
                mission,
                grid,
                best_kmh,
                ..
            } => mc::optimize_uam(r, mission, grid, *best_kmh, d, p)?,
            Plan::Fleet(spec) => {
                ea_fleet::montecarlo::simulate_draws(spec, d, p).map_err(fleet_failure)?
            }
        })
    }

    /// The warnings of the banded answer: the nominal answer's, then those of the draws (the
    /// CLI's, word for word).
    fn warnings(&self, stats: &ea_sweep::montecarlo::McStats) -> Vec<String> {
        use ea_sweep::warnings as w;
        match self {
            Plan::Lifetime { warnings, .. } | Plan::Optimize { warnings, .. } => warnings.clone(),
            Plan::Sweep { r, warnings, .. } => {
                let mut out = warnings.clone();
                out.extend(w::sweep_draws_at_cycle_cap(stats, r.options.max_cycles));
                out
            }
            Plan::OptimizeLeg { grid, warnings, .. } => {
                let mut out = warnings.clone();
                out.extend(w::draws_on_grid_edge(stats, grid));
                out
            }
            Plan::SegmentsLifetime { .. } => {
                w::segments_infeasible_draws(stats).into_iter().collect()
            }
            Plan::Fleet(_) => Vec::new(),
        }
    }

    /// Runs draws `d` (Ctrl-C stops it) and returns the report dict with its `warnings`, each
    /// also emitted as an [`EaplanWarning`].
    fn report<'py>(
        &self,
        py: Python<'py>,
        d: ea_sweep::montecarlo::Draws,
    ) -> PyResult<Bound<'py, PyAny>> {
        let stats = interruptible(py, |p| self.run(&d, p))?;
        let warnings = self.warnings(&stats);
        let mut v = report_value(&stats);
        v["warnings"] = Value::from(warnings.clone());
        warn_all(py, &warnings)?;
        json_to_py(py, &v)
    }
}

/// `draws` on a segments mission of a study that does not band segments yet (the sweep and
/// the optimiser; `lifetime` does).
fn segments_not_banded() -> PyErr {
    value_error("invalid mission: draws are not available for segment missions yet")
}

/// The Monte Carlo study `study` of a scenario request: `lifetime` (needs `speed_kmh`),
/// `sweep` (`speed_kmh` the speeds, default the library's grid), or `optimize` (the mission
/// decides: the full-discharge optimum within `speed_kmh = (min, max[, step])`, or the
/// fixed-leg one over a grid, narrowed to `draw_window_kmh` around the nominal optimum).
fn scenario_plan(
    py: Python<'_>,
    study: &str,
    common: Common,
    speed_kmh: Option<&Bound<'_, PyAny>>,
    objective: Option<&str>,
    draw_window_kmh: Option<f64>,
) -> PyResult<Plan> {
    use ea_sweep::warnings as w;
    let window_only_on_the_leg = || {
        value_error(
            "invalid draw_window_kmh: it applies only to optimize on the fixed-leg mission (the \
             full-discharge optimum is found by Brent's method, not on a grid)",
        )
    };
    if study != "optimize" && draw_window_kmh.is_some() {
        return Err(window_only_on_the_leg());
    }
    if study != "optimize" && objective.is_some() {
        return Err(value_error(format!(
            "invalid objective: it applies only to optimize, not {study}"
        )));
    }
    let r = common.resolve(py)?;
    match study {
        "lifetime" => {
            let v = given(speed_kmh)
                .ok_or_else(|| value_error("invalid speed_kmh: the lifetime study needs a speed"))?
                .extract::<f64>()?;
            let v = speed_arg("speed_kmh", v)?;
            if let MissionSpec::Segments(_) = r.mission {
                // As `eaplan lifetime --draws` on a segments scenario: the speed is the cruise's,
                // when the mission has one.
                let speed_kmh = r.mission.needs_speed().then_some(v);
                return Ok(Plan::SegmentsLifetime { r, speed_kmh });
            }
            let warnings = detached(py, || Ok(w::study(&r, &[v])?))?;
            Ok(Plan::Lifetime {
                r,
                speed_kmh: v,
                warnings,
            })
        }
        "sweep" => {
            let speeds = match given(speed_kmh) {
                Some(o) => speed_list(o)?,
                None => r.speeds(Study::Sweep, None).map_err(lib_error)?,
            };
            if let MissionSpec::Segments(_) = r.mission {
                return Err(segments_not_banded());
            }
            let warnings = detached(py, || Ok(w::study(&r, &speeds)?))?;
            Ok(Plan::Sweep {
                r,
                speeds_kmh: speeds,
                warnings,
            })
        }
        "optimize" => match r.mission.clone() {
            MissionSpec::Segments(_) => Err(segments_not_banded()),
            MissionSpec::FixedLeg(m) => {
                if objective.is_some() {
                    return Err(value_error(
                        "objective applies only to the full-discharge mission: the fixed-leg \
                         mission maximises the number of flights of the leg",
                    ));
                }
                let grid = match given(speed_kmh) {
                    Some(o) if o.is_instance_of::<PyTuple>() => r
                        .speeds(
                            Study::Optimize,
                            Some(speed_range(o, Study::Optimize, MissionKind::FixedLeg)?),
                        )
                        .map_err(lib_error)?,
                    Some(o) => speed_list(o)?,
                    None => r.speeds(Study::Optimize, None).map_err(lib_error)?,
                };
                let (best_kmh, warnings, grid) = detached(py, || {
                    let nominal = optimize_uam(&r.scenario, &m, &grid, &r.options)?;
                    let best = nominal.best.speed_kmh;
                    let mut warnings = w::study(&r, &[best])?;
                    warnings.extend(w::uam_cycle_cap(&nominal, r.options.max_cycles));
                    let grid = match draw_window_kmh {
                        Some(h) => ea_sweep::montecarlo::window(&grid, best, h)?,
                        None => grid,
                    };
                    Ok((best, warnings, grid))
                })?;
                Ok(Plan::OptimizeLeg {
                    r,
                    mission: m,
                    grid,
                    best_kmh,
                    warnings,
                })
            }
            MissionSpec::FullDischarge => {
                if draw_window_kmh.is_some() {
                    return Err(window_only_on_the_leg());
                }
                let objective = objective_arg(objective)?;
                let (lo, hi, step) = match given(speed_kmh) {
                    Some(o) => speed_range(o, Study::Optimize, MissionKind::FullDischarge)?,
                    None => defaults::speeds(Study::Optimize, MissionKind::FullDischarge),
                };
                let bounds = SpeedBounds {
                    min_kmh: lo,
                    max_kmh: hi,
                    step_kmh: step,
                };
                let warnings = detached(py, || {
                    let rows =
                        ea_sweep::optimize::optimize(&r.spec, objective, &bounds, &[], &r.options)?;
                    let best: Vec<f64> = rows.iter().map(|x| x.speed_kmh).collect();
                    let mut warnings = w::study(&r, &best)?;
                    warnings.extend(w::optima_on_bound(&rows, objective));
                    Ok(warnings)
                })?;
                Ok(Plan::Optimize {
                    r,
                    objective,
                    bounds,
                    warnings,
                })
            }
        },
        other => Err(value_error(format!(
            "invalid study \"{}\": expected lifetime, sweep, optimize or fleet",
            ea_sweep::request::shorten(other)
        ))),
    }
}

fn objective_arg(objective: Option<&str>) -> PyResult<Objective> {
    match objective.unwrap_or("range") {
        "endurance" => Ok(Objective::Endurance),
        "range" => Ok(Objective::Range),
        other => Err(value_error(format!(
            "invalid objective \"{}\": expected one of endurance, range",
            ea_sweep::request::shorten(other)
        ))),
    }
}

/// The plan of `montecarlo_stats` / `montecarlo_warnings`: `fleet` takes the fleet config,
/// the others a scenario request.
#[allow(clippy::too_many_arguments)]
fn stats_plan(
    py: Python<'_>,
    study: &str,
    speed_kmh: Option<&Bound<'_, PyAny>>,
    objective: Option<&str>,
    draw_window_kmh: Option<f64>,
    mission: Option<&Bound<'_, PyAny>>,
    scenario: Option<&Bound<'_, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'_, PyAny>>,
    max_cycles: i64,
) -> PyResult<Plan> {
    if study == "fleet" {
        if given(speed_kmh).is_some()
            || objective.is_some()
            || draw_window_kmh.is_some()
            || given(mission).is_some()
            || given(scenario).is_some()
            || capacity_ah.is_some()
        {
            return Err(value_error(
                "the fleet study takes only config (a fleet file, dict or None for the built-in \
                 example): its missions, batteries and capacities are in the fleet file",
            ));
        }
        return fleet_plan(py, config);
    }
    let common = Common::new(mission, scenario, capacity_ah, config, max_cycles)?;
    scenario_plan(py, study, common, speed_kmh, objective, draw_window_kmh)
}

/// The fleet Monte Carlo of `config` (checked by one nominal simulation in the library).
fn fleet_plan(_py: Python<'_>, config: Option<&Bound<'_, PyAny>>) -> PyResult<Plan> {
    Ok(Plan::Fleet(Box::new(fleet_spec(config)?)))
}

/// The mergeable statistics of draws `first_draw .. first_draw + draws` of `study`
/// (`"lifetime"`, `"sweep"`, `"optimize"` or `"fleet"`), serialised (JSON text): what
/// `eaplan.dask` sends from a worker. Merge with `montecarlo_merge`, read with
/// `montecarlo_report`; `montecarlo_warnings` gives the warnings of the merged run.
#[pyfunction]
#[pyo3(signature = (study, *, draws, seed=0, first_draw=0, speed_kmh=None, objective=None, draw_window_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
#[allow(clippy::too_many_arguments)]
fn montecarlo_stats<'py>(
    py: Python<'py>,
    study: &str,
    draws: i64,
    seed: i64,
    first_draw: i64,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    objective: Option<&str>,
    draw_window_kmh: Option<f64>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<String> {
    let d = draws_arg(draws, seed, first_draw)?;
    let plan = stats_plan(
        py,
        study,
        speed_kmh,
        objective,
        draw_window_kmh,
        mission,
        scenario,
        capacity_ah,
        config,
        max_cycles,
    )?;
    let stats = interruptible(py, |p| plan.run(&d, p))?;
    serde_json::to_string(&stats).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The warnings of a (merged) run of `study` with the same arguments as `montecarlo_stats`
/// (without the draws): the nominal answer's, then those of the draws, the CLI's text.
#[pyfunction]
#[pyo3(signature = (study, stats, *, speed_kmh=None, objective=None, draw_window_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
#[allow(clippy::too_many_arguments)]
fn montecarlo_warnings<'py>(
    py: Python<'py>,
    study: &str,
    stats: &str,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    objective: Option<&str>,
    draw_window_kmh: Option<f64>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Vec<String>> {
    let stats = read_stats(stats)?;
    let plan = stats_plan(
        py,
        study,
        speed_kmh,
        objective,
        draw_window_kmh,
        mission,
        scenario,
        capacity_ah,
        config,
        max_cycles,
    )?;
    Ok(plan.warnings(&stats))
}

/// Serialised statistics read back; `field` names the argument they came in.
fn parse_stats(field: &str, text: &str) -> Result<ea_sweep::montecarlo::McStats, ea_sweep::Error> {
    serde_json::from_str(text).map_err(|e| {
        ea_sweep::Error::invalid(
            field,
            format!(
                "not the output of montecarlo_stats ({})",
                ea_sweep::request::shorten_message(&e.to_string())
            ),
        )
    })
}

fn read_stats(text: &str) -> PyResult<ea_sweep::montecarlo::McStats> {
    parse_stats("stats", text).map_err(lib_error)
}

/// Merges serialised statistics of chunks of one run (any order: the result is the same).
#[pyfunction]
fn montecarlo_merge(py: Python<'_>, parts: Vec<String>) -> PyResult<String> {
    detached(py, || {
        let mut it = parts.iter();
        let first = it
            .next()
            .ok_or_else(|| ea_sweep::Error::invalid("parts", "nothing to merge"))?;
        let parse = |t: &String| parse_stats("parts", t);
        let mut acc = parse(first)?;
        for p in it {
            acc.merge(&parse(p)?)?;
        }
        serde_json::to_string(&acc).map_err(|e| ea_sweep::Error::Optimizer(e.to_string()).into())
    })
}

/// The bands and probabilities of serialised statistics: `{"study", "draws", "bands": {row:
/// {metric: {"p10", "p50", "p90"}}}, "probabilities": {event: p}}`.
#[pyfunction]
fn montecarlo_report<'py>(py: Python<'py>, stats: &str) -> PyResult<Bound<'py, PyAny>> {
    report_to_py(py, &read_stats(stats)?)
}

fn history<'py>(py: Python<'py>, common: Common, speed_kmh: f64) -> PyResult<Bound<'py, PyDict>> {
    let speed = speed_arg("speed_kmh", speed_kmh)?;
    let r = common.resolve(py)?;
    let warnings = match r.mission {
        MissionSpec::Segments(_) => Vec::new(),
        _ => detached(py, || Ok(ea_sweep::warnings::study(&r, &[speed])?))?,
    };
    warn_all(py, &warnings)?;
    let t = detached(py, || match &r.mission {
        MissionSpec::FullDischarge => {
            let runs = ea_sweep::lifetime::full_discharge_histories(&r.spec, speed, &r.options)?;
            let rows: Vec<_> = runs.into_iter().flat_map(|(_, h)| h).collect();
            table(&rows)
        }
        MissionSpec::FixedLeg(m) => {
            let h = uam_history(&r.scenario, m, speed, &r.options)?.require_feasible()?;
            let rows: Vec<_> = h.rows().collect();
            table(&rows)
        }
        MissionSpec::Segments(_) => {
            let runs = ea_sweep::lifetime::segments_histories(
                &r.scenario,
                &r.mission,
                Some(speed),
                &r.options,
            )?;
            let rows: Vec<_> = runs.into_iter().flat_map(|(_, h)| h).collect();
            table(&rows)
        }
    })?;
    t.into_dict(py)
}

/// Lifetimes over speeds × scenarios (× capacities) (`eaplan sweep`): full discharge, columns
/// `scenario, capacity_ah, speed_kmh, current_a, c_rate, cycles, total_endurance_h,
/// total_range_km, end_reason`; the fixed leg (`eaplan sweep --mission uam`), columns
/// `scenario, capacity_ah, speed_kmh, leg_km, dod_max, flights, distance_km, end_reason,
/// first_dod, last_dod`. Default speeds: the library's grid for the mission.
///
/// With `draws=N` (`eaplan sweep --draws N --seed S`): the bands of every row from the
/// scenario's uncertainty tables, `{"study", "draws", "bands": {"SCENARIO@SPEED": {metric:
/// {"p10", "p50", "p90"}}}, "probabilities": {"cycle_cap:SCENARIO@SPEED": p, …}, "warnings"}`.
#[pyfunction]
#[pyo3(signature = (*, speed_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000, draws=None, seed=0))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
    draws: Option<i64>,
    seed: i64,
) -> PyResult<Bound<'py, PyAny>> {
    let (cap, caps) = capacities(capacity_ah)?;
    if let Some(n) = draws {
        if !caps.is_empty() {
            return Err(value_error(
                "invalid capacity_ah: draws take one capacity (put its spread in the scenario's \
                 [battery] uncertainty table)",
            ));
        }
        let d = draws_arg(n, seed, 0)?;
        let common = Common::new(mission, scenario, cap, config, max_cycles)?;
        let plan = scenario_plan(py, "sweep", common, speed_kmh, None, None)?;
        return plan.report(py, d);
    }
    let speeds = given(speed_kmh).map(speed_list).transpose()?;
    let r = Common::new(mission, scenario, cap, config, max_cycles)?.resolve(py)?;
    let speeds = match speeds {
        Some(v) => v,
        None => r.speeds(Study::Sweep, None).map_err(lib_error)?,
    };
    if caps.is_empty() && !matches!(r.mission, MissionSpec::Segments(_)) {
        let warnings = detached(py, || Ok(ea_sweep::warnings::study(&r, &speeds)?))?;
        warn_all(py, &warnings)?;
    }
    let t = detached(py, || {
        match sweep_mission(&r.spec, &r.mission, &speeds, &caps, &r.options)? {
            SweepTable::FullDischarge(rows) => table(&rows),
            SweepTable::FixedLeg(rows) => table(&rows),
            SweepTable::Segments(rows) => table(&rows),
        }
    })?;
    Ok(t.into_dict(py)?.into_any())
}

/// The best cruise speed (`eaplan optimize`). Full discharge: the speed of most lifetime
/// endurance or range per scenario (`objective`, default `"range"`), `speed_kmh` the bounds
/// `(min, max[, step])`, columns as `sweep` plus `objective, at_bound`. The fixed leg
/// (`eaplan optimize --mission uam`): the battery and speed of most flights,
/// `{"mission", "per_speed", "crossovers", "best", "best_per_scenario"}`; `speed_kmh` a range
/// `(min, max[, step])` as a tuple, or the speeds themselves as a list or an array.
#[pyfunction]
#[pyo3(signature = (*, objective=None, speed_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000, draws=None, seed=0, draw_window_kmh=None))]
#[allow(clippy::too_many_arguments)]
fn optimize<'py>(
    py: Python<'py>,
    objective: Option<&str>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    mission: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
    draws: Option<i64>,
    seed: i64,
    draw_window_kmh: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    if draws.is_none() && draw_window_kmh.is_some() {
        return Err(value_error(
            "invalid draw_window_kmh: it narrows the speeds of the draws, so it needs draws=",
        ));
    }
    let mission = mission_arg(mission)?;
    let (cap, caps) = capacities(capacity_ah)?;
    if let Some(n) = draws {
        if !caps.is_empty() {
            return Err(value_error(
                "invalid capacity_ah: draws take one capacity (put its spread in the scenario's \
                 [battery] uncertainty table)",
            ));
        }
        let d = draws_arg(n, seed, 0)?;
        let common = Common::new(None, scenario, cap, config, max_cycles)?.with_mission(mission);
        let plan = scenario_plan(
            py,
            "optimize",
            common,
            speed_kmh,
            objective,
            draw_window_kmh,
        )?;
        return plan.report(py, d);
    }
    if let MissionSpec::FixedLeg(_) = mission {
        if objective.is_some() {
            return Err(value_error(
                "objective applies only to the full-discharge mission: the fixed-leg mission \
                 maximises the number of flights of the leg",
            ));
        }
        if !caps.is_empty() {
            return Err(value_error(
                "invalid capacity_ah: a list of capacities applies only to the full-discharge \
                 mission; give one capacity for the fixed leg",
            ));
        }
        let speeds = match given(speed_kmh) {
            Some(o) if o.is_instance_of::<PyTuple>() => {
                Speeds::Range(speed_range(o, Study::Optimize, MissionKind::FixedLeg)?)
            }
            Some(o) => Speeds::List(speed_list(o)?),
            None => Speeds::Default,
        };
        let common = Common::new(None, scenario, cap, config, max_cycles)?.with_mission(mission);
        return Ok(fixed_leg_optimum(py, common, speeds)?.into_any());
    }
    let objective = match objective.unwrap_or("range") {
        "endurance" => Objective::Endurance,
        "range" => Objective::Range,
        other => {
            return Err(value_error(format!(
                "invalid objective \"{}\": expected one of endurance, range",
                ea_sweep::request::shorten(other)
            )));
        }
    };
    let (lo, hi, step) = match given(speed_kmh) {
        Some(o) => speed_range(o, Study::Optimize, MissionKind::FullDischarge)?,
        None => defaults::speeds(Study::Optimize, MissionKind::FullDischarge),
    };
    let bounds = SpeedBounds {
        min_kmh: lo,
        max_kmh: hi,
        step_kmh: step,
    };
    let r = Common::new(None, scenario, cap, config, max_cycles)?
        .with_mission(mission)
        .resolve(py)?;
    let (t, warnings) = detached(py, || {
        let rows = ea_sweep::optimize::optimize(&r.spec, objective, &bounds, &caps, &r.options)?;
        let mut warnings = Vec::new();
        if caps.is_empty() {
            let best: Vec<f64> = rows.iter().map(|x| x.speed_kmh).collect();
            warnings = ea_sweep::warnings::study(&r, &best)?;
        }
        warnings.extend(ea_sweep::warnings::optima_on_bound(&rows, objective));
        Ok((table(&rows)?, warnings))
    })?;
    warn_all(py, &warnings)?;
    Ok(t.into_dict(py)?.into_any())
}

/// The speeds of a fixed-leg optimisation.
enum Speeds {
    /// The library's default grid.
    Default,
    /// A grid `(start, end, step)`.
    Range(SpeedGrid),
    /// The speeds themselves.
    List(Vec<f64>),
}

/// The fixed-leg optimisation (`eaplan optimize --mission uam`): the CLI's JSON sections, the
/// tables as columns.
fn fixed_leg_optimum<'py>(
    py: Python<'py>,
    common: Common,
    speeds: Speeds,
) -> PyResult<Bound<'py, PyDict>> {
    let r = common.resolve(py)?;
    let MissionSpec::FixedLeg(mission) = r.mission else {
        return Err(PyRuntimeError::new_err(
            "a fixed-leg optimisation was asked for another mission",
        ));
    };
    let speeds = match speeds {
        Speeds::Default => r.speeds(Study::Optimize, None),
        Speeds::Range(g) => r.speeds(Study::Optimize, Some(g)),
        Speeds::List(v) => Ok(v),
    }
    .map_err(lib_error)?;
    let (o, tables, warnings) = detached(py, || {
        let o = optimize_uam(&r.scenario, &mission, &speeds, &r.options)?;
        let mut warnings = ea_sweep::warnings::study(&r, &[o.best.speed_kmh])?;
        warnings.extend(ea_sweep::warnings::uam_cycle_cap(&o, r.options.max_cycles));
        let per_speed = table(&o.flat_rows())?;
        let crossovers = table(&o.crossovers)?;
        let best = table(&o.best_per_scenario)?;
        Ok((o, [per_speed, crossovers, best], warnings))
    })?;
    warn_all(py, &warnings)?;
    let [per_speed, crossovers, best_per_scenario] = tables;
    let d = PyDict::new(py);
    d.set_item("mission", json_to_py(py, &mission)?)?;
    d.set_item("per_speed", per_speed.into_dict(py)?)?;
    let crossovers = crossovers.into_dict(py)?;
    if o.crossovers.is_empty() {
        // No rows, so no fields seen: the columns, empty, with their types.
        for name in ["speed_kmh", "previous_speed_kmh"] {
            crossovers.set_item(name, Vec::<f64>::new().into_pyarray(py))?;
        }
        for name in ["from", "to"] {
            let empty: Vec<Py<PyAny>> = Vec::new();
            crossovers.set_item(name, PyArray1::from_vec(py, empty))?;
        }
    }
    d.set_item("crossovers", crossovers)?;
    d.set_item("best", json_to_py(py, &o.best)?)?;
    d.set_item("best_per_scenario", best_per_scenario.into_dict(py)?)?;
    d.set_item("warnings", warnings)?;
    Ok(d)
}

// ---------------------------------------------------------------------------------------------
// Deprecated aliases (one release)

/// The fixed-leg mission of the deprecated aliases' keywords (`None`: the library's default).
fn leg_mission(leg_km: f64, dod_max: Option<f64>, dod_ref: Option<&str>) -> PyResult<MissionSpec> {
    let d = FixedLegSpec::default();
    Ok(MissionSpec::FixedLeg(FixedLegSpec {
        leg_km,
        dod_max: dod_max.unwrap_or(d.dod_max),
        dod_ref: match dod_ref {
            Some(s) => s.parse::<DodRef>().map_err(lib_error)?,
            None => d.dod_ref,
        },
    }))
}

/// Deprecated: `optimize(mission={"kind": "fixed-leg", "leg_km": …})`. The UAM fixed-leg
/// mission over cruise speeds × scenarios: `{"mission", "per_speed", "crossovers", "best",
/// "best_per_scenario"}`; `speed_kmh` the speeds themselves.
#[pyfunction]
#[pyo3(signature = (*, leg_km, speed_kmh=None, dod_max=None, dod_ref=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
#[allow(clippy::too_many_arguments)]
fn uam<'py>(
    py: Python<'py>,
    leg_km: f64,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    dod_max: Option<f64>,
    dod_ref: Option<&str>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    deprecated(
        py,
        c"eaplan.uam is deprecated: use eaplan.optimize(mission={\"kind\": \"fixed-leg\", \
          \"leg_km\": ...})",
    )?;
    let mission = leg_mission(leg_km, dod_max, dod_ref)?;
    let speeds = match given(speed_kmh) {
        Some(o) => Speeds::List(speed_list(o)?),
        None => Speeds::Default,
    };
    let common = Common::new(None, scenario, capacity_ah, config, max_cycles)?;
    fixed_leg_optimum(py, common.with_mission(mission), speeds)
}

/// Deprecated: `lifetime(mission={"kind": "fixed-leg", "leg_km": …}, speed_kmh=…)`. Per-flight
/// history of the UAM mission at one speed: columns `scenario, flight, capacity_ah, soh, dod,
/// stress`.
#[pyfunction]
#[pyo3(signature = (*, leg_km, speed_kmh, dod_max=None, dod_ref=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
#[allow(clippy::too_many_arguments)]
fn uam_lifetime<'py>(
    py: Python<'py>,
    leg_km: f64,
    speed_kmh: f64,
    dod_max: Option<f64>,
    dod_ref: Option<&str>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    deprecated(
        py,
        c"eaplan.uam_lifetime is deprecated: use eaplan.lifetime(mission={\"kind\": \
          \"fixed-leg\", \"leg_km\": ...}, speed_kmh=...)",
    )?;
    let mission = leg_mission(leg_km, dod_max, dod_ref)?;
    let common = Common::new(None, scenario, capacity_ah, config, max_cycles)?;
    history(py, common.with_mission(mission), speed_kmh)
}

// ---------------------------------------------------------------------------------------------
// Traub constant-power discharge

fn path_arg(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a str or an os.PathLike, not {}",
            type_name(obj)
        ))
    })
}

/// Fits a Traub cell to constant-current curves in a CSV file (`eaplan discharge fit`): the
/// cell file's content (the CLI's JSON) as a dict, which `discharge_simulate(cell=...)` takes.
#[pyfunction]
#[pyo3(signature = (*, curves, n=None, model="auto"))]
fn discharge_fit<'py>(
    py: Python<'py>,
    curves: &Bound<'py, PyAny>,
    n: Option<f64>,
    model: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let path = path_arg("curves", curves)?;
    let model: ModelChoice = match model {
        "auto" => ModelChoice::Auto,
        "rational" => ModelChoice::Rational,
        "monotone" => ModelChoice::Monotone,
        other => {
            return Err(value_error(format!(
                "invalid model \"{other}\": expected one of auto, rational, monotone"
            )));
        }
    };
    let name = path.display().to_string();
    let text = detached(py, || {
        // The library's loader: regular files only, size and row limits (audit F11).
        let data = ea_io::load_cc_curves_file(&path)?;
        let options = FitOptions {
            n,
            model,
            name: Some(format!("fitted to {name}")),
            ..FitOptions::default()
        };
        let spec = fit_cell(&data, &options)?;
        write_cell_spec(&spec).map_err(|e| Failure::Internal(e.to_string()))
    })?;
    let v: Value =
        serde_json::from_str(&text).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

fn cell_spec(
    py: Python<'_>,
    cell: Option<&Bound<'_, PyAny>>,
    preset: Option<&str>,
) -> PyResult<(CellSpec, String)> {
    match (cell, preset) {
        (Some(c), None) if c.is_instance_of::<PyDict>() => {
            // The same reader as a cell file, so that the checks (schema version…) are the same.
            let json = py.import("json")?.call_method1("dumps", (c,))?;
            let text: String = json.extract()?;
            let spec = read_cell_spec(text.as_bytes(), "cell").map_err(lib_error)?;
            Ok((spec, "cell".into()))
        }
        (Some(c), None) => {
            let path = path_arg("cell", c)?;
            let name = path.display().to_string();
            let spec = ea_io::load_cell_file(&path).map_err(lib_error)?;
            Ok((spec, name))
        }
        (None, Some(p)) => Ok((cell_presets::cell(p).map_err(lib_error)?, p.to_string())),
        (Some(_), Some(_)) => Err(value_error("give cell or preset, not both")),
        (None, None) => Err(value_error("give cell (a dict or a cell file) or preset")),
    }
}

/// Constant-power discharge of a Traub cell (`eaplan discharge simulate`):
/// `{"summary": {...}, "results": {step, time_h, current_a, voltage_v, discharged_mah}}`.
#[pyfunction]
#[pyo3(signature = (*, power_w, cell=None, preset=None, steps_per_hour=180, cutoff_voltage_v=None, rate="auto"))]
fn discharge_simulate<'py>(
    py: Python<'py>,
    power_w: f64,
    cell: Option<&Bound<'py, PyAny>>,
    preset: Option<&str>,
    steps_per_hour: i64,
    cutoff_voltage_v: Option<f64>,
    rate: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let power = positive_arg("power_w", power_w, "W")?;
    if let Some(v) = cutoff_voltage_v {
        positive_arg("cutoff_voltage_v", v, "V")?;
    }
    let max = i64::from(ea_model::discharge::MAX_STEPS_PER_HOUR);
    if !(1..=max).contains(&steps_per_hour) {
        return Err(value_error(format!(
            "invalid steps_per_hour = {steps_per_hour}: expected an integer in 1..={max}"
        )));
    }
    let rate = match rate {
        "auto" => RateBehaviour::Auto,
        "plain" => RateBehaviour::Plain,
        other => {
            return Err(value_error(format!(
                "invalid rate \"{other}\": expected one of auto, plain"
            )));
        }
    };
    let (spec, _source) = cell_spec(py, cell, preset)?;
    let c = spec.validate().map_err(lib_error)?;
    let options = MarchOptions {
        steps_per_hour: steps_per_hour as u32,
        cutoff_voltage_v,
        rate,
        ..MarchOptions::default()
    };
    let (s, t) = detached(py, || {
        let mut rows = Vec::new();
        let s = ea_model::discharge::simulate(&c, power, &options, Some(&mut rows))?;
        Ok((s, table(&rows)?))
    })?;
    let summary = PyDict::new(py);
    summary.set_item("power_w", s.power_w)?;
    summary.set_item("endurance_h", s.endurance_h)?;
    summary.set_item("endurance_min", s.endurance_h * 60.0)?;
    summary.set_item("energy_wh", s.energy_wh)?;
    summary.set_item("discharged_mah", s.discharged_mah)?;
    summary.set_item("mean_voltage_v", s.mean_voltage_v)?;
    summary.set_item("final_voltage_v", s.final_voltage_v)?;
    summary.set_item("steps", s.steps)?;
    summary.set_item("end_reason", s.stop.as_str())?;
    let d = PyDict::new(py);
    d.set_item("summary", summary)?;
    d.set_item("results", t.into_dict(py)?)?;
    Ok(d)
}

// ---------------------------------------------------------------------------------------------
// Fleet planner (eaplan fleet)

fn fleet_error(e: ea_fleet::Error) -> PyErr {
    if let ea_fleet::Error::Sweep(s) = e {
        return lib_error(s);
    }
    if e.is_usage() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// A fleet spec from `None` (the built-in example of `eaplan fleet init`), a dict with the fleet
/// file's schema, or the path of a fleet TOML file.
fn fleet_spec(config: Option<&Bound<'_, PyAny>>) -> PyResult<ea_fleet::FleetSpec> {
    match given(config) {
        None => ea_fleet::FleetSpec::from_toml(ea_fleet::EXAMPLE_TOML, "fleet init")
            .map_err(fleet_error),
        Some(c) if c.is_instance_of::<PyDict>() => {
            let mut spec: ea_fleet::FleetSpec = pythonize::depythonize(c).map_err(|e| {
                value_error(format!("config: {}", e.to_string().replace('\n', " ")))
            })?;
            spec.resolve_cell(None).map_err(fleet_error)?;
            spec.validate().map_err(fleet_error)?;
            Ok(spec)
        }
        Some(c) => {
            let path = path_arg("config", c)?;
            ea_fleet::FleetSpec::from_file(&path).map_err(fleet_error)
        }
    }
}

/// A pack row for columns: `retired_day` 0 while the pack is in service at the end (as in the
/// CLI's CSV; the JSON has `null` there).
#[derive(Serialize)]
struct PackColumns<'a> {
    pack: &'a str,
    tail: &'a str,
    installed_day: u32,
    retired_day: u32,
    flights: u64,
    end_reason: &'a str,
    final_soh: f64,
}

/// A whole fleet over years (`eaplan fleet simulate`): `{"summary": dict, "cost_split": dict,
/// "per_year": columns, "packs": columns, "tails": columns}`.
///
/// With `draws=N` (`eaplan fleet simulate --draws N --seed S`): the bands of the fleet's packs
/// bought, replacements, flights lost, cost per km, … (row `fleet`) and of each year (rows
/// `year N`) over N draws of the file's uncertainty tables and pack-to-pack variation, and the
/// probability `no_flight_lost`: `{"study", "draws", "bands", "probabilities", "warnings"}`
/// (Ctrl-C stops the run).
#[pyfunction]
#[pyo3(signature = (config=None, *, draws=None, seed=0))]
fn fleet_simulate<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    draws: Option<i64>,
    seed: i64,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(n) = draws {
        let d = draws_arg(n, seed, 0)?;
        return fleet_plan(py, config)?.report(py, d);
    }
    let spec = fleet_spec(config)?;
    let r = py
        .detach(|| ea_fleet::simulate(&spec))
        .map_err(fleet_error)?;
    let packs: Vec<PackColumns> = r
        .packs
        .iter()
        .map(|p| PackColumns {
            pack: &p.pack,
            tail: &p.tail,
            installed_day: p.installed_day,
            retired_day: p.retired_day.unwrap_or(0),
            flights: p.flights,
            end_reason: p.end_reason,
            final_soh: p.final_soh,
        })
        .collect();
    let d = PyDict::new(py);
    d.set_item("summary", json_to_py(py, &r.summary)?)?;
    d.set_item("cost_split", json_to_py(py, &r.cost_split)?)?;
    let cols = |t: Result<Table, String>| t.map_err(PyRuntimeError::new_err);
    d.set_item("per_year", cols(Table::new(&r.per_year))?.into_dict(py)?)?;
    d.set_item("packs", cols(Table::new(&packs))?.into_dict(py)?)?;
    d.set_item("tails", cols(Table::new(&r.tails))?.into_dict(py)?)?;
    Ok(d.into_any())
}

/// The cruise speed per route and the battery per group that minimise the fleet's cost per km
/// (`eaplan fleet optimize`): `{"routes": columns, "groups": columns, "file_cost_per_km_usd",
/// "best_cost_per_km_usd", "saving_usd_per_km", "evaluations"}`. `speed_kmh` is a
/// `(min, max, step)` grid, default `(60, 200, 1)` as `eaplan fleet optimize`.
///
/// With `spares_for=P` (`eaplan fleet optimize --spares-for P --draws N --seed S`): the smallest
/// initial spares count per pack type with P(no flight lost) ≥ P over `draws` draws (default
/// 1000, the CLI's), `{"spares", "probability", "probability_one_fewer", "evaluations",
/// "draws", "seed", "warnings"}` (Ctrl-C stops the search).
#[pyfunction]
#[pyo3(signature = (config=None, *, speed_kmh=None, batteries=None, spares_for=None, draws=None, seed=0))]
#[allow(clippy::too_many_arguments)]
fn fleet_optimize<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    speed_kmh: Option<(f64, f64, f64)>,
    batteries: Option<&Bound<'py, PyAny>>,
    spares_for: Option<f64>,
    draws: Option<i64>,
    seed: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = fleet_spec(config)?;
    if let Some(target) = spares_for {
        if speed_kmh.is_some() || given(batteries).is_some() {
            return Err(value_error(
                "spares_for searches the spares count of the fleet as it flies: drop speed_kmh \
                 and batteries",
            ));
        }
        let d = draws_arg(draws.unwrap_or(1000), seed, 0)?;
        let ans = interruptible(py, |p| {
            ea_fleet::montecarlo::spares_for(&spec, target, &d, p).map_err(fleet_failure)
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
    if draws.is_some() {
        return Err(value_error(
            "draws applies to fleet_optimize only with spares_for (the speed and battery search \
             is deterministic)",
        ));
    }
    let batteries = match given(batteries) {
        None => vec!["all".to_string()],
        b => scenario_names(b)?,
    };
    let d = ea_fleet::OptimizeOptions::default();
    let (lo, hi, step) = speed_kmh.unwrap_or((d.speed_min_kmh, d.speed_max_kmh, d.speed_step_kmh));
    let opts = ea_fleet::OptimizeOptions {
        speed_min_kmh: lo,
        speed_max_kmh: hi,
        speed_step_kmh: step,
        batteries,
    };
    let r = py
        .detach(|| ea_fleet::optimize(&spec, &opts))
        .map_err(fleet_error)?;
    let d = PyDict::new(py);
    let cols = |t: Result<Table, String>| t.map_err(PyRuntimeError::new_err);
    d.set_item("routes", cols(Table::new(&r.routes))?.into_dict(py)?)?;
    d.set_item("groups", cols(Table::new(&r.groups))?.into_dict(py)?)?;
    d.set_item("file_cost_per_km_usd", r.file_cost_per_km_usd)?;
    d.set_item("best_cost_per_km_usd", r.best_cost_per_km_usd)?;
    d.set_item("saving_usd_per_km", r.saving_usd_per_km)?;
    d.set_item("evaluations", r.evaluations)?;
    Ok(d)
}

/// The extension module.
#[pymodule]
fn _eaplan(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT_MAX_CYCLES", DEFAULT_MAX_CYCLES)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(lifetime, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_stats, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_merge, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_report, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_warnings, m)?)?;
    m.add_function(wrap_pyfunction!(uam, m)?)?;
    m.add_function(wrap_pyfunction!(uam_lifetime, m)?)?;
    m.add_function(wrap_pyfunction!(discharge_fit, m)?)?;
    m.add_function(wrap_pyfunction!(discharge_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(fleet_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(fleet_optimize, m)?)?;
    m.add("EaplanWarning", m.py().get_type::<EaplanWarning>())?;
    m.add(
        "InfeasibleMissionError",
        m.py().get_type::<InfeasibleMissionError>(),
    )?;
    m.add("DEFAULT_STEPS_PER_HOUR", DEFAULT_STEPS_PER_HOUR)?;
    Ok(())
}

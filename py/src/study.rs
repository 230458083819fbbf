//! The studies (`lifetime`, `sweep`, `optimize`, their Monte Carlo chunks, the deprecated
//! aliases): keyword arguments → the library's `Request` and `Question` → one [`Study`] → its
//! [`Answer`] as Python values. One conversion path serves every function: [`Kw`] reads the
//! keywords a function accepts (its `text_signature`, the stubs' signature), [`request`] and
//! [`question`] turn them into the library's values. The refusals, the words and the numbers are
//! the library's, the same as the CLI's.

use ea_model::mission::{DodRef, FixedLegSpec, MissionSpec};
use ea_sweep::montecarlo::{Draws, McStats, Silent};
use ea_sweep::optimize::Objective;
use ea_sweep::request::Request;
use ea_sweep::request::defaults::{self, Study as DefaultFor};
use ea_sweep::study::{Answer, Axis, Content, PythonView, Question, Study};
use pyo3::exceptions::{PyDeprecationWarning, PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{self, type_name};
use crate::{Failure, detached, interruptible, json_to_py, lib_error, value_error, warn_all};

/// The keyword arguments of one call, those given (not `None`) by name; a keyword the function
/// does not take is the `TypeError` Python raises for it.
pub struct Kw<'py> {
    func: &'static str,
    given: Vec<(String, Bound<'py, PyAny>)>,
}

impl<'py> Kw<'py> {
    fn new(
        func: &'static str,
        kw: Option<&Bound<'py, PyDict>>,
        takes: &[&[&str]],
    ) -> PyResult<Self> {
        let mut given = Vec::new();
        for (k, v) in kw.into_iter().flat_map(|d| d.iter()) {
            let k: String = k.extract()?;
            if !takes.iter().any(|t| t.contains(&k.as_str())) {
                return Err(PyTypeError::new_err(format!(
                    "{func}() got an unexpected keyword argument '{k}'"
                )));
            }
            if !v.is_none() {
                given.push((k, v));
            }
        }
        Ok(Self { func, given })
    }

    /// The argument `name`, unless left out or `None`.
    pub fn get(&self, name: &str) -> Option<&Bound<'py, PyAny>> {
        self.given.iter().find(|(k, _)| k == name).map(|(_, v)| v)
    }

    fn required(&self, name: &str) -> PyResult<&Bound<'py, PyAny>> {
        self.get(name).ok_or_else(|| {
            PyTypeError::new_err(format!(
                "{}() missing 1 required keyword-only argument: '{name}'",
                self.func
            ))
        })
    }

    fn text(&self, name: &str) -> PyResult<Option<String>> {
        self.get(name)
            .map(|v| {
                v.extract::<String>().map_err(|_| {
                    PyTypeError::new_err(format!("{name} must be a str, not {}", type_name(v)))
                })
            })
            .transpose()
    }

    /// A `bool` argument (`True`/`False`; anything else a `TypeError`), `false` when left out.
    fn flag(&self, name: &str) -> PyResult<bool> {
        self.get(name).map_or(Ok(false), |v| {
            v.extract::<bool>().map_err(|_| {
                PyTypeError::new_err(format!("{name} must be a bool, not {}", type_name(v)))
            })
        })
    }

    fn number(&self, name: &str) -> PyResult<Option<f64>> {
        self.get(name).map(|v| args::number(name, v)).transpose()
    }

    fn draws(&self) -> PyResult<Option<Draws>> {
        args::draws(self.get("draws"), self.get("seed"), self.get("first_draw"))
    }
}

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

/// The request of a call and its capacity axis: with `capacity_axis`, `capacity_ah` may be a
/// list; a `leg_km` (the deprecated aliases) makes the mission that fixed leg.
fn request(kw: &Kw<'_>, capacity_axis: bool) -> PyResult<(Request, Vec<f64>)> {
    let (cap, caps) = match kw.get("capacity_ah") {
        Some(c) if capacity_axis => args::capacities(Some(c))?,
        c => (
            c.map(|c| args::number("capacity_ah", c)).transpose()?,
            Vec::new(),
        ),
    };
    let scenario = args::battery_types(kw.get("battery"), kw.get("scenario"))?;
    let (mission, config) = (kw.get("mission"), kw.get("config"));
    let mut r = args::request(mission, scenario, cap, config, kw.get("max_cycles"))?;
    // `exact=True`: the CLI's `--exact` (Request::exact_flights)
    r.exact_flights = kw.flag("exact")?;
    if let Some(leg) = kw.get("leg_km") {
        let d = FixedLegSpec::default();
        r.mission = MissionSpec::FixedLeg(FixedLegSpec {
            leg_km: args::number("leg_km", leg)?,
            dod_max: kw.number("dod_max")?.unwrap_or(d.dod_max),
            dod_ref: match kw.text("dod_ref")? {
                Some(s) => s.parse::<DodRef>().map_err(lib_error)?,
                None => d.dod_ref,
            },
            charge: None,
        });
        r.mission_from_file = false;
    }
    Ok((r, caps))
}

/// The question `study` asks with the keywords of `kw`.
fn question(study: &str, kw: &Kw<'_>, r: &Request, capacities_ah: Vec<f64>) -> PyResult<Question> {
    let step = |s| defaults::speeds(s, r.mission.kind()).2;
    let speed = || args::speed(kw.get("speed_kmh"));
    Ok(match study {
        "lifetime" => Question::Lifetime {
            speed_kmh: speed()?,
        },
        "sweep" => Question::Sweep {
            axis: match kw.get("power_scale") {
                Some(p) => Axis::PowerScale {
                    scales: args::speed_range("power_scale", p, 0.1)?,
                    speed_kmh: speed()?,
                },
                None => Axis::Speed(args::speeds(kw.get("speed_kmh"), step(DefaultFor::Sweep))?),
            },
            capacities_ah,
        },
        "optimize" => Question::Optimize {
            objective: objective(kw.text("objective")?.as_deref())?,
            speeds: args::speeds(kw.get("speed_kmh"), step(DefaultFor::Optimize))?,
            capacities_ah,
            draw_window_kmh: kw.number("draw_window_kmh")?,
        },
        other => {
            return Err(value_error(format!(
                "invalid study \"{}\": expected lifetime, sweep, optimize or fleet",
                ea_sweep::words::shorten(other)
            )));
        }
    })
}

/// The answer as Python values: with draws, the bands' report; else the primary table's
/// columns or the dict of sections, as the answer says; its warnings emitted as
/// `EaplanWarning`s.
pub fn answer<'py>(py: Python<'py>, a: Answer) -> PyResult<Bound<'py, PyAny>> {
    warn_all(py, &a.warnings)?;
    if let Some(b) = &a.bands {
        let mut v = b.stats.report_value();
        v["warnings"] = a.warnings.into();
        return json_to_py(py, &v);
    }
    if let PythonView::Columns = a.python {
        let t = a.sections.into_iter().find(|s| s.name == a.primary);
        let t = t.and_then(|s| match s.content {
            Content::Table(t) => Some(t),
            Content::Value(_) => None,
        });
        return Ok(crate::columns::dict(py, t.unwrap_or_default())?.into_any());
    }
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

/// Asks `study` with the keywords of `kw` and answers in Python: the GIL released, a Monte
/// Carlo run interruptible by Ctrl-C.
fn ask<'py>(py: Python<'py>, study: &str, kw: Kw<'py>, axis: bool) -> PyResult<Bound<'py, PyAny>> {
    let (request, caps) = request(&kw, axis)?;
    let draws = kw.draws()?;
    let question = question(study, &kw, &request, caps)?;
    let a = match draws {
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
/// study's keywords and `extra`, asked as the study of its name (`axis`: it takes a speed axis).
macro_rules! study_fn {
    ($(#[$doc:meta])* fn $name:ident($sig:literal, [$($extra:literal),*], $axis:literal);) => {
        $(#[$doc])*
        #[pyfunction]
        #[pyo3(signature = (**kw), text_signature = $sig)]
        pub fn $name<'py>(
            py: Python<'py>,
            kw: Option<&Bound<'py, PyDict>>,
        ) -> PyResult<Bound<'py, PyAny>> {
            let name = stringify!($name);
            ask(py, name, Kw::new(name, kw, &[&STUDY, &[$($extra),*]])?, $axis)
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
    fn lifetime("(*, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, exact=False)", [], false);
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
    fn sweep("(*, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, exact=False, power_scale=None)", ["power_scale"], true);
}

study_fn! {
    /// The best cruise speed (`eaplan optimize`). Full discharge: the speed of most lifetime
    /// endurance or range per scenario (`objective`, default `"range"`), `speed_kmh` the bounds
    /// `(min, max[, step])`, columns as `sweep` plus `objective, at_bound`. A fixed leg or a
    /// segments mission (`eaplan optimize --mission uam`): the battery and speed of most flights,
    /// `{"mission", "per_speed", "crossovers", "best", "best_per_scenario", "warnings"}`;
    /// `speed_kmh` a range `(min, max[, step])` as a tuple, or the speeds themselves as a list or an
    /// array.
    fn optimize("(*, objective=None, speed_kmh=None, mission=None, scenario=None, battery=None, capacity_ah=None, config=None, max_cycles=None, draws=None, seed=None, exact=False, draw_window_kmh=None)", ["objective", "draw_window_kmh"], true);
}

// ---------------------------------------------------------------------------------------------
// Monte Carlo chunks (eaplan.dask)

/// What `montecarlo_stats` / `montecarlo_warnings` run: a study, or a fleet's draws.
enum Run {
    Study(Box<Study>),
    Fleet(Box<ea_fleet::FleetSpec>),
}

fn run_of(py: Python<'_>, study: &str, kw: &Kw<'_>, d: Draws) -> PyResult<Run> {
    if study == "fleet" {
        let only = ["config", "max_cycles", "draws", "seed", "first_draw"];
        if kw.given.iter().any(|(k, _)| !only.contains(&k.as_str())) {
            return Err(value_error(
                "the fleet study takes only config (a fleet file, dict or None for the built-in \
                 example): its missions, batteries and capacities are in the fleet file",
            ));
        }
        return Ok(Run::Fleet(Box::new(crate::fleet::spec(kw.get("config"))?)));
    }
    let (request, _) = request(kw, false)?;
    let question = question(study, kw, &request, Vec::new())?;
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
#[pyo3(
    signature = (study, **kw),
    text_signature = "(study, *, draws, seed=None, first_draw=None, speed_kmh=None, objective=None, draw_window_kmh=None, mission=None, scenario=None, capacity_ah=None, config=None, max_cycles=None)"
)]
pub fn montecarlo_stats(
    py: Python<'_>,
    study: &str,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let kw = Kw::new(
        "montecarlo_stats",
        kw,
        &[&CHUNK, &["draws", "seed", "first_draw"]],
    )?;
    kw.required("draws")?;
    let d = kw
        .draws()?
        .ok_or_else(|| value_error("invalid draws: required"))?;
    let run = run_of(py, study, &kw, d)?;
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
    let kw = Kw::new("montecarlo_warnings", kw, &[&CHUNK])?;
    let stats = read_stats("stats", stats)?;
    let d = Draws::new(stats.draws.max(1), 0);
    match run_of(py, study, &kw, d)? {
        Run::Fleet(_) => Ok(Vec::new()),
        Run::Study(s) => detached(py, || Ok(s.banded(s.nominal()?, d, stats).warnings)),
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
        serde_json::to_string(&acc).map_err(Failure::internal)
    })
}

/// The bands and probabilities of serialised statistics: `{"study", "draws", "bands": {row:
/// {metric: {"p10", "p50", "p90"}}}, "probabilities": {event: p}}`.
#[pyfunction]
pub fn montecarlo_report<'py>(py: Python<'py>, stats: &str) -> PyResult<Bound<'py, PyAny>> {
    json_to_py(py, &read_stats("stats", stats)?.report_value())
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
    let kw = Kw::new("uam", kw, &[&ALIAS])?;
    kw.required("leg_km")?;
    deprecated(
        py,
        c"eaplan.uam is deprecated: use eaplan.optimize(mission={\"kind\": \"fixed-leg\", \
          \"leg_km\": ...})",
    )?;
    ask(py, "optimize", kw, false)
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
    let kw = Kw::new("uam_lifetime", kw, &[&ALIAS])?;
    kw.required("leg_km")?;
    kw.required("speed_kmh")?;
    deprecated(
        py,
        c"eaplan.uam_lifetime is deprecated: use eaplan.lifetime(mission={\"kind\": \
          \"fixed-leg\", \"leg_km\": ...}, speed_kmh=...)",
    )?;
    ask(py, "lifetime", kw, false)
}

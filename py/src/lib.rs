//! `eaplan._eaplan`: the Python extension module of eaplan.
//!
//! A thin layer over `ea-model` and `ea-sweep`, like the CLI: it converts Python arguments into
//! the library's inputs, runs the library with the GIL released ([`Python::detach`]), and
//! converts the results into a `dict` of equal-length numpy arrays named like the CLI's
//! columns. No physics lives here. Errors map to `ValueError` (bad input: the library's own
//! message, the one the CLI prints after `error: `), `TypeError` (wrong argument types) and
//! `RuntimeError` (an optimiser failure, the CLI's internal error).
#![warn(missing_docs)]

mod columns;

use std::path::PathBuf;

use ea_model::ModelError;
use ea_model::discharge::{
    CellSpec, DEFAULT_STEPS_PER_HOUR, MarchOptions, RateBehaviour, presets as cell_presets,
};
use ea_model::error::positive;
use ea_model::lifetime::{DEFAULT_MAX_CYCLES, LifetimeOptions};
use ea_model::mission::DodRef;
use ea_model::params::{FadeSpec, LawKind, ScenarioSpec, presets as model_presets};
use ea_sweep::batch::{Draw, LegDraw, fixed_leg_batch, full_discharge_batch};
use ea_sweep::discharge::{
    DischargeError, FitOptions, ModelChoice, fit_cell, read_cc_curves, read_cell_spec,
    write_cell_spec,
};
use ea_sweep::optimize::{Objective, SpeedBounds};
use ea_sweep::uam::{UamError, UamMission, optimize_uam, uam_history};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use serde::Serialize;
use serde_json::Value;

use crate::columns::Table;

// ---------------------------------------------------------------------------------------------
// Errors

fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

fn model_error(e: ModelError) -> PyErr {
    value_error(e.to_string())
}

fn sweep_error(e: ea_sweep::Error) -> PyErr {
    match e {
        // The CLI's internal error (exit 1): not the caller's fault.
        ea_sweep::Error::Optimizer(_) => PyRuntimeError::new_err(e.to_string()),
        other => value_error(other.to_string()),
    }
}

create_exception!(
    eaplan,
    InfeasibleMissionError,
    PyValueError,
    "No cruise speed can fly the mission (the CLI's exit code 3); a ValueError."
);

fn uam_error(e: UamError) -> PyErr {
    if e.is_infeasible() {
        InfeasibleMissionError::new_err(e.to_string())
    } else {
        value_error(e.to_string())
    }
}

fn discharge_error(e: DischargeError) -> PyErr {
    value_error(e.to_string())
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

// ---------------------------------------------------------------------------------------------
// Arguments

/// A finite positive number in the unit named by `field`'s suffix.
fn positive_arg(field: &str, v: f64, unit: &'static str) -> PyResult<f64> {
    positive(field, v, unit).map_err(model_error)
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

/// `"all"`, `"sqrt"`, `"linear,sqrt"` (as on the command line) or a list of names.
fn scenario_names(obj: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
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

/// A scenario spec from a dict with the TOML schema, or from a TOML file (str or PathLike), read
/// as the CLI reads `--config` (a pack's `cell_file` is relative to the scenario file; in a
/// dict, to the working directory).
fn config_spec(obj: &Bound<'_, PyAny>) -> PyResult<ScenarioSpec> {
    if obj.is_instance_of::<PyDict>() {
        let mut spec: ScenarioSpec = pythonize::depythonize(obj)
            .map_err(|e| value_error(format!("config: {}", e.to_string().replace('\n', " "))))?;
        ea_sweep::config::resolve_cell_file(&mut spec, None).map_err(sweep_error)?;
        spec.validate().map_err(model_error)?;
        return Ok(spec);
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "config must be a dict, a str or an os.PathLike, not {}",
            type_name(obj)
        ))
    })?;
    if !path.is_file() {
        return Err(value_error(format!(
            "cannot read config {}: no such file",
            path.display()
        )));
    }
    ea_sweep::config::load_file(&path).map_err(sweep_error)
}

/// The resolved spec, as the CLI's `ScenarioArgs::resolve`: the file or the presets, the
/// selected scenarios, the capacity.
fn resolve(
    config: Option<&Bound<'_, PyAny>>,
    scenario: &Bound<'_, PyAny>,
    capacity_ah: Option<f64>,
) -> PyResult<ScenarioSpec> {
    let mut spec = match config {
        Some(c) if !c.is_none() => config_spec(c)?,
        _ => ScenarioSpec::default(),
    };
    spec.select_fades(&scenario_names(scenario)?)
        .map_err(model_error)?;
    if let Some(c) = capacity_ah {
        spec.set_capacity_ah(c).map_err(|_| {
            value_error(
                "capacity_ah cannot be combined with a pack: its capacity is parallel × cell \
                 capacity",
            )
        })?;
    }
    spec.validate().map_err(model_error)?;
    Ok(spec)
}

fn options(max_cycles: i64) -> PyResult<LifetimeOptions> {
    if max_cycles < 1 {
        return Err(value_error(format!(
            "invalid max_cycles = {max_cycles}: expected an integer >= 1"
        )));
    }
    LifetimeOptions::with_max_cycles(max_cycles as u64).map_err(model_error)
}

/// A capacity, or a list of capacities for `sweep`/`optimize` (the library's capacity axis).
fn capacities(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(Option<f64>, Vec<f64>)> {
    match obj {
        None => Ok((None, Vec::new())),
        Some(o) if o.is_none() => Ok((None, Vec::new())),
        Some(o) => match o.extract::<f64>() {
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
        },
    }
}

// ---------------------------------------------------------------------------------------------
// Functions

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
    pythonize::pythonize(py, &ScenarioSpec::default())
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A scenario (dict or TOML file path; default: the built-in one) as TOML text that
/// `eaplan --config` and `config=` accept.
#[pyfunction]
#[pyo3(signature = (config=None))]
fn to_toml(config: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let spec = match config {
        Some(c) if !c.is_none() => config_spec(c)?,
        _ => ScenarioSpec::default(),
    };
    Ok(ea_sweep::config::to_toml(&spec))
}

/// Per-cycle history of one lifetime per scenario at constant speed (`eaplan lifetime`).
#[pyfunction]
#[pyo3(signature = (*, speed_kmh, scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
fn lifetime<'py>(
    py: Python<'py>,
    speed_kmh: f64,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let speed = positive_arg("speed_kmh", speed_kmh, "km/h")?;
    let all = PyString::new(py, "all").into_any();
    let spec = resolve(config, scenario.unwrap_or(&all), capacity_ah)?;
    let opts = options(max_cycles)?;
    let t = py.detach(|| -> Result<Table, PyErrState> {
        let runs = ea_sweep::lifetime::full_discharge_histories(&spec, speed, &opts)
            .map_err(PyErrState::Sweep)?;
        let rows: Vec<_> = runs.into_iter().flat_map(|(_, h)| h).collect();
        Table::new(&rows).map_err(PyErrState::Internal)
    });
    t.map_err(PyErrState::into_err)?.into_dict(py)
}

/// Total lifetime endurance and range over speeds × scenarios (× capacities) (`eaplan sweep`).
#[pyfunction]
#[pyo3(signature = (*, speed_kmh=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
fn sweep<'py>(
    py: Python<'py>,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let speeds = speeds_or(speed_kmh, (50.0, 150.0, 1.0))?;
    let (cap, caps) = capacities(capacity_ah)?;
    let all = PyString::new(py, "all").into_any();
    let spec = resolve(config, scenario.unwrap_or(&all), cap)?;
    let opts = options(max_cycles)?;
    let t = py.detach(|| -> Result<Table, PyErrState> {
        let rows =
            ea_sweep::sweep::sweep(&spec, &speeds, &caps, &opts).map_err(PyErrState::Sweep)?;
        Table::new(&rows).map_err(PyErrState::Internal)
    });
    t.map_err(PyErrState::into_err)?.into_dict(py)
}

/// The cruise speed that maximises total lifetime endurance or range, per scenario
/// (`eaplan optimize`).
#[pyfunction]
#[pyo3(signature = (*, objective="range", speed_kmh=None, scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
#[allow(clippy::too_many_arguments)]
fn optimize<'py>(
    py: Python<'py>,
    objective: &str,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let objective = match objective {
        "endurance" => Objective::Endurance,
        "range" => Objective::Range,
        other => {
            return Err(value_error(format!(
                "invalid objective \"{other}\": expected one of endurance, range"
            )));
        }
    };
    let (lo, hi, step) = match speed_kmh {
        Some(o) if !o.is_none() => {
            let v: Vec<f64> = o.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "speed_kmh must be a tuple (min, max[, step]) of numbers, not {}",
                    type_name(o)
                ))
            })?;
            match v[..] {
                [lo, hi] => (lo, hi, 1.0),
                [lo, hi, step] => (lo, hi, step),
                _ => {
                    return Err(value_error(format!(
                        "invalid speed_kmh: {} values: expected (min, max) or (min, max, step) in km/h",
                        v.len()
                    )));
                }
            }
        }
        _ => (50.0, 150.0, 1.0),
    };
    let bounds = SpeedBounds {
        min_kmh: lo,
        max_kmh: hi,
        step_kmh: step,
    };
    let (cap, caps) = capacities(capacity_ah)?;
    let all = PyString::new(py, "all").into_any();
    let spec = resolve(config, scenario.unwrap_or(&all), cap)?;
    let opts = options(max_cycles)?;
    let t = py.detach(|| -> Result<Table, PyErrState> {
        let rows = ea_sweep::optimize::optimize(&spec, objective, &bounds, &caps, &opts)
            .map_err(PyErrState::Sweep)?;
        Table::new(&rows).map_err(PyErrState::Internal)
    });
    t.map_err(PyErrState::into_err)?.into_dict(py)
}

/// One lifetime per draw (Monte Carlo): per-draw fade law and coefficients, capacity and speed
/// (and, with `leg_km`, the UAM fixed leg and DOD limit), given as equal-length columns. Rows
/// come back in draw order with a leading `draw` column (`draw_offset + i`): the columns of
/// `eaplan sweep` for the full-discharge mission, `scenario, capacity_ah, speed_kmh, leg_km,
/// dod_max, flights, distance_km, end_reason, first_dod, last_dod` for the fixed leg.
#[pyfunction]
#[pyo3(signature = (*, law, alpha, speed_kmh, alpha_exp=None, beta=None, capacity_ah=None, name=None, leg_km=None, dod_max=None, dod_ref="design", config=None, max_cycles=1000000, draw_offset=0))]
#[allow(clippy::too_many_arguments)]
fn lifetime_batch<'py>(
    py: Python<'py>,
    law: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
    speed_kmh: &Bound<'py, PyAny>,
    alpha_exp: Option<&Bound<'py, PyAny>>,
    beta: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<&Bound<'py, PyAny>>,
    name: Option<&Bound<'py, PyAny>>,
    leg_km: Option<&Bound<'py, PyAny>>,
    dod_max: Option<&Bound<'py, PyAny>>,
    dod_ref: &str,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
    draw_offset: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let laws = strings("law", law)?;
    let n = laws.len();
    let column = |field: &str, obj: Option<&Bound<'py, PyAny>>| -> PyResult<Vec<f64>> {
        let v = match obj {
            Some(o) if !o.is_none() => floats(field, o)?,
            _ => vec![f64::NAN; n],
        };
        if v.len() != n {
            return Err(value_error(format!(
                "invalid {field}: {} values for {n} draws (law has {n})",
                v.len()
            )));
        }
        Ok(v)
    };
    let alpha = column("alpha", Some(alpha))?;
    let speeds = column("speed_kmh", Some(speed_kmh))?;
    let alpha_exp = column("alpha_exp", alpha_exp)?;
    let beta = column("beta", beta)?;
    let caps = column("capacity_ah", capacity_ah)?;
    let legs = match leg_km {
        Some(o) if !o.is_none() => Some(column("leg_km", Some(o))?),
        _ => None,
    };
    let dod_maxs = column("dod_max", dod_max)?;
    if legs.is_none() && dod_maxs.iter().any(|x| !x.is_nan()) {
        return Err(value_error(
            "dod_max applies only to the fixed-leg mission: give leg_km too",
        ));
    }
    let dod_ref: DodRef = dod_ref.parse().map_err(model_error)?;
    let names = match name {
        Some(o) if !o.is_none() => {
            let v = strings("name", o)?;
            if v.len() != n {
                return Err(value_error(format!(
                    "invalid name: {} values for {n} draws (law has {n})",
                    v.len()
                )));
            }
            v
        }
        _ => laws.clone(),
    };
    let opt = |x: f64| if x.is_nan() { None } else { Some(x) };
    let mut draws = Vec::with_capacity(n);
    for i in 0..n {
        let kind = match laws[i].as_str() {
            "linear" => LawKind::Linear,
            "sqrt" => LawKind::Sqrt,
            "sqrt-exp" => LawKind::SqrtExp,
            other => {
                return Err(value_error(format!(
                    "invalid law[{}] \"{other}\": expected one of linear, sqrt, sqrt-exp",
                    draw_offset + i as u64
                )));
            }
        };
        let speed = positive_arg(
            &format!("speed_kmh[{}]", draw_offset + i as u64),
            speeds[i],
            "km/h",
        )?;
        draws.push(Draw {
            fade: FadeSpec {
                name: names[i].clone(),
                law: kind,
                alpha: alpha[i],
                alpha_exp: opt(alpha_exp[i]),
                beta: opt(beta[i]),
                resistance: None,
            },
            capacity_ah: opt(caps[i]),
            speed_kmh: speed,
        });
    }
    let base = match config {
        Some(c) if !c.is_none() => config_spec(c)?,
        _ => ScenarioSpec::default(),
    };
    let opts = options(max_cycles)?;
    let default_dod_max = UamMission::default().dod_max;
    let t = py.detach(|| -> Result<Table, PyErrState> {
        let mut t = match legs {
            None => {
                let rows = full_discharge_batch(&base, &draws, draw_offset, &opts)
                    .map_err(PyErrState::Sweep)?;
                Table::new(&rows)
            }
            Some(legs) => {
                let draws: Vec<LegDraw> = draws
                    .into_iter()
                    .zip(legs.iter().zip(&dod_maxs))
                    .map(|(draw, (&leg_km, &d))| LegDraw {
                        draw,
                        mission: UamMission {
                            leg_km,
                            dod_max: if d.is_nan() { default_dod_max } else { d },
                            dod_ref,
                        },
                    })
                    .collect();
                let rows = fixed_leg_batch(&base, &draws, draw_offset, &opts)
                    .map_err(PyErrState::Sweep)?;
                Table::new(&rows)
            }
        }
        .map_err(PyErrState::Internal)?;
        t.prepend_u64("draw", (0..n as u64).map(|i| draw_offset + i).collect());
        Ok(t)
    });
    t.map_err(PyErrState::into_err)?.into_dict(py)
}

/// A str (one value) or a sequence of str.
fn strings(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if let Ok(s) = obj.extract::<String>() {
        return Ok(vec![s]);
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, Py<PyAny>>>() {
        return a
            .as_array()
            .iter()
            .map(|o| o.bind(obj.py()).extract::<String>())
            .collect::<PyResult<_>>()
            .map_err(|_| PyTypeError::new_err(format!("{name} must hold str values")));
    }
    obj.extract::<Vec<String>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "{name} must be a str or a sequence of str, not {}",
            type_name(obj)
        ))
    })
}

/// An error raised while the GIL is released, turned into a Python exception after.
enum PyErrState {
    Sweep(ea_sweep::Error),
    Uam(UamError),
    Discharge(DischargeError),
    Internal(String),
}

impl PyErrState {
    fn into_err(self) -> PyErr {
        match self {
            PyErrState::Sweep(e) => sweep_error(e),
            PyErrState::Uam(e) => uam_error(e),
            PyErrState::Discharge(e) => discharge_error(e),
            PyErrState::Internal(m) => PyRuntimeError::new_err(m),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// UAM fixed-leg mission

fn uam_mission(leg_km: f64, dod_max: f64, dod_ref: &str) -> PyResult<UamMission> {
    let leg_km = positive_arg("leg_km", leg_km, "km")?;
    let dod_ref: DodRef = dod_ref.parse().map_err(model_error)?;
    let m = UamMission {
        leg_km,
        dod_max,
        dod_ref,
    };
    m.validate().map_err(model_error)?;
    Ok(m)
}

/// Speeds from a number, a sequence or a numpy array, each finite and positive; `default` is a
/// `(start, end, step)` grid.
fn speeds_or(obj: Option<&Bound<'_, PyAny>>, default: (f64, f64, f64)) -> PyResult<Vec<f64>> {
    match obj {
        Some(s) if !s.is_none() => {
            let v = floats("speed_kmh", s)?;
            if v.is_empty() {
                return Err(value_error(
                    "invalid speed_kmh: at least one speed is required",
                ));
            }
            for (i, &x) in v.iter().enumerate() {
                positive_arg(&format!("speed_kmh[{i}]"), x, "km/h")?;
            }
            Ok(v)
        }
        _ => ea_sweep::sweep::speed_grid(default.0, default.1, default.2).map_err(sweep_error),
    }
}

fn json_to_py<'py, T: Serialize>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, x).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The UAM fixed-leg mission over cruise speeds × scenarios (`eaplan optimize --mission uam`):
/// `{"mission", "per_speed", "crossovers", "best", "best_per_scenario"}`.
#[pyfunction]
#[pyo3(signature = (*, leg_km, speed_kmh=None, dod_max=0.5, dod_ref="design", scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
#[allow(clippy::too_many_arguments)]
fn uam<'py>(
    py: Python<'py>,
    leg_km: f64,
    speed_kmh: Option<&Bound<'py, PyAny>>,
    dod_max: f64,
    dod_ref: &str,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let mission = uam_mission(leg_km, dod_max, dod_ref)?;
    let speeds = speeds_or(speed_kmh, (50.0, 200.0, 1.0))?;
    let all = PyString::new(py, "all").into_any();
    let spec = resolve(config, scenario.unwrap_or(&all), capacity_ah)?;
    let scenario = spec.validate().map_err(model_error)?;
    let opts = options(max_cycles)?;
    let (r, tables) = py
        .detach(|| -> Result<_, PyErrState> {
            let r = optimize_uam(&scenario, &mission, &speeds, &opts).map_err(PyErrState::Uam)?;
            let per_speed = Table::new(&r.flat_rows()).map_err(PyErrState::Internal)?;
            let crossovers = Table::new(&r.crossovers).map_err(PyErrState::Internal)?;
            let best = Table::new(&r.best_per_scenario).map_err(PyErrState::Internal)?;
            Ok((r, [per_speed, crossovers, best]))
        })
        .map_err(PyErrState::into_err)?;
    let [per_speed, crossovers, best_per_scenario] = tables;
    let d = PyDict::new(py);
    let m = PyDict::new(py);
    m.set_item("leg_km", mission.leg_km)?;
    m.set_item("dod_max", mission.dod_max)?;
    m.set_item("dod_ref", mission.dod_ref.as_str())?;
    d.set_item("mission", m)?;
    d.set_item("per_speed", per_speed.into_dict(py)?)?;
    let crossovers = crossovers.into_dict(py)?;
    if r.crossovers.is_empty() {
        for name in ["speed_kmh", "previous_speed_kmh"] {
            crossovers.set_item(name, Vec::<f64>::new().into_pyarray(py))?;
        }
        for name in ["from", "to"] {
            let empty: Vec<Py<PyAny>> = Vec::new();
            crossovers.set_item(name, PyArray1::from_vec(py, empty))?;
        }
    }
    d.set_item("crossovers", crossovers)?;
    d.set_item("best", json_to_py(py, &r.best)?)?;
    d.set_item("best_per_scenario", best_per_scenario.into_dict(py)?)?;
    Ok(d)
}

/// Per-flight history of the UAM mission at one speed (`eaplan lifetime --mission uam`):
/// columns `scenario, flight, capacity_ah, soh, dod, stress`.
#[pyfunction]
#[pyo3(signature = (*, leg_km, speed_kmh, dod_max=0.5, dod_ref="design", scenario=None, capacity_ah=None, config=None, max_cycles=1000000))]
#[allow(clippy::too_many_arguments)]
fn uam_lifetime<'py>(
    py: Python<'py>,
    leg_km: f64,
    speed_kmh: f64,
    dod_max: f64,
    dod_ref: &str,
    scenario: Option<&Bound<'py, PyAny>>,
    capacity_ah: Option<f64>,
    config: Option<&Bound<'py, PyAny>>,
    max_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let mission = uam_mission(leg_km, dod_max, dod_ref)?;
    let speed = positive_arg("speed_kmh", speed_kmh, "km/h")?;
    let all = PyString::new(py, "all").into_any();
    let spec = resolve(config, scenario.unwrap_or(&all), capacity_ah)?;
    let scenario = spec.validate().map_err(model_error)?;
    let opts = options(max_cycles)?;
    let t = py.detach(|| -> Result<Table, PyErrState> {
        let h = uam_history(&scenario, &mission, speed, &opts)
            .and_then(|h| h.require_feasible())
            .map_err(PyErrState::Uam)?;
        let rows: Vec<_> = h.rows().collect();
        Table::new(&rows).map_err(PyErrState::Internal)
    });
    t.map_err(PyErrState::into_err)?.into_dict(py)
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

fn open_file(path: &std::path::Path) -> PyResult<std::fs::File> {
    std::fs::File::open(path)
        .map_err(|e| value_error(format!("cannot open {}: {e}", path.display())))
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
    let file = open_file(&path)?;
    let text = py.detach(|| -> Result<String, PyErrState> {
        let data = read_cc_curves(file, &name).map_err(PyErrState::Discharge)?;
        let options = FitOptions {
            n,
            model,
            name: Some(format!("fitted to {name}")),
            ..FitOptions::default()
        };
        let spec = fit_cell(&data, &options).map_err(PyErrState::Discharge)?;
        write_cell_spec(&spec).map_err(|e| PyErrState::Internal(e.to_string()))
    });
    let text = text.map_err(PyErrState::into_err)?;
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
            let spec = read_cell_spec(text.as_bytes(), "cell").map_err(discharge_error)?;
            Ok((spec, "cell".into()))
        }
        (Some(c), None) => {
            let path = path_arg("cell", c)?;
            let name = path.display().to_string();
            let spec = read_cell_spec(open_file(&path)?, &name).map_err(discharge_error)?;
            Ok((spec, name))
        }
        (None, Some(p)) => Ok((cell_presets::cell(p).map_err(model_error)?, p.to_string())),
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
    if !(1..=i64::from(u32::MAX)).contains(&steps_per_hour) {
        return Err(value_error(format!(
            "invalid steps_per_hour = {steps_per_hour}: expected an integer >= 1"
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
    let c = spec.validate().map_err(model_error)?;
    let options = MarchOptions {
        steps_per_hour: steps_per_hour as u32,
        cutoff_voltage_v,
        rate,
        ..MarchOptions::default()
    };
    let (s, t) = py
        .detach(|| -> Result<_, PyErrState> {
            let mut rows = Vec::new();
            let s = ea_model::discharge::simulate(&c, power, &options, Some(&mut rows))
                .map_err(|e| PyErrState::Sweep(e.into()))?;
            Ok((s, Table::new(&rows).map_err(PyErrState::Internal)?))
        })
        .map_err(PyErrState::into_err)?;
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
    m.add_function(wrap_pyfunction!(lifetime_batch, m)?)?;
    m.add_function(wrap_pyfunction!(uam, m)?)?;
    m.add_function(wrap_pyfunction!(uam_lifetime, m)?)?;
    m.add_function(wrap_pyfunction!(discharge_fit, m)?)?;
    m.add_function(wrap_pyfunction!(discharge_simulate, m)?)?;
    m.add(
        "InfeasibleMissionError",
        m.py().get_type::<InfeasibleMissionError>(),
    )?;
    m.add("DEFAULT_STEPS_PER_HOUR", DEFAULT_STEPS_PER_HOUR)?;
    Ok(())
}

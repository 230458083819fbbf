//! Traub's constant-power discharge (`eaplan discharge fit | simulate`): constant-current curves
//! → a cell, and a cell → its constant-power discharge.

use ea_model::discharge::{CellSpec, MarchOptions, RateBehaviour, presets as cell_presets};
use ea_model::error::positive;
use ea_sweep::discharge::{FitOptions, ModelChoice, fit_cell, read_cell_spec, write_cell_spec};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

use crate::args;
use crate::{Failure, detached, json_to_py, lib_error, value_error, warn_all};

/// A finite positive number in the unit named by `field`'s suffix.
fn positive_arg(field: &str, v: f64, unit: &'static str) -> PyResult<f64> {
    positive(field, v, unit).map_err(lib_error)
}

fn table<T: serde::Serialize>(rows: &[T]) -> Result<ea_sweep::table::Table, Failure> {
    ea_sweep::table::Table::new(rows).map_err(Failure::internal)
}

/// Fits a Traub cell to constant-current curves in a CSV file (`eaplan discharge fit`): the
/// cell file's content (the CLI's JSON) as a dict, which `discharge_simulate(cell=...)` takes.
#[pyfunction]
#[pyo3(signature = (*, curves, n=None, model="auto"))]
pub fn discharge_fit<'py>(
    py: Python<'py>,
    curves: &Bound<'py, PyAny>,
    n: Option<f64>,
    model: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let path = args::path("curves", curves)?;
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
        write_cell_spec(&spec).map_err(Failure::internal)
    })?;
    let v: Value =
        serde_json::from_str(&text).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    // The fit's warnings (a rejected rational form, a rate-dependent capacity…), the CLI's
    // `warning:` lines, also as EaplanWarning.
    if let Some(w) = v.get("warnings").and_then(Value::as_array) {
        let words: Vec<String> = w
            .iter()
            .filter_map(|x| x.as_str().map(str::to_string))
            .collect();
        warn_all(py, &words)?;
    }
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
            let path = args::path("cell", c)?;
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
pub fn discharge_simulate<'py>(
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
    let (sim, t) = detached(py, || {
        let sim = ea_sweep::discharge::simulate_cell(&c, power, &options)?;
        let t = table(&sim.rows)?;
        Ok((sim, t))
    })?;
    warn_all(py, &sim.warnings)?;
    let s = &sim.summary;
    let summary = PyDict::new(py);
    summary.set_item("power_w", s.power_w)?;
    summary.set_item("endurance_h", s.endurance_h)?;
    summary.set_item("endurance_min", s.endurance_min)?;
    summary.set_item("energy_wh", s.energy_wh)?;
    summary.set_item("discharged_mah", s.discharged_mah)?;
    summary.set_item("mean_voltage_v", s.mean_voltage_v)?;
    summary.set_item("final_voltage_v", s.final_voltage_v)?;
    summary.set_item("steps", s.steps)?;
    summary.set_item("end_reason", s.end_reason)?;
    let d = PyDict::new(py);
    d.set_item("summary", summary)?;
    d.set_item("results", crate::columns::dict(py, t)?)?;
    Ok(d)
}

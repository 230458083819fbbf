//! Traub's constant-power discharge (`eaplan discharge fit | simulate`): constant-current curves
//! → a cell, and a cell → its constant-power discharge. The keywords are read into the library's
//! options ([`ea_sweep::discharge_options`]), which check them in its words; this converts.

use ea_sweep::discharge::{fit_cell, simulate_cell, write_cell_spec};
use ea_sweep::discharge_options::{DischargeFitOptions, DischargeSimulateOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{Failure, args, detached, json_to_py, lib_error, warn_all};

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
    let o: DischargeFitOptions = args::keywords!(py, "discharge_fit", [curves, n, model])?;
    let call = o.call().map_err(lib_error)?;
    let (text, warnings) = detached(py, || {
        // The library's loader: regular files only, size and row limits (audit F11).
        let data = ea_io::load_cc_curves_file(&call.curves)?;
        let spec = fit_cell(&data, &call.options)?;
        Ok((
            write_cell_spec(&spec).map_err(Failure::internal)?,
            spec.warnings,
        ))
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| Failure::internal(e).into_err())?;
    // The fit's warnings (a rejected rational form, a rate-dependent capacity…), the CLI's
    // `warning:` lines, also as EaplanWarning.
    warn_all(py, &warnings)?;
    json_to_py(py, &v)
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
    let o: DischargeSimulateOptions = args::keywords!(
        py,
        "discharge_simulate",
        [
            power_w,
            cell,
            preset,
            steps_per_hour,
            cutoff_voltage_v,
            rate
        ]
    )?;
    let call = o.call().map_err(lib_error)?;
    let (sim, t) = detached(py, || {
        let cell = call.cell.load()?.0.validate()?;
        let sim = simulate_cell(&cell, call.power_w, &call.march)?;
        let t = ea_sweep::table::Table::new(&sim.rows).map_err(Failure::internal)?;
        Ok((sim, t))
    })?;
    warn_all(py, &sim.warnings)?;
    let d = PyDict::new(py);
    d.set_item("summary", json_to_py(py, &sim.summary)?)?;
    d.set_item("results", crate::columns::dict(py, t)?)?;
    Ok(d)
}

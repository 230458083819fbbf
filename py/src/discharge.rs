//! Traub's constant-power discharge (`eaplan.discharge_fit | discharge_simulate`, the CLI's
//! `eaplan discharge fit | simulate`): constant-current curves → a cell, and a cell → its
//! constant-power discharge. The keywords are read into the library's options
//! ([`ea_sweep::discharge_options`]), which check them in its words; this converts.

use ea_sweep::discharge::{fit_cell, simulate_cell, write_cell_spec};
use ea_sweep::discharge_options::{DischargeFitOptions, DischargeSimulateOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{Failure, args, detached, json_to_py, lib_error, warn_all};

/// `eaplan.discharge_fit` with the keywords `kw`: the cell file's content.
#[pyfunction]
pub fn discharge_fit<'py>(
    py: Python<'py>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let o: DischargeFitOptions = args::options(py, "discharge_fit", kw)?;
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

/// `eaplan.discharge_simulate` with the keywords `kw`.
#[pyfunction]
pub fn discharge_simulate<'py>(
    py: Python<'py>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let o: DischargeSimulateOptions = args::options(py, "discharge_simulate", kw)?;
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

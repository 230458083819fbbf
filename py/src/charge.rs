//! The charge model's parameters fitted to data (`eaplan charge fit`): the library's request
//! ([`ea_sweep::charge_fit::fit`], its keywords read into [`ChargeFitOptions`]) reads the files
//! and words the answer; this converts.

use ea_sweep::charge_fit::fit;
use ea_sweep::fit_options::{ChargeFitOptions, fit_document};
use pyo3::prelude::*;

use crate::{args, detached, json_to_py, lib_error, warn_all};

/// Fits the charge resistance `R_ch` to timed CC-CV charges of one cell (`records=` with
/// `cell=`, a cell file of `discharge fit`) or the charge exponent `k` of the fade to the
/// capacity checks of cells charged at different rates (`cells=`), as `eaplan charge fit`.
/// `format="json"`: the CLI's JSON document without its `schema_version` and `command`
/// (`inputs`, `fit`, `results`, `warnings`) as a dict; `format="toml"`: the scenario-file line
/// the CLI prints with `--format toml`. Warnings are also raised as `EaplanWarning`.
#[pyfunction]
#[pyo3(signature = (*, records=None, cell=None, cells=None, full_voltage_v=4.2, one_c_a=None, c_ref=1.0, format="json"))]
#[allow(clippy::too_many_arguments)]
pub fn charge_fit<'py>(
    py: Python<'py>,
    records: Option<&Bound<'py, PyAny>>,
    cell: Option<&Bound<'py, PyAny>>,
    cells: Option<&Bound<'py, PyAny>>,
    full_voltage_v: f64,
    one_c_a: Option<f64>,
    c_ref: f64,
    format: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let o: ChargeFitOptions = args::keywords!(
        py,
        "charge_fit",
        [records, cell, cells, full_voltage_v, one_c_a, c_ref, format]
    )?;
    let call = o.call().map_err(lib_error)?;
    let answer = detached(py, || Ok(fit(&call.request)?))?;
    warn_all(py, answer.warnings())?;
    if call.toml {
        return Ok(answer.toml().into_pyobject(py)?.into_any());
    }
    let doc = fit_document(
        answer.json_inputs(),
        answer.json_sections(),
        answer.warnings(),
    );
    json_to_py(py, &doc)
}

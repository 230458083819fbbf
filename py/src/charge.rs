//! The charge model's parameters fitted to data (`eaplan charge fit`): the library's request
//! ([`ea_sweep::charge_fit::fit`]) reads the files and words the answer; this converts.

use ea_sweep::charge_fit::{ChargeFitRequest, fit};
use ea_sweep::fade_fit::Spelling;
use pyo3::prelude::*;

use crate::args;
use crate::{detached, fit_document, warn_all};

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
    let toml = args::toml_format(format)?;
    let req = ChargeFitRequest {
        records: args::opt_path("records", records)?,
        cell: args::opt_path("cell", cell)?,
        cells: args::opt_path("cells", cells)?,
        full_voltage_v,
        one_c_a,
        c_ref,
        spelling: Spelling::Keywords,
    };
    let answer = detached(py, || Ok(fit(&req)?))?;
    warn_all(py, answer.warnings())?;
    if toml {
        return Ok(answer.toml().into_pyobject(py)?.into_any());
    }
    fit_document(
        py,
        answer.json_inputs(),
        answer.json_sections(),
        answer.warnings(),
    )
}

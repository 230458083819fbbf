//! The charge model's parameters fitted to data (`eaplan.charge_fit`, the CLI's `eaplan charge
//! fit`): the library's request ([`ea_sweep::charge_fit::fit`], its keywords read into
//! [`ChargeFitOptions`]) reads the files and words the answer; this converts.

use ea_sweep::charge_fit::fit;
use ea_sweep::fit_options::{ChargeFitOptions, fit_document};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{args, detached, json_to_py, lib_error, warn_all};

/// `eaplan.charge_fit` with the keywords `kw`.
#[pyfunction]
pub fn charge_fit<'py>(
    py: Python<'py>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let o: ChargeFitOptions = args::options(py, "charge_fit", kw)?;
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

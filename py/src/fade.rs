//! Fade laws fitted to capacity checks and resistance measurements (`eaplan.fade_fit`, the CLI's
//! `eaplan fade fit`): the library's fits ([`ea_sweep::fade_fit`]), their JSON sections or their
//! `[[fade]]` block.

use ea_sweep::fade_fit::{fit, fit_pooled_file_with};
use ea_sweep::fit_options::{FadeFitOptions, fit_document};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{args, detached, json_to_py, lib_error, warn_all};

/// `eaplan.fade_fit` with the keywords `kw`.
#[pyfunction]
pub fn fade_fit<'py>(
    py: Python<'py>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let o: FadeFitOptions = args::options(py, "fade_fit", kw)?;
    let call = o.call().map_err(lib_error)?;
    let req = &call.request;
    // The fit (pooled or not: two types of answer), its block, its document.
    macro_rules! answer {
        ($fit:expr) => {{
            let (fits, block) = detached(py, || {
                let fits = $fit?;
                let block = if call.toml { Some(fits.block()?) } else { None };
                Ok((fits, block))
            })?;
            let warnings = fits.warnings();
            warn_all(py, &warnings)?;
            if let Some(b) = block {
                warn_all(py, &b.warnings)?;
                return Ok(b.to_toml().into_pyobject(py)?.into_any());
            }
            let doc = fit_document(fits.json_inputs(), fits.json_sections(), &warnings);
            json_to_py(py, &doc)
        }};
    }
    match &call.pooled {
        Some(p) => answer!(fit_pooled_file_with(req, &p.cell_col, &p.covariates)),
        None => answer!(fit(req)),
    }
}

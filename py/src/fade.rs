//! Fade laws fitted to capacity checks and resistance measurements (`eaplan fade fit`): the
//! library's fits ([`ea_sweep::fade_fit`]), their JSON sections or their `[[fade]]` block.

use ea_sweep::fade_fit::{fit, fit_pooled_file_with};
use ea_sweep::fit_options::{FadeFitOptions, fit_document};
use pyo3::prelude::*;

use crate::{args, detached, json_to_py, lib_error, warn_all};

/// Fits capacity-fade laws to capacity checks and/or resistance-growth laws to resistance
/// measurements (`eaplan fade fit`). `format="json"`: the CLI's JSON document without its
/// `schema_version` and `command` (`inputs`, `laws`, `chosen`, `prediction`, `envelope`,
/// `resistance`, `warnings`) as a dict; `format="toml"`: the fitted `[[fade]]` block, the text
/// the CLI prints with `--format toml`. Warnings are also raised as `EaplanWarning`.
#[pyfunction]
///
/// `pooled=True` fits the pooled model across the cells of the `capacity` file (a cell column
/// `cell_col`, default `cell`; `ea_fit::pooled`): the CLI's `fade fit --pooled` document
/// (`laws`, `chosen`, `population`, `packs`, `envelope`) or its `[[fade]]` block.
/// `covariates=["load_a", …]` are per-cell covariate columns of a pooled fit (the CLI's
/// `--covariate`), `covariate_at={"load_a": 14.0}` their reference values (`--covariate-at`).
#[pyo3(signature = (*, capacity=None, resistance=None, x=None, y=None, resistance_y=None, eol_soh=0.8, stress=None, c_rate=None, dod=None, format="json", pooled=false, cell_col=None, covariates=None, covariate_at=None))]
#[allow(clippy::too_many_arguments)]
pub fn fade_fit<'py>(
    py: Python<'py>,
    capacity: Option<&Bound<'py, PyAny>>,
    resistance: Option<&Bound<'py, PyAny>>,
    x: Option<&Bound<'py, PyAny>>,
    y: Option<&Bound<'py, PyAny>>,
    resistance_y: Option<&Bound<'py, PyAny>>,
    eol_soh: f64,
    stress: Option<&Bound<'py, PyAny>>,
    c_rate: Option<&Bound<'py, PyAny>>,
    dod: Option<&Bound<'py, PyAny>>,
    format: &str,
    pooled: bool,
    cell_col: Option<&Bound<'py, PyAny>>,
    covariates: Option<&Bound<'py, PyAny>>,
    covariate_at: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let o: FadeFitOptions = args::keywords!(
        py,
        "fade_fit",
        [
            capacity,
            resistance,
            x,
            y,
            resistance_y,
            eol_soh,
            stress,
            c_rate,
            dod,
            format,
            pooled,
            cell_col,
            covariates,
            covariate_at
        ]
    )?;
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

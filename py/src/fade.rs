//! Fade laws fitted to capacity checks and resistance measurements (`eaplan fade fit`): the
//! library's fits ([`ea_sweep::fade_fit`]), their JSON sections or their `[[fade]]` block.

use ea_sweep::fade_fit::{CovariateColumn, FadeBlock, FadeFitRequest, fit, fit_pooled_file_with};
use pyo3::prelude::*;
use serde_json::Value;

use crate::args::{self, given};
use crate::{detached, lib_error, value_error, warn_all};

/// A `(lo, hi)` range of numbers named `name` (the CLI's `LO..HI`); the library checks it.
fn range(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[f64; 2]>> {
    let Some(obj) = given(obj) else {
        return Ok(None);
    };
    match args::floats(name, obj)?.as_slice() {
        &[lo, hi] => Ok(Some([lo, hi])),
        v => Err(value_error(format!(
            "invalid {name}: expected a pair (lo, hi) of numbers, got {} values",
            v.len()
        ))),
    }
}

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
    x: Option<String>,
    y: Option<String>,
    resistance_y: Option<String>,
    eol_soh: f64,
    stress: Option<f64>,
    c_rate: Option<&Bound<'py, PyAny>>,
    dod: Option<&Bound<'py, PyAny>>,
    format: &str,
    pooled: bool,
    cell_col: Option<String>,
    covariates: Option<Vec<String>>,
    covariate_at: Option<std::collections::BTreeMap<String, f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let toml = args::toml_format(format)?;
    let defaults = FadeFitRequest::default();
    let req = FadeFitRequest {
        capacity: args::opt_path("capacity", capacity)?,
        resistance: args::opt_path("resistance", resistance)?,
        x: x.unwrap_or(defaults.x),
        y,
        resistance_y,
        eol_soh,
        stress,
        c_rate: range("c_rate", c_rate)?,
        dod: range("dod", dod)?,
        spelling: ea_sweep::fade_fit::Spelling::Keywords,
    };
    let covariates = covariates.unwrap_or_default();
    let covariate_at = covariate_at.unwrap_or_default();
    if !pooled && (!covariates.is_empty() || !covariate_at.is_empty()) {
        return Err(value_error(
            "invalid covariates: per-cell covariates are of a pooled fit, give pooled=True too",
        ));
    }
    let at: Vec<(String, f64)> = covariate_at.into_iter().collect();
    let covs = CovariateColumn::from_names(&covariates, &at, req.spelling).map_err(lib_error)?;
    if pooled {
        let cell_col = cell_col.unwrap_or_else(|| "cell".to_string());
        let (fits, block) = detached(py, || {
            let fits = fit_pooled_file_with(&req, &cell_col, &covs)?;
            let block = if toml { Some(fits.block()?) } else { None };
            Ok((fits, block))
        })?;
        let warnings = fits.warnings();
        warn_all(py, &warnings)?;
        return document(
            py,
            fits.json_inputs(),
            fits.json_sections(),
            warnings,
            block,
        );
    }
    if cell_col.is_some() {
        return Err(value_error(
            "invalid cell_col: it names the cell column of a pooled fit, give pooled=True too",
        ));
    }
    let (fits, block) = detached(py, || {
        let fits = fit(&req)?;
        let block = if toml { Some(fits.block()?) } else { None };
        Ok((fits, block))
    })?;
    let warnings = fits.warnings();
    warn_all(py, &warnings)?;
    document(
        py,
        fits.json_inputs(),
        fits.json_sections(),
        warnings,
        block,
    )
}

/// The block as TOML (its warnings raised), or the JSON document of `inputs`, `sections` and
/// `warnings` as a dict.
fn document<'py>(
    py: Python<'py>,
    inputs: Value,
    sections: Vec<(&'static str, Value)>,
    warnings: Vec<String>,
    block: Option<FadeBlock>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some(b) = block {
        warn_all(py, &b.warnings)?;
        return Ok(b.to_toml().into_pyobject(py)?.into_any());
    }
    crate::fit_document(py, inputs, sections, &warnings)
}

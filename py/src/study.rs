//! The studies (`eaplan.lifetime`, `sweep`, `optimize`, their deprecated aliases, the Monte
//! Carlo chunks of `eaplan.dask`): the keywords → the library's [`StudyOptions`] (read by serde,
//! [`args::options`]) → its `Request`, `Question` and draws ([`StudyOptions::call`]) → one
//! [`Study`] → its [`Answer`] as Python values. The refusals, the words and the numbers are the
//! library's, the same as the CLI's.

use ea_sweep::front::{Returned, merge_chunks};
use ea_sweep::montecarlo::{Draws, McStats, Silent};
use ea_sweep::options::StudyOptions;
use ea_sweep::study::{Answer, Content, Study};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args;
use crate::{Failure, detached, interruptible, json_to_py, lib_error, warn_all};

/// The answer as Python values ([`Answer::returned`]: with draws, the bands' report; else the
/// primary table's columns or the dict of sections), its warnings emitted as `EaplanWarning`s.
pub fn answer<'py>(py: Python<'py>, a: Answer) -> PyResult<Bound<'py, PyAny>> {
    warn_all(py, &a.warnings)?;
    Ok(match a.returned() {
        Returned::Value(v) => json_to_py(py, &v)?,
        Returned::Columns(t) => crate::columns::dict(py, t)?.into_any(),
        Returned::Sections { sections, warnings } => {
            let d = PyDict::new(py);
            for (key, content) in sections {
                match content {
                    Content::Table(t) => d.set_item(key, crate::columns::dict(py, t)?)?,
                    Content::Value(v) => d.set_item(key, json_to_py(py, &v)?)?,
                }
            }
            d.set_item("warnings", warnings)?;
            d.into_any()
        }
    })
}

/// `study` (`"lifetime"`, `"sweep"` or `"optimize"`) asked with the keywords `kw` and answered
/// in Python: the GIL released, a Monte Carlo run interruptible by Ctrl-C.
#[pyfunction]
pub fn study<'py>(
    py: Python<'py>,
    study: &str,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let o: StudyOptions = args::options(py, study, kw)?;
    let c = o.call(study).map_err(lib_error)?;
    let (request, question) = (c.request, c.question);
    let a = match c.draws {
        // The wheel returns the tables and the warnings, not the inputs: not built.
        None => detached(py, || {
            Ok(Study::new(request.resolve()?, question, None)?
                .without_inputs()
                .run(&Silent)?)
        })?,
        Some(d) => interruptible(py, |p| {
            Ok(Study::new(request.resolve()?, question, Some(d))?
                .without_inputs()
                .run(p)?)
        })?,
    };
    answer(py, a)
}

// ---------------------------------------------------------------------------------------------
// Monte Carlo chunks (eaplan.dask)

/// What `montecarlo_stats` / `montecarlo_warnings` run: a study, or a fleet's draws.
enum Run {
    Study(Box<Study>),
    Fleet(Box<ea_fleet::FleetSpec>),
}

fn run_of(
    py: Python<'_>,
    study: &str,
    kw: Option<&Bound<'_, PyDict>>,
    o: &StudyOptions,
    d: Draws,
) -> PyResult<Run> {
    match detached(py, || Ok(o.chunk(study, d)?))? {
        Some(s) => Ok(Run::Study(Box::new(s))),
        None => {
            let config = kw.and_then(|d| d.get_item("config").ok().flatten());
            Ok(Run::Fleet(Box::new(crate::fleet::spec(config.as_ref())?)))
        }
    }
}

/// The serialised statistics (JSON text) of the draws of `study` in `kw`.
#[pyfunction]
pub fn montecarlo_stats(
    py: Python<'_>,
    study: &str,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let o: StudyOptions = args::options(py, "montecarlo_stats", kw)?;
    let d = o.chunk_draws().map_err(lib_error)?;
    let run = run_of(py, study, kw, &o, d)?;
    let stats = interruptible(py, |p| match &run {
        Run::Study(s) => Ok(s.stats(&s.nominal()?, &d, p)?),
        Run::Fleet(spec) => {
            ea_fleet::montecarlo::simulate_draws(spec, &d, p).map_err(crate::fleet::failure)
        }
    })?;
    serde_json::to_string(&stats).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The warnings of the merged run `stats` of `study` with the keywords `kw`.
#[pyfunction]
pub fn montecarlo_warnings(
    py: Python<'_>,
    study: &str,
    stats: &str,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<String>> {
    let o: StudyOptions = args::options(py, "montecarlo_warnings", kw)?;
    let stats = McStats::from_json("stats", stats).map_err(lib_error)?;
    let d = Draws::new(stats.draws.max(1), 0);
    match run_of(py, study, kw, &o, d)? {
        Run::Fleet(_) => Ok(Vec::new()),
        Run::Study(s) => detached(py, || Ok(s.banded(s.nominal()?, d, stats).warnings)),
    }
}

/// The serialised statistics `parts`, merged.
#[pyfunction]
pub fn montecarlo_merge(py: Python<'_>, parts: Vec<String>) -> PyResult<String> {
    detached(py, || {
        serde_json::to_string(&merge_chunks(&parts)?).map_err(Failure::internal)
    })
}

/// The report (bands, probabilities) of serialised statistics.
#[pyfunction]
pub fn montecarlo_report<'py>(py: Python<'py>, stats: &str) -> PyResult<Bound<'py, PyAny>> {
    let stats = McStats::from_json("stats", stats).map_err(lib_error)?;
    json_to_py(py, &stats.report_value())
}

//! The fleet report (`eaplan fleet report`): the same page as the CLI's, from `ea_report`.

use pyo3::prelude::*;

use crate::args;
use crate::fleet::{error, failure};
use crate::interruptible;

/// Writes the fleet report of the fleet file `fleet` to `out` (`eaplan fleet report --fleet
/// FLEET --out OUT [--compare COMPARE] [--draws N --seed S]`): one self-contained HTML page,
/// byte for byte the CLI's, written atomically (a failed run leaves no file). Returns the
/// page's headline, the CLI's first line. Warnings go to Python's `warnings`; Ctrl-C stops a
/// run with draws. `exact=True`: both plans flown by the exact engine (`--exact`; see
/// `fleet_simulate`).
#[pyfunction]
#[pyo3(signature = (fleet, out, *, compare=None, draws=None, seed=None, exact=false))]
pub fn fleet_report(
    py: Python<'_>,
    fleet: &Bound<'_, PyAny>,
    out: &Bound<'_, PyAny>,
    compare: Option<&Bound<'_, PyAny>>,
    draws: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    exact: bool,
) -> PyResult<String> {
    let a = args::path("fleet", fleet)?;
    let out = args::path("out", out)?;
    let b = args::given(compare)
        .map(|c| args::path("compare", c))
        .transpose()?;
    let d = args::draws(draws, seed)?;
    let read = |path: &std::path::Path| {
        let mut f = ea_report::FleetFile::read(path).map_err(error)?;
        f.spec.engine = ea_fleet::Engine::exact_if(exact);
        Ok::<_, PyErr>(f)
    };
    let fa = read(&a)?;
    let fb = b.as_deref().map(read).transpose()?;
    let report = interruptible(py, |p| {
        ea_report::run(fa, fb, d.as_ref(), p).map_err(failure)
    })?;
    crate::warn_all(py, &report.warnings())?;
    ea_report::write_report(&out, &report.html()).map_err(error)?;
    Ok(report.headline())
}

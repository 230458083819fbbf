//! The fleet report (`eaplan.fleet_report`, the CLI's `eaplan fleet report`): the same page as
//! the CLI's, from `ea_report`.

use ea_fleet::options::FleetSimulateOptions;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args;
use crate::fleet::{error, failure};
use crate::interruptible;

/// `eaplan.fleet_report`: the report of `fleet` (beside `compare`) written to `out`, its
/// headline returned; the keywords `kw` are `draws` and `seed`.
#[pyfunction]
pub fn fleet_report(
    py: Python<'_>,
    fleet: &Bound<'_, PyAny>,
    out: &Bound<'_, PyAny>,
    compare: Option<&Bound<'_, PyAny>>,
    exact: &Bound<'_, PyAny>,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let exact = args::flag("exact", exact)?;
    let a = args::path("fleet", fleet)?;
    let out = args::path("out", out)?;
    let b = args::given(compare)
        .map(|c| args::path("compare", c))
        .transpose()?;
    let o: FleetSimulateOptions = args::options(py, "fleet_report", kw)?;
    let d = o.draws().map_err(error)?;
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

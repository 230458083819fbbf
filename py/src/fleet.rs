//! The fleet planner (`eaplan.fleet_simulate | fleet_update | fleet_optimize | fleet_compare`,
//! the CLI's `eaplan fleet …`): a fleet file, dict or the built-in example and the keywords
//! (read by serde into `ea_fleet::options`) → one library call (`ea_fleet::answer`) → its
//! answer rendered by [`answer`], the same for all.

use ea_fleet::answer::{FleetAnswer, Section};
use ea_fleet::options::{FleetOptimizeOptions, FleetSimulateOptions, FleetUpdateOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{self, given};
use crate::{Failure, interruptible, json_to_py};

/// The Python exception of a fleet error: the class from its kind, the message unchanged.
pub fn error(e: ea_fleet::Error) -> PyErr {
    failure(e).into_err()
}

/// A fleet error while the GIL is released.
pub fn failure(e: ea_fleet::Error) -> Failure {
    Failure(e.kind(), e.to_string())
}

/// A fleet spec from `None` (the built-in example of `eaplan fleet init`), a dict with the fleet
/// file's schema, or the path of a fleet TOML file.
pub fn spec(config: Option<&Bound<'_, PyAny>>) -> PyResult<ea_fleet::FleetSpec> {
    match given(config) {
        None => ea_fleet::FleetSpec::from_toml(ea_fleet::EXAMPLE_TOML, "fleet init").map_err(error),
        Some(c) if c.is_instance_of::<PyDict>() => {
            ea_fleet::FleetSpec::from_value(args::dict_value("config", c)?, "config").map_err(error)
        }
        Some(c) => {
            let path = args::path("config", c)?;
            ea_fleet::FleetSpec::from_file(&path).map_err(error)
        }
    }
}

/// [`spec`] flown by the exact engine when `exact` (`exact=True`, the CLI's `--exact`), else by
/// the default jumps ([`ea_fleet::Engine`]: every pack ends for the same reason, each retired
/// pack's life within ±1 flight of the exact engine's).
pub fn spec_for(
    config: Option<&Bound<'_, PyAny>>,
    exact: &Bound<'_, PyAny>,
) -> PyResult<ea_fleet::FleetSpec> {
    let exact = args::flag("exact", exact)?;
    let mut s = spec(config)?;
    s.engine = ea_fleet::Engine::exact_if(exact);
    Ok(s)
}

/// A fleet answer ([`ea_fleet::answer::FleetAnswer`]) as Python's dict, the one rendering of
/// every fleet function: its warnings to Python's `warnings` first, then each section in order
/// (a row table as numpy columns, a figures map with NaN for none, any other value as JSON
/// has it, `None` for `null`; `warnings` the list).
fn answer<'py>(py: Python<'py>, a: FleetAnswer) -> PyResult<Bound<'py, PyDict>> {
    crate::warn_all(py, &a.warnings)?;
    let d = PyDict::new(py);
    for (k, s) in a.sections {
        match s {
            Section::Value(v) => d.set_item(k, json_to_py(py, &v)?)?,
            Section::Rows(t) => d.set_item(k, crate::columns::dict(py, t)?)?,
            Section::Warnings => d.set_item(k, &a.warnings)?,
            Section::Figures(v) => {
                let f = json_to_py(py, &v)?.cast_into::<PyDict>()?;
                let none: Vec<_> = f.iter().filter(|(_, x)| x.is_none()).collect();
                for (name, _) in none {
                    f.set_item(name, f64::NAN)?;
                }
                d.set_item(k, f)?;
            }
        }
    }
    Ok(d)
}

/// `eaplan.fleet_simulate`: the fleet `config` with the keywords `kw` (`draws`, `seed`).
#[pyfunction]
pub fn fleet_simulate<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    exact: &Bound<'py, PyAny>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_for(config, exact)?;
    let o: FleetSimulateOptions = args::options(py, "fleet_simulate", kw)?;
    // On a worker thread, so that Ctrl-C stops a long fleet between its blocks of days.
    let a = interruptible(py, |p| o.run(&spec, p).map_err(failure))?;
    answer(py, a)
}

/// `eaplan.fleet_update`: the fleet `fleet` learning from the checks file `checks`.
#[pyfunction]
pub fn fleet_update<'py>(
    py: Python<'py>,
    fleet: &Bound<'py, PyAny>,
    checks: &Bound<'py, PyAny>,
    exact: &Bound<'py, PyAny>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_for(Some(fleet), exact)?;
    let path = args::path("checks", checks)?;
    let o: FleetUpdateOptions = args::options(py, "fleet_update", kw)?;
    let a = interruptible(py, |p| o.run(&spec, &path, p).map_err(failure))?;
    answer(py, a)
}

/// `eaplan.fleet_optimize`: the searches of the fleet `config` the keywords `kw` ask for.
#[pyfunction]
pub fn fleet_optimize<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    exact: &Bound<'py, PyAny>,
    kw: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = spec_for(config, exact)?;
    let o: FleetOptimizeOptions = args::options(py, "fleet_optimize", kw)?;
    let a = interruptible(py, |p| o.run(&spec, p).map_err(failure))?;
    answer(py, a)
}

/// `eaplan.fleet_compare`: the fleets `a` and `b` side by side.
#[pyfunction]
pub fn fleet_compare<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    exact: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let (sa, sb) = (spec_for(Some(a), exact)?, spec_for(Some(b), exact)?);
    let c = py
        .detach(|| ea_fleet::answer::compare(&sa, &sb))
        .map_err(error)?;
    answer(py, c)
}

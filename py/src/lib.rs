//! `eaplan._eaplan`: the native half of the `eaplan` Python package.
//!
//! The public functions, their typed signatures and their documentation are plain Python
//! (`py/python/eaplan/__init__.py`); each passes its arguments, the keywords as one dict, to a
//! function here. This layer only converts, releases the GIL and maps errors, like the CLI: it
//! reads the keywords by serde into the library's option structs (`args`), runs the library
//! with the GIL released ([`Python::detach`]; a Monte Carlo run on a worker thread that Ctrl-C
//! stops) and converts its answer into Python values (`study::answer`, `fleet`: a `dict` of
//! equal-length numpy arrays named like the CLI's columns, or a dict of its sections). No
//! physics, no defaults, no "applies only to" rule and no error wording live here: parity with
//! the CLI holds by construction (`test_cli_parity.py` guards it).
//!
//! Errors map by the library's [`ErrorKind`], with its message unchanged (the one the CLI
//! prints after `error: `): bad input → `ValueError`, a mission no speed can fly →
//! `InfeasibleMissionError` (a `ValueError`), a bug → `RuntimeError`. Arguments of the wrong
//! Python type raise `TypeError`, numbers outside what their type holds a `ValueError` naming
//! the argument. Library warnings are raised as [`EaplanWarning`], pointing at the caller of
//! the Python function.

mod args;
mod charge;
mod columns;
mod discharge;
mod fade;
mod fleet;
mod report;
mod study;

use ea_model::discharge::presets as cell_presets;
use ea_model::params::{ScenarioSpec, presets as model_presets};
use ea_sweep::ErrorKind;
use ea_sweep::request::Request;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;

create_exception!(
    eaplan,
    InfeasibleMissionError,
    PyValueError,
    "No cruise speed can fly the mission (the CLI's exit code 3); a ValueError."
);

create_exception!(
    eaplan,
    EaplanWarning,
    pyo3::exceptions::PyUserWarning,
    "An answer that hit a cap, a bound, an extrapolation or a validity envelope: the CLI's \
     `warning:` lines, word for word (also in the `warnings` list of a Monte Carlo result)."
);

/// The Python exception of an error of `kind` (the CLI's exit code), its message unchanged.
fn py_error(kind: ErrorKind, message: String) -> PyErr {
    match kind {
        ErrorKind::BadInput => PyValueError::new_err(message),
        ErrorKind::Infeasible => InfeasibleMissionError::new_err(message),
        ErrorKind::Internal => PyRuntimeError::new_err(message),
        ErrorKind::Interrupted => pyo3::exceptions::PyKeyboardInterrupt::new_err(message),
    }
}

/// The Python exception of a library error.
fn lib_error(e: impl Into<ea_sweep::Error>) -> PyErr {
    Failure::from(e).into_err()
}

/// A `ValueError` for a Python argument the library never sees in this form (a tuple of the
/// wrong length, a count that is not a whole number…).
fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// A failure while the GIL is released (its kind and message), a Python exception after.
struct Failure(ErrorKind, String);

impl<E: Into<ea_sweep::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        let e = e.into();
        Failure(e.kind(), e.to_string())
    }
}

impl Failure {
    /// Results that cannot become Python values (a bug).
    fn internal(message: impl ToString) -> Self {
        Failure(ErrorKind::Internal, message.to_string())
    }

    fn into_err(self) -> PyErr {
        py_error(self.0, self.1)
    }
}

/// Runs `f` with the GIL released.
fn detached<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce() -> Result<T, Failure> + Send,
    T: Send,
{
    py.detach(f).map_err(Failure::into_err)
}

/// How often a Monte Carlo run called from Python looks for a pending `KeyboardInterrupt`.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// The stop flag of a Monte Carlo run called from Python, set by the signal watcher of
/// [`interruptible`] and polled by the library before every draw.
struct PyStop(std::sync::atomic::AtomicBool);

impl ea_sweep::montecarlo::Progress for PyStop {
    fn cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// Runs `f` (a Monte Carlo run) with the GIL released on a worker thread while the calling
/// thread runs Python's signal handlers every [`SIGNAL_POLL`] (`Python::check_signals`, as the
/// CLI's Ctrl-C handler sets its flag): a `KeyboardInterrupt` (Ctrl-C on the main thread) sets
/// the stop flag, the run stops before its next draw, and the `KeyboardInterrupt` is raised.
fn interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce(&dyn ea_sweep::montecarlo::Progress) -> Result<T, Failure> + Send,
    T: Send,
{
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = PyStop(AtomicBool::new(false));
    let (result, signal) = py.detach(|| {
        let me = std::thread::current();
        let stop = &stop;
        std::thread::scope(|s| {
            let worker = s.spawn(move || {
                let r = f(stop);
                me.unpark();
                r
            });
            let mut signal: Option<PyErr> = None;
            while !worker.is_finished() {
                std::thread::park_timeout(SIGNAL_POLL);
                if signal.is_none()
                    && !worker.is_finished()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    stop.0.store(true, Ordering::Relaxed);
                    signal = Some(e);
                }
            }
            (worker.join(), signal)
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    match result {
        Ok(r) => r.map_err(Failure::into_err),
        Err(_) => Err(PyRuntimeError::new_err(
            "a Monte Carlo run panicked (a bug)",
        )),
    }
}

/// Emits each warning as an [`EaplanWarning`] pointing at the caller of the public Python
/// function (which called this module: stack level 2).
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    for w in warnings {
        let text = std::ffi::CString::new(w.replace('\0', " "))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        PyErr::warn(py, &py.get_type::<EaplanWarning>(), &text, 2)?;
    }
    Ok(())
}

fn json_to_py<'py, T: Serialize>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, x).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

// ---------------------------------------------------------------------------------------------
// Scenarios (documented in `eaplan/__init__.py`, as every function of this module)

#[pyfunction]
fn presets(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("aircraft", PyList::new(py, model_presets::AIRCRAFT)?)?;
    d.set_item("battery", PyList::new(py, model_presets::BATTERIES)?)?;
    d.set_item("fade", PyList::new(py, model_presets::FADES)?)?;
    d.set_item("cell", PyList::new(py, cell_presets::CELLS)?)?;
    Ok(d)
}

#[pyfunction]
fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    json_to_py(py, &ScenarioSpec::default())
}

#[pyfunction]
fn to_toml(py: Python<'_>, config: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    let request = Request {
        source: args::config_source(config)?,
        ..Request::default()
    };
    let r = detached(py, || Ok(request.resolve()?))?;
    Ok(ea_sweep::config::to_toml(&r.spec))
}

/// The extension module.
#[pymodule]
mod _eaplan {
    #[pymodule_export]
    use super::discharge::{discharge_fit, discharge_simulate};
    #[pymodule_export]
    use super::fleet::{fleet_compare, fleet_optimize, fleet_simulate, fleet_update};
    #[pymodule_export]
    use super::study::{montecarlo_merge, montecarlo_report, montecarlo_stats};
    #[pymodule_export]
    use super::study::{montecarlo_warnings, study};
    #[pymodule_export]
    use super::{EaplanWarning, InfeasibleMissionError, default_config, presets, to_toml};
    #[pymodule_export]
    use super::{charge::charge_fit, fade::fade_fit, report::fleet_report};

    #[pymodule_export]
    const DEFAULT_MAX_CYCLES: u64 = ea_model::lifetime::DEFAULT_MAX_CYCLES;
    #[pymodule_export]
    const DEFAULT_STEPS_PER_HOUR: u32 = ea_model::discharge::DEFAULT_STEPS_PER_HOUR;
    #[pymodule_export]
    #[expect(non_upper_case_globals)]
    const __version__: &str = env!("CARGO_PKG_VERSION");
}

//! Python arguments → the library's values. The keywords of a Python function, one dict, are
//! read by serde into the library's option structs ([`options`]: `pythonize` +
//! `serde_path_to_error`, e.g. into [`ea_sweep::options::StudyOptions`]); every range, default
//! and rule is the library's. A value
//! of the wrong Python type is a `TypeError` naming the argument, what it accepts and the type
//! given; a value out of range the library's `ValueError` naming it (never an `OverflowError`).

use std::path::PathBuf;

use ea_sweep::options::{ConfigArg, Flag};
use ea_sweep::request::ScenarioSource;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use serde::de::DeserializeOwned;

use crate::value_error;

/// `obj`, unless it is absent or `None`.
pub fn given<'a, 'py>(obj: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    obj.filter(|o| !o.is_none())
}

/// The Python type's name of `obj`.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// A dict as the TOML value serde reads (keys and values as Python has them; a TOML value, not
/// JSON, so that a NaN or an infinity reaches the library's range checks instead of becoming
/// a missing key).
pub fn dict_value(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    pythonize::depythonize(obj).map_err(|e| {
        value_error(format!(
            "invalid {name}: {}",
            ea_sweep::words::shorten_message(&e.to_string())
        ))
    })
}

/// A path (str or os.PathLike) named `name`.
pub fn path(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    obj.extract().map_err(|e: PyErr| {
        // A KeyboardInterrupt raised inside `__fspath__` stays one.
        if !e.is_instance_of::<PyTypeError>(obj.py()) {
            return e;
        }
        PyTypeError::new_err(format!(
            "{name} must be a str or an os.PathLike, not {}",
            type_name(obj)
        ))
    })
}

/// Where the scenario comes from: the defaults, a dict with the TOML file's schema (partial as
/// a file may be), or a TOML file (str or PathLike). The library reads and validates it.
pub fn config_source(obj: Option<&Bound<'_, PyAny>>) -> PyResult<ScenarioSource> {
    Ok(value::<ConfigArg>("config", obj)?.map_or(ScenarioSource::Defaults, ConfigArg::source))
}

/// A keyword's value as Python gives it → what serde reads: a tuple `(min, max[, step])` as
/// `{"range": [...]}` (lists and tuples read alike otherwise), an `os.PathLike` as its path, a
/// numpy array or scalar as its Python values (`tolist()`).
fn plain<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    if let Ok(t) = obj.cast::<PyTuple>() {
        let d = PyDict::new(py);
        d.set_item("range", t.to_list())?;
        return Ok(d.into_any());
    }
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyDict>() {
        return Ok(obj.clone());
    }
    if obj.hasattr("__fspath__")? {
        return obj.call_method0("__fspath__");
    }
    if obj.hasattr("tolist")? && obj.hasattr("dtype")? {
        return obj.call_method0("tolist");
    }
    Ok(obj.clone())
}

/// A deserialisation error of the argument(s) in `given` (`name → value` as Python gave them)
/// as Python's exception: a value of the wrong type a `TypeError` naming the argument, what it
/// accepts and the type given; anything else a `ValueError` naming it.
fn de_error(
    func: &str,
    given: &Bound<'_, PyDict>,
    e: serde_path_to_error::Error<pythonize::PythonizeError>,
) -> PyErr {
    use serde_path_to_error::Segment;
    let msg = e.inner().to_string();
    let path = e.path().to_string().replace(".range[", "[");
    if let Some(k) = msg
        .strip_prefix("unknown field `")
        .and_then(|m| m.split('`').next())
    {
        return PyTypeError::new_err(format!("{func}() got an unexpected keyword argument '{k}'"));
    }
    // The value at the path: the argument as given, then its items.
    let mut at: Option<Bound<'_, PyAny>> = None;
    for s in e.path().iter() {
        at = match (s, &at) {
            (Segment::Map { key }, None) => given.get_item(key).ok().flatten(),
            (Segment::Map { key }, Some(o)) => plain(o).and_then(|o| o.get_item(key)).ok(),
            (Segment::Seq { index }, Some(o)) => plain(o).and_then(|o| o.get_item(index)).ok(),
            _ => None,
        };
    }
    let shown = at.as_ref().map_or_else(|| "object".into(), type_name);
    if let Some(rest) = msg.strip_prefix("invalid type: ") {
        let expected = rest.rsplit_once(", expected ").map_or(rest, |(_, x)| x);
        return PyTypeError::new_err(format!("{path} must be {expected}, not {shown}"));
    }
    if msg.starts_with("unsupported type") {
        return PyTypeError::new_err(format!("{path} cannot be a {shown}"));
    }
    value_error(format!(
        "invalid {path}: {}",
        ea_sweep::words::shorten_message(&msg)
    ))
}

/// The keyword arguments `kw` of `func` (name → value, as its Python signature gave them;
/// `None`: not given) read as the library's options `T` ([`de_error`]; a key `T` does not
/// know is Python's `TypeError` for it).
pub fn options<T: DeserializeOwned>(
    py: Python<'_>,
    func: &str,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<T> {
    let (given, plain_kw) = (PyDict::new(py), PyDict::new(py));
    for (k, v) in kw.into_iter().flat_map(|d| d.iter()) {
        if !v.is_none() {
            plain_kw.set_item(&k, plain(&v)?)?;
            given.set_item(k, v)?;
        }
    }
    let mut de = pythonize::Depythonizer::from_object(plain_kw.as_any());
    serde_path_to_error::deserialize(&mut de).map_err(|e| de_error(func, &given, e))
}

/// One argument `name` (`None`: not given) read as the library's `T` ([`de_error`]).
pub fn value<T: DeserializeOwned>(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<T>> {
    let Some(obj) = given(obj) else {
        return Ok(None);
    };
    let d = PyDict::new(obj.py());
    d.set_item(name, obj)?;
    let mut one: std::collections::BTreeMap<String, T> = options(obj.py(), name, Some(&d))?;
    Ok(one.remove(name))
}

/// A bool argument `name` (`exact`), read as every keyword is: a `TypeError` naming it otherwise.
pub fn flag(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(value::<Flag>(name, Some(obj))?.is_some_and(|f| f.0))
}

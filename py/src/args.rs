//! Python arguments → the library's values. Keyword arguments are read by serde into the
//! library's option structs ([`options`]: `pythonize` + `serde_path_to_error`, e.g. into
//! [`ea_sweep::options::StudyOptions`]); every range, default and rule is the library's. A value
//! of the wrong Python type is a `TypeError` naming the argument, what it accepts and the type
//! given; a value out of range the library's `ValueError` naming it (never an `OverflowError`).

use std::path::PathBuf;

use ea_sweep::options::{ConfigArg, StudyOptions};
use ea_sweep::request::ScenarioSource;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};
use serde::de::DeserializeOwned;

use crate::{lib_error, value_error};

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

/// `draws` and `seed` as the library's draws (`None` without draws), checked by the library.
pub fn draws(
    draws: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<ea_sweep::montecarlo::Draws>> {
    let o = StudyOptions {
        draws: value("draws", draws)?,
        seed: value("seed", seed)?,
        ..StudyOptions::default()
    };
    o.draws().map_err(lib_error)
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

/// The keyword arguments `kw` of `func` (those it `takes`; another is Python's `TypeError` for
/// it), the given ones (not `None`), read as the library's options `T` ([`de_error`]).
pub fn options<T: DeserializeOwned>(
    py: Python<'_>,
    func: &str,
    kw: Option<&Bound<'_, PyDict>>,
    takes: &[&str],
) -> PyResult<T> {
    let (given, plain_kw) = (PyDict::new(py), PyDict::new(py));
    for (k, v) in kw.into_iter().flat_map(|d| d.iter()) {
        let name: String = k.extract()?;
        if !takes.contains(&name.as_str()) {
            return Err(PyTypeError::new_err(format!(
                "{func}() got an unexpected keyword argument '{name}'"
            )));
        }
        if !v.is_none() {
            plain_kw.set_item(&name, plain(&v)?)?;
            given.set_item(name, v)?;
        }
    }
    let mut de = pythonize::Depythonizer::from_object(plain_kw.as_any());
    serde_path_to_error::deserialize(&mut de).map_err(|e| de_error(func, &given, e))
}

/// The keyword arguments `kw` (name → value; `None`: not given) of `func`, read as the
/// library's options `T` ([`options`]).
pub fn kwargs<T: DeserializeOwned>(
    py: Python<'_>,
    func: &str,
    kw: &[(&str, Option<&Bound<'_, PyAny>>)],
) -> PyResult<T> {
    let d = PyDict::new(py);
    for (k, v) in kw {
        d.set_item(k, v)?;
    }
    let takes: Vec<&str> = kw.iter().map(|(k, _)| *k).collect();
    options(py, func, Some(&d), &takes)
}

/// The keyword arguments of `func` given as the variables of their names (any value pyo3
/// converts; `None`: not given), read as the library's options ([`kwargs`]): the values keep
/// Python's types, checked by pyo3 at the call.
macro_rules! keywords {
    ($py:expr, $func:literal, [$($k:ident),+ $(,)?]) => {{
        use pyo3::IntoPyObjectExt;
        let given = [$((stringify!($k), $k.into_bound_py_any($py)?)),+];
        let kw: Vec<_> = given.iter().map(|(k, v)| (*k, Some(v))).collect();
        $crate::args::kwargs($py, $func, &kw)
    }};
}
pub(crate) use keywords;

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
    let mut one: std::collections::BTreeMap<String, T> =
        options(obj.py(), name, Some(&d), &[name])?;
    Ok(one.remove(name))
}

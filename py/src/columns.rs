//! The library's tables ([`ea_sweep::table::Table`], typed columns named like the CLI's) → a
//! `dict` of equal-length numpy arrays: `f64` → float64, unsigned → uint64, signed → int64,
//! `bool` → bool, text → object arrays of `str`; optional numbers → float64 with NaN where there
//! is none (never 0 or an unsigned sentinel: a pack still in service has no retirement day),
//! optional text → object arrays with `None`.

use ea_sweep::table::{Table, Values};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// Text as an object array, one `str` object per run of equal values (rows repeat a few names,
/// scenarios and end reasons, many times).
fn strings<'py>(py: Python<'py>, v: Vec<Option<String>>) -> Bound<'py, PyAny> {
    let mut last: Option<(Option<String>, Py<PyAny>)> = None;
    let objs: Vec<Py<PyAny>> = v
        .into_iter()
        .map(|s| match &last {
            Some((prev, obj)) if *prev == s => obj.clone_ref(py),
            _ => {
                let obj = match &s {
                    Some(t) => PyString::new(py, t).into_any().unbind(),
                    None => py.None(),
                };
                last = Some((s, obj.clone_ref(py)));
                obj
            }
        })
        .collect();
    PyArray1::from_vec(py, objs).into_any()
}

/// One column as a numpy array.
fn array(py: Python<'_>, v: Values) -> Bound<'_, PyAny> {
    match v {
        Values::F64(c) => c.into_pyarray(py).into_any(),
        Values::U64(c) => c.into_pyarray(py).into_any(),
        Values::I64(c) => c.into_pyarray(py).into_any(),
        Values::Bool(c) => c.into_pyarray(py).into_any(),
        Values::OptF64(c) => c
            .into_iter()
            .map(|x| x.unwrap_or(f64::NAN))
            .collect::<Vec<f64>>()
            .into_pyarray(py)
            .into_any(),
        Values::OptU64(c) => c
            .into_iter()
            .map(|x| x.map_or(f64::NAN, |x| x as f64))
            .collect::<Vec<f64>>()
            .into_pyarray(py)
            .into_any(),
        Values::Str(c) => strings(py, c.into_iter().map(Some).collect()),
        Values::OptStr(c) => strings(py, c),
    }
}

/// The `dict` of numpy arrays of `t`, in column order.
pub fn dict(py: Python<'_>, t: Table) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for c in t.into_columns() {
        d.set_item(c.name, array(py, c.values))?;
    }
    Ok(d)
}

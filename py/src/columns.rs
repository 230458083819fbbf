//! The library's tables ([`ea_sweep::table::Table`], typed columns named like the CLI's) → a
//! `dict` of equal-length numpy arrays: `f64` → float64, unsigned → uint64, signed → int64,
//! `bool` → bool, text → object arrays of `str` (one `str` object per distinct text of a
//! categorical column); optional numbers → float64 with NaN where there
//! is none (never 0 or an unsigned sentinel: a pack still in service has no retirement day),
//! optional text → object arrays with `None`.

use ea_sweep::table::{Table, Values};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// Most distinct texts of a column shared as one `str` object each (a column's few battery
/// names, scenarios and end reasons); a text beyond them gets its own object.
const SHARED_TEXTS: usize = 16;

/// Text as an object array (`None` for none), one `str` object per distinct value among the
/// first [`SHARED_TEXTS`] (rows repeat a few names, scenarios and end reasons, many times).
fn strings<'py, 'a>(
    py: Python<'py>,
    v: impl ExactSizeIterator<Item = Option<&'a str>>,
) -> Bound<'py, PyAny> {
    let mut seen: Vec<(Option<&'a str>, Py<PyAny>)> = Vec::new();
    let mut last = 0;
    let mut objs: Vec<Py<PyAny>> = Vec::with_capacity(v.len());
    for s in v {
        let hit = match seen.get(last) {
            Some((p, _)) if *p == s => Some(last),
            _ => seen.iter().position(|(p, _)| *p == s),
        };
        let obj = match hit {
            Some(i) => {
                last = i;
                seen[i].1.clone_ref(py)
            }
            None => {
                let obj = match s {
                    Some(t) => PyString::new(py, t).into_any().unbind(),
                    None => py.None(),
                };
                if seen.len() < SHARED_TEXTS {
                    last = seen.len();
                    seen.push((s, obj.clone_ref(py)));
                }
                obj
            }
        };
        objs.push(obj);
    }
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
        Values::Str(c) => strings(py, c.iter().map(|s| Some(s.as_str()))),
        Values::OptStr(c) => strings(py, c.iter().map(Option::as_deref)),
        Values::Categorical(c) => {
            let levels: Vec<Py<PyAny>> = c
                .levels()
                .iter()
                .map(|l| PyString::new(py, l).into_any().unbind())
                .collect();
            let objs: Vec<Py<PyAny>> = c
                .codes()
                .iter()
                .map(|&i| levels[i as usize].clone_ref(py))
                .collect();
            PyArray1::from_vec(py, objs).into_any()
        }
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

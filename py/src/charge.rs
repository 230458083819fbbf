//! The charge model's parameters fitted to data (`eaplan charge fit`): the library's request
//! ([`ea_sweep::charge_fit::fit`]) reads the files and words the answer; this converts.

use ea_sweep::charge_fit::{ChargeFitRequest, fit};
use ea_sweep::fade_fit::Spelling;
use pyo3::prelude::*;
use serde_json::{Map, Value};

use crate::args::{self, given};
use crate::{detached, json_to_py, value_error, warn_all};

/// Fits the charge resistance `R_ch` to timed CC-CV charges of one cell (`records=` with
/// `cell=`, a cell file of `discharge fit`) or the charge exponent `k` of the fade to the
/// capacity checks of cells charged at different rates (`cells=`), as `eaplan charge fit`.
/// `format="json"`: the CLI's JSON document without its `schema_version` and `command`
/// (`inputs`, `fit`, `results`, `warnings`) as a dict; `format="toml"`: the scenario-file line
/// the CLI prints with `--format toml`. Warnings are also raised as `EaplanWarning`.
#[pyfunction]
#[pyo3(signature = (*, records=None, cell=None, cells=None, full_voltage_v=4.2, one_c_a=None, c_ref=1.0, format="json"))]
#[allow(clippy::too_many_arguments)]
pub fn charge_fit<'py>(
    py: Python<'py>,
    records: Option<&Bound<'py, PyAny>>,
    cell: Option<&Bound<'py, PyAny>>,
    cells: Option<&Bound<'py, PyAny>>,
    full_voltage_v: f64,
    one_c_a: Option<f64>,
    c_ref: f64,
    format: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let file = |name: &str, obj: Option<&Bound<'py, PyAny>>| {
        given(obj).map(|o| args::path(name, o)).transpose()
    };
    let toml = match format {
        "json" => false,
        "toml" => true,
        other => {
            return Err(value_error(format!(
                "invalid format \"{other}\": expected one of json, toml"
            )));
        }
    };
    let req = ChargeFitRequest {
        records: file("records", records)?,
        cell: file("cell", cell)?,
        cells: file("cells", cells)?,
        full_voltage_v,
        one_c_a,
        c_ref,
        spelling: Spelling::Keywords,
    };
    let answer = detached(py, || Ok(fit(&req)?))?;
    warn_all(py, answer.warnings())?;
    if toml {
        return Ok(answer.toml().into_pyobject(py)?.into_any());
    }
    let mut doc = Map::new();
    doc.insert("inputs".into(), answer.json_inputs());
    for (k, v) in answer.json_sections() {
        doc.insert(k.into(), v);
    }
    doc.insert("warnings".into(), Value::from(answer.warnings().to_vec()));
    json_to_py(py, &Value::Object(doc))
}

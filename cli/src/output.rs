//! Rendering of result tables: a readable aligned table, CSV, or JSON.
//!
//! Every command renders its whole output into memory first and writes it only when nothing
//! failed, so an error never leaves partial output on stdout.
//!
//! JSON is an envelope `{ "schema_version", "command", "inputs", "results", … }`. serde_json
//! would silently turn a NaN or infinity into `null`; rows never contain optional fields that
//! serialise as `null`, so any `null` in the output is such a number and is refused as an error.

use serde::Serialize;
use serde_json::{Map, Value};

use crate::error::CliError;

static WARNINGS: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// Records a warning: an answer that hit a cap, a bound, an extrapolation or a validity
/// envelope. Every warning is printed on stderr as `warning: …` when the command ends, and goes
/// into the JSON document's `warnings` list.
pub fn warn(message: impl Into<String>) {
    let m = message.into();
    if let Ok(mut w) = WARNINGS.lock()
        && !w.contains(&m)
    {
        w.push(m);
    }
}

/// The warnings recorded so far.
pub fn warnings() -> Vec<String> {
    WARNINGS.lock().map(|w| w.clone()).unwrap_or_default()
}

/// Version of the JSON output schema. Bump on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Aligned, human-readable table.
    Table,
    /// Comma-separated values with a header.
    Csv,
    /// JSON envelope with schema version and resolved inputs.
    Json,
}

/// Converts to a JSON value, refusing non-finite numbers.
pub fn to_value<T: Serialize>(x: &T, what: &str) -> Result<Value, CliError> {
    let v = serde_json::to_value(x).map_err(|e| CliError::internal(format!("{what}: {e}")))?;
    reject_nulls(&v, what)?;
    Ok(v)
}

fn reject_nulls(v: &Value, path: &str) -> Result<(), CliError> {
    match v {
        Value::Null => Err(CliError::internal(format!(
            "{path} is not a finite number (NaN or infinity): refusing to write it as null"
        ))),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| reject_nulls(x, &format!("{path}[{i}]"))),
        Value::Object(o) => o
            .iter()
            .try_for_each(|(k, x)| reject_nulls(x, &format!("{path}.{k}"))),
        _ => Ok(()),
    }
}

/// A JSON document: envelope fields in order, then the command's sections.
pub fn json_document(
    command: &str,
    inputs: Value,
    sections: Vec<(&str, Value)>,
) -> Result<String, CliError> {
    let mut m = Map::new();
    m.insert("schema_version".into(), Value::from(SCHEMA_VERSION));
    m.insert("command".into(), Value::from(command));
    m.insert("inputs".into(), inputs);
    for (k, v) in sections {
        m.insert(k.into(), v);
    }
    m.insert("warnings".into(), Value::from(warnings()));
    let doc = Value::Object(m);
    reject_nulls(&doc, "output")?;
    let mut s =
        serde_json::to_string_pretty(&doc).map_err(|e| CliError::internal(e.to_string()))?;
    s.push('\n');
    Ok(s)
}

/// CSV of serde rows (header from the field names).
pub fn csv<T: Serialize>(rows: &[T]) -> Result<String, CliError> {
    for (i, r) in rows.iter().enumerate() {
        to_value(r, &format!("row {}", i + 1))?;
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)
            .map_err(|e| CliError::internal(format!("csv: {e}")))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| CliError::internal(format!("csv: {e}")))?;
    String::from_utf8(bytes).map_err(|e| CliError::internal(e.to_string()))
}

/// An aligned text table of serde rows.
pub fn table<T: Serialize>(rows: &[T]) -> Result<String, CliError> {
    let mut header: Vec<String> = Vec::new();
    let mut cells: Vec<Vec<(String, bool)>> = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let Value::Object(o) = to_value(r, &format!("row {}", i + 1))? else {
            return Err(CliError::internal("table rows must be structs"));
        };
        if header.is_empty() {
            header = o.keys().cloned().collect();
        }
        cells.push(o.values().map(cell).collect());
    }
    let mut width: Vec<usize> = header.iter().map(|h| h.len()).collect();
    for row in &cells {
        for (w, (c, _)) in width.iter_mut().zip(row) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut out = String::new();
    let line = |out: &mut String, row: Vec<(String, bool)>| {
        let mut parts = Vec::with_capacity(row.len());
        for ((c, numeric), w) in row.into_iter().zip(&width) {
            parts.push(if numeric {
                format!("{c:>w$}")
            } else {
                format!("{c:<w$}")
            });
        }
        out.push_str(parts.join("  ").trim_end());
        out.push('\n');
    };
    let numeric: Vec<bool> = cells
        .first()
        .map(|r| r.iter().map(|c| c.1).collect())
        .unwrap_or_default();
    line(
        &mut out,
        header
            .iter()
            .enumerate()
            .map(|(i, h)| (h.clone(), numeric.get(i).copied().unwrap_or(false)))
            .collect(),
    );
    line(
        &mut out,
        width.iter().map(|&w| ("-".repeat(w), false)).collect(),
    );
    for row in cells {
        line(&mut out, row);
    }
    Ok(out)
}

/// Formats one number for a human: four significant figures after the point for small values,
/// fewer for large ones.
pub fn human_number(x: f64) -> String {
    let a = x.abs();
    if x == x.trunc() && a < 1e15 {
        format!("{x:.0}")
    } else if a >= 1e6 {
        format!("{x:.4e}")
    } else if a >= 100.0 {
        format!("{x:.2}")
    } else if a >= 1.0 {
        format!("{x:.4}")
    } else {
        format!("{x:.5}")
    }
}

fn cell(v: &Value) -> (String, bool) {
    match v {
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                (i.to_string(), true)
            } else {
                (human_number(n.as_f64().unwrap_or(0.0)), true)
            }
        }
        Value::String(s) => (s.clone(), false),
        Value::Bool(b) => (b.to_string(), false),
        other => (other.to_string(), false),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct R {
        name: &'static str,
        x: f64,
    }

    #[test]
    fn nan_is_refused_not_nulled() {
        let e = json_document("t", Value::Null, vec![]).unwrap_err();
        assert!(e.message.contains("not a finite number"));
        let rows = [R {
            name: "a",
            x: f64::NAN,
        }];
        assert!(csv(&rows).is_err());
        assert!(table(&rows).is_err());
    }

    #[test]
    fn table_aligns() {
        let t = table(&[
            R { name: "a", x: 1.5 },
            R {
                name: "bbb",
                x: 1234.5,
            },
        ])
        .unwrap();
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0], "name        x");
        assert_eq!(lines[2], "a      1.5000");
        assert_eq!(lines[3], "bbb   1234.50");
    }
}

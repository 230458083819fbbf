//! Rendering of result tables: a readable aligned table, CSV, or JSON.
//!
//! Every command renders its whole output into memory first and writes it only when nothing
//! failed, so an error never leaves partial output on stdout.
//!
//! JSON is an envelope `{ "schema_version", "command", "inputs", "results", … }`.
//!
//! # The finite-check at the output boundary
//!
//! Every number leaving the program passes [`to_value`] (tables and CSV rows too). serde_json
//! would silently turn a NaN or infinity into `null`; rows never contain optional fields that
//! serialise as `null`, so any `null` is such a number and is refused: by default as an
//! internal error (exit 1) naming the output column, since validated inputs should never
//! overflow. A command that knows which inputs can overflow passes a blame hook to
//! [`to_value_blaming`], which turns the non-finite column into a bad-input error (exit 2) naming
//! the input instead.
//!
//! # Cell sanitising
//!
//! Text cells come from user files (scenario names). In CSV, a text cell starting with `=`, `+`,
//! `-`, `@`, a tab or a carriage return that is not a number is prefixed with `'`, so that a
//! spreadsheet shows it instead of running it as a formula (CSV injection, OWASP). In tables,
//! control characters and bidirectional-override characters in text cells are escaped (`\n`,
//! `\u{202e}`), so a name cannot split a row or reorder the line. JSON escapes by itself.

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

static NOTES: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// Records a note: information about how the answer was made (e.g. which built-in defaults a
/// partial scenario file used), printed on stderr as `note: …` when the command succeeds.
pub fn note(message: impl Into<String>) {
    if let Ok(mut n) = NOTES.lock() {
        n.push(message.into());
    }
}

/// The notes recorded so far.
pub fn notes() -> Vec<String> {
    NOTES.lock().map(|n| n.clone()).unwrap_or_default()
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

/// Converts to a JSON value, refusing non-finite numbers as an internal error (exit 1) that
/// names the output column `what…`.
pub fn to_value<T: Serialize>(x: &T, what: &str) -> Result<Value, CliError> {
    to_value_blaming(x, what, &|_| None)
}

/// [`to_value`] with an input-blame hook: for a non-finite number at output path `column` (e.g.
/// `results[0].current_a`), `blame(column)` may return the error to report instead, typically a
/// [`CliError::usage`] naming the input that overflowed; `None` keeps the internal error.
///
/// Call it on the rows before rendering them with [`table`] or [`csv`] (which check again with
/// no hook) so the blame applies to every format.
pub fn to_value_blaming<T: Serialize>(
    x: &T,
    what: &str,
    blame: &dyn Fn(&str) -> Option<CliError>,
) -> Result<Value, CliError> {
    let v = serde_json::to_value(x).map_err(|e| CliError::internal(format!("{what}: {e}")))?;
    reject_nulls(&v, what, ("", &[]), blame)?;
    Ok(v)
}

/// `x` as JSON, `null` only at the keys `allowed` (a value that is none); any other `null` (a
/// NaN) is an internal error naming its place.
pub fn to_value_allowing<T: Serialize>(
    x: &T,
    what: &str,
    allowed: &[&str],
) -> Result<Value, CliError> {
    let v = serde_json::to_value(x).map_err(|e| CliError::internal(format!("{what}: {e}")))?;
    reject_nulls(&v, what, ("", allowed), &|_| None)?;
    Ok(v)
}

/// Refuses a `null` in `v` (at `path`) unless its key (`at.0`) is one of `at.1`.
///
/// The walk formats no path: only a refused `null`'s place is written out (a fleet's JSON has
/// millions of nodes, and a path string per node cost a tenth of `fleet simulate --format
/// json`).
fn reject_nulls(
    v: &Value,
    path: &str,
    (key, allowed): (&str, &[&str]),
    blame: &dyn Fn(&str) -> Option<CliError>,
) -> Result<(), CliError> {
    let mut at = Vec::new();
    if !find_null(v, key, allowed, &mut at) {
        return Ok(());
    }
    let mut path = path.to_owned();
    for step in at.iter().rev() {
        match step {
            Step::Index(i) => path.push_str(&format!("[{i}]")),
            Step::Key(k) => {
                path.push('.');
                path.push_str(k);
            }
        }
    }
    Err(blame(&path).unwrap_or_else(|| {
        CliError::internal(format!(
            "internal error: output column {path} is not a finite number (NaN or \
             infinity), refusing to write it as null; please report this bug with the \
             command line"
        ))
    }))
}

/// One step of the path to a node of a JSON value.
enum Step<'a> {
    Index(usize),
    Key(&'a str),
}

/// Whether `v` (under key `key`) holds a `null` whose key is not in `allowed`; if so `at` holds
/// the path to the first such, innermost step first.
fn find_null<'a>(v: &'a Value, key: &str, allowed: &[&str], at: &mut Vec<Step<'a>>) -> bool {
    let found = match v {
        Value::Null => return !allowed.contains(&key),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find(|(_, x)| find_null(x, key, allowed, at))
            .map(|(i, _)| Step::Index(i)),
        Value::Object(o) => o
            .iter()
            .find(|(k, x)| find_null(x, k, allowed, at))
            .map(|(k, _)| Step::Key(k.as_str())),
        _ => None,
    };
    found.map(|s| at.push(s)).is_some()
}

/// A JSON document: envelope fields in order, then the command's sections.
pub fn json_document(
    command: &str,
    inputs: Value,
    sections: Vec<(&str, Value)>,
) -> Result<String, CliError> {
    json_document_allowing(command, inputs, sections, &[])
}

/// A library's document ([`ea_fleet::document::Document`]) as [`json_document`] writes one,
/// `null` only at its [`none_allowed`](ea_fleet::document::Document::none_allowed) keys.
pub fn document(d: ea_fleet::document::Document) -> Result<String, CliError> {
    json_document_allowing(d.command, d.inputs, d.sections, d.none_allowed)
}

/// [`json_document`], `null` only at the keys `allowed` (a value that is none); any other
/// `null` (a NaN) is an internal error naming its place.
fn json_document_allowing(
    command: &str,
    inputs: Value,
    sections: Vec<(&str, Value)>,
    allowed: &[&str],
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
    reject_nulls(&doc, "output", ("", allowed), &|_| None)?;
    let mut s =
        serde_json::to_string_pretty(&doc).map_err(|e| CliError::internal(e.to_string()))?;
    s.push('\n');
    Ok(s)
}

/// CSV of serde rows (header from the field names; text cells neutralised, see the module doc).
pub fn csv<T: Serialize>(rows: &[T]) -> Result<String, CliError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for (i, r) in rows.iter().enumerate() {
        let Value::Object(o) = to_value(r, &format!("row {}", i + 1))? else {
            return Err(CliError::internal("csv rows must be structs"));
        };
        if i == 0 {
            w.write_record(o.keys())
                .map_err(|e| CliError::internal(format!("csv: {e}")))?;
        }
        let cells: Vec<String> = o.values().map(csv_cell).collect();
        w.write_record(&cells)
            .map_err(|e| CliError::internal(format!("csv: {e}")))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| CliError::internal(format!("csv: {e}")))?;
    String::from_utf8(bytes).map_err(|e| CliError::internal(e.to_string()))
}

/// One CSV cell: numbers as serde writes them (shortest round-trip), text neutralised against
/// formula injection.
fn csv_cell(v: &Value) -> String {
    match v {
        Value::String(s) => neutralise_formula(s),
        Value::Number(n) => n.to_string(),
        other => other.to_string(),
    }
}

/// `'` before a text that a spreadsheet would run as a formula: one starting with `=`, `+`,
/// `-`, `@`, a tab or a carriage return, unless it is a plain number such as `-5`.
pub fn neutralise_formula(s: &str) -> String {
    let risky = s.starts_with(['=', '+', '-', '@', '\t', '\r']);
    let number = s
        .bytes()
        .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b))
        && s.parse::<f64>().is_ok();
    if risky && !number {
        format!("'{s}")
    } else {
        s.to_string()
    }
}

/// A table cell's text with control and bidirectional-override characters escaped.
pub fn escape_control(s: &str) -> String {
    let bidi = |c: char| matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}');
    if !s.chars().any(|c| c.is_control() || bidi(c)) {
        return s.to_string();
    }
    s.chars()
        .flat_map(|c| {
            let esc = c.is_control() || bidi(c);
            let mut v: Vec<char> = Vec::new();
            if esc {
                v.extend(c.escape_default());
            } else {
                v.push(c);
            }
            v
        })
        .collect()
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
        for ((c, numeric), &w) in row.into_iter().zip(&width) {
            // padded by hand: `format!("{c:w$}")` panics for widths above u16::MAX
            let pad = " ".repeat(w.saturating_sub(c.chars().count()));
            parts.push(if numeric {
                format!("{pad}{c}")
            } else {
                format!("{c}{pad}")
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

pub use ea_sweep::words::human_number;

fn cell(v: &Value) -> (String, bool) {
    match v {
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                (i.to_string(), true)
            } else {
                (human_number(n.as_f64().unwrap_or(0.0)), true)
            }
        }
        Value::String(s) => (escape_control(s), false),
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

    #[derive(Serialize)]
    struct Mixed {
        name: String,
        a: f64,
        b: f64,
        c: f64,
        n: u64,
        i: i64,
        ok: bool,
    }

    fn mixed(name: &str) -> Mixed {
        Mixed {
            name: name.into(),
            a: 80.0,
            b: 1e-7,
            c: 0.1 + 0.2,
            n: 18_446_744_073_709_551_615,
            i: -3,
            ok: true,
        }
    }

    /// The CSV of plain rows is byte-identical to the csv crate's own serialisation.
    #[test]
    fn csv_numbers_match_the_csv_crate() {
        let rows = [mixed("sqrt"), mixed("a,b \"c\""), mixed("-5")];
        let mut w = ::csv::Writer::from_writer(Vec::new());
        for r in &rows {
            w.serialize(r).unwrap();
        }
        let want = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(csv(&rows).unwrap(), want);
        assert_eq!(csv::<Mixed>(&[]).unwrap(), "");
    }

    /// F20: formula-leading names are neutralised in CSV, control characters escaped in tables.
    #[test]
    fn f20_cells_are_sanitised() {
        for (name, want) in [
            ("=cmd|' /C calc'!A0", "'=cmd|' /C calc'!A0"),
            ("+1+2", "'+1+2"),
            ("-x", "'-x"),
            ("@SUM(A1)", "'@SUM(A1)"),
            ("\tx", "'\tx"),
            ("\rx", "'\rx"),
            ("-5", "-5"),
            ("+1.5e3", "+1.5e3"),
            ("sqrt-exp", "sqrt-exp"),
            ("-inf", "'-inf"),
        ] {
            assert_eq!(neutralise_formula(name), want, "{name:?}");
        }
        let out = csv(&[mixed("=HYPERLINK(1)")]).unwrap();
        let mut r = ::csv::Reader::from_reader(out.as_bytes());
        let rec = r.records().next().unwrap().unwrap();
        assert_eq!(&rec[0], "'=HYPERLINK(1)");

        let t = table(&[mixed("x\ny"), mixed("a\u{202e}b")]).unwrap();
        assert_eq!(t.lines().count(), 4, "{t}");
        assert!(t.contains("x\\ny") && t.contains("a\\u{202e}b"), "{t}");
    }

    #[test]
    fn blame_hook_names_the_input() {
        let rows = [R {
            name: "a",
            x: f64::INFINITY,
        }];
        let e = to_value(&rows, "results").unwrap_err();
        assert_eq!(e.code, 1);
        assert!(
            e.message
                .starts_with("internal error: output column results[0].x")
        );
        let e = to_value_blaming(&rows, "results", &|col| {
            col.ends_with(".x")
                .then(|| CliError::usage("--capacity 1e308Ah: too large"))
        })
        .unwrap_err();
        assert_eq!(
            (e.code, e.message.as_str()),
            (2, "--capacity 1e308Ah: too large")
        );
        let e = to_value_blaming(&rows, "results", &|_| None).unwrap_err();
        assert_eq!(e.code, 1);
    }

    #[test]
    fn a_null_is_refused_at_its_place_and_allowed_only_at_its_keys() {
        let v = serde_json::json!({"a": [{"b": null}, {"b": 1}], "c": {"d": [1, null]}});
        let e = reject_nulls(&v, "output", ("", &["b"]), &|_| None).unwrap_err();
        assert!(
            e.message.contains("output column output.c.d[1] "),
            "{}",
            e.message
        );
        let e = reject_nulls(&v, "output", ("", &["d"]), &|_| None).unwrap_err();
        assert!(
            e.message.contains("output column output.a[0].b "),
            "{}",
            e.message
        );
        assert!(reject_nulls(&v, "output", ("", &["b", "d"]), &|_| None).is_ok());
        let blamed =
            reject_nulls(&v, "x", ("", &["b"]), &|p| Some(CliError::usage(p))).unwrap_err();
        assert_eq!(blamed.message, "x.c.d[1]");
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

    #[test]
    fn table_pads_any_width_without_panicking() {
        // `format!("{c:<w$}")` panics for w > 65535 (audit 2, G3): the table pads by hand.
        let long: &'static str = Box::leak("g".repeat(70_000).into_boxed_str());
        let t = table(&[R { name: long, x: 1.0 }, R { name: "a", x: 2.0 }]).unwrap();
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[2].chars().count(), lines[3].chars().count());
        assert!(lines[3].starts_with("a "));
        assert!(lines[3].ends_with("2"));
    }

    mod props {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            /// Any name survives CSV: read back it is the name, or `'` + the name when a
            /// spreadsheet would run it; a table has exactly one line per row.
            #[test]
            fn any_name_round_trips_and_keeps_its_row(
                names in prop::collection::vec(".{0,12}", 1..5),
            ) {
                let rows: Vec<Mixed> = names.iter().map(|n| mixed(n)).collect();
                let out = csv(&rows).unwrap();
                let mut r = ::csv::Reader::from_reader(out.as_bytes());
                for (rec, name) in r.records().zip(&names) {
                    let got = rec.unwrap()[0].to_string();
                    let risky = name.starts_with(['=', '+', '-', '@', '\t', '\r'])
                        && name.parse::<f64>().is_err();
                    if risky {
                        prop_assert_eq!(got, format!("'{name}"));
                    } else {
                        prop_assert!(!got.starts_with(['=', '@']), "{got:?}");
                    }
                }
                let t = table(&rows).unwrap();
                prop_assert_eq!(t.lines().count(), rows.len() + 2, "{}", t);
            }
        }
    }
}

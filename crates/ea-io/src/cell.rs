//! The cell JSON file (`schema_version` [`ea_model::discharge::CELL_SCHEMA_VERSION`]): what
//! `eaplan discharge fit` writes and `--cell` reads. A file is at most [`crate::MAX_CELL_BYTES`]
//! (16 MiB) and is validated ([`CellSpec::validate`]) on reading; a spec with a non-finite number
//! is never written (JSON has no NaN: it would come out as `null` and not read back).

use std::io::Read;
use std::path::Path;

use ea_model::discharge::CellSpec;

use crate::{Capped, Error as DischargeError, input_err, is_cap_error};

/// Reads the cell file at `path` (see [`read_cell_spec`]): a regular file of at most
/// [`crate::MAX_CELL_BYTES`].
///
/// # Errors
/// The file cannot be opened, is not a regular file or too large, or is not a valid cell file.
pub fn load_cell_file(path: &Path) -> Result<CellSpec, DischargeError> {
    let f = crate::open_regular(path, "cell file", crate::MAX_CELL_BYTES)?;
    read_cell_spec(std::io::BufReader::new(f), &path.display().to_string())
}

/// Reads a cell JSON file, checking its `schema_version` before anything else.
///
/// # Errors
/// More than [`crate::MAX_CELL_BYTES`], not JSON, no or a newer `schema_version`, unknown or
/// missing fields, invalid values — naming `source` (and the line for syntax errors).
pub fn read_cell_spec<R: Read>(reader: R, source: &str) -> Result<CellSpec, DischargeError> {
    let mut text = String::new();
    Capped::new(reader, crate::MAX_CELL_BYTES)
        .read_to_string(&mut text)
        .map_err(|e| {
            let m = if is_cap_error(&e) {
                format!(
                    "larger than the limit of {} MiB for a cell file",
                    crate::MAX_CELL_BYTES / (1024 * 1024)
                )
            } else {
                format!("cannot read: {e}")
            };
            input_err(source, None, None, m)
        })?;
    let json_err = |e: serde_json::Error| {
        let line = (e.line() > 0).then_some(e.line() as u64);
        input_err(
            source,
            line,
            None,
            format!(
                "not a valid cell file: {}",
                crate::clip_long(&e.to_string())
            ),
        )
    };
    let value: serde_json::Value = serde_json::from_str(&text).map_err(json_err)?;
    let version = value
        .get("schema_version")
        .ok_or_else(|| {
            input_err(
                source,
                None,
                Some("schema_version"),
                "missing: a cell file starts with \"schema_version\"".into(),
            )
        })?
        .as_u64()
        .ok_or_else(|| {
            input_err(
                source,
                None,
                Some("schema_version"),
                "must be a positive integer".into(),
            )
        })?;
    CellSpec::check_schema_version(version)
        .map_err(|e| input_err(source, None, Some("schema_version"), e.to_string()))?;
    let spec: CellSpec = serde_json::from_str(&text).map_err(json_err)?;
    spec.validate()
        .map_err(|e| input_err(source, None, None, e.to_string()))?;
    Ok(spec)
}

/// The first `null` in `v` (a NaN or infinity serialised), as a dotted path.
fn find_null(v: &serde_json::Value, path: &str) -> Option<String> {
    match v {
        serde_json::Value::Null => Some(path.to_string()),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(k, x)| find_null(x, &format!("{path}[{k}]"))),
        serde_json::Value::Object(o) => o.iter().find_map(|(k, x)| {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            find_null(x, &p)
        }),
        _ => None,
    }
}

/// The cell file text (pretty JSON, newline-terminated).
///
/// # Errors
/// [`DischargeError::NotFinite`] naming the first field that is NaN or infinite (JSON would
/// write it as `null`, which no reader accepts).
pub fn write_cell_spec(spec: &CellSpec) -> Result<String, DischargeError> {
    let value = serde_json::to_value(spec)
        .map_err(|e| DischargeError::Fit(format!("cannot write the cell file: {e}")))?;
    if let Some(field) = find_null(&value, "") {
        return Err(DischargeError::NotFinite {
            what: "cell file",
            field,
            value: "NaN or infinity".into(),
        });
    }
    let mut s = serde_json::to_string_pretty(spec)
        .map_err(|e| DischargeError::Fit(format!("cannot write the cell file: {e}")))?;
    s.push('\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ea_model::discharge::presets;

    #[test]
    fn non_finite_numbers_are_not_written() {
        let mut s = presets::electrify_1300();
        s.capacity_mah = f64::NAN;
        let e = write_cell_spec(&s).unwrap_err().to_string();
        assert!(
            e.contains("capacity_mah") && e.contains("not a finite number"),
            "{e}"
        );
        let mut s = presets::electrify_1300();
        s.warnings.push("w".into());
        s.fit = Some(ea_model::discharge::FitReport {
            n_fitted: true,
            collapse_rms_v: vec![],
            fit_rms: f64::INFINITY,
            fit_max_abs: 0.0,
        });
        let e = write_cell_spec(&s).unwrap_err().to_string();
        assert!(e.contains("fit.fit_rms"), "{e}");
        assert!(write_cell_spec(&presets::electrify_1300()).is_ok());
    }

    #[test]
    fn oversized_stream_is_refused() {
        let big = vec![b' '; (crate::MAX_CELL_BYTES + 10) as usize];
        let e = read_cell_spec(big.as_slice(), "s").unwrap_err().to_string();
        assert!(e.contains("larger than the limit of 16 MiB"), "{e}");
    }
}

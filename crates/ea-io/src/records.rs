//! Discharge records (CSV): time, current and voltage samples of any discharge — constant
//! current, constant power, or logged missions with changing power — separated by a record id.
//!
//! One row per sample. Column names are mappable ([`RecordColumns`]; defaults `time_s`,
//! `current_a`, `voltage_v`, `record`); the record column is optional (one record when absent).
//! The current may be of either sign (discharge negative or positive): its magnitude is used.
//! Rows of a record are in time order. The discharged charge of each sample is the trapezoidal
//! integral of `|I|` from the record's first sample.
//!
//! ## Accepted values (each refused with `file:line: column NAME:` and the value)
//!
//! | column | accepted |
//! |---|---|
//! | time | finite, non-decreasing within a record, s |
//! | current | `|I| ≤ 10 000` A ([`crate::curves::CURRENT_MAX_A`]) |
//! | voltage | `[0.1, 100]` V ([`crate::curves::VOLTAGE_RANGE_V`]) |
//!
//! A file with no sample drawing current (`|I| ≥` [`MIN_DISCHARGE_A`]) is refused: it has no
//! discharge. Files are capped at [`crate::MAX_CURVES_BYTES`] and [`crate::MAX_CURVE_ROWS`] rows.

use std::io::Read;
use std::path::Path;

use crate::curves::{CURRENT_MAX_A, VOLTAGE_RANGE_V};
use crate::{Error, clip, input_err};

/// Smallest current magnitude counted as discharging, A (below it a sample is a rest).
pub const MIN_DISCHARGE_A: f64 = 1e-3;

/// Which columns hold what (names compared case-insensitively).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordColumns {
    /// Time, s.
    pub time: String,
    /// Current, A (either sign).
    pub current: String,
    /// Voltage, V.
    pub voltage: String,
    /// Record (discharge, mission) id; optional in the file.
    pub record: String,
}

impl Default for RecordColumns {
    fn default() -> Self {
        Self {
            time: "time_s".into(),
            current: "current_a".into(),
            voltage: "voltage_v".into(),
            record: "record".into(),
        }
    }
}

/// One sample of a record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordSample {
    /// Time since the record's first sample, s.
    pub time_s: f64,
    /// Current magnitude, A.
    pub current_a: f64,
    /// Voltage, V.
    pub voltage_v: f64,
    /// Charge discharged since the record's first sample, mAh.
    pub discharged_mah: f64,
}

/// One discharge record.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The record id (empty when the file has no record column).
    pub id: String,
    /// Its samples in time order.
    pub samples: Vec<RecordSample>,
}

/// Reads the records file at `path` (see [`read_records`]).
///
/// # Errors
/// See [`crate::open_regular`] and [`read_records`].
pub fn load_records_file(path: &Path, cols: &RecordColumns) -> Result<Vec<Record>, Error> {
    let f = crate::open_regular(path, "records file", crate::MAX_CURVES_BYTES)?;
    read_records(f, &path.display().to_string(), cols)
}

/// Parses discharge records.
///
/// # Errors
/// Not CSV, a missing column (naming what was found), a value out of range or not a number,
/// time going backwards within a record, too many rows, or no discharge at all.
pub fn read_records<R: Read>(
    reader: R,
    source: &str,
    cols: &RecordColumns,
) -> Result<Vec<Record>, Error> {
    let mut rdr = crate::csv_reader(reader, crate::MAX_CURVES_BYTES);
    let csv_err =
        |e: csv::Error| crate::csv_error(source, "a records file", crate::MAX_CURVES_BYTES, &e);
    let headers = crate::csv_headers(&mut rdr, csv_err)?;
    let found = || clip(&headers.join(", "));
    let find = |name: &str| headers.iter().position(|h| *h == name.to_ascii_lowercase());
    let need = |name: &str, what: &str| {
        find(name).ok_or_else(|| {
            input_err(
                source,
                None,
                None,
                format!(
                    "missing {what} column {:?} (map it with --{what}-col); found {}",
                    clip(name),
                    found()
                ),
            )
        })
    };
    let t_col = need(&cols.time, "time")?;
    let i_col = need(&cols.current, "current")?;
    let v_col = need(&cols.voltage, "voltage")?;
    let r_col = find(&cols.record);
    let mut out: Vec<Record> = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    let mut t0 = 0.0;
    let mut rows = 0usize;
    for rec in rdr.records() {
        let rec = rec.map_err(csv_err)?;
        rows += 1;
        if rows > crate::MAX_CURVE_ROWS {
            return Err(input_err(
                source,
                None,
                None,
                format!("more than {} data rows", crate::MAX_CURVE_ROWS),
            ));
        }
        let line = rec.position().map(|p| p.line());
        let get = |k: usize, name: &str| -> Result<f64, Error> {
            let s = rec.get(k).unwrap_or("");
            let v: f64 = s.parse().map_err(|_| {
                input_err(
                    source,
                    line,
                    Some(name),
                    format!("{:?} is not a number", clip(s)),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(input_err(
                    source,
                    line,
                    Some(name),
                    format!("{v} is not finite"),
                ))
            }
        };
        let t = get(t_col, &cols.time)?;
        let i = get(i_col, &cols.current)?.abs();
        let v = get(v_col, &cols.voltage)?;
        if i > CURRENT_MAX_A {
            return Err(input_err(
                source,
                line,
                Some(&cols.current),
                format!("|{i}| A is above the limit of {CURRENT_MAX_A} A"),
            ));
        }
        if !(VOLTAGE_RANGE_V[0]..=VOLTAGE_RANGE_V[1]).contains(&v) {
            return Err(input_err(
                source,
                line,
                Some(&cols.voltage),
                format!(
                    "{v} V is outside [{}, {}] V",
                    VOLTAGE_RANGE_V[0], VOLTAGE_RANGE_V[1]
                ),
            ));
        }
        let id = r_col.and_then(|k| rec.get(k)).unwrap_or("").to_string();
        if out.last().is_none_or(|r| r.id != id) {
            if out.iter().any(|r| r.id == id) {
                return Err(input_err(
                    source,
                    line,
                    Some(&cols.record),
                    format!(
                        "record {:?} continues after another record: keep each record's rows together",
                        clip(&id)
                    ),
                ));
            }
            out.push(Record {
                id,
                samples: Vec::new(),
            });
            last = None;
            t0 = t;
        }
        let d = match last {
            Some((tp, ip)) => {
                if t < tp {
                    return Err(input_err(
                        source,
                        line,
                        Some(&cols.time),
                        format!("time {t} s goes back from {tp} s within a record"),
                    ));
                }
                let prev = out
                    .last()
                    .and_then(|r| r.samples.last())
                    .map_or(0.0, |s| s.discharged_mah);
                prev + 0.5 * (i + ip) * (t - tp) / 3.6
            }
            None => 0.0,
        };
        last = Some((t, i));
        if let Some(r) = out.last_mut() {
            r.samples.push(RecordSample {
                time_s: t - t0,
                current_a: i,
                voltage_v: v,
                discharged_mah: d,
            });
        }
    }
    if !out
        .iter()
        .any(|r| r.samples.iter().any(|s| s.current_a >= MIN_DISCHARGE_A))
    {
        return Err(input_err(
            source,
            None,
            None,
            format!("no discharge: no sample draws {MIN_DISCHARGE_A} A or more"),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_the_charge_per_record_and_takes_either_sign() {
        let text = "record,time_s,current_a,voltage_v\na,0,-3.6,4.0\na,10,-3.6,3.9\nb,5,2,4.1\nb,6,2,4.0\n";
        let r = read_records(text.as_bytes(), "t.csv", &RecordColumns::default()).unwrap();
        assert_eq!(r.len(), 2);
        assert!((r[0].samples[1].discharged_mah - 10.0).abs() < 1e-12);
        assert_eq!(r[1].samples[0].time_s, 0.0);
        assert!((r[1].samples[1].discharged_mah - 2.0 / 3.6).abs() < 1e-12);
    }

    #[test]
    fn bad_records_name_line_and_column() {
        let cols = RecordColumns::default();
        for (text, needle) in [
            ("time_s,current_a\n0,1\n", "missing voltage column"),
            (
                "time_s,current_a,voltage_v\n0,1,x\n",
                "t.csv:2: column voltage_v",
            ),
            ("time_s,current_a,voltage_v\n1,1,4\n0,1,4\n", "goes back"),
            ("time_s,current_a,voltage_v\n0,0,4\n1,0,4\n", "no discharge"),
            ("time_s,current_a,voltage_v\n0,NaN,4\n", "not finite"),
            (
                "record,time_s,current_a,voltage_v\na,0,1,4\nb,0,1,4\na,1,1,4\n",
                "continues",
            ),
        ] {
            let e = read_records(text.as_bytes(), "t.csv", &cols)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        }
    }
}

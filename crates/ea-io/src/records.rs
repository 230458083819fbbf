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
//!
//! ## A discharge falls
//!
//! At a steady current the voltage of a discharging cell falls as charge is drawn. Within a
//! *steady stretch* of a record — consecutive samples whose current stays within
//! [`STEADY_CURRENT_FRACTION`] of the stretch's first current, at least [`MIN_DISCHARGE_A`] —
//! and from [`SETTLE_S`] after the stretch begins (the relaxation after a current change, and
//! heating, raise the voltage for a while: up to 0.06 V in the VAH01 traces), the voltage may
//! not rise above its running minimum by more than [`RISE_TOLERANCE_V`]. A larger rise is
//! refused naming the record, the line and the rise: a reversed time or a swapped column is not
//! a discharge. (A rise where the current falls — a step down from take-off power to cruise —
//! is physical and starts a new stretch.)

use std::io::Read;
use std::path::Path;

use ea_model::error::number;

use crate::curves::{CURRENT_MAX_A, VOLTAGE_RANGE_V};
use crate::{Error, clip, input_err};

/// Smallest current magnitude counted as discharging, A (below it a sample is a rest).
pub const MIN_DISCHARGE_A: f64 = 1e-3;
/// Largest relative change of the current within a steady stretch (module docs).
pub const STEADY_CURRENT_FRACTION: f64 = 0.1;
/// Time after the start of a steady stretch before its voltage must fall, s.
pub const SETTLE_S: f64 = 30.0;
/// Largest rise of the voltage above its running minimum within a steady stretch, V.
pub const RISE_TOLERANCE_V: f64 = 0.1;

/// Which columns hold what (names compared case-insensitively).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordColumns {
    /// Time, s.
    pub time: String,
    /// Current, A (either sign).
    pub current: String,
    /// Voltage, V.
    pub voltage: String,
    /// Record (discharge, mission) id column: `None` uses a column named `record` when the
    /// file has one (one record when it has not); a name given is required.
    pub record: Option<String>,
}

impl Default for RecordColumns {
    fn default() -> Self {
        Self {
            time: "time_s".into(),
            current: "current_a".into(),
            voltage: "voltage_v".into(),
            record: None,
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
/// Not CSV, a missing column (naming what was found; the record column only when it was named),
/// a value out of range or not a number, time going backwards within a record, a record that
/// continues after another, a voltage that rises at a steady current (module docs), too many
/// rows, or no discharge at all.
pub fn read_records<R: Read>(
    reader: R,
    source: &str,
    cols: &RecordColumns,
) -> Result<Vec<Record>, Error> {
    let mut rdr = crate::csv_reader(reader, crate::MAX_CURVES_BYTES);
    let csv_err =
        |e: csv::Error| crate::csv_error(source, "a records file", crate::MAX_CURVES_BYTES, &e);
    let headers = crate::csv_headers(&mut rdr, csv_err)?;
    let at = Columns::find(&headers, cols, source)?;
    let mut records = Records::new(cols, source);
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
        let (t, i, v) = at.sample(&rec, cols, source, line)?;
        let id = at.record.and_then(|k| rec.get(k)).unwrap_or("");
        records.push(id, (t, i, v), line)?;
    }
    records.finish()
}

/// Where the columns of [`RecordColumns`] are in the file.
struct Columns {
    time: usize,
    current: usize,
    voltage: usize,
    record: Option<usize>,
}

impl Columns {
    fn find(headers: &[String], cols: &RecordColumns, source: &str) -> Result<Self, Error> {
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
                        clip(&headers.join(", "))
                    ),
                )
            })
        };
        Ok(Self {
            time: need(&cols.time, "time")?,
            current: need(&cols.current, "current")?,
            voltage: need(&cols.voltage, "voltage")?,
            record: match &cols.record {
                Some(name) => Some(need(name, "record")?),
                None => find("record"),
            },
        })
    }

    /// `(time s, |current| A, voltage V)` of one row, checked (module docs).
    fn sample(
        &self,
        rec: &csv::StringRecord,
        cols: &RecordColumns,
        source: &str,
        line: Option<u64>,
    ) -> Result<(f64, f64, f64), Error> {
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
        let t = get(self.time, &cols.time)?;
        let i = get(self.current, &cols.current)?.abs();
        let v = get(self.voltage, &cols.voltage)?;
        if i > CURRENT_MAX_A {
            return Err(input_err(
                source,
                line,
                Some(&cols.current),
                format!("|{}| A is above the limit of {CURRENT_MAX_A} A", number(i)),
            ));
        }
        if !(VOLTAGE_RANGE_V[0]..=VOLTAGE_RANGE_V[1]).contains(&v) {
            return Err(input_err(
                source,
                line,
                Some(&cols.voltage),
                format!(
                    "{} V is outside [{}, {}] V",
                    number(v),
                    VOLTAGE_RANGE_V[0],
                    VOLTAGE_RANGE_V[1]
                ),
            ));
        }
        Ok((t, i, v))
    }
}

/// A steady stretch of a record (module docs): its first current and time, and the lowest
/// voltage since it settled with its time.
#[derive(Clone, Copy)]
struct Stretch {
    i0: f64,
    t0: f64,
    v_min: f64,
    t_min: f64,
}

/// The records of a file as its rows arrive.
struct Records<'a> {
    /// The file's columns and its name, for messages.
    cols: &'a RecordColumns,
    source: &'a str,
    out: Vec<Record>,
    /// The ids seen so far (a record may not continue after another).
    seen: std::collections::HashSet<String>,
    /// Time and current of the record's previous sample.
    last: Option<(f64, f64)>,
    /// Time of the record's first sample.
    t0: f64,
    stretch: Option<Stretch>,
}

impl<'a> Records<'a> {
    fn new(cols: &'a RecordColumns, source: &'a str) -> Self {
        Self {
            cols,
            source,
            out: Vec::new(),
            seen: Default::default(),
            last: None,
            t0: 0.0,
            stretch: None,
        }
    }

    /// Adds the sample of `line` to the record `id`: a new record when the id changes (refused
    /// when that id had rows before), the discharged charge integrated (trapezoids of `|I|`),
    /// time and the steady voltage checked.
    fn push(
        &mut self,
        id: &str,
        (t, i, v): (f64, f64, f64),
        line: Option<u64>,
    ) -> Result<(), Error> {
        let (cols, source) = (self.cols, self.source);
        let record_col = cols.record.as_deref().unwrap_or("record");
        if self.out.last().is_none_or(|r| r.id != id) {
            if !self.seen.insert(id.to_string()) {
                return Err(input_err(
                    source,
                    line,
                    Some(record_col),
                    format!(
                        "record {:?} continues after another record: keep each record's rows together",
                        clip(id)
                    ),
                ));
            }
            self.out.push(Record {
                id: id.to_string(),
                samples: Vec::new(),
            });
            self.last = None;
            self.stretch = None;
            self.t0 = t;
        }
        let d = match self.last {
            Some((tp, ip)) => {
                if t < tp {
                    return Err(input_err(
                        source,
                        line,
                        Some(&cols.time),
                        format!(
                            "time {} s goes back from {} s within a record",
                            number(t),
                            number(tp)
                        ),
                    ));
                }
                let prev = self
                    .out
                    .last()
                    .and_then(|r| r.samples.last())
                    .map_or(0.0, |s| s.discharged_mah);
                prev + 0.5 * (i + ip) * (t - tp) / 3.6
            }
            None => 0.0,
        };
        self.last = Some((t, i));
        let sample = RecordSample {
            time_s: t - self.t0,
            current_a: i,
            voltage_v: v,
            discharged_mah: d,
        };
        self.check_falls(id, &sample, line)?;
        if let Some(r) = self.out.last_mut() {
            r.samples.push(sample);
        }
        Ok(())
    }

    /// Refuses a `sample` whose voltage rises within a steady stretch (module docs).
    fn check_falls(
        &mut self,
        id: &str,
        sample: &RecordSample,
        line: Option<u64>,
    ) -> Result<(), Error> {
        let (t, i, v) = (sample.time_s, sample.current_a, sample.voltage_v);
        if i < MIN_DISCHARGE_A {
            self.stretch = None;
            return Ok(());
        }
        let mut s = match self.stretch {
            Some(s) if (i - s.i0).abs() <= STEADY_CURRENT_FRACTION * s.i0 => s,
            _ => Stretch {
                i0: i,
                t0: t,
                v_min: f64::INFINITY,
                t_min: t,
            },
        };
        if t - s.t0 >= SETTLE_S {
            if v - s.v_min > RISE_TOLERANCE_V {
                let what = if id.is_empty() {
                    String::new()
                } else {
                    format!("record {:?}: ", clip(id))
                };
                return Err(input_err(
                    self.source,
                    line,
                    Some(&self.cols.voltage),
                    format!(
                        "{what}the voltage rises by {:.3} V (from {:.3} V at {:.0} s to {:.3} V at {:.0} s) at a steady {:.3} A, more than the {RISE_TOLERANCE_V} V accepted (relaxation, heating): a discharge's voltage falls as charge is drawn (reversed time or swapped column?)",
                        v - s.v_min,
                        s.v_min,
                        s.t_min,
                        v,
                        t,
                        s.i0
                    ),
                ));
            }
            if v < s.v_min {
                s.v_min = v;
                s.t_min = t;
            }
        }
        self.stretch = Some(s);
        Ok(())
    }

    fn finish(self) -> Result<Vec<Record>, Error> {
        let source = self.source;
        if !self
            .out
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
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record at a steady `i` A, one sample every 10 s for 300 s, voltage `v(k)`.
    fn steady(i: f64, v: impl Fn(usize) -> f64) -> String {
        let mut s = String::from("time_s,current_a,voltage_v\n");
        for k in 0..=30 {
            s.push_str(&format!("{},{i},{}\n", 10 * k, v(k)));
        }
        s
    }

    #[test]
    fn a_voltage_that_rises_at_a_steady_current_is_refused() {
        let cols = RecordColumns::default();
        let read = |t: String| read_records(t.as_bytes(), "r.csv", &cols);
        // falling, and rising within the first 30 s (relaxation) or by less than 0.1 V: accepted
        assert!(read(steady(2.0, |k| 4.0 - 0.01 * k as f64)).is_ok());
        assert!(
            read(steady(2.0, |k| if k < 3 {
                3.8 + 0.05 * k as f64
            } else {
                4.0 - 0.001 * k as f64
            }))
            .is_ok()
        );
        assert!(read(steady(2.0, |k| 3.9 + 0.003 * k as f64)).is_ok());
        // rising beyond 0.1 V after the relaxation: refused at the line of the rise
        let e = read(steady(2.0, |k| 3.0 + 0.01 * k as f64))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("r.csv:15: column voltage_v: the voltage rises by 0.100 V (from 3.030 V at 30 s to 3.130 V at 130 s) at a steady 2.000 A"),
            "{e}"
        );
        // a step down in current (take-off to cruise) starts a new stretch: its rise is physical
        let mut t = String::from("record,time_s,current_a,voltage_v\n");
        for k in 0..=20 {
            let (i, v) = if k < 10 {
                (10.0, 3.6 - 0.001 * k as f64)
            } else {
                (3.0, 3.9 - 0.001 * k as f64)
            };
            t.push_str(&format!("m1,{},{i},{v}\n", 10 * k));
        }
        assert!(read(t.clone()).is_ok());
        // named by record
        let e = read(t.replace("m1,150,3,3.885", "m1,150,3,4.2"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("column voltage_v: record \"m1\": the voltage rises"),
            "{e}"
        );
    }

    #[test]
    fn a_named_record_column_must_exist_the_default_may_not() {
        let text = "id,time_s,current_a,voltage_v\na,0,1,4\na,1,1,4\n";
        let r = read_records(text.as_bytes(), "t.csv", &RecordColumns::default()).unwrap();
        assert_eq!((r.len(), r[0].id.as_str()), (1, ""));
        let cols = RecordColumns {
            record: Some("nosuch".into()),
            ..RecordColumns::default()
        };
        let e = read_records(text.as_bytes(), "t.csv", &cols)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "t.csv: missing record column \"nosuch\" (map it with --record-col); found id, time_s, current_a, voltage_v"
        );
        let cols = RecordColumns {
            record: Some("ID".into()),
            ..RecordColumns::default()
        };
        let r = read_records(text.as_bytes(), "t.csv", &cols).unwrap();
        assert_eq!(r[0].id, "a");
    }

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
            (
                "time_s,current_a,voltage_v\n0,1,1e308\n",
                "column voltage_v: 1e308 V is outside [0.1, 100] V",
            ),
            (
                "time_s,current_a,voltage_v\n0,1e300,4\n",
                "column current_a: |1e300| A is above",
            ),
        ] {
            let e = read_records(text.as_bytes(), "t.csv", &cols)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        }
    }
}

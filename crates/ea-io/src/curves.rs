//! Long-form constant-current discharge data (CSV).
//!
//! One row per sample with a current column (`set_current_a`, preferred, or `current_a`), a
//! discharged-capacity column (`discharged_mah` or `discharged_ah`) and `voltage_v`; other columns
//! are ignored, `#` starts a comment line.
//!
//! ## Accepted values (each refused with `file:line: column NAME:` and the value)
//!
//! | column | accepted |
//! |---|---|
//! | current | `(0, 10 000]` A ([`CURRENT_MAX_A`]) |
//! | discharged capacity | `[0, 10⁷]` mAh ([`CAPACITY_MAX_MAH`]), non-decreasing within a curve |
//! | voltage | `[0.1, 100]` V ([`VOLTAGE_RANGE_V`]): one cell, or a small series module |
//!
//! A discharge only falls: a curve whose voltage rises above its running minimum by more than
//! [`RISE_TOLERANCE_V`] or [`RISE_TOLERANCE_FRACTION`] of its first voltage (whichever is larger,
//! well above measurement noise) is refused, naming the curve, the line and the rise — a swapped
//! or reversed column is not a discharge. Files are capped at [`crate::MAX_CURVES_BYTES`] and
//! [`crate::MAX_CURVE_ROWS`] data rows.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use ea_model::error::number;

use crate::{Error as DischargeError, clip, input_err};

/// Largest current accepted in a curves file, A.
pub const CURRENT_MAX_A: f64 = 1e4;
/// Largest discharged capacity accepted in a curves file, mAh (10 000 Ah).
pub const CAPACITY_MAX_MAH: f64 = 1e7;
/// Accepted voltages in a curves file, V.
pub const VOLTAGE_RANGE_V: [f64; 2] = [0.1, 100.0];
/// Smallest voltage rise within a curve that is refused, V.
pub const RISE_TOLERANCE_V: f64 = 0.05;
/// Smallest voltage rise within a curve that is refused, as a fraction of its first voltage.
pub const RISE_TOLERANCE_FRACTION: f64 = 0.01;

/// Reads the curves file at `path` (see [`read_cc_curves`]): a regular file of at most
/// [`crate::MAX_CURVES_BYTES`].
///
/// # Errors
/// See [`crate::open_regular`] and [`read_cc_curves`].
pub fn load_cc_curves_file(path: &Path) -> Result<CcData, DischargeError> {
    let f = crate::open_regular(path, "curves file", crate::MAX_CURVES_BYTES)?;
    read_cc_curves(std::io::BufReader::new(f), &path.display().to_string())
}

/// One constant-current discharge.
#[derive(Debug, Clone, PartialEq)]
pub struct CcCurve {
    /// The constant current, A (the set current when the file has one, else the mean measured).
    pub current_a: f64,
    /// Discharged capacity of the samples, mAh, non-decreasing.
    pub d_mah: Vec<f64>,
    /// Voltage of the samples, V.
    pub voltage_v: Vec<f64>,
    /// Line of the first sample in the file.
    pub first_line: u64,
}

impl CcCurve {
    /// Discharged capacity at the end of the curve, mAh.
    pub fn end_mah(&self) -> f64 {
        self.d_mah[self.d_mah.len() - 1]
    }
    /// Linear interpolation of the voltage at `d_mah`, `None` outside the curve's data.
    pub fn voltage_at(&self, d_mah: f64) -> Option<f64> {
        let x = &self.d_mah;
        if !(d_mah >= x[0] && d_mah <= x[x.len() - 1]) {
            return None;
        }
        let k = x.partition_point(|&v| v <= d_mah);
        if k == 0 {
            return Some(self.voltage_v[0]);
        }
        if k >= x.len() {
            return Some(self.voltage_v[x.len() - 1]);
        }
        let (x0, x1) = (x[k - 1], x[k]);
        let (y0, y1) = (self.voltage_v[k - 1], self.voltage_v[k]);
        if x1 == x0 {
            return Some(y1);
        }
        Some(y0 + (y1 - y0) * (d_mah - x0) / (x1 - x0))
    }
}

/// Constant-current curves read from one file, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct CcData {
    /// Name of the input, for messages.
    pub source: String,
    /// The curves.
    pub curves: Vec<CcCurve>,
}

/// Reads long-form constant-current data: one row per sample, with a current column
/// (`set_current_a`, preferred, or `current_a`), a discharged-capacity column (`discharged_mah` or
/// `discharged_ah`) and `voltage_v`. Header names are case-insensitive; other columns are ignored;
/// lines starting with `#` are comments. Consecutive rows with the same current form one curve
/// (with only a measured `current_a`, rows within 1 % of the curve's first current).
///
/// # Errors
/// Missing columns, empty or non-numeric cells, NaN or infinite values, currents, capacities or
/// voltages out of range, a discharged capacity that decreases within a curve, a curve whose rows
/// are not contiguous, a curve with fewer than two samples, a curve whose voltage rises, no data
/// at all, more than [`crate::MAX_CURVE_ROWS`] rows or [`crate::MAX_CURVES_BYTES`] bytes — each
/// naming `source`, the line and the column. Echoed values are cut to [`crate::ECHO_CHARS`].
pub fn read_cc_curves<R: Read>(reader: R, source: &str) -> Result<CcData, DischargeError> {
    let mut rdr = crate::csv_reader(reader, crate::MAX_CURVES_BYTES);
    let csv_err =
        |e: csv::Error| crate::csv_error(source, "a curves file", crate::MAX_CURVES_BYTES, &e);
    let headers = crate::csv_headers(&mut rdr, csv_err)?;
    let cols = Columns::find(&headers, source)?;
    let mut curves = Curves::new(cols.exact_key());
    let mut record = csv::StringRecord::new();
    let mut rows = 0usize;
    while rdr.read_record(&mut record).map_err(csv_err)? {
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(|c| c.is_empty()) {
            continue;
        }
        rows += 1;
        if rows > crate::MAX_CURVE_ROWS {
            return Err(input_err(
                source,
                Some(line),
                None,
                format!(
                    "more than {} data rows: the limit of a curves file",
                    crate::MAX_CURVE_ROWS
                ),
            ));
        }
        let sample = cols.sample(&record, headers.len(), source, line)?;
        curves.push(sample, &cols, source, line)?;
    }
    curves.finish(source)
}

/// The columns of a curves file: current, discharged capacity (and its scale to mAh), voltage.
struct Columns {
    current: (usize, &'static str),
    discharged: (usize, &'static str),
    voltage: (usize, &'static str),
    /// 1000 for `discharged_ah`, 1 for `discharged_mah`.
    d_scale: f64,
}

impl Columns {
    /// Finds the columns in the (lower-cased) header, refusing a missing header, a repeated
    /// column name or a missing column (naming what was found).
    fn find(headers: &[String], source: &str) -> Result<Self, DischargeError> {
        if headers.iter().all(|h| h.is_empty()) {
            return Err(input_err(source, None, None, "no header row".into()));
        }
        let mut seen = HashMap::new();
        for (k, h) in headers.iter().enumerate() {
            if !h.is_empty()
                && let Some(first) = seen.insert(h.as_str(), k)
            {
                return Err(input_err(
                    source,
                    Some(1),
                    Some(h),
                    format!("column appears twice (columns {} and {})", first + 1, k + 1),
                ));
            }
        }
        let find = |names: &[&'static str]| -> Option<(usize, &'static str)> {
            names
                .iter()
                .find_map(|n| headers.iter().position(|h| h == n).map(|k| (k, *n)))
        };
        let missing = |what: String| {
            let found = clip(
                &headers
                    .iter()
                    .map(|h| clip(h))
                    .collect::<Vec<_>>()
                    .join(", "),
            );
            input_err(source, None, None, format!("{what}; found {found}"))
        };
        let current = find(&["set_current_a", "current_a"]).ok_or_else(|| {
            missing("missing current column: expected set_current_a or current_a".into())
        })?;
        let discharged = find(&["discharged_mah", "discharged_ah"]).ok_or_else(|| {
            missing(
                "missing discharged-capacity column: expected discharged_mah or discharged_ah"
                    .into(),
            )
        })?;
        let voltage =
            find(&["voltage_v"]).ok_or_else(|| missing("missing column voltage_v".into()))?;
        let d_scale = if discharged.1 == "discharged_ah" {
            1000.0
        } else {
            1.0
        };
        Ok(Self {
            current,
            discharged,
            voltage,
            d_scale,
        })
    }

    /// Whether the current column is the set current (rows of one curve share it exactly).
    fn exact_key(&self) -> bool {
        self.current.1 == "set_current_a"
    }

    /// The sample `(current A, discharged mAh, voltage V)` of one data row, each value checked
    /// against its accepted range (module docs).
    fn sample(
        &self,
        record: &csv::StringRecord,
        header_len: usize,
        source: &str,
        line: u64,
    ) -> Result<(f64, f64, f64), DischargeError> {
        let cell = |(col, name): (usize, &str)| -> Result<f64, DischargeError> {
            let raw = record.get(col).ok_or_else(|| {
                input_err(
                    source,
                    Some(line),
                    Some(name),
                    format!("row has {} fields, the header {header_len}", record.len()),
                )
            })?;
            crate::parse_number(source, line, name, raw)
        };
        let fail =
            |name: &str, message: String| Err(input_err(source, Some(line), Some(name), message));
        let (i_name, d_name, v_name) = (self.current.1, self.discharged.1, self.voltage.1);
        let i = cell(self.current)?;
        let d = cell(self.discharged)? * self.d_scale;
        let v = cell(self.voltage)?;
        if i <= 0.0 {
            return fail(
                i_name,
                format!(
                    "current {} A must be > 0 (discharge currents are positive)",
                    number(i)
                ),
            );
        }
        if i > CURRENT_MAX_A {
            return fail(
                i_name,
                format!(
                    "current {} A is above the accepted {CURRENT_MAX_A} A",
                    number(i)
                ),
            );
        }
        if d < 0.0 {
            return fail(
                d_name,
                format!(
                    "discharged capacity {} must be >= 0",
                    number(d / self.d_scale)
                ),
            );
        }
        if d > CAPACITY_MAX_MAH {
            return fail(
                d_name,
                format!(
                    "discharged capacity {} is above the accepted {CAPACITY_MAX_MAH} mAh (10 000 Ah)",
                    number(d / self.d_scale)
                ),
            );
        }
        if v <= 0.0 {
            return fail(v_name, format!("voltage {} V must be > 0", number(v)));
        }
        let [v_lo, v_hi] = VOLTAGE_RANGE_V;
        if !(v_lo..=v_hi).contains(&v) {
            return fail(
                v_name,
                format!(
                    "voltage {} V is outside the accepted range [{v_lo}, {v_hi}] V (one cell or a small series module)",
                    number(v)
                ),
            );
        }
        Ok((i, d, v))
    }
}

/// A curve being read: its grouping current, the sum of its measured currents, the curve.
struct Building {
    key: f64,
    sum_i: f64,
    curve: CcCurve,
}

/// The curves of a file as its rows arrive: consecutive rows of one current form a curve.
struct Curves {
    exact_key: bool,
    done: Vec<Building>,
    cur: Option<Building>,
}

impl Curves {
    fn new(exact_key: bool) -> Self {
        Self {
            exact_key,
            done: Vec::new(),
            cur: None,
        }
    }

    /// Whether the current `i` belongs to the curve `b` (the same set current, or a measured
    /// one within 1 % of the curve's first).
    fn same(&self, b: &Building, i: f64) -> bool {
        if self.exact_key {
            b.key == i
        } else {
            (i - b.key).abs() <= 0.01 * b.key
        }
    }

    /// Adds the sample of `line` to its curve: the current one, or a new curve (refused when
    /// its current had a curve before, or when the discharged capacity decreases within one).
    fn push(
        &mut self,
        (i, d, v): (f64, f64, f64),
        cols: &Columns,
        source: &str,
        line: u64,
    ) -> Result<(), DischargeError> {
        let refuse = |col: &str, message: String| input_err(source, Some(line), Some(col), message);
        let continues = self.cur.as_ref().is_some_and(|b| self.same(b, i));
        if !continues {
            if let Some(b) = self.cur.take() {
                self.done.push(b);
            }
            if let Some(prev) = self.done.iter().find(|b| self.same(b, i)) {
                return Err(refuse(
                    cols.current.1,
                    format!(
                        "the {} A curve starts again (it began at line {}); the rows of one curve must be contiguous",
                        number(i),
                        prev.curve.first_line
                    ),
                ));
            }
            self.cur = Some(Building {
                key: i,
                sum_i: 0.0,
                curve: CcCurve {
                    current_a: i,
                    d_mah: Vec::new(),
                    voltage_v: Vec::new(),
                    first_line: line,
                },
            });
        }
        let b = self.cur.as_mut().expect("a curve is being built");
        if let Some(&last) = b.curve.d_mah.last()
            && d < last
        {
            return Err(refuse(
                cols.discharged.1,
                format!(
                    "discharged capacity decreases within the {} A curve: {} after {} (a new curve needs a new current)",
                    number(b.key),
                    number(d / cols.d_scale),
                    number(last / cols.d_scale)
                ),
            ));
        }
        b.sum_i += i;
        b.curve.d_mah.push(d);
        b.curve.voltage_v.push(v);
        Ok(())
    }

    /// The finished curves in file order: each with at least two samples of increasing
    /// discharged capacity and a voltage that falls ([`check_falls`]).
    fn finish(mut self, source: &str) -> Result<CcData, DischargeError> {
        if let Some(b) = self.cur.take() {
            self.done.push(b);
        }
        if self.done.is_empty() {
            return Err(input_err(source, None, None, "no data rows".into()));
        }
        let mut curves = Vec::with_capacity(self.done.len());
        for b in self.done {
            let mut c = b.curve;
            if !self.exact_key {
                c.current_a = b.sum_i / c.d_mah.len() as f64;
            }
            if c.d_mah.len() < 2 || c.end_mah() <= c.d_mah[0] {
                return Err(input_err(
                    source,
                    Some(c.first_line),
                    None,
                    format!(
                        "the {} A curve needs at least two samples with increasing discharged capacity",
                        number(c.current_a)
                    ),
                ));
            }
            check_falls(&c, source)?;
            curves.push(c);
        }
        Ok(CcData {
            source: source.to_string(),
            curves,
        })
    }
}

/// Refuses a curve whose voltage rises above its running minimum by more than the tolerance.
fn check_falls(c: &CcCurve, source: &str) -> Result<(), DischargeError> {
    let tol = RISE_TOLERANCE_V.max(RISE_TOLERANCE_FRACTION * c.voltage_v[0]);
    let mut vmin = f64::INFINITY;
    let mut worst = (0.0, 0usize, 0.0);
    for (k, &v) in c.voltage_v.iter().enumerate() {
        vmin = vmin.min(v);
        if v - vmin > worst.0 {
            worst = (v - vmin, k, vmin);
        }
    }
    let (rise, k, from) = worst;
    if rise > tol {
        return Err(input_err(
            source,
            Some(c.first_line),
            Some("voltage_v"),
            format!(
                "the {} A curve's voltage rises by {rise:.4} V (from {from:.4} V to {:.4} V at {:.1} mAh), more than the {tol:.3} V of noise accepted: a discharge curve only falls (reversed or swapped column?)",
                number(c.current_a),
                c.voltage_v[k],
                c.d_mah[k]
            ),
        ));
    }
    Ok(())
}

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
    let found = || {
        clip(
            &headers
                .iter()
                .map(|h| clip(h))
                .collect::<Vec<_>>()
                .join(", "),
        )
    };
    let (i_col, i_name) = find(&["set_current_a", "current_a"]).ok_or_else(|| {
        input_err(
            source,
            None,
            None,
            format!(
                "missing current column: expected set_current_a or current_a; found {}",
                found()
            ),
        )
    })?;
    let (d_col, d_name) = find(&["discharged_mah", "discharged_ah"]).ok_or_else(|| {
        input_err(
            source,
            None,
            None,
            format!(
                "missing discharged-capacity column: expected discharged_mah or discharged_ah; found {}",
                found()
            ),
        )
    })?;
    let (v_col, v_name) = find(&["voltage_v"]).ok_or_else(|| {
        input_err(
            source,
            None,
            None,
            format!("missing column voltage_v; found {}", found()),
        )
    })?;
    let d_scale = if d_name == "discharged_ah" {
        1000.0
    } else {
        1.0
    };
    let exact_key = i_name == "set_current_a";

    struct Building {
        key: f64,
        sum_i: f64,
        curve: CcCurve,
    }
    let mut done: Vec<Building> = Vec::new();
    let mut cur: Option<Building> = None;
    let mut record = csv::StringRecord::new();
    let mut rows = 0usize;
    loop {
        match rdr.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(csv_err(e)),
        }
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
        let cell = |col: usize, name: &str| -> Result<f64, DischargeError> {
            let raw = record.get(col).ok_or_else(|| {
                input_err(
                    source,
                    Some(line),
                    Some(name),
                    format!(
                        "row has {} fields, the header {}",
                        record.len(),
                        headers.len()
                    ),
                )
            })?;
            crate::parse_number(source, line, name, raw)
        };
        let i = cell(i_col, i_name)?;
        let d = cell(d_col, d_name)? * d_scale;
        let v = cell(v_col, v_name)?;
        if i <= 0.0 {
            return Err(input_err(
                source,
                Some(line),
                Some(i_name),
                format!(
                    "current {} A must be > 0 (discharge currents are positive)",
                    number(i)
                ),
            ));
        }
        if i > CURRENT_MAX_A {
            return Err(input_err(
                source,
                Some(line),
                Some(i_name),
                format!(
                    "current {} A is above the accepted {CURRENT_MAX_A} A",
                    number(i)
                ),
            ));
        }
        if d < 0.0 {
            return Err(input_err(
                source,
                Some(line),
                Some(d_name),
                format!("discharged capacity {} must be >= 0", number(d / d_scale)),
            ));
        }
        if d > CAPACITY_MAX_MAH {
            return Err(input_err(
                source,
                Some(line),
                Some(d_name),
                format!(
                    "discharged capacity {} is above the accepted {CAPACITY_MAX_MAH} mAh (10 000 Ah)",
                    number(d / d_scale)
                ),
            ));
        }
        if v <= 0.0 {
            return Err(input_err(
                source,
                Some(line),
                Some(v_name),
                format!("voltage {} V must be > 0", number(v)),
            ));
        }
        let [v_lo, v_hi] = VOLTAGE_RANGE_V;
        if !(v_lo..=v_hi).contains(&v) {
            return Err(input_err(
                source,
                Some(line),
                Some(v_name),
                format!(
                    "voltage {} V is outside the accepted range [{v_lo}, {v_hi}] V (one cell or a small series module)",
                    number(v)
                ),
            ));
        }
        let same = |b: &Building| {
            if exact_key {
                b.key == i
            } else {
                (i - b.key).abs() <= 0.01 * b.key
            }
        };
        let continues = cur.as_ref().is_some_and(same);
        if !continues {
            if let Some(b) = cur.take() {
                done.push(b);
            }
            if let Some(prev) = done.iter().find(|b| same(b)) {
                return Err(input_err(
                    source,
                    Some(line),
                    Some(i_name),
                    format!(
                        "the {i} A curve starts again (it began at line {}); the rows of one curve must be contiguous",
                        prev.curve.first_line
                    ),
                ));
            }
            cur = Some(Building {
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
        let b = cur.as_mut().expect("a curve is being built");
        if let Some(&last) = b.curve.d_mah.last()
            && d < last
        {
            return Err(input_err(
                source,
                Some(line),
                Some(d_name),
                format!(
                    "discharged capacity decreases within the {} A curve: {} after {} (a new curve needs a new current)",
                    b.key,
                    d / d_scale,
                    last / d_scale
                ),
            ));
        }
        b.sum_i += i;
        b.curve.d_mah.push(d);
        b.curve.voltage_v.push(v);
    }
    if let Some(b) = cur.take() {
        done.push(b);
    }
    if done.is_empty() {
        return Err(input_err(source, None, None, "no data rows".into()));
    }
    let mut curves = Vec::with_capacity(done.len());
    for mut b in done {
        let c = &mut b.curve;
        if !exact_key {
            c.current_a = b.sum_i / c.d_mah.len() as f64;
        }
        if c.d_mah.len() < 2 || c.end_mah() <= c.d_mah[0] {
            return Err(input_err(
                source,
                Some(c.first_line),
                None,
                format!(
                    "the {} A curve needs at least two samples with increasing discharged capacity",
                    c.current_a
                ),
            ));
        }
        check_falls(c, source)?;
        curves.push(b.curve);
    }
    Ok(CcData {
        source: source.to_string(),
        curves,
    })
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
                c.current_a, c.voltage_v[k], c.d_mah[k]
            ),
        ));
    }
    Ok(())
}

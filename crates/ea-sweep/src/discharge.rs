//! Constant-current curve files and the fit of a Traub cell ([`ea_model::discharge`]).
//!
//! * [`read_cc_curves`] reads long-form constant-current discharge data (CSV, one row per sample).
//! * [`fit_cell`] finds the collapse exponent `n` (Eq. 3, least squares with argmin's Brent on
//!   `n ∈ [0, 0.5]` after a coarse scan) — or takes it fixed — and fits `F(D) = iⁿV(D)`: Traub's
//!   rational Eq. 4 (a linearised solve for the start, then Levenberg–Marquardt), rejected when its
//!   denominator has a root in the data range, it is not monotone there or it fits badly, with a
//!   monotone (PCHIP) interpolant of the collapsed data as the fall-back. Every curve is used
//!   wherever it has data, not only up to the shortest one. The per-current collapsed curves are
//!   kept for the rate-aware march.
//! * [`read_cell_spec`] / [`write_cell_spec`] read and write the cell JSON file, refusing a newer
//!   `schema_version` with a clear message.

use std::collections::HashMap;
use std::fmt;
use std::io::Read;

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use ea_model::ModelError;
use ea_model::discharge::{
    CELL_SCHEMA_VERSION, CellSpec, CurrentResidual, CurveSpec, FitReport, RateCurveSpec, Rational,
};

/// Lower end of the search interval for `n`.
pub const N_MIN: f64 = 0.0;
/// Upper end of the search interval for `n`.
pub const N_MAX: f64 = 0.5;
/// Default largest number of knots of a monotone curve.
pub const DEFAULT_MAX_KNOTS: usize = 400;
/// `auto` accepts the rational form only when its RMS deviation from the collapsed data is at
/// most this fraction of the mean of `F`.
pub const AUTO_RATIONAL_MAX_RMS_FRACTION: f64 = 0.003;
/// Points of the uniform D grid on which the collapse and the fit are evaluated.
const GRID: usize = 1000;

/// Errors of reading curve and cell files, and of fitting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DischargeError {
    /// A problem at a place in an input file.
    #[error("{file}{}: {message}", Location(*.line, .column.as_deref()))]
    Input {
        /// Name of the input (file path or `<stdin>`).
        file: String,
        /// Line in the file (1-based), if the problem has one.
        line: Option<u64>,
        /// Column name, if the problem has one.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// The data cannot support the requested fit.
    #[error("{0}")]
    Fit(String),
    /// An invalid model parameter.
    #[error(transparent)]
    Model(#[from] ModelError),
}

struct Location<'a>(Option<u64>, Option<&'a str>);

impl fmt::Display for Location<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(l) = self.0 {
            write!(f, ":{l}")?;
        }
        if let Some(c) = self.1 {
            write!(f, ": column {c}")?;
        }
        Ok(())
    }
}

fn input_err(
    file: &str,
    line: Option<u64>,
    column: Option<&str>,
    message: String,
) -> DischargeError {
    DischargeError::Input {
        file: file.to_string(),
        line,
        column: column.map(str::to_string),
        message,
    }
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
/// are not contiguous, a curve with fewer than two samples, no data at all — each naming `source`,
/// the line and the column.
pub fn read_cc_curves<R: Read>(reader: R, source: &str) -> Result<CcData, DischargeError> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(reader);
    let csv_err = |e: csv::Error| {
        let line = e.position().map(|p| p.line());
        input_err(source, line, None, format!("not valid CSV: {e}"))
    };
    let headers: Vec<String> = rdr
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(|h| h.trim().to_ascii_lowercase())
        .collect();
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
    let found = || headers.join(", ");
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
            if raw.is_empty() {
                return Err(input_err(
                    source,
                    Some(line),
                    Some(name),
                    "empty cell".into(),
                ));
            }
            let v: f64 = raw.parse().map_err(|_| {
                input_err(
                    source,
                    Some(line),
                    Some(name),
                    format!("\"{raw}\" is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(input_err(
                    source,
                    Some(line),
                    Some(name),
                    format!("{raw} is not a finite number"),
                ));
            }
            Ok(v)
        };
        let i = cell(i_col, i_name)?;
        let d = cell(d_col, d_name)? * d_scale;
        let v = cell(v_col, v_name)?;
        if i <= 0.0 {
            return Err(input_err(
                source,
                Some(line),
                Some(i_name),
                format!("current {i} A must be > 0 (discharge currents are positive)"),
            ));
        }
        if d < 0.0 {
            return Err(input_err(
                source,
                Some(line),
                Some(d_name),
                format!("discharged capacity {} must be >= 0", d / d_scale),
            ));
        }
        if v <= 0.0 {
            return Err(input_err(
                source,
                Some(line),
                Some(v_name),
                format!("voltage {v} V must be > 0"),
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
        curves.push(b.curve);
    }
    Ok(CcData {
        source: source.to_string(),
        curves,
    })
}

/// Which form of `F(D)` to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ModelChoice {
    /// The rational form when it is sound and fits well, else the monotone interpolant.
    #[default]
    Auto,
    /// Traub's Eq. 4; an error when it is not sound on the data.
    Rational,
    /// The monotone interpolant of the collapsed data.
    Monotone,
}

impl std::str::FromStr for ModelChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(ModelChoice::Auto),
            "rational" => Ok(ModelChoice::Rational),
            "monotone" => Ok(ModelChoice::Monotone),
            _ => Err(format!(
                "unknown model \"{s}\": expected auto, rational or monotone"
            )),
        }
    }
}

/// Options of [`fit_cell`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Fixed exponent `n`; `None` fits it (needs at least two currents).
    pub n: Option<f64>,
    /// Form of `F(D)`.
    pub model: ModelChoice,
    /// Keep the per-current curves for the rate-aware march (when there are at least two).
    pub rate_aware: bool,
    /// Largest number of knots of a monotone curve (at least 2).
    pub max_knots: usize,
    /// Optional name written into the cell file.
    pub name: Option<String>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            n: None,
            model: ModelChoice::Auto,
            rate_aware: true,
            max_knots: DEFAULT_MAX_KNOTS,
            name: None,
        }
    }
}

/// The voltages of every curve sampled on a common uniform D grid (`None` where a curve has no
/// data): what Eq. 3 and the fit work on.
#[derive(Debug, Clone, PartialEq)]
pub struct CollapseGrid {
    d_mah: Vec<f64>,
    currents: Vec<f64>,
    ln_currents: Vec<f64>,
    voltages: Vec<Vec<Option<f64>>>,
}

impl CollapseGrid {
    /// Samples `curves` on `points` uniform D values over the union of their ranges.
    pub fn new(curves: &[CcCurve], points: usize) -> Self {
        let lo = curves
            .iter()
            .map(|c| c.d_mah[0])
            .fold(f64::INFINITY, f64::min);
        let hi = curves.iter().map(CcCurve::end_mah).fold(0.0, f64::max);
        let points = points.max(2);
        let d_mah: Vec<f64> = (0..points)
            .map(|k| lo + (hi - lo) * k as f64 / (points - 1) as f64)
            .collect();
        let voltages = curves
            .iter()
            .map(|c| d_mah.iter().map(|&d| c.voltage_at(d)).collect())
            .collect();
        Self {
            currents: curves.iter().map(|c| c.current_a).collect(),
            ln_currents: curves.iter().map(|c| c.current_a.ln()).collect(),
            d_mah,
            voltages,
        }
    }

    /// Eq. 3: `Σ_D Σ_j (V_j i_jⁿ − mean)²` over the grid points where at least two curves have
    /// data.
    pub fn collapse_sum(&self, n: f64) -> f64 {
        let scale: Vec<f64> = self.ln_currents.iter().map(|l| (n * l).exp()).collect();
        let mut sum = 0.0;
        for g in 0..self.d_mah.len() {
            let (mut s, mut s2, mut m) = (0.0, 0.0, 0.0);
            for (j, v) in self.voltages.iter().enumerate() {
                if let Some(v) = v[g] {
                    let x = v * scale[j];
                    s += x;
                    s2 += x * x;
                    m += 1.0;
                }
            }
            if m >= 2.0 {
                sum += (s2 - s * s / m).max(0.0);
            }
        }
        sum
    }

    /// The mean collapsed curve `(D, mean_j i_jⁿ V_j(D))` at the grid points with data.
    pub fn mean_collapse(&self, n: f64) -> (Vec<f64>, Vec<f64>) {
        let scale: Vec<f64> = self.ln_currents.iter().map(|l| (n * l).exp()).collect();
        let mut xs = Vec::with_capacity(self.d_mah.len());
        let mut ys = Vec::with_capacity(self.d_mah.len());
        for (g, &d) in self.d_mah.iter().enumerate() {
            let (mut s, mut m) = (0.0, 0.0);
            for (j, v) in self.voltages.iter().enumerate() {
                if let Some(v) = v[g] {
                    s += v * scale[j];
                    m += 1.0;
                }
            }
            if m > 0.0 {
                xs.push(d);
                ys.push(s / m);
            }
        }
        (xs, ys)
    }

    /// RMS of `(mean collapse − i_jⁿV_j)/i_jⁿ` per current, V.
    pub fn collapse_rms_v(&self, n: f64) -> Vec<CurrentResidual> {
        let (xs, mean) = self.mean_collapse(n);
        let mut at = HashMap::new();
        for (k, x) in xs.iter().enumerate() {
            at.insert(x.to_bits(), mean[k]);
        }
        self.currents
            .iter()
            .enumerate()
            .map(|(j, &i)| {
                let s = i.powf(n);
                let (mut e2, mut m) = (0.0, 0.0);
                for (g, d) in self.d_mah.iter().enumerate() {
                    if let (Some(v), Some(f)) = (self.voltages[j][g], at.get(&d.to_bits())) {
                        let r = f / s - v;
                        e2 += r * r;
                        m += 1.0;
                    }
                }
                CurrentResidual {
                    current_a: i,
                    rms_v: if m > 0.0 { (e2 / m).sqrt() } else { 0.0 },
                }
            })
            .collect()
    }
}

struct CollapseCost<'a>(&'a CollapseGrid);

impl CostFunction for CollapseCost<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, n: &f64) -> Result<f64, argmin::core::Error> {
        Ok(self.0.collapse_sum(*n))
    }
}

/// Fits `n` by least squares on the collapse (Eq. 3): a scan of `[N_MIN, N_MAX]` on 51 points,
/// then Brent's method in the bracket of the best point.
///
/// # Errors
/// Fewer than two currents, or no D where two curves overlap.
pub fn fit_n(grid: &CollapseGrid) -> Result<f64, DischargeError> {
    if grid.currents.len() < 2 {
        return Err(DischargeError::Fit(
            "a single constant-current curve cannot determine n: give it with --n VALUE (Traub found n ≈ 0.05)".into(),
        ));
    }
    let overlap = (0..grid.d_mah.len())
        .filter(|&g| grid.voltages.iter().filter(|v| v[g].is_some()).count() >= 2)
        .count();
    if overlap < 3 {
        return Err(DischargeError::Fit(
            "the curves do not overlap in discharged capacity: n cannot be fitted; give it with --n VALUE".into(),
        ));
    }
    const SCAN: usize = 50;
    let at = |k: usize| N_MIN + (N_MAX - N_MIN) * k as f64 / SCAN as f64;
    let best = (0..=SCAN)
        .min_by(|&a, &b| {
            grid.collapse_sum(at(a))
                .total_cmp(&grid.collapse_sum(at(b)))
        })
        .unwrap_or(0);
    let lo = at(best.saturating_sub(1));
    let hi = at((best + 1).min(SCAN));
    let solver = BrentOpt::new(lo, hi).set_tolerance(f64::EPSILON.sqrt(), 1e-9);
    let res = Executor::new(CollapseCost(grid), solver)
        .configure(|s| s.max_iters(200))
        .run()
        .map_err(|e| DischargeError::Fit(format!("the fit of n failed: {e}")))?;
    let n = res.state().best_param.unwrap_or(at(best));
    // Brent can only improve on the scan; keep the scan point otherwise
    Ok(if grid.collapse_sum(n) <= grid.collapse_sum(at(best)) {
        n
    } else {
        at(best)
    })
}

/// Pool-adjacent-violators: the closest (least squares) non-increasing sequence.
pub fn isotonic_non_increasing(y: &[f64]) -> Vec<f64> {
    let mut blocks: Vec<(f64, f64, usize)> = Vec::with_capacity(y.len()); // (sum, weight, count)
    for &v in y {
        blocks.push((v, 1.0, 1));
        while blocks.len() >= 2 {
            let n = blocks.len();
            let (s1, w1, _) = blocks[n - 2];
            let (s2, w2, _) = blocks[n - 1];
            if s2 / w2 > s1 / w1 {
                let (_, _, c2) = blocks.pop().expect("two blocks");
                let last = blocks.last_mut().expect("one block");
                last.0 += s2;
                last.1 += w2;
                last.2 += c2;
            } else {
                break;
            }
        }
    }
    let mut out = Vec::with_capacity(y.len());
    for (s, w, c) in blocks {
        out.extend(std::iter::repeat_n(s / w, c));
    }
    out
}

/// Picks at most `max_knots` of the points, evenly spaced in arc length of the normalised curve
/// (so the knots crowd into the knee), always keeping the first and the last.
fn thin_by_arc_length(x: &[f64], y: &[f64], max_knots: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    if n <= max_knots.max(2) {
        return (x.to_vec(), y.to_vec());
    }
    let sx = (x[n - 1] - x[0]).max(f64::MIN_POSITIVE);
    let (ymin, ymax) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let sy = if ymax > ymin { ymax - ymin } else { 1.0 };
    let mut s = vec![0.0; n];
    for k in 1..n {
        s[k] = s[k - 1] + ((x[k] - x[k - 1]) / sx).hypot((y[k] - y[k - 1]) / sy);
    }
    let total = s[n - 1];
    let mut kx = vec![x[0]];
    let mut ky = vec![y[0]];
    let mut next = 1;
    for k in 1..n - 1 {
        if s[k] >= total * next as f64 / (max_knots - 1) as f64 {
            kx.push(x[k]);
            ky.push(y[k]);
            while s[k] >= total * next as f64 / (max_knots - 1) as f64 {
                next += 1;
            }
        }
    }
    kx.push(x[n - 1]);
    ky.push(y[n - 1]);
    (kx, ky)
}

/// Monotone knots through `(x, y)`: duplicates of `x` merged, PAVA, thinned.
fn monotone_knots(x: &[f64], y: &[f64], max_knots: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let mut ux: Vec<f64> = Vec::with_capacity(x.len());
    let mut uy: Vec<f64> = Vec::with_capacity(x.len());
    for (&a, &b) in x.iter().zip(y) {
        if ux.last() == Some(&a) {
            continue;
        }
        ux.push(a);
        uy.push(b);
    }
    let iso = isotonic_non_increasing(&uy);
    let adjust = iso
        .iter()
        .zip(&uy)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let (kx, ky) = thin_by_arc_length(&ux, &iso, max_knots);
    (kx, ky, adjust)
}

/// Linear least squares `min ‖A p − b‖` by Householder QR; `None` when `A` is rank deficient.
fn least_squares(mut a: Vec<[f64; 6]>, mut b: Vec<f64>) -> Option<[f64; 6]> {
    let m = a.len();
    if m < 6 {
        return None;
    }
    let mut diag = [0.0; 6];
    let norm0 = (0..6)
        .map(|c| a.iter().map(|r| r[c] * r[c]).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    for c in 0..6 {
        let norm = a[c..].iter().map(|r| r[c] * r[c]).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= 1e-13 * norm0 {
            return None;
        }
        let alpha = if a[c][c] > 0.0 { -norm } else { norm };
        // v = x - alpha e1, stored in place
        a[c][c] -= alpha;
        let vnorm2: f64 = a[c..].iter().map(|r| r[c] * r[c]).sum();
        for k in c + 1..6 {
            let dot: f64 = a[c..].iter().map(|r| r[c] * r[k]).sum();
            let f = 2.0 * dot / vnorm2;
            for r in a[c..].iter_mut() {
                r[k] -= f * r[c];
            }
        }
        let dot: f64 = a[c..].iter().zip(&b[c..]).map(|(r, y)| r[c] * y).sum();
        let f = 2.0 * dot / vnorm2;
        for (r, y) in a[c..].iter().zip(b[c..].iter_mut()) {
            *y -= f * r[c];
        }
        diag[c] = alpha;
    }
    let mut p = [0.0; 6];
    for c in (0..6).rev() {
        let mut s = b[c];
        for k in c + 1..6 {
            s -= a[c][k] * p[k];
        }
        p[c] = s / diag[c];
    }
    p.iter().all(|v| v.is_finite()).then_some(p)
}

/// Solves the 6×6 system `M x = r` by Gaussian elimination with partial pivoting.
fn solve6(mut m: [[f64; 6]; 6], mut r: [f64; 6]) -> Option<[f64; 6]> {
    for c in 0..6 {
        let p = (c..6).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[p][c].is_nan() || m[p][c] == 0.0 {
            return None;
        }
        m.swap(c, p);
        r.swap(c, p);
        let pivot = m[c];
        for i in c + 1..6 {
            let f = m[i][c] / pivot[c];
            for (x, &y) in m[i][c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * y;
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = [0.0; 6];
    for c in (0..6).rev() {
        let mut s = r[c];
        for k in c + 1..6 {
            s -= m[c][k] * x[k];
        }
        x[c] = s / m[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Scaled rational `(A + C x + E x²)/(1 + B x + Dd x² + Fx x³)` with `x = D/S`, parameters in the
/// order `A, C, E, B, Dd, Fx`.
fn scaled_eval(p: &[f64; 6], x: f64) -> (f64, f64) {
    let num = p[0] + x * (p[1] + x * p[2]);
    let den = 1.0 + x * (p[3] + x * (p[4] + x * p[5]));
    (num, den)
}

fn sse(p: &[f64; 6], xs: &[f64], ys: &[f64]) -> f64 {
    xs.iter()
        .zip(ys)
        .map(|(&x, &y)| {
            let (n, d) = scaled_eval(p, x);
            let r = n / d - y;
            r * r
        })
        .sum()
}

/// Levenberg–Marquardt on the scaled rational from the start `p`.
fn levenberg_marquardt(mut p: [f64; 6], xs: &[f64], ys: &[f64]) -> [f64; 6] {
    let mut cost = sse(&p, xs, ys);
    if !cost.is_finite() {
        return p;
    }
    let mut lambda = 1e-3;
    for _ in 0..500 {
        let mut jtj = [[0.0; 6]; 6];
        let mut jtr = [0.0; 6];
        for (&x, &y) in xs.iter().zip(ys) {
            let (n, d) = scaled_eval(&p, x);
            let r = n / d - y;
            let q = n / (d * d);
            let j = [
                1.0 / d,
                x / d,
                x * x / d,
                -q * x,
                -q * x * x,
                -q * x * x * x,
            ];
            for a in 0..6 {
                jtr[a] += j[a] * r;
                for b in 0..6 {
                    jtj[a][b] += j[a] * j[b];
                }
            }
        }
        let mut improved = false;
        for _ in 0..30 {
            let mut m = jtj;
            for (a, row) in m.iter_mut().enumerate() {
                row[a] += lambda * jtj[a][a].max(1e-30);
            }
            let rhs = jtr.map(|v| -v);
            let Some(step) = solve6(m, rhs) else {
                lambda *= 10.0;
                continue;
            };
            let mut trial = p;
            for a in 0..6 {
                trial[a] += step[a];
            }
            let c = sse(&trial, xs, ys);
            if c.is_finite() && c < cost {
                let rel = (cost - c) / cost.max(f64::MIN_POSITIVE);
                p = trial;
                cost = c;
                lambda = (lambda * 0.3).max(1e-15);
                improved = rel > 1e-14;
                break;
            }
            lambda *= 10.0;
            if lambda > 1e16 {
                break;
            }
        }
        if !improved {
            break;
        }
    }
    p
}

/// Why a fitted rational form was not used.
fn rational_problem(r: &Rational, lo: f64, hi: f64) -> Option<String> {
    if let Some(d) = r.denominator_root_in(lo, hi) {
        return Some(format!(
            "its denominator has a root near D = {d:.0} mAh, inside the data range [{lo:.0}, {hi:.0}] mAh"
        ));
    }
    const SAMPLES: usize = 4000;
    let mut prev = r.eval(lo);
    let tol = 1e-9 * prev.abs().max(1.0);
    for k in 1..=SAMPLES {
        let d = lo + (hi - lo) * k as f64 / SAMPLES as f64;
        let v = r.eval(d);
        if !v.is_finite() || v <= 0.0 {
            return Some(format!("F(D) = {v} is not positive at D = {d:.0} mAh"));
        }
        if v > prev + tol {
            return Some(format!(
                "F(D) increases near D = {d:.0} mAh, inside the data range (not monotone)"
            ));
        }
        prev = v;
    }
    None
}

/// Fits the rational Eq. 4 to `(xs, ys)` (D in mAh): linearised solve, then LM.
///
/// # Errors
/// The linearised system is rank deficient.
pub fn fit_rational(xs: &[f64], ys: &[f64]) -> Result<Rational, DischargeError> {
    let s = xs.iter().fold(0.0_f64, |a, &b| a.max(b.abs()));
    if s.is_nan() || s <= 0.0 || xs.len() < 6 {
        return Err(DischargeError::Fit(
            "the rational form needs at least 6 points over a positive D range".into(),
        ));
    }
    let u: Vec<f64> = xs.iter().map(|x| x / s).collect();
    let rows: Vec<[f64; 6]> = u
        .iter()
        .zip(ys)
        .map(|(&x, &y)| [1.0, x, x * x, -x * y, -x * x * y, -x * x * x * y])
        .collect();
    let start = least_squares(rows, ys.to_vec()).ok_or_else(|| {
        DischargeError::Fit("the linearised rational fit is rank deficient".into())
    })?;
    let p = levenberg_marquardt(start, &u, ys);
    let p = if sse(&p, &u, ys) <= sse(&start, &u, ys) {
        p
    } else {
        start
    };
    Ok(Rational {
        a: p[0],
        c: p[1] / s,
        e: p[2] / (s * s),
        b: p[3] / s,
        d: p[4] / (s * s),
        f: p[5] / (s * s * s),
    })
}

fn residuals(f: impl Fn(f64) -> f64, xs: &[f64], ys: &[f64]) -> (f64, f64) {
    let (mut e2, mut emax) = (0.0, 0.0_f64);
    for (&x, &y) in xs.iter().zip(ys) {
        let r = f(x) - y;
        e2 += r * r;
        emax = emax.max(r.abs());
    }
    ((e2 / xs.len().max(1) as f64).sqrt(), emax)
}

/// Fits a cell to constant-current curves: `n` (or the fixed one), `F(D)` as asked, the
/// per-current curves, residuals and warnings.
///
/// # Errors
/// A single curve with `n` to be fitted, a fixed `n` outside `[0, 1)`, a forced rational form
/// that is not sound on the data.
pub fn fit_cell(data: &CcData, options: &FitOptions) -> Result<CellSpec, DischargeError> {
    let curves = &data.curves;
    if curves.is_empty() {
        return Err(DischargeError::Fit(format!("{}: no curves", data.source)));
    }
    if options.max_knots < 2 {
        return Err(DischargeError::Fit("max_knots must be at least 2".into()));
    }
    let grid = CollapseGrid::new(curves, GRID);
    let mut warnings = Vec::new();
    let (n, n_fitted) = match options.n {
        Some(n) => {
            if !(n.is_finite() && (0.0..1.0).contains(&n)) {
                return Err(DischargeError::Fit(format!(
                    "invalid n = {n}: expected a finite number in [0, 1)"
                )));
            }
            (n, false)
        }
        None => {
            let n = fit_n(&grid)?;
            if n <= N_MIN + 1e-6 || n >= N_MAX - 1e-6 {
                warnings.push(format!(
                    "n = {n:.4} is at the end of the search interval [{N_MIN}, {N_MAX}]: the curves may not collapse"
                ));
            }
            (n, true)
        }
    };
    let (xs, ys) = grid.mean_collapse(n);
    let lo = xs[0];
    let hi = xs[xs.len() - 1];

    let (mx, my, adjust) = monotone_knots(&xs, &ys, options.max_knots);
    let mean_f = ys.iter().sum::<f64>() / ys.len() as f64;
    if adjust > 0.005 * mean_f {
        warnings.push(format!(
            "the mean collapsed curve is not monotone (made monotone, largest change {adjust:.4} V·A^n): the collapse is imperfect"
        ));
    }
    let monotone = CurveSpec::Monotone {
        d_mah: mx.clone(),
        f: my.clone(),
    };
    let curve = match options.model {
        ModelChoice::Monotone => monotone,
        ModelChoice::Rational | ModelChoice::Auto => {
            let problem = match fit_rational(&xs, &ys) {
                Ok(r) => match rational_problem(&r, lo, hi) {
                    None => {
                        let (rms, _) = residuals(|d| r.eval(d), &xs, &ys);
                        if options.model == ModelChoice::Auto
                            && rms > AUTO_RATIONAL_MAX_RMS_FRACTION * mean_f
                        {
                            Err(format!(
                                "its RMS deviation {rms:.4} V·A^n exceeds {:.1} % of F",
                                AUTO_RATIONAL_MAX_RMS_FRACTION * 100.0
                            ))
                        } else {
                            Ok(r)
                        }
                    }
                    Some(p) => Err(p),
                },
                Err(e) => Err(e.to_string()),
            };
            match (problem, options.model) {
                (Ok(r), _) => CurveSpec::from_rational(&r),
                (Err(why), ModelChoice::Rational) => {
                    return Err(DischargeError::Fit(format!(
                        "the rational form of Eq. 4 does not fit {}: {why}; use --model monotone or auto",
                        data.source
                    )));
                }
                (Err(why), _) => {
                    warnings.push(format!(
                        "rational form rejected ({why}): using the monotone interpolant"
                    ));
                    monotone
                }
            }
        }
    };
    let curve_model = curve.validate("curve", hi)?;
    let (fit_rms, fit_max_abs) = residuals(|d| curve_model.eval(d), &xs, &ys);

    let ends: Vec<f64> = curves.iter().map(CcCurve::end_mah).collect();
    let (cmin, cmax) = ends
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &c| (a.min(c), b.max(c)));
    let mut rate_curves = Vec::new();
    if curves.len() >= 2 {
        if cmax > 1.01 * cmin {
            warnings.push(format!(
                "the capacity depends on the rate ({:.0} to {:.0} mAh over {} to {} A): {}",
                cmin,
                cmax,
                fmt_min_current(curves),
                fmt_max_current(curves),
                if options.rate_aware {
                    "the rate-aware behaviour uses the per-current curves"
                } else {
                    "Traub's plain collapse assumes it does not"
                }
            ));
        }
        let vend: Vec<f64> = curves
            .iter()
            .map(|c| c.voltage_v[c.voltage_v.len() - 1])
            .collect();
        let (vmin, vmax) = vend
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(a, b), &v| (a.min(v), b.max(v)));
        if vmax - vmin > 0.05 {
            warnings.push(format!(
                "the curves end at different voltages ({vmin:.3} to {vmax:.3} V): the capacity per current is not at a common cutoff"
            ));
        }
        if options.rate_aware {
            for c in curves {
                let s = c.current_a.powf(n);
                let fy: Vec<f64> = c.voltage_v.iter().map(|v| v * s).collect();
                let (kx, ky, _) = monotone_knots(&c.d_mah, &fy, options.max_knots);
                rate_curves.push(RateCurveSpec {
                    current_a: c.current_a,
                    capacity_mah: c.end_mah(),
                    curve: CurveSpec::Monotone { d_mah: kx, f: ky },
                });
            }
            rate_curves.sort_by(|a, b| a.current_a.total_cmp(&b.current_a));
        }
    }
    let spec = CellSpec {
        schema_version: CELL_SCHEMA_VERSION,
        name: options.name.clone(),
        n,
        capacity_mah: hi,
        curve,
        d_range_mah: [lo, hi],
        rate_curves,
        max_current_a: None,
        fit: Some(FitReport {
            n_fitted,
            collapse_rms_v: grid.collapse_rms_v(n),
            fit_rms,
            fit_max_abs,
        }),
        warnings,
    };
    spec.validate()?;
    Ok(spec)
}

fn fmt_min_current(c: &[CcCurve]) -> f64 {
    c.iter().map(|c| c.current_a).fold(f64::INFINITY, f64::min)
}
fn fmt_max_current(c: &[CcCurve]) -> f64 {
    c.iter().map(|c| c.current_a).fold(0.0, f64::max)
}

/// Reads the cell file at `path` (see [`read_cell_spec`]).
///
/// # Errors
/// The file cannot be opened, or is not a valid cell file.
pub fn load_cell_file(path: &std::path::Path) -> Result<CellSpec, DischargeError> {
    let name = path.display().to_string();
    let f = std::fs::File::open(path)
        .map_err(|e| input_err(&name, None, None, format!("cannot open cell file: {e}")))?;
    read_cell_spec(std::io::BufReader::new(f), &name)
}

/// Reads a cell JSON file, checking its `schema_version` before anything else.
///
/// # Errors
/// Not JSON, no or a newer `schema_version`, unknown or missing fields, invalid values — naming
/// `source` (and the line and column for syntax errors).
pub fn read_cell_spec<R: Read>(mut reader: R, source: &str) -> Result<CellSpec, DischargeError> {
    let mut text = String::new();
    reader
        .read_to_string(&mut text)
        .map_err(|e| input_err(source, None, None, format!("cannot read: {e}")))?;
    let json_err = |e: serde_json::Error| {
        let line = (e.line() > 0).then_some(e.line() as u64);
        input_err(source, line, None, format!("not a valid cell file: {e}"))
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

/// The cell file text (pretty JSON, newline-terminated).
///
/// # Errors
/// Serialisation failed (not expected for a validated spec).
pub fn write_cell_spec(spec: &CellSpec) -> Result<String, DischargeError> {
    let mut s = serde_json::to_string_pretty(spec)
        .map_err(|e| DischargeError::Fit(format!("cannot write the cell file: {e}")))?;
    s.push('\n');
    Ok(s)
}

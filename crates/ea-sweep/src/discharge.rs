//! The fit of a Traub cell ([`ea_model::discharge`]) to constant-current curves.
//!
//! * The files live in `ea-io` and are re-exported here: [`read_cc_curves`] /
//!   [`load_cc_curves_file`] (long-form constant-current CSV), [`read_cell_spec`] /
//!   [`load_cell_file`] / [`write_cell_spec`] (the cell JSON file), [`DischargeError`].
//! * [`fit_cell`] finds the collapse exponent `n` (Eq. 3, least squares with argmin's Brent on
//!   `n ∈ [0, 0.5]` after a coarse scan) — or takes it fixed — and fits `F(D) = iⁿV(D)`: Traub's
//!   rational Eq. 4 (a linearised solve for the start, then Levenberg–Marquardt, both from
//!   `ea-fit`), rejected when its
//!   denominator has a root in the data range, it is not monotone there or it fits badly, with a
//!   monotone (PCHIP) interpolant of the collapsed data as the fall-back. Every curve is used
//!   wherever it has data, not only up to the shortest one. The per-current collapsed curves are
//!   kept for the rate-aware march.
//!
//! Fit warnings (an imperfect collapse, a rejected rational form, rate-dependent capacity) are in
//! [`CellSpec::warnings`], a `Vec<String>` that front ends print on stderr.
//!
//! [`simulate_cell`] is `discharge simulate` as both front ends run it: the march of
//! [`ea_model::discharge::simulate`], a march cut at its step cap refused, and a peak current
//! beyond [`MAX_PLAUSIBLE_C_RATE`](crate::study::MAX_PLAUSIBLE_C_RATE) warned of in words.

use std::collections::HashMap;

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
pub use ea_io::Error as DischargeError;
pub use ea_io::{
    CcCurve, CcData, load_cc_curves_file, load_cell_file, read_cc_curves, read_cell_spec,
    write_cell_spec,
};
use ea_model::discharge::{
    CELL_SCHEMA_VERSION, Cell, CellSpec, CurrentResidual, CurveSpec, DischargeRow, FitReport,
    MarchOptions, N_RANGE, RateCurveSpec, Rational,
};
use serde::Serialize;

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
    /// data ([`collapse_spread`] with a group per grid point).
    pub fn collapse_sum(&self, n: f64) -> f64 {
        let scale: Vec<f64> = self.ln_currents.iter().map(|l| (n * l).exp()).collect();
        // One grid point at a time, its sums in registers: the same additions in the same order
        // as `collapse_spread` (so the same bits) without its per-call table of groups (this is
        // the cost function of the `n` search, evaluated hundreds of times per fit).
        (0..self.d_mah.len())
            .map(|g| {
                let mut acc = (0.0, 0.0, 0);
                for (v, s) in self.voltages.iter().zip(&scale) {
                    if let Some(v) = v[g] {
                        CollapseSpread::accumulate(&mut acc, v * s);
                    }
                }
                acc
            })
            .filter_map(CollapseSpread::spread)
            .sum()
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

/// Traub's collapse criterion (Eq. 3) on grouped values: the sum over the groups of the
/// squared deviations of each group's values `f` (the collapsed `iⁿV`) from their mean,
///
/// ```text
/// Σ_g Σ_{j ∈ g} (f_j − f̄_g)²  =  Σ_g (Σ f² − (Σ f)²/m_g)
/// ```
///
/// for `(group, f)` pairs with `group < groups` (a group of one value adds nothing). The groups
/// are the points of a common depth grid ([`CollapseGrid::collapse_sum`]) or bins of the
/// discharged charge (`ea_sweep::record_fit`); `n` minimises it.
///
/// ```
/// let s = ea_sweep::discharge::collapse_spread(2, [(0, 1.0), (0, 3.0), (1, 5.0)]);
/// assert_eq!(s, 2.0);
/// ```
pub fn collapse_spread(groups: usize, values: impl IntoIterator<Item = (usize, f64)>) -> f64 {
    let mut acc = CollapseSpread::new(groups);
    for (g, f) in values {
        acc.add(g, f);
    }
    acc.total(0..groups)
}

/// The sums of [`collapse_spread`] kept per group, for evaluating many spreads in one pass over
/// the data (e.g. one block of groups per trial `n`).
#[derive(Debug, Clone, PartialEq)]
pub struct CollapseSpread {
    /// `(Σ f, Σ f², count)` per group.
    acc: Vec<(f64, f64, u32)>,
}

impl CollapseSpread {
    /// `groups` empty groups.
    pub fn new(groups: usize) -> Self {
        Self {
            acc: vec![(0.0, 0.0, 0); groups],
        }
    }

    /// Adds the value `f` to group `g`.
    #[inline]
    pub fn add(&mut self, g: usize, f: f64) {
        Self::accumulate(&mut self.acc[g], f);
    }

    /// The spread summed over the groups `range`.
    pub fn total(&self, range: std::ops::Range<usize>) -> f64 {
        self.acc[range]
            .iter()
            .copied()
            .filter_map(Self::spread)
            .sum()
    }

    /// Adds `f` to one group's `(Σ f, Σ f², count)`.
    #[inline(always)]
    fn accumulate(a: &mut (f64, f64, u32), f: f64) {
        a.0 += f;
        a.1 += f * f;
        a.2 += 1;
    }

    /// One group's `Σ f² − (Σ f)²/m` (clamped at 0 against rounding); `None` for a group of
    /// fewer than two values, which adds nothing.
    #[inline(always)]
    fn spread((s, s2, m): (f64, f64, u32)) -> Option<f64> {
        (m >= 2).then(|| (s2 - s * s / f64::from(m)).max(0.0))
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

/// Pool-adjacent-violators: the closest (least squares) non-increasing sequence
/// ([`ea_fit::isotonic::non_increasing_unweighted`], kept here for its callers).
pub fn isotonic_non_increasing(y: &[f64]) -> Vec<f64> {
    ea_fit::isotonic::non_increasing_unweighted(y)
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
    let iso = ea_fit::isotonic::non_increasing_unweighted(&uy);
    let adjust = iso
        .iter()
        .zip(&uy)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let (kx, ky) = thin_by_arc_length(&ux, &iso, max_knots);
    (kx, ky, adjust)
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

/// The scaled rational of [`scaled_eval`] as a least-squares problem for ea-fit.
struct ScaledRational<'a> {
    xs: &'a [f64],
    ys: &'a [f64],
}

impl ea_fit::Problem for ScaledRational<'_> {
    fn residual_count(&self) -> usize {
        self.xs.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        let p: &[f64; 6] = p.try_into().expect("six parameters");
        for ((r, &x), &y) in r.iter_mut().zip(self.xs).zip(self.ys) {
            let (n, d) = scaled_eval(p, x);
            *r = n / d - y;
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut ea_fit::DMatrix<f64>) -> bool {
        let p: &[f64; 6] = p.try_into().expect("six parameters");
        for (i, &x) in self.xs.iter().enumerate() {
            let (n, d) = scaled_eval(p, x);
            let q = n / (d * d);
            let row = [
                1.0 / d,
                x / d,
                x * x / d,
                -q * x,
                -q * x * x,
                -q * x * x * x,
            ];
            for (k, v) in row.into_iter().enumerate() {
                jac[(i, k)] = v;
            }
        }
        true
    }
}

/// Levenberg–Marquardt (ea-fit) on the scaled rational from the start `p`; the start when the
/// solver cannot improve on it.
fn levenberg_marquardt(p: [f64; 6], xs: &[f64], ys: &[f64]) -> [f64; 6] {
    let solver = ea_fit::LevenbergMarquardt::builder()
        .build()
        .expect("default settings are valid");
    match solver.minimize(&ScaledRational { xs, ys }, &p) {
        Ok(fit) => fit.params.try_into().unwrap_or(p),
        Err(_) => p,
    }
}

/// Why a fitted rational form was not used: the analytic checks of
/// [`Rational::problem_on`] on `[0, hi]` (no pole, positive, non-increasing), as the cell file's
/// validation will apply them.
fn rational_problem(r: &Rational, hi: f64) -> Option<String> {
    if r.to_array().iter().any(|v| !v.is_finite()) {
        return Some("a coefficient is not finite".into());
    }
    r.problem_on(0.0, hi)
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
    let rows: Vec<Vec<f64>> = u
        .iter()
        .zip(ys)
        .map(|(&x, &y)| vec![1.0, x, x * x, -x * y, -x * x * y, -x * x * x * y])
        .collect();
    let start: [f64; 6] = ea_fit::linear_least_squares(&rows, ys)
        .ok()
        .and_then(|f| f.params.try_into().ok())
        .ok_or_else(|| {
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
            let [n_lo, n_hi] = N_RANGE;
            if !(n.is_finite() && n >= n_lo && n <= n_hi) {
                return Err(DischargeError::Fit(format!(
                    "invalid n = {n}: expected a finite number in [{n_lo}, {n_hi}]"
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
                Ok(r) => match rational_problem(&r, hi) {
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
    if !(fit_rms.is_finite() && fit_max_abs.is_finite()) {
        return Err(DischargeError::Fit(format!(
            "the fit to {} has non-finite residuals: the data are out of range",
            data.source
        )));
    }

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
        resistance_ohm: None,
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

/// The summary row of a constant-power discharge ([`simulate_cell`]), the same in every front
/// end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationSummary {
    /// The constant electric power, W.
    pub power_w: f64,
    /// Time to the stop, h.
    pub endurance_h: f64,
    /// The same in minutes.
    pub endurance_min: f64,
    /// Energy delivered, Wh.
    pub energy_wh: f64,
    /// Charge delivered, mAh.
    pub discharged_mah: f64,
    /// Mean terminal voltage, V.
    pub mean_voltage_v: f64,
    /// Terminal voltage at the stop, V.
    pub final_voltage_v: f64,
    /// March steps taken.
    pub steps: u64,
    /// Why the march stopped.
    pub end_reason: &'static str,
}

/// A constant-power discharge: its summary, its steps and its warnings in words.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The summary row.
    pub summary: SimulationSummary,
    /// One row per march step.
    pub rows: Vec<DischargeRow>,
    /// Warnings in words (a peak current no Li-ion cell carries).
    pub warnings: Vec<String>,
}

/// Marches `cell` at constant electric power `power_w` (Eq. 5–7 of Traub,
/// [`ea_model::discharge::simulate`]) to its stop. The model's validity (audit F21): a march
/// whose peak current exceeds [`MAX_PLAUSIBLE_C_RATE`](crate::study::MAX_PLAUSIBLE_C_RATE)
/// C-rates of the cell's capacity gets a warning, since no Li-ion cell delivers it and the
/// constant-current curves were not measured there.
///
/// # Errors
/// Those of [`ea_model::discharge::simulate`], and a march cut at its step cap
/// ([`ea_model::discharge::DischargeSummary::emptied`]).
pub fn simulate_cell(
    cell: &Cell,
    power_w: f64,
    options: &MarchOptions,
) -> Result<Simulation, crate::Error> {
    let mut rows = Vec::new();
    let s =
        ea_model::discharge::simulate(cell, power_w, options, Some(&mut rows))?.emptied(options)?;
    let peak_a = rows
        .iter()
        .map(|r| r.current_a)
        .fold(s.final_current_a, f64::max);
    let c_rate = peak_a / (cell.capacity_mah() * 1e-3);
    let mut warnings = Vec::new();
    if c_rate > crate::study::MAX_PLAUSIBLE_C_RATE {
        let n = crate::words::human_number;
        warnings.push(format!(
            "the march draws up to {} A, {} C for this {} mAh cell: beyond what Li-ion cells \
             deliver (> {} C); the constant-current curves were not measured there",
            n(peak_a),
            n(c_rate.round()),
            n(cell.capacity_mah()),
            crate::study::MAX_PLAUSIBLE_C_RATE
        ));
    }
    Ok(Simulation {
        summary: SimulationSummary {
            power_w: s.power_w,
            endurance_h: s.endurance_h,
            endurance_min: s.endurance_h * 60.0,
            energy_wh: s.energy_wh,
            discharged_mah: s.discharged_mah,
            mean_voltage_v: s.mean_voltage_v,
            final_voltage_v: s.final_voltage_v,
            steps: s.steps,
            end_reason: s.stop.as_str(),
        },
        rows,
        warnings,
    })
}

#[cfg(test)]
mod simulate_tests {
    use super::*;

    /// The Electrify 1300 mAh pack at the paper's 34 W is inside the model's validity; at a
    /// power that needs more than 50 C the same march carries the warning, in words with the
    /// peak current and the C-rate.
    #[test]
    fn a_march_beyond_a_plausible_c_rate_is_warned_of_and_one_inside_is_not() {
        let cell = ea_model::discharge::presets::cell("electrify-1300")
            .unwrap()
            .validate()
            .unwrap();
        let options = MarchOptions::default();
        let fine = simulate_cell(&cell, 34.0, &options).unwrap();
        assert!(fine.warnings.is_empty(), "{:?}", fine.warnings);
        assert_eq!(fine.summary.end_reason, "capacity-used");
        assert_eq!(fine.rows.len() as u64, fine.summary.steps);
        assert!((fine.summary.endurance_min - 60.0 * fine.summary.endurance_h).abs() < 1e-12);
        let hard = simulate_cell(&cell, 900.0, &options).unwrap();
        assert_eq!(hard.warnings.len(), 1, "{:?}", hard.warnings);
        assert!(
            hard.warnings[0].contains("beyond what Li-ion cells deliver (> 50 C)"),
            "{}",
            hard.warnings[0]
        );
    }
}

#[cfg(test)]
mod collapse_tests {
    use super::*;

    /// `collapse_sum` streams the grid one point at a time; it must return the very bits of
    /// [`collapse_spread`] over the same `(point, iⁿV)` pairs (the form it had before), for
    /// grids where some points have no curve, one curve or several.
    #[test]
    fn collapse_sum_is_bit_for_bit_collapse_spread_of_the_grid() {
        let curve = |current_a: f64, lo: f64, hi: f64, v0: f64| CcCurve {
            current_a,
            d_mah: (0..=40)
                .map(|k| lo + (hi - lo) * f64::from(k) / 40.0)
                .collect(),
            voltage_v: (0..=40).map(|k| v0 - 0.013 * f64::from(k)).collect(),
            first_line: 1,
        };
        // Overlapping but unequal ranges: the ends of the grid hold one curve, the middle three.
        let curves = [
            curve(0.5, 0.0, 1200.0, 4.15),
            curve(1.3, 150.0, 1100.0, 4.05),
            curve(2.6, 300.0, 900.0, 3.95),
        ];
        let grid = CollapseGrid::new(&curves, 97);
        let mut some_empty_or_single = false;
        for n in [0.0, 0.05, 0.137, 0.5, 1.0] {
            let scale: Vec<f64> = grid.ln_currents.iter().map(|l| (n * l).exp()).collect();
            let pairs: Vec<(usize, f64)> = (0..grid.d_mah.len())
                .flat_map(|g| {
                    grid.voltages
                        .iter()
                        .zip(&scale)
                        .filter_map(move |(v, s)| v[g].map(|v| (g, v * s)))
                })
                .collect();
            some_empty_or_single |=
                (0..grid.d_mah.len()).any(|g| pairs.iter().filter(|p| p.0 == g).count() < 2);
            let want = collapse_spread(grid.d_mah.len(), pairs);
            assert!(want > 0.0 || n == 0.0, "n = {n}: {want}");
            assert_eq!(grid.collapse_sum(n).to_bits(), want.to_bits(), "n = {n}");
        }
        assert!(
            some_empty_or_single,
            "the grid should hold points of fewer than two curves"
        );
    }
}

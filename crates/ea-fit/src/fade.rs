//! Capacity-fade laws fitted to capacity checks (issue 11 §3): which law, its parameters with
//! standard errors, and the flights to an end-of-life threshold with an uncertainty band.
//!
//! ## Laws (capacity `Q` in Ah after `n` flights or cycles, `Q0` fitted too)
//!
//! ```text
//! linear      Q(n) = Q0 (1 − α n)                       (Paek, Kim & Raj Eq. 11)
//! sqrt        Q(n) = Q0 (1 − α √n)                      (Eq. 12)
//! sqrt-exp    Q(n) = Q0 (1 − α √n − α₄ e^{n/β})         (Eq. 13: √n and an exponential knee)
//! power       Q(n) = Q0 (1 − α n^z)                     (√n is z = ½)
//! ```
//!
//! `SOH(n) = Q(n)/Q0`, the same closed forms as `ea_model::fade`. Each law is fitted by
//! Levenberg–Marquardt ([`crate::LevenbergMarquardt`], analytic Jacobian) with `α, α₄ ≥ 0`,
//! `α₄ ≤ 0.1`, `β ∈ [n_max/20, 2 n_max]` (a knee the data can see: with a longer `β` the
//! exponential is a straight line and trades off against `Q0`), `z ∈ [0.05, 2]` (several starts
//! for the nonlinear laws, the lowest sum of squares kept); standard errors from `σ²(JᵀJ)⁻¹` at
//! the optimum.
//!
//! ## Choosing and predicting
//!
//! With `m` points, `k` parameters and `S` the sum of squares:
//!
//! ```text
//! RMSE = √(S/m),   AIC = m ln(S/m) + 2k,   BIC = m ln(S/m) + k ln m
//! ```
//!
//! The chosen law has the lowest BIC (it penalises parameters more than AIC on these short
//! series). The flights to `SOH = eol` come from the chosen law at its optimum (P50, the first
//! `n` with `SOH(n) ≤ eol`, found by doubling then bisection up to [`MAX_FLIGHTS`]); the P10–P90
//! band from [`FadeFitOptions::draws`] parameter draws `p̂ + L u`, `u ~ N(0, I)`, `LLᵀ = Cov`
//! (a deterministic generator, so the answer is reproducible). A draw that never reaches the
//! threshold within [`MAX_FLIGHTS`] counts as beyond it; a percentile beyond it is `None`.
//!
//! ## Transfer to other missions
//!
//! The lifetime engine scales every α of a flight by the flight's stress `s`. When the data were
//! flown at a known stress ([`FadeFitOptions::stress`]), α and α₄ are also reported at unit
//! stress (`α/s`), so the law transfers to missions of other stress.
//!
//! ## Resistance growth
//!
//! [`fit_resistance`] fits the growth laws of `ea_model::resistance` to resistance measurements
//! (e.g. DCIR pulses) versus flights, `R(n) = R0 (1 + α n)` or `R0 (1 + α √n)`, with `R0, α ≥ 0`,
//! the same statistics (RMSE, AIC, BIC with `k = 2`) and the same choice (lowest BIC).

use nalgebra::DMatrix;

use crate::{FitError, LevenbergMarquardt, Problem};

/// Largest flight count searched for the end of life.
pub const MAX_FLIGHTS: f64 = 1e8;

/// A capacity-fade law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CapacityLaw {
    /// `Q0 (1 − α n)`.
    Linear,
    /// `Q0 (1 − α √n)`.
    Sqrt,
    /// `Q0 (1 − α √n − α₄ e^{n/β})`.
    SqrtExp,
    /// `Q0 (1 − α n^z)`.
    Power,
}

impl CapacityLaw {
    /// Every law, in report order.
    pub const ALL: [CapacityLaw; 4] = [
        CapacityLaw::Linear,
        CapacityLaw::Sqrt,
        CapacityLaw::SqrtExp,
        CapacityLaw::Power,
    ];

    /// Stable name: `linear`, `sqrt`, `sqrt-exp`, `power`.
    pub fn name(self) -> &'static str {
        match self {
            CapacityLaw::Linear => "linear",
            CapacityLaw::Sqrt => "sqrt",
            CapacityLaw::SqrtExp => "sqrt-exp",
            CapacityLaw::Power => "power",
        }
    }

    /// Names of the parameters, in order (`q0_ah` first).
    pub fn param_names(self) -> &'static [&'static str] {
        match self {
            CapacityLaw::Linear | CapacityLaw::Sqrt => &["q0_ah", "alpha"],
            CapacityLaw::SqrtExp => &["q0_ah", "alpha", "alpha_exp", "beta"],
            CapacityLaw::Power => &["q0_ah", "alpha", "z"],
        }
    }

    /// `SOH(n)` for the parameters `p` (in [`CapacityLaw::param_names`] order).
    pub fn soh(self, p: &[f64], n: f64) -> f64 {
        match self {
            CapacityLaw::Linear => 1.0 - p[1] * n,
            CapacityLaw::Sqrt => 1.0 - p[1] * n.sqrt(),
            CapacityLaw::SqrtExp => 1.0 - p[1] * n.sqrt() - p[2] * (n / p[3]).exp(),
            CapacityLaw::Power => 1.0 - p[1] * n.powf(p[2]),
        }
    }

    /// `∂SOH/∂p_k` for `k ≥ 1` (the `Q0` column is `SOH` itself).
    fn dsoh(self, p: &[f64], n: f64, out: &mut [f64]) {
        match self {
            CapacityLaw::Linear => out[1] = -n,
            CapacityLaw::Sqrt => out[1] = -n.sqrt(),
            CapacityLaw::SqrtExp => {
                let e = (n / p[3]).exp();
                out[1] = -n.sqrt();
                out[2] = -e;
                out[3] = p[2] * e * n / (p[3] * p[3]);
            }
            CapacityLaw::Power => {
                let nz = n.powf(p[2]);
                out[1] = -nz;
                out[2] = if n > 0.0 { -p[1] * nz * n.ln() } else { 0.0 };
            }
        }
    }

    /// Indices of the α parameters (scaled by the stress).
    fn alpha_indices(self) -> &'static [usize] {
        match self {
            CapacityLaw::SqrtExp => &[1, 2],
            _ => &[1],
        }
    }
}

/// Options of [`fit_capacity`].
#[derive(Debug, Clone, PartialEq)]
pub struct FadeFitOptions {
    /// End-of-life threshold on `SOH`, in `(0, 1)`.
    pub eol_soh: f64,
    /// Per-flight stress of the data (C-rate factor × DOD ratio), `> 0`, if known.
    pub stress: Option<f64>,
    /// Parameter draws for the P10–P90 band (100..=100 000).
    pub draws: usize,
    /// Seed of the draws.
    pub seed: u64,
}

impl Default for FadeFitOptions {
    fn default() -> Self {
        Self {
            eol_soh: 0.8,
            stress: None,
            draws: 4000,
            seed: 0x5eed_fade,
        }
    }
}

/// One fitted law.
#[derive(Debug, Clone, PartialEq)]
pub struct LawFit {
    /// The law.
    pub law: CapacityLaw,
    /// Parameters in [`CapacityLaw::param_names`] order.
    pub params: Vec<f64>,
    /// Standard errors; `None` when the data do not determine every parameter.
    pub std_errors: Option<Vec<f64>>,
    /// Covariance of the parameters, when determined.
    pub covariance: Option<DMatrix<f64>>,
    /// Rank of the Jacobian at the optimum.
    pub rank: usize,
    /// Root-mean-square residual, Ah.
    pub rmse_ah: f64,
    /// Akaike information criterion.
    pub aic: f64,
    /// Bayesian information criterion.
    pub bic: f64,
    /// α (and α₄) divided by the stress, when the stress is known: `(name, value)`.
    pub unit_stress_alphas: Vec<(&'static str, f64)>,
    /// Solver stop reason name.
    pub stop: &'static str,
}

/// Flights to the end-of-life threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The threshold on `SOH`.
    pub eol_soh: f64,
    /// 10th percentile over the parameter draws (`None`: beyond [`MAX_FLIGHTS`]).
    pub flights_p10: Option<f64>,
    /// The chosen law at its optimum.
    pub flights_p50: Option<f64>,
    /// 90th percentile over the parameter draws.
    pub flights_p90: Option<f64>,
}

/// The result of [`fit_capacity`].
#[derive(Debug, Clone, PartialEq)]
pub struct FadeFit {
    /// Every law that could be fitted, in [`CapacityLaw::ALL`] order.
    pub laws: Vec<LawFit>,
    /// Index into `laws` of the chosen law (lowest BIC).
    pub chosen: usize,
    /// Flights to the threshold by the chosen law.
    pub prediction: Prediction,
    /// What the user should know (laws skipped, undetermined parameters, extrapolation).
    pub warnings: Vec<String>,
    /// Flight range of the data `[first, last]` (the validity envelope).
    pub flights_range: [f64; 2],
    /// Number of capacity checks.
    pub points: usize,
}

/// A law of the form `y(n) = p₀ · f(p, n)`: a scale (`Q0` or `R0`) times a shape (the SOH or
/// the resistance factor). Capacity and resistance laws are fitted by the one problem below.
trait ScaledShape: Copy {
    /// `f(p, n)`.
    fn value(self, p: &[f64], n: f64) -> f64;
    /// `∂f/∂p_k` into `out[k]` for `k ≥ 1` (the `p₀` column is `f` itself).
    fn grad(self, p: &[f64], n: f64, out: &mut [f64]);
}

impl ScaledShape for CapacityLaw {
    fn value(self, p: &[f64], n: f64) -> f64 {
        self.soh(p, n)
    }
    fn grad(self, p: &[f64], n: f64, out: &mut [f64]) {
        self.dsoh(p, n, out);
    }
}

/// Least squares of `p₀ f(p, n_i) − y_i` over the data, with the analytic Jacobian.
struct ScaledProblem<'a, S> {
    law: S,
    x: &'a [f64],
    y: &'a [f64],
}

impl<S: ScaledShape> Problem for ScaledProblem<'_, S> {
    fn residual_count(&self) -> usize {
        self.x.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        for ((r, &n), &y) in r.iter_mut().zip(self.x).zip(self.y) {
            *r = p[0] * self.law.value(p, n) - y;
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let mut d = [0.0; 4];
        for (i, &n) in self.x.iter().enumerate() {
            self.law.grad(p, n, &mut d);
            jac[(i, 0)] = self.law.value(p, n);
            for k in 1..p.len() {
                jac[(i, k)] = p[0] * d[k];
            }
        }
        true
    }
}

/// The first `n` in `[0, MAX_FLIGHTS]` with `SOH(n) ≤ eol`, if any.
pub fn flights_to(law: CapacityLaw, p: &[f64], eol: f64) -> Option<f64> {
    let below = |n: f64| {
        let s = law.soh(p, n);
        s.is_nan() || s <= eol
    };
    if below(0.0) {
        return Some(0.0);
    }
    let mut hi = 1.0;
    while !below(hi) {
        hi *= 2.0;
        if hi > MAX_FLIGHTS {
            return None;
        }
    }
    let mut lo = hi / 2.0;
    if hi == 1.0 {
        lo = 0.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || hi - lo < 1e-9 * hi {
            break;
        }
        if below(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// splitmix64: a small deterministic generator for the parameter draws.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The best fit of `law` over its starts, with its bounds `(lower, upper)`.
fn fit_law(
    law: CapacityLaw,
    x: &[f64],
    y: &[f64],
    n_max: f64,
) -> Option<(crate::Fit, Vec<f64>, Vec<f64>)> {
    let q0 = y[0];
    let inf = f64::INFINITY;
    let (lower, upper, starts): (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) = match law {
        CapacityLaw::Linear => (
            vec![0.0, 0.0],
            vec![inf, inf],
            vec![vec![q0, ((1.0 - y[y.len() - 1] / q0) / n_max).max(1e-9)]],
        ),
        CapacityLaw::Sqrt => (
            vec![0.0, 0.0],
            vec![inf, inf],
            vec![vec![
                q0,
                ((1.0 - y[y.len() - 1] / q0) / n_max.sqrt()).max(1e-9),
            ]],
        ),
        CapacityLaw::SqrtExp => {
            let a = ((1.0 - y[y.len() - 1] / q0) / n_max.sqrt()).max(1e-9);
            let b_lo = n_max / 20.0;
            (
                vec![0.0, 0.0, 0.0, b_lo],
                vec![inf, inf, 0.1, 2.0 * n_max],
                [0.3, 1.0, 3.0]
                    .iter()
                    .map(|&f| vec![q0, a, 1e-4, f * n_max])
                    .collect(),
            )
        }
        CapacityLaw::Power => {
            let drop = (1.0 - y[y.len() - 1] / q0).max(1e-9);
            (
                vec![0.0, 0.0, 0.05],
                vec![inf, inf, 2.0],
                [0.3, 0.5, 1.0]
                    .iter()
                    .map(|&z| vec![q0, drop / n_max.powf(z), z])
                    .collect(),
            )
        }
    };
    let solver = LevenbergMarquardt::builder()
        .bounds(lower.clone(), upper.clone())
        .build()
        .ok()?;
    let problem = ScaledProblem { law, x, y };
    starts
        .iter()
        .filter_map(|s| solver.minimize(&problem, s).ok())
        .filter(|f| f.params.iter().all(|v| v.is_finite()) && f.sse.is_finite())
        .min_by(|a, b| a.sse.total_cmp(&b.sse))
        .map(|f| (f, lower, upper))
}

/// Fits every law to capacity checks `(flights_i, capacity_i)` (Ah) and predicts the flights
/// to `options.eol_soh` with the law of lowest BIC.
///
/// # Errors
/// Fewer than 3 points, lengths that differ, non-finite or negative values, flight counts that
/// do not increase strictly, capacities that are not positive, options out of range, or no law
/// that could be fitted (each naming the point, 1-based).
pub fn fit_capacity(
    flights: &[f64],
    capacity_ah: &[f64],
    options: &FadeFitOptions,
) -> Result<FadeFit, FitError> {
    let bad = |m: String| Err(FitError::Problem(m));
    if flights.len() != capacity_ah.len() {
        return bad(format!(
            "{} flight counts but {} capacities",
            flights.len(),
            capacity_ah.len()
        ));
    }
    let m = flights.len();
    if m < 3 {
        return bad(format!(
            "{m} capacity checks: at least 3 are needed (a law has 2 to 4 parameters)"
        ));
    }
    if !(options.eol_soh.is_finite() && options.eol_soh > 0.0 && options.eol_soh < 1.0) {
        return bad(format!(
            "eol_soh = {}: expected a number in (0, 1)",
            options.eol_soh
        ));
    }
    check_stress(options.stress)?;
    if !(100..=100_000).contains(&options.draws) {
        return bad(format!("draws = {}: expected 100..=100000", options.draws));
    }
    check_points(flights, capacity_ah, "capacity", "Ah")?;
    let n_max = flights[m - 1];
    if n_max <= 0.0 {
        return bad("the flight counts span no flights".into());
    }
    let mut warnings = Vec::new();
    let mut laws = Vec::new();
    for law in CapacityLaw::ALL {
        let k = law.param_names().len();
        if m <= k {
            warnings.push(format!(
                "{}: skipped, {m} points cannot determine {k} parameters with a residual",
                law.name()
            ));
            continue;
        }
        let Some((f, lower, upper)) = fit_law(law, flights, capacity_ah, n_max) else {
            warnings.push(format!("{}: the fit did not converge", law.name()));
            continue;
        };
        for (i, name) in law.param_names().iter().enumerate().skip(1) {
            let (v, lo, hi) = (f.params[i], lower[i], upper[i]);
            let on = if hi.is_finite() && v >= hi * (1.0 - 1e-9) {
                Some(hi)
            } else if lo > 0.0 && v <= lo * (1.0 + 1e-9) {
                Some(lo)
            } else {
                None
            };
            if let Some(b) = on {
                warnings.push(format!(
                    "{}: {name} = {v:.6e} sits on its bound {b:.6e}: the data do not pin it",
                    law.name()
                ));
            }
        }
        let mf = m as f64;
        let mse = (f.sse / mf).max(f64::MIN_POSITIVE * 1e10);
        let aic = mf * mse.ln() + 2.0 * k as f64;
        let bic = mf * mse.ln() + k as f64 * mf.ln();
        if f.std_errors.is_none() {
            warnings.push(format!(
                "{}: the data do not determine all {k} parameters (rank {}): no standard errors",
                law.name(),
                f.rank
            ));
        }
        let unit_stress_alphas = match options.stress {
            Some(s) => law
                .alpha_indices()
                .iter()
                .map(|&i| (law.param_names()[i], f.params[i] / s))
                .collect(),
            None => Vec::new(),
        };
        laws.push(LawFit {
            law,
            params: f.params.clone(),
            std_errors: f.std_errors.clone(),
            covariance: f.covariance.clone(),
            rank: f.rank,
            rmse_ah: f.rms,
            aic,
            bic,
            unit_stress_alphas,
            stop: f.stop.as_str(),
        });
    }
    if laws.is_empty() {
        return bad("no capacity law could be fitted to the data".into());
    }
    // lowest BIC, laws with determined parameters first
    let chosen = (0..laws.len())
        .min_by(|&a, &b| {
            let key = |i: usize| (laws[i].std_errors.is_none(), laws[i].bic);
            let (ka, kb) = (key(a), key(b));
            ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
        })
        .expect("at least one law");
    let best = &laws[chosen];
    let p50 = flights_to(best.law, &best.params, options.eol_soh);
    let (p10, p90) = match &best.covariance {
        Some(cov) => band(best, cov, options),
        None => {
            warnings.push(format!(
                "{}: no parameter covariance, so no P10–P90 band",
                best.law.name()
            ));
            (None, None)
        }
    };
    if let Some(n) = p50
        && n > 2.0 * n_max
    {
        warnings.push(format!(
            "the end of life at {n:.0} flights is more than twice the last capacity check ({n_max:.0} flights): an extrapolation"
        ));
    }
    if p50.is_none() {
        warnings.push(format!(
            "{} does not reach SOH {} within {MAX_FLIGHTS:e} flights",
            best.law.name(),
            options.eol_soh
        ));
    }
    Ok(FadeFit {
        laws,
        chosen,
        prediction: Prediction {
            eol_soh: options.eol_soh,
            flights_p10: p10,
            flights_p50: p50,
            flights_p90: p90,
        },
        warnings,
        flights_range: [flights[0], n_max],
        points: m,
    })
}

/// P10 and P90 of the flights to the threshold over parameter draws from `N(p̂, cov)`.
fn band(best: &LawFit, cov: &DMatrix<f64>, options: &FadeFitOptions) -> (Option<f64>, Option<f64>) {
    let k = best.params.len();
    // a tiny ridge keeps the Cholesky factor of a near-singular covariance
    let mut c = cov.clone();
    for i in 0..k {
        c[(i, i)] += 1e-300_f64.max(1e-14 * cov[(i, i)].abs());
    }
    let Some(chol) = c.cholesky() else {
        return (None, None);
    };
    let l = chol.l();
    let mut rng = SplitMix(options.seed);
    let mut u = vec![0.0; k];
    let mut p = vec![0.0; k];
    let mut out: Vec<f64> = Vec::with_capacity(options.draws);
    for _ in 0..options.draws {
        for v in u.iter_mut() {
            *v = rng.normal();
        }
        for i in 0..k {
            p[i] = best.params[i] + (0..=i).map(|j| l[(i, j)] * u[j]).sum::<f64>();
        }
        out.push(flights_to(best.law, &p, options.eol_soh).unwrap_or(f64::INFINITY));
    }
    out.sort_by(f64::total_cmp);
    let q = |f: f64| {
        let v = out[((out.len() - 1) as f64 * f).round() as usize];
        v.is_finite().then_some(v)
    };
    (q(0.1), q(0.9))
}

/// The data's per-flight stress, when given, in `(0, 1000]`.
fn check_stress(stress: Option<f64>) -> Result<(), FitError> {
    match stress {
        Some(s) if !(s.is_finite() && s > 0.0 && s <= 1e3) => Err(FitError::Problem(format!(
            "stress = {s}: expected a number in (0, 1000]"
        ))),
        _ => Ok(()),
    }
}

/// Measurements `(flights_i, values_i)` of a fade fit: flights finite, `≥ 0` and strictly
/// increasing, values (`what`, in `unit`) finite and positive; the first bad point is named,
/// 1-based.
fn check_points(flights: &[f64], values: &[f64], what: &str, unit: &str) -> Result<(), FitError> {
    let bad = |m: String| Err(FitError::Problem(m));
    for (k, (&x, &y)) in flights.iter().zip(values).enumerate() {
        if !(x.is_finite() && x >= 0.0) {
            return bad(format!(
                "point {}: flights {x} must be a finite number >= 0",
                k + 1
            ));
        }
        if !(y.is_finite() && y > 0.0) {
            return bad(format!(
                "point {}: {what} {y} {unit} must be a finite number > 0",
                k + 1
            ));
        }
        if k > 0 && x <= flights[k - 1] {
            return bad(format!(
                "point {}: flights {x} after {}: flight counts must increase",
                k + 1,
                flights[k - 1]
            ));
        }
    }
    Ok(())
}

/// Range of the power law's exponent `z` that the fit searches: the range a scenario accepts
/// (`ea_model::resistance::POWER_Z_RANGE`; a test in `ea-sweep` holds them equal).
pub const POWER_Z_RANGE: (f64, f64) = (0.05, 10.0);

/// A resistance-growth law, the fitted form of `ea_model::resistance::ResistanceSpec`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResistanceGrowth {
    /// `R(n) = R0 (1 + α n)`.
    Linear,
    /// `R(n) = R0 (1 + α √n)`.
    Sqrt,
    /// `R(n) = R0 (1 + α n^z)`: convex growth late in life when `z > 1`.
    Power,
}

impl ResistanceGrowth {
    /// Every law, in report order.
    pub const ALL: [ResistanceGrowth; 3] = [
        ResistanceGrowth::Linear,
        ResistanceGrowth::Sqrt,
        ResistanceGrowth::Power,
    ];

    /// Stable name, as in a `[[fade]] resistance = { law = … }` table: `linear`, `sqrt`,
    /// `power`.
    pub fn name(self) -> &'static str {
        match self {
            ResistanceGrowth::Linear => "linear",
            ResistanceGrowth::Sqrt => "sqrt",
            ResistanceGrowth::Power => "power",
        }
    }

    /// Names of the parameters, in order: `r0_ohm`, `alpha` (and `z` for the power law).
    pub fn param_names(self) -> &'static [&'static str] {
        match self {
            ResistanceGrowth::Power => &["r0_ohm", "alpha", "z"],
            _ => &["r0_ohm", "alpha"],
        }
    }

    /// `g(n)`: `n`, `√n` or `n^z`.
    fn g(self, p: &[f64], n: f64) -> f64 {
        match self {
            ResistanceGrowth::Linear => n,
            ResistanceGrowth::Sqrt => n.sqrt(),
            ResistanceGrowth::Power => n.powf(p[2]),
        }
    }

    /// Relative growth `r(n) = 1 + α g(n)` for the parameters `p` (`[r0_ohm, alpha(, z)]`).
    pub fn factor(self, p: &[f64], n: f64) -> f64 {
        1.0 + p[1] * self.g(p, n)
    }
}

/// One fitted resistance-growth law.
#[derive(Debug, Clone, PartialEq)]
pub struct ResistanceLawFit {
    /// The law.
    pub law: ResistanceGrowth,
    /// `[r0_ohm, alpha]`.
    pub params: Vec<f64>,
    /// Standard errors; `None` when the data do not determine both parameters.
    pub std_errors: Option<Vec<f64>>,
    /// Rank of the Jacobian at the optimum.
    pub rank: usize,
    /// Root-mean-square residual, Ω.
    pub rmse_ohm: f64,
    /// Akaike information criterion.
    pub aic: f64,
    /// Bayesian information criterion.
    pub bic: f64,
    /// α divided by the stress, when the stress is known.
    pub alpha_unit_stress: Option<f64>,
    /// Solver stop reason name.
    pub stop: &'static str,
}

/// The result of [`fit_resistance`].
#[derive(Debug, Clone, PartialEq)]
pub struct ResistanceFit {
    /// Both laws, in [`ResistanceGrowth::ALL`] order (a law that did not converge is left out).
    pub laws: Vec<ResistanceLawFit>,
    /// Index into `laws` of the chosen law (lowest BIC, determined parameters first).
    pub chosen: usize,
    /// What the user should know.
    pub warnings: Vec<String>,
    /// Flight range of the data `[first, last]` (the validity envelope).
    pub flights_range: [f64; 2],
    /// Number of measurements.
    pub points: usize,
}

impl ScaledShape for ResistanceGrowth {
    fn value(self, p: &[f64], n: f64) -> f64 {
        self.factor(p, n)
    }
    fn grad(self, p: &[f64], n: f64, out: &mut [f64]) {
        let g = self.g(p, n);
        out[1] = g;
        if self == ResistanceGrowth::Power {
            out[2] = if n > 0.0 { p[1] * g * n.ln() } else { 0.0 };
        }
    }
}

/// Fits the resistance-growth laws `R(n) = R0 (1 + α g(n))`, `g = n`, `√n` or `n^z`, to
/// resistance measurements `(flights_i, resistance_i)` (Ω) by Levenberg–Marquardt with
/// `R0, α ≥ 0` and `z` in [`POWER_Z_RANGE`], with the same statistics and
/// choice (lowest BIC) as [`fit_capacity`]: `RMSE = √(S/m)`, `AIC = m ln(S/m) + 2k`,
/// `BIC = m ln(S/m) + k ln m`, `k` the law's parameter count (a law needs more points than
/// parameters; with fewer it is left out with a warning).
///
/// The lifetime engine advances `r(n)` by `s · Δr(n)` per flight of stress `s`
/// (`ea_model::resistance`), so with the data's stress known (`stress`) α is also reported at
/// unit stress, `α/s`.
///
/// # Errors
/// Fewer than 3 points (a law has 2 parameters and needs a residual), lengths that differ,
/// non-finite or negative flights, resistances that are not finite and positive, flight counts
/// that do not increase strictly, a stress outside `(0, 1000]`, or no law that converged (each
/// naming the point, 1-based).
pub fn fit_resistance(
    flights: &[f64],
    resistance_ohm: &[f64],
    stress: Option<f64>,
) -> Result<ResistanceFit, FitError> {
    let bad = |m: String| Err(FitError::Problem(m));
    if flights.len() != resistance_ohm.len() {
        return bad(format!(
            "{} flight counts but {} resistances",
            flights.len(),
            resistance_ohm.len()
        ));
    }
    let m = flights.len();
    if m < 3 {
        return bad(format!(
            "{m} resistance measurements: at least 3 are needed (a law has 2 parameters)"
        ));
    }
    check_stress(stress)?;
    check_points(flights, resistance_ohm, "resistance", "ohm")?;
    let n_max = flights[m - 1];
    let two = LevenbergMarquardt::builder()
        .bounds(vec![0.0, 0.0], vec![f64::INFINITY, f64::INFINITY])
        .build()?;
    let (z_lo, z_hi) = POWER_Z_RANGE;
    let three = LevenbergMarquardt::builder()
        .bounds(
            vec![0.0, 0.0, z_lo],
            vec![f64::INFINITY, f64::INFINITY, z_hi],
        )
        .build()?;
    let mut warnings = Vec::new();
    let mut laws = Vec::new();
    let (y0, y1) = (resistance_ohm[0], resistance_ohm[m - 1]);
    for law in ResistanceGrowth::ALL {
        let k = law.param_names().len();
        if m <= k {
            warnings.push(format!(
                "resistance {}: {m} measurements cannot fit {k} parameters and leave a residual: \
                 left out",
                law.name()
            ));
            continue;
        }
        // The power law starts from the linear shape (z = 1).
        let z0 = [0.0, 0.0, 1.0];
        let g_max = law.g(&z0, n_max).max(f64::MIN_POSITIVE);
        let alpha0 = ((y1 / y0 - 1.0) / g_max).max(1e-9);
        let start3 = [y0, alpha0, 1.0];
        let (solver, start) = match law {
            ResistanceGrowth::Power => (&three, &start3[..]),
            _ => (&two, &start3[..2]),
        };
        let problem = ScaledProblem {
            law,
            x: flights,
            y: resistance_ohm,
        };
        let Some(f) = solver
            .minimize(&problem, start)
            .ok()
            .filter(|f| f.params.iter().all(|v| v.is_finite()) && f.sse.is_finite())
        else {
            warnings.push(format!(
                "resistance {}: the fit did not converge",
                law.name()
            ));
            continue;
        };
        if f.params[1] <= 0.0 {
            warnings.push(format!(
                "resistance {}: alpha sits on its bound 0: the data show no growth",
                law.name()
            ));
        }
        if f.std_errors.is_none() {
            warnings.push(format!(
                "resistance {}: the data do not determine both parameters (rank {}): no standard errors",
                law.name(),
                f.rank
            ));
        }
        let mf = m as f64;
        let mse = (f.sse / mf).max(f64::MIN_POSITIVE * 1e10);
        laws.push(ResistanceLawFit {
            law,
            alpha_unit_stress: stress.map(|s| f.params[1] / s),
            params: f.params.clone(),
            std_errors: f.std_errors.clone(),
            rank: f.rank,
            rmse_ohm: f.rms,
            aic: mf * mse.ln() + 2.0 * k as f64,
            bic: mf * mse.ln() + k as f64 * mf.ln(),
            stop: f.stop.as_str(),
        });
    }
    if laws.is_empty() {
        return bad("no resistance law could be fitted to the data".into());
    }
    let chosen = (0..laws.len())
        .min_by(|&a, &b| {
            let key = |i: usize| (laws[i].std_errors.is_none(), laws[i].bic);
            let (ka, kb) = (key(a), key(b));
            ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
        })
        .expect("at least one law");
    Ok(ResistanceFit {
        laws,
        chosen,
        warnings,
        flights_range: [flights[0], n_max],
        points: m,
    })
}

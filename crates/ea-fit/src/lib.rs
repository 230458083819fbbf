//! # ea-fit — least squares for eaplan, on nalgebra
//!
//! One module serves every fit of the project (Traub's `F(D)`, capacity-fade laws in [`fade`]): a
//! Levenberg–Marquardt solver ([`LevenbergMarquardt`]) for a residual function with an analytic
//! or finite-difference Jacobian, optional box bounds, and the statistics of the optimum; and a
//! linear solve ([`linear_least_squares`]) with the same statistics.
//!
//! ## The problem
//!
//! Given residuals `r(p) ∈ ℝᵐ` of `n ≤ m` parameters `p`, minimise the sum of squares
//!
//! ```text
//! S(p) = Σᵢ rᵢ(p)² = ‖r(p)‖²                                            (1)
//! ```
//!
//! ## Levenberg–Marquardt (Marquardt's scaling)
//!
//! With the Jacobian `J = ∂r/∂p` at `p`, a step `δ` solves the damped normal equations
//!
//! ```text
//! (JᵀJ + λ diag(JᵀJ)) δ = −Jᵀr                                         (2)
//! ```
//!
//! solved stably as the linear least-squares problem `min ‖[J; √λ·D] δ + [r; 0]‖` with
//! `D = diag(‖J_{:,k}‖)`: with `J = QR` once per iteration this is the small problem
//! `min ‖[R; √λ·D] δ + [Qᵀr; 0]‖`, solved by singular value decomposition, so a rank-deficient
//! `J` gives the minimum-norm step instead of NaN. A step that lowers `S` is taken and `λ` shrinks (×0.3, the
//! method tends to Gauss–Newton, `λ → 0`); otherwise `λ` grows ×10 and the step is retried.
//! With bounds, the trial point is projected onto the box `lower ≤ p ≤ upper` (projected LM: a
//! simple, robust choice for the few, rarely active bounds of eaplan's fits).
//!
//! It stops ([`Stop`]) when the relative decrease of `S` is below `ftol`, the relative step below
//! `xtol`, the scaled gradient `max_k |(Jᵀr)_k| / (‖J_{:,k}‖‖r‖)` below `gtol`, the residuals
//! vanish, `λ` cannot make progress, or after `max_iterations`.
//!
//! ## Statistics at the optimum `p̂`
//!
//! ```text
//! RMS  = √(S/m)                                                         (3)
//! σ²   = S / (m − n)                                                    (4)
//! Cov  = σ² (JᵀJ)⁻¹ = σ² V Σ⁻² Vᵀ      (J = U Σ Vᵀ)                      (5)
//! se_k = √Cov_kk                                                        (6)
//! ```
//!
//! The numerical rank of `J` counts singular values above `rank_tol · σ_max`. When the rank is
//! below `n` (parameters not determined by the data) or `m ≤ n`, there is no covariance: the fit
//! reports it ([`Fit::rank`], [`Fit::covariance`] = `None`, [`Fit::require_full_rank`]) instead of
//! producing NaN or infinite standard errors.
//!
//! ## Finite differences
//!
//! Without an analytic Jacobian, central differences with step `h_k = ε^{1/3} max(|p_k|, 1)`
//! (`ε` the machine epsilon), 2n residual evaluations per Jacobian, kept inside the bounds.
//!
//! ## Example
//!
//! ```
//! use ea_fit::{LevenbergMarquardt, Problem};
//!
//! /// y = a·exp(−k t): residuals a·exp(−k tᵢ) − yᵢ.
//! struct Decay { t: Vec<f64>, y: Vec<f64> }
//! impl Problem for Decay {
//!     fn residual_count(&self) -> usize { self.t.len() }
//!     fn residuals(&self, p: &[f64], r: &mut [f64]) {
//!         for ((r, t), y) in r.iter_mut().zip(&self.t).zip(&self.y) {
//!             *r = p[0] * (-p[1] * t).exp() - y;
//!         }
//!     }
//! }
//! let t: Vec<f64> = (0..20).map(|k| k as f64 * 0.25).collect();
//! let y = t.iter().map(|t| 3.0 * (-0.7 * t).exp()).collect();
//! let fit = LevenbergMarquardt::builder().build().unwrap()
//!     .minimize(&Decay { t, y }, &[1.0, 0.1]).unwrap();
//! assert!((fit.params[0] - 3.0).abs() < 1e-8 && (fit.params[1] - 0.7).abs() < 1e-8);
//! assert_eq!(fit.rank, 2);
//! ```
//!
//! ## Reference
//!
//! J. J. Moré, "The Levenberg–Marquardt algorithm: implementation and theory", *Numerical
//! Analysis*, Lecture Notes in Mathematics 630 (1978) 105–116, doi:10.1007/BFb0067700.

pub mod fade;
pub mod isotonic;
pub mod linear;
pub mod pooled;

pub use linear::{LinearFit, linear_least_squares};

pub use nalgebra::{DMatrix, DVector};

/// Most QR sweeps of a singular value decomposition (nalgebra's `svd` has no limit, and a
/// non-finite entry can keep it sweeping forever; far more than a finite matrix of eaplan's
/// sizes needs).
pub const SVD_MAX_ITERATIONS: usize = 10_000;

/// The singular value decomposition of `a`, or `None` when `a` has a non-finite entry or the
/// iteration does not converge within [`SVD_MAX_ITERATIONS`]: never a hang (audit G4).
pub(crate) fn svd(
    a: DMatrix<f64>,
    compute_u: bool,
    compute_v: bool,
) -> Option<nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::Dyn>> {
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    // nalgebra's own tolerance of `svd` (5 ε), so that results are those of `svd`
    a.try_svd(compute_u, compute_v, 5.0 * f64::EPSILON, SVD_MAX_ITERATIONS)
}

/// Errors of a fit: invalid settings or inputs, never a numerical failure dressed as a number.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// A solver setting out of its accepted range.
    #[error("invalid {field} = {value}: expected {expected}")]
    Setting {
        /// The setting.
        field: &'static str,
        /// The rejected value.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// The problem or starting point is not usable.
    #[error("{0}")]
    Problem(String),
    /// The Jacobian at the optimum has rank below the parameter count.
    #[error(
        "the data do not determine the {params} parameters (the Jacobian has rank {rank}): no covariance"
    )]
    RankDeficient {
        /// Numerical rank of the Jacobian.
        rank: usize,
        /// Parameter count.
        params: usize,
    },
}

/// A least-squares problem in argmin's style: residuals, and optionally their Jacobian.
pub trait Problem {
    /// Number of residuals `m`.
    fn residual_count(&self) -> usize;
    /// Writes `r(p)` into `r` (length `m`). Non-finite values mark `p` as not admissible.
    fn residuals(&self, p: &[f64], r: &mut [f64]);
    /// Writes the analytic Jacobian `∂rᵢ/∂p_k` into `jac` (m × n) and returns `true`; the default
    /// returns `false`, and central finite differences are used.
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let _ = (p, jac);
        false
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stop {
    /// The relative decrease of the sum of squares fell below `ftol`.
    CostConverged,
    /// The relative step fell below `xtol`.
    StepConverged,
    /// The scaled gradient fell below `gtol` (a stationary point).
    GradientConverged,
    /// The residuals are (numerically) zero.
    ZeroResidual,
    /// No damping could lower the cost further (the point is a minimum to working precision).
    NoProgress,
    /// `max_iterations` reached before convergence.
    MaxIterations,
}

impl Stop {
    /// `true` for every reason except [`Stop::MaxIterations`].
    pub fn converged(self) -> bool {
        self != Stop::MaxIterations
    }
    /// Stable name: `cost-converged`, `step-converged`, `gradient-converged`, `zero-residual`,
    /// `no-progress`, `max-iterations`.
    pub fn as_str(self) -> &'static str {
        match self {
            Stop::CostConverged => "cost-converged",
            Stop::StepConverged => "step-converged",
            Stop::GradientConverged => "gradient-converged",
            Stop::ZeroResidual => "zero-residual",
            Stop::NoProgress => "no-progress",
            Stop::MaxIterations => "max-iterations",
        }
    }
}

/// The result of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// Parameters at the optimum.
    pub params: Vec<f64>,
    /// Sum of squared residuals `S` (Eq. 1).
    pub sse: f64,
    /// `√(S/m)` (Eq. 3).
    pub rms: f64,
    /// Residual variance `S/(m − n)` (Eq. 4); `None` when `m ≤ n`.
    pub sigma2: Option<f64>,
    /// Numerical rank of the Jacobian at the optimum.
    pub rank: usize,
    /// `σ²(JᵀJ)⁻¹` (Eq. 5); `None` when the rank is below `n` or `m ≤ n`.
    pub covariance: Option<DMatrix<f64>>,
    /// Standard errors (Eq. 6); `None` with the covariance.
    pub std_errors: Option<Vec<f64>>,
    /// Iterations taken.
    pub iterations: usize,
    /// Residual evaluations.
    pub evaluations: usize,
    /// Why the solver stopped.
    pub stop: Stop,
    /// Residual count `m`.
    pub residual_count: usize,
}

impl Fit {
    /// `Ok` when the parameters are determined (full rank and `m > n`).
    ///
    /// # Errors
    /// [`FitError::RankDeficient`].
    pub fn require_full_rank(&self) -> Result<(), FitError> {
        if self.covariance.is_some() {
            Ok(())
        } else {
            Err(FitError::RankDeficient {
                rank: self.rank,
                params: self.params.len(),
            })
        }
    }
}

/// The settings of a [`LevenbergMarquardt`] solver: collected by its builder, checked by
/// [`LmBuilder::build`] and then held by the solver.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LmSettings {
    max_iterations: usize,
    ftol: f64,
    xtol: f64,
    gtol: f64,
    initial_lambda: f64,
    rank_tol: f64,
}

impl Default for LmSettings {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            ftol: 1e-14,
            xtol: 1e-14,
            gtol: 1e-14,
            initial_lambda: 1e-3,
            rank_tol: 1e-10,
        }
    }
}

/// Builder of a [`LevenbergMarquardt`] solver; [`LmBuilder::build`] validates the settings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LmBuilder {
    settings: LmSettings,
    lower: Option<Vec<f64>>,
    upper: Option<Vec<f64>>,
}

/// Builder setters that store their argument in the setting of the same name.
macro_rules! setters {
    ($($(#[$doc:meta])* $name:ident: $ty:ty;)*) => {$(
        $(#[$doc])*
        pub fn $name(mut self, v: $ty) -> Self {
            self.settings.$name = v;
            self
        }
    )*};
}

impl LmBuilder {
    setters! {
        /// Largest number of iterations (default 500, accepted 1..=1 000 000).
        max_iterations: usize;
        /// Relative cost-decrease tolerance (default 1e-14, accepted in `[0, 1)`).
        ftol: f64;
        /// Relative step tolerance (default 1e-14, accepted in `[0, 1)`).
        xtol: f64;
        /// Scaled-gradient tolerance (default 1e-14, accepted in `[0, 1)`).
        gtol: f64;
        /// Starting damping `λ` (default 1e-3, accepted in `(0, 1e10]`).
        initial_lambda: f64;
        /// Relative singular-value threshold of the rank (default 1e-10, accepted in `(0, 1)`).
        rank_tol: f64;
    }
    /// Box bounds `lower ≤ p ≤ upper` (use ±∞ for a free side); checked against the start.
    pub fn bounds(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.lower = Some(lower);
        self.upper = Some(upper);
        self
    }

    /// The solver.
    ///
    /// # Errors
    /// A setting outside its range, or bounds of different lengths, NaN or with `lower > upper`.
    pub fn build(self) -> Result<LevenbergMarquardt, FitError> {
        let s = self.settings;
        let unit = |field: &'static str, v: f64| {
            if v.is_finite() && (0.0..1.0).contains(&v) {
                Ok(())
            } else {
                Err(FitError::Setting {
                    field,
                    value: v.to_string(),
                    expected: "a finite number in [0, 1)",
                })
            }
        };
        unit("ftol", s.ftol)?;
        unit("xtol", s.xtol)?;
        unit("gtol", s.gtol)?;
        if !(1..=1_000_000).contains(&s.max_iterations) {
            return Err(FitError::Setting {
                field: "max_iterations",
                value: s.max_iterations.to_string(),
                expected: "an integer in 1..=1000000",
            });
        }
        if !(s.initial_lambda.is_finite() && s.initial_lambda > 0.0 && s.initial_lambda <= 1e10) {
            return Err(FitError::Setting {
                field: "initial_lambda",
                value: s.initial_lambda.to_string(),
                expected: "a finite number in (0, 1e10]",
            });
        }
        if !(s.rank_tol.is_finite() && s.rank_tol > 0.0 && s.rank_tol < 1.0) {
            return Err(FitError::Setting {
                field: "rank_tol",
                value: s.rank_tol.to_string(),
                expected: "a finite number in (0, 1)",
            });
        }
        let bounds = match (self.lower, self.upper) {
            (Some(lo), Some(hi)) => {
                if lo.len() != hi.len() {
                    return Err(FitError::Problem(format!(
                        "bounds: {} lower but {} upper values",
                        lo.len(),
                        hi.len()
                    )));
                }
                for (k, (l, h)) in lo.iter().zip(&hi).enumerate() {
                    if l.is_nan() || h.is_nan() || l > h {
                        return Err(FitError::Problem(format!(
                            "bounds of parameter {k}: [{l}, {h}] is not an interval"
                        )));
                    }
                }
                Some((lo, hi))
            }
            _ => None,
        };
        Ok(LevenbergMarquardt {
            settings: s,
            bounds,
        })
    }
}

/// A validated Levenberg–Marquardt solver (see the module docs for the method).
#[derive(Debug, Clone, PartialEq)]
pub struct LevenbergMarquardt {
    settings: LmSettings,
    bounds: Option<(Vec<f64>, Vec<f64>)>,
}

struct Counter<'a, P: Problem + ?Sized> {
    problem: &'a P,
    evaluations: usize,
}

impl<P: Problem + ?Sized> Counter<'_, P> {
    fn sse(&mut self, p: &[f64], r: &mut [f64]) -> f64 {
        self.evaluations += 1;
        self.problem.residuals(p, r);
        let s: f64 = r.iter().map(|v| v * v).sum();
        if s.is_finite() { s } else { f64::INFINITY }
    }
}

impl LevenbergMarquardt {
    /// A builder with the default settings.
    pub fn builder() -> LmBuilder {
        LmBuilder::default()
    }

    fn project(&self, p: &mut [f64]) {
        if let Some((lo, hi)) = &self.bounds {
            for ((v, l), h) in p.iter_mut().zip(lo).zip(hi) {
                *v = v.clamp(*l, *h);
            }
        }
    }

    fn jacobian<P: Problem + ?Sized>(
        &self,
        c: &mut Counter<'_, P>,
        p: &[f64],
        jac: &mut DMatrix<f64>,
        work: (&mut [f64], &mut [f64]),
    ) {
        if c.problem.jacobian(p, jac) {
            return;
        }
        let (rp, rm) = work;
        let h0 = f64::EPSILON.cbrt();
        let mut q = p.to_vec();
        for k in 0..p.len() {
            let h = h0 * p[k].abs().max(1.0);
            let (mut up, mut dn) = (p[k] + h, p[k] - h);
            if let Some((lo, hi)) = &self.bounds {
                up = up.min(hi[k]);
                dn = dn.max(lo[k]);
            }
            if up == dn {
                jac.column_mut(k).fill(0.0);
                continue;
            }
            q[k] = up;
            c.evaluations += 1;
            c.problem.residuals(&q, rp);
            q[k] = dn;
            c.evaluations += 1;
            c.problem.residuals(&q, rm);
            q[k] = p[k];
            let w = 1.0 / (up - dn);
            for i in 0..rp.len() {
                jac[(i, k)] = (rp[i] - rm[i]) * w;
            }
        }
    }

    /// Minimises `‖r(p)‖²` from `start`.
    ///
    /// # Errors
    /// No parameters, fewer residuals than parameters, a start of the wrong length, outside the
    /// bounds or where the residuals are not finite.
    pub fn minimize<P: Problem + ?Sized>(
        &self,
        problem: &P,
        start: &[f64],
    ) -> Result<Fit, FitError> {
        let n = start.len();
        let m = problem.residual_count();
        self.check_start(start, m)?;
        let mut c = Counter {
            problem,
            evaluations: 0,
        };
        let mut s = LmState {
            p: start.to_vec(),
            r: vec![0.0; m],
            cost: 0.0,
            lambda: self.settings.initial_lambda,
        };
        s.cost = c.sse(&s.p, &mut s.r);
        if !s.cost.is_finite() {
            return Err(FitError::Problem(
                "the residuals are not finite at the starting point".into(),
            ));
        }
        let mut w = LmWork {
            jac: DMatrix::<f64>::zeros(m, n),
            w1: vec![0.0; m],
            w2: vec![0.0; m],
            trial: vec![0.0; n],
            r_trial: vec![0.0; m],
            aug: DMatrix::<f64>::zeros(2 * n, n),
            rhs: DVector::<f64>::zeros(2 * n),
        };
        let mut stop = Stop::MaxIterations;
        let mut iterations = 0;
        while iterations < self.settings.max_iterations {
            iterations += 1;
            if let Some(why) = self.iterate(&mut c, &mut s, &mut w) {
                stop = why;
                break;
            }
        }
        // statistics at the optimum
        let (p, cost) = (s.p, s.cost);
        self.jacobian(&mut c, &p, &mut w.jac, (&mut w.w1, &mut w.w2));
        let (rank, covariance) = covariance(&w.jac, cost, self.settings.rank_tol);
        let sigma2 = (m > n).then(|| cost / (m - n) as f64);
        let std_errors = covariance
            .as_ref()
            .map(|cv| (0..n).map(|k| cv[(k, k)].max(0.0).sqrt()).collect());
        Ok(Fit {
            params: p,
            sse: cost,
            rms: (cost / m as f64).sqrt(),
            sigma2,
            rank,
            covariance,
            std_errors,
            iterations,
            evaluations: c.evaluations,
            stop,
            residual_count: m,
        })
    }

    /// Refuses no parameters, fewer than `m` residuals, or a `start` of the wrong length or
    /// outside the bounds.
    fn check_start(&self, start: &[f64], m: usize) -> Result<(), FitError> {
        let n = start.len();
        if n == 0 {
            return Err(FitError::Problem("no parameters to fit".into()));
        }
        if m < n {
            return Err(FitError::Problem(format!(
                "{m} residuals cannot determine {n} parameters"
            )));
        }
        if let Some((lo, hi)) = &self.bounds {
            if lo.len() != n {
                return Err(FitError::Problem(format!(
                    "{} bounds for {n} parameters",
                    lo.len()
                )));
            }
            for k in 0..n {
                if !(start[k] >= lo[k] && start[k] <= hi[k]) {
                    return Err(FitError::Problem(format!(
                        "start of parameter {k} = {} is outside its bounds [{}, {}]",
                        start[k], lo[k], hi[k]
                    )));
                }
            }
        }
        Ok(())
    }

    /// One iteration: the Jacobian at `s.p`, the convergence of the gradient, then the damped
    /// steps until one lowers the cost; `Some` when the solver stops, and why.
    fn iterate<P: Problem + ?Sized>(
        &self,
        c: &mut Counter<'_, P>,
        s: &mut LmState,
        w: &mut LmWork,
    ) -> Option<Stop> {
        let (m, n) = w.jac.shape();
        if s.cost == 0.0 {
            return Some(Stop::ZeroResidual);
        }
        self.jacobian(c, &s.p, &mut w.jac, (&mut w.w1, &mut w.w2));
        if w.jac.iter().any(|v| !v.is_finite()) {
            // the residuals are finite here but not their slopes: no step can be trusted
            return Some(Stop::NoProgress);
        }
        let norms: Vec<f64> = (0..n).map(|k| w.jac.column(k).norm()).collect();
        let rnorm = s.cost.sqrt();
        let g = w.jac.tr_mul(&DVector::from_column_slice(&s.r));
        let gscaled = (0..n)
            .filter(|&k| norms[k] > 0.0)
            .map(|k| g[k].abs() / (norms[k] * rnorm))
            .fold(0.0, f64::max);
        if gscaled <= self.settings.gtol {
            return Some(Stop::GradientConverged);
        }
        let dmax = norms
            .iter()
            .cloned()
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        // J = QR once per iteration: ‖[J; √λD]δ + [r; 0]‖ = ‖[R; √λD]δ + [Qᵀr; 0]‖ + const,
        // so each damping trial solves a small 2n × n problem.
        let qr = w.jac.clone().qr();
        let rmat = qr.r();
        let mut qtr = DVector::from_iterator(m, s.r.iter().map(|v| -v));
        qr.q_tr_mul(&mut qtr);
        let f = Factors {
            rmat,
            qtr,
            norms,
            dmax,
        };
        loop {
            if let Some(accepted) = self.damped_step(c, s, w, &f) {
                return accepted;
            }
            s.lambda *= 10.0;
            if s.lambda > 1e16 {
                return Some(Stop::NoProgress);
            }
        }
    }

    /// The step at the damping `s.lambda`, taken when it lowers the cost: `Some(None)` taken,
    /// `Some(Some(stop))` taken and converged, `None` refused (a larger damping is next).
    fn damped_step<P: Problem + ?Sized>(
        &self,
        c: &mut Counter<'_, P>,
        s: &mut LmState,
        w: &mut LmWork,
        f: &Factors,
    ) -> Option<Option<Stop>> {
        let n = w.trial.len();
        w.aug.view_mut((0, 0), (n, n)).copy_from(&f.rmat);
        w.aug.view_mut((n, 0), (n, n)).fill(0.0);
        let sl = s.lambda.sqrt();
        for k in 0..n {
            // a zero column is damped on the scale of the others
            w.aug[(n + k, k)] = sl * f.norms[k].max(1e-12 * f.dmax);
        }
        for k in 0..n {
            w.rhs[k] = f.qtr[k];
            w.rhs[n + k] = 0.0;
        }
        let step = svd(w.aug.clone(), true, true).and_then(|svd| {
            let smax = svd.singular_values.max();
            svd.solve(&w.rhs, self.settings.rank_tol * smax).ok()
        });
        let step = step.filter(|s| s.iter().all(|v| v.is_finite()))?;
        for k in 0..n {
            w.trial[k] = s.p[k] + step[k];
        }
        self.project(&mut w.trial);
        let new_cost = c.sse(&w.trial, &mut w.r_trial);
        if new_cost >= s.cost {
            return None;
        }
        let rel_cost = (s.cost - new_cost) / s.cost;
        let pnorm = s.p.iter().map(|v| v * v).sum::<f64>().sqrt();
        let snorm = w
            .trial
            .iter()
            .zip(&s.p)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        s.p.copy_from_slice(&w.trial);
        s.r.copy_from_slice(&w.r_trial);
        s.cost = new_cost;
        s.lambda = (s.lambda * 0.3).max(1e-15);
        Some(if s.cost == 0.0 {
            Some(Stop::ZeroResidual)
        } else if rel_cost <= self.settings.ftol {
            Some(Stop::CostConverged)
        } else if snorm <= self.settings.xtol * (pnorm + self.settings.xtol) {
            Some(Stop::StepConverged)
        } else {
            None
        })
    }
}

/// The solver's point: parameters, residuals, cost and damping.
struct LmState {
    /// The parameters.
    p: Vec<f64>,
    /// Their residuals.
    r: Vec<f64>,
    /// `‖r‖²`.
    cost: f64,
    /// The damping λ.
    lambda: f64,
}

/// The solver's work space, allocated once.
struct LmWork {
    /// The Jacobian, `m × n`.
    jac: DMatrix<f64>,
    /// Residual buffers of the finite differences.
    w1: Vec<f64>,
    /// The second one.
    w2: Vec<f64>,
    /// A trial point.
    trial: Vec<f64>,
    /// Its residuals.
    r_trial: Vec<f64>,
    /// `[R; √λD]`, `2n × n`.
    aug: DMatrix<f64>,
    /// `[Qᵀ(−r); 0]`.
    rhs: DVector<f64>,
}

/// An iteration's factored Jacobian, shared by its damping trials.
struct Factors {
    /// `R` of `J = QR`.
    rmat: DMatrix<f64>,
    /// `Qᵀ(−r)`.
    qtr: DVector<f64>,
    /// The Jacobian's column norms (the damping's scale `D`).
    norms: Vec<f64>,
    /// The largest of them (at least the least positive number).
    dmax: f64,
}

/// Rank of `jac` and `σ²(JᵀJ)⁻¹` (Eq. 5) when of full rank and `m > n`, `σ² = sse/(m − n)`.
pub(crate) fn covariance(
    jac: &DMatrix<f64>,
    sse: f64,
    rank_tol: f64,
) -> (usize, Option<DMatrix<f64>>) {
    let (m, n) = jac.shape();
    if m <= n {
        return (rank(jac, rank_tol), None);
    }
    covariance_with(jac, sse / (m - n) as f64, rank_tol)
}

/// The numerical rank of `jac` (0 when it has a non-finite entry).
fn rank(jac: &DMatrix<f64>, rank_tol: f64) -> usize {
    svd(jac.clone(), false, false).map_or(0, |svd| {
        let s = &svd.singular_values;
        let smax = s.max();
        if smax > 0.0 {
            s.iter().filter(|&&v| v > rank_tol * smax).count()
        } else {
            0
        }
    })
}

/// Rank of `jac` and `σ²(JᵀJ)⁻¹` for a given `σ²`, when of full rank.
pub(crate) fn covariance_with(
    jac: &DMatrix<f64>,
    sigma2: f64,
    rank_tol: f64,
) -> (usize, Option<DMatrix<f64>>) {
    let n = jac.ncols();
    let Some(svd) = svd(jac.clone(), false, true) else {
        return (0, None);
    };
    let s = &svd.singular_values;
    let smax = s.max();
    let rank = if smax > 0.0 {
        s.iter().filter(|&&v| v > rank_tol * smax).count()
    } else {
        0
    };
    if rank < n {
        return (rank, None);
    }
    let vt = svd.v_t.expect("V requested");
    let mut cov = DMatrix::<f64>::zeros(n, n);
    for a in 0..n {
        for b in 0..n {
            let mut acc = 0.0;
            for k in 0..n {
                acc += vt[(k, a)] * vt[(k, b)] / (s[k] * s[k]);
            }
            cov[(a, b)] = sigma2 * acc;
        }
    }
    if cov.iter().all(|v| v.is_finite()) {
        (rank, Some(cov))
    } else {
        (rank, None)
    }
}

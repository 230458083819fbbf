//! Pooled capacity-fade fits across packs (issue 21 §2): one shared law, a per-pack factor on
//! the fade rate with a fitted log-normal spread, the population prior of a new pack and each
//! pack's posterior given its own checks.
//!
//! ## The model
//!
//! Pack `j` (of `J ≥ 2`, each with `m_j ≥ 3` capacity checks `(n_i, y_i)`, Ah) follows the law
//! of [`crate::fade`] with its own initial capacity `Q0_j` and its own fade rate, a factor on the
//! law's α (on α and α₄ together for the √n + exponential law):
//!
//! ```text
//! y_i = Q0_j (1 − e^{a_j} h(n_i; θ)) + ε_i,      ε_i ~ N(0, σ_ε²)
//! a_j = μ + b_j,                                 b_j ~ N(0, σ²)      (random effect)
//! h(n) = n | √n | n^z | √n + r e^{n/β}         (linear, sqrt, power, sqrt-exp; α₄ = α r)
//! ```
//!
//! so the pack's factor `f_j = e^{b_j}` is log-normal with median 1 and log-spread `σ`, as a
//! fleet's `[[group]] alpha_spread = σ` draws it. The shape `θ` (`z`; `r, β`) and the noise are
//! shared.
//!
//! ## Estimation (two stages, stated)
//!
//! 1. **Shape and noise, fixed effects.** All packs by one Levenberg–Marquardt least squares
//!    over `(Q0_j, a_j)_j` and `θ` (analytic Jacobian; the bounds of the single fit:
//!    `z ∈ [0.05, 2]`, `β ∈ [n_max/20, 2 n_max]`, `r ≥ 0`). With `M = Σ m_j` checks,
//!    `P = 2J + dim θ` parameters and `S` the sum of squares: `σ_ε² = S/(M − P)` and
//!    `BIC = M ln(S/M) + P ln M`, the law of lowest BIC chosen as the single fit chooses it, and
//!    the laws mixed in the predictions by their Schwarz weights `w ∝ e^{−ΔBIC/2}` (on hundreds
//!    of pooled checks one law usually takes all the weight).
//! 2. **Spread, marginal likelihood.** With `θ` and `σ_ε` held at their stage-1 values and
//!    each pack's `Q0_j` profiled out (its least-squares value given `a`, closed form:
//!    `S_j(a) = Σy² − (Σ y s)²/Σ s²`, `s_i = 1 − e^a h(n_i)`), `(μ, σ)` maximise
//!
//!    ```text
//!    ℓ(μ, σ) = Σ_j ln ∫ N(a; μ, σ²) exp(−S_j(a) / 2σ_ε²) da
//!    ```
//!
//!    each integral by the trapezoid rule on 81 nodes over ±8 standard deviations about the
//!    integrand's mode (found by golden section, its curvature by central differences: an
//!    adaptive quadrature, exact to rounding for these smooth, single-peaked integrands).
//!    `ℓ` is maximised by golden section over `ln σ ∈ [ln 10⁻³, ln 3]`, `μ` inside by the
//!    fixed point of `μ = mean_j E[a_j | μ, σ]` (where `∂ℓ/∂μ = 0`); the standard errors of `μ` and `σ` are those of the observed information, the
//!    inverse of `−∇²ℓ` by central differences. The uncertainty of `θ` and `σ_ε` is not carried
//!    into them (empirical Bayes).
//!
//! ## Prior and posteriors
//!
//! The **population prior** of a new pack is `a ~ N(μ̂, σ̂² + se(μ̂)²)` (the spread, widened by
//! the uncertainty of the population's median). A pack's **posterior** given its own checks is
//! that prior times `exp(−S_j(a)/2σ_ε²)`, on 201 trapezoid nodes (as above); its factor
//! `e^{a − μ̂}` has mean, P10, P50 and P90 from it, and its flights to `SOH = eol` (as
//! [`flights_to`] finds them, from the law's SOH at `n = 0`) are the percentiles of the laws'
//! posteriors pooled with their weights. No checks give the prior; one check says nothing of
//! the fade (its `Q0` is free) and gives the prior too. A pack with many checks tends to its own
//! least-squares fit with the shared shape (`tests/pooled.rs`).
//!
//! ## Covariates (optional)
//!
//! With per-pack covariates `x_j` (a load, DOD, C-rate, charge rate, temperature: one value per
//! pack, [`PooledOptions::covariates`]) the log-rate regresses on them:
//!
//! ```text
//! a_j = μ + β · (x_j − x̄) + b_j,      b_j ~ N(0, σ²)
//! ```
//!
//! (`x̄` the packs' mean), so `σ` is the spread the covariates leave unexplained. Stage 1 is
//! unchanged (each pack's `a_j` is free there, so the law's shape, noise, BIC and the choice of
//! law do not depend on the covariates). Stage 2 maximises `ℓ(μ, β, σ)`, each pack's integral
//! under its own prior mean `m_j = μ + β·(x_j − x̄)`: golden section over `ln σ` as above, and
//! inside it `(μ, β)` by the fixed point of the least squares of the packs' posterior means
//! `E[a_j | μ, β, σ]` on `(1, x_j − x̄)` (where `∇_{μ,β} ℓ = 0`); the standard errors from the
//! inverse of `−∇²ℓ` over `(μ, β, σ)` by central differences. The population is stated at a
//! reference `x_ref` ([`Covariate::reference`], default `x̄`): `μ_ref = μ + β·(x_ref − x̄)` with
//! `se(μ_ref)² = gᵀ C g`, `g = (1, x_ref − x̄)`, `C` the covariance of `(μ, β)`; the typical α is
//! `e^{μ_ref}` and a pack's factor is `e^{a − μ_ref}` (its covariates' share included). A pack's
//! prior is `N(m_j, σ² + g_jᵀ C g_j)`, `g_j = (1, x_j − x̄)`: each pack in the fit uses its own
//! covariates, and a new pack its own ([`PooledFit::posterior_at`]) or the reference
//! ([`PooledFit::posterior`], and the population prior). Without covariates the fit is the one
//! above, bit for bit (`tests/pooled.rs`). Assumption: the covariate acts on the log fade rate
//! linearly (give `ln x` as the column for a power law in `x`).
//!
//! Calibration (`tests/pooled.rs`, populations of 15 packs, σ = 0.3): σ̂ within one standard
//! error of σ in 52.5 % (√n) and 65 % (linear) of 40 populations, within two in 95 % and
//! 87.5 %; the P10–P90 of a new pack given its checks over the first 30 % of its life holds
//! its true life in 79.0 % (linear), 78.8 % (√n), 79.1 % (√n + exponential) and 78.4 %
//! (power) of 2000 packs per law. Leave one pack out on the UCF/NASA ALT packs: the README.
//!
//! Assumptions: the packs share the law's shape and differ by one factor on the fade rate
//! (packs flown at other loads differ in more than that, see the README's leave-one-pack-out
//! table); Gaussian, independent check noise of one size for every pack; each log-posterior is
//! single-peaked (true for these laws: `S_j(a)` has one minimum in `a`).
//!
//! ## Example
//!
//! ```
//! use ea_fit::fade::CapacityLaw;
//! use ea_fit::pooled::{PoolPack, PooledOptions, fit_pooled};
//!
//! // four packs of one √n law, fade factors 0.8, 0.9, 1.1, 1.25
//! let packs: Vec<PoolPack> = [0.8, 0.9, 1.1, 1.25]
//!     .iter()
//!     .enumerate()
//!     .map(|(j, f)| {
//!         let flights: Vec<f64> = (0..12).map(|k| 50.0 * k as f64).collect();
//!         let capacity_ah = flights
//!             .iter()
//!             .enumerate()
//!             .map(|(k, n)| 3.0 * (1.0 - 0.005 * f * n.sqrt()) + 0.002 * ((k + j) % 3) as f64)
//!             .collect();
//!         PoolPack { name: format!("p{j}"), flights, capacity_ah }
//!     })
//!     .collect();
//! let fit = fit_pooled(&packs, &PooledOptions::default()).unwrap();
//! let law = &fit.laws[fit.chosen];
//! assert_eq!(law.law, CapacityLaw::Sqrt);
//! assert!(law.sigma > 0.1 && law.sigma < 0.4, "{}", law.sigma);
//! let p = &fit.packs[3];
//! assert!(p.factor.p50 > 1.1 && p.factor.p10 < p.factor.p50 && p.factor.p50 < p.factor.p90);
//! ```

use nalgebra::DMatrix;

use crate::fade::{CapacityLaw, MAX_FLIGHTS, flights_to, short, weighted_percentiles};
use crate::{FitError, LevenbergMarquardt, Problem};

/// One pack's capacity checks.
#[derive(Debug, Clone, PartialEq)]
pub struct PoolPack {
    /// The pack's name (the `--cell-col` value).
    pub name: String,
    /// Flights (or cycles) of the checks, increasing.
    pub flights: Vec<f64>,
    /// Capacities, Ah.
    pub capacity_ah: Vec<f64>,
}

/// A per-pack covariate of a pooled fit (module docs, "Covariates").
#[derive(Debug, Clone, PartialEq)]
pub struct Covariate {
    /// Its name (the column's).
    pub name: String,
    /// One value per pack, in the packs' order; finite, not all equal.
    pub values: Vec<f64>,
    /// The value at which the population (its typical α, a new pack's prior, a block) is
    /// stated; `None`: the packs' mean.
    pub reference: Option<f64>,
}

/// Options of [`fit_pooled`].
#[derive(Debug, Clone, PartialEq)]
pub struct PooledOptions {
    /// End-of-life threshold on `SOH`, in `(0, 1)`.
    pub eol_soh: f64,
    /// The laws fitted (default: every law).
    pub laws: Vec<CapacityLaw>,
    /// Per-pack covariates of the log fade rate (default: none).
    pub covariates: Vec<Covariate>,
}

impl Default for PooledOptions {
    fn default() -> Self {
        Self {
            eol_soh: 0.8,
            laws: CapacityLaw::ALL.to_vec(),
            covariates: Vec::new(),
        }
    }
}

/// A covariate's fitted slope in one law's population.
#[derive(Debug, Clone, PartialEq)]
pub struct CovariateSlope {
    /// The covariate.
    pub name: String,
    /// `β`: the change of `ln α` per unit of the covariate.
    pub slope: f64,
    /// Its standard error; `None` when not determined.
    pub slope_se: Option<f64>,
    /// The reference value the population is stated at.
    pub reference: f64,
    /// The packs' mean.
    pub mean: f64,
}

/// Most cells (or packs) of a pooled fit.
pub const MAX_POOLED_PACKS: usize = 100;

/// Most capacity checks of a pooled fit, over all its cells.
pub const MAX_POOLED_CHECKS: usize = 5_000;

/// Smallest and largest spread `σ` searched.
pub const SIGMA_RANGE: (f64, f64) = (1e-3, 3.0);

/// One law's population.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledLaw {
    /// The law.
    pub law: CapacityLaw,
    /// The typical pack, in [`CapacityLaw::param_names`] order: `Q0` the packs' mean, `α = e^μ`
    /// (and `α₄ = e^μ r`), the shared shape.
    pub params: Vec<f64>,
    /// Standard errors of the shared shape parameters (`z`; `r`, `β`) from the stage-1 fit, in
    /// order; empty for the linear and √n laws, `None` when not determined.
    pub shape_se: Option<Vec<f64>>,
    /// `μ`, the log of the typical α.
    pub mu: f64,
    /// Standard error of `μ`.
    pub mu_se: f64,
    /// `σ`, the pack-to-pack spread of `ln α` (a fleet's `alpha_spread`).
    pub sigma: f64,
    /// Standard error of `σ`; `None` when `σ` sits on a bound of [`SIGMA_RANGE`].
    pub sigma_se: Option<f64>,
    /// `σ_ε`, the checks' noise about the law, Ah.
    pub noise_ah: f64,
    /// Bayesian information criterion of the stage-1 fit.
    pub bic: f64,
    /// Its weight in the predictions' mixture.
    pub weight: f64,
    /// The maximised log marginal likelihood `ℓ(μ̂, σ̂)` (up to a constant).
    pub log_marginal: f64,
    /// The covariates' slopes (empty without covariates); `mu`, `mu_se` and `params` are then
    /// at the reference values and `sigma` is the spread the covariates leave.
    pub covariates: Vec<CovariateSlope>,
}

/// Percentiles (and mean) of a pack's factor on the fade rate, `e^{a − μ}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FactorBand {
    /// Posterior mean.
    pub mean: f64,
    /// 10th percentile.
    pub p10: f64,
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
}

/// Flights to the threshold: P10, P50, P90, each always a number; one beyond [`MAX_FLIGHTS`]
/// is given as [`MAX_FLIGHTS`] and flagged as a lower bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightsBand {
    /// The threshold on `SOH`.
    pub eol_soh: f64,
    /// P10, P50, P90 of the flights.
    pub flights: [f64; 3],
    /// Whether each is a lower bound (beyond the search horizon).
    pub lower_bound: [bool; 3],
}

/// A pack's posterior (or, without checks, the population prior).
#[derive(Debug, Clone, PartialEq)]
pub struct PackPosterior {
    /// The pack.
    pub name: String,
    /// Its checks.
    pub checks: usize,
    /// Its `Q0` (least squares given its posterior median factor), Ah; the population's mean
    /// with fewer than 2 checks.
    pub q0_ah: f64,
    /// Its factor on the fade rate, under the chosen law.
    pub factor: FactorBand,
    /// Its flights to the threshold, the laws mixed.
    pub prediction: FlightsBand,
    /// The covariate values its prior was taken at (empty without covariates; the reference
    /// values for the population prior).
    pub covariates: Vec<f64>,
}

/// The result of [`fit_pooled`].
#[derive(Debug, Clone, PartialEq)]
pub struct PooledFit {
    /// Every law that could be fitted, in [`CapacityLaw::ALL`] order.
    pub laws: Vec<PooledLaw>,
    /// Index into `laws` of the chosen law (lowest BIC).
    pub chosen: usize,
    /// The population prior of a new pack: its factor and flights.
    pub prior: PackPosterior,
    /// Each pack's posterior given its own checks, in input order.
    pub packs: Vec<PackPosterior>,
    /// What the user should know.
    pub warnings: Vec<String>,
    /// Flight range of the data `[first, last]`.
    pub flights_range: [f64; 2],
    /// Checks over all packs.
    pub checks: usize,
    eol_soh: f64,
    fitted: Vec<Fitted>,
}

/// A law's population as the posteriors use it.
#[derive(Debug, Clone, PartialEq)]
struct Fitted {
    law: CapacityLaw,
    theta: Vec<f64>,
    mu: f64,
    /// Prior standard deviation of a pack's `a`: `√(σ² + se(μ)²)`.
    prior_sd: f64,
    noise: f64,
    q0: f64,
    /// The regression on covariates, if any.
    cov: Option<CovFit>,
}

/// A law's regression of the log-rate on the covariates.
#[derive(Debug, Clone, PartialEq)]
struct CovFit {
    /// The packs' means `x̄`.
    center: Vec<f64>,
    /// The reference values.
    reference: Vec<f64>,
    /// `(μ at x̄, β…)`.
    coef: Vec<f64>,
    /// Their covariance, row-major `(1 + k)²`.
    coef_cov: Vec<f64>,
    sigma: f64,
}

impl Fitted {
    /// The prior `(mean, sd)` of a pack's `a` at covariates `x` (`None`: the reference, the
    /// population prior).
    fn prior_at(&self, x: Option<&[f64]>) -> (f64, f64) {
        match (&self.cov, x) {
            (Some(c), Some(x)) => {
                let g: Vec<f64> = std::iter::once(1.0)
                    .chain(x.iter().zip(&c.center).map(|(v, m)| v - m))
                    .collect();
                let mean: f64 = g.iter().zip(&c.coef).map(|(g, b)| g * b).sum();
                let p = g.len();
                let var: f64 = (0..p)
                    .flat_map(|r| (0..p).map(move |q| (r, q)))
                    .map(|(r, q)| g[r] * c.coef_cov[r * p + q] * g[q])
                    .sum();
                (mean, (c.sigma * c.sigma + var.max(0.0)).sqrt())
            }
            _ => (self.mu, self.prior_sd),
        }
    }
}

/// `h(n; θ)` of a law.
fn shape(law: CapacityLaw, theta: &[f64], n: f64) -> f64 {
    match law {
        CapacityLaw::Linear => n,
        CapacityLaw::Sqrt => n.sqrt(),
        CapacityLaw::Power => n.powf(theta[0]),
        CapacityLaw::SqrtExp => n.sqrt() + theta[0] * (n / theta[1]).exp(),
    }
}

/// The law's parameters (`Q0 = q0`) at log-rate `a`.
fn law_params(law: CapacityLaw, theta: &[f64], a: f64, q0: f64) -> Vec<f64> {
    let e = a.exp();
    match law {
        CapacityLaw::Linear | CapacityLaw::Sqrt => vec![q0, e],
        CapacityLaw::Power => vec![q0, e, theta[0]],
        CapacityLaw::SqrtExp => vec![q0, e, e * theta[0], theta[1]],
    }
}

/// A pack's sums given `θ`: `S(a)` in O(1).
#[derive(Debug, Clone, Copy)]
struct Sums {
    m: f64,
    h1: f64,
    h2: f64,
    y1: f64,
    y2: f64,
    yh: f64,
    h_max: f64,
}

impl Sums {
    fn new(law: CapacityLaw, theta: &[f64], x: &[f64], y: &[f64]) -> Self {
        let mut s = Sums {
            m: x.len() as f64,
            h1: 0.0,
            h2: 0.0,
            y1: 0.0,
            y2: 0.0,
            yh: 0.0,
            h_max: 0.0,
        };
        for (&n, &y) in x.iter().zip(y) {
            let h = shape(law, theta, n);
            s.h1 += h;
            s.h2 += h * h;
            s.y1 += y;
            s.y2 += y * y;
            s.yh += y * h;
            s.h_max = s.h_max.max(h);
        }
        s
    }
    /// The largest `a` with a positive capacity at every check.
    fn a_max(&self) -> f64 {
        if self.m == 0.0 || self.h_max <= 0.0 {
            f64::INFINITY
        } else {
            -self.h_max.ln() - 1e-9
        }
    }
    /// `Σ y s / Σ s²`, the least-squares `Q0` at `a`.
    fn q0(&self, a: f64) -> f64 {
        let e = a.exp();
        (self.y1 - e * self.yh) / (self.m - 2.0 * e * self.h1 + e * e * self.h2)
    }
    /// `S(a)`, `Q0` profiled out; ∞ beyond [`Sums::a_max`]; 0 with fewer than 2 checks.
    fn sse(&self, a: f64) -> f64 {
        if self.m < 2.0 {
            return 0.0;
        }
        if a > self.a_max() {
            return f64::INFINITY;
        }
        let e = a.exp();
        let ss = self.m - 2.0 * e * self.h1 + e * e * self.h2;
        let ys = self.y1 - e * self.yh;
        (self.y2 - ys * ys / ss).max(0.0)
    }
}

/// Golden-section maximum of `f` on `[lo, hi]` (to `tol` in the argument).
fn golden_max(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, tol: f64) -> f64 {
    const R: f64 = 0.618_033_988_749_894_9;
    let mut c = hi - R * (hi - lo);
    let mut d = lo + R * (hi - lo);
    let (mut fc, mut fd) = (f(c), f(d));
    while hi - lo > tol {
        if fc >= fd {
            hi = d;
            d = c;
            fd = fc;
            c = hi - R * (hi - lo);
            fc = f(c);
        } else {
            lo = c;
            c = d;
            fc = fd;
            d = lo + R * (hi - lo);
            fd = f(d);
        }
    }
    0.5 * (lo + hi)
}

/// A pack's log-posterior of `a` on `nodes` trapezoid nodes: `(nodes, log weights, log ∫)`
/// under the prior `N(mu, sd²)` (normalised) and noise `noise` (module docs).
fn posterior_grid(
    s: &Sums,
    mu: f64,
    sd: f64,
    noise: f64,
    nodes: usize,
) -> (Vec<f64>, Vec<f64>, f64) {
    let two_var = 2.0 * noise * noise;
    let log_prior_norm = -(sd * std::f64::consts::TAU.sqrt()).ln();
    let g = |a: f64| -(a - mu).powi(2) / (2.0 * sd * sd) - s.sse(a) / two_var;
    let (a, lw, log_int) = grid(&g, mu, sd, s.a_max(), nodes);
    (a, lw, log_int + log_prior_norm)
}

/// The trapezoid grid of a single-peaked log-density `g` of `a` (unnormalised): the mode by
/// golden section on `[mu − 12 sd − 10, mu + 12 sd + 10]` (clipped at `a_max`), its width from
/// the curvature (at most `sd`), `nodes` nodes over ±8 widths: `(nodes, g at them, ln ∫ e^g)`.
fn grid(
    g: &dyn Fn(f64) -> f64,
    mu: f64,
    sd: f64,
    a_max: f64,
    nodes: usize,
) -> (Vec<f64>, Vec<f64>, f64) {
    let lo = mu - 12.0 * sd - 10.0;
    let hi = (mu + 12.0 * sd + 10.0).min(a_max);
    let mode = golden_max(g, lo, hi, 1e-3 * sd.min(1.0));
    // curvature at the mode, central differences with a step of a tenth of the width
    let curv = |d: f64| -(g(mode + d) - 2.0 * g(mode) + g(mode - d)) / (d * d);
    let mut width = sd;
    for _ in 0..3 {
        let c = curv(0.1 * width);
        if c.is_finite() && c > 0.0 {
            width = (1.0 / c.sqrt()).min(sd);
        } else {
            break;
        }
    }
    let (a0, a1) = (mode - 8.0 * width, (mode + 8.0 * width).min(a_max));
    let step = (a1 - a0) / (nodes - 1) as f64;
    let a: Vec<f64> = (0..nodes).map(|k| a0 + step * k as f64).collect();
    let lw: Vec<f64> = a.iter().map(|&a| g(a)).collect();
    let top = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let sum: f64 = lw
        .iter()
        .enumerate()
        .map(|(k, &v)| (v - top).exp() * if k == 0 || k == nodes - 1 { 0.5 } else { 1.0 })
        .sum();
    (a, lw, top + (sum * step).ln())
}

/// One pack's term of `ℓ` at prior mean `mu` and its posterior mean of `a` (on the grid of
/// [`posterior_grid`]).
fn pack_marginal(s: &Sums, mu: f64, sigma: f64, noise: f64) -> (f64, f64) {
    let (a, lw, l) = posterior_grid(s, mu, sigma, noise, 81);
    let top = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (mut sw, mut swa) = (0.0, 0.0);
    for (a, w) in a.iter().zip(&lw) {
        let w = (w - top).exp();
        sw += w;
        swa += w * a;
    }
    (l, swa / sw)
}

/// `ℓ(μ, σ)` over the packs, and the mean over the packs of their posterior means of `a`.
fn log_marginal(sums: &[Sums], mu: f64, sigma: f64, noise: f64) -> (f64, f64) {
    let (mut ell, mut mean) = (0.0, 0.0);
    for s in sums {
        let (l, m) = pack_marginal(s, mu, sigma, noise);
        ell += l;
        mean += m;
    }
    (ell, mean / sums.len() as f64)
}

/// The `μ` of greatest `ℓ(μ, σ)` from `mu0`: the fixed point of `μ = mean_j E[a_j | μ, σ]`
/// (`∂ℓ/∂μ = Σ_j E[a_j − μ]/σ² = 0`), with its `ℓ`.
fn best_mu(sums: &[Sums], mu0: f64, sigma: f64, noise: f64) -> (f64, f64) {
    let mut mu = mu0;
    let mut ell = f64::NEG_INFINITY;
    for _ in 0..200 {
        let (l, next) = log_marginal(sums, mu, sigma, noise);
        ell = l;
        if (next - mu).abs() < 1e-7 * (1.0 + sigma) {
            return (next, log_marginal(sums, next, sigma, noise).0);
        }
        mu = next;
    }
    (mu, ell)
}

/// The covariates of a pooled fit, checked: the packs' centred design rows `(1, x_j − x̄)` and
/// the least-squares projection onto them.
struct Design {
    names: Vec<String>,
    /// Per pack, its covariate values.
    x: Vec<Vec<f64>>,
    center: Vec<f64>,
    reference: Vec<f64>,
    /// Rows `(1, x_j − x̄)`.
    rows: Vec<Vec<f64>>,
    /// `(GᵀG)⁻¹Gᵀ`, `(1 + k) × J`.
    proj: DMatrix<f64>,
    /// Per covariate, its standard deviation over the packs (the step of the differences).
    scale: Vec<f64>,
}

impl Design {
    fn new(
        packs: &[PoolPack],
        covs: &[Covariate],
        warnings: &mut Vec<String>,
    ) -> Result<Self, FitError> {
        let bad = |m: String| Err(FitError::Problem(m));
        let j = packs.len();
        let k = covs.len();
        if j < k + 3 {
            return bad(format!(
                "{k} covariate(s) need at least {} cells (a median, a slope each and a spread with one cell to spare); got {j}",
                k + 3
            ));
        }
        let mut center = Vec::with_capacity(k);
        let mut reference = Vec::with_capacity(k);
        let mut scale = Vec::with_capacity(k);
        for (i, c) in covs.iter().enumerate() {
            let name = clip(&c.name);
            if covs[..i].iter().any(|o| o.name == c.name) {
                return bad(format!("covariate {name} is given twice"));
            }
            if c.values.len() != j {
                return bad(format!(
                    "covariate {name}: {} values for {j} cells",
                    c.values.len()
                ));
            }
            if let Some((p, v)) = packs.iter().zip(&c.values).find(|(_, v)| !v.is_finite()) {
                return bad(format!(
                    "cell {}: covariate {name} = {v}: expected a finite number",
                    clip(&p.name)
                ));
            }
            let lo = c.values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = c.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
                return bad(format!(
                    "covariate {name} is {} for every cell: a constant says nothing of the spread (drop it)",
                    short(lo)
                ));
            }
            let mean = c.values.iter().sum::<f64>() / j as f64;
            let sd = (c.values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / j as f64).sqrt();
            let r = c.reference.unwrap_or(mean);
            if !r.is_finite() {
                return bad(format!(
                    "covariate {name}: reference value {r}: expected a finite number"
                ));
            }
            if r < lo || r > hi {
                warnings.push(format!(
                    "covariate {name}: the reference value {} lies outside the cells' range [{}, {}]: the population there is an extrapolation of the slope",
                    short(r),
                    short(lo),
                    short(hi)
                ));
            }
            center.push(mean);
            reference.push(r);
            scale.push(sd);
        }
        let x: Vec<Vec<f64>> = (0..j)
            .map(|p| covs.iter().map(|c| c.values[p]).collect())
            .collect();
        let rows: Vec<Vec<f64>> = x
            .iter()
            .map(|xs| {
                std::iter::once(1.0)
                    .chain(xs.iter().zip(&center).map(|(v, m)| v - m))
                    .collect()
            })
            .collect();
        let g = DMatrix::from_fn(j, k + 1, |r, c| rows[r][c]);
        let gtg = g.transpose() * &g;
        // collinear covariates: a singular (or nearly) GᵀG
        let sv = gtg.clone().singular_values();
        let (smax, smin) = (sv.max(), sv.min());
        let inv = (smin > 1e-10 * smax).then(|| gtg.try_inverse()).flatten();
        let Some(inv) = inv else {
            return bad(format!(
                "covariates {} are collinear across the cells: their slopes cannot be told apart",
                covs.iter()
                    .map(|c| clip(&c.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        };
        Ok(Design {
            names: covs.iter().map(|c| c.name.clone()).collect(),
            x,
            center,
            reference,
            rows,
            proj: inv * g.transpose(),
            scale,
        })
    }

    fn values(&self, pack: usize) -> Vec<f64> {
        self.x[pack].clone()
    }

    /// The packs' prior means `G c`.
    fn means(&self, coef: &[f64]) -> Vec<f64> {
        self.rows
            .iter()
            .map(|r| r.iter().zip(coef).map(|(g, c)| g * c).sum())
            .collect()
    }

    /// `(GᵀG)⁻¹Gᵀ v`.
    fn project(&self, v: &[f64]) -> Vec<f64> {
        (0..self.proj.nrows())
            .map(|r| (0..v.len()).map(|q| self.proj[(r, q)] * v[q]).sum())
            .collect()
    }
}

/// `ℓ` over the packs with pack `j`'s prior mean `means[j]`, and the packs' posterior means.
fn log_marginal_means(sums: &[Sums], means: &[f64], sigma: f64, noise: f64) -> (f64, Vec<f64>) {
    let mut ell = 0.0;
    let mut post = Vec::with_capacity(sums.len());
    for (s, &mu) in sums.iter().zip(means) {
        let (l, m) = pack_marginal(s, mu, sigma, noise);
        ell += l;
        post.push(m);
    }
    (ell, post)
}

/// The `(μ, β)` of greatest `ℓ` at `sigma` from `c0`: the fixed point of the least squares of
/// the posterior means on the design, with its `ℓ`.
fn best_coef(sums: &[Sums], d: &Design, c0: &[f64], sigma: f64, noise: f64) -> (Vec<f64>, f64) {
    let mut c = c0.to_vec();
    let mut ell = f64::NEG_INFINITY;
    for _ in 0..400 {
        let (l, post) = log_marginal_means(sums, &d.means(&c), sigma, noise);
        ell = l;
        let next = d.project(&post);
        let step = next
            .iter()
            .zip(&c)
            .zip(std::iter::once(&1.0).chain(&d.scale))
            .map(|((a, b), s)| (a - b).abs() * s)
            .fold(0.0, f64::max);
        c = next;
        if step < 1e-7 * (1.0 + sigma) {
            return (
                c.clone(),
                log_marginal_means(sums, &d.means(&c), sigma, noise).0,
            );
        }
    }
    (c, ell)
}

/// Stage 2 with covariates (module docs).
struct Stage2 {
    mu_ref: f64,
    mu_ref_se: f64,
    sigma: f64,
    sigma_se: Option<f64>,
    l0: f64,
    ln_sigma: f64,
    on_bound: bool,
    cov: CovFit,
    slopes: Vec<CovariateSlope>,
    singular: bool,
}

fn stage2_covariates(sums: &[Sums], own: &[f64], d: &Design, noise: f64) -> Stage2 {
    let (s_lo, s_hi) = (SIGMA_RANGE.0.ln(), SIGMA_RANGE.1.ln());
    let c0 = d.project(own);
    let ln_sigma = golden_max(
        |ls| best_coef(sums, d, &c0, ls.exp(), noise).1,
        s_lo,
        s_hi,
        1e-5,
    );
    let sigma = ln_sigma.exp();
    let coef = best_coef(sums, d, &c0, sigma, noise).0;
    let p = coef.len() + 1; // (μ, β…, σ)
    let at = |v: &[f64]| log_marginal_means(sums, &d.means(&v[..p - 1]), v[p - 1], noise).0;
    let mut x0 = coef.clone();
    x0.push(sigma);
    let l0 = at(&x0);
    // steps: a thousandth of the spread in the prior means, for σ a thousandth of σ
    let base = 1e-3 * sigma.max(1e-2);
    let h: Vec<f64> = std::iter::once(base)
        .chain(d.scale.iter().map(|s| base / s))
        .chain(std::iter::once(1e-3 * sigma))
        .collect();
    let shifted = |moves: &[(usize, f64)]| {
        let mut v = x0.clone();
        for &(i, dv) in moves {
            v[i] += dv;
        }
        at(&v)
    };
    let mut hess = DMatrix::zeros(p, p);
    for a in 0..p {
        hess[(a, a)] = (shifted(&[(a, h[a])]) - 2.0 * l0 + shifted(&[(a, -h[a])])) / (h[a] * h[a]);
        for b in 0..a {
            let v = (shifted(&[(a, h[a]), (b, h[b])])
                - shifted(&[(a, h[a]), (b, -h[b])])
                - shifted(&[(a, -h[a]), (b, h[b])])
                + shifted(&[(a, -h[a]), (b, -h[b])]))
                / (4.0 * h[a] * h[b]);
            hess[(a, b)] = v;
            hess[(b, a)] = v;
        }
    }
    let on_bound = ln_sigma <= s_lo + 1e-4 || ln_sigma >= s_hi - 1e-4;
    let info = -hess;
    let q = p - 1;
    // the covariance of (μ, β) (and σ's variance): the full inverse, or the coefficients' block
    // alone when σ sits on a bound
    let full = (!on_bound).then(|| info.clone().try_inverse()).flatten();
    let full_ok = full
        .as_ref()
        .is_some_and(|c| (0..p).all(|i| c[(i, i)].is_finite() && c[(i, i)] > 0.0));
    let (cc, sigma_var) = if full_ok {
        let c = full.unwrap_or_else(|| DMatrix::zeros(p, p));
        (c.view((0, 0), (q, q)).into_owned(), Some(c[(q, q)]))
    } else {
        let block = info.view((0, 0), (q, q)).into_owned().try_inverse();
        (block.unwrap_or_else(|| DMatrix::zeros(q, q)), None)
    };
    let singular = (0..q).any(|i| !(cc[(i, i)].is_finite() && cc[(i, i)] > 0.0));
    let cc = if singular { DMatrix::zeros(q, q) } else { cc };
    let coef_cov: Vec<f64> = (0..q)
        .flat_map(|r| (0..q).map(move |c| (r, c)))
        .map(|(r, c)| cc[(r, c)])
        .collect();
    let cov = CovFit {
        center: d.center.clone(),
        reference: d.reference.clone(),
        coef: coef.clone(),
        coef_cov,
        sigma,
    };
    let g: Vec<f64> = std::iter::once(1.0)
        .chain(d.reference.iter().zip(&d.center).map(|(r, m)| r - m))
        .collect();
    let mu_ref: f64 = g.iter().zip(&coef).map(|(g, c)| g * c).sum();
    let var_ref: f64 = (0..q)
        .flat_map(|r| (0..q).map(move |c| (r, c)))
        .map(|(r, c)| g[r] * cc[(r, c)] * g[c])
        .sum();
    let slopes = d
        .names
        .iter()
        .enumerate()
        .map(|(i, n)| CovariateSlope {
            name: n.clone(),
            slope: coef[i + 1],
            slope_se: (!singular).then(|| cc[(i + 1, i + 1)].sqrt()),
            reference: d.reference[i],
            mean: d.center[i],
        })
        .collect();
    Stage2 {
        mu_ref,
        mu_ref_se: var_ref.max(0.0).sqrt(),
        sigma,
        sigma_se: sigma_var.filter(|v| *v > 0.0).map(f64::sqrt),
        l0,
        ln_sigma,
        on_bound,
        cov,
        slopes,
        singular,
    }
}

/// The stage-1 least squares: residuals `Q0_j (1 − e^{a_j} h(n_i)) − y_i` over
/// `[Q0_1..J, a_1..J, θ]`.
struct Joint<'a> {
    law: CapacityLaw,
    packs: &'a [PoolPack],
    m: usize,
}

impl Joint<'_> {
    fn split<'p>(&self, p: &'p [f64]) -> (&'p [f64], &'p [f64], &'p [f64]) {
        let j = self.packs.len();
        (&p[..j], &p[j..2 * j], &p[2 * j..])
    }
}

impl Problem for Joint<'_> {
    fn residual_count(&self) -> usize {
        self.m
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        let (q0, a, theta) = self.split(p);
        let mut i = 0;
        for (j, pack) in self.packs.iter().enumerate() {
            let e = a[j].exp();
            for (&n, &y) in pack.flights.iter().zip(&pack.capacity_ah) {
                r[i] = q0[j] * (1.0 - e * shape(self.law, theta, n)) - y;
                i += 1;
            }
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let (q0, a, theta) = self.split(p);
        let jn = self.packs.len();
        jac.fill(0.0);
        let mut i = 0;
        for (j, pack) in self.packs.iter().enumerate() {
            let e = a[j].exp();
            for &n in &pack.flights {
                let h = shape(self.law, theta, n);
                jac[(i, j)] = 1.0 - e * h;
                jac[(i, jn + j)] = -q0[j] * e * h;
                let k = 2 * jn;
                match self.law {
                    CapacityLaw::Power => {
                        let dh = if n > 0.0 { h * n.ln() } else { 0.0 };
                        jac[(i, k)] = -q0[j] * e * dh;
                    }
                    CapacityLaw::SqrtExp => {
                        let x = (n / theta[1]).exp();
                        jac[(i, k)] = -q0[j] * e * x;
                        jac[(i, k + 1)] = q0[j] * e * theta[0] * x * n / (theta[1] * theta[1]);
                    }
                    _ => {}
                }
                i += 1;
            }
        }
        true
    }
}

/// The stage-1 fit of `law`: `(params, sse, covariance)`, the best of its starts.
fn joint_fit(law: CapacityLaw, packs: &[PoolPack], n_max: f64) -> Option<crate::Fit> {
    let j = packs.len();
    let m: usize = packs.iter().map(|p| p.flights.len()).sum();
    let inf = f64::INFINITY;
    let (lo_t, hi_t, starts): (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) = match law {
        CapacityLaw::Linear | CapacityLaw::Sqrt => (vec![], vec![], vec![vec![]]),
        CapacityLaw::Power => (vec![0.05], vec![2.0], vec![vec![0.3], vec![0.5], vec![1.0]]),
        CapacityLaw::SqrtExp => (
            vec![0.0, n_max / 20.0],
            vec![inf, 2.0 * n_max],
            [0.3, 1.0, 2.0]
                .iter()
                .map(|&f| vec![1e-2, f * n_max])
                .collect(),
        ),
    };
    let mut lower = vec![0.0; j];
    lower.extend(vec![-50.0; j]);
    lower.extend(&lo_t);
    let mut upper = vec![inf; j];
    upper.extend(vec![10.0; j]);
    upper.extend(&hi_t);
    let solver = LevenbergMarquardt::builder()
        .bounds(lower, upper)
        .max_iterations(100)
        .build()
        .ok()?;
    let problem = Joint { law, packs, m };
    starts
        .iter()
        .filter_map(|theta| {
            // per pack, the straight line of y on h(n; θ₀): Q0 its intercept, α its slope / Q0
            let mut q0s = Vec::with_capacity(j);
            let mut a_s = Vec::with_capacity(j);
            for p in packs {
                let h: Vec<f64> = p.flights.iter().map(|&n| shape(law, theta, n)).collect();
                let k = h.len() as f64;
                let (mh, my) = (
                    h.iter().sum::<f64>() / k,
                    p.capacity_ah.iter().sum::<f64>() / k,
                );
                let sxx: f64 = h.iter().map(|v| (v - mh).powi(2)).sum();
                let sxy: f64 = h
                    .iter()
                    .zip(&p.capacity_ah)
                    .map(|(a, b)| (a - mh) * (b - my))
                    .sum();
                let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
                let q0 = (my - slope * mh).max(1e-6);
                q0s.push(q0);
                a_s.push((-slope / q0).max(1e-12).ln().clamp(-49.0, 9.0));
            }
            let mut start = q0s;
            start.extend(a_s);
            start.extend(theta);
            solver.minimize(&problem, &start).ok()
        })
        .filter(|f| f.params.iter().all(|v| v.is_finite()) && f.sse.is_finite())
        .min_by(|a, b| a.sse.total_cmp(&b.sse))
}

/// Fits the pooled model (module docs) to the packs' checks and gives each pack's posterior.
///
/// # Errors
/// Fewer than 2 packs or more than [`MAX_POOLED_PACKS`], more than [`MAX_POOLED_CHECKS`] checks
/// in all, a pack with fewer than 3 checks or bad checks (as
/// [`crate::fade::fit_capacity`] names them, with the pack's name), `eol_soh` outside `(0, 1)`,
/// no law, or no law that could be fitted.
pub fn fit_pooled(packs: &[PoolPack], options: &PooledOptions) -> Result<PooledFit, FitError> {
    let bad = |m: String| Err(FitError::Problem(m));
    check_pooled_input(packs, options)?;
    let n_lo = packs
        .iter()
        .map(|p| p.flights[0])
        .fold(f64::INFINITY, f64::min);
    let n_max = packs
        .iter()
        .map(|p| p.flights[p.flights.len() - 1])
        .fold(0.0, f64::max);
    if n_max <= 0.0 {
        return bad("the flight counts span no flights".into());
    }
    let m: usize = packs.iter().map(|p| p.flights.len()).sum();
    let mut warnings = Vec::new();
    let design = if options.covariates.is_empty() {
        None
    } else {
        Some(Design::new(packs, &options.covariates, &mut warnings)?)
    };
    let mut laws = Vec::new();
    let mut fitted = Vec::new();
    for law in CapacityLaw::ALL {
        if !options.laws.contains(&law) {
            continue;
        }
        if let Some((l, pop)) = fit_law(law, packs, design.as_ref(), n_max, &mut warnings) {
            laws.push(l);
            fitted.push(pop);
        }
    }
    if laws.is_empty() {
        return bad("no capacity law could be fitted to the pooled checks".into());
    }
    let chosen = weigh_laws(&mut laws);
    let mut fit = PooledFit {
        laws,
        chosen,
        prior: PackPosterior {
            name: String::new(),
            checks: 0,
            q0_ah: 0.0,
            factor: FactorBand {
                mean: 1.0,
                p10: 1.0,
                p50: 1.0,
                p90: 1.0,
            },
            prediction: FlightsBand {
                eol_soh: options.eol_soh,
                flights: [0.0; 3],
                lower_bound: [false; 3],
            },
            covariates: Vec::new(),
        },
        packs: Vec::new(),
        warnings,
        flights_range: [n_lo, n_max],
        checks: m,
        eol_soh: options.eol_soh,
        fitted,
    };
    fit.prior = fit.posterior_unchecked("population prior (a new pack)", &[], &[], None);
    fit.packs = packs
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let x = design.as_ref().map(|d| d.values(k));
            fit.posterior_unchecked(&p.name, &p.flights, &p.capacity_ah, x.as_deref())
        })
        .collect();
    let lb = fit
        .packs
        .iter()
        .chain([&fit.prior])
        .filter(|p| p.prediction.lower_bound.iter().any(|&b| b))
        .count();
    if lb > 0 {
        fit.warnings.push(format!(
            "{lb} band(s) reach beyond the search horizon of {MAX_FLIGHTS:e} flights: {MAX_FLIGHTS:e} is given as a lower bound"
        ));
    }
    Ok(fit)
}

/// Refuses too few or too many packs or checks, a bad `eol_soh`, no law, or a pack with fewer
/// than 3 checks or bad checks.
fn check_pooled_input(packs: &[PoolPack], options: &PooledOptions) -> Result<(), FitError> {
    let bad = |m: String| Err(FitError::Problem(m));
    if packs.len() < 2 {
        return bad(format!(
            "{} cell: a pooled fit needs at least 2 cells or packs (a spread between them)",
            packs.len()
        ));
    }
    if packs.len() > MAX_POOLED_PACKS {
        return bad(format!(
            "{} cells: a pooled fit takes at most {MAX_POOLED_PACKS} (two parameters each in one least squares)",
            packs.len()
        ));
    }
    let total: usize = packs.iter().map(|p| p.flights.len()).sum();
    if total > MAX_POOLED_CHECKS {
        return bad(format!(
            "{total} capacity checks: a pooled fit takes at most {MAX_POOLED_CHECKS} in all"
        ));
    }
    check_eol(options.eol_soh)?;
    if options.laws.is_empty() {
        return bad("no capacity law to fit".into());
    }
    for p in packs {
        if p.flights.len() < 3 {
            return bad(format!(
                "cell {}: {} capacity checks: a pooled fit needs at least 3 per cell",
                clip(&p.name),
                p.flights.len()
            ));
        }
        check_pack(p)?;
    }
    Ok(())
}

/// One law fitted to the pooled checks (stage 1, then stage 2, module docs): its row and its
/// population, or `None` (said in `warnings`) when too few checks or no convergence.
fn fit_law(
    law: CapacityLaw,
    packs: &[PoolPack],
    design: Option<&Design>,
    n_max: f64,
    warnings: &mut Vec<String>,
) -> Option<(PooledLaw, Fitted)> {
    let m: usize = packs.iter().map(|p| p.flights.len()).sum();
    let k = 2 * packs.len() + law.param_names().len() - 2;
    if m <= k {
        warnings.push(format!(
            "{}: skipped, {m} checks cannot determine {k} parameters with a residual",
            law.name()
        ));
        return None;
    }
    let Some(f) = joint_fit(law, packs, n_max) else {
        warnings.push(format!("{}: the pooled fit did not converge", law.name()));
        return None;
    };
    let j = packs.len();
    let theta = f.params[2 * j..].to_vec();
    let noise = (f.sse / (m - k) as f64).sqrt().max(1e-9);
    let mf = m as f64;
    let bic = mf * (f.sse / mf).max(f64::MIN_POSITIVE * 1e10).ln() + k as f64 * mf.ln();
    let shape_se = f.covariance.as_ref().map(|c| {
        (2 * j..f.params.len())
            .map(|i| c[(i, i)].max(0.0).sqrt())
            .collect()
    });
    shape_bound_warnings(law, &theta, n_max, warnings);
    let sums: Vec<Sums> = packs
        .iter()
        .map(|p| Sums::new(law, &theta, &p.flights, &p.capacity_ah))
        .collect();
    let own = &f.params[j..2 * j];
    let s = spread(law, &sums, own, design, noise, warnings);
    let q0 = f.params[..j].iter().sum::<f64>() / j as f64;
    let pop = Fitted {
        law,
        theta: theta.clone(),
        mu: s.mu,
        prior_sd: (s.sigma * s.sigma + s.mu_se * s.mu_se).sqrt(),
        noise,
        q0,
        cov: s.cov,
    };
    let row = PooledLaw {
        law,
        params: law_params(law, &theta, s.mu, q0),
        shape_se,
        mu: s.mu,
        mu_se: s.mu_se,
        sigma: s.sigma,
        sigma_se: s.sigma_se,
        noise_ah: noise,
        bic,
        weight: 0.0,
        log_marginal: s.l0,
        covariates: s.slopes,
    };
    Some((row, pop))
}

/// Warns of each shared shape parameter `theta` of `law` that sits on its bound.
fn shape_bound_warnings(law: CapacityLaw, theta: &[f64], n_max: f64, warnings: &mut Vec<String>) {
    for (i, name) in law.param_names()[2..].iter().enumerate() {
        let name = if *name == "alpha_exp" {
            "r = alpha_exp/alpha"
        } else {
            name
        };
        let (lo, hi) = match law {
            CapacityLaw::Power => (0.05, 2.0),
            _ if i == 1 => (n_max / 20.0, 2.0 * n_max),
            _ => (0.0, f64::INFINITY),
        };
        let v = theta[i];
        if v <= lo * (1.0 + 1e-9) && lo > 0.0 || v >= hi * (1.0 - 1e-9) {
            warnings.push(format!(
                "{}: the shared {name} = {} sits on its bound: the data do not pin it",
                law.name(),
                short(v)
            ));
        }
    }
}

/// Stage 2's answer (module docs): the population's log-rate and spread, with or without
/// covariates.
struct Spread {
    mu: f64,
    mu_se: f64,
    sigma: f64,
    sigma_se: Option<f64>,
    l0: f64,
    ln_sigma: f64,
    on_bound: bool,
    cov: Option<CovFit>,
    slopes: Vec<CovariateSlope>,
}

/// Stage 2 of `law` on the packs' `sums` and stage-1 log-rates `own` (with the covariates'
/// `design`, if any); warns of a singular information matrix or a spread on its bound.
fn spread(
    law: CapacityLaw,
    sums: &[Sums],
    own: &[f64],
    design: Option<&Design>,
    noise: f64,
    warnings: &mut Vec<String>,
) -> Spread {
    let s_lo = SIGMA_RANGE.0.ln();
    let s = if let Some(d) = design {
        let st = stage2_covariates(sums, own, d, noise);
        if st.singular {
            warnings.push(format!(
                "{}: the standard errors of the covariates' fit could not be determined (its information matrix is singular): the slopes have none and se(mu) is given as 0",
                law.name()
            ));
        }
        Spread {
            mu: st.mu_ref,
            mu_se: st.mu_ref_se,
            sigma: st.sigma,
            sigma_se: st.sigma_se,
            l0: st.l0,
            ln_sigma: st.ln_sigma,
            on_bound: st.on_bound,
            cov: Some(st.cov),
            slopes: st.slopes,
        }
    } else {
        let mu0 = own.iter().sum::<f64>() / own.len() as f64;
        spread_plain(sums, mu0, noise)
    };
    if s.on_bound {
        warnings.push(format!(
            "{}: the spread sigma = {} sits on its bound ({}..{}): {}",
            law.name(),
            short(s.sigma),
            SIGMA_RANGE.0,
            SIGMA_RANGE.1,
            if s.ln_sigma <= s_lo + 1e-4 {
                "the packs differ by no more than their checks' noise; no standard error"
            } else {
                "the packs differ by more than a factor e^3; no standard error"
            }
        ));
    }
    s
}

/// Stage 2 without covariates: the spread maximising the marginal likelihood, the best `mu`
/// at it (from `mu0`), and their standard errors from the observed information.
fn spread_plain(sums: &[Sums], mu0: f64, noise: f64) -> Spread {
    let (s_lo, s_hi) = (SIGMA_RANGE.0.ln(), SIGMA_RANGE.1.ln());
    let ln_sigma = golden_max(|ls| best_mu(sums, mu0, ls.exp(), noise).1, s_lo, s_hi, 1e-5);
    let sigma = ln_sigma.exp();
    let mu = best_mu(sums, mu0, sigma, noise).0;
    let ell = |mu: f64, s: f64| log_marginal(sums, mu, s, noise).0;
    let l0 = ell(mu, sigma);
    // observed information in (μ, σ) by central differences
    let (hm, hs) = (1e-3 * sigma.max(1e-2), 1e-3 * sigma);
    let d_mm = (ell(mu + hm, sigma) - 2.0 * l0 + ell(mu - hm, sigma)) / (hm * hm);
    let d_ss = (ell(mu, sigma + hs) - 2.0 * l0 + ell(mu, sigma - hs)) / (hs * hs);
    let d_ms = (ell(mu + hm, sigma + hs) - ell(mu + hm, sigma - hs) - ell(mu - hm, sigma + hs)
        + ell(mu - hm, sigma - hs))
        / (4.0 * hm * hs);
    let det = d_mm * d_ss - d_ms * d_ms;
    let on_bound = ln_sigma <= s_lo + 1e-4 || ln_sigma >= s_hi - 1e-4;
    let sigma_se = (!on_bound && det > 0.0 && d_ss < 0.0).then(|| (-d_mm / det).sqrt());
    let mu_se = if det > 0.0 && d_mm < 0.0 {
        (-d_ss / det).sqrt()
    } else if d_mm < 0.0 {
        (-1.0 / d_mm).sqrt()
    } else {
        0.0
    };
    Spread {
        mu,
        mu_se,
        sigma,
        sigma_se,
        l0,
        ln_sigma,
        on_bound,
        cov: None,
        slopes: Vec::new(),
    }
}

/// Each law's BIC weight; the index of the chosen (least BIC) law.
fn weigh_laws(laws: &mut [PooledLaw]) -> usize {
    let best = laws.iter().map(|l| l.bic).fold(f64::INFINITY, f64::min);
    let chosen = laws.iter().position(|l| l.bic == best).unwrap_or_default();
    let total: f64 = laws.iter().map(|l| (-(l.bic - best) / 2.0).exp()).sum();
    for l in laws.iter_mut() {
        l.weight = (-(l.bic - best) / 2.0).exp() / total;
    }
    chosen
}

impl PooledFit {
    /// The threshold on `SOH` of the predictions.
    pub fn eol_soh(&self) -> f64 {
        self.eol_soh
    }

    /// The posterior of a pack (in the fit or new) given its checks `(flights, capacity_ah)`
    /// (none: the population prior): its factor on the fade rate and flights to the threshold.
    /// With covariates, the pack is taken at their reference values (see
    /// [`PooledFit::posterior_at`]).
    ///
    /// # Errors
    /// Checks that [`crate::fade::fit_capacity`] would refuse (lengths, non-finite, negative or
    /// non-increasing flights, flights beyond [`MAX_FLIGHTS`], non-positive capacity).
    pub fn posterior(
        &self,
        name: &str,
        flights: &[f64],
        capacity_ah: &[f64],
    ) -> Result<PackPosterior, FitError> {
        check_pack(&PoolPack {
            name: name.to_string(),
            flights: flights.to_vec(),
            capacity_ah: capacity_ah.to_vec(),
        })?;
        Ok(self.posterior_unchecked(name, flights, capacity_ah, None))
    }

    /// The names of the fit's covariates, in order (empty without).
    pub fn covariate_names(&self) -> Vec<String> {
        self.laws
            .first()
            .map(|l| l.covariates.iter().map(|c| c.name.clone()).collect())
            .unwrap_or_default()
    }

    /// As [`PooledFit::posterior`], for a pack with covariate values `covariates` (in the fit's
    /// order, [`PooledFit::covariate_names`]): its prior is the population's at them.
    ///
    /// # Errors
    /// As [`PooledFit::posterior`]; a number of values other than the fit's covariates, or a
    /// value that is not finite.
    pub fn posterior_at(
        &self,
        name: &str,
        flights: &[f64],
        capacity_ah: &[f64],
        covariates: &[f64],
    ) -> Result<PackPosterior, FitError> {
        let names = self.covariate_names();
        if covariates.len() != names.len() {
            return Err(FitError::Problem(format!(
                "cell {}: {} covariate values for a fit with {} covariates",
                clip(name),
                covariates.len(),
                names.len()
            )));
        }
        if let Some((n, v)) = names.iter().zip(covariates).find(|(_, v)| !v.is_finite()) {
            return Err(FitError::Problem(format!(
                "cell {}: covariate {} = {v}: expected a finite number",
                clip(name),
                clip(n)
            )));
        }
        check_pack(&PoolPack {
            name: name.to_string(),
            flights: flights.to_vec(),
            capacity_ah: capacity_ah.to_vec(),
        })?;
        let x = (!covariates.is_empty()).then_some(covariates);
        Ok(self.posterior_unchecked(name, flights, capacity_ah, x))
    }

    fn posterior_unchecked(
        &self,
        name: &str,
        flights: &[f64],
        capacity_ah: &[f64],
        x: Option<&[f64]>,
    ) -> PackPosterior {
        let mut pooled: Vec<(f64, f64)> = Vec::new();
        let mut factor = None;
        let mut q0 = None;
        for (pop, law) in self.fitted.iter().zip(&self.laws) {
            let s = Sums::new(pop.law, &pop.theta, flights, capacity_ah);
            let (prior_mu, prior_sd) = pop.prior_at(x);
            let (a, lw, _) = posterior_grid(&s, prior_mu, prior_sd, pop.noise, 201);
            let top = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let w: Vec<f64> = lw.iter().map(|v| (v - top).exp()).collect();
            let total: f64 = w.iter().sum();
            let chosen = std::ptr::eq(law, &self.laws[self.chosen]);
            if chosen {
                let pairs: Vec<(f64, f64)> = a.iter().zip(&w).map(|(&a, &w)| (a, w)).collect();
                let [p10, p50, p90] =
                    weighted_percentiles(pairs, [0.1, 0.5, 0.9]).map(|v| v.unwrap_or(prior_mu));
                let mean = a
                    .iter()
                    .zip(&w)
                    .map(|(&a, &w)| (a - pop.mu).exp() * w)
                    .sum::<f64>()
                    / total;
                let f = |v: f64| (v - pop.mu).exp();
                factor = Some(FactorBand {
                    mean,
                    p10: f(p10),
                    p50: f(p50),
                    p90: f(p90),
                });
                q0 = (flights.len() >= 2).then(|| s.q0(p50));
            }
            if law.weight > 0.0 {
                for (&a, &wk) in a.iter().zip(&w) {
                    if wk > 0.0 {
                        let p = law_params(pop.law, &pop.theta, a, 1.0);
                        let n = flights_to(pop.law, &p, self.eol_soh).unwrap_or(f64::INFINITY);
                        pooled.push((n, law.weight * wk / total));
                    }
                }
            }
        }
        let q = weighted_percentiles(pooled, [0.1, 0.5, 0.9]);
        let pop = &self.fitted[self.chosen];
        PackPosterior {
            name: name.to_string(),
            checks: flights.len(),
            q0_ah: q0.unwrap_or(pop.q0),
            factor: factor.unwrap_or(FactorBand {
                mean: 1.0,
                p10: 1.0,
                p50: 1.0,
                p90: 1.0,
            }),
            prediction: FlightsBand {
                eol_soh: self.eol_soh,
                flights: q.map(|v| v.unwrap_or(MAX_FLIGHTS)),
                lower_bound: q.map(|v| v.is_none()),
            },
            covariates: match (x, &pop.cov) {
                (Some(x), _) => x.to_vec(),
                (None, Some(c)) => c.reference.clone(),
                (None, None) => Vec::new(),
            },
        }
    }
}

fn clip(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

fn check_eol(eol: f64) -> Result<(), FitError> {
    if eol.is_finite() && eol > 0.0 && eol < 1.0 {
        Ok(())
    } else {
        Err(FitError::Problem(format!(
            "eol_soh = {}: expected a number in (0, 1)",
            short(eol)
        )))
    }
}

/// A pack's checks as [`crate::fade::fit_capacity`] checks them, the error naming the pack.
fn check_pack(p: &PoolPack) -> Result<(), FitError> {
    if p.flights.len() != p.capacity_ah.len() {
        return Err(FitError::Problem(format!(
            "cell {}: {} flight counts but {} capacities",
            clip(&p.name),
            p.flights.len(),
            p.capacity_ah.len()
        )));
    }
    crate::fade::check_points(&p.flights, &p.capacity_ah, "capacity", "Ah")
        .map_err(|e| FitError::Problem(format!("cell {}: {e}", clip(&p.name))))
}

/// Weight of the wide component of the robust prior of [`factor_posterior`].
pub const PRIOR_TAIL_WEIGHT: f64 = 0.1;
/// Standard deviation of that wide component, in multiples of the prior's `sd`…
pub const PRIOR_TAIL_SCALE: f64 = 4.0;
/// …and at least this (a prior of no spread still lets checks move the pack).
pub const PRIOR_TAIL_MIN_SD: f64 = 0.5;

/// The posterior of one pack's log factor `b` on its fade rate (`factor = e^b`), as
/// [`factor_posterior`] gives it: trapezoid masses on sorted nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct FactorPosterior {
    nodes: Vec<f64>,
    /// Cumulative mass at each node (the last is 1).
    cdf: Vec<f64>,
    /// Posterior weight of the prior's wide component: above ½ the checks contradict the
    /// narrow prior.
    pub wide_weight: f64,
}

impl FactorPosterior {
    /// The factor `e^b` at probability `u` in `(0, 1)` (the inverse of the piecewise-linear
    /// cumulative mass over the nodes).
    pub fn quantile(&self, u: f64) -> f64 {
        let k = self.cdf.partition_point(|&c| c < u);
        let b = if k == 0 {
            self.nodes[0]
        } else if k >= self.nodes.len() {
            self.nodes[self.nodes.len() - 1]
        } else {
            let (c0, c1) = (self.cdf[k - 1], self.cdf[k]);
            let t = if c1 > c0 { (u - c0) / (c1 - c0) } else { 1.0 };
            self.nodes[k - 1] + t * (self.nodes[k] - self.nodes[k - 1])
        };
        b.exp()
    }

    /// P10, P50, P90 and the mean of the factor.
    pub fn band(&self) -> FactorBand {
        let mut mean = 0.0;
        let mut prev = 0.0;
        for (b, c) in self.nodes.iter().zip(&self.cdf) {
            mean += b.exp() * (c - prev);
            prev = *c;
        }
        FactorBand {
            mean,
            p10: self.quantile(0.1),
            p50: self.quantile(0.5),
            p90: self.quantile(0.9),
        }
    }
}

/// A pack's posterior of its log factor `b` given the sum of squares `sse(b)` of its checks
/// (in the unit of `noise`; likelihood `exp(−sse(b)/2 noise²)`), averaged with equal weights
/// over two priors:
///
/// 1. the **plain** prior `N(0, sd²)`, as the pooled fit's posteriors take it (the checks
///    trusted to be of a pack of the population);
/// 2. the **robust** prior `(1 − w) N(0, sd²) + w N(0, s_w²)`, `w =` [`PRIOR_TAIL_WEIGHT`],
///    `s_w = max(`[`PRIOR_TAIL_SCALE`]` · sd, `[`PRIOR_TAIL_MIN_SD`]`)` (the pack may be unlike
///    the population; `sd = 0`: a point mass at 0 for the narrow part).
///
/// Each component's posterior is single-peaked and integrated as the pooled fit integrates a
/// pack's (the same adaptive trapezoid grid, 201 nodes); the robust mixture weighs its two
/// parts by their evidence. Checks that agree with the prior give two nearly equal posteriors;
/// checks that contradict it give the plain prior's compromise and the robust prior's own fit
/// of the checks, and the band spans both: a contradiction widens the band, never narrows it
/// to a point (`tests/pooled.rs`). No checks (`sse ≡ 0`) give the prior.
///
/// ```
/// use ea_fit::pooled::factor_posterior;
/// // one check: SOH 0.85 after a nominal loss of 5 % (so a factor of 3), noise 0.01
/// let sse = |b: f64| (0.85 - (1.0 - b.exp() * 0.05)).powi(2);
/// let p = factor_posterior(&sse, 0.15, 0.01);
/// assert!(p.wide_weight > 0.5);
/// let band = p.band();
/// assert!(band.p10 < 2.5 && band.p90 > 3.0);
/// ```
pub fn factor_posterior(sse: &dyn Fn(f64) -> f64, sd: f64, noise: f64) -> FactorPosterior {
    let (plain, _) = factor_masses(sse, sd, noise, 0.0);
    let (robust, wide_weight) = factor_masses(sse, sd, noise, PRIOR_TAIL_WEIGHT);
    let pts = plain
        .into_iter()
        .chain(robust)
        .map(|(a, m)| (a, 0.5 * m))
        .collect();
    FactorPosterior::from_masses(pts, wide_weight)
}

/// The posterior under the plain (`tail_weight = 0`) or a robust prior alone (the components
/// of [`factor_posterior`]), `tail_weight` in `[0, 1)`.
pub fn factor_posterior_with_tail(
    sse: &dyn Fn(f64) -> f64,
    sd: f64,
    noise: f64,
    tail_weight: f64,
) -> FactorPosterior {
    let (pts, wide_weight) = factor_masses(sse, sd, noise, tail_weight);
    FactorPosterior::from_masses(pts, wide_weight)
}

impl FactorPosterior {
    fn from_masses(mut pts: Vec<(f64, f64)>, wide_weight: f64) -> Self {
        pts.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut acc = 0.0;
        let (nodes, cdf) = pts
            .iter()
            .map(|&(a, m)| {
                acc += m;
                (a, acc.min(1.0))
            })
            .unzip();
        FactorPosterior {
            nodes,
            cdf,
            wide_weight,
        }
    }
}

/// `(nodes with their masses, summing to 1; the wide part's weight)` under the prior of
/// [`factor_posterior_with_tail`].
fn factor_masses(
    sse: &dyn Fn(f64) -> f64,
    sd: f64,
    noise: f64,
    tail_weight: f64,
) -> (Vec<(f64, f64)>, f64) {
    let two_var = 2.0 * noise * noise;
    let wide = (PRIOR_TAIL_SCALE * sd).max(PRIOR_TAIL_MIN_SD);
    // (nodes, masses within the component, ln evidence + ln weight)
    let mut parts: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::with_capacity(2);
    for (w, s) in [(1.0 - tail_weight, sd), (tail_weight, wide)] {
        if w <= 0.0 {
            continue;
        }
        if s <= 1e-9 {
            parts.push((vec![0.0], vec![1.0], w.ln() - sse(0.0) / two_var));
            continue;
        }
        let g = |a: f64| -a * a / (2.0 * s * s) - sse(a) / two_var;
        let (a, lw, log_int) = grid(&g, 0.0, s, f64::INFINITY, 201);
        let top = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let n = a.len();
        let m: Vec<f64> = lw
            .iter()
            .enumerate()
            .map(|(k, v)| (v - top).exp() * if k == 0 || k == n - 1 { 0.5 } else { 1.0 })
            .collect();
        let total: f64 = m.iter().sum();
        let norm = -(s * std::f64::consts::TAU.sqrt()).ln();
        parts.push((
            a,
            m.iter().map(|x| x / total).collect(),
            w.ln() + log_int + norm,
        ));
    }
    let top = parts.iter().map(|p| p.2).fold(f64::NEG_INFINITY, f64::max);
    let pis: Vec<f64> = parts.iter().map(|p| (p.2 - top).exp()).collect();
    let pi_total: f64 = pis.iter().sum();
    let wide_weight = if parts.len() == 2 {
        pis[1] / pi_total
    } else {
        0.0
    };
    let pts = parts
        .iter()
        .zip(&pis)
        .flat_map(|((a, m, _), pi)| a.iter().zip(m).map(move |(&a, &m)| (a, m * pi / pi_total)))
        .collect();
    (pts, wide_weight)
}

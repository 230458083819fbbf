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
//! series); it is the law of the fitted `[[fade]]` block.
//!
//! ## The prediction: a mixture of the laws (issue 21)
//!
//! The flights to `SOH = eol` (the first `n` with `SOH(n) ≤ eol`, found by doubling then
//! bisection up to [`MAX_FLIGHTS`]) carry two uncertainties: which law, and its parameters.
//!
//! * **Parameters.** Each law with a covariance gives [`FadeFitOptions::draws`] parameter draws
//!   (a deterministic generator, so the answer is reproducible): its positive scale parameters
//!   jointly log-normal, `p̂ e^{δ}` with `Cov(δ) = Σ_ij/(p̂_i p̂_j)` (the delta method, so a draw
//!   stays physical), the power law's exponent normal. The √n + exponential law is drawn from
//!   its posterior instead (`sqrt_exp_draws`, [`BETA_GRID`]): linear in `(Q0, Q0 α, Q0 α₄)` for
//!   a fixed knee `β`, it is exact on a grid of `ln β` over the fit's support, where the
//!   delta method about the optimum badly approximates the banana of `α₄` and `β` when the
//!   checks stop before the knee. Each draw's flights to the threshold.
//! * **Model form.** The laws are weighed by their evidence, Akaike weights
//!   `w_l ∝ e^{−(AIC_l − AIC_min)/2}` (an estimate of each law's expected log predictive
//!   density of new checks, Burnham & Anderson 2002; why, and what it measured, below;
//!   [`Evidence`] also offers the Schwarz weights `e^{−ΔBIC/2}`, the default before, stacking on
//!   the later checks (below) and the chosen law alone); a law without a covariance (its
//!   parameters not determined) gets no weight. The lowest BIC still *chooses* the law of the
//!   `[[fade]]` block.
//!
//! P10/P50/P90 are the percentiles of the mixture, the laws' draws pooled with weights `w_l/D`;
//! [`Prediction::per_law`] gives each law's own percentiles and weight. **Extrapolation** beyond
//! the last check widens the band through both terms and nothing else: each law's parameter
//! draws spread its flights the more the further it extrapolates, and the laws, which agree on
//! the checks, part beyond them (a knee that the checks do not show is in no law's band).
//!
//! Calibration (`tests/coverage.rs`): on 2000 synthetic packs per law (12–20 checks over the
//! first half of life, 5 mAh noise) P10–P90 of the Akaike mixture (the default) holds the true
//! life in 82.65 % (linear), 79.85 % (√n), 77.15 % (√n + exponential) and 77.25 % (power) of
//! the packs, against 70.45 %, 76.4 %, 65.75 % and 73.6 % for the chosen law alone (below,
//! "Akaike weights"). With the Schwarz weights (the default before) it was 83.5 % (linear),
//! 79.7 % (√n) and 77.2 % (power); for the √n + exponential law 74.7 %, short of 80 %:
//! that law's own band (its exact posterior) holds the truth in 91.0 % of its packs, so what is
//! short is the model-form mixture: the other laws, which cannot see a knee beyond the checks
//! and predict a longer life, keep enough weight to lift P10 above the truth (with log-normal
//! draws: 68.0 %): of the 506 packs missed, 455 die before P10, and the knee law's Schwarz
//! weight averages 0.33 in the packs missed against 0.78 in those held.
//!
//! ### Stacking on the later checks (tried for issue 21; not the default)
//!
//! [`Evidence::Stacking`] weighs the laws by how well their mixture predicts checks it has not
//! seen, further along the life: each law with draws is fitted again to the earlier `⌈m/2⌉`
//! checks and gives the log predictive density `ln p_l(y_i | y_early)` of each later check `i`
//! (its posterior predictive as the band draws it: Gaussian about the optimum by the delta
//! method for the linear, √n and power laws, the mixture over the grid of `β` of Student-t
//! densities for the knee law, not truncated to its constraints); the weights are those on the
//! simplex that maximise the mixture's log score `Σ_i ln Σ_l w_l p_l(y_i | y_early)` (stacking
//! of predictive distributions, Yao, Vehtari, Simpson & Gelman 2018, *Bayesian Analysis* 13(3);
//! on future observations, Geweke & Amisano 2011, "Optimal prediction pools"; leave-future-out,
//! Bürkner, Gabry & Vehtari 2020). With fewer than [`MIN_STACKING_CHECKS`] checks it falls back
//! to Schwarz weights, with a warning.
//!
//! *The reasons, stated before it was measured.* `e^{−ΔBIC/2}` approximates the posterior
//! probability of each law under a unit-information prior, assuming one law is true
//! (M-closed); it answers "which law", not "what will the capacity be", and such weights are
//! known to make over-confident predictive mixtures (Yao et al. 2018, §3). A P10–P90 band to a
//! future threshold is a predictive distribution of a later quantity, so its weights should be
//! chosen for the mixture's predictive distribution, scored by a proper scoring rule (the log
//! score) on data the fits have not seen, from the direction the band extrapolates in. Stacking
//! weighs the mixture as a whole (pseudo-BMA, each law by its own score, concentrates like BIC),
//! and the later half from a fixed origin gives horizons to twice the span the fit saw, the
//! regime of the band, where one step ahead the laws differ least.
//!
//! *What it measured* (run once, `stacking_on_the_later_checks_covers_less_than_the_schwarz_weights`,
//! ignored by default): P10–P90 holds the true life in 76.3 % (linear), 77.8 % (√n), 54.2 %
//! (√n + exponential) and 70.2 % (power) of the same 2000 packs per law: below the Schwarz
//! weights' coverage for every law, and below the chosen law alone for the knee and power
//! laws. *Why:* the 4–10 later checks all come from one fit of the earlier half, so their scores
//! move together; on 300 packs per law the stacked weights put more than 0.99 on one law in
//! 77–83 % of the packs (the largest weight averages 0.93–0.96, Schwarz 0.70–0.90): a single
//! split of a short series is a model *selection*, noisier than BIC, and a selection is what the
//! mixture is there to avoid. Over the first half of life the knee bends too little for the
//! later checks to tell it from the laws without one (its mean weight on its own packs falls
//! from 0.68 to 0.57), and the half-data fit of the four-parameter law predicts the later
//! checks with a wide density, which the log score penalises. A regularised stacking
//! (Bayesian-bootstrap pseudo-BMA+, or a prior on the weights) addresses the first cause, not
//! the second; it was not run, to keep the choice from following the count.
//!
//! ### Akaike weights (tried for issue 21 after stacking; reasons stated before measuring)
//!
//! [`Evidence::Akaike`] weighs the laws by `w_l ∝ e^{−(AIC_l − AIC_min)/2}` (Burnham &
//! Anderson 2002, §4.2), the same draws, the same mixture. *Why this one, and not a tuned
//! rule:* it has no free constant, and it estimates the quantity the band needs. AIC is an
//! (asymptotically unbiased) estimate of `−2×` a law's expected log predictive density of new
//! data, and is asymptotically equivalent to leave-one-out cross-validation (Stone 1977,
//! *JRSS B* 39), so Akaike weights are pseudo-BMA weights on the LOO predictive densities
//! (Yao et al. 2018, §3.3) without the `m` refits per law that LOO needs. BIC's `k ln m`
//! answers "which law is true" and is consistent for that, while AIC's `2k` is the efficient
//! one for prediction (Yang 2005, *Biometrika* 92(4): no criterion is both); for `m ≥ 8`
//! checks it penalises a parameter less than BIC, so a law whose knee the checks cannot yet
//! resolve is not penalised for it as hard. AICc (Hurvich & Tsai 1989) corrects AIC's
//! small-sample bias for in-range prediction of a linear Gaussian model and would penalise the
//! four-parameter law *more* than BIC on 12 checks; the band extrapolates, where the
//! in-sample bias is not the error that matters, so plain AIC. Expected: more weight on the
//! knee law on its own packs, and some on it (a wider band) on packs of the other laws. Unlike
//! the Bayesian-bootstrap pseudo-BMA+, nothing is drawn, so the answer stays deterministic.
//!
//! *What it measured* (run once on the same 2000 packs per law, no constant set to it; now
//! `the_mixture_of_the_laws_covers_the_true_life_80_percent_of_the_time`): 82.65 % (linear,
//! Schwarz 83.5 %), 79.85 % (√n, 79.7 %), 77.15 % (√n + exponential, 74.7 %) and 77.25 %
//! (power, 77.2 %): every law inside 80 ± 5 %, so the Akaike weights are the default. The knee
//! law gains 2.5 points and no other law moves by more than 0.9; the knee law's packs are still
//! the least covered, for the reason above (a knee beyond the checks is weakly visible to any
//! criterion computed on the checks), now inside the target rather than outside it.
//!
//! A draw that never reaches the threshold within [`MAX_FLIGHTS`] (the search horizon, the
//! cycle cap of a life) counts as beyond it; a percentile beyond it is given as [`MAX_FLIGHTS`],
//! flagged as a lower bound ([`Prediction::lower_bound`]) and said in a warning: every percentile
//! is always a number.
//!
//! Flight counts above [`MAX_FLIGHTS`] are refused. More than [`MAX_FIT_POINTS`] checks are
//! fitted on weighted bin means (`Points`, stated in a warning), so any accepted file fits
//! in seconds.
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
    /// How the laws are weighed in the prediction's mixture.
    pub evidence: Evidence,
}

impl Default for FadeFitOptions {
    fn default() -> Self {
        Self {
            eol_soh: 0.8,
            stress: None,
            draws: 4000,
            seed: 0x5eed_fade,
            evidence: Evidence::Akaike,
        }
    }
}

/// The weights of the laws in the prediction's mixture (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Evidence {
    /// Stacking of the laws' predictive distributions of the later half of the checks given the
    /// earlier half (leave-future-out; Yao, Vehtari, Simpson & Gelman 2018): the weights that
    /// maximise the log score of the mixture's predictions. Not the default: on the synthetic
    /// calibration it covers worse than [`Evidence::Schwarz`] (module docs). With fewer than
    /// [`MIN_STACKING_CHECKS`] checks the prediction falls back to [`Evidence::Schwarz`] and says so.
    Stacking,
    /// Akaike weights, `w ∝ e^{−ΔAIC/2}` (Burnham & Anderson 2002): the default, the one of
    /// these whose P10–P90 holds the true life in 80 ± 5 % of the synthetic packs of every law
    /// (module docs).
    Akaike,
    /// Schwarz weights, `w ∝ e^{−ΔBIC/2}`, the large-sample posterior probabilities of the laws
    /// under equal priors (Raftery 1995): the default before the Akaike weights; it covers too
    /// little for data of the √n + exponential law (74.7 %, module docs).
    Schwarz,
    /// The chosen law alone (weight 1): parameter uncertainty only, no model-form uncertainty.
    ChosenOnly,
}

impl Evidence {
    /// Stable name: `stacking-lfo`, `akaike-weights`, `schwarz-weights`, `chosen-law`.
    pub fn name(self) -> &'static str {
        match self {
            Evidence::Stacking => "stacking-lfo",
            Evidence::Akaike => "akaike-weights",
            Evidence::Schwarz => "schwarz-weights",
            Evidence::ChosenOnly => "chosen-law",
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
    /// Per parameter (in [`CapacityLaw::param_names`] order), whether it sits on a bound of
    /// the fit (`β` at `n_max/20` or `2 n_max`, `z` at 0.05 or 2, `α₄` at 0.1): the data do not
    /// pin it.
    pub on_bound: Vec<bool>,
}

/// Flights to the end-of-life threshold: every percentile is a number. A percentile whose
/// flights do not reach the threshold within [`MAX_FLIGHTS`] (the search horizon) is given as
/// [`MAX_FLIGHTS`] and flagged as a lower bound ([`Prediction::lower_bound`]), with a warning.
///
/// The percentiles are those of the mixture of the laws (module docs): each law's parameter
/// draws, weighted by the law's evidence; [`Prediction::per_law`] gives each law's own.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The threshold on `SOH`.
    pub eol_soh: f64,
    /// 10th percentile of the mixture.
    pub flights_p10: f64,
    /// Median of the mixture.
    pub flights_p50: f64,
    /// 90th percentile of the mixture.
    pub flights_p90: f64,
    /// Whether P10, P50 and P90 (in that order) are lower bounds: the threshold is not reached
    /// within [`MAX_FLIGHTS`] flights, the value given.
    pub lower_bound: [bool; 3],
    /// Whether the percentiles come from parameter draws; `false` when no law has a
    /// covariance, and they are then the chosen law at its optimum (with a warning).
    pub band: bool,
    /// How the laws were weighed ([`Evidence::Schwarz`] when stacking was asked for with too few
    /// checks).
    pub evidence: Evidence,
    /// Every fitted law's own prediction and weight, in [`FadeFit::laws`] order.
    pub per_law: Vec<LawPrediction>,
}

/// One law's flights to the threshold, and its weight in the mixture.
#[derive(Debug, Clone, PartialEq)]
pub struct LawPrediction {
    /// The law.
    pub law: CapacityLaw,
    /// Its weight in the mixture (0 for a law without a covariance).
    pub weight: f64,
    /// At the optimum (`None`: beyond [`MAX_FLIGHTS`]).
    pub flights_at_optimum: Option<f64>,
    /// 10th, 50th and 90th percentiles over its parameter draws (`None`: beyond
    /// [`MAX_FLIGHTS`]); `None` as a whole without a covariance.
    pub percentiles: Option<[Option<f64>; 3]>,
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

/// Least squares of `√w_i (p₀ f(p, n_i) − y_i)` over the data (unit weights when `w` is `None`),
/// with the analytic Jacobian.
struct ScaledProblem<'a, S> {
    law: S,
    x: &'a [f64],
    y: &'a [f64],
    w: Option<&'a [f64]>,
}

impl<S: ScaledShape> ScaledProblem<'_, S> {
    fn root_weight(&self, i: usize) -> f64 {
        self.w.map_or(1.0, |w| w[i].sqrt())
    }
}

impl<S: ScaledShape> Problem for ScaledProblem<'_, S> {
    fn residual_count(&self) -> usize {
        self.x.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) {
        for (i, ((r, &n), &y)) in r.iter_mut().zip(self.x).zip(self.y).enumerate() {
            *r = (p[0] * self.law.value(p, n) - y) * self.root_weight(i);
        }
    }
    fn jacobian(&self, p: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let mut d = [0.0; 4];
        for (i, &n) in self.x.iter().enumerate() {
            let rw = self.root_weight(i);
            self.law.grad(p, n, &mut d);
            jac[(i, 0)] = self.law.value(p, n) * rw;
            for k in 1..p.len() {
                jac[(i, k)] = p[0] * d[k] * rw;
            }
        }
        true
    }
}

/// Most points a law is fitted to point by point; above, to [`MAX_FIT_POINTS`] bin means.
pub const MAX_FIT_POINTS: usize = 2000;

/// The points the least squares runs on: the measurements, or, for more than
/// [`MAX_FIT_POINTS`] of them, the means `(n̄_b, ȳ_b)` of at most [`MAX_FIT_POINTS`] bins of
/// consecutive measurements, weighted by their counts `c_b`.
///
/// A bin starting at `n_lo` holds the measurements up to `n_lo (1 + ρ)` (a single one when
/// none other is that close), `ρ` the smallest relative width that needs at most
/// [`MAX_FIT_POINTS`] bins (0.7 % for 10⁶ checks one flight apart). Within a bin every law is
/// nearly straight, so the law at the bin mean is the bin mean of the law to second order
/// (`√n`: a relative error of `ρ²/96`), and weighted least squares on the bin means,
/// `Σ c_b (p₀ f(n̄_b) − ȳ_b)²`, differs from `Σ_i (p₀ f(n_i) − y_i)²` by a constant plus terms of
/// that order: the optimum is the full one. The statistics (RMSE, σ², AIC, BIC) are taken over
/// every measurement at that optimum and the covariance is `σ² (JᵀWJ)⁻¹` (`JᵀWJ ≈ JᵀJ` of the
/// full data). Real series (tens to hundreds of checks) are fitted point by point; the bins make
/// 10⁶ rows a matter of seconds (each Levenberg–Marquardt step on every point costs O(m)).
struct Points {
    x: Vec<f64>,
    y: Vec<f64>,
    w: Option<Vec<f64>>,
}

/// The number of bins of relative width `rho` over the increasing `x` (see [`Points`]).
fn bin_ends(x: &[f64], rho: f64, mut each: impl FnMut(usize, usize)) -> usize {
    let (m, mut lo, mut count) = (x.len(), 0, 0);
    while lo < m {
        let limit = x[lo] + rho * x[lo].abs();
        let mut hi = lo + 1;
        while hi < m && x[hi] <= limit {
            hi += 1;
        }
        each(lo, hi);
        count += 1;
        lo = hi;
    }
    count
}

impl Points {
    fn new(x: &[f64], y: &[f64]) -> Self {
        Self::binned_above(x, y, MAX_FIT_POINTS)
    }

    /// The points, in at most `bins` bins when there are more than `bins`.
    fn binned_above(x: &[f64], y: &[f64], bins: usize) -> Self {
        let m = x.len();
        if m <= bins {
            return Self {
                x: x.to_vec(),
                y: y.to_vec(),
                w: None,
            };
        }
        // the smallest relative width with at most `bins` bins, by bisection
        let mut hi = 1.0;
        while bin_ends(x, hi, |_, _| {}) > bins {
            hi *= 2.0;
        }
        let mut lo = 0.0;
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if bin_ends(x, mid, |_, _| {}) > bins {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (mut bx, mut by, mut bw) = (Vec::new(), Vec::new(), Vec::new());
        bin_ends(x, hi, |a, b| {
            let c = (b - a) as f64;
            bx.push(x[a..b].iter().sum::<f64>() / c);
            by.push(y[a..b].iter().sum::<f64>() / c);
            bw.push(c);
        });
        Self {
            x: bx,
            y: by,
            w: Some(bw),
        }
    }

    fn problem<S: ScaledShape>(&self, law: S) -> ScaledProblem<'_, S> {
        ScaledProblem {
            law,
            x: &self.x,
            y: &self.y,
            w: self.w.as_deref(),
        }
    }

    /// The warning of a binned fit, if it is one.
    fn warning(&self, m: usize, what: &str) -> Option<String> {
        self.w.as_ref().map(|_| {
            format!(
                "{m} {what}: the laws are fitted to the means of {} bins of consecutive {what}, weighted by their counts (the full least squares to second order in the bins' width); RMSE, AIC, BIC and standard errors are over all {m}",
                self.x.len()
            )
        })
    }
}

/// The statistics of a fitted law over every measurement `(x, y)`: sum of squares, RMSE,
/// AIC and BIC with `k` parameters, rank, covariance and standard errors.
struct Stats {
    rms: f64,
    aic: f64,
    bic: f64,
    rank: usize,
    covariance: Option<DMatrix<f64>>,
    std_errors: Option<Vec<f64>>,
}

impl Stats {
    fn new<S: ScaledShape>(law: S, f: &crate::Fit, pts: &Points, x: &[f64], y: &[f64]) -> Self {
        let k = f.params.len();
        let m = x.len();
        let (sse, rank, covariance) = if pts.w.is_none() {
            (f.sse, f.rank, f.covariance.clone())
        } else {
            let sse: f64 = x
                .iter()
                .zip(y)
                .map(|(&n, &y)| (f.params[0] * law.value(&f.params, n) - y).powi(2))
                .sum();
            let problem = pts.problem(law);
            let mut jac = DMatrix::zeros(pts.x.len(), k);
            problem.jacobian(&f.params, &mut jac);
            let (rank, cov) = if m > k {
                crate::covariance_with(&jac, sse / (m - k) as f64, 1e-10)
            } else {
                (f.rank, None)
            };
            (sse, rank, cov)
        };
        let std_errors = covariance
            .as_ref()
            .map(|cv| (0..k).map(|i| cv[(i, i)].max(0.0).sqrt()).collect());
        let mf = m as f64;
        let mse = (sse / mf).max(f64::MIN_POSITIVE * 1e10);
        Self {
            rms: (sse / mf).sqrt(),
            aic: mf * mse.ln() + 2.0 * k as f64,
            bic: mf * mse.ln() + k as f64 * mf.ln(),
            rank,
            covariance,
            std_errors,
        }
    }
}

/// The law of lowest BIC among `keys` `(determined, bic)`, determined parameters first.
fn lowest_bic(keys: impl Iterator<Item = (bool, f64)>) -> Option<usize> {
    keys.enumerate()
        .min_by(|(_, a), (_, b)| (!a.0).cmp(&!b.0).then(a.1.total_cmp(&b.1)))
        .map(|(k, _)| k)
}

/// The first `n` in `[0, MAX_FLIGHTS]` whose capacity is at most `eol` of the law's capacity at
/// `n = 0`, `SOH(n) ≤ eol · SOH(0)`, if any. `SOH(0) = 1` but for the √n + exponential law,
/// whose capacity starts at `Q0 (1 − α₄)`: its end of life is measured from there, as the
/// lifetime engine flies it (from SOH 1, losing `α₄ (e^{n/β} − 1)` to the knee).
pub fn flights_to(law: CapacityLaw, p: &[f64], eol: f64) -> Option<f64> {
    let threshold = eol * law.soh(p, 0.0);
    let below = |n: f64| {
        let s = law.soh(p, n);
        s.is_nan() || s <= threshold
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
fn fit_law(law: CapacityLaw, pts: &Points, n_max: f64) -> Option<(crate::Fit, Vec<f64>, Vec<f64>)> {
    let y = &pts.y;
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
    let problem = pts.problem(law);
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
/// The knee rule: with `m ≥ 2t + 1` checks, `t = max(2, ⌈m/5⌉)`, a warning starting `knee:` says
/// that the last `t` checks all fall more than [`KNEE_SIGMAS`] σ below the chosen law, or that
/// their least-squares fade rate exceeds [`KNEE_RATE`] times that of the `t + 1` checks before
/// them by more than [`KNEE_SIGMAS`] standard errors; σ is the checks' own scatter about the
/// line through their neighbours. The chosen law then extrapolates through the knee.
///
/// # Errors
/// Fewer than 3 points, lengths that differ, non-finite or negative values, flight counts that
/// do not increase strictly or exceed [`MAX_FLIGHTS`], capacities that are not positive,
/// options out of range, or no law that could be fitted (each naming the point, 1-based).
pub fn fit_capacity(
    flights: &[f64],
    capacity_ah: &[f64],
    options: &FadeFitOptions,
) -> Result<FadeFit, FitError> {
    check_capacity_inputs(flights, capacity_ah, options)?;
    let m = flights.len();
    let n_max = flights[m - 1];
    let pts = Points::new(flights, capacity_ah);
    let mut warnings: Vec<String> = pts.warning(m, "capacity checks").into_iter().collect();
    let mut laws = Vec::new();
    for law in CapacityLaw::ALL {
        match fit_one(law, &pts, (flights, capacity_ah), n_max, options.stress) {
            Ok((fit, w)) => {
                warnings.extend(w);
                laws.push(fit);
            }
            Err(w) => warnings.push(w),
        }
    }
    let chosen = lowest_bic(laws.iter().map(|l| (l.std_errors.is_some(), l.bic)))
        .ok_or_else(|| FitError::Problem("no capacity law could be fitted to the data".into()))?;
    let prediction = predict(&laws, chosen, options, &pts, n_max, &mut warnings);
    warnings.extend(knee(&laws[chosen], flights, capacity_ah));
    Ok(FadeFit {
        laws,
        chosen,
        prediction,
        warnings,
        flights_range: [flights[0], n_max],
        points: m,
    })
}

/// The knee rule. Of `m` checks, the last `t = max(2, ⌈m/5⌉)` (the late segment: them and the
/// check before) are compared with the `t + 1` checks before it (the early segment), σ being the
/// checks' own scatter before the last `t`, whatever the law (1.4826 × the median absolute
/// deviation of a check from the line through its neighbours, ÷ √1.5; at least 10⁻⁴ of the
/// first capacity). A knee is said when
/// either (a) the last `t` checks all lie more than [`KNEE_SIGMAS`] σ below the chosen law's
/// curve (the law cannot follow them), or (b) the late segment's least-squares fade rate is
/// more than [`KNEE_RATE`] times the early one's, by more than [`KNEE_SIGMAS`] standard errors
/// of the difference (a law that bends to follow, e.g. a power law at its bound, extrapolates
/// that bend smoothly; a √n or linear fade never accelerates). Needs `m ≥ 2t + 1`. The
/// warning, or `None`.
fn knee(law: &LawFit, flights: &[f64], capacity_ah: &[f64]) -> Option<String> {
    let m = flights.len();
    let t = 2.max(m.div_ceil(5));
    if m < 2 * t + 1 {
        return None;
    }
    let residual = |i: usize| capacity_ah[i] - law.params[0] * law.law.soh(&law.params, flights[i]);
    // The checks' own scatter, whatever the law: each early check against the line through its
    // neighbours (variance 1.5 σ² on even spacing).
    let (x, y) = (flights, capacity_ah);
    let mut d: Vec<f64> = (1..m - t - 1)
        .map(|i| {
            let w = (x[i] - x[i - 1]) / (x[i + 1] - x[i - 1]);
            (y[i] - (y[i - 1] * (1.0 - w) + y[i + 1] * w)).abs()
        })
        .collect();
    d.sort_by(f64::total_cmp);
    let sigma = (1.4826 * d[d.len() / 2] / 1.5f64.sqrt()).max(1e-4 * capacity_ah[0]);
    let late: Vec<f64> = (m - t..m).map(residual).collect();
    let below = late.iter().all(|r| *r < -KNEE_SIGMAS * sigma);
    // Fade rate (Ah per flight, positive when capacity falls) and its standard error.
    let rate = |lo: usize, hi: usize| {
        let (x, y) = (&flights[lo..hi], &capacity_ah[lo..hi]);
        let mx = x.iter().sum::<f64>() / x.len() as f64;
        let my = y.iter().sum::<f64>() / y.len() as f64;
        let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
        let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
        (-sxy / sxx, sigma / sxx.sqrt())
    };
    let (r_late, se_late) = rate(m - t - 1, m);
    let (r_early, se_early) = rate(m - 2 * t - 1, m - t);
    let excess = r_late - KNEE_RATE * r_early.max(0.0);
    let se = (se_late.powi(2) + (KNEE_RATE * se_early).powi(2)).sqrt();
    let faster = r_late > 0.0 && excess > KNEE_SIGMAS * se;
    if !(below || faster) {
        return None;
    }
    let how = if below {
        format!(
            "fall below the chosen {} law's curve by up to {} Ah, more than {KNEE_SIGMAS} times \
             the scatter of the earlier checks ({} Ah)",
            law.law.name(),
            ea_model::error::fmt_short(-late.iter().copied().fold(0.0, f64::min)),
            ea_model::error::fmt_short(sigma),
        )
    } else {
        format!(
            "lose {} Ah per flight against {} before them, more than {KNEE_RATE} times as fast",
            ea_model::error::fmt_short(r_late),
            ea_model::error::fmt_short(r_early),
        )
    };
    Some(format!(
        "knee: the last {t} capacity checks (from flight {}) {how}: the fade is accelerating, and \
         the chosen {} law extrapolates through the knee (the prediction is optimistic); refit \
         with checks past the knee",
        ea_model::error::fmt_short(flights[m - t]),
        law.law.name(),
    ))
}

/// How many times the early fade rate the late one must exceed for the knee rule (a warning
/// of [`fit_capacity`]) to say a knee.
pub const KNEE_RATE: f64 = 2.0;

/// How many robust standard deviations below the chosen law the last checks must all fall (or
/// their excess fade rate must exceed) for the knee rule of [`fit_capacity`] to say a knee.
pub const KNEE_SIGMAS: f64 = 3.0;

/// The inputs of [`fit_capacity`], checked.
fn check_capacity_inputs(
    flights: &[f64],
    capacity_ah: &[f64],
    options: &FadeFitOptions,
) -> Result<(), FitError> {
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
    if flights[m - 1] <= 0.0 {
        return bad("the flight counts span no flights".into());
    }
    Ok(())
}

/// One law fitted to `pts`, with its statistics over every check `data` and its warnings
/// (parameters on a bound, undetermined parameters); `Err` with the warning of a law skipped
/// or not converged.
fn fit_one(
    law: CapacityLaw,
    pts: &Points,
    data: (&[f64], &[f64]),
    n_max: f64,
    stress: Option<f64>,
) -> Result<(LawFit, Vec<String>), String> {
    let m = data.0.len();
    let k = law.param_names().len();
    if m <= k {
        return Err(format!(
            "{}: skipped, {m} points cannot determine {k} parameters with a residual",
            law.name()
        ));
    }
    let Some((f, lower, upper)) = fit_law(law, pts, n_max) else {
        return Err(format!("{}: the fit did not converge", law.name()));
    };
    let mut warnings = Vec::new();
    let mut on_bound = vec![false; k];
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
            on_bound[i] = true;
            warnings.push(format!(
                "{}: {name} = {} sits on its bound {}: the data do not pin it",
                law.name(),
                ea_model::error::fmt_short(v),
                ea_model::error::fmt_short(b)
            ));
        }
    }
    let st = Stats::new(law, &f, pts, data.0, data.1);
    if st.std_errors.is_none() {
        warnings.push(format!(
            "{}: the data do not determine all {k} parameters (rank {}): no standard errors",
            law.name(),
            st.rank
        ));
    }
    let unit_stress_alphas = match stress {
        Some(s) => law
            .alpha_indices()
            .iter()
            .map(|&i| (law.param_names()[i], f.params[i] / s))
            .collect(),
        None => Vec::new(),
    };
    Ok((
        LawFit {
            law,
            params: f.params.clone(),
            std_errors: st.std_errors,
            covariance: st.covariance,
            rank: st.rank,
            rmse_ah: st.rms,
            aic: st.aic,
            bic: st.bic,
            unit_stress_alphas,
            stop: f.stop.as_str(),
            on_bound,
        },
        warnings,
    ))
}

/// The flights to the threshold (module docs): each law's parameter draws, their mixture
/// weighted by `options.evidence`, its P10/P50/P90, each a lower bound at [`MAX_FLIGHTS`] when
/// it does not reach the threshold (with a warning).
fn predict(
    laws: &[LawFit],
    chosen: usize,
    options: &FadeFitOptions,
    pts: &Points,
    n_max: f64,
    warnings: &mut Vec<String>,
) -> Prediction {
    let draws: Vec<Option<Vec<f64>>> = laws
        .iter()
        .map(|l| match l.law {
            CapacityLaw::SqrtExp => l
                .covariance
                .as_ref()
                .and_then(|_| sqrt_exp_draws(pts, n_max, options)),
            _ => law_draws(l, options),
        })
        .collect();
    let (weights, evidence) = match options.evidence {
        Evidence::Stacking => match stacking_weights(laws, &draws, pts, n_max) {
            Some(w) => (w, Evidence::Stacking),
            None => {
                warnings.push(format!(
                    "{} capacity checks: too few to weigh the laws by their predictions of the later half of the checks ({MIN_STACKING_CHECKS} needed): the laws are weighed by their Schwarz weights (BIC)",
                    pts.x.len()
                ));
                (
                    evidence_weights(laws, chosen, &draws, Evidence::Schwarz),
                    Evidence::Schwarz,
                )
            }
        },
        e => (evidence_weights(laws, chosen, &draws, e), e),
    };
    let per_law: Vec<LawPrediction> = laws
        .iter()
        .zip(&draws)
        .zip(&weights)
        .map(|((l, d), &weight)| LawPrediction {
            law: l.law,
            weight,
            flights_at_optimum: flights_to(l.law, &l.params, options.eol_soh),
            percentiles: d.as_ref().map(|d| {
                let q = |f: f64| finite(d[((d.len() - 1) as f64 * f).round() as usize]);
                [q(0.1), q(0.5), q(0.9)]
            }),
        })
        .collect();
    let band = weights.iter().any(|&w| w > 0.0);
    let [p10, p50, p90] = if band {
        mixture_percentiles(&draws, &weights, [0.1, 0.5, 0.9])
    } else {
        warnings.push(format!(
            "no law has a parameter covariance, so no P10–P90 band: P10, P50 and P90 are the {} law at its optimum",
            laws[chosen].law.name()
        ));
        let p = per_law[chosen].flights_at_optimum;
        [p, p, p]
    };
    if let Some(n) = p50
        && n > 2.0 * n_max
    {
        warnings.push(format!(
            "the end of life at {n:.0} flights is more than twice the last capacity check ({n_max:.0} flights): an extrapolation"
        ));
    }
    let lower_bound = [p10.is_none(), p50.is_none(), p90.is_none()];
    for (name, lb) in ["P10", "P50", "P90"].iter().zip(lower_bound) {
        if lb && (band || *name == "P50") {
            warnings.push(format!(
                "the {name} flights to SOH {} are beyond the search horizon of {MAX_FLIGHTS:e} flights: {MAX_FLIGHTS:e} is given as a lower bound",
                options.eol_soh
            ));
        }
    }
    Prediction {
        eol_soh: options.eol_soh,
        flights_p10: p10.unwrap_or(MAX_FLIGHTS),
        flights_p50: p50.unwrap_or(MAX_FLIGHTS),
        flights_p90: p90.unwrap_or(MAX_FLIGHTS),
        lower_bound,
        band,
        evidence,
        per_law,
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The weights of the laws with draws: `e^{−Δ/2}` of their AIC or BIC, normalised (module
/// docs); the chosen law alone with [`Evidence::ChosenOnly`] (or when it alone has draws).
fn evidence_weights(
    laws: &[LawFit],
    chosen: usize,
    draws: &[Option<Vec<f64>>],
    evidence: Evidence,
) -> Vec<f64> {
    let criterion = |l: &LawFit| match evidence {
        Evidence::Akaike => l.aic,
        Evidence::Schwarz | Evidence::ChosenOnly | Evidence::Stacking => l.bic,
    };
    let with: Vec<usize> = (0..laws.len()).filter(|&i| draws[i].is_some()).collect();
    let mut w = vec![0.0; laws.len()];
    if evidence == Evidence::ChosenOnly {
        if draws[chosen].is_some() {
            w[chosen] = 1.0;
        }
        return w;
    }
    let best = with
        .iter()
        .map(|&i| criterion(&laws[i]))
        .fold(f64::INFINITY, f64::min);
    for &i in &with {
        w[i] = (-(criterion(&laws[i]) - best) / 2.0).exp();
    }
    let total: f64 = w.iter().sum();
    if total > 0.0 {
        for v in &mut w {
            *v /= total;
        }
    }
    w
}

/// The percentiles `qs` of the mixture of the sorted draws of each law (∞: beyond
/// [`MAX_FLIGHTS`]) with the laws' weights: the weighted empirical distribution, each draw of
/// law `l` carrying `w_l / D_l` (`None`: beyond [`MAX_FLIGHTS`]).
fn mixture_percentiles<const N: usize>(
    draws: &[Option<Vec<f64>>],
    weights: &[f64],
    qs: [f64; N],
) -> [Option<f64>; N] {
    let pooled: Vec<(f64, f64)> = draws
        .iter()
        .zip(weights)
        .filter(|(_, w)| **w > 0.0)
        .filter_map(|(d, &w)| d.as_ref().map(|d| (d, w)))
        .flat_map(|(d, w)| {
            let each = w / d.len() as f64;
            d.iter().map(move |&v| (v, each))
        })
        .collect();
    weighted_percentiles(pooled, qs)
}

/// The percentiles `qs` of the weighted values `(value, weight)` (∞: beyond [`MAX_FLIGHTS`],
/// given as `None`): the first value whose cumulative weight reaches `q` of the total.
pub(crate) fn weighted_percentiles<const N: usize>(
    mut pooled: Vec<(f64, f64)>,
    qs: [f64; N],
) -> [Option<f64>; N] {
    pooled.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = pooled.iter().map(|p| p.1).sum();
    qs.map(|q| {
        let mut acc = 0.0;
        for &(v, w) in &pooled {
            acc += w;
            if acc >= q * total {
                return finite(v);
            }
        }
        pooled.last().and_then(|p| finite(p.0))
    })
}

/// Grid of `ln β` over the √n + exponential law's support `[n_max/20, 2 n_max]`
/// (the knee law's posterior draws of the prediction, module docs).
pub const BETA_GRID: usize = 96;

/// The sorted flights to the threshold of the √n + exponential law over `options.draws` draws
/// from its posterior (∞: beyond [`MAX_FLIGHTS`]), exact for the model rather than the delta
/// method: for a fixed `β` the law is linear in `θ = (Q0, Q0 α, Q0 α₄)`,
/// `Q(n) = θ₁ − θ₂ √n − θ₃ e^{n/β}`, so with a flat prior on `θ`, `p(σ) ∝ 1/σ` and `ln β`
/// uniform on the fit's support `[n_max/20, 2 n_max]` (a [`BETA_GRID`]-point grid),
///
/// ```text
/// p(β | y) ∝ |XᵀWX|^{−1/2} S(β)^{−(m−3)/2},   θ | β, y ~ t_{m−3}(θ̂, S/(m−3) · (XᵀWX)⁻¹)
/// ```
///
/// (`S` the weighted residual sum of squares of the least squares at `β`; Gelman et al.,
/// *Bayesian Data Analysis*, §14.2). A pair `(β, θ)` outside the fit's constraints (`α, α₄ ≥ 0`,
/// `α₄ ≤ 0.1`, `Q0 > 0`) is rejected and redrawn (at most 50 tries per draw): the posterior
/// truncated to them. Unlike log-normal draws about the optimum, this follows the banana that
/// `α₄` and `β` trace when the checks stop before the knee: every knee the checks allow is
/// drawn, by how well it fits. `None` with fewer than 5 points or no accepted draw.
fn sqrt_exp_draws(pts: &Points, n_max: f64, options: &FadeFitOptions) -> Option<Vec<f64>> {
    let (grid, _) = sqrt_exp_grid(pts, n_max)?;
    let nu = pts.x.len() - 3;
    let mut cum = Vec::with_capacity(grid.len());
    let mut acc = 0.0;
    for g in &grid {
        acc += g.weight;
        cum.push(acc);
    }
    let mut rng = SplitMix(options.seed);
    let mut out: Vec<f64> = Vec::with_capacity(options.draws);
    for _ in 0..options.draws {
        for _ in 0..50 {
            let u = rng.uniform() * acc;
            let g = &grid[cum.partition_point(|&c| c < u).min(grid.len() - 1)];
            let (beta, theta, l, sse) = (g.beta, &g.theta, &g.l, g.sse);
            // σ² = S / χ²_ν, θ = θ̂ + σ L⁻ᵀ z
            let chi2: f64 = (0..nu).map(|_| rng.normal().powi(2)).sum();
            let sigma = (sse / chi2).sqrt();
            let z = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal());
            let Some(dz) = l.transpose().solve_upper_triangular(&z) else {
                break;
            };
            let t = theta + sigma * dz;
            let p = [t[0], t[1] / t[0], t[2] / t[0], beta];
            if t[0] > 0.0 && p[1] >= 0.0 && (0.0..=0.1).contains(&p[2]) {
                out.push(
                    flights_to(CapacityLaw::SqrtExp, &p, options.eol_soh).unwrap_or(f64::INFINITY),
                );
                break;
            }
        }
    }
    out.sort_by(f64::total_cmp);
    (!out.is_empty()).then_some(out)
}

/// One node of the √n + exponential law's grid over `ln β`: the least squares of the linear
/// parameters `θ = (Q0, Q0 α, Q0 α₄)` at that knee.
struct KneeNode {
    beta: f64,
    theta: nalgebra::Vector3<f64>,
    /// Cholesky factor of `XᵀWX`.
    l: nalgebra::Matrix3<f64>,
    /// Weighted residual sum of squares.
    sse: f64,
    /// Posterior weight of the node, `∝ |XᵀWX|^{−1/2} S^{−(m−3)/2}`, relative to the largest.
    weight: f64,
}

/// The grid of [`sqrt_exp_draws`] over `ln β ∈ [ln(n_max/20), ln(2 n_max)]` for the points
/// `pts` (its nodes, and the sum of their weights); `None` with fewer than 5 points or no node.
fn sqrt_exp_grid(pts: &Points, n_max: f64) -> Option<(Vec<KneeNode>, f64)> {
    let (x, y) = (&pts.x, &pts.y);
    let m = x.len();
    if m < 5 || n_max.is_nan() || n_max <= 0.0 {
        return None;
    }
    let nu = m - 3;
    let wt = |i: usize| pts.w.as_ref().map_or(1.0, |w| w[i]);
    let (lo, hi) = ((n_max / 20.0).ln(), (2.0 * n_max).ln());
    let mut grid: Vec<(KneeNode, f64)> = Vec::with_capacity(BETA_GRID);
    for j in 0..BETA_GRID {
        let beta = (lo + (hi - lo) * (j as f64 + 0.5) / BETA_GRID as f64).exp();
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        let mut r = nalgebra::Vector3::<f64>::zeros();
        for i in 0..m {
            let phi = nalgebra::Vector3::new(1.0, -x[i].sqrt(), -(x[i] / beta).exp());
            a += wt(i) * phi * phi.transpose();
            r += wt(i) * y[i] * phi;
        }
        let Some(ch) = a.cholesky() else { continue };
        let theta = ch.solve(&r);
        let sse: f64 = (0..m)
            .map(|i| {
                let phi = nalgebra::Vector3::new(1.0, -x[i].sqrt(), -(x[i] / beta).exp());
                wt(i) * (y[i] - phi.dot(&theta)).powi(2)
            })
            .sum();
        let l = ch.l();
        let log_det = 2.0 * (0..3).map(|k| l[(k, k)].ln()).sum::<f64>();
        let lp = -0.5 * log_det - 0.5 * nu as f64 * sse.max(f64::MIN_POSITIVE).ln();
        if lp.is_finite() && theta.iter().all(|v| v.is_finite()) {
            grid.push((
                KneeNode {
                    beta,
                    theta,
                    l,
                    sse,
                    weight: 0.0,
                },
                lp,
            ));
        }
    }
    let top = grid.iter().map(|g| g.1).fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return None;
    }
    let mut total = 0.0;
    let nodes: Vec<KneeNode> = grid
        .into_iter()
        .map(|(mut g, lp)| {
            g.weight = (lp - top).exp();
            total += g.weight;
            g
        })
        .collect();
    Some((nodes, total))
}

/// Fewest capacity checks (or bins) for [`Evidence::Stacking`]: an earlier half of at least 5
/// (the knee law's posterior needs 5) and a later half of at least 3 to score.
pub const MIN_STACKING_CHECKS: usize = 8;

/// Most iterations of the stacking's fixed point (module docs); it stops earlier when no weight
/// moves by `1e-10`.
const STACK_ITERATIONS: usize = 5000;

/// The stacking weights of the laws with draws (module docs): each law fitted to the earlier
/// `⌈m/2⌉` points, its log predictive density of each later point, and the weights on the
/// simplex maximising `Σ_i ln Σ_l w_l p_l(y_i)`. A law whose earlier-half fit has no
/// covariance gets no weight; `None` with fewer than [`MIN_STACKING_CHECKS`] points or no law
/// to weigh.
fn stacking_weights(
    laws: &[LawFit],
    draws: &[Option<Vec<f64>>],
    pts: &Points,
    n_max: f64,
) -> Option<Vec<f64>> {
    let m = pts.x.len();
    if m < MIN_STACKING_CHECKS {
        return None;
    }
    let half = m.div_ceil(2);
    let early = Points {
        x: pts.x[..half].to_vec(),
        y: pts.y[..half].to_vec(),
        w: pts.w.as_ref().map(|w| w[..half].to_vec()),
    };
    let later: Vec<(f64, f64, f64)> = (half..m)
        .map(|i| (pts.x[i], pts.y[i], pts.w.as_ref().map_or(1.0, |w| w[i])))
        .collect();
    let mut rows: Vec<(usize, Vec<f64>)> = Vec::new();
    for (k, l) in laws.iter().enumerate() {
        if draws[k].is_none() {
            continue;
        }
        let lp = match l.law {
            CapacityLaw::SqrtExp => knee_predictive(&early, n_max, &later),
            law => delta_predictive(law, &early, &later),
        };
        if let Some(lp) = lp.filter(|lp| lp.iter().all(|v| v.is_finite())) {
            rows.push((k, lp));
        }
    }
    if rows.is_empty() {
        return None;
    }
    let stacked = stack(&rows.iter().map(|r| r.1.clone()).collect::<Vec<_>>());
    let mut w = vec![0.0; laws.len()];
    for ((k, _), v) in rows.iter().zip(stacked) {
        w[*k] = v;
    }
    Some(w)
}

/// The weights on the simplex maximising `Σ_i ln Σ_l w_l e^{lp[l][i]}` (concave in `w`), by the
/// fixed point `w_l ← (1/N) Σ_i w_l p_li / Σ_j w_j p_ji` from equal weights (the EM step of a
/// mixture's proportions, Dempster, Laird & Rubin 1977: it never lowers the objective, and from
/// the interior it converges to the maximum).
fn stack(lp: &[Vec<f64>]) -> Vec<f64> {
    let k = lp.len();
    let n = lp[0].len();
    // per point, each law's density relative to the best law's there
    let points: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let top = lp.iter().map(|l| l[i]).fold(f64::NEG_INFINITY, f64::max);
            lp.iter().map(|l| (l[i] - top).exp()).collect()
        })
        .collect();
    let mut w = vec![1.0 / k as f64; k];
    for _ in 0..STACK_ITERATIONS {
        let mut next = vec![0.0; k];
        for p in &points {
            let total: f64 = w.iter().zip(p).map(|(w, p)| w * p).sum();
            if total > 0.0 {
                for ((x, w), p) in next.iter_mut().zip(&w).zip(p) {
                    *x += w * p / total / n as f64;
                }
            }
        }
        let moved = w
            .iter()
            .zip(&next)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        w = next;
        if moved < 1e-10 {
            break;
        }
    }
    w
}

/// `ln` of the normal density of `y` about `mu` with variance `var`.
fn ln_normal(y: f64, mu: f64, var: f64) -> f64 {
    -0.5 * ((std::f64::consts::TAU * var).ln() + (y - mu).powi(2) / var)
}

/// `ln Γ(k/2)` for a whole `k ≥ 1`, exactly by `Γ(x + 1) = x Γ(x)` from `Γ(½) = √π`, `Γ(1) = 1`.
fn ln_gamma_half(k: usize) -> f64 {
    let (mut x, mut acc) = if k % 2 == 1 {
        (0.5, 0.5 * std::f64::consts::PI.ln())
    } else {
        (1.0, 0.0)
    };
    while x < k as f64 / 2.0 - 0.25 {
        acc += x.ln();
        x += 1.0;
    }
    acc
}

/// The log predictive densities of the later points `(n, y, count)` for a law fitted by
/// least squares to the earlier points `early`, as the band draws it (a Gaussian about the
/// optimum, the delta method, [`law_draws`]): `y ~ N(μ̂(n), σ̂²/c + gᵀ Σ g)`, `g = ∂μ/∂p` at the
/// optimum, `Σ = σ̂² (JᵀWJ)⁻¹`. `None` when the fit fails or has no covariance.
fn delta_predictive(
    law: CapacityLaw,
    early: &Points,
    later: &[(f64, f64, f64)],
) -> Option<Vec<f64>> {
    let (f, ..) = fit_law(law, early, early.x[early.x.len() - 1])?;
    let (cov, s2) = (f.covariance.as_ref()?, f.sigma2?);
    let p = &f.params;
    let k = p.len();
    let mut d = [0.0; 4];
    Some(
        later
            .iter()
            .map(|&(n, y, c)| {
                law.dsoh(p, n, &mut d);
                let g: Vec<f64> = (0..k)
                    .map(|i| if i == 0 { law.soh(p, n) } else { p[0] * d[i] })
                    .collect();
                let spread: f64 = (0..k)
                    .flat_map(|i| (0..k).map(move |j| (i, j)))
                    .map(|(i, j)| g[i] * cov[(i, j)] * g[j])
                    .sum();
                ln_normal(y, p[0] * law.soh(p, n), s2 / c + spread.max(0.0))
            })
            .collect(),
    )
}

/// The log predictive densities of the later points `(n, y, count)` for the √n + exponential
/// law given the earlier points, from its posterior as the band draws it ([`sqrt_exp_draws`],
/// the knee's support `[n_max/20, 2 n_max]` of the whole fit): a mixture over the grid of `ln β`
/// of Student-t densities, `t_ν(φᵀθ̂, S/ν · (1/c + φᵀ(XᵀWX)⁻¹φ))`, `ν = m_early − 3`,
/// `φ = (1, −√n, −e^{n/β})` (not truncated to the constraints). `None` without a grid.
fn knee_predictive(early: &Points, n_max: f64, later: &[(f64, f64, f64)]) -> Option<Vec<f64>> {
    let (grid, total) = sqrt_exp_grid(early, n_max)?;
    let nu = early.x.len() - 3;
    let nf = nu as f64;
    let norm = ln_gamma_half(nu + 1) - ln_gamma_half(nu) - 0.5 * (nf * std::f64::consts::PI).ln();
    Some(
        later
            .iter()
            .map(|&(n, y, c)| {
                let terms: Vec<f64> = grid
                    .iter()
                    .filter_map(|g| {
                        let phi = nalgebra::Vector3::new(1.0, -n.sqrt(), -(n / g.beta).exp());
                        let v = g.l.solve_lower_triangular(&phi)?.norm_squared();
                        let scale2 = g.sse / nf * (1.0 / c + v);
                        let t = (y - phi.dot(&g.theta)).powi(2) / (nf * scale2);
                        Some(
                            (g.weight / total).ln() + norm
                                - 0.5 * scale2.ln()
                                - 0.5 * (nf + 1.0) * t.ln_1p(),
                        )
                    })
                    .collect();
                let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                top + terms.iter().map(|t| (t - top).exp()).sum::<f64>().ln()
            })
            .collect(),
    )
}

/// The sorted flights to the threshold over `options.draws` parameter draws (∞: beyond
/// [`MAX_FLIGHTS`]); `None` without a covariance or a Cholesky factor of it. A positive
/// scale parameter (`Q0`, `α`, `α₄`, `β`) is drawn log-normal, `p̂ e^{δ}`; the power law's
/// exponent `z` and a parameter at 0 (on its bound) normal, `p̂ + δ`; `δ = L u`, `u ~ N(0, I)`,
/// `LLᵀ = D⁻¹ Σ D⁻¹`, `D = diag(p̂)` over the log-normal ones (the delta method:
/// `Cov(ln p_i, ln p_j) ≈ Σ_ij / (p̂_i p̂_j)`, as the fitted block's draws). A draw whose
/// capacity at `n = 0` is not positive is left out.
fn law_draws(law: &LawFit, options: &FadeFitOptions) -> Option<Vec<f64>> {
    let sigma = law.covariance.as_ref()?;
    let k = law.params.len();
    // the power law's exponent is not a scale: drawn normal with the parameters at 0
    let logged = |i: usize| law.params[i] > 0.0 && !(law.law == CapacityLaw::Power && i == 2);
    let d: Vec<f64> = (0..k)
        .map(|i| if logged(i) { law.params[i] } else { 1.0 })
        .collect();
    let cov = DMatrix::from_fn(k, k, |i, j| sigma[(i, j)] / (d[i] * d[j]));
    // a tiny ridge keeps the Cholesky factor of a near-singular covariance
    let mut c = cov.clone();
    for i in 0..k {
        c[(i, i)] += 1e-300_f64.max(1e-14 * cov[(i, i)].abs());
    }
    let l = c.cholesky()?.l();
    let mut rng = SplitMix(options.seed);
    let mut u = vec![0.0; k];
    let mut p = vec![0.0; k];
    let mut out: Vec<f64> = Vec::with_capacity(options.draws);
    for _ in 0..options.draws {
        for v in u.iter_mut() {
            *v = rng.normal();
        }
        for i in 0..k {
            let delta = (0..=i).map(|j| l[(i, j)] * u[j]).sum::<f64>();
            let v = law.params[i];
            p[i] = if logged(i) {
                v * delta.exp()
            } else {
                v + delta
            };
        }
        // a draw whose capacity at n = 0 is not positive (α₄ ≥ 1) is no capacity law: left out
        if law.law.soh(&p, 0.0) > 0.0 {
            out.push(flights_to(law.law, &p, options.eol_soh).unwrap_or(f64::INFINITY));
        }
    }
    out.sort_by(f64::total_cmp);
    (!out.is_empty()).then_some(out)
}

/// A number for a message, short whatever its size (`1e300`, not 301 digits).
pub(crate) fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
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
pub(crate) fn check_points(
    flights: &[f64],
    values: &[f64],
    what: &str,
    unit: &str,
) -> Result<(), FitError> {
    let bad = |m: String| Err(FitError::Problem(m));
    for (k, (&x, &y)) in flights.iter().zip(values).enumerate() {
        if !(x.is_finite() && x >= 0.0) {
            return bad(format!(
                "point {}: flights {x} must be a finite number >= 0",
                k + 1
            ));
        }
        if x > MAX_FLIGHTS {
            return bad(format!(
                "point {}: flights {} is above the accepted {MAX_FLIGHTS:e} (the cycle cap of a life)",
                k + 1,
                crate::fade::short(x)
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
    let pts = Points::new(flights, resistance_ohm);
    let mut warnings: Vec<String> = pts
        .warning(m, "resistance measurements")
        .into_iter()
        .collect();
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
        let problem = pts.problem(law);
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
        let st = Stats::new(law, &f, &pts, flights, resistance_ohm);
        if st.std_errors.is_none() {
            warnings.push(format!(
                "resistance {}: the data do not determine both parameters (rank {}): no standard errors",
                law.name(),
                st.rank
            ));
        }
        laws.push(ResistanceLawFit {
            law,
            alpha_unit_stress: stress.map(|s| f.params[1] / s),
            params: f.params.clone(),
            std_errors: st.std_errors,
            rank: st.rank,
            rmse_ohm: st.rms,
            aic: st.aic,
            bic: st.bic,
            stop: f.stop.as_str(),
        });
    }
    let chosen = lowest_bic(laws.iter().map(|l| (l.std_errors.is_some(), l.bic)))
        .ok_or_else(|| FitError::Problem("no resistance law could be fitted to the data".into()))?;
    Ok(ResistanceFit {
        laws,
        chosen,
        warnings,
        flights_range: [flights[0], n_max],
        points: m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_half_is_exact_on_half_integers() {
        let pi = std::f64::consts::PI;
        // Γ(½) = √π, Γ(1) = 1, Γ(3/2) = √π/2, Γ(3) = 2, Γ(7/2) = 15√π/8, Γ(5) = 24
        for (k, g) in [
            (1, pi.sqrt()),
            (2, 1.0),
            (3, pi.sqrt() / 2.0),
            (6, 2.0),
            (7, 15.0 * pi.sqrt() / 8.0),
            (10, 24.0),
        ] {
            assert!((ln_gamma_half(k) - f64::ln(g)).abs() < 1e-12, "{k}");
        }
    }

    #[test]
    fn stacking_maximises_the_log_score_of_the_mixture() {
        // one law better on every point: all the weight
        let w = stack(&[vec![0.0, 0.0, 0.0], vec![-3.0, -2.0, -4.0]]);
        assert!(w[0] > 0.999 && (w[0] + w[1] - 1.0).abs() < 1e-12, "{w:?}");
        // each law better on half the points, by the same factor: equal weights
        let w = stack(&[vec![0.0, -2.0], vec![-2.0, 0.0]]);
        assert!((w[0] - 0.5).abs() < 1e-9, "{w:?}");
        // two points of density (1, a) and (a, 1) relative: the optimum of
        // ln(w + (1−w) a) + ln(w a + 1 − w) is w = ½ by symmetry; with three points, two for
        // the first law, w = 2/3 − a/(3(1 − a)) in closed form: check the stationarity
        let a: f64 = 0.1;
        let w = stack(&[vec![0.0, 0.0, a.ln()], vec![a.ln(), a.ln(), 0.0]]);
        let grad =
            2.0 * (1.0 - a) / (w[0] + (1.0 - w[0]) * a) - (1.0 - a) / (w[0] * a + 1.0 - w[0]);
        assert!(grad.abs() < 1e-6, "{w:?} {grad}");
    }

    #[test]
    fn stacking_weighs_the_laws_by_the_later_checks_or_falls_back_with_a_warning() {
        // linear fade: the √n law, fitted to the first half, curves away from the later checks
        let x: Vec<f64> = (0..16).map(|k| 40.0 * k as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, n)| {
                3.0 * (1.0 - 2e-4 * n) + 0.003 * (((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0)
            })
            .collect();
        let o = FadeFitOptions {
            evidence: Evidence::Stacking,
            draws: 200,
            ..FadeFitOptions::default()
        };
        let f = fit_capacity(&x, &y, &o).unwrap();
        let p = &f.prediction;
        assert_eq!(p.evidence, Evidence::Stacking);
        let w = |law| p.per_law.iter().find(|l| l.law == law).unwrap().weight;
        assert!((p.per_law.iter().map(|l| l.weight).sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(w(CapacityLaw::Sqrt) < 0.01, "{:?}", p.per_law);
        assert!(
            !f.warnings.iter().any(|w| w.contains("too few")),
            "{:?}",
            f.warnings
        );
        // 7 checks: Schwarz weights, said
        let f = fit_capacity(&x[..7], &y[..7], &o).unwrap();
        assert_eq!(f.prediction.evidence, Evidence::Schwarz);
        assert!(
            f.warnings.iter().any(|w| w.starts_with(
                "7 capacity checks: too few to weigh the laws by their predictions of the later half"
            )),
            "{:?}",
            f.warnings
        );
    }

    /// `Q = 3 (1 − 0.004 √n)` with ±2 mAh of deterministic noise at `m` checks one flight apart.
    fn sqrt_checks(m: usize) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..m).map(|k| k as f64).collect();
        let y = x
            .iter()
            .enumerate()
            .map(|(k, n)| {
                3.0 * (1.0 - 0.004 * n.sqrt())
                    + 0.002 * (((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0)
            })
            .collect();
        (x, y)
    }

    #[test]
    fn the_fit_of_bin_means_is_the_full_fit() {
        let (x, y) = sqrt_checks(5000);
        let n_max = x[x.len() - 1];
        for law in [CapacityLaw::Sqrt, CapacityLaw::Power] {
            let full = Points::binned_above(&x, &y, usize::MAX);
            let bins = Points::binned_above(&x, &y, 500);
            assert!(full.w.is_none() && bins.x.len() == 500);
            let (f_full, ..) = fit_law(law, &full, n_max).unwrap();
            let (f_bins, ..) = fit_law(law, &bins, n_max).unwrap();
            let s_full = Stats::new(law, &f_full, &full, &x, &y);
            let s_bins = Stats::new(law, &f_bins, &bins, &x, &y);
            let se = s_full.std_errors.as_ref().unwrap();
            let se_b = s_bins.std_errors.as_ref().unwrap();
            for k in 0..f_full.params.len() {
                // the optimum within a tenth of a standard error, the standard errors within 2 %
                assert!(
                    (f_bins.params[k] - f_full.params[k]).abs() < 0.1 * se[k],
                    "{law:?} {k}: {:?} vs {:?} (se {se:?})",
                    f_bins.params,
                    f_full.params
                );
                assert!((se_b[k] / se[k] - 1.0).abs() < 0.02, "{se_b:?} vs {se:?}");
            }
            assert!((s_bins.rms / s_full.rms - 1.0).abs() < 1e-3);
            assert!((s_bins.bic - s_full.bic).abs() < 1e-2 * s_full.bic.abs());
        }
    }

    #[test]
    fn g4_many_checks_are_fitted_on_bins_and_say_so() {
        let (x, y) = sqrt_checks(MAX_FIT_POINTS + 1);
        let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
        assert!(
            f.warnings[0]
                .starts_with("2001 capacity checks: the laws are fitted to the means of 2000 bins"),
            "{:?}",
            f.warnings
        );
        assert_eq!(f.laws[f.chosen].law, CapacityLaw::Sqrt, "{:?}", f.laws);
        let (x, y) = sqrt_checks(MAX_FIT_POINTS);
        let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
        assert!(
            !f.warnings.iter().any(|w| w.contains("bins")),
            "{:?}",
            f.warnings
        );
    }

    #[test]
    fn g4_a_flight_count_beyond_the_horizon_is_refused() {
        let o = FadeFitOptions::default();
        let e = fit_capacity(&[0.0, 50.0, 1e300], &[3.0, 2.9, 2.8], &o)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "point 3: flights 1e300 is above the accepted 1e8 (the cycle cap of a life)"
        );
        assert!(fit_capacity(&[0.0, 50.0, MAX_FLIGHTS], &[3.0, 2.9, 2.8], &o).is_ok());
        let e = fit_resistance(&[0.0, 50.0, 2e8], &[0.03, 0.031, 0.032], None)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("point 3: flights 200000000 is above"), "{e}");
    }
}

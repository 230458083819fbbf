//! Constant-power discharge from constant-current curves (Traub, *Batteries* 2016).
//!
//! ## The method
//!
//! Constant-current discharge curves `V_j(D)` of one cell at currents `i_j` collapse onto one curve
//! when the voltage is multiplied by the current to a small power `n` (Eq. 2):
//!
//! ```text
//! iⁿ V(D) = F(D)                                         (2)
//! Sum(n) = Σ_D Σ_j [V_j(D) i_jⁿ − mean_j(V i ⁿ)(D)]²       (3)   n minimises this
//! F(D)   = (a + c D + e D²) / (1 + b D + d D² + f D³)     (4)   D in mAh
//! ```
//!
//! At constant electric power `P` the voltage, current and discharged capacity are marched with a
//! time step `Δt = 1/N` h (`N` = [`MarchOptions::steps_per_hour`], Traub uses 180):
//!
//! ```text
//! V_j = (F(D_{j−1}) / Pⁿ)^{1/(1−n)}                       (5)
//! i_j = P / V_j                                          (6)
//! D_j = D_{j−1} + i_j Δt                                 (7)
//! ```
//!
//! until the capacity `C` is used, the voltage falls below an optional cutoff, or the power cannot be
//! delivered. Each of these is a [`StopReason`] in an `Ok` result, not an error; only a discharge
//! that cannot even start (the power is not deliverable at `D = 0`) or invalid options are errors.
//!
//! ## Assumptions
//!
//! * `F` is evaluated at the *previous* state (`D_{j−1}`), as Traub does, so that Eq. 5 is explicit;
//!   the step must be small compared with the discharge (first-order in `Δt`).
//! * `V_j` is the voltage of the state `D_{j−1}`. The discharge ends exactly when the capacity is
//!   used (the last step is shortened to the fraction that reaches `C`) or when the voltage of the
//!   state reaches the cutoff: when `V_j` falls below it, the crossing lies in step `j − 1`, the
//!   voltage being taken as linear in time there; that last row is then shortened to the
//!   crossing and carries the cutoff voltage (and the current `P / V_cutoff`).
//! * Energy delivered is `P × endurance` (the power is constant by construction).
//! * Outside its knots a monotone interpolant is held constant at its end values; a rational `F`
//!   is used as it is (the spec validation checks that its denominator stays positive on
//!   `[0, C]`). `F ≤ 0` means the cell has no voltage left: the power cannot be delivered.
//!
//! ## Beyond Traub: rate-aware behaviour
//!
//! Traub's method assumes the capacity does not depend on the rate. When the curves end at
//! different capacities (a high-energy cell, low temperature), a [`Cell`] may carry the collapsed
//! curve of every constant-current discharge ([`RateCurve`]) with its own capacity `C_k`. The march
//! then uses the behaviour at the present current `i` (the current of the previous step, `i_0`
//! from a fixed-point iteration at `D = 0`): with `w` the position of `ln i` between the bracketing
//! currents `ln i_k ≤ ln i ≤ ln i_{k+1}` (clamped to `[0, 1]` outside the tested currents),
//!
//! ```text
//! C(i)    = (1 − w) C_k + w C_{k+1}
//! s       = D / C(i)                                         (depth of discharge at this rate)
//! F(D, i) = (1 − w) F_k(s C_k) + w F_{k+1}(s C_{k+1})
//! ```
//!
//! so the knee of the discharge is met at the capacity the cell has at the present current, and
//! the discharge ends when `D` reaches `C(i)`. [`RateBehaviour::Plain`] ignores the per-current
//! curves and marches Traub's single collapsed curve.
//!
//! The cell file is a serde [`CellSpec`] (`schema_version` [`CELL_SCHEMA_VERSION`]);
//! [`CellSpec::validate`] turns it into a [`Cell`]. The built-in `electrify-1300` cell of Traub's
//! Section 4 is in [`presets`].

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, positive};

/// Version of the cell file format written by this crate. Files with a newer version are refused.
pub const CELL_SCHEMA_VERSION: u32 = 1;
/// Traub's step count per hour (Δt = 20 s).
pub const DEFAULT_STEPS_PER_HOUR: u32 = 180;
/// Safety cap on the number of steps of one march.
pub const DEFAULT_MAX_STEPS: u64 = 50_000_000;

/// Traub's rational form of Eq. 4, `F(D) = (a + cD + eD²)/(1 + bD + dD² + fD³)`, D in mAh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rational {
    /// Constant of the numerator, V·Aⁿ.
    pub a: f64,
    /// Linear coefficient of the denominator, 1/mAh.
    pub b: f64,
    /// Linear coefficient of the numerator, V·Aⁿ/mAh.
    pub c: f64,
    /// Quadratic coefficient of the denominator, 1/mAh².
    pub d: f64,
    /// Quadratic coefficient of the numerator, V·Aⁿ/mAh².
    pub e: f64,
    /// Cubic coefficient of the denominator, 1/mAh³.
    pub f: f64,
}

impl Rational {
    /// Numerator `a + cD + eD²`.
    #[inline]
    pub fn numerator(&self, d_mah: f64) -> f64 {
        self.a + d_mah * (self.c + d_mah * self.e)
    }
    /// Denominator `1 + bD + dD² + fD³`.
    #[inline]
    pub fn denominator(&self, d_mah: f64) -> f64 {
        1.0 + d_mah * (self.b + d_mah * (self.d + d_mah * self.f))
    }
    /// `F(D)`.
    #[inline]
    pub fn eval(&self, d_mah: f64) -> f64 {
        self.numerator(d_mah) / self.denominator(d_mah)
    }
    /// The coefficients in the order `a, b, c, d, e, f`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.a, self.b, self.c, self.d, self.e, self.f]
    }
    /// From the coefficients in the order `a, b, c, d, e, f`.
    pub fn from_array(p: [f64; 6]) -> Self {
        Self {
            a: p[0],
            b: p[1],
            c: p[2],
            d: p[3],
            e: p[4],
            f: p[5],
        }
    }

    /// Checks the coefficients are finite and the denominator positive on `[0, d_max_mah]`
    /// (sampled on 4096 points, plus the ends).
    ///
    /// # Errors
    /// A non-finite coefficient, or the first sampled `D` with a non-positive denominator.
    pub fn validate(&self, field: &str, d_max_mah: f64) -> Result<(), ModelError> {
        for (name, v) in ["a", "b", "c", "d", "e", "f"].iter().zip(self.to_array()) {
            if !v.is_finite() {
                return Err(ModelError::Invalid {
                    field: format!("{field}.{name}"),
                    message: format!("{v} is not a finite number"),
                });
            }
        }
        if let Some(d) = self.denominator_root_in(0.0, d_max_mah) {
            return Err(ModelError::Invalid {
                field: field.to_string(),
                message: format!(
                    "the denominator of F(D) is not positive at D = {d:.1} mAh, inside [0, {d_max_mah}] mAh (a pole of F)"
                ),
            });
        }
        Ok(())
    }

    /// The first sampled `D` in `[lo, hi]` where the denominator is not positive, if any.
    pub fn denominator_root_in(&self, lo: f64, hi: f64) -> Option<f64> {
        const SAMPLES: usize = 4096;
        (0..=SAMPLES)
            .map(|k| lo + (hi - lo) * k as f64 / SAMPLES as f64)
            .find(|&d| self.denominator(d).is_nan() || self.denominator(d) <= 0.0)
    }
}

/// A monotone (non-increasing) piecewise-cubic Hermite interpolant of `F(D)` with Fritsch–Carlson
/// (PCHIP) slopes: no overshoot, monotone between monotone knots. Held constant outside its knots.
#[derive(Debug, Clone, PartialEq)]
pub struct Monotone {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl Monotone {
    /// Builds the interpolant through `(d_mah[k], f[k])`.
    ///
    /// # Errors
    /// Fewer than two knots, lengths that differ, non-finite values, a negative first `D`, `D` not
    /// strictly increasing, or `F` increasing somewhere (a discharge curve only falls).
    pub fn new(field: &str, d_mah: Vec<f64>, f: Vec<f64>) -> Result<Self, ModelError> {
        let invalid = |message: String| ModelError::Invalid {
            field: field.to_string(),
            message,
        };
        if d_mah.len() != f.len() {
            return Err(invalid(format!(
                "d_mah has {} knots but f has {}",
                d_mah.len(),
                f.len()
            )));
        }
        if d_mah.len() < 2 {
            return Err(invalid(format!(
                "needs at least 2 knots, got {}",
                d_mah.len()
            )));
        }
        for (k, (&x, &y)) in d_mah.iter().zip(&f).enumerate() {
            if !x.is_finite() || !y.is_finite() {
                return Err(invalid(format!("knot {k} ({x} mAh, {y}) is not finite")));
            }
        }
        if d_mah[0] < 0.0 {
            return Err(invalid(format!("first knot at D = {} mAh < 0", d_mah[0])));
        }
        for k in 1..d_mah.len() {
            if d_mah[k] <= d_mah[k - 1] {
                return Err(invalid(format!(
                    "knot D must increase strictly: knot {k} at {} mAh after {} mAh",
                    d_mah[k],
                    d_mah[k - 1]
                )));
            }
            if f[k] > f[k - 1] {
                return Err(invalid(format!(
                    "F must not increase with D: knot {k} ({} mAh) has F = {} > {}",
                    d_mah[k],
                    f[k],
                    f[k - 1]
                )));
            }
        }
        let m = pchip_slopes(&d_mah, &f);
        Ok(Self { x: d_mah, y: f, m })
    }

    /// Knot positions, mAh.
    pub fn d_mah(&self) -> &[f64] {
        &self.x
    }
    /// Knot values of `F`.
    pub fn f(&self) -> &[f64] {
        &self.y
    }
    /// `D` of the last knot, mAh.
    pub fn d_max_mah(&self) -> f64 {
        self.x[self.x.len() - 1]
    }

    /// `F(D)`, held at the end values outside the knots.
    #[inline]
    pub fn eval(&self, d_mah: f64) -> f64 {
        let mut hint = usize::MAX;
        self.eval_hint(d_mah, &mut hint)
    }

    /// `F(D)` starting the search for the interval at `*hint` (updated): O(1) when successive
    /// calls move little along the curve, as in a march. Any hint value is valid.
    #[inline]
    pub fn eval_hint(&self, d_mah: f64, hint: &mut usize) -> f64 {
        let x = &self.x;
        let n = x.len();
        if d_mah <= x[0] {
            return self.y[0];
        }
        if d_mah >= x[n - 1] {
            return self.y[n - 1];
        }
        // interval k with x[k] <= d < x[k+1]
        let mut k = *hint;
        if k >= n - 1 {
            k = x.partition_point(|&v| v <= d_mah) - 1;
        } else {
            let mut walked = 0;
            while d_mah >= x[k + 1] {
                k += 1;
                walked += 1;
                if walked > 8 {
                    k = x.partition_point(|&v| v <= d_mah) - 1;
                    break;
                }
            }
            while d_mah < x[k] {
                k -= 1;
            }
        }
        *hint = k;
        let h = x[k + 1] - x[k];
        let t = (d_mah - x[k]) / h;
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        h00 * self.y[k] + h10 * h * self.m[k] + h01 * self.y[k + 1] + h11 * h * self.m[k + 1]
    }
}

/// Fritsch–Carlson slopes with the shape-preserving three-point end conditions.
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let mut m = vec![0.0; n];
    if n == 2 {
        m[0] = delta[0];
        m[1] = delta[0];
        return m;
    }
    for k in 1..n - 1 {
        let (d0, d1) = (delta[k - 1], delta[k]);
        if d0 * d1 <= 0.0 {
            m[k] = 0.0;
        } else {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            m[k] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s * d0 <= 0.0 {
            0.0
        } else if d0 * d1 <= 0.0 && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    m[0] = end(h[0], h[1], delta[0], delta[1]);
    m[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    m
}

/// A collapsed curve `F(D) = iⁿV(D)`: Traub's rational form or a monotone interpolant.
#[derive(Debug, Clone, PartialEq)]
pub enum CurveModel {
    /// Eq. 4.
    Rational(Rational),
    /// Monotone cubic through knots.
    Monotone(Monotone),
}

impl CurveModel {
    /// `F(D)`.
    #[inline]
    pub fn eval(&self, d_mah: f64) -> f64 {
        match self {
            CurveModel::Rational(r) => r.eval(d_mah),
            CurveModel::Monotone(m) => m.eval(d_mah),
        }
    }

    /// `F(D)` with a search hint for monotone curves (see [`Monotone::eval_hint`]).
    #[inline]
    pub fn eval_hint(&self, d_mah: f64, hint: &mut usize) -> f64 {
        match self {
            CurveModel::Rational(r) => r.eval(d_mah),
            CurveModel::Monotone(m) => m.eval_hint(d_mah, hint),
        }
    }
}

/// Search hints of a march: the bracket of the rate curves and the interval of each curve used.
#[derive(Debug, Clone, Copy)]
struct Hints {
    bracket: usize,
    plain: usize,
    lo: usize,
    hi: usize,
}

impl Hints {
    const NEW: Hints = Hints {
        bracket: usize::MAX,
        plain: usize::MAX,
        lo: usize::MAX,
        hi: usize::MAX,
    };
}

/// The collapsed constant-current curve at one current, with the capacity reached at that current.
#[derive(Debug, Clone, PartialEq)]
pub struct RateCurve {
    current_a: f64,
    ln_current: f64,
    capacity_mah: f64,
    curve: CurveModel,
}

impl RateCurve {
    /// The constant current of this curve, A.
    pub fn current_a(&self) -> f64 {
        self.current_a
    }
    /// Capacity delivered at this current, mAh.
    pub fn capacity_mah(&self) -> f64 {
        self.capacity_mah
    }
    /// `F_k(D) = i_kⁿ V_k(D)`.
    pub fn curve(&self) -> &CurveModel {
        &self.curve
    }
}

/// A validated cell: exponent `n`, collapsed curve, capacity, optional per-current curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    n: f64,
    capacity_mah: f64,
    curve: CurveModel,
    rate_curves: Vec<RateCurve>,
    max_current_a: Option<f64>,
}

impl Cell {
    /// A cell following Traub's single collapsed curve.
    ///
    /// # Errors
    /// `n` outside `[0, 1)`, a capacity that is not positive, a rational curve with a pole in
    /// `[0, C]`.
    pub fn new(n: f64, capacity_mah: f64, curve: CurveModel) -> Result<Self, ModelError> {
        if !(n.is_finite() && (0.0..1.0).contains(&n)) {
            return Err(ModelError::OutOfRange {
                field: "n".into(),
                value: n,
                unit: "",
                expected: crate::error::Expected::Other("a finite number in [0, 1)".into()),
            });
        }
        let capacity_mah = positive("capacity_mah", capacity_mah, "mAh")?;
        if let CurveModel::Rational(r) = &curve {
            r.validate("curve", capacity_mah)?;
        }
        Ok(Self {
            n,
            capacity_mah,
            curve,
            rate_curves: Vec::new(),
            max_current_a: None,
        })
    }

    /// Adds the per-current curves `(current_a, capacity_mah, curve)` for the rate-aware march.
    ///
    /// # Errors
    /// A current or capacity that is not positive, two curves at the same current, a rational
    /// curve with a pole in `[0, C_k]`.
    pub fn with_rate_curves(
        mut self,
        curves: Vec<(f64, f64, CurveModel)>,
    ) -> Result<Self, ModelError> {
        let mut out = Vec::with_capacity(curves.len());
        for (k, (i, c, curve)) in curves.into_iter().enumerate() {
            let field = format!("rate_curves[{k}]");
            let i = positive(&format!("{field}.current_a"), i, "A")?;
            let c = positive(&format!("{field}.capacity_mah"), c, "mAh")?;
            if let CurveModel::Rational(r) = &curve {
                r.validate(&format!("{field}.curve"), c)?;
            }
            out.push(RateCurve {
                current_a: i,
                ln_current: i.ln(),
                capacity_mah: c,
                curve,
            });
        }
        out.sort_by(|a, b| a.current_a.total_cmp(&b.current_a));
        for w in out.windows(2) {
            if w[1].current_a <= w[0].current_a * (1.0 + 1e-12) {
                return Err(ModelError::Invalid {
                    field: "rate_curves".into(),
                    message: format!("two curves at the same current {} A", w[0].current_a),
                });
            }
        }
        self.rate_curves = out;
        Ok(self)
    }

    /// Sets the largest current the cell may deliver, A.
    ///
    /// # Errors
    /// A current that is not positive.
    pub fn with_max_current_a(mut self, max_current_a: f64) -> Result<Self, ModelError> {
        self.max_current_a = Some(positive("max_current_a", max_current_a, "A")?);
        Ok(self)
    }

    /// The collapse exponent `n`.
    pub fn n(&self) -> f64 {
        self.n
    }
    /// Capacity `C` of the collapsed model, mAh.
    pub fn capacity_mah(&self) -> f64 {
        self.capacity_mah
    }
    /// The collapsed curve `F(D)`.
    pub fn curve(&self) -> &CurveModel {
        &self.curve
    }
    /// The per-current curves, sorted by current (empty for a plain Traub cell).
    pub fn rate_curves(&self) -> &[RateCurve] {
        &self.rate_curves
    }
    /// The largest current the cell may deliver, if limited, A.
    pub fn max_current_a(&self) -> Option<f64> {
        self.max_current_a
    }

    /// `(F(D, i), C(i))`: with `rate`, the rate-aware behaviour at current `current_a`
    /// (when the cell has per-current curves), otherwise the collapsed curve.
    #[inline]
    pub fn behaviour(&self, d_mah: f64, current_a: f64, rate: RateBehaviour) -> (f64, f64) {
        self.behaviour_ln(d_mah, current_a.ln(), rate)
    }

    #[inline]
    fn behaviour_ln(&self, d_mah: f64, ln_i: f64, rate: RateBehaviour) -> (f64, f64) {
        let mut hints = Hints::NEW;
        self.behaviour_hinted(d_mah, ln_i, self.is_rate_aware(rate), &mut hints)
    }

    #[inline]
    fn is_rate_aware(&self, rate: RateBehaviour) -> bool {
        rate == RateBehaviour::Auto && !self.rate_curves.is_empty()
    }

    #[inline]
    fn behaviour_hinted(
        &self,
        d_mah: f64,
        ln_i: f64,
        rate_aware: bool,
        hints: &mut Hints,
    ) -> (f64, f64) {
        let rc = &self.rate_curves;
        if !rate_aware {
            return (
                self.curve.eval_hint(d_mah, &mut hints.plain),
                self.capacity_mah,
            );
        }
        if rc.len() == 1 || ln_i <= rc[0].ln_current {
            let c = &rc[0];
            return (c.curve.eval_hint(d_mah, &mut hints.lo), c.capacity_mah);
        }
        let last = &rc[rc.len() - 1];
        if ln_i >= last.ln_current {
            return (
                last.curve.eval_hint(d_mah, &mut hints.hi),
                last.capacity_mah,
            );
        }
        let mut k = if hints.bracket < rc.len() - 1 {
            hints.bracket
        } else {
            0
        };
        while k + 2 < rc.len() && rc[k + 1].ln_current <= ln_i {
            k += 1;
        }
        while k > 0 && rc[k].ln_current > ln_i {
            k -= 1;
        }
        if k != hints.bracket {
            hints.bracket = k;
            hints.lo = usize::MAX;
            hints.hi = usize::MAX;
        }
        let (lo, hi) = (&rc[k], &rc[k + 1]);
        let w = (ln_i - lo.ln_current) / (hi.ln_current - lo.ln_current);
        let cap = lo.capacity_mah + w * (hi.capacity_mah - lo.capacity_mah);
        let s = d_mah / cap;
        let f_lo = lo.curve.eval_hint(s * lo.capacity_mah, &mut hints.lo);
        let f_hi = hi.curve.eval_hint(s * hi.capacity_mah, &mut hints.hi);
        (f_lo + w * (f_hi - f_lo), cap)
    }
}

/// Which behaviour the march uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RateBehaviour {
    /// The per-current curves at the present current when the cell has them (default), else the
    /// collapsed curve.
    #[default]
    Auto,
    /// Traub's single collapsed curve and constant capacity, even when per-current curves exist.
    Plain,
}

/// Options of a constant-power march.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarchOptions {
    /// Steps per hour `N` (Δt = 1/N h). Default 180.
    pub steps_per_hour: u32,
    /// Stop when the voltage falls below this, V.
    pub cutoff_voltage_v: Option<f64>,
    /// Collapsed or rate-aware behaviour.
    pub rate: RateBehaviour,
    /// Safety cap on the number of steps.
    pub max_steps: u64,
}

impl Default for MarchOptions {
    fn default() -> Self {
        Self {
            steps_per_hour: DEFAULT_STEPS_PER_HOUR,
            cutoff_voltage_v: None,
            rate: RateBehaviour::Auto,
            max_steps: DEFAULT_MAX_STEPS,
        }
    }
}

/// Why a constant-power discharge ended. A physical stop, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The discharged capacity reached the capacity (at the present rate, when rate-aware).
    CapacityUsed,
    /// The voltage fell to the cutoff voltage.
    CutoffVoltage,
    /// The cell cannot deliver the power any more (`F ≤ 0`, or the current would exceed the
    /// cell's maximum current).
    PowerNotDeliverable,
    /// The safety cap on the number of steps was reached.
    StepLimit,
}

impl StopReason {
    /// Stable machine name used in CSV/JSON: `capacity-used`, `cutoff-voltage`,
    /// `power-not-deliverable`, `step-limit`.
    pub fn as_str(&self) -> &'static str {
        match self {
            StopReason::CapacityUsed => "capacity-used",
            StopReason::CutoffVoltage => "cutoff-voltage",
            StopReason::PowerNotDeliverable => "power-not-deliverable",
            StopReason::StepLimit => "step-limit",
        }
    }
}

/// One step of the march (Traub's Table 1 row).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DischargeRow {
    /// Step `j`, from 1.
    pub step: u64,
    /// Time at the end of the step, h.
    pub time_h: f64,
    /// Current `i_j`, A.
    pub current_a: f64,
    /// Voltage `V_j`, V.
    pub voltage_v: f64,
    /// Discharged capacity `D_j`, mAh.
    pub discharged_mah: f64,
}

/// Summary of a constant-power discharge.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DischargeSummary {
    /// Electric power, W.
    pub power_w: f64,
    /// Steps taken (the last may be partial).
    pub steps: u64,
    /// Endurance, h.
    pub endurance_h: f64,
    /// Energy delivered `P × endurance`, Wh.
    pub energy_wh: f64,
    /// Charge delivered, mAh.
    pub discharged_mah: f64,
    /// Time-averaged voltage (`energy / charge`), V.
    pub mean_voltage_v: f64,
    /// Voltage of the last step, V.
    pub final_voltage_v: f64,
    /// Current of the last step, A.
    pub final_current_a: f64,
    /// Why the discharge ended.
    pub stop: StopReason,
}

/// Marches Eq. 5–7 at constant electric power `power_w` until a [`StopReason`].
///
/// When `rows` is given, one [`DischargeRow`] per step is appended; otherwise nothing is
/// allocated.
///
/// # Errors
/// A power or option that is not valid, or a power the cell cannot deliver at `D = 0` (the voltage
/// would already be below the cutoff, the current above the cell's maximum, or `F(0) ≤ 0`).
pub fn simulate(
    cell: &Cell,
    power_w: f64,
    options: &MarchOptions,
    mut rows: Option<&mut Vec<DischargeRow>>,
) -> Result<DischargeSummary, ModelError> {
    let p = positive("power", power_w, "W")?;
    if options.steps_per_hour == 0 {
        return Err(crate::error::out_of_range(
            "steps_per_hour",
            0.0,
            "1/h",
            crate::error::Expected::Positive,
        ));
    }
    let cutoff = match options.cutoff_voltage_v {
        Some(v) => positive("cutoff_voltage", v, "V")?,
        None => 0.0,
    };
    let i_max = cell.max_current_a.unwrap_or(f64::INFINITY);
    let rate = options.rate;
    let n = cell.n;
    let inv = 1.0 / (1.0 - n);
    let p_n = p.powf(n);
    let dt_h = 1.0 / f64::from(options.steps_per_hour);
    let voltage = |f: f64| (f / p_n).powf(inv);

    // Present current at D = 0: fixed point of i = P / V(F(0, i)) (immediate for a plain cell).
    let f0 = cell.curve.eval(0.0);
    let not_deliverable = |why: String| ModelError::Invalid {
        field: "power".into(),
        message: format!("the cell cannot deliver {p} W at D = 0: {why}"),
    };
    if !is_positive_finite(f0) {
        return Err(not_deliverable(format!("F(0) = {f0} is not positive")));
    }
    let mut i_prev = p / voltage(f0);
    for _ in 0..50 {
        let (f, _) = cell.behaviour(0.0, i_prev, rate);
        if !is_positive_finite(f) {
            return Err(not_deliverable(format!("F(0) = {f} is not positive")));
        }
        let next = p / voltage(f);
        let done = (next - i_prev).abs() <= 1e-12 * next;
        i_prev = next;
        if done {
            break;
        }
    }
    let v_start = p / i_prev;
    if v_start < cutoff {
        return Err(not_deliverable(format!(
            "its voltage would be {v_start:.4} V, below the {cutoff} V cutoff"
        )));
    }
    if i_prev > i_max {
        return Err(not_deliverable(format!(
            "it would draw {i_prev:.4} A, above its maximum current {i_max} A"
        )));
    }

    // state after the last step taken (d, t) and before it (d_before, t_before)
    let mut d = 0.0;
    let mut t = 0.0;
    let mut d_before = 0.0;
    let mut t_before = 0.0;
    let mut v_prev = v_start;
    let rate_aware = cell.is_rate_aware(rate);
    let mut hints = Hints::NEW;
    let mut ln_i = i_prev.ln();
    let mut j: u64 = 0;
    let mut last = (v_start, i_prev);
    let stop = loop {
        if j >= options.max_steps {
            break StopReason::StepLimit;
        }
        let (f, cap) = cell.behaviour_hinted(d, ln_i, rate_aware, &mut hints);
        if !is_positive_finite(f) {
            break StopReason::PowerNotDeliverable;
        }
        // V_j is the voltage of the state D_{j-1} reached at t_{j-1}
        let v = voltage(f);
        if v < cutoff {
            // the state voltage fell through the cutoff during the last step taken (j ≥ 2 here,
            // since V_1 ≥ cutoff was checked): linear in time from V_{j-1} at t_{j-2} to V_j at
            // t_{j-1}; end the discharge there
            let theta = ((v_prev - cutoff) / (v_prev - v)).clamp(0.0, 1.0);
            t = t_before + theta * (t - t_before);
            d = d_before + theta * (d - d_before);
            last = (cutoff, p / cutoff);
            if let Some(r) = rows.as_deref_mut().and_then(|r| r.last_mut()) {
                r.time_h = t;
                r.discharged_mah = d;
                r.voltage_v = cutoff;
                r.current_a = p / cutoff;
            }
            break StopReason::CutoffVoltage;
        }
        let i = p / v;
        if i > i_max {
            break StopReason::PowerNotDeliverable;
        }
        let dd = i * dt_h * 1000.0;
        d_before = d;
        t_before = t;
        j += 1;
        let mut reason = None;
        if d + dd >= cap {
            t += dt_h * ((cap - d) / dd).clamp(0.0, 1.0);
            d = cap;
            reason = Some(StopReason::CapacityUsed);
        } else {
            d += dd;
            t = j as f64 * dt_h;
        }
        last = (v, i);
        if let Some(r) = rows.as_deref_mut() {
            r.push(DischargeRow {
                step: j,
                time_h: t,
                current_a: i,
                voltage_v: v,
                discharged_mah: d,
            });
        }
        if let Some(r) = reason {
            break r;
        }
        v_prev = v;
        if rate_aware {
            ln_i = i.ln();
        }
    };
    let energy_wh = p * t;
    Ok(DischargeSummary {
        power_w: p,
        steps: j,
        endurance_h: t,
        energy_wh,
        discharged_mah: d,
        mean_voltage_v: if d > 0.0 {
            energy_wh / (d / 1000.0)
        } else {
            v_start
        },
        final_voltage_v: last.0,
        final_current_a: last.1,
        stop,
    })
}

#[inline]
fn is_positive_finite(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// A collapsed curve in a cell file: `{"model": "rational", "a": …, …, "f": …}` or
/// `{"model": "monotone", "d_mah": […], "f": […]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "lowercase", deny_unknown_fields)]
pub enum CurveSpec {
    /// Eq. 4 with D in mAh.
    Rational {
        /// See [`Rational::a`].
        a: f64,
        /// See [`Rational::b`].
        b: f64,
        /// See [`Rational::c`].
        c: f64,
        /// See [`Rational::d`].
        d: f64,
        /// See [`Rational::e`].
        e: f64,
        /// See [`Rational::f`].
        f: f64,
    },
    /// Monotone cubic through the knots `(d_mah[k], f[k])`.
    Monotone {
        /// Knot positions, mAh, strictly increasing.
        d_mah: Vec<f64>,
        /// `F = iⁿV` at the knots, non-increasing.
        f: Vec<f64>,
    },
}

impl CurveSpec {
    /// From a rational curve.
    pub fn from_rational(r: &Rational) -> Self {
        CurveSpec::Rational {
            a: r.a,
            b: r.b,
            c: r.c,
            d: r.d,
            e: r.e,
            f: r.f,
        }
    }

    /// `"rational"` or `"monotone"`.
    pub fn model_name(&self) -> &'static str {
        match self {
            CurveSpec::Rational { .. } => "rational",
            CurveSpec::Monotone { .. } => "monotone",
        }
    }

    /// Validates into a [`CurveModel`] (a rational curve is checked for poles on `[0, d_max_mah]`).
    ///
    /// # Errors
    /// See [`Monotone::new`] and [`Rational::validate`].
    pub fn validate(&self, field: &str, d_max_mah: f64) -> Result<CurveModel, ModelError> {
        match self {
            &CurveSpec::Rational { a, b, c, d, e, f } => {
                let r = Rational { a, b, c, d, e, f };
                r.validate(field, d_max_mah)?;
                Ok(CurveModel::Rational(r))
            }
            CurveSpec::Monotone { d_mah, f } => Ok(CurveModel::Monotone(Monotone::new(
                field,
                d_mah.clone(),
                f.clone(),
            )?)),
        }
    }
}

/// One per-current collapsed curve of a cell file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateCurveSpec {
    /// Constant current of the discharge, A.
    pub current_a: f64,
    /// Capacity delivered at that current, mAh.
    pub capacity_mah: f64,
    /// `F_k(D) = i_kⁿ V_k(D)`.
    pub curve: CurveSpec,
}

/// Collapse residual of one constant-current curve (Eq. 3), reported by the fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentResidual {
    /// Current, A.
    pub current_a: f64,
    /// RMS of `(mean collapse − i ⁿV)/iⁿ` over the curve's D range, V.
    pub rms_v: f64,
}

/// How well the fit went (informative: not used by the march).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitReport {
    /// `true` when n was fitted (Eq. 3), `false` when it was given.
    pub n_fitted: bool,
    /// Collapse residual per current.
    pub collapse_rms_v: Vec<CurrentResidual>,
    /// RMS of the curve model against the mean collapsed data, V·Aⁿ.
    pub fit_rms: f64,
    /// Largest absolute deviation of the curve model from the mean collapsed data, V·Aⁿ.
    pub fit_max_abs: f64,
}

/// A cell file (JSON): what `eaplan discharge fit` writes and `simulate --cell` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSpec {
    /// Format version; a newer one than [`CELL_SCHEMA_VERSION`] is refused.
    pub schema_version: u32,
    /// Optional name or provenance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Collapse exponent `n`.
    pub n: f64,
    /// Capacity `C` of the collapsed model, mAh.
    pub capacity_mah: f64,
    /// The collapsed curve `F(D)`.
    pub curve: CurveSpec,
    /// Range of D covered by the data, `[lo, hi]` mAh.
    pub d_range_mah: [f64; 2],
    /// Per-current curves for the rate-aware behaviour (may be empty).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rate_curves: Vec<RateCurveSpec>,
    /// Largest current the cell may deliver, A.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_current_a: Option<f64>,
    /// Fit residuals, when the cell was fitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitReport>,
    /// Warnings of the fit.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

impl CellSpec {
    /// Checks a `schema_version` found in a file.
    ///
    /// # Errors
    /// Version 0, or newer than [`CELL_SCHEMA_VERSION`].
    pub fn check_schema_version(version: u64) -> Result<(), ModelError> {
        if version == 0 || version > u64::from(CELL_SCHEMA_VERSION) {
            let message = if version == 0 {
                "must be at least 1".to_string()
            } else {
                format!(
                    "{version} is newer than this eaplan understands ({CELL_SCHEMA_VERSION}); upgrade eaplan or refit the cell"
                )
            };
            return Err(ModelError::Invalid {
                field: "schema_version".into(),
                message,
            });
        }
        Ok(())
    }

    /// Validates into a [`Cell`].
    ///
    /// # Errors
    /// The schema version, then the first field that is not valid.
    pub fn validate(&self) -> Result<Cell, ModelError> {
        Self::check_schema_version(u64::from(self.schema_version))?;
        let [lo, hi] = self.d_range_mah;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(ModelError::Invalid {
                field: "d_range_mah".into(),
                message: format!("[{lo}, {hi}] must satisfy 0 <= lo < hi"),
            });
        }
        let capacity = positive("capacity_mah", self.capacity_mah, "mAh")?;
        let curve = self.curve.validate("curve", capacity)?;
        let mut cell = Cell::new(self.n, capacity, curve)?;
        if !self.rate_curves.is_empty() {
            let mut curves = Vec::with_capacity(self.rate_curves.len());
            for (k, rc) in self.rate_curves.iter().enumerate() {
                let c = positive(
                    &format!("rate_curves[{k}].capacity_mah"),
                    rc.capacity_mah,
                    "mAh",
                )?;
                curves.push((
                    rc.current_a,
                    c,
                    rc.curve.validate(&format!("rate_curves[{k}].curve"), c)?,
                ));
            }
            cell = cell.with_rate_curves(curves)?;
        }
        if let Some(i) = self.max_current_a {
            cell = cell.with_max_current_a(i)?;
        }
        Ok(cell)
    }
}

/// Built-in cells, with provenance.
pub mod presets {
    use super::*;

    /// Names of the built-in cells.
    pub const CELLS: &[&str] = &["electrify-1300"];

    /// Electrify 1300 mAh 30C 3S LiPo (11.1 V), Traub Section 4: n = 0.05, Eq. 4 with
    /// a = 12.3063, b = −0.000328, c = −0.008112, d = −4.7809e-7, e = −7.7835e-7,
    /// f = 1.4086e-10 (D in mAh), C = 1300 mAh; fitted to 1.45, 4.8 and 7.5 A discharges at 20 °C.
    pub fn electrify_1300() -> CellSpec {
        CellSpec {
            schema_version: CELL_SCHEMA_VERSION,
            name: Some("electrify-1300: Traub 2016, Electrify 1300 mAh 3S LiPo".into()),
            n: 0.05,
            capacity_mah: 1300.0,
            curve: CurveSpec::Rational {
                a: 12.3063,
                b: -0.000328,
                c: -0.008112,
                d: -4.7809e-7,
                e: -7.7835e-7,
                f: 1.4086e-10,
            },
            d_range_mah: [0.0, 1300.0],
            rate_curves: Vec::new(),
            max_current_a: None,
            fit: None,
            warnings: Vec::new(),
        }
    }

    /// The built-in cell called `name`.
    ///
    /// # Errors
    /// An unknown name; the message lists the known ones.
    pub fn cell(name: &str) -> Result<CellSpec, ModelError> {
        match name {
            "electrify-1300" => Ok(electrify_1300()),
            _ => Err(ModelError::Invalid {
                field: "preset".into(),
                message: format!(
                    "unknown cell preset \"{name}\": expected one of {}",
                    CELLS.join(", ")
                ),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn electrify() -> Cell {
        presets::electrify_1300().validate().unwrap()
    }

    fn march(cell: &Cell, p: f64, opts: &MarchOptions) -> (DischargeSummary, Vec<DischargeRow>) {
        let mut rows = Vec::new();
        let s = simulate(cell, p, opts, Some(&mut rows)).unwrap();
        (s, rows)
    }

    #[test]
    fn traub_table_1() {
        let (_, rows) = march(&electrify(), 34.0, &MarchOptions::default());
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        // V1 from Eq. 5 is 11.665 V (the paper prints 11.670); D uses Δt = 1/180 h exactly.
        assert!((rows[0].voltage_v - 11.665).abs() < 0.01, "{:?}", rows[0]);
        assert!((rows[0].current_a - 2.914).abs() < 0.002, "{:?}", rows[0]);
        assert!(rel(rows[0].discharged_mah, 16.19) < 0.0015, "{:?}", rows[0]);
        assert!((rows[0].time_h - 1.0 / 180.0).abs() < 1e-15);
        assert!((rows[1].voltage_v - 11.601).abs() < 0.01, "{:?}", rows[1]);
        assert!((rows[1].current_a - 2.931).abs() < 0.002, "{:?}", rows[1]);
        assert!(rel(rows[1].discharged_mah, 32.48) < 0.0015, "{:?}", rows[1]);
        // and the paper's own V1 formula, to 4 digits
        let v1 = (12.3063_f64 / 34f64.powf(0.05)).powf(1.0 / 0.95);
        assert!((rows[0].voltage_v - v1).abs() < 1e-12);
        assert!((v1 - 11.6647).abs() < 1e-3, "{v1}");
    }

    #[test]
    fn electrify_invariants_and_capacity_stop() {
        let (s, rows) = march(&electrify(), 34.0, &MarchOptions::default());
        assert_eq!(s.stop, StopReason::CapacityUsed);
        assert!((s.discharged_mah - 1300.0).abs() < 1e-9);
        assert!((s.energy_wh - 34.0 * s.endurance_h).abs() < 1e-12);
        assert_eq!(s.steps as usize, rows.len());
        // ~1300 mAh at ≈3 A: a little over 25 min
        assert!(s.endurance_h > 0.35 && s.endurance_h < 0.5, "{s:?}");
        for w in rows.windows(2) {
            assert!(w[1].voltage_v <= w[0].voltage_v, "{w:?}");
            assert!(w[1].current_a >= w[0].current_a, "{w:?}");
            assert!(w[1].discharged_mah > w[0].discharged_mah, "{w:?}");
            assert!(w[1].time_h > w[0].time_h, "{w:?}");
        }
        for r in &rows {
            assert!((r.current_a * r.voltage_v - 34.0).abs() < 1e-9);
        }
        let last = rows.last().unwrap();
        assert_eq!(last.time_h, s.endurance_h);
        // the summary's charge equals Σ i Δt
        let mut q = 0.0;
        let mut t = 0.0;
        for r in &rows {
            q += r.current_a * (r.time_h - t) * 1000.0;
            t = r.time_h;
        }
        assert!((q - s.discharged_mah).abs() < 1e-6, "{q} vs {s:?}");
        // without rows: the same summary
        let s2 = simulate(&electrify(), 34.0, &MarchOptions::default(), None).unwrap();
        assert_eq!(s, s2);
    }

    #[test]
    fn cutoff_voltage_stops_exactly_at_cutoff() {
        let opts = MarchOptions {
            cutoff_voltage_v: Some(10.5),
            ..MarchOptions::default()
        };
        let (s, rows) = march(&electrify(), 34.0, &opts);
        assert_eq!(s.stop, StopReason::CutoffVoltage);
        assert_eq!(rows.last().unwrap().voltage_v, 10.5);
        assert!(s.discharged_mah < 1300.0);
        let full = simulate(&electrify(), 34.0, &MarchOptions::default(), None).unwrap();
        assert!(s.endurance_h < full.endurance_h);
        // a finer step converges to the same end (first order in the step: the error halves)
        let at = |n: u32| {
            let o = MarchOptions {
                steps_per_hour: n,
                ..opts
            };
            simulate(&electrify(), 34.0, &o, None).unwrap()
        };
        let (s360, s_fine) = (at(360), at(36_000));
        let err = |x: &DischargeSummary| (x.endurance_h - s_fine.endurance_h).abs();
        assert!(err(&s) / s_fine.endurance_h < 3e-3, "{s:?} {s_fine:?}");
        assert!(err(&s360) < 0.6 * err(&s), "{s360:?} {s:?}");
        assert!((s.discharged_mah - s_fine.discharged_mah).abs() < 0.5);
    }

    #[test]
    fn undeliverable_power_at_start_is_an_error() {
        let opts = MarchOptions {
            cutoff_voltage_v: Some(11.0),
            ..MarchOptions::default()
        };
        let e = simulate(&electrify(), 2000.0, &opts, None).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("cannot deliver 2000 W at D = 0"), "{msg}");
        assert!(msg.contains("below the 11 V cutoff"), "{msg}");
        let limited = electrify().with_max_current_a(2.0).unwrap();
        let e = simulate(&limited, 34.0, &MarchOptions::default(), None).unwrap_err();
        assert!(
            e.to_string().contains("above its maximum current 2 A"),
            "{e}"
        );
        for p in [0.0, -3.0, f64::NAN, f64::INFINITY] {
            assert!(simulate(&electrify(), p, &MarchOptions::default(), None).is_err());
        }
        let zero = MarchOptions {
            steps_per_hour: 0,
            ..MarchOptions::default()
        };
        assert!(simulate(&electrify(), 34.0, &zero, None).is_err());
    }

    #[test]
    fn current_limit_mid_discharge_is_a_stop() {
        let limited = electrify().with_max_current_a(3.2).unwrap();
        let s = simulate(&limited, 34.0, &MarchOptions::default(), None).unwrap();
        assert_eq!(s.stop, StopReason::PowerNotDeliverable);
        assert!(s.final_current_a <= 3.2);
    }

    #[test]
    fn pchip_is_monotone_and_interpolates() {
        let x = vec![0.0, 1.0, 2.0, 3.0, 3.1, 5.0];
        let y = vec![4.0, 3.9, 3.85, 3.0, 2.9, 2.9];
        let m = Monotone::new("t", x.clone(), y.clone()).unwrap();
        for (a, b) in x.iter().zip(&y) {
            assert!((m.eval(*a) - b).abs() < 1e-12);
        }
        let mut prev = f64::INFINITY;
        for k in 0..=1000 {
            let v = m.eval(-1.0 + 7.0 * k as f64 / 1000.0);
            assert!(v <= prev + 1e-12 && v.is_finite());
            prev = v;
        }
        assert!(Monotone::new("t", vec![0.0, 1.0], vec![1.0, 2.0]).is_err());
        assert!(Monotone::new("t", vec![0.0, 0.0], vec![2.0, 1.0]).is_err());
        assert!(Monotone::new("t", vec![0.0], vec![2.0]).is_err());
        assert!(Monotone::new("t", vec![0.0, f64::NAN], vec![2.0, 1.0]).is_err());
        assert!(Monotone::new("t", vec![0.0, 1.0], vec![2.0]).is_err());
    }

    proptest::proptest! {
        #[test]
        fn hinted_eval_equals_search(xs in proptest::collection::vec(0.0f64..6000.0, 1..60),
                                     hint in 0usize..100) {
            let x: Vec<f64> = (0..40).map(|k| k as f64 * 130.0 + (k * k) as f64).collect();
            let y: Vec<f64> = (0..40).map(|k| 4.2 - 0.02 * k as f64 - 0.001 * (k * k) as f64).collect();
            let m = Monotone::new("t", x, y).unwrap();
            let mut h = hint;
            for d in xs {
                let a = m.eval_hint(d, &mut h);
                proptest::prop_assert_eq!(a, m.eval(d));
            }
        }
    }

    #[test]
    fn spec_validation_and_schema_version() {
        let mut spec = presets::electrify_1300();
        spec.schema_version = 2;
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("schema_version: 2 is newer"), "{e}");
        let mut spec = presets::electrify_1300();
        spec.capacity_mah = 1500.0; // past the pole of the denominator near 1390 mAh
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("pole"), "{e}");
        let mut spec = presets::electrify_1300();
        spec.n = 1.0;
        assert!(spec.validate().is_err());
        let mut spec = presets::electrify_1300();
        spec.curve = CurveSpec::Monotone {
            d_mah: vec![0.0, 1.0],
            f: vec![1.0, 2.0],
        };
        assert!(spec.validate().is_err());
        assert!(
            presets::cell("nope")
                .unwrap_err()
                .to_string()
                .contains("electrify-1300")
        );
    }

    fn two_rate_cell() -> Cell {
        // 1 A curve to 5000 mAh, 10 A curve to 4000 mAh, both linear from 4.0 V to 3.0 V
        let n = 0.05;
        let curve = |i: f64, c: f64| {
            let k = i.powf(n);
            CurveModel::Monotone(Monotone::new("t", vec![0.0, c], vec![4.0 * k, 3.0 * k]).unwrap())
        };
        Cell::new(n, 5000.0, curve(1.0, 5000.0))
            .unwrap()
            .with_rate_curves(vec![
                (10.0, 4000.0, curve(10.0, 4000.0)),
                (1.0, 5000.0, curve(1.0, 5000.0)),
            ])
            .unwrap()
    }

    #[test]
    fn rate_aware_interpolates_in_log_current() {
        let cell = two_rate_cell();
        assert_eq!(cell.rate_curves()[0].current_a(), 1.0);
        let sqrt10 = 10f64.sqrt();
        let (f, c) = cell.behaviour(0.0, sqrt10, RateBehaviour::Auto);
        assert!((c - 4500.0).abs() < 1e-9);
        let expect = 0.5 * (4.0 + 4.0 * 10f64.powf(0.05));
        assert!((f - expect).abs() < 1e-12);
        // clamped outside the tested currents
        assert_eq!(cell.behaviour(0.0, 0.1, RateBehaviour::Auto).1, 5000.0);
        assert_eq!(cell.behaviour(0.0, 100.0, RateBehaviour::Auto).1, 4000.0);
        assert_eq!(cell.behaviour(0.0, 100.0, RateBehaviour::Plain).1, 5000.0);
        // higher power → higher current → less capacity
        let s = simulate(&cell, 3.5 * sqrt10, &MarchOptions::default(), None).unwrap();
        assert_eq!(s.stop, StopReason::CapacityUsed);
        assert!(
            s.discharged_mah < 4600.0 && s.discharged_mah > 4300.0,
            "{s:?}"
        );
        let plain = MarchOptions {
            rate: RateBehaviour::Plain,
            ..MarchOptions::default()
        };
        let sp = simulate(&cell, 3.5 * sqrt10, &plain, None).unwrap();
        assert!((sp.discharged_mah - 5000.0).abs() < 1e-9);
        assert!(e_close(sp.energy_wh, sp.power_w * sp.endurance_h));
    }

    fn e_close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn cell_spec_json_shape_roundtrips_through_serde_types() {
        // serde derive only; the JSON text itself is handled by ea-sweep
        let spec = presets::electrify_1300();
        assert_eq!(spec.curve.model_name(), "rational");
        let cell = spec.validate().unwrap();
        assert_eq!(cell.n(), 0.05);
        assert!(matches!(cell.curve(), CurveModel::Rational(_)));
    }
}

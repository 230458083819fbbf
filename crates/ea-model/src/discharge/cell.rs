//! A validated cell and its rate-aware behaviour `(F(D, i), C(i))`.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;

use super::curve::CurveModel;
use super::{CAPACITY_RANGE_MAH, CURRENT_RANGE_A, F0_RANGE, N_RANGE};
use crate::error::{Expected, out_of_range};

/// `value` when finite and inside `[lo, hi]`, else an out-of-range error stating the range.
pub(crate) fn in_range(
    field: &str,
    value: f64,
    unit: &'static str,
    [lo, hi]: [f64; 2],
) -> Result<f64, ModelError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        let u = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(out_of_range(
            field,
            value,
            unit,
            Expected::Other(format!(
                "a finite number in [{}, {}]{u}",
                crate::error::number(lo),
                crate::error::number(hi)
            )),
        ))
    }
}

/// `F(0)` of `curve` inside [`F0_RANGE`].
fn check_f0(field: &str, curve: &CurveModel) -> Result<(), ModelError> {
    let f0 = curve.eval(0.0);
    let [lo, hi] = F0_RANGE;
    if f0.is_finite() && f0 >= lo && f0 <= hi {
        Ok(())
    } else {
        Err(ModelError::Invalid {
            field: field.to_string(),
            message: format!(
                "F(0) = {} V·Aⁿ is outside the accepted [{lo}, {hi}] V·Aⁿ (the open-circuit end of one cell or a small series module)",
                crate::error::number(f0)
            ),
        })
    }
}

/// Search hints of a march: the bracket of the rate curves and the interval of each curve used.
#[derive(Debug, Clone, Copy)]
pub(super) struct Hints {
    bracket: usize,
    plain: usize,
    lo: usize,
    hi: usize,
}

impl Hints {
    pub(super) const NEW: Hints = Hints {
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
    pub(super) n: f64,
    capacity_mah: f64,
    pub(super) curve: CurveModel,
    rate_curves: Vec<RateCurve>,
    pub(super) max_current_a: Option<f64>,
}

impl Cell {
    /// A cell following Traub's single collapsed curve.
    ///
    /// # Errors
    /// `n` outside [`N_RANGE`], a capacity outside [`CAPACITY_RANGE_MAH`], a rational curve
    /// that is not sound on `[0, C]` ([`super::Rational::problem_on`]), `F(0)` outside
    /// [`F0_RANGE`].
    pub fn new(n: f64, capacity_mah: f64, curve: CurveModel) -> Result<Self, ModelError> {
        let n = in_range("n", n, "", N_RANGE)?;
        let capacity_mah = in_range("capacity_mah", capacity_mah, "mAh", CAPACITY_RANGE_MAH)?;
        if let CurveModel::Rational(r) = &curve {
            r.validate("curve", capacity_mah)?;
        }
        check_f0("curve", &curve)?;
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
    /// A current outside [`CURRENT_RANGE_A`] or capacity outside [`CAPACITY_RANGE_MAH`], two
    /// curves at the same current, a rational curve that is not sound on `[0, C_k]`, `F_k(0)`
    /// outside [`F0_RANGE`].
    pub fn with_rate_curves(
        mut self,
        curves: Vec<(f64, f64, CurveModel)>,
    ) -> Result<Self, ModelError> {
        let mut out = Vec::with_capacity(curves.len());
        for (k, (i, c, curve)) in curves.into_iter().enumerate() {
            let field = format!("rate_curves[{k}]");
            let i = in_range(&format!("{field}.current_a"), i, "A", CURRENT_RANGE_A)?;
            let c = in_range(
                &format!("{field}.capacity_mah"),
                c,
                "mAh",
                CAPACITY_RANGE_MAH,
            )?;
            if let CurveModel::Rational(r) = &curve {
                r.validate(&format!("{field}.curve"), c)?;
            }
            check_f0(&format!("{field}.curve"), &curve)?;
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
    /// A current outside [`CURRENT_RANGE_A`].
    pub fn with_max_current_a(mut self, max_current_a: f64) -> Result<Self, ModelError> {
        self.max_current_a = Some(in_range(
            "max_current_a",
            max_current_a,
            "A",
            CURRENT_RANGE_A,
        )?);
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
    pub(super) fn is_rate_aware(&self, rate: RateBehaviour) -> bool {
        rate == RateBehaviour::Auto && !self.rate_curves.is_empty()
    }

    #[inline]
    pub(super) fn behaviour_hinted(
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

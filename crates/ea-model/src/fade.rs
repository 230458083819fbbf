//! Li-ion capacity-fade laws (Paek, Kim & Raj, Section 3, Eq. 11–18, Table 3).
//!
//! Closed forms at unit stress (Eq. 11–13), with `SOH(n) = Q(n)/Q0`:
//!
//! ```text
//! linear     Q1(n) = Q0 (1 − α1 n)
//! sqrt       Q2(n) = Q0 (1 − α2 √n)
//! sqrt-exp   Q3(n) = Q0 (1 − α3 √n − α4 e^{n/β})
//! ```
//!
//! The lifetime engine uses the recursive form (Eq. 15–18) with `Δn = 1`, the first cycle being
//! `n = 1`: `Q(n+1) = Q(n) − s_n ΔQ(n)` with per-cycle decrements (as fractions of Q0)
//!
//! ```text
//! linear     ΔQ1(n)/Q0 = α1
//! sqrt       ΔQ2(n)/Q0 = α2 / (2√n)
//! sqrt-exp   ΔQ3(n)/Q0 = α3 / (2√n) + (α4/β) e^{n/β}
//! ```
//!
//! The stress `s_n` scales every α of that cycle. In the paper it is the C-rate factor `I/I_1C`
//! (Eq. 14) and, for the UAM mission, that factor times `DOD_now/DOD_ref`. Here it is an input of
//! each step, so a mission may change it flight by flight.
//!
//! The cursors compute the unit decrements 16 cycles at a time in a loop the compiler vectorises,
//! and advance the exponential term by multiplication (`e^{(n+k)/β} = e^{n/β}·e^{k/β}`), so a cycle
//! step calls no transcendental function; the relative drift after 2·10⁴ cycles is below 10⁻¹⁰.

use crate::error::{ModelError, non_negative, positive};
use crate::input::tables::{FadeSpec, LawKind, MAX_NAME_CHARS};

/// A fade law: a closed form at unit stress and an incremental per-cycle decrement.
pub trait FadeLaw {
    /// Incremental evaluator of the decrements, one call per cycle.
    type Cursor: FadeCursor;

    /// A cursor positioned before cycle `n = 1`.
    fn cursor(&self) -> Self::Cursor;

    /// Decrement `ΔQ(n)/Q0` of cycle `n ≥ 1` at unit stress (Eq. 16–18), evaluated directly.
    fn decrement(&self, n: u64) -> f64;

    /// Closed-form `SOH(n) = Q(n)/Q0` at unit stress (Eq. 11–13).
    fn soh(&self, n: f64) -> f64;

    /// Whether every decrement is zero whatever the stress: the capacity never changes, so a
    /// life can be computed without flying it cycle by cycle (audit finding F13).
    fn never_fades(&self) -> bool {
        false
    }
}

/// Advances a fade law one cycle at a time.
pub trait FadeCursor {
    /// The next cycle's decrement `ΔQ(n)/Q0` at unit stress, advancing the cursor one cycle.
    /// Lives of one law flown side by side share it ([`crate::lifetime::simulate_nominal_legs`]): it depends on `n` only.
    fn unit(&mut self) -> f64;

    /// The decrement of a cycle whose unit decrement is `unit`, flown at `stress ≥ 0`: the one
    /// rule by which stress scales fade. Never negative: fade never reverses.
    fn scaled(unit: f64, stress: f64) -> f64;

    /// Capacity lost in the next cycle as a fraction of `Q0`, with its α scaled by `stress ≥ 0`:
    /// `scaled(unit(), stress)`. Never negative: fade never reverses.
    #[inline(always)]
    fn advance(&mut self, stress: f64) -> f64 {
        let unit = self.unit();
        Self::scaled(unit, stress)
    }
    /// Number of cycles advanced so far.
    fn cycles(&self) -> u64;
}

/// A cursor whose every unit decrement is `factor` times `inner`'s: the same law with every α
/// multiplied by `factor` (a fleet's pack-to-pack variation), sharing the unit decrements of the
/// nominal law. `scaled` is the inner law's rule, so `Factored { inner, factor: 1.0 }` hands out
/// exactly `inner`'s decrements.
#[derive(Debug, Clone)]
pub struct Factored<C> {
    /// The nominal law's cursor.
    pub inner: C,
    /// Multiplier of every unit decrement, `≥ 0`.
    pub factor: f64,
}

impl<C: FadeCursor> FadeCursor for Factored<C> {
    #[inline(always)]
    fn unit(&mut self) -> f64 {
        self.factor * self.inner.unit()
    }
    #[inline(always)]
    fn scaled(unit: f64, stress: f64) -> f64 {
        C::scaled(unit, stress)
    }
    fn cycles(&self) -> u64 {
        self.inner.cycles()
    }
}

/// Linear fade, Eq. 11 / 16.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    /// `α1`, fraction of Q0 lost per cycle at 1C.
    pub alpha: f64,
}

/// Square-root fade (SEI growth), Eq. 12 / 17.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sqrt {
    /// `α2`, coefficient of `√n`.
    pub alpha: f64,
}

/// Square root plus exponential knee (lithium plating), Eq. 13 / 18.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqrtExp {
    /// `α3`, coefficient of `√n`.
    pub alpha: f64,
    /// `α4`, coefficient of the exponential term.
    pub alpha_exp: f64,
    /// `β`, cycles per e-fold of the exponential term.
    pub beta: f64,
}

/// Cursor of [`Linear`].
#[derive(Debug, Clone)]
pub struct LinearCursor {
    alpha: f64,
    n: u64,
}

impl FadeCursor for LinearCursor {
    #[inline(always)]
    fn unit(&mut self) -> f64 {
        self.n += 1;
        self.alpha
    }
    #[inline(always)]
    fn scaled(unit: f64, stress: f64) -> f64 {
        unit * stress
    }
    fn cycles(&self) -> u64 {
        self.n
    }
}

impl FadeLaw for Linear {
    type Cursor = LinearCursor;
    fn cursor(&self) -> LinearCursor {
        LinearCursor {
            alpha: self.alpha,
            n: 0,
        }
    }
    fn decrement(&self, _n: u64) -> f64 {
        self.alpha
    }
    fn never_fades(&self) -> bool {
        self.alpha == 0.0
    }
    fn soh(&self, n: f64) -> f64 {
        1.0 - self.alpha * n
    }
}

/// Unit decrements are computed this many cycles at a time, in a loop the compiler vectorises
/// (the square roots and divisions of a block are independent of each other and of the capacity),
/// and then handed out one per cycle.
const BLOCK: usize = 16;

impl FadeLaw for Sqrt {
    /// The √n + exponential cursor without its exponential term (it adds exactly 0).
    type Cursor = SqrtExpCursor;
    fn cursor(&self) -> SqrtExpCursor {
        SqrtExp {
            alpha: self.alpha,
            alpha_exp: 0.0,
            beta: 1.0,
        }
        .cursor()
    }
    fn decrement(&self, n: u64) -> f64 {
        self.alpha / (2.0 * (n as f64).sqrt())
    }
    fn never_fades(&self) -> bool {
        self.alpha == 0.0
    }
    fn soh(&self, n: f64) -> f64 {
        1.0 - self.alpha * n.sqrt()
    }
}

/// Cursor of [`SqrtExp`] (and of [`Sqrt`], with no exponential term).
#[derive(Debug, Clone)]
pub struct SqrtExpCursor {
    half_alpha: f64,
    exp_coef: f64,
    /// `e^{n/β}` for the `n` of `block[0]` of the next block.
    exp_base: f64,
    /// `e^{k/β}`, k = 0 … BLOCK−1.
    exp_pow: [f64; BLOCK],
    /// `e^{BLOCK/β}`.
    exp_step: f64,
    block_n: u64,
    block: [f64; BLOCK],
    pos: usize,
}

impl SqrtExpCursor {
    #[inline(never)]
    fn refill(&mut self) {
        let n0 = self.block_n as f64;
        let e = self.exp_coef * self.exp_base;
        for (k, d) in self.block.iter_mut().enumerate() {
            *d = self.half_alpha / (n0 + k as f64).sqrt() + e * self.exp_pow[k];
        }
        self.exp_base *= self.exp_step;
        self.block_n += BLOCK as u64;
        self.pos = 0;
    }
}

impl FadeCursor for SqrtExpCursor {
    // Cycles advanced: the block's first cycle, less the cycles of the block not yet handed
    // out (no separate counter in the hot path).
    #[inline(always)]
    fn unit(&mut self) -> f64 {
        if self.pos == BLOCK {
            self.refill();
        }
        let unit = self.block[self.pos];
        self.pos += 1;
        unit
    }
    #[inline(always)]
    fn scaled(unit: f64, stress: f64) -> f64 {
        // stress = 0 with an overflowed exponential would give 0·∞ = NaN: no stress, no fade.
        if stress > 0.0 { unit * stress } else { 0.0 }
    }
    fn cycles(&self) -> u64 {
        self.block_n - 1 - (BLOCK - self.pos) as u64
    }
}

impl FadeLaw for SqrtExp {
    type Cursor = SqrtExpCursor;
    fn cursor(&self) -> SqrtExpCursor {
        // Without an exponential term keep its factors at 1 so they never overflow (0·∞ = NaN).
        let (coef, ratio) = if self.alpha_exp == 0.0 {
            (0.0, 1.0)
        } else {
            (self.alpha_exp / self.beta, (1.0 / self.beta).exp())
        };
        let mut exp_pow = [1.0; BLOCK];
        for k in 1..BLOCK {
            exp_pow[k] = exp_pow[k - 1] * ratio;
        }
        SqrtExpCursor {
            half_alpha: 0.5 * self.alpha,
            exp_coef: coef,
            exp_base: ratio,
            exp_pow,
            exp_step: exp_pow[BLOCK - 1] * ratio,
            block_n: 1,
            block: [0.0; BLOCK],
            pos: BLOCK,
        }
    }
    fn never_fades(&self) -> bool {
        self.alpha == 0.0 && self.alpha_exp == 0.0
    }
    fn decrement(&self, n: u64) -> f64 {
        let n = n as f64;
        self.alpha / (2.0 * n.sqrt()) + self.alpha_exp / self.beta * (n / self.beta).exp()
    }
    fn soh(&self, n: f64) -> f64 {
        1.0 - self.alpha * n.sqrt() - self.alpha_exp * (n / self.beta).exp()
    }
}

/// Any of the three laws, validated. Dispatch happens once per lifetime
/// ([`crate::lifetime::simulate`] is generic over [`FadeLaw`]), not once per cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fade {
    /// Eq. 11.
    Linear(Linear),
    /// Eq. 12.
    Sqrt(Sqrt),
    /// Eq. 13.
    SqrtExp(SqrtExp),
}

impl Fade {
    /// Validated linear law.
    ///
    /// # Errors
    /// `alpha` not finite or negative.
    pub fn linear(alpha: f64) -> Result<Self, ModelError> {
        Ok(Fade::Linear(Linear {
            alpha: non_negative("fade.alpha", alpha, "1/cycle")?,
        }))
    }

    /// Validated square-root law.
    ///
    /// # Errors
    /// `alpha` not finite or negative.
    pub fn sqrt(alpha: f64) -> Result<Self, ModelError> {
        Ok(Fade::Sqrt(Sqrt {
            alpha: non_negative("fade.alpha", alpha, "1/√cycle")?,
        }))
    }

    /// Validated square-root + exponential law.
    ///
    /// # Errors
    /// A negative or non-finite coefficient, or `beta ≤ 0`.
    pub fn sqrt_exp(alpha: f64, alpha_exp: f64, beta: f64) -> Result<Self, ModelError> {
        Ok(Fade::SqrtExp(SqrtExp {
            alpha: non_negative("fade.alpha", alpha, "1/√cycle")?,
            alpha_exp: non_negative("fade.alpha_exp", alpha_exp, "")?,
            beta: positive("fade.beta", beta, "cycles")?,
        }))
    }

    /// Law name as used in scenario files: `linear`, `sqrt`, `sqrt-exp`.
    pub fn law_name(&self) -> &'static str {
        match self {
            Fade::Linear(_) => "linear",
            Fade::Sqrt(_) => "sqrt",
            Fade::SqrtExp(_) => "sqrt-exp",
        }
    }

    /// Closed-form SOH at unit stress.
    pub fn soh(&self, n: f64) -> f64 {
        match self {
            Fade::Linear(l) => l.soh(n),
            Fade::Sqrt(l) => l.soh(n),
            Fade::SqrtExp(l) => l.soh(n),
        }
    }

    /// Direct decrement at unit stress.
    pub fn decrement(&self, n: u64) -> f64 {
        match self {
            Fade::Linear(l) => l.decrement(n),
            Fade::Sqrt(l) => l.decrement(n),
            Fade::SqrtExp(l) => l.decrement(n),
        }
    }
}

impl FadeSpec {
    /// A `[[fade]]` table of `law` with coefficient `alpha` and nothing else (no `alpha_exp`,
    /// `beta`, calendar term, resistance law, envelope or charge term).
    pub fn new(name: impl Into<String>, law: LawKind, alpha: f64) -> Self {
        Self {
            name: name.into(),
            label: None,
            chemistry: None,
            law,
            alpha,
            alpha_exp: None,
            beta: None,
            calendar_per_sqrt_day: None,
            resistance: None,
            envelope: None,
            charge: None,
        }
    }

    /// Validates into a [`Fade`] (the fade law of the `[[fade]]` table).
    ///
    /// # Errors
    /// Negative or non-finite coefficients, missing `alpha_exp`/`beta` for `sqrt-exp`, or
    /// `alpha_exp`/`beta` given for a law that has none.
    pub fn validate(&self) -> Result<Fade, ModelError> {
        self.calendar()?;
        let field = |f: &str| format!("fade[{}].{f}", self.name);
        let rename = |e: ModelError| match e {
            ModelError::OutOfRange {
                field: f,
                value,
                unit,
                expected,
            } => ModelError::OutOfRange {
                field: field(f.trim_start_matches("fade.")),
                value,
                unit,
                expected,
            },
            other => other,
        };
        if self.name.trim().is_empty() {
            return Err(ModelError::Invalid {
                field: "fade.name".into(),
                message: "must not be empty".into(),
            });
        }
        if self.name.chars().any(char::is_control) || self.name.chars().count() > MAX_NAME_CHARS {
            return Err(ModelError::Invalid {
                field: "fade.name".into(),
                message: format!(
                    "{:?}: a name must be at most {MAX_NAME_CHARS} characters without control \
                     characters (newlines, tabs)",
                    self.name.chars().take(40).collect::<String>()
                ),
            });
        }
        for (key, v) in [("label", &self.label), ("chemistry", &self.chemistry)] {
            if let Some(v) = v
                && (v.chars().any(char::is_control) || v.chars().count() > 200)
            {
                return Err(ModelError::Invalid {
                    field: field(key),
                    message: "must be at most 200 characters without control characters".into(),
                });
            }
        }
        match self.law {
            LawKind::Linear | LawKind::Sqrt => {
                for (key, v) in [("alpha_exp", self.alpha_exp), ("beta", self.beta)] {
                    if v.is_some() {
                        return Err(ModelError::Invalid {
                            field: field(key),
                            message: format!(
                                "only the sqrt-exp law has {key}; law \"{}\" takes just alpha",
                                self.law.as_str()
                            ),
                        });
                    }
                }
                if self.law == LawKind::Linear {
                    Fade::linear(self.alpha).map_err(rename)
                } else {
                    Fade::sqrt(self.alpha).map_err(rename)
                }
            }
            LawKind::SqrtExp => {
                let missing = |key: &str| ModelError::Invalid {
                    field: field(key),
                    message: "is required by the sqrt-exp law".into(),
                };
                let a4 = self.alpha_exp.ok_or_else(|| missing("alpha_exp"))?;
                let beta = self.beta.ok_or_else(|| missing("beta"))?;
                Fade::sqrt_exp(self.alpha, a4, beta).map_err(rename)
            }
        }
    }

    /// The validated calendar-fade coefficient `a` (fraction of `Q0` per √day; 0 when absent).
    ///
    /// # Errors
    /// A negative or non-finite value.
    pub fn calendar(&self) -> Result<f64, ModelError> {
        match self.calendar_per_sqrt_day {
            None => Ok(0.0),
            Some(a) => crate::error::non_negative(
                &format!("fade[{}].calendar_per_sqrt_day", self.name),
                a,
                "1/√day",
            ),
        }
    }
}

/// Calls a generic function with the concrete law inside a [`Fade`], so hot loops are
/// monomorphised per law: `with_law!(fade, |law| simulate(law, ...))`.
#[macro_export]
macro_rules! with_law {
    ($fade:expr, |$law:ident| $body:expr) => {
        match $fade {
            $crate::fade::Fade::Linear($law) => $body,
            $crate::fade::Fade::Sqrt($law) => $body,
            $crate::fade::Fade::SqrtExp($law) => $body,
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const S3: SqrtExp = SqrtExp {
        alpha: 2.0e-3,
        alpha_exp: 3.1e-5,
        beta: 1000.0,
    };

    #[test]
    fn table3_scenarios_reach_80_percent_near_7000_cycles() {
        // Table 3 was chosen so that all three laws give SOH = 80 % at ≈ 7000 cycles (Fig. 1).
        for f in [
            Fade::linear(2.86e-5).unwrap(),
            Fade::sqrt(2.41e-3).unwrap(),
            Fade::sqrt_exp(2.0e-3, 3.1e-5, 1000.0).unwrap(),
        ] {
            let soh = f.soh(7000.0);
            assert!((soh - 0.8).abs() < 0.003, "{}: {soh}", f.law_name());
        }
    }

    #[test]
    fn cursor_matches_direct_decrements() {
        let mut c = S3.cursor();
        for n in 1..=20_000u64 {
            let inc = c.advance(1.0);
            let direct = S3.decrement(n);
            assert!(
                (inc / direct - 1.0).abs() < 1e-10,
                "n={n}: {inc} vs {direct}"
            );
        }
        assert_eq!(c.cycles(), 20_000);
    }

    #[test]
    fn recursive_sum_tracks_closed_form() {
        // Σ ΔQ(n) approximates Q0 − Q(n) (the recursion is a forward-Euler version of the
        // closed form); the discrepancy stays within the √n discretisation error.
        let mut c = Sqrt { alpha: 2.41e-3 }.cursor();
        let lost: f64 = (0..7000).map(|_| c.advance(1.0)).sum();
        let closed = 1.0 - Sqrt { alpha: 2.41e-3 }.soh(7000.0);
        assert!((lost / closed - 1.0).abs() < 0.01, "{lost} vs {closed}");
    }

    #[test]
    fn no_exponential_term_never_overflows_into_nan() {
        let law = SqrtExp {
            alpha: 1e-6,
            alpha_exp: 0.0,
            beta: 10.0,
        };
        let mut c = law.cursor();
        for _ in 0..100_000 {
            let d = c.advance(1.0);
            assert!(d.is_finite() && d >= 0.0);
        }
    }

    #[test]
    fn sqrt_cursor_matches_direct_decrements() {
        let law = Sqrt { alpha: 2.41e-3 };
        let mut c = law.cursor();
        for n in 1..=1000u64 {
            let s = 0.5 + (n % 7) as f64;
            assert!((c.advance(s) / (law.decrement(n) * s) - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn zero_stress_never_fades_even_after_overflow() {
        let mut c = S3.cursor();
        for _ in 0..1_000_000 {
            assert_eq!(c.advance(0.0), 0.0);
        }
    }

    #[test]
    fn rejects_bad_coefficients() {
        assert!(Fade::linear(-1e-5).is_err());
        assert!(Fade::sqrt(f64::NAN).is_err());
        assert!(Fade::sqrt_exp(2e-3, 3e-5, 0.0).is_err());
        assert!(Fade::sqrt_exp(2e-3, f64::INFINITY, 1000.0).is_err());
    }

    proptest! {
        #[test]
        fn decrements_are_non_negative_and_scale_with_stress(
            n in 1usize..2_000, s in 0.0f64..10.0, a in 0.0f64..1e-2, a4 in 0.0f64..1e-4,
            beta in 100.0f64..5000.0,
        ) {
            // Two cursors of one law, one advanced at unit stress and one at stress s: every
            // decrement of the second is s times the first's (the stress scales every α), and
            // none is negative (fade never reverses).
            let law = SqrtExp { alpha: a, alpha_exp: a4, beta };
            let (mut unit, mut scaled) = (law.cursor(), law.cursor());
            for k in 1..=n {
                let (d1, ds) = (unit.advance(1.0), scaled.advance(s));
                prop_assert!(d1 >= 0.0 && ds >= 0.0);
                prop_assert!((ds - s * d1).abs() <= 1e-12 * (s * d1).max(1e-300), "cycle {k}");
            }
            prop_assert!(law.decrement(n as u64) >= 0.0);
        }
    }
}

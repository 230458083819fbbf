//! Internal-resistance growth with age: the power-fade companion of the capacity laws.
//!
//! A cell of fresh internal resistance `R0` (the cell's `resistance_ohm`) has after `n` flights
//! the resistance `R(n) = R0 · r(n)`, with the relative growth `r(n)` at unit stress
//!
//! ```text
//! linear   r(n) = 1 + α n            Δr(n) = α
//! sqrt     r(n) = 1 + α √n           Δr(n) = α / (2√n)
//! ```
//!
//! The lifetime engine advances it like the capacity (Eq. 15–18 of Paek, Kim & Raj): after
//! flight `n` of stress `s_n`, `r(n+1) = r(n) + s_n Δr(n)`, the same per-flight stress that
//! stretches the capacity law stretching the resistance law. The aged cell's voltage is the fresh
//! curve at the scaled depth minus the extra drop of the grown resistance,
//! `V = F(D/h)/iⁿ − i · R0 · (r(n) − 1)` (see [`crate::mission::Segments`]).

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, non_negative};

/// A resistance-growth law as written in a `[[fade]]` table:
/// `resistance = { law = "linear" | "sqrt", alpha = … }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "lowercase", deny_unknown_fields)]
pub enum ResistanceSpec {
    /// `r(n) = 1 + α n`.
    Linear {
        /// Relative growth per flight at unit stress, 1/flight.
        alpha: f64,
    },
    /// `r(n) = 1 + α √n`.
    Sqrt {
        /// Coefficient of `√n` at unit stress.
        alpha: f64,
    },
}

impl ResistanceSpec {
    /// Validates into a [`ResistanceLaw`]; `field` names the table in errors.
    ///
    /// # Errors
    /// `alpha` negative or not finite.
    pub fn validate(&self, field: &str) -> Result<ResistanceLaw, ModelError> {
        Ok(match *self {
            ResistanceSpec::Linear { alpha } => ResistanceLaw::Linear {
                alpha: non_negative(&format!("{field}.alpha"), alpha, "1/flight")?,
            },
            ResistanceSpec::Sqrt { alpha } => ResistanceLaw::Sqrt {
                alpha: non_negative(&format!("{field}.alpha"), alpha, "1/√flight")?,
            },
        })
    }
}

/// A validated resistance-growth law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResistanceLaw {
    /// `r(n) = 1 + α n`.
    Linear {
        /// α, 1/flight.
        alpha: f64,
    },
    /// `r(n) = 1 + α √n`.
    Sqrt {
        /// α, 1/√flight.
        alpha: f64,
    },
}

impl ResistanceLaw {
    /// Growth `Δr(n)` of flight `n ≥ 1` at unit stress.
    #[inline]
    pub fn increment(&self, n: u64) -> f64 {
        match *self {
            ResistanceLaw::Linear { alpha } => alpha,
            ResistanceLaw::Sqrt { alpha } => alpha / (2.0 * (n.max(1) as f64).sqrt()),
        }
    }

    /// Closed-form `r(n)` at unit stress.
    pub fn factor(&self, n: f64) -> f64 {
        match *self {
            ResistanceLaw::Linear { alpha } => 1.0 + alpha * n,
            ResistanceLaw::Sqrt { alpha } => 1.0 + alpha * n.max(0.0).sqrt(),
        }
    }

    /// Whether the resistance never grows.
    pub fn never_grows(&self) -> bool {
        match *self {
            ResistanceLaw::Linear { alpha } | ResistanceLaw::Sqrt { alpha } => alpha == 0.0,
        }
    }

    /// `linear` or `sqrt`.
    pub fn law_name(&self) -> &'static str {
        match self {
            ResistanceLaw::Linear { .. } => "linear",
            ResistanceLaw::Sqrt { .. } => "sqrt",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn increments_sum_to_the_closed_form() {
        let law = ResistanceLaw::Sqrt { alpha: 0.01 };
        let sum: f64 = (1..=1000).map(|n| law.increment(n)).sum();
        // Σ α/(2√n) ≈ α(√N + ζ(1/2)/… ): within 2 % of α√N at N = 1000.
        assert!(((1.0 + sum) / law.factor(1000.0) - 1.0).abs() < 0.02);
        let lin = ResistanceLaw::Linear { alpha: 1e-4 };
        let s: f64 = (1..=500).map(|n| lin.increment(n)).sum();
        assert!((1.0 + s - lin.factor(500.0)).abs() < 1e-12);
    }

    #[test]
    fn negative_alpha_is_refused_with_its_field() {
        let e = ResistanceSpec::Linear { alpha: -1.0 }
            .validate("fade[a].resistance")
            .unwrap_err();
        assert!(e.to_string().contains("fade[a].resistance.alpha"), "{e}");
        assert!(
            ResistanceSpec::Sqrt { alpha: f64::NAN }
                .validate("r")
                .is_err()
        );
    }
}

//! Internal-resistance growth with age: the power-fade companion of the capacity laws.
//!
//! A cell of fresh internal resistance `R0` (the cell's `resistance_ohm`) has after `n` flights
//! the resistance `R(n) = R0 · r(n)`, with the relative growth `r(n)` at unit stress
//!
//! ```text
//! linear   r(n) = 1 + α n            Δr(n) = α
//! sqrt     r(n) = 1 + α √n           Δr(n) = α / (2√n)
//! power    r(n) = 1 + α n^z          Δr(n) = α (n^z − (n−1)^z)
//! ```
//!
//! The power law (`z > 1`) is the convex growth that measured cells show late in life (the CMU
//! eVTOL cell VAH01's 30 s DC resistance grows by 5 % over its first 400 missions and by 25 %
//! over the next 400); `z = 1` is the linear law and `z = ½` the square-root law's shape. Its
//! increment telescopes, so `Σ Δr = α n^z` exactly at unit stress.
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
    /// `r(n) = 1 + α n^z`.
    Power {
        /// Coefficient of `n^z` at unit stress.
        alpha: f64,
        /// Exponent, in `[0.05, 10]`.
        z: f64,
    },
}

/// Accepted range of the power law's exponent `z`.
pub const POWER_Z_RANGE: (f64, f64) = (0.05, 10.0);

impl ResistanceSpec {
    /// Validates into a [`ResistanceLaw`]; `field` names the table in errors.
    ///
    /// # Errors
    /// `alpha` negative or not finite.
    pub fn validate(&self, field: &str) -> Result<ResistanceLaw, ModelError> {
        Ok(ResistanceLaw(match *self {
            ResistanceSpec::Linear { alpha } => ResistanceSpec::Linear {
                alpha: non_negative(&format!("{field}.alpha"), alpha, "1/flight")?,
            },
            ResistanceSpec::Sqrt { alpha } => ResistanceSpec::Sqrt {
                alpha: non_negative(&format!("{field}.alpha"), alpha, "1/√flight")?,
            },
            ResistanceSpec::Power { alpha, z } => ResistanceSpec::Power {
                alpha: non_negative(&format!("{field}.alpha"), alpha, "1/flight^z")?,
                z: crate::error::in_range(
                    &format!("{field}.z"),
                    z,
                    "",
                    POWER_Z_RANGE.0,
                    POWER_Z_RANGE.1,
                )?,
            },
        }))
    }
}

/// A validated resistance-growth law: a [`ResistanceSpec`] whose values passed
/// [`ResistanceSpec::validate`] (one list of laws; this type is the proof of its checks, and
/// the only way to build it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResistanceLaw(ResistanceSpec);

impl ResistanceLaw {
    /// The law as written in a `[[fade]]` table.
    pub fn spec(&self) -> ResistanceSpec {
        self.0
    }

    /// Growth `Δr(n)` of flight `n ≥ 1` at unit stress.
    #[inline]
    pub fn increment(&self, n: u64) -> f64 {
        match self.0 {
            ResistanceSpec::Linear { alpha } => alpha,
            ResistanceSpec::Sqrt { alpha } => alpha / (2.0 * (n.max(1) as f64).sqrt()),
            ResistanceSpec::Power { alpha, z } => {
                let n = n.max(1) as f64;
                alpha * (n.powf(z) - (n - 1.0).powf(z))
            }
        }
    }

    /// Closed-form `r(n)` at unit stress.
    pub fn factor(&self, n: f64) -> f64 {
        match self.0 {
            ResistanceSpec::Linear { alpha } => 1.0 + alpha * n,
            ResistanceSpec::Sqrt { alpha } => 1.0 + alpha * n.max(0.0).sqrt(),
            ResistanceSpec::Power { alpha, z } => 1.0 + alpha * n.max(0.0).powf(z),
        }
    }

    /// The law's `α` (its unit the law's: 1/flight, 1/√flight or 1/flight^z).
    pub fn alpha(&self) -> f64 {
        match self.0 {
            ResistanceSpec::Linear { alpha }
            | ResistanceSpec::Sqrt { alpha }
            | ResistanceSpec::Power { alpha, .. } => alpha,
        }
    }

    /// The same law with its `α` multiplied by `factor ≥ 0` (a stress factor; see
    /// [`crate::fade::Fade::with_stress_factor`]).
    pub fn with_stress_factor(self, factor: f64) -> Self {
        if factor == 1.0 {
            return self;
        }
        ResistanceLaw(match self.0 {
            ResistanceSpec::Linear { alpha } => ResistanceSpec::Linear {
                alpha: alpha * factor,
            },
            ResistanceSpec::Sqrt { alpha } => ResistanceSpec::Sqrt {
                alpha: alpha * factor,
            },
            ResistanceSpec::Power { alpha, z } => ResistanceSpec::Power {
                alpha: alpha * factor,
                z,
            },
        })
    }

    /// Whether the resistance never grows.
    pub fn never_grows(&self) -> bool {
        self.alpha() == 0.0
    }

    /// `linear`, `sqrt` or `power`.
    pub fn law_name(&self) -> &'static str {
        match self.0 {
            ResistanceSpec::Linear { .. } => "linear",
            ResistanceSpec::Sqrt { .. } => "sqrt",
            ResistanceSpec::Power { .. } => "power",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn increments_sum_to_the_closed_form() {
        let law = ResistanceSpec::Sqrt { alpha: 0.01 }
            .validate("test")
            .unwrap();
        let sum: f64 = (1..=1000).map(|n| law.increment(n)).sum();
        // Σ α/(2√n) ≈ α(√N + ζ(1/2)/… ): within 2 % of α√N at N = 1000.
        assert!(((1.0 + sum) / law.factor(1000.0) - 1.0).abs() < 0.02);
        let lin = ResistanceSpec::Linear { alpha: 1e-4 }
            .validate("test")
            .unwrap();
        let s: f64 = (1..=500).map(|n| lin.increment(n)).sum();
        assert!((1.0 + s - lin.factor(500.0)).abs() < 1e-12);
    }

    #[test]
    fn power_increments_telescope_to_the_closed_form_and_never_reverse() {
        for z in [0.5, 1.0, 2.5] {
            let law = ResistanceSpec::Power { alpha: 1e-7, z }
                .validate("test")
                .unwrap();
            let mut r = 1.0;
            for n in 1..=2000u64 {
                let d = law.increment(n);
                assert!(d >= 0.0, "z {z}, flight {n}: {d}");
                r += d;
            }
            assert!((r / law.factor(2000.0) - 1.0).abs() < 1e-12, "z {z}");
        }
        // z = 1 is the linear law.
        let (p, l) = (
            ResistanceSpec::Power {
                alpha: 3e-4,
                z: 1.0,
            }
            .validate("test")
            .unwrap(),
            ResistanceSpec::Linear { alpha: 3e-4 }
                .validate("test")
                .unwrap(),
        );
        assert!((p.factor(700.0) - l.factor(700.0)).abs() < 1e-12);
    }

    #[test]
    fn a_power_exponent_outside_its_range_is_refused_with_the_range() {
        for z in [0.0, 11.0, f64::NAN] {
            let e = ResistanceSpec::Power { alpha: 1e-6, z }
                .validate("fade[a].resistance")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("fade[a].resistance.z") && e.contains("10"),
                "{e}"
            );
        }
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

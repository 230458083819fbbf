//! Errors of the model layer. Every error carries the field, the offending value, its unit and
//! what would have been accepted, so that the message alone tells the user what to fix.

use std::fmt;

/// What a parameter must satisfy.
#[derive(Debug, Clone, PartialEq)]
pub enum Expected {
    /// A finite value strictly greater than zero.
    Positive,
    /// A finite value greater than or equal to zero.
    NonNegative,
    /// A finite value in the open interval `(lo, hi)`.
    OpenInterval(f64, f64),
    /// A finite value in `(lo, hi]`.
    LeftOpen(f64, f64),
    /// A finite value in the closed range `[lo, hi]`, stated with its unit.
    Range(f64, f64),
    /// Free-form description of the accepted values.
    Other(String),
}

impl Expected {
    /// Whether `value` satisfies this expectation (always false for NaN and infinities; a
    /// free-form expectation admits nothing: it only describes).
    pub fn admits(&self, value: f64) -> bool {
        value.is_finite()
            && match *self {
                Expected::Positive => value > 0.0,
                Expected::NonNegative => value >= 0.0,
                Expected::OpenInterval(lo, hi) => value > lo && value < hi,
                Expected::LeftOpen(lo, hi) => value > lo && value <= hi,
                Expected::Range(lo, hi) => value >= lo && value <= hi,
                Expected::Other(_) => false,
            }
    }
}

/// `value` when `expected` admits it, else the [`ModelError::OutOfRange`] naming it: the one
/// check behind [`positive`], [`non_negative`], [`fraction`] and [`in_range`].
pub fn check(
    field: &str,
    value: f64,
    unit: &'static str,
    expected: Expected,
) -> Result<f64, ModelError> {
    if expected.admits(value) {
        Ok(value)
    } else {
        Err(out_of_range(field, value, unit, expected))
    }
}

impl fmt::Display for Expected {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expected::Positive => write!(f, "a finite number > 0"),
            Expected::NonNegative => write!(f, "a finite number >= 0"),
            Expected::OpenInterval(lo, hi) => {
                write!(
                    f,
                    "a finite number in ({}, {})",
                    fmt_short(*lo),
                    fmt_short(*hi)
                )
            }
            Expected::LeftOpen(lo, hi) => {
                write!(
                    f,
                    "a finite number in ({}, {}]",
                    fmt_short(*lo),
                    fmt_short(*hi)
                )
            }
            Expected::Range(lo, hi) => {
                write!(
                    f,
                    "a finite number from {} to {}",
                    fmt_short(*lo),
                    fmt_short(*hi)
                )
            }
            Expected::Other(s) => f.write_str(s),
        }
    }
}

/// Error raised when parameters or inputs are not physical.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A numeric parameter outside its accepted range.
    #[error("invalid {field} = {}: expected {expected}", fmt_value(*.value, .unit))]
    OutOfRange {
        /// Dotted path of the field, e.g. `battery.capacity_ah`.
        field: String,
        /// The rejected value (in the unit below).
        value: f64,
        /// Unit of the value as written by the user (`""` for dimensionless).
        unit: &'static str,
        /// What would have been accepted.
        expected: Expected,
    },
    /// A structural problem in a specification (missing field, wrong combination…).
    #[error("invalid {field}: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong and what is accepted.
        message: String,
    },
}

fn fmt_value(value: f64, unit: &str) -> String {
    let v = number(value);
    if unit.is_empty() {
        v
    } else {
        format!("{v} {unit}")
    }
}

/// A number for a message, short whatever its size: plain between 1e-4 and 1e15 (`1300`,
/// `0.05`), scientific outside (`1e308`, `1e-300`), never hundreds of digits.
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Checks that `value` is finite and `> 0`.
pub fn positive(field: &str, value: f64, unit: &'static str) -> Result<f64, ModelError> {
    check(field, value, unit, Expected::Positive)
}

/// Checks that `value` is finite and `>= 0`.
pub fn non_negative(field: &str, value: f64, unit: &'static str) -> Result<f64, ModelError> {
    check(field, value, unit, Expected::NonNegative)
}

/// Checks that the dimensionless `value` is a fraction: finite and inside `(0, 1]`.
pub fn fraction(field: &str, value: f64) -> Result<f64, ModelError> {
    check(field, value, "", Expected::LeftOpen(0.0, 1.0))
}

/// Builds an [`ModelError::OutOfRange`].
pub fn out_of_range(field: &str, value: f64, unit: &'static str, expected: Expected) -> ModelError {
    ModelError::OutOfRange {
        field: field.to_string(),
        value,
        unit,
        expected,
    }
}

/// Most characters of a user's text echoed in a message ([`clip`]).
pub const ECHO_CHARS: usize = 60;

/// A user's text for a one-line message: at most [`ECHO_CHARS`] characters (then `…`), so a
/// 100,000-character value never fills a terminal. The one echo rule of every crate.
pub fn clip(s: &str) -> String {
    match s.char_indices().nth(ECHO_CHARS) {
        None => s.to_string(),
        Some((k, _)) => format!("{}…", &s[..k]),
    }
}

/// A number for a message: at most 6 decimals, trailing zeros dropped, and never longer than
/// a short line (huge or tiny values in scientific notation with at most 7 significant digits:
/// `1e308`, `1.234568e-9`).
pub fn fmt_short(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e9).contains(&a) {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" { "0".into() } else { s.into() }
    } else if !x.is_finite() {
        format!("{x}")
    } else {
        let s = format!("{x:.6e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        format!("{mantissa}e{exp}")
    }
}

/// `x` to `digits` significant digits, as [`number`] writes it (`8080.382 → 8080` at 4,
/// `5.060714 → 5.061`): for a computed quantity whose last digits mean nothing.
pub fn fmt_sig(x: f64, digits: usize) -> String {
    // Decimal rounding by the formatter, read back: exact, where scaling by 10^k is not.
    let rounded = format!("{:.*e}", digits.saturating_sub(1), x);
    number(rounded.parse().unwrap_or(x))
}

/// Checks that `value` is finite and inside the closed physical range `[lo, hi]`: the bounds
/// that keep every later product and quotient finite (audit finding F8), stated in the message.
pub fn in_range(
    field: &str,
    value: f64,
    unit: &'static str,
    lo: f64,
    hi: f64,
) -> Result<f64, ModelError> {
    check(field, value, unit, Expected::Range(lo, hi))
}

/// Checks that `value` is finite and positive ([`positive`]), then inside the physical range
/// `[lo, hi]` ([`in_range`]): a value outside `(0, ∞)` is refused with the first message, one
/// that is positive but out of range with the second.
pub fn positive_in_range(
    field: &str,
    value: f64,
    unit: &'static str,
    lo: f64,
    hi: f64,
) -> Result<f64, ModelError> {
    in_range(field, positive(field, value, unit)?, unit, lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn numbers_are_short_whatever_their_size() {
        assert_eq!(fmt_short(1e308), "1e308");
        assert_eq!(fmt_short(-1.5e-300), "-1.5e-300");
        assert_eq!(fmt_short(1234.5678901), "1234.56789");
        assert_eq!(fmt_short(f64::MAX), "1.797693e308");
        assert_eq!(fmt_short(f64::INFINITY), "inf");
        assert_eq!(fmt_sig(8080.382011, 4), "8080");
        assert_eq!(fmt_sig(5.060714, 4), "5.061");
        assert_eq!(fmt_sig(1e308, 4), "1e308");
        assert_eq!(number(1e308), "1e308");
        assert_eq!(
            in_range("x", f64::MAX, "W", 1e-9, 1e9)
                .unwrap_err()
                .to_string(),
            "invalid x = 1.7976931348623157e308 W: expected a finite number from 1e-9 to 1e9"
        );
    }

    proptest! {
        #[test]
        fn every_out_of_range_message_is_one_short_line(
            mantissa in -9.99f64..9.99, exp in -320i32..309, lo in -300i32..300, span in 0i32..10,
        ) {
            // A value and bounds of any size: no run of digits longer than an f64's shortest
            // form (17 significant digits, after at most three zeros below 1e-3), no line
            // longer than 120 characters.
            let v = mantissa * 10f64.powi(exp);
            let pow10 = |e: i32| format!("1e{e}").parse::<f64>().unwrap();
            let (lo, hi) = (pow10(lo), pow10(lo + span));
            for e in [
                Expected::Positive,
                Expected::OpenInterval(lo, hi),
                Expected::LeftOpen(lo, hi),
                Expected::Range(lo, hi),
                Expected::Other(format!("below {}", fmt_short(hi))),
            ] {
                let m = out_of_range("pack.cutoff_voltage_v", v, "V", e).to_string();
                let longest = m
                    .split(|c: char| !c.is_ascii_digit())
                    .map(str::len)
                    .max()
                    .unwrap_or(0);
                prop_assert!(longest <= 20 && m.len() <= 120 && !m.contains('\n'), "{m}");
            }
        }
    }
}

//! Numbers and user text in words, written once for every sentence the library says (headlines,
//! warnings, one-line errors) and for the CLI's table cells.

use ea_model::uncertainty::Bands;

/// One number for a person: whole numbers whole, four significant figures after the point for
/// small values, fewer for large ones, scientific from a million.
pub fn human_number(x: f64) -> String {
    let a = x.abs();
    if x == x.trunc() && a < 1e15 {
        format!("{x:.0}")
    } else if a >= 1e6 {
        format!("{x:.4e}")
    } else if a >= 100.0 {
        format!("{x:.2}")
    } else if a >= 1.0 {
        format!("{x:.4}")
    } else {
        format!("{x:.5}")
    }
}

/// A probability as a whole percentage, `37 %`.
pub fn percent(p: f64) -> String {
    format!("{:.0} %", 100.0 * p)
}

/// A fraction as a percentage with one decimal, `.0` dropped: `50 %`, `38.3 %`.
pub fn fraction_percent(x: f64) -> String {
    let p = (1000.0 * x).round() / 10.0;
    if p == p.trunc() {
        format!("{p:.0} %")
    } else {
        format!("{p:.1} %")
    }
}

/// A number for a sentence: whole from 100, else [`human_number`].
pub fn spoken(x: f64) -> String {
    if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else {
        human_number(x)
    }
}

/// `P50 (P10–P90 a–b)` of `b`, rounded for a person; `no value on any draw` without one.
pub fn banded(b: Option<Bands>) -> String {
    match b {
        Some(b) => format!(
            "{} (P10–P90 {}–{})",
            spoken(b.p50),
            spoken(b.p10),
            spoken(b.p90)
        ),
        None => "no value on any draw".into(),
    }
}

/// A message made one line (newlines folded) and cut to at most 300 characters; a serde
/// "missing field `key`" of a key whose meaning, unit and range are known gains them
/// ([`required_key`]).
pub fn shorten_message(s: &str) -> String {
    let one = s.replace(['\n', '\r'], " ");
    let one = match missing_field(&one).and_then(required_key) {
        Some(what) => format!("{one}: {what}"),
        None => one,
    };
    if one.chars().count() <= 300 {
        one
    } else {
        let head: String = one.chars().take(300).collect();
        format!("{head}…")
    }
}

/// The key of a serde "missing field `key`" message.
fn missing_field(message: &str) -> Option<&str> {
    let rest = &message[message.find("missing field `")? + "missing field `".len()..];
    rest.split('`').next()
}

/// What a required key of a charge means, with its unit and accepted range: the words a
/// "missing field" error adds (the keys a user most often leaves out of an inline table).
pub fn required_key(key: &str) -> Option<String> {
    use ea_model::charge::{C_RATE_RANGE, CV_VOLTAGE_RANGE, K_RANGE};
    let n = ea_model::error::fmt_short;
    Some(match key {
        "cv_voltage_v" => format!(
            "the charge's CV voltage of one cell, V, a finite number from {} to {} (4.2 for most \
             Li-ion cells)",
            n(CV_VOLTAGE_RANGE.0),
            n(CV_VOLTAGE_RANGE.1)
        ),
        "c_rate" => format!(
            "the charge's CC current, C, a finite number from {} to {}",
            n(C_RATE_RANGE.0),
            n(C_RATE_RANGE.1)
        ),
        "k" => format!(
            "the charge term's exponent, a finite number from {} to {} (0: no charge wear)",
            n(K_RANGE.0),
            n(K_RANGE.1)
        ),
        _ => return None,
    })
}

/// A user-supplied string cut to at most 60 characters for a one-line message
/// ([`ea_model::error::clip`]).
pub fn shorten(s: &str) -> String {
    ea_model::error::clip(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_charge_key_is_explained_with_its_unit_and_range() {
        assert_eq!(
            shorten_message("route[0].charge: missing field `cv_voltage_v`"),
            "route[0].charge: missing field `cv_voltage_v`: the charge's CV voltage of one cell, \
             V, a finite number from 1.5 to 5 (4.2 for most Li-ion cells)"
        );
        assert!(shorten_message("missing field `c_rate`").ends_with("from 0.01 to 20"));
        assert_eq!(
            shorten_message("missing field `tails`"),
            "missing field `tails`"
        );
    }

    #[test]
    fn numbers_read_as_people_write_them() {
        assert_eq!(human_number(116.0), "116");
        assert_eq!(human_number(110.823), "110.82");
        assert_eq!(human_number(0.88133), "0.88133");
        assert_eq!(human_number(583850.5), "583850.50");
        assert_eq!(human_number(2.5e7), "25000000");
        assert_eq!(human_number(2.5e7 + 0.5), "2.5000e7");
        assert_eq!(fraction_percent(0.5), "50 %");
        assert_eq!(fraction_percent(0.383), "38.3 %");
        assert_eq!(percent(0.874), "87 %");
        assert_eq!(spoken(9256.4), "9256");
        assert_eq!(
            banded(Some(Bands {
                p10: 7080.0,
                p50: 9256.0,
                p90: 11790.0
            })),
            "9256 (P10–P90 7080–11790)"
        );
        assert_eq!(banded(None), "no value on any draw");
    }
}

//! Value parsers for quantities with units on the command line.
//!
//! Every physical value must carry its unit (`100kmh`, `80Ah`, `50km`, `34W`); a bare number is
//! rejected with a message that shows the accepted forms. Values must be finite and positive
//! unless a parser says otherwise. Parsers return SI-independent numbers in the unit named by the
//! function (`speed_kmh` returns km/h), so the edges stay explicit.

/// Splits `"12.5kmh"` into `(12.5, "kmh")`. The unit is lower-cased except where case matters.
fn split(s: &str) -> Option<(f64, &str)> {
    let s = s.trim();
    // NaN and infinities parse as numbers so that the error says "finite", not "no number".
    let lower = s.to_ascii_lowercase();
    for word in [
        "-infinity",
        "+infinity",
        "infinity",
        "-inf",
        "+inf",
        "inf",
        "nan",
    ] {
        if lower.starts_with(word) {
            let v: f64 = word.parse().ok()?;
            return Some((v, s[word.len()..].trim()));
        }
    }
    let idx = s
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || ((c == '-' || c == '+') && (i == 0 || s[..i].ends_with(['e', 'E'])))
                || ((c == 'e' || c == 'E')
                    && i > 0
                    && s[i + 1..]
                        .starts_with(|d: char| d.is_ascii_digit() || d == '-' || d == '+')))
        })
        .map_or(s.len(), |(i, _)| i);
    let (num, unit) = s.split_at(idx);
    let v: f64 = num.parse().ok()?;
    Some((v, unit.trim()))
}

fn quantity(
    s: &str,
    what: &str,
    units: &[(&str, f64)],
    example: &str,
    allow_zero: bool,
) -> Result<f64, String> {
    let accepted = units.iter().map(|u| u.0).collect::<Vec<_>>().join(", ");
    let Some((v, unit)) = split(s) else {
        return Err(format!(
            "expected a {what} with a unit ({accepted}), e.g. {example}"
        ));
    };
    if unit.is_empty() {
        return Err(format!(
            "a {what} needs a unit ({accepted}), e.g. {example}"
        ));
    }
    let Some(&(_, factor)) = units.iter().find(|(u, _)| u.eq_ignore_ascii_case(unit)) else {
        return Err(format!(
            "unknown {what} unit \"{unit}\": expected one of {accepted}"
        ));
    };
    let out = v * factor;
    if !out.is_finite() || out < 0.0 || (!allow_zero && out == 0.0) {
        return Err(format!(
            "{what} must be a finite number {}",
            if allow_zero { ">= 0" } else { "> 0" }
        ));
    }
    Ok(out)
}

/// A speed: `100kmh`, `100km/h`, `27.8m/s`, `27.8mps`, `54kn` → km/h.
pub fn speed_kmh(s: &str) -> Result<f64, String> {
    quantity(
        s,
        "speed",
        &[
            ("kmh", 1.0),
            ("km/h", 1.0),
            ("m/s", 3.6),
            ("mps", 3.6),
            ("kn", 1.852),
        ],
        "100kmh",
        false,
    )
}

/// A charge: `80Ah`, `80000mAh` → Ah.
pub fn capacity_ah(s: &str) -> Result<f64, String> {
    quantity(s, "capacity", &[("Ah", 1.0), ("mAh", 1e-3)], "80Ah", false)
}

/// A distance: `50km`, `50000m` → km.
pub fn length_km(s: &str) -> Result<f64, String> {
    quantity(s, "distance", &[("km", 1.0), ("m", 1e-3)], "50km", false)
}

/// A power: `34W`, `1.2kW` → W.
pub fn power_w(s: &str) -> Result<f64, String> {
    quantity(
        s,
        "power",
        &[("W", 1.0), ("kW", 1e3), ("mW", 1e-3)],
        "34W",
        false,
    )
}

/// A voltage: `2.5V`, `2500mV` → V.
pub fn voltage_v(s: &str) -> Result<f64, String> {
    quantity(s, "voltage", &[("V", 1.0), ("mV", 1e-3)], "2.5V", false)
}

/// A pack layout `68s16p` (cells in series, cells in parallel; case-insensitive).
pub fn pack_layout(s: &str) -> Result<(u32, u32), String> {
    let t = s.trim().to_ascii_lowercase();
    let bad = || format!("expected a pack layout SERIESsPARALLELp such as 68s16p, got \"{s}\"");
    let (series, rest) = t.split_once('s').ok_or_else(bad)?;
    let parallel = rest.strip_suffix('p').ok_or_else(bad)?;
    let series: u32 = series.parse().map_err(|_| bad())?;
    let parallel: u32 = parallel.parse().map_err(|_| bad())?;
    if series == 0 || parallel == 0 {
        return Err("a pack needs at least 1 cell in series and 1 in parallel".into());
    }
    Ok((series, parallel))
}

/// A fraction in (0, 1]: `50%` or `0.5`.
pub fn fraction(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v = if let Some(p) = t.strip_suffix('%') {
        p.trim().parse::<f64>().map_err(|_| {
            "expected a percentage such as 50% or a fraction such as 0.5".to_string()
        })? / 100.0
    } else {
        t.parse::<f64>().map_err(|_| {
            "expected a percentage such as 50% or a fraction such as 0.5".to_string()
        })?
    };
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err("expected a value in (0%, 100%]".to_string())
    }
}

/// A speed range `START..END[:STEP]` in km/h (`50..150:1`; units may be written on each part,
/// `50kmh..150kmh:0.5kmh`). The step defaults to 1 km/h. A single speed `120kmh` is a range of
/// one point.
pub fn speed_range(s: &str) -> Result<(f64, f64, f64), String> {
    let with_unit = |p: &str, name: &str| -> Result<f64, String> {
        let p = p.trim();
        match split(p) {
            Some((v, "")) => {
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(format!("range {name} {p} must be a finite speed > 0 km/h"))
                }
            }
            _ => speed_kmh(p).map_err(|e| format!("range {name}: {e}")),
        }
    };
    let Some((a, rest)) = s.split_once("..") else {
        let v = speed_kmh(s)
            .map_err(|e| format!("{e}; or a range START..END[:STEP] in km/h, e.g. 50..150:1"))?;
        return Ok((v, v, 1.0));
    };
    let (b, step) = match rest.split_once(':') {
        Some((b, st)) => (b, with_unit(st, "step")?),
        None => (rest, 1.0),
    };
    let (lo, hi) = (with_unit(a, "start")?, with_unit(b, "end")?);
    if lo > hi {
        return Err(format!("range start {lo} km/h is above its end {hi} km/h"));
    }
    Ok((lo, hi, step))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speeds() {
        assert_eq!(speed_kmh("100kmh").unwrap(), 100.0);
        assert_eq!(speed_kmh("100km/h").unwrap(), 100.0);
        assert!((speed_kmh("27.8m/s").unwrap() - 100.08).abs() < 1e-9);
        assert!(speed_kmh("100").unwrap_err().contains("needs a unit"));
        assert!(
            speed_kmh("100mph")
                .unwrap_err()
                .contains("unknown speed unit \"mph\"")
        );
        assert!(speed_kmh("0kmh").is_err());
        assert!(speed_kmh("-5kmh").is_err());
        assert!(speed_kmh("NaNkmh").is_err());
        assert!(speed_kmh("infkmh").is_err());
        assert!(speed_kmh("1e400kmh").is_err());
    }

    #[test]
    fn capacities_and_others() {
        assert_eq!(capacity_ah("80Ah").unwrap(), 80.0);
        assert_eq!(capacity_ah("80000mAh").unwrap(), 80.0);
        assert_eq!(capacity_ah("69.3ah").unwrap(), 69.3);
        assert_eq!(length_km("50km").unwrap(), 50.0);
        assert_eq!(power_w("1.5kW").unwrap(), 1500.0);
        assert_eq!(voltage_v("2500mV").unwrap(), 2.5);
        assert_eq!(fraction("50%").unwrap(), 0.5);
        assert_eq!(fraction("0.25").unwrap(), 0.25);
        assert!(fraction("0").is_err());
        assert!(fraction("120%").is_err());
        assert!(capacity_ah("1e-3Ah").is_ok());
        assert!(capacity_ah("2.5e1Ah").unwrap() == 25.0);
    }

    #[test]
    fn pack_layouts() {
        assert_eq!(pack_layout("68s16p").unwrap(), (68, 16));
        assert_eq!(pack_layout("3S1P").unwrap(), (3, 1));
        assert!(pack_layout("68s").is_err());
        assert!(pack_layout("0s16p").is_err());
        assert!(pack_layout("s16p").is_err());
        assert!(pack_layout("68x16").is_err());
    }

    #[test]
    fn ranges() {
        assert_eq!(speed_range("50..150:1").unwrap(), (50.0, 150.0, 1.0));
        assert_eq!(speed_range("50..150").unwrap(), (50.0, 150.0, 1.0));
        assert_eq!(
            speed_range("50kmh..150kmh:0.5kmh").unwrap(),
            (50.0, 150.0, 0.5)
        );
        assert_eq!(speed_range("120kmh").unwrap(), (120.0, 120.0, 1.0));
        assert!(speed_range("150..50").is_err());
        assert!(speed_range("50..150:0").is_err());
        assert!(speed_range("50..x").is_err());
    }
}

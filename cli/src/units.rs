//! Value parsers for quantities with units on the command line.
//!
//! Every physical value must carry its unit (`100kmh`, `80Ah`, `50km`, `34W`); a bare number is
//! rejected with a message that shows the accepted forms. Values must be finite and positive.
//! Parsers return numbers in the unit named by the function (`speed_kmh` returns km/h), so the
//! edges stay explicit.
//!
//! # Accepted units
//!
//! | parser | unit returned | accepted | refused with a hint |
//! |---|---|---|---|
//! | [`speed_kmh`], [`speed_range`] | km/h | `kmh`, `km/h`, `kph`, `m/s`, `mps`, `kt`, `kts`, `kn` (knot = 1.852 km/h), `mph` (1.609344 km/h) | |
//! | [`length_km`] | km | `km`, `m`, `nmi` (nautical mile = 1852 m), `mi` (statute mile = 1609.344 m) | `NM`/`nm` (write `nmi`), `M` |
//! | [`capacity_ah`] | Ah | `mAh`, `Ah`, `kAh` | `MAh`, `Wh`, `kWh` |
//! | [`power_w`] | W | `mW`, `W`, `kW`, `MW` | |
//! | [`voltage_v`] | V | `mV`, `V`, `kV` | `MV` |
//!
//! # Letter case
//!
//! SI prefixes are case-sensitive: `m` is milli, `M` is mega, so `1MW` is a megawatt and `1mW`
//! a milliwatt. A spelling that is not an accepted unit exactly is matched ignoring letter case
//! only when that finds exactly one unit of the table above, refused spellings included: `80AH`
//! is `80Ah`, `50KM` is `50km` and `2KW` is `2kW`, but `1mw`, `80mah` or `10mv` are refused as
//! ambiguous (milli or mega?), and `50M` as a distance is refused (metres, miles or nautical
//! miles?). A pack capacity in MAh or a voltage in MV is never meant: those spellings are refused
//! rather than read as 10⁶ Ah or 10⁶ V, so that a mistyped `mAh` cannot pass silently.
//!
//! # Limits
//!
//! A speed range yields at most [`MAX_RANGE_POINTS`] speeds. Error messages quote at most
//! [`ECHO_MAX_CHARS`] characters of a value (with `…`), with control characters escaped, so an
//! error stays one short line.

/// Most speeds a `START..END:STEP` range may yield.
pub const MAX_RANGE_POINTS: usize = 100_000;

/// Longest part of an input value quoted back in an error message, in characters.
pub const ECHO_MAX_CHARS: usize = 40;

/// `s` for an error message: control characters escaped, at most [`ECHO_MAX_CHARS`] characters
/// followed by `…` when longer.
pub fn echo(s: &str) -> String {
    let mut out = String::new();
    for (n, c) in s.chars().enumerate() {
        if n == ECHO_MAX_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Splits `"12.5kmh"` into `(12.5, "kmh")`; `None` when no number leads the text.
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

/// One spelling of a unit: accepted with its factor to the parser's unit, or refused with why.
struct Unit {
    name: &'static str,
    /// `Some(factor)`: accepted, value × factor is the parser's unit; `None`: refused.
    factor: Option<f64>,
    /// For a refused spelling: what it would mean and what to write instead.
    hint: &'static str,
}

const fn ok(name: &'static str, factor: f64) -> Unit {
    Unit {
        name,
        factor: Some(factor),
        hint: "",
    }
}

const fn refused(name: &'static str, hint: &'static str) -> Unit {
    Unit {
        name,
        factor: None,
        hint,
    }
}

/// A quantity: its name in messages, its unit table and an example value.
struct Quantity {
    what: &'static str,
    units: &'static [Unit],
    example: &'static str,
}

const SPEED: Quantity = Quantity {
    what: "speed",
    units: &[
        ok("kmh", 1.0),
        ok("km/h", 1.0),
        ok("kph", 1.0),
        ok("m/s", 3.6),
        ok("mps", 3.6),
        ok("kt", 1.852),
        ok("kts", 1.852),
        ok("kn", 1.852),
        ok("mph", 1.609_344),
    ],
    example: "100kmh",
};

const LENGTH: Quantity = Quantity {
    what: "distance",
    units: &[
        ok("km", 1.0),
        ok("m", 1e-3),
        ok("nmi", 1.852),
        ok("mi", 1.609_344),
        refused("NM", "write nmi for nautical miles (nm is a nanometre)"),
        refused(
            "M",
            "write m for metres, mi for statute miles or nmi for nautical miles",
        ),
    ],
    example: "50km",
};

const CAPACITY: Quantity = Quantity {
    what: "capacity",
    units: &[
        ok("mAh", 1e-3),
        ok("Ah", 1.0),
        ok("kAh", 1e3),
        refused(
            "MAh",
            "mega-ampere-hours; letter case matters, m = milli, M = mega: write mAh for milliampere-hours",
        ),
        refused(
            "Wh",
            "watt-hours are an energy, a capacity is a charge: write Ah",
        ),
        refused(
            "kWh",
            "kilowatt-hours are an energy, a capacity is a charge: write Ah",
        ),
    ],
    example: "80Ah",
};

const POWER: Quantity = Quantity {
    what: "power",
    units: &[ok("mW", 1e-3), ok("W", 1.0), ok("kW", 1e3), ok("MW", 1e6)],
    example: "34W",
};

const VOLTAGE: Quantity = Quantity {
    what: "voltage",
    units: &[
        ok("mV", 1e-3),
        ok("V", 1.0),
        ok("kV", 1e3),
        refused(
            "MV",
            "megavolts; letter case matters, m = milli, M = mega: write mV for millivolts",
        ),
    ],
    example: "2.5V",
};

impl Quantity {
    fn accepted(&self) -> String {
        self.units
            .iter()
            .filter(|u| u.factor.is_some())
            .map(|u| u.name)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The factor of `unit` to the parser's unit, or the message refusing it.
    fn factor(&self, unit: &str) -> Result<f64, String> {
        let what = self.what;
        let found = match self.units.iter().find(|u| u.name == unit) {
            Some(u) => u,
            None => {
                let near: Vec<&Unit> = self
                    .units
                    .iter()
                    .filter(|u| u.name.eq_ignore_ascii_case(unit))
                    .collect();
                match near.as_slice() {
                    [] => {
                        return Err(format!(
                            "unknown {what} unit \"{}\": expected one of {}",
                            echo(unit),
                            self.accepted()
                        ));
                    }
                    [one] => *one,
                    many => {
                        let write: Vec<&str> = many
                            .iter()
                            .filter(|u| u.factor.is_some())
                            .map(|u| u.name)
                            .collect();
                        return Err(format!(
                            "ambiguous {what} unit \"{}\": letter case matters (m = milli, \
                             M = mega); write {}",
                            echo(unit),
                            write.join(" or ")
                        ));
                    }
                }
            }
        };
        found.factor.ok_or_else(|| {
            format!(
                "unknown {what} unit \"{}\" ({}): expected one of {}",
                echo(unit),
                found.hint,
                self.accepted()
            )
        })
    }

    /// Parses `s` into the parser's unit: finite and > 0.
    fn parse(&self, s: &str) -> Result<f64, String> {
        let (what, example) = (self.what, self.example);
        let Some((v, unit)) = split(s) else {
            return Err(format!(
                "expected a {what} with a unit ({}), e.g. {example}",
                self.accepted()
            ));
        };
        if unit.is_empty() {
            return Err(format!(
                "a {what} needs a unit ({}), e.g. {example}",
                self.accepted()
            ));
        }
        let out = v * self.factor(unit)?;
        if !out.is_finite() || out <= 0.0 {
            return Err(format!("{what} must be a finite number > 0"));
        }
        Ok(out)
    }
}

/// A speed → km/h: `100kmh`, `100km/h`, `100kph`, `27.8m/s`, `27.8mps`, `54kt` (also `kts`,
/// `kn`; 1 knot = 1.852 km/h), `62mph` (1 mph = 1.609344 km/h).
pub fn speed_kmh(s: &str) -> Result<f64, String> {
    SPEED.parse(s)
}

/// A charge → Ah: `80Ah`, `80000mAh`, `0.08kAh`. `MAh` (mega), `Wh` and `kWh` are refused.
pub fn capacity_ah(s: &str) -> Result<f64, String> {
    CAPACITY.parse(s)
}

/// A distance → km: `50km`, `50000m`, `27nmi` (nautical miles, 1852 m), `31mi` (statute miles,
/// 1609.344 m). `NM`/`nm` (write `nmi`) and `M` are refused.
pub fn length_km(s: &str) -> Result<f64, String> {
    LENGTH.parse(s)
}

/// A power → W: `34W`, `1.2kW`, `1MW`, `500mW`.
pub fn power_w(s: &str) -> Result<f64, String> {
    POWER.parse(s)
}

/// A voltage → V: `2.5V`, `2500mV`, `0.8kV`. `MV` (mega) is refused.
pub fn voltage_v(s: &str) -> Result<f64, String> {
    VOLTAGE.parse(s)
}

/// A pack layout `68s16p`: cells in series, cells in parallel, each an integer in
/// 1..=4294967295 (`s` and `p` in either case).
pub fn pack_layout(s: &str) -> Result<(u32, u32), String> {
    let t = s.trim().to_ascii_lowercase();
    let bad = || {
        format!(
            "expected a pack layout SERIESsPARALLELp such as 68s16p (counts 1..=4294967295), got \"{}\"",
            echo(s)
        )
    };
    let (series, rest) = t.split_once('s').ok_or_else(bad)?;
    let parallel = rest.strip_suffix('p').ok_or_else(bad)?;
    let series: u32 = series.parse().map_err(|_| bad())?;
    let parallel: u32 = parallel.parse().map_err(|_| bad())?;
    if series == 0 || parallel == 0 {
        return Err("a pack needs at least 1 cell in series and 1 in parallel".into());
    }
    Ok((series, parallel))
}

/// A fraction in (0, 1]: a percentage `50%` or a plain fraction `0.5`.
pub fn fraction(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let bad = || "expected a percentage such as 50% or a fraction such as 0.5".to_string();
    let v = if let Some(p) = t.strip_suffix('%') {
        p.trim().parse::<f64>().map_err(|_| bad())? / 100.0
    } else {
        t.parse::<f64>().map_err(|_| bad())?
    };
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err("expected a value in (0%, 100%]".to_string())
    }
}

/// A speed range `START..END[:STEP]` → `(start, end, step)` in km/h.
///
/// Bare numbers are km/h (`50..150:1`). Units may be written on the parts (`50kt..80kt:1kt`,
/// mixed units are converted: `90kmh..60kt`), but START and END either both carry a unit or
/// neither does (in `50..150kt` the bare 50 would silently be km/h), and a bare STEP is allowed
/// only in a bare range. The step defaults to 1 km/h. A single speed `120kmh` is a range of one
/// point. A range yields at most [`MAX_RANGE_POINTS`] speeds.
pub fn speed_range(s: &str) -> Result<(f64, f64, f64), String> {
    use ea_model::error::fmt_short;
    // (km/h, whether the part carried a unit)
    let part = |p: &str, name: &str| -> Result<(f64, bool), String> {
        let p = p.trim();
        match split(p) {
            Some((v, "")) => {
                if v.is_finite() && v > 0.0 {
                    Ok((v, false))
                } else {
                    Err(format!(
                        "range {name} {} must be a finite speed > 0 km/h",
                        echo(p)
                    ))
                }
            }
            _ => speed_kmh(p)
                .map(|v| (v, true))
                .map_err(|e| format!("range {name}: {e}")),
        }
    };
    let Some((a, rest)) = s.split_once("..") else {
        let v = speed_kmh(s)
            .map_err(|e| format!("{e}; or a range START..END[:STEP] in km/h, e.g. 50..150:1"))?;
        return Ok((v, v, 1.0));
    };
    let (b, step) = match rest.split_once(':') {
        Some((b, st)) => (b, Some(part(st, "step")?)),
        None => (rest, None),
    };
    let ((lo, lo_unit), (hi, hi_unit)) = (part(a, "start")?, part(b, "end")?);
    if lo_unit != hi_unit {
        return Err(
            "range START and END must both carry a unit (50kt..80kt) or neither (50..150, km/h)"
                .to_string(),
        );
    }
    let step = match step {
        Some((_, false)) if lo_unit => {
            return Err(
                "range STEP needs a unit when START and END carry one, e.g. 50kt..80kt:1kt"
                    .to_string(),
            );
        }
        Some((v, _)) => v,
        None => 1.0,
    };
    if lo > hi {
        return Err(format!(
            "range start {} km/h is above its end {} km/h",
            fmt_short(lo),
            fmt_short(hi)
        ));
    }
    // The count as `ea_sweep::sweep::speed_grid` makes it, in f64 so that it cannot overflow.
    let points = ((hi - lo) / step + 1e-9).floor() + 1.0;
    // Never NaN: hi - lo is finite and step > 0, so an overflow is +inf and refused here.
    if points > MAX_RANGE_POINTS as f64 {
        return Err(format!(
            "range {}..{}:{} km/h has {} points: at most {MAX_RANGE_POINTS} are accepted (use \
             a coarser step)",
            fmt_short(lo),
            fmt_short(hi),
            fmt_short(step),
            if points.is_finite() {
                fmt_short(points.round())
            } else {
                "more than 1e308".into()
            }
        ));
    }
    Ok((lo, hi, step))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs()
    }

    #[test]
    fn speeds() {
        assert_eq!(speed_kmh("100kmh").unwrap(), 100.0);
        assert_eq!(speed_kmh("100km/h").unwrap(), 100.0);
        assert_eq!(speed_kmh("100kph").unwrap(), 100.0);
        assert!((speed_kmh("27.8m/s").unwrap() - 100.08).abs() < 1e-9);
        assert!(speed_kmh("100").unwrap_err().contains("needs a unit"));
        assert!(
            speed_kmh("100mps/h")
                .unwrap_err()
                .contains("unknown speed unit \"mps/h\"")
        );
        assert!(speed_kmh("0kmh").is_err());
        assert!(speed_kmh("-5kmh").is_err());
        assert!(speed_kmh("NaNkmh").is_err());
        assert!(speed_kmh("infkmh").is_err());
        assert!(speed_kmh("1e400kmh").is_err());
        // Overflow after conversion is refused, not infinite.
        assert!(speed_kmh("1.7e308mph").unwrap_err().contains("finite"));
    }

    #[test]
    fn aviation_units() {
        assert!(close(speed_kmh("100kt").unwrap(), 185.2));
        assert!(close(speed_kmh("100kts").unwrap(), 185.2));
        assert!(close(speed_kmh("100kn").unwrap(), 185.2));
        assert!(close(speed_kmh("100KT").unwrap(), 185.2));
        assert!(close(speed_kmh("100mph").unwrap(), 160.9344));
        assert!(close(speed_kmh("100MPH").unwrap(), 160.9344));
        assert!(close(length_km("27nmi").unwrap(), 27.0 * 1.852));
        assert!(close(length_km("10mi").unwrap(), 16.09344));
        assert!(close(length_km("10NMI").unwrap(), 18.52));
        for nm in ["10NM", "10nm", "10Nm"] {
            let e = length_km(nm).unwrap_err();
            assert!(e.contains("write nmi"), "{nm}: {e}");
        }
        let e = length_km("50M").unwrap_err();
        assert!(e.contains("unknown distance unit \"M\""), "{e}");
        assert_eq!(length_km("50000m").unwrap(), 50.0);
        assert_eq!(length_km("50KM").unwrap(), 50.0);
    }

    /// F1: SI prefixes are case-sensitive, and mega forms are understood or refused, never read
    /// as milli.
    #[test]
    fn f1_prefixes_are_case_sensitive() {
        assert_eq!(power_w("1MW").unwrap(), 1e6);
        assert_eq!(power_w("1mW").unwrap(), 1e-3);
        assert_eq!(power_w("2kW").unwrap(), 2000.0);
        assert_eq!(power_w("2KW").unwrap(), 2000.0);
        assert_eq!(power_w("34w").unwrap(), 34.0);
        assert!(power_w("1mw").unwrap_err().contains("ambiguous power unit"));
        assert!(power_w("1Mw").unwrap_err().contains("write mW or MW"));

        assert_eq!(voltage_v("10kV").unwrap(), 1e4);
        assert_eq!(voltage_v("10mV").unwrap(), 1e-2);
        let e = voltage_v("10MV").unwrap_err();
        assert!(
            e.contains("unknown voltage unit \"MV\"") && e.contains("mV"),
            "{e}"
        );
        assert!(voltage_v("10mv").unwrap_err().contains("ambiguous"));
        assert_eq!(voltage_v("2.5v").unwrap(), 2.5);

        assert_eq!(capacity_ah("80Ah").unwrap(), 80.0);
        assert_eq!(capacity_ah("80000mAh").unwrap(), 80.0);
        assert_eq!(capacity_ah("0.08kAh").unwrap(), 80.0);
        let e = capacity_ah("80MAh").unwrap_err();
        assert!(e.contains("unknown capacity unit \"MAh\""), "{e}");
        assert!(e.contains("mega"), "{e}");
        assert!(capacity_ah("1.2MAh").is_err());
        assert!(capacity_ah("80mah").unwrap_err().contains("ambiguous"));
        assert!(capacity_ah("80MAH").unwrap_err().contains("ambiguous"));
        assert!(capacity_ah("80Wh").unwrap_err().contains("energy"));
        assert!(capacity_ah("80kwh").unwrap_err().contains("energy"));
    }

    #[test]
    fn capacities_and_others() {
        assert_eq!(capacity_ah("69.3ah").unwrap(), 69.3);
        assert_eq!(capacity_ah("69.3AH").unwrap(), 69.3);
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
        assert!(pack_layout("4294967296s1p").is_err());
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
        // A unit step in a bare (km/h) range.
        let (_, _, step) = speed_range("50..150:1m/s").unwrap();
        assert!(close(step, 3.6));
        // Mixed units are converted.
        let (lo, hi, step) = speed_range("50kt..100mph:1kt").unwrap();
        assert!(close(lo, 92.6) && close(hi, 160.9344) && close(step, 1.852));
        // Half-bare ranges are refused: 50..150kt would read 50 as km/h.
        assert!(speed_range("50..150kt").unwrap_err().contains("both"));
        assert!(speed_range("50kt..150").unwrap_err().contains("both"));
        assert!(speed_range("50kt..80kt:1").unwrap_err().contains("STEP"));
    }

    #[test]
    fn ranges_are_bounded() {
        assert!(speed_range("50..150:0.01").is_ok());
        // 100 001 points: one more than the limit.
        assert!(speed_range("50..150:0.001").is_err());
        let e = speed_range("50..150:0.0001").unwrap_err();
        assert!(e.contains("at most 100000"), "{e}");
        assert!(speed_range("1..1e300:1e-300").is_err());
        assert!(speed_range("50..150:5e-324").is_err());
    }

    /// F22: messages quote at most ECHO_MAX_CHARS characters of a value, escaped.
    #[test]
    fn f22_echo_is_short_and_one_line() {
        let long = format!("5{}", "x".repeat(10_000));
        let e = length_km(&long).unwrap_err();
        assert!(e.len() < 200, "{} bytes", e.len());
        assert!(e.contains('…'));
        let e = length_km("5k\nm").unwrap_err();
        assert!(!e.contains('\n'), "{e}");
        assert_eq!(echo("a\tb"), "a\\tb");
        assert_eq!(echo(&"é".repeat(50)).chars().count(), ECHO_MAX_CHARS + 1);
    }
}

/// Property tests: random and mutated inputs never panic, every value is classified (Ok or a
/// one-line Err), and Ok values are finite, positive and bounded.
#[cfg(test)]
mod props {
    use super::*;
    use proptest::prelude::*;

    /// Every unit spelling of every table, accepted or refused.
    const SPELLINGS: &[&str] = &[
        "kmh", "km/h", "kph", "m/s", "mps", "kt", "kts", "kn", "mph", "km", "m", "nmi", "mi", "NM",
        "M", "mAh", "Ah", "kAh", "MAh", "Wh", "kWh", "mW", "W", "kW", "MW", "mV", "V", "kV", "MV",
        "%", "s", "p", "..", ":",
    ];

    type Parser = fn(&str) -> Result<f64, String>;
    const SCALARS: &[(&str, Parser)] = &[
        ("speed_kmh", speed_kmh),
        ("capacity_ah", capacity_ah),
        ("length_km", length_km),
        ("power_w", power_w),
        ("voltage_v", voltage_v),
        ("fraction", fraction),
    ];

    /// A number as a user might write it, including the awkward forms.
    fn number() -> impl Strategy<Value = String> {
        prop_oneof![
            any::<f64>().prop_map(|v| v.to_string()),
            (-1e6f64..1e6).prop_map(|v| format!("{v}")),
            (1u32..100_000).prop_map(|v| v.to_string()),
            (0.0f64..1000.0, -400i32..400).prop_map(|(m, e)| format!("{m}e{e}")),
            Just("nan".to_string()),
            Just("-inf".to_string()),
            Just(".5".to_string()),
            Just("5.".to_string()),
            Just("1e".to_string()),
        ]
    }

    /// A plausible value: a number, optional space, a unit spelling in random case.
    fn value() -> impl Strategy<Value = String> {
        (
            number(),
            prop::sample::select(SPELLINGS),
            any::<bool>(),
            prop::collection::vec(any::<bool>(), 0..6),
        )
            .prop_map(|(n, u, space, case)| {
                let unit: String = u
                    .chars()
                    .enumerate()
                    .map(|(i, c)| match case.get(i) {
                        Some(true) if c.is_ascii_lowercase() => c.to_ascii_uppercase(),
                        Some(true) => c.to_ascii_lowercase(),
                        _ => c,
                    })
                    .collect();
                format!("{n}{}{unit}", if space { " " } else { "" })
            })
    }

    /// `base` mutated: a character inserted, deleted or replaced, or pieces glued.
    fn mutated() -> impl Strategy<Value = String> {
        (
            value(),
            value(),
            0usize..40,
            any::<char>(),
            0u8..5,
            prop::sample::select(vec!["..", ":", "s", "p", "%", "e", "-", "+", "."]),
        )
            .prop_map(|(a, b, at, c, op, glue)| {
                let mut chars: Vec<char> = a.chars().collect();
                let at = at.min(chars.len());
                match op {
                    0 => chars.insert(at, c),
                    1 if at < chars.len() => {
                        chars.remove(at);
                    }
                    2 if at < chars.len() => chars[at] = c,
                    3 => return format!("{a}{glue}{b}"),
                    _ => return format!("{a}..{b}:{}", &b[..b.len() / 2]),
                }
                chars.into_iter().collect()
            })
    }

    fn input() -> impl Strategy<Value = String> {
        prop_oneof![value(), mutated(), ".{0,64}", "[0-9a-zA-Z.:/%+-]{0,24}",]
    }

    fn check_err(name: &str, s: &str, e: &str) -> Result<(), TestCaseError> {
        prop_assert!(!e.is_empty(), "{name}({s:?}): empty error");
        prop_assert!(!e.contains('\n'), "{name}({s:?}): multi-line error {e:?}");
        prop_assert!(e.len() <= 400, "{name}({s:?}): {} byte error", e.len());
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

        #[test]
        fn scalars_are_classified_and_finite_positive(s in input()) {
            for (name, parse) in SCALARS {
                match parse(&s) {
                    Ok(v) => {
                        prop_assert!(v.is_finite() && v > 0.0, "{name}({s:?}) = {v}");
                        if *name == "fraction" {
                            prop_assert!(v <= 1.0, "{name}({s:?}) = {v}");
                        }
                    }
                    Err(e) => check_err(name, &s, &e)?,
                }
            }
        }

        #[test]
        fn ranges_are_classified_and_bounded(s in input()) {
            match speed_range(&s) {
                Ok((lo, hi, step)) => {
                    for v in [lo, hi, step] {
                        prop_assert!(v.is_finite() && v > 0.0, "speed_range({s:?})");
                    }
                    prop_assert!(lo <= hi, "speed_range({s:?})");
                    let n = ((hi - lo) / step + 1e-9).floor() + 1.0;
                    prop_assert!(n >= 1.0 && n <= MAX_RANGE_POINTS as f64, "speed_range({s:?}): {n} points");
                }
                Err(e) => check_err("speed_range", &s, &e)?,
            }
        }

        #[test]
        fn generated_ranges_are_bounded(
            lo in 1e-3f64..1e4, span in 0.0f64..1e4, step in 1e-9f64..1e3,
            unit in prop::sample::select(vec!["", "kmh", "kt", "mph", "m/s"]),
        ) {
            let s = format!("{lo}{unit}..{}{unit}:{step}{}", lo + span, if unit.is_empty() { "" } else { unit });
            match speed_range(&s) {
                Ok((a, b, st)) => {
                    let n = ((b - a) / st + 1e-9).floor() + 1.0;
                    prop_assert!(n <= MAX_RANGE_POINTS as f64, "{s}: {n} points");
                }
                Err(e) => {
                    check_err("speed_range", &s, &e)?;
                    prop_assert!(e.contains("at most"), "{s}: {e}");
                }
            }
        }

        #[test]
        fn packs_are_classified(s in prop_oneof![
            input(),
            (any::<u64>(), any::<u64>(), "[sSpPx+ -]{0,2}").prop_map(|(a, b, g)| format!("{a}s{g}{b}p")),
        ]) {
            match pack_layout(&s) {
                Ok((a, b)) => prop_assert!(a >= 1 && b >= 1),
                Err(e) => check_err("pack_layout", &s, &e)?,
            }
        }

        /// An accepted value round-trips: N<unit> equals N × factor for every accepted
        /// spelling, in exactly its own case.
        #[test]
        fn exact_spellings_scale_linearly(v in 1e-3f64..1e6) {
            for (q, parse) in [
                (&SPEED, speed_kmh as Parser),
                (&LENGTH, length_km),
                (&CAPACITY, capacity_ah),
                (&POWER, power_w),
                (&VOLTAGE, voltage_v),
            ] {
                for u in q.units {
                    let got = parse(&format!("{v}{}", u.name));
                    match u.factor {
                        Some(f) => {
                            let got = got.map_err(TestCaseError::fail)?;
                            prop_assert_eq!(got, v * f);
                        }
                        None => prop_assert!(got.is_err(), "{}{} accepted", v, u.name),
                    }
                }
            }
        }

        /// `echo` is short and printable, whatever it is given.
        #[test]
        fn echo_is_short_and_printable(s in ".{0,200}") {
            let e = echo(&s);
            prop_assert!(e.chars().count() <= 6 * ECHO_MAX_CHARS + 1);
            prop_assert!(!e.chars().any(char::is_control), "{e:?}");
            if s.chars().count() <= ECHO_MAX_CHARS && !s.chars().any(char::is_control) {
                prop_assert_eq!(e, s);
            }
        }

        /// Long inputs are refused quickly with a short message.
        #[test]
        fn long_inputs_give_short_errors(n in 1_000usize..20_000, c in "[0-9a-z.]") {
            let s = format!("1{}", c.repeat(n));
            for (name, parse) in SCALARS {
                if let Err(e) = parse(&s) {
                    check_err(name, &s, &e)?;
                }
            }
            if let Err(e) = speed_range(&s) {
                check_err("speed_range", &s, &e)?;
            }
        }
    }
}

//! `fleet compare`: two plans side by side (plan A, plan B), each one [`crate::simulate`], their
//! headline figures and their years with the difference `B − A`.
//!
//! A figure one plan does not have (the cost per km of a fleet that flies 0 km, the mean pack
//! life of one whose packs do not retire, a year beyond the shorter horizon) is `None` on its
//! side and in the difference: never 0. The relative change is `(B − A)/|A|`, `None` at
//! `A = 0`. Each plan's warnings are kept, prefixed by its name.

use serde::Serialize;

use crate::report::{FleetReport, Summary};
use crate::{Error, FleetSpec};
use ea_sweep::ConfigError;

/// One headline figure of the two plans.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeadlineRow {
    /// The figure: a [`Summary`] field name (its unit in the name).
    pub metric: &'static str,
    /// Plan A's value.
    pub a: Option<f64>,
    /// Plan B's value.
    pub b: Option<f64>,
    /// `b − a`.
    pub difference: Option<f64>,
    /// `(b − a)/|a|`, percent; `None` when `a` is 0 or missing.
    pub change_pct: Option<f64>,
}

/// One year of the two plans.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct YearDiffRow {
    /// Year, from 1.
    pub year: u32,
    /// Cost booked that year, USD, plan A.
    pub a_cost_usd: Option<f64>,
    /// Plan B.
    pub b_cost_usd: Option<f64>,
    /// `b − a`, USD.
    pub cost_difference_usd: Option<f64>,
    /// Discounted cost of the year, USD, plan A.
    pub a_discounted_cost_usd: Option<f64>,
    /// Plan B.
    pub b_discounted_cost_usd: Option<f64>,
    /// Packs ordered, plan A.
    pub a_orders: Option<u64>,
    /// Plan B.
    pub b_orders: Option<u64>,
    /// Flights lost, plan A.
    pub a_flights_lost: Option<u64>,
    /// Plan B.
    pub b_flights_lost: Option<u64>,
}

/// What [`compare`] returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The headline figures ([`HEADLINE`]).
    pub headline: Vec<HeadlineRow>,
    /// One row per year of the longer horizon.
    pub per_year: Vec<YearDiffRow>,
    /// The two plans' warnings, each prefixed `plan A: ` or `plan B: `.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// The headline figures compared, in order.
pub const HEADLINE: [&str; 13] = [
    "cost_per_km_usd",
    "annualised_cost_per_km_usd",
    "cost_per_flight_usd",
    "cost_per_flight_hour_usd",
    "cost_usd",
    "npv_usd",
    "residual_value_usd",
    "lost_usd",
    "flights",
    "flights_lost",
    "distance_km",
    "packs_bought",
    "mean_pack_flights",
];

/// The value of headline figure `name` in `s`.
fn figure(s: &Summary, name: &str) -> Option<f64> {
    Some(match name {
        "cost_per_km_usd" => s.cost_per_km_usd?,
        "annualised_cost_per_km_usd" => s.annualised_cost_per_km_usd?,
        "cost_per_flight_usd" => s.cost_per_flight_usd,
        "cost_per_flight_hour_usd" => s.cost_per_flight_hour_usd,
        "cost_usd" => s.cost_usd,
        "npv_usd" => s.npv_usd,
        "residual_value_usd" => s.residual_value_usd,
        "lost_usd" => s.lost_usd,
        "flights" => s.flights as f64,
        "flights_lost" => s.flights_lost as f64,
        "distance_km" => s.distance_km,
        "packs_bought" => s.packs_bought as f64,
        "mean_pack_flights" => s.mean_pack_flights?,
        _ => return None,
    })
}

/// The comparison of two simulated plans.
pub fn of_reports(a: &FleetReport, b: &FleetReport) -> Comparison {
    let headline = HEADLINE
        .iter()
        .map(|&metric| {
            let (x, y) = (figure(&a.summary, metric), figure(&b.summary, metric));
            let difference = x.zip(y).map(|(x, y)| y - x);
            HeadlineRow {
                metric,
                a: x,
                b: y,
                difference,
                change_pct: x
                    .zip(difference)
                    .filter(|(x, _)| *x != 0.0)
                    .map(|(x, d)| 100.0 * d / x.abs()),
            }
        })
        .collect();
    let years = a.per_year.len().max(b.per_year.len());
    let per_year = (0..years)
        .map(|i| {
            let (x, y) = (a.per_year.get(i), b.per_year.get(i));
            let (xc, yc) = (x.map(|r| r.cost_usd), y.map(|r| r.cost_usd));
            YearDiffRow {
                year: i as u32 + 1,
                a_cost_usd: xc,
                b_cost_usd: yc,
                cost_difference_usd: xc.zip(yc).map(|(x, y)| y - x),
                a_discounted_cost_usd: x.map(|r| r.discounted_cost_usd),
                b_discounted_cost_usd: y.map(|r| r.discounted_cost_usd),
                a_orders: x.map(|r| r.orders),
                b_orders: y.map(|r| r.orders),
                a_flights_lost: x.map(|r| r.flights_lost),
                b_flights_lost: y.map(|r| r.flights_lost),
            }
        })
        .collect();
    let warnings = a
        .warnings
        .iter()
        .map(|w| format!("plan A: {w}"))
        .chain(b.warnings.iter().map(|w| format!("plan B: {w}")))
        .collect();
    Comparison {
        headline,
        per_year,
        warnings,
    }
}

/// Simulates plans `a` and `b` (side by side) and compares them (module docs).
///
/// # Errors
/// What [`crate::simulate`] returns for either plan, the first plan's first.
pub fn compare(a: &FleetSpec, b: &FleetSpec) -> Result<Comparison, Error> {
    let (ra, rb) = rayon::join(|| crate::simulate(a), || crate::simulate(b));
    Ok(of_reports(&ra?, &rb?))
}

/// Plan B of `fleet compare --fleet a.toml --set KEY=VALUE …`: `spec` with each `KEY=VALUE` of
/// `sets` set — a dotted key path of the fleet file, `name[i]` for entry `i` of a list, the
/// value in TOML (a bare word is a string) — validated as a fleet file named `name`.
///
/// # Errors
/// A malformed `KEY=VALUE` (`invalid set: …`), or what [`FleetSpec::from_toml`] says of the
/// changed file. Plan B keeps plan A's run option [`FleetSpec::engine`].
pub fn with_sets(spec: &FleetSpec, sets: &[String], name: &str) -> Result<FleetSpec, Error> {
    let mut doc = toml::Value::try_from(spec).map_err(|e| Error::Internal(e.to_string()))?;
    put_uncertainty(&mut doc, spec)?;
    for set in sets {
        set_key(&mut doc, set)?;
    }
    let text = toml::to_string(&doc).map_err(|e| Error::Internal(e.to_string()))?;
    let mut b = FleetSpec::from_toml(&text, name).map_err(|e| wrong_type(&doc, sets, e))?;
    b.engine = spec.engine;
    Ok(b)
}

/// A `--set` value of the wrong type (`cost.lost_flight_usd=abc`) said in one line that names
/// the key, the value, and the unit and range the key accepts: those the fleet file's own
/// validation states when the key holds a value of the right type far out of range (a probe:
/// `f64::MAX` or `-1` for a number, `u32::MAX` or `i64::MAX` for a whole number), since the
/// parser's words (`invalid type: string "abc", expected f64`) have neither, and the place it
/// names is in the rewritten file, not the user's. Any other error is `e` unchanged.
fn wrong_type(doc: &toml::Value, sets: &[String], e: Error) -> Error {
    let Error::Config(ConfigError { message, .. }) = &e else {
        return e;
    };
    // the last set of a key is the one in the file
    let found = sets.iter().rev().find_map(|set| {
        let (key, _) = set.split_once('=')?;
        let key = key.trim();
        let rest = message.strip_prefix(&format!("{key}: invalid type: "))?;
        Some((set, key, rest))
    });
    let Some((set, key, rest)) = found else {
        return e;
    };
    let (got, wanted) = rest.split_once(", expected ").unwrap_or((rest, ""));
    let (takes, probes): (&str, &[&str]) = match wanted.trim() {
        "f64" | "f32" => ("a number", &["1.7976931348623157e308", "-1.0"]),
        "u32" | "u16" | "u8" => ("a whole number", &["4294967295"]),
        "u64" | "usize" | "i64" => ("a whole number", &["9223372036854775807"]),
        "a boolean" | "bool" => ("true or false", &[]),
        other => (other, &[]),
    };
    let accepted = probes
        .iter()
        .find_map(|p| range_of(doc, key, p))
        .unwrap_or_else(|| match wanted.trim() {
            "u32" => "a whole number from 0 to 4294967295".into(),
            "u64" | "usize" => format!("a whole number from 0 to {}", u64::MAX),
            _ => takes.to_string(),
        });
    Error::Invalid {
        field: "set".into(),
        message: format!(
            "{}: {got} where {key} takes {takes}: {accepted}",
            ea_io::clip(set)
        ),
    }
}

/// The unit and range of `key` as validation states them for the value `probe` in `doc` (plan
/// B with its sets): `expected a finite number from 0 to 10000000 (USD per flight)`; `None` when
/// that value passes or the message is about another key.
fn range_of(doc: &toml::Value, key: &str, probe: &str) -> Option<String> {
    let mut doc = doc.clone();
    set_key(&mut doc, &format!("{key}={probe}")).ok()?;
    let text = toml::to_string(&doc).ok()?;
    let Err(Error::Config(ConfigError { message, .. })) = FleetSpec::from_toml(&text, "probe")
    else {
        return None;
    };
    let m = message.strip_prefix("invalid ").unwrap_or(&message);
    let after = m.strip_prefix(key)?.trim_start().strip_prefix("= ")?;
    // the probe's number, then the unit (if any) and the range after `: `
    let after = after.split_once(' ').map_or("", |(_, r)| r);
    Some(match after.split_once(": ") {
        Some((unit, range)) if !unit.starts_with("expected") => format!("{range} ({unit})"),
        _ => after.to_string(),
    })
}

/// Writes `spec`'s `uncertainty` tables back into its document `doc` at the places a fleet file
/// holds them (`[aircraft]`, `[battery]`, `[pack]`, each `[[fade]]` by its name), since
/// `Serialize` leaves them out: plan B keeps plan A's uncertainty, and a `--set` may change it.
fn put_uncertainty(doc: &mut toml::Value, spec: &FleetSpec) -> Result<(), Error> {
    let echo = spec.uncertainty_tables();
    let internal = |e: toml::ser::Error| Error::Internal(e.to_string());
    let Some(root) = doc.as_table_mut() else {
        return Ok(());
    };
    for (key, table) in [
        ("aircraft", &echo.aircraft),
        ("battery", &echo.battery),
        ("pack", &echo.pack),
    ] {
        if let Some(t) = table {
            let v = toml::Value::try_from(t).map_err(internal)?;
            if let Some(at) = root
                .entry(key)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
            {
                at.insert("uncertainty".into(), v);
            }
        }
    }
    if let Some(fades) = root.get_mut("fade").and_then(toml::Value::as_array_mut) {
        for f in fades.iter_mut().filter_map(toml::Value::as_table_mut) {
            let name = f
                .get("name")
                .and_then(toml::Value::as_str)
                .map(str::to_owned);
            if let Some(t) = name.and_then(|n| echo.fade.get(&n)) {
                f.insert(
                    "uncertainty".into(),
                    toml::Value::try_from(t).map_err(internal)?,
                );
            }
        }
    }
    Ok(())
}

/// Sets `KEY=VALUE` in the fleet document `doc`: a dotted key
/// path, `name[i]` for entry `i` of a list, the value in TOML (a bare word is a string).
fn set_key(doc: &mut toml::Value, set: &str) -> Result<(), Error> {
    let bad = |why: String| Error::Invalid {
        field: "set".into(),
        message: format!(
            "{}: {why}; expected KEY=VALUE, e.g. cost.lost_flight_usd=5000",
            ea_io::clip(set)
        ),
    };
    let (key, value) = set.split_once('=').ok_or_else(|| bad("no =".into()))?;
    let value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.trim().to_string()),
    };
    let mut at = doc;
    let parts: Vec<&str> = key.trim().split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => {
                let i = rest
                    .strip_suffix(']')
                    .and_then(|x| x.parse::<usize>().ok())
                    .ok_or_else(|| bad(format!("{part}: an index is [0], [1], …")))?;
                (n, Some(i))
            }
            None => (*part, None),
        };
        if name.is_empty() {
            return Err(bad("an empty key".into()));
        }
        let table = at
            .as_table_mut()
            .ok_or_else(|| bad(format!("{name}: not inside a table")))?;
        let last = k + 1 == parts.len();
        if last && index.is_none() {
            table.insert(name.to_string(), value);
            return Ok(());
        }
        let next = table
            .entry(name.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        at = match index {
            Some(i) => {
                let arr = next
                    .as_array_mut()
                    .ok_or_else(|| bad(format!("{name} is not a list")))?;
                let len = arr.len();
                let el = arr
                    .get_mut(i)
                    .ok_or_else(|| bad(format!("{name}[{i}]: the list has {len} entries")))?;
                if last {
                    *el = value;
                    return Ok(());
                }
                el
            }
            None => next,
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set_err(set: &str) -> String {
        let a = FleetSpec::from_toml(crate::EXAMPLE_TOML, "a.toml").unwrap();
        with_sets(&a, &[set.to_string()], "b")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_set_value_of_the_wrong_type_names_key_value_unit_and_range() {
        assert_eq!(
            set_err("cost.lost_flight_usd=abc"),
            "invalid set: cost.lost_flight_usd=abc: string \"abc\" where cost.lost_flight_usd \
             takes a number: expected a finite number from 0 to 10000000 (USD per flight)"
        );
        assert_eq!(
            set_err("fleet.years=2.5"),
            "invalid set: fleet.years=2.5: floating point `2.5` where fleet.years takes a whole \
             number: expected a whole number of years in 1..=100"
        );
        assert_eq!(
            set_err("spares.lead_time_days=soon"),
            "invalid set: spares.lead_time_days=soon: string \"soon\" where \
             spares.lead_time_days takes a whole number: expected 0..=2920 (the horizon) (days)"
        );
        // a key set twice: the last value is the one named
        let a = FleetSpec::from_toml(crate::EXAMPLE_TOML, "a.toml").unwrap();
        let twice = ["fleet.years=3".to_string(), "fleet.years=x".to_string()];
        let e = with_sets(&a, &twice, "b").unwrap_err().to_string();
        assert!(
            e.starts_with("invalid set: fleet.years=x: string \"x\""),
            "{e}"
        );
        // a range error of a value of the right type stays the validation's own
        assert!(
            set_err("cost.lost_flight_usd=-5").contains(
                "invalid cost.lost_flight_usd = -5 USD per flight: expected a finite number \
                 from 0 to 10000000"
            ),
            "{}",
            set_err("cost.lost_flight_usd=-5")
        );
    }
}

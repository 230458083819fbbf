//! Property tests of the fleet file parser (audit 2, issue 18): random valid fleets parse;
//! random invalid ones (a value replaced by junk, a line dropped, an unknown key, the text cut
//! short) never panic and are refused as bad input in one line, at a line of the file, naming
//! a key path that exists in the file when the message names one.

use ea_fleet::{ErrorKind, FleetSpec};
use proptest::prelude::*;

/// A valid fleet: `routes` fixed-leg routes, `groups` groups, each flying every route.
fn fleet(
    years: u32,
    routes: usize,
    groups: usize,
    tails: u32,
    per_day: u32,
    spares: bool,
) -> String {
    let mut t = format!(
        "[battery]\ncapacity_ah = 80.0\nvoltage_v = 250.0\neol_soh = 0.8\n\n[[fade]]\nname = \
         \"lin\"\nlaw = \"linear\"\nalpha = 2.86e-5\ncalendar_per_sqrt_day = 0.001\n\n[fleet]\n\
         years = {years}\ndod_max = 0.5\nseed = 3\n\n"
    );
    for r in 0..routes {
        t.push_str(&format!(
            "[[route]]\nname = \"r{r}\"\nleg_km = {}\nspeed_kmh = {}\n\n",
            20 + 5 * r,
            110 + 10 * r
        ));
    }
    for g in 0..groups {
        let flights: Vec<String> = (0..routes)
            .map(|r| format!("{{ route = \"r{r}\", per_day = {per_day} }}"))
            .collect();
        t.push_str(&format!(
            "[[group]]\nname = \"g{g}\"\ntails = {tails}\nbattery = \"lin\"\nflights = [ {} ]\n\
             days_per_week = 6\nalpha_spread = 0.1\n\n",
            flights.join(", ")
        ));
    }
    if spares {
        // with the spares pool, a hover route of power segments and a group flying it
        t.push_str(
            "[[route]]\nname = \"lift\"\nmission = { kind = \"segments\", segment = [\n  { name = \
             \"up\", power_w = 50000.0, duration_s = 60.0 },\n  { name = \"down\", power_w = \
             30000.0, duration_s = 45.0 },\n] }\n\n[[group]]\nname = \"lifter\"\ntails = 1\n\
             battery = \"lin\"\nflights = [ { route = \"lift\", per_day = 2 } ]\n\n",
        );
        t.push_str("[spares]\ninitial = 1\nlead_time_days = 30\n\n");
    }
    t.push_str(
        "[cost]\npack_usd_per_kwh = 1500.0\nenergy_usd_per_kwh = 0.15\ncharge_efficiency = \
         0.9\nswap_usd = 500.0\nhourly_usd = 30.0\n",
    );
    t
}

const JUNK: &[&str] = &[
    "-1",
    "0",
    "1e308",
    "-1e308",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "\"x\"",
    "\"\"",
    "[1, 2]",
    "{}",
    "true",
    "99999999999999999999",
    "4294967296",
    "0.5",
    "-0.0",
    "\"a\\u0007b\"",
    "1.0e",
    "=",
];

/// How a valid fleet is spoiled.
#[derive(Debug, Clone)]
enum Spoil {
    /// The value of line `k` (of those with ` = `) replaced by `JUNK[j]`.
    Value(usize, usize),
    /// Line `k` dropped.
    Drop(usize),
    /// An unknown key after line `k`.
    Unknown(usize),
    /// The text cut at byte fraction `f`.
    Cut(f64),
    /// The name of line `k` (of those with `name = `) made 65 characters long.
    LongName(usize),
}

fn spoil() -> impl Strategy<Value = Spoil> {
    prop_oneof![
        4 => (any::<usize>(), 0..JUNK.len()).prop_map(|(k, j)| Spoil::Value(k, j)),
        1 => any::<usize>().prop_map(Spoil::Drop),
        1 => any::<usize>().prop_map(Spoil::Unknown),
        1 => (0.0f64..1.0).prop_map(Spoil::Cut),
        1 => any::<usize>().prop_map(Spoil::LongName),
    ]
}

fn apply(text: &str, s: &Spoil) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let pick = |k: usize, pred: &dyn Fn(&str) -> bool| -> Option<usize> {
        let idx: Vec<usize> = (0..lines.len()).filter(|&i| pred(lines[i])).collect();
        (!idx.is_empty()).then(|| idx[k % idx.len()])
    };
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    match *s {
        Spoil::Value(k, j) => {
            if let Some(i) = pick(k, &|l| l.contains(" = ") && !l.starts_with("flights")) {
                if lines[i].trim_start().starts_with('{') {
                    // a segment of an inline mission: spoil its power
                    let l = lines[i];
                    let a = l.find("power_w = ").map_or(0, |a| a + "power_w = ".len());
                    let b = a + l[a..].find(',').unwrap_or(0);
                    out[i] = format!("{}{}{}", &l[..a], JUNK[j], &l[b..]);
                } else {
                    let key = lines[i].split(" = ").next().unwrap_or("");
                    out[i] = format!("{key} = {}", JUNK[j]);
                }
            }
        }
        Spoil::Drop(k) => {
            if let Some(i) = pick(k, &|l| !l.trim().is_empty()) {
                out.remove(i);
            }
        }
        Spoil::Unknown(k) => {
            if let Some(i) = pick(k, &|l| l.contains(" = ")) {
                out.insert(i + 1, "colour = 3".into());
            }
        }
        Spoil::Cut(f) => {
            let mut n = (text.len() as f64 * f) as usize;
            while !text.is_char_boundary(n) {
                n -= 1;
            }
            return text[..n].to_string();
        }
        Spoil::LongName(k) => {
            if let Some(i) = pick(k, &|l| l.starts_with("name = ")) {
                out[i] = format!("name = \"{}\"", "n".repeat(65));
            }
        }
    }
    out.join("\n")
}

/// The key path a message names first, when it names one: `group[0].tails` in
/// `f.toml:3:1: group[0].tails = 0: …` or `f.toml:3:1: invalid cost.swap_usd = …`.
fn named_path(message: &str) -> Option<&str> {
    let rest = message.splitn(4, ':').nth(3)?.trim_start();
    let rest = rest.strip_prefix("invalid ").unwrap_or(rest);
    let path = rest.split([' ', ':']).next()?;
    let path_like = path
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "_.[]-".contains(c))
        && path.contains(['.', '['])
        || [
            "fleet", "route", "group", "spares", "cost", "fade", "battery", "aircraft", "pack",
        ]
        .contains(&path);
    path_like.then_some(path)
}

/// `text` as a TOML document, when it is one.
fn document(text: &str) -> Option<toml::Value> {
    toml::from_str::<toml::Table>(text)
        .ok()
        .map(toml::Value::Table)
}

/// Whether `path` (`group[1].flights[0].route`, `fade[lin].alpha`) names a key of `doc`.
fn resolves(doc: &toml::Value, path: &str) -> bool {
    let mut v = doc;
    for part in path.split('.') {
        let (key, rest) = part.split_once('[').unwrap_or((part, ""));
        let Some(next) = v.get(key) else {
            return false;
        };
        v = next;
        for ix in rest.split('[').filter(|s| !s.is_empty()) {
            let ix = ix.trim_end_matches(']');
            let Some(arr) = v.as_array() else {
                return false;
            };
            let el = match ix.parse::<usize>() {
                Ok(i) => arr.get(i),
                // a `[[fade]]` named by its name
                Err(_) => arr
                    .iter()
                    .find(|e| e.get("name").and_then(|n| n.as_str()) == Some(ix)),
            };
            let Some(el) = el else {
                return false;
            };
            v = el;
        }
    }
    true
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn valid_fleets_parse(
        years in 1u32..4, routes in 1usize..4, groups in 1usize..4, tails in 1u32..6,
        per_day in 1u32..5, spares in any::<bool>(),
    ) {
        let text = fleet(years, routes, groups, tails, per_day, spares);
        let spec = FleetSpec::from_toml(&text, "f.toml");
        prop_assert!(spec.is_ok(), "{:?}\n{text}", spec.err());
    }

    #[test]
    fn spoiled_fleets_are_one_line_bad_input_naming_a_key_of_the_file(
        years in 1u32..4, routes in 1usize..4, groups in 1usize..4, tails in 1u32..6,
        per_day in 0u32..5, spares in any::<bool>(), how in spoil(),
    ) {
        let text = apply(&fleet(years, routes, groups, tails, per_day, spares), &how);
        let Err(e) = FleetSpec::from_toml(&text, "f.toml") else {
            return Ok(());
        };
        prop_assert_eq!(e.kind(), ErrorKind::BadInput, "{}", e);
        let m = e.to_string();
        prop_assert!(!m.contains('\n'), "{m}");
        prop_assert!(m.chars().count() < 400, "{m}");
        prop_assert!(m.starts_with("f.toml:"), "{m}");
        let line: usize = m.split(':').nth(1).and_then(|l| l.parse().ok()).unwrap_or(0);
        prop_assert!(line >= 1 && line <= text.lines().count().max(1), "{m}\n{text}");
        if let (Some(path), Some(doc)) = (named_path(&m), document(&text)) {
            // a key that is required and missing: its table is in the file
            let missing = m.contains("is required") || m.contains("missing");
            let parent = path.rsplit_once('.').map_or(path, |(p, _)| p);
            prop_assert!(
                resolves(&doc, path) || (missing && resolves(&doc, parent)),
                "{path} is not a key of the file: {m}\n{text}"
            );
        }
    }
}

#[test]
fn messages_name_their_key_and_short_numbers() {
    let base = fleet(1, 1, 1, 2, 2, false);
    let e = FleetSpec::from_toml(&base.replace("years = 1", "years = 0.5"), "f.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "f.toml:13:9: fleet.years: invalid type: floating point `0.5`, expected u32"
    );
    assert_eq!(named_path(&e), Some("fleet.years"));
    let e = FleetSpec::from_toml(&base.replace("tails = 2", "tails = 1e308"), "f.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("group[0].tails: invalid type: floating point `1e308`"),
        "{e}"
    );
    let e = FleetSpec::from_toml(&base.replace("leg_km = 20", "leg_km = 1e308"), "f.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("invalid route[0].leg_km = 1e308 km"), "{e}");
    let with_lift = fleet(1, 1, 1, 2, 2, true);
    let e = FleetSpec::from_toml(
        &with_lift.replace("power_w = 30000.0", "power_w = -1"),
        "f.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("route[1].mission.segment[1].power_w"), "{e}");
    assert_eq!(named_path(&e), Some("route[1].mission.segment[1].power_w"));
    assert!(resolves(
        &document(&with_lift).unwrap(),
        "route[1].mission.segment[1].power_w"
    ));
    let doc = document(&base).unwrap();
    assert!(resolves(&doc, "group[0].flights[0].route"));
    assert!(resolves(&doc, "fade[lin].alpha"));
    assert!(!resolves(&doc, "group[1].tails"));
    assert!(!resolves(&doc, "spares.initial"));
}

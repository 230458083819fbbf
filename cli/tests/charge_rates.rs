//! `eaplan fleet optimize --charge-rate [--cv]` against the real binary (issue 20, item 4): the
//! table, the JSON key `charge_rates`, P(no flight lost) with `--draws` (absent and explained
//! without), and bad ranges refused with exit 2 in one line naming the flag, value, unit and
//! range.

mod common;
use common::{eaplan, ok, scratch_dir, usage_error};

/// The fleet fixtures of ea-fleet's tests (the air-taxi example and its variants).
#[path = "../../crates/ea-fleet/tests/common/mod.rs"]
mod fleet_fixtures;

use serde_json::Value;

/// The air-taxi fleet with an 8 h day, 5 min of ground time, a 2C charge on every route and the
/// city's short route at `per_day = "max"` (the README's turnaround fleet); `small`: 2 years
/// and 4 + 3 tails, to keep the debug tests short. Written to a scratch file `name`; its path.
fn taxi(name: &str, small: bool) -> String {
    taxi_worn(name, small, None)
}

/// [`taxi`], with the "nmc" law given the charge term `charge = { k, c_ref = 1 }` when `k` is
/// given.
fn taxi_worn(name: &str, small: bool, k: Option<f64>) -> String {
    let path = scratch_dir("charge-rates", name).join("taxi.toml");
    let t = fleet_fixtures::taxi_with(
        "operating_hours_per_day = 8.0",
        "ground_min = 5.0\ncharge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
    )
    .replace(
        "{ route = \"short\", per_day = 6 }",
        "{ route = \"short\", per_day = \"max\" }",
    );
    let mut t = if small {
        fleet_fixtures::small_taxi(&t)
    } else {
        t
    };
    if let Some(k) = k {
        t = t.replacen(
            "alpha = 1.0e-2\n",
            &format!("alpha = 1.0e-2\ncharge = {{ k = {k}, c_ref = 1.0 }}\n"),
            1,
        );
    }
    std::fs::write(&path, t).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn the_charge_table_and_json_with_and_without_draws() {
    let f = taxi("table", true);
    let table = ok(&[
        "fleet",
        "optimize",
        "--fleet",
        &f,
        "--charge-rate",
        "1..3:1",
    ]);
    assert!(table.starts_with("Lowest fleet cost, per route"), "{table}");
    for k in [
        "turnaround_min",
        "flights_per_day",
        "pack_life_flights",
        "packs_per_year",
    ] {
        assert!(table.contains(k), "{k}: {table}");
    }
    assert!(
        table.contains("p_no_flight_lost is absent: P(no flight lost) needs Monte Carlo draws")
    );
    let o = eaplan(&[
        "fleet",
        "optimize",
        "--fleet",
        &f,
        "--charge-rate",
        "1C..3C:1C",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["inputs"]["charge_rate"],
        serde_json::json!([1.0, 3.0, 1.0])
    );
    let c = &v["charge_rates"];
    assert_eq!(c["rows"].as_array().unwrap().len(), 9);
    assert_eq!(c["best"].as_array().unwrap().len(), 3);
    assert_eq!(c["objective"], "cost_per_km_usd");
    assert!(c["rows"][0].get("p_no_flight_lost").is_none());
    assert!(
        c["absent"]["p_no_flight_lost"]
            .as_str()
            .unwrap()
            .contains("--draws")
    );
    // every library warning (the long route's rates tie) is in the JSON and on stderr
    let err = String::from_utf8_lossy(&o.stderr);
    let ws = v["warnings"].as_array().unwrap();
    assert!(
        ws.iter().any(|w| w.as_str().unwrap().contains("ties with")),
        "{ws:?}"
    );
    for w in ws {
        assert!(err.contains(w.as_str().unwrap()), "{w}");
    }
    // with draws: a probability per row, in [0, 1], and no absent note
    let j = ok(&[
        "fleet",
        "optimize",
        "--fleet",
        &f,
        "--charge-rate",
        "2",
        "--draws",
        "4",
        "--seed",
        "3",
        "--format",
        "json",
    ]);
    let v: Value = serde_json::from_str(&j).unwrap();
    let rows = v["charge_rates"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        let p = r["p_no_flight_lost"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p), "{r}");
    }
    assert!(v["charge_rates"].get("absent").is_none());
    assert_eq!(v["inputs"]["draws"], 4);
}

#[test]
fn bad_charge_ranges_exit_2_in_one_line() {
    let f = taxi("bad", true);
    for (range, needle) in [
        (
            "0..3:0.25",
            "invalid charge_rate: range start 0 C: expected a value in 0.01..20 C",
        ),
        ("-1..3", "invalid charge_rate: range start -1 C"),
        ("0.5..3:0", "invalid charge_rate: range step 0 C"),
        ("0.5..3:0.001", "has 2501 points: at most 201"),
        ("fast", "range value fast is not a finite number in C"),
    ] {
        usage_error(
            &["fleet", "optimize", "--fleet", &f, "--charge-rate", range],
            needle,
        );
    }
    usage_error(
        &[
            "fleet",
            "optimize",
            "--fleet",
            &f,
            "--charge-rate",
            "1..2",
            "--cv",
            "4.0..4.2:0.05",
        ],
        "invalid cv: the fleet has no [pack]",
    );
    usage_error(
        &["fleet", "optimize", "--fleet", &f, "--cv", "4.0..4.2"],
        "--charge-rate",
    );
}

/// The README's charge-rate table (`<!-- charge-rate-table -->`): the full air-taxi fleet of
/// the turnaround table (8 h day, 5 min ground time, 2C on every route, the city's short route
/// at `per_day = "max"`), `fleet optimize --charge-rate 0.5..3:0.5`, its short-route rows; with
/// `k`, the "nmc" law carries the charge term `{ k, c_ref = 1 }`.
fn charge_rate_table(k: Option<f64>) -> String {
    let path = taxi_worn(if k.is_some() { "readme-worn" } else { "readme" }, false, k);
    let v: Value = serde_json::from_str(&ok(&[
        "fleet",
        "optimize",
        "--fleet",
        &path,
        "--charge-rate",
        "0.5..3:0.5",
        "--format",
        "json",
    ]))
    .unwrap();
    let mut s = String::from(
        "| short: charge rate, C | turnaround, min | short flights per day (fleet) | pack life, flights | packs per year | flights lost | cost per km, USD | battery | energy | aircraft-hours | lost flights |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let f = |r: &Value, k: &str, d: usize| format!("{:.d$}", r[k].as_f64().unwrap());
    for r in v["charge_rates"]["rows"].as_array().unwrap() {
        if r["route"] != "short" {
            continue;
        }
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r["c_rate"],
            f(r, "turnaround_min", 1),
            r["flights_per_day"],
            f(r, "pack_life_flights", 0),
            f(r, "packs_per_year", 1),
            r["lost_flights"],
            f(r, "cost_per_km_usd", 2),
            f(r, "battery_per_km_usd", 2),
            f(r, "energy_per_km_usd", 2),
            f(r, "aircraft_hours_per_km_usd", 2),
            f(r, "lost_flights_per_km_usd", 2),
        ));
    }
    s
}

#[test]
fn the_readme_charge_rate_table_is_what_the_binary_prints() {
    readme_table("charge-rate-table", None);
}

/// The README's second charge-rate table: the same fleet with the charge term at the upper end
/// of what the CMU cells allow (k = 0.006 + 2 × 0.024 = 0.054, c_ref = 1C).
#[test]
fn the_readme_charge_wear_table_is_what_the_binary_prints() {
    readme_table("charge-wear-table", Some(0.054));
}

fn readme_table(marker: &str, k: Option<f64>) {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let (a, b) = (
        format!("<!-- {marker} -->\n"),
        format!("<!-- /{marker} -->"),
    );
    let got = charge_rate_table(k);
    let start = readme
        .find(&a)
        .unwrap_or_else(|| panic!("README has no {marker}; the binary's:\n{got}"))
        + a.len();
    let end = readme[start..].find(&b).unwrap() + start;
    assert_eq!(
        &readme[start..end],
        got,
        "README table, then the binary's:\n{got}"
    );
}

//! `eaplan fleet simulate` with a turnaround (issue 20, item 4) against the real binary: the
//! turnaround table and JSON rows, `per_day = "max"`, and every bad value refused with exit 2
//! and one line naming the file:line, key, value, unit and range.

mod common;
use common::{eaplan, usage_error};
use std::path::PathBuf;

use serde_json::Value;

/// The fleet fixtures of ea-fleet's tests (the air-taxi example and its variants).
#[path = "../../crates/ea-fleet/tests/common/mod.rs"]
mod fleet_fixtures;
use fleet_fixtures::{air_taxi, taxi_with};

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-turnaround-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn ok(args: &[&str]) -> (String, String) {
    let o = eaplan(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (
        String::from_utf8(o.stdout).unwrap(),
        String::from_utf8(o.stderr).unwrap(),
    )
}

#[test]
fn the_turnaround_table_json_and_per_day_max() {
    let f = write(
        "max.toml",
        &taxi_with(
            "operating_hours_per_day = 8.0",
            "ground_min = 5.0\ncharge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
        )
        .replace(
            "{ route = \"short\", per_day = 6 }",
            "{ route = \"short\", per_day = \"max\" }",
        ),
    );
    let path = f.to_str().unwrap();
    let (json, err) = ok(&["fleet", "simulate", "--fleet", path, "--format", "json"]);
    let v: Value = serde_json::from_str(&json).unwrap();
    let rows = v["turnaround"].as_array().unwrap();
    let short = rows
        .iter()
        .find(|r| r["group"] == "city" && r["route"] == "short")
        .unwrap();
    assert_eq!(short["per_day_max"], true);
    let n = short["per_day"].as_u64().unwrap();
    assert!(n > 0);
    // the day holds the n flights, and not one more
    let day = short["day_h"].as_f64().unwrap();
    let cycle = short["cycle_min"].as_f64().unwrap();
    assert!(day <= 8.0 && day + cycle / 60.0 > 8.0, "{day} {cycle}");
    assert!(
        short["cv_min"].is_null(),
        "nominal pack: the CC phase alone"
    );
    let w = format!("per_day = \\\"max\\\" flies route \\\"short\\\" {n} times a day");
    assert!(json.contains(&w), "{json}");
    assert!(err.contains(&w.replace('\\', "")), "{err}");
    let (csv, _) = ok(&[
        "fleet",
        "simulate",
        "--fleet",
        path,
        "--format",
        "csv",
        "--table",
        "turnaround",
    ]);
    let head = csv.lines().next().unwrap();
    for k in [
        "group",
        "route",
        "per_day",
        "flight_min",
        "cc_min",
        "cv_min",
        "turnaround_min",
        "charge_min_eol",
        "turnaround_min_eol",
        "day_h",
    ] {
        assert!(head.split(',').any(|c| c == k), "{k}: {head}");
    }
    assert_eq!(csv.lines().count(), 1 + 4, "{csv}");
    // a fleet without a turnaround: no rows, no key
    let plain = write("plain.toml", &air_taxi());
    let (json, _) = ok(&[
        "fleet",
        "simulate",
        "--fleet",
        plain.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let v: Value = serde_json::from_str(&json).unwrap();
    assert!(v.get("turnaround").is_none());
}

#[test]
fn bad_turnaround_values_exit_2_in_one_line() {
    let cases = [
        (
            taxi_with("", "ground_min = -1.0"),
            "route[0].ground_min = -1 min: expected a finite number from 0 to 1440",
        ),
        (
            taxi_with("", "ground_min = nan"),
            "route[0].ground_min = NaN min",
        ),
        (
            taxi_with("operating_hours_per_day = 0.0", ""),
            "fleet.operating_hours_per_day = 0 h: expected a finite number in (0, 24]",
        ),
        (
            taxi_with("operating_hours_per_day = 1e308", ""),
            "fleet.operating_hours_per_day = 1e308 h",
        ),
        (
            taxi_with("", "charge = { c_rate = 50.0, cv_voltage_v = 4.2 }"),
            "route[0].charge.c_rate = 50 C: expected a finite number from 0.01 to 20",
        ),
        (
            taxi_with("operating_hours_per_day = 1.5", ""),
            "group[0].flights[1].per_day = 4: group \"city\" flies route \"medium\" 4 times a day",
        ),
        (
            air_taxi().replace(
                "{ route = \"short\", per_day = 6 }",
                "{ route = \"short\", per_day = \"most\" }",
            ),
            "\"max\"",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let f = write(&format!("bad{i}.toml"), text);
        let e = usage_error(&["fleet", "simulate", "--fleet", f.to_str().unwrap()], want);
        assert!(e.contains("bad") && e.contains(".toml:"), "{e}");
    }
}

/// The README's turnaround table (`<!-- turnaround-table -->`): the air-taxi fleet with an 8 h
/// operating day, 5 min of ground time besides the charge, a charge on every route and the
/// city's short route at `per_day = "max"`, run by the binary at four charge rates.
fn turnaround_table() -> String {
    let mut s = String::from(
        "| charge rate, C | short: charge, min (CC only) | short: turnaround, min | city: short flights per day (\"max\") | city: day, h | flights in 6 years | flights lost | cost per km, USD |\n|---|---|---|---|---|---|---|---|\n",
    );
    for c in ["0.5", "1", "2", "3"] {
        let text = taxi_with(
            "operating_hours_per_day = 8.0",
            &format!("ground_min = 5.0\ncharge = {{ c_rate = {c}, cv_voltage_v = 4.2 }}"),
        )
        .replace(
            "{ route = \"short\", per_day = 6 }",
            "{ route = \"short\", per_day = \"max\" }",
        );
        let f = write(&format!("readme-{c}.toml"), &text);
        let (json, _) = ok(&[
            "fleet",
            "simulate",
            "--fleet",
            f.to_str().unwrap(),
            "--format",
            "json",
        ]);
        let v: Value = serde_json::from_str(&json).unwrap();
        let row = v["turnaround"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["group"] == "city" && r["route"] == "short")
            .unwrap()
            .clone();
        let f1 = |x: &Value| format!("{:.1}", x.as_f64().unwrap());
        s.push_str(&format!(
            "| {c} | {} | {} | {} | {:.2} | {} | {} | {:.2} |\n",
            f1(&row["charge_min"]),
            f1(&row["turnaround_min"]),
            row["per_day"],
            row["day_h"].as_f64().unwrap(),
            v["summary"]["flights"],
            v["summary"]["flights_lost"],
            v["summary"]["cost_per_km_usd"].as_f64().unwrap(),
        ));
    }
    s
}

#[test]
fn the_readme_turnaround_table_is_what_the_binary_prints() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let (a, b) = ("<!-- turnaround-table -->\n", "<!-- /turnaround-table -->");
    let start = readme.find(a).expect("README has the turnaround table") + a.len();
    let end = readme[start..].find(b).unwrap() + start;
    let got = turnaround_table();
    assert_eq!(
        &readme[start..end],
        got,
        "README table, then the binary's:\n{got}"
    );
}

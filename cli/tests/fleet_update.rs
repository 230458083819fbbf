//! `eaplan fleet update` against the real binary (issue 21 §3): without checks it is `fleet
//! simulate` (same keys, byte for byte, with and without draws), a check that contradicts the
//! prior widens its tail's band, the JSON schema of the retirement rows is pinned, and every
//! kind of bad checks file is exit 2 with one line naming file:line.

mod common;
use common::{ok, scratch_dir, usage_error};
use std::path::PathBuf;

use serde_json::Value;

fn fleet() -> String {
    format!(
        "{}/../examples/fleet-air-taxi/fleet.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn checks(name: &str, text: &str) -> PathBuf {
    let p = scratch_dir("fleet-update", name).join("checks.csv");
    std::fs::write(&p, text).unwrap();
    p
}

/// `fleet update --fleet FLEET --checks CHECKS` and then `extra`: the arguments of every run.
fn update_args<'a>(fleet: &'a str, checks: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["fleet", "update", "--fleet", fleet, "--checks", checks];
    a.extend_from_slice(extra);
    a
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).unwrap()
}

/// Every key of `a` but `skip` equals `b`'s, byte for byte as JSON text.
fn same_keys(a: &Value, b: &Value, skip: &[&str], at_least: usize) {
    let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
    let mut shared = 0;
    for (k, v) in a {
        if skip.contains(&k.as_str()) {
            continue;
        }
        let w = b
            .get(k)
            .unwrap_or_else(|| panic!("{k} missing in fleet update"));
        assert_eq!(
            serde_json::to_string(v).unwrap(),
            serde_json::to_string(w).unwrap(),
            "{k}"
        );
        shared += 1;
    }
    assert!(shared >= at_least, "{shared} shared keys");
}

#[test]
fn without_checks_it_is_fleet_simulate() {
    let f = fleet();
    let empty = checks("empty", "tail,flights,soh\n");
    let e = empty.to_str().unwrap();
    let sim = json(&["fleet", "simulate", "--fleet", &f, "--format", "json"]);
    let upd = json(&update_args(&f, e, &["--format", "json"]));
    same_keys(&sim, &upd, &["command", "warnings"], 9);
    assert_eq!(upd["command"], "fleet update");
    assert_eq!(upd["update"]["checks"], 0);
    let rows = upd["retirement"].as_array().unwrap();
    assert_eq!(rows.len(), 40);
    // schema of a retirement row, pinned
    let keys: Vec<&str> = rows[0]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys,
        [
            "tail",
            "group",
            "pack",
            "checks",
            "last_check_flights",
            "last_check_soh",
            "factor_p10",
            "factor_p50",
            "factor_p90",
            "retire_flights_p10",
            "retire_flights_p50",
            "retire_flights_p90",
            "retire_day_p10",
            "retire_day_p50",
            "retire_day_p90"
        ]
    );
    assert!(rows[0]["last_check_flights"].is_null());
    // and with draws: the same bands
    let d = ["--draws", "3", "--seed", "7", "--format", "json"];
    let mut a = vec!["fleet", "simulate", "--fleet", &f];
    a.extend_from_slice(&d);
    let b = update_args(&f, e, &d);
    // schema_version, inputs, montecarlo, results
    same_keys(&json(&a), &json(&b), &["command", "warnings"], 4);
}

fn band(v: &Value, tail: &str) -> (f64, f64) {
    let r = v["retirement"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["tail"] == tail)
        .unwrap();
    let w = |a: &str, b: &str| (r[a].as_f64().unwrap() / r[b].as_f64().unwrap()).ln();
    (
        w("factor_p90", "factor_p10"),
        w("retire_flights_p90", "retire_flights_p10"),
    )
}

#[test]
fn a_check_that_contradicts_the_prior_widens_its_tails_band() {
    let f = fleet();
    // city-1 as the prior expects (factor 1), city-2 three times as fast
    let c = checks(
        "contra",
        "tail,flights,soh\ncity-1,300,0.95\ncity-2,300,0.86\n",
    );
    let v = json(&update_args(&f, c.to_str().unwrap(), &["--format", "json"]));
    let (agree, contra) = (band(&v, "city-1"), band(&v, "city-2"));
    assert!(contra.0 > agree.0, "factor band {contra:?} vs {agree:?}");
    assert!(contra.0 > 0.1, "never a point: {contra:?}");
    let w = v["warnings"].to_string();
    assert!(
        w.contains("contradict the fleet's prior") && w.contains("city-2"),
        "{w}"
    );
    // the contradicted tail retires earlier, the others keep their prior band
    let r = &v["retirement"].as_array().unwrap();
    let get = |t: &str, k: &str| {
        r.iter().find(|x| x["tail"] == t).unwrap()[k]
            .as_f64()
            .unwrap()
    };
    assert!(get("city-2", "retire_day_p50") < 0.6 * get("city-1", "retire_day_p50"));
    assert_eq!(get("city-4", "factor_p50"), 1.0);
}

#[test]
fn bad_checks_files_are_exit_2_with_one_line() {
    let f = fleet();
    let cases: [(&str, &str, &[&str], &str); 9] = [
        (
            "unknown",
            "tail,flights,soh\ncity-99,10,0.99\n",
            &[],
            "checks.csv:2: column tail: \"city-99\" is not a tail of the fleet",
        ),
        (
            "never-installed",
            "pack,flights,soh\ncity-1#40,10,0.99\n",
            &[],
            "checks.csv:2: column pack: \"city-1#40\": the fleet's plan never installs pack #40 on tail city-1",
        ),
        (
            "beyond-today",
            "tail,flights,soh\ncity-1,300,0.95\n",
            &["--today-day", "10"],
            "checks.csv:2: column flights: 300 flights: tail city-1 could have flown at most 100 flights by day 10",
        ),
        (
            "before-service",
            "tail,flights,soh\nregional-1,10,0.99\n",
            &["--today-day", "30"],
            "tail regional-1 could have flown at most 0 flights by day 30 (its schedule from day 366)",
        ),
        (
            "rising",
            "tail,flights,soh\ncity-1,100,0.95\ncity-1,200,0.99\n",
            &[],
            "checks.csv:3: tail city-1: SOH 0.99 at 200 flights rises above the earlier 0.95 by more than 3 x the check noise of 0.01",
        ),
        (
            "nan",
            "tail,flights,soh\ncity-1,100,NaN\n",
            &[],
            "checks.csv:2: column soh: NaN is not a finite number",
        ),
        ("empty", "", &[], "checks.csv: empty file"),
        (
            "date",
            "tail,date,soh\ncity-1,2026-01-01,0.9\n",
            &[],
            "checks.csv:2: column date: 2026-01-01: a date needs the fleet's start date: add start_date = \"YYYY-MM-DD\"",
        ),
        (
            "negative",
            "tail,flights,capacity_ah\ncity-1,-3,200\n",
            &[],
            "checks.csv:2: column flights: -3 flights is outside the accepted [0, 1e8] flights",
        ),
    ];
    for (name, text, extra, needle) in cases {
        let c = checks(name, text);
        let a = update_args(&f, c.to_str().unwrap(), extra);
        usage_error(&a, needle);
    }
    // more bytes than a checks file may hold: refused before it is read
    let big = scratch_dir("fleet-update", "big").join("checks.csv");
    let row = "city-1,1,0.99\n";
    let mut text = String::from("tail,flights,soh\n");
    text.push_str(&row.repeat((16 * 1024 * 1024) / row.len() + 10));
    std::fs::write(&big, text).unwrap();
    let refused = |path: &str, needle: &str| {
        usage_error(&update_args(&f, path, &[]), needle);
    };
    refused(big.to_str().unwrap(), "the checks file has 16777");
    let _ = std::fs::remove_file(&big);
    refused(
        "/nonexistent/checks.csv",
        "cannot read /nonexistent/checks.csv: no such file",
    );
}

/// The air-taxi fleet with `[fleet] start_date = "2027-03-01"` (its regional group enters
/// service on fleet day 366, 2028-02-29).
fn dated_fleet() -> PathBuf {
    let text = std::fs::read_to_string(fleet()).unwrap();
    let dated = text.replacen("[fleet]\n", "[fleet]\nstart_date = \"2027-03-01\"\n", 1);
    assert_ne!(text, dated);
    let p = scratch_dir("fleet-update", "dated").join("fleet.toml");
    std::fs::write(&p, dated).unwrap();
    p
}

#[test]
fn checks_by_date_are_placed_on_the_schedule_and_the_band_has_dates() {
    let f = dated_fleet();
    let f = f.to_str().unwrap();
    let run = |name: &str, text: &str, extra: &[&str]| {
        let c = checks(name, text);
        let mut a = update_args(f, c.to_str().unwrap(), &["--format", "json"]);
        a.extend_from_slice(extra);
        json(&a)
    };
    let by_date = run("by-date", "tail,date,soh\ncity-1,2027-03-30,0.97\n", &[]);
    assert_eq!(by_date["update"]["today_day"], 30);
    assert_eq!(by_date["update"]["today_date"], "2027-03-30");
    let rows = by_date["retirement"].as_array().unwrap();
    let keys: Vec<&str> = rows[0]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys[12..],
        [
            "retire_day_p10",
            "retire_day_p50",
            "retire_day_p90",
            "retire_date_p10",
            "retire_date_p50",
            "retire_date_p90"
        ]
    );
    let flown = rows[0]["last_check_flights"].as_f64().unwrap();
    assert!(flown > 0.0);
    // the same check by its flights: the same rows
    let by_flights = run(
        "by-flights",
        &format!("tail,flights,soh\ncity-1,{flown},0.97\n"),
        &[],
    );
    assert_eq!(by_flights["retirement"], by_date["retirement"]);
    // today as a date; a row with both agreeing
    let both = run(
        "both",
        &format!("tail,flights,date,soh\ncity-1,{flown},2027-03-30,0.97\n"),
        &["--today", "2027-04-01"],
    );
    assert_eq!(both["update"]["today_day"], 32);
    // a date is a real date of the horizon
    for r in rows {
        for q in ["p10", "p50", "p90"] {
            let d = &r[format!("retire_date_{q}")];
            let day = &r[format!("retire_day_{q}")];
            assert_eq!(d.is_null(), day.is_null(), "{r}");
            if let Some(d) = d.as_str() {
                assert!(d.len() == 10 && ("2027".."2034").contains(&&d[..4]), "{d}");
            }
        }
    }
    // the table says today's date
    let c = checks("table", "tail,date,soh\ncity-1,2027-03-30,0.97\n");
    let t = ok(&update_args(f, c.to_str().unwrap(), &[]));
    assert!(
        t.contains("today: fleet day 30, 2027-03-30") && t.contains("retire_date_p50"),
        "{t}"
    );
}

#[test]
fn a_replacement_packs_checks_count_from_its_install_on_the_plans_calendar() {
    let f = dated_fleet();
    let f = f.to_str().unwrap();
    let sim = json(&["fleet", "simulate", "--fleet", f, "--format", "json"]);
    let second = sim["packs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["pack"] == "city-1#2")
        .unwrap()
        .clone();
    let d0 = second["installed_day"].as_u64().unwrap();
    assert!(d0 > 100, "{second}");
    let date_of = |d: u64| {
        // fleet day 1 is 2027-03-01
        let z = ea_io::date::parse_date("2027-03-01").unwrap() + d as i64 - 1;
        ea_io::date::format_date(z)
    };
    // a fast-fading second pack, checked 60 days after its install
    let text = format!("pack,date,soh\ncity-1#2,{},0.9\n", date_of(d0 + 60));
    let c = checks("second", &text);
    let v = json(&update_args(f, c.to_str().unwrap(), &["--format", "json"]));
    let r = v["retirement"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["tail"] == "city-1")
        .unwrap();
    assert_eq!(r["pack"], "city-1#2");
    assert_eq!(r["checks"], 1);
    let n = r["last_check_flights"].as_f64().unwrap();
    // its own flights since the install: about 60 days of 10 a day, not the tail's ~2,000
    assert!(n > 300.0 && n <= 610.0, "{r}");
    assert!(r["factor_p50"].as_f64().unwrap() > 1.0, "{r}");
    assert!(r["retire_day_p50"].as_u64().unwrap() > d0 + 60, "{r}");
    // dated before its install: exit 2, one line naming the line, the value and the range
    let early = checks(
        "second-early",
        &format!("pack,date,soh\ncity-1#2,{},0.99\n", date_of(d0 - 1)),
    );
    usage_error(
        &update_args(f, early.to_str().unwrap(), &[]),
        &format!(
            "checks.csv:2: column date: {} is before pack city-1#2 is installed (fleet day {d0}, {}",
            date_of(d0 - 1),
            date_of(d0)
        ),
    );
}

#[test]
fn bad_dates_are_exit_2_with_one_line() {
    let f = dated_fleet();
    let f = f.to_str().unwrap();
    let plain = fleet();
    let cases: [(&str, &str, &str, &[&str], &str); 8] = [
        (
            "before-service",
            f,
            "tail,date,soh\nregional-1,2028-02-28,0.99\n",
            &[],
            "checks.csv:2: column date: 2028-02-28 is before tail regional-1 enters service (group regional flies from 2028-02-29, fleet day 366)",
        ),
        (
            "after-today",
            f,
            "tail,date,soh\ncity-1,2027-04-10,0.97\n",
            &["--today", "2027-04-01"],
            "checks.csv:2: column date: 2027-04-10 (fleet day 41) is after today (2027-04-01, fleet day 32)",
        ),
        (
            "after-horizon",
            f,
            "tail,date,soh\ncity-1,2040-01-01,0.97\n",
            &[],
            "checks.csv:2: column date: 2040-01-01 (fleet day 4690) is after the end of the horizon",
        ),
        (
            "malformed",
            f,
            "tail,date,soh\ncity-1,2027-02-29,0.97\n",
            &[],
            "checks.csv:2: column date: \"2027-02-29\": day 29 is not in 1 … 28",
        ),
        (
            "disagree",
            f,
            "tail,flights,date,soh\ncity-1,5000,2027-03-30,0.97\n",
            &[],
            "checks.csv:2: column flights: 5000 flights on 2027-03-30 (fleet day 30): tail city-1's schedule had flown",
        ),
        (
            "today-outside",
            f,
            "tail,flights,soh\n",
            &["--today", "2027-02-28"],
            "today: 2027-02-28 is fleet day 0: expected a date from 2027-03-01 to 2033-02-26",
        ),
        (
            "today-undated",
            &plain,
            "tail,flights,soh\n",
            &["--today", "2027-03-30"],
            "a date needs the fleet's start date: add start_date",
        ),
        (
            "today-twice",
            f,
            "tail,flights,soh\n",
            &["--today", "2027-03-30", "--today-day", "3"],
            "give today as a fleet day or as a date, not both",
        ),
    ];
    for (name, fleet, text, extra, needle) in cases {
        let c = checks(name, text);
        let a = update_args(fleet, c.to_str().unwrap(), extra);
        usage_error(&a, needle);
    }
    // a bad start date is the fleet file's error
    let text = std::fs::read_to_string(fleet()).unwrap();
    let bad = scratch_dir("fleet-update", "bad-start").join("fleet.toml");
    std::fs::write(
        &bad,
        text.replacen("[fleet]\n", "[fleet]\nstart_date = \"2027-13-01\"\n", 1),
    )
    .unwrap();
    let c = checks("bad-start-checks", "tail,flights,soh\n");
    usage_error(
        &update_args(bad.to_str().unwrap(), c.to_str().unwrap(), &[]),
        "start_date",
    );
}

#[test]
fn the_rotation_table_in_json_csv_and_table() {
    let f = fleet();
    let c = checks(
        "rotate",
        "tail,flights,soh\ncity-2,300,0.90\ncity-5,300,0.88\nregional-3,200,0.99\n",
    );
    let c = c.to_str().unwrap();
    let v = json(&update_args(&f, c, &["--format", "json"]));
    let rows = v["rotations"].as_array().unwrap();
    assert!(!rows.is_empty(), "{}", v["rotations_note"]);
    let keys: Vec<&str> = rows[0]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        keys,
        [
            "tail_from",
            "group_from",
            "factor_from",
            "tail_to",
            "group_to",
            "factor_to",
            "stress_from_per_day",
            "stress_to_per_day",
            "battery_cost_usd",
            "battery_cost_rotated_usd",
            "saving_usd"
        ]
    );
    assert!(rows.iter().all(|r| r["saving_usd"].as_f64().unwrap() > 0.0));
    assert!(
        v["rotations_note"]
            .as_str()
            .unwrap()
            .contains("candidate swap(s)")
    );
    let csv = ok(&update_args(
        &f,
        c,
        &["--format", "csv", "--table", "rotations"],
    ));
    assert!(csv.starts_with("tail_from,group_from,"), "{csv}");
    assert_eq!(csv.lines().count(), rows.len() + 1);
    let table = ok(&update_args(&f, c, &[]));
    assert!(
        table.contains("Rotations (rule:") && table.contains("saving_usd"),
        "{table}"
    );
    // without checks: empty, and the note says why
    let empty = checks("rotate-none", "tail,flights,soh\n");
    let e = empty.to_str().unwrap();
    let v = json(&update_args(&f, e, &["--format", "json"]));
    assert_eq!(v["rotations"], serde_json::json!([]));
    assert!(
        v["rotations_note"]
            .as_str()
            .unwrap()
            .starts_with("no rotation: no checked pack")
    );
}

#[test]
fn the_inputs_echo_the_fleets_uncertainty_tables() {
    let text = std::fs::read_to_string(fleet()).unwrap();
    let with = text.replacen(
        "calendar_per_sqrt_day = 0.001\n",
        "calendar_per_sqrt_day = 0.001\n\n[fade.uncertainty]\nlog_covariance = [[0.04]]\n",
        1,
    );
    assert_ne!(text, with);
    let p = scratch_dir("fleet-update", "uncertain-fleet").join("fleet.toml");
    std::fs::write(&p, with).unwrap();
    let f = p.to_str().unwrap();
    let c = checks("uncertain", "tail,flights,soh\ncity-1,300,0.93\n");
    let c = c.to_str().unwrap();
    let want = serde_json::json!({"fade": {"nmc": {"log_covariance": [[0.04]]}}});
    let sim = json(&["fleet", "simulate", "--fleet", f, "--format", "json"]);
    assert_eq!(sim["inputs"]["uncertainty"], want, "{}", sim["inputs"]);
    let upd = json(&update_args(f, c, &["--format", "json"]));
    assert_eq!(upd["inputs"]["uncertainty"], want);
    let drawn = json(&update_args(f, c, &["--draws", "2", "--format", "json"]));
    assert_eq!(drawn["inputs"]["fleet"]["uncertainty"], want);
    let drawn = json(&[
        "fleet", "simulate", "--fleet", f, "--draws", "2", "--format", "json",
    ]);
    assert_eq!(drawn["inputs"]["fleet"]["uncertainty"], want);
    // a fleet without tables: an empty object, the key always there
    let plain = json(&["fleet", "simulate", "--fleet", &fleet(), "--format", "json"]);
    assert_eq!(plain["inputs"]["uncertainty"], serde_json::json!({}));
}

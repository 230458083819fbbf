//! `eaplan fleet init|simulate|optimize` against the real binary.

mod common;
use common::{eaplan, fails};
use std::path::PathBuf;

use serde_json::Value;

fn ok(args: &[&str]) -> String {
    let o = eaplan(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-fleet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// `fleet init > f.toml`, written to a temporary file.
fn init_file(name: &str) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, ok(&["fleet", "init"])).unwrap();
    p
}

#[test]
fn init_then_simulate_answers_in_words() {
    let f = init_file("init.toml");
    let out = ok(&["fleet", "simulate", "--fleet", f.to_str().unwrap()]);
    let first = out.lines().next().unwrap();
    assert!(
        first.starts_with("Over 8 years the fleet of 18 tails flies "),
        "{first}"
    );
    assert!(first.contains("packs: 18 at day 1, 2 spares"), "{first}");
    assert!(out.contains("lost to stock-outs"), "{out}");
    assert!(out.contains("Cost per km: "), "{out}");
    assert!(out.contains("(battery "), "{out}");
    assert!(out.contains("Mean pack life: "), "{out}");
    // The years table: 8 rows.
    let header = out.lines().find(|l| l.starts_with("year")).unwrap();
    let start = out.lines().position(|l| l == header).unwrap();
    assert_eq!(out.lines().count() - start - 2, 8);
}

#[test]
fn simulate_json_keys_are_pinned() {
    let f = init_file("json.toml");
    let v: Value = serde_json::from_str(&ok(&[
        "fleet",
        "simulate",
        "--fleet",
        f.to_str().unwrap(),
        "--format",
        "json",
    ]))
    .unwrap();
    assert_eq!(v["schema_version"], 1);
    let keys = |v: &Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    assert_eq!(
        keys(&v),
        [
            "schema_version",
            "command",
            "inputs",
            "summary",
            "cost_split",
            "per_year",
            "groups",
            "routes",
            "packs",
            "tails",
            "warnings"
        ]
    );
    assert_eq!(v["warnings"], serde_json::json!([]));
    assert_eq!(
        keys(&v["summary"]),
        [
            "tails",
            "days",
            "flights",
            "flights_lost",
            "distance_km",
            "flight_hours",
            "packs_bought",
            "replacements",
            "energy_kwh",
            "cost_usd",
            "lost_usd",
            "residual_value_usd",
            "cost_per_km_usd",
            "cost_per_flight_usd",
            "cost_per_flight_hour_usd",
            "npv_usd",
            "annualised_cost_usd",
            "annualised_cost_per_km_usd",
            "mean_pack_flights",
            "mean_pack_days"
        ]
    );
    assert_eq!(
        keys(&v["per_year"][0]),
        [
            "year",
            "flights",
            "flights_lost",
            "distance_km",
            "replacements",
            "orders",
            "deliveries",
            "retirements",
            "mean_soh_end",
            "min_soh_end",
            "capex_usd",
            "opex_usd",
            "lost_usd",
            "cost_usd",
            "discounted_cost_usd",
            "installs",
            "lost_flights"
        ]
    );
    assert_eq!(
        keys(&v["groups"][0]),
        [
            "group",
            "battery",
            "tails",
            "flights",
            "flights_lost",
            "distance_km",
            "flight_hours",
            "packs_bought",
            "cost_usd",
            "residual_value_usd",
            "cost_per_km_usd",
            "cost_per_flight_usd",
            "cost_per_flight_hour_usd"
        ]
    );
    assert_eq!(
        keys(&v["routes"][0]),
        [
            "route",
            "flights",
            "distance_km",
            "flight_hours",
            "energy_kwh",
            "net_cost_usd",
            "cost_per_km_usd",
            "cost_per_flight_usd",
            "cost_per_flight_hour_usd"
        ]
    );
    assert_eq!(
        keys(&v["packs"][0]),
        [
            "pack",
            "tail",
            "installed_day",
            "retired_day",
            "flights",
            "end_reason",
            "final_soh",
            "installed_soh"
        ]
    );
    assert_eq!(
        keys(&v["tails"][0]),
        [
            "tail",
            "group",
            "flights",
            "flights_lost",
            "replacements",
            "final_soh"
        ]
    );
    assert_eq!(v["summary"]["tails"], 18);
    assert_eq!(v["summary"]["days"], 8 * 365);
    assert_eq!(v["tails"][0]["tail"], "shuttle-1");
    assert_eq!(v["tails"][17]["tail"], "charter-6");
    // retired_day is null exactly for the packs still in service.
    // A retired pack retires on or after the day it was installed, within the horizon.
    for p in v["packs"].as_array().unwrap() {
        assert_eq!(
            p["retired_day"].is_null(),
            p["end_reason"] == "in-service",
            "{p}"
        );
        if let Some(d) = p["retired_day"].as_u64() {
            let installed = p["installed_day"].as_u64().unwrap();
            assert!(d >= installed && d <= 8 * 365, "{p}");
        }
    }
    let s = &v["summary"];
    let lhs = s["cost_per_km_usd"].as_f64().unwrap();
    let rhs = (s["cost_usd"].as_f64().unwrap() - s["residual_value_usd"].as_f64().unwrap())
        / s["distance_km"].as_f64().unwrap();
    assert!((lhs / rhs - 1.0).abs() < 1e-12);
}

#[test]
fn simulate_tables_csv_and_plot() {
    let f = init_file("tables.toml");
    let fs = f.to_str().unwrap();
    let packs = ok(&[
        "fleet", "simulate", "--fleet", fs, "--format", "csv", "--table", "packs",
    ]);
    assert!(packs.starts_with(
        "pack,tail,installed_day,retired_day,flights,end_reason,final_soh,installed_soh\nshuttle-1#1,shuttle-1,1,"
    ));
    let tails = ok(&[
        "fleet", "simulate", "--fleet", fs, "--format", "csv", "--table", "tails",
    ]);
    assert_eq!(tails.lines().count(), 1 + 18);
    let svg = tmp("fleet.svg");
    ok(&[
        "fleet",
        "simulate",
        "--fleet",
        fs,
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("State of health per group"));
    assert!(text.contains("Packs per quarter"));
    assert!(text.contains("Spares on the shelf and tails grounded"));
}

#[test]
fn optimize_says_which_speed_and_battery_and_the_saving() {
    let f = init_file("opt.toml");
    let fs = f.to_str().unwrap();
    let v: Value = serde_json::from_str(&ok(&[
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--speed",
        "100..160:10",
        "--format",
        "json",
    ]))
    .unwrap();
    let routes = v["routes"].as_array().unwrap();
    assert_eq!(routes.len(), 2);
    for r in routes {
        let keys: Vec<&String> = r.as_object().unwrap().keys().collect();
        assert_eq!(
            keys,
            [
                "route",
                "mission",
                "optimised",
                "speed_kmh",
                "best_speed_kmh",
                "cost_per_km_usd",
                "best_cost_per_km_usd"
            ]
        );
        assert_eq!(r["mission"], "fixed-leg");
        let best = r["best_speed_kmh"].as_f64().unwrap();
        assert!((100.0..=160.0).contains(&best), "{r}");
        assert!(r["best_cost_per_km_usd"].as_f64() <= r["cost_per_km_usd"].as_f64());
    }
    let groups = v["groups"].as_array().unwrap();
    assert_eq!(groups[0]["group"], "shuttle");
    assert!(groups[0]["best_battery"].is_string());
    assert!(v["saving_usd_per_km"].as_f64().unwrap() >= 0.0);
    let table = ok(&["fleet", "optimize", "--fleet", fs, "--speed", "100..160:10"]);
    assert!(
        table.starts_with("Lowest fleet cost per km: fly hop at "),
        "{table}"
    );
}

#[test]
fn bad_fleet_files_are_one_line_errors_with_exit_2() {
    let text = ok(&["fleet", "init"]);
    let cases = [
        (
            "battery = \"sqrt\"",
            "battery = \"sqrtt\"",
            "unknown battery",
        ),
        (
            "leg_km = 30.0",
            "leg_km = 30.0\nlength = 3",
            "unknown field `length`",
        ),
        (
            "{ route = \"city\", per_day = 3 }",
            "{ route = \"town\", per_day = 3 }",
            "unknown route",
        ),
        ("leg_km = 50.0", "leg_km = 500.0", "cannot fly"),
    ];
    for (i, (from, to, want)) in cases.iter().enumerate() {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let p = tmp(&format!("bad{i}.toml"));
        std::fs::write(&p, &bad).unwrap();
        let (code, err) = fails(&["fleet", "simulate", "--fleet", p.to_str().unwrap()]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(want), "{err}");
        assert!(err.contains(&format!("{}:", p.display())), "{err}");
    }
    let (code, err) = fails(&["fleet", "simulate", "--fleet", "/nonexistent/f.toml"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("cannot read /nonexistent/f.toml: no such file"),
        "{err}"
    );
    let f = init_file("badopt.toml");
    let (code, err) = fails(&[
        "fleet",
        "optimize",
        "--fleet",
        f.to_str().unwrap(),
        "--batteries",
        "lead-acid",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown battery \"lead-acid\""), "{err}");
}

/// The one-tail VAH01 fleet of ea-fleet's tests (`vah01_fleet`, `vah01_route`).
#[path = "../../crates/ea-fleet/tests/common/mod.rs"]
mod vah01;

/// The VAH01 protocol (examples/evtol-vtc6) as a one-tail fleet of 4 years on a segment route;
/// `extra` goes into the route table.
fn segment_fleet(name: &str, extra: &str) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, vah01::vah01_fleet(4, &vah01::vah01_route(extra))).unwrap();
    p
}

#[test]
fn segment_routes_fly_and_optimize_leaves_them_as_defined() {
    let f = segment_fleet("seg.toml", "");
    let fs = f.to_str().unwrap();
    let v: Value = serde_json::from_str(&ok(&[
        "fleet", "simulate", "--fleet", fs, "--format", "json",
    ]))
    .unwrap();
    let packs = v["packs"].as_array().unwrap();
    assert_eq!(packs[0]["end_reason"], "voltage-cutoff", "{}", packs[0]);
    // 0 km: no cost per km to minimise (audit 2, G1)
    let (code, err) = fails(&["fleet", "optimize", "--fleet", fs]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("this fleet flies 0 km"), "{err}");
    // beside fixed legs (the example fleet), a segment route is flown as the file defines it
    let mixed = tmp("mixed.toml");
    std::fs::write(
        &mixed,
        ok(&["fleet", "init"]).replace(
            "[spares]",
            "[[route]]\nname = \"lift\"\nmission = { kind = \"segments\", segment = [ { name = \
             \"hover\", power_w = 50000.0, duration_s = 60.0 } ] }\n\n[[group]]\nname = \
             \"lifter\"\ntails = 2\nbattery = \"sqrt\"\nflights = [ { route = \"lift\", \
             per_day = 4 } ]\n\n[spares]",
        ),
    )
    .unwrap();
    let out = ok(&[
        "fleet",
        "optimize",
        "--fleet",
        mixed.to_str().unwrap(),
        "--speed",
        "110..150:20",
        "--batteries",
        "sqrt",
    ]);
    assert!(
        out.contains(
            "lift as in the file (a segment mission without a cruise distance: not optimised)"
        ),
        "{out}"
    );
    let bad = segment_fleet("seg-bad.toml", "leg_km = 5.0\nspeed_kmh = 90.0\n");
    let (code, err) = fails(&["fleet", "simulate", "--fleet", bad.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("route[0].mission: route \"vah01\" has both leg_km and mission"),
        "{err}"
    );
}

/// The packs of `fleet simulate --format json` of `file` (with `extra` flags), and the engine
/// its `inputs` names.
fn packs_of(file: &str, extra: &[&str]) -> (Vec<Value>, Value) {
    let mut args = vec!["fleet", "simulate", "--fleet", file, "--format", "json"];
    args.extend_from_slice(extra);
    let v: Value = serde_json::from_str(&ok(&args)).unwrap();
    (
        v["packs"].as_array().unwrap().clone(),
        v["inputs"]["engine"].clone(),
    )
}

/// The default engine (jumps) against `--exact`, through the CLI, on the README's air-taxi
/// example and `examples/fleet-chargers` (the bound of `ea_fleet::Engine`): the same packs of
/// the same tails, each ended for the same reason; each retired pack's life within ±1 flight
/// and its retirement within a day per pack before it on its tail (a stop one flight later can
/// fall on the next day and delay what follows), and so its installation.
#[test]
fn the_default_engine_keeps_every_pack_within_one_flight_of_exact() {
    for example in ["fleet-air-taxi", "fleet-chargers"] {
        let file = format!(
            "{}/../examples/{example}/fleet.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let (jumps, engine) = packs_of(&file, &[]);
        assert_eq!(engine, "jumps", "{example}");
        let (exact, engine) = packs_of(&file, &["--exact"]);
        assert_eq!(engine, "exact", "{example}");
        assert_eq!(jumps.len(), exact.len(), "{example}: pack count");
        assert!(
            exact.iter().any(|p| !p["retired_day"].is_null()),
            "{example}: packs retire"
        );
        let mut before = 0;
        let mut moved = 0;
        for (k, (a, b)) in jumps.iter().zip(&exact).enumerate() {
            let ctx = format!("{example}: {a} vs {b}");
            assert_eq!(
                (&a["tail"], &a["end_reason"]),
                (&b["tail"], &b["end_reason"]),
                "{ctx}"
            );
            before = if k > 0 && exact[k - 1]["tail"] == b["tail"] {
                before + 1
            } else {
                0
            };
            let day = |p: &Value, key: &str| p[key].as_u64();
            let drift = before as u64;
            let inst = day(a, "installed_day")
                .unwrap()
                .abs_diff(day(b, "installed_day").unwrap());
            assert!(inst <= drift, "{ctx}");
            let flights = a["flights"]
                .as_u64()
                .unwrap()
                .abs_diff(b["flights"].as_u64().unwrap());
            moved += usize::from(flights > 0);
            match (day(a, "retired_day"), day(b, "retired_day")) {
                (Some(x), Some(y)) => {
                    assert!(flights <= 1, "{ctx}");
                    assert!(x.abs_diff(y) <= drift + 1, "{ctx}");
                }
                (x, y) => assert_eq!(x, y, "{ctx}"),
            }
        }
        eprintln!("{example}: {moved} of {} packs moved", exact.len());
    }
}

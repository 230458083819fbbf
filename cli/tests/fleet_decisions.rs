//! `eaplan fleet` decisions (issue 19) against the real binary: battery types, the price of a
//! lost flight, the years' books, the groups and routes tables, "none" as none.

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

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eaplan-fleet19-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn example() -> String {
    ok(&["fleet", "init"])
}

#[test]
fn fleet_tables_of_groups_routes_and_years() {
    let f = write(
        "tables.toml",
        &example().replace(
            "[cost]\n",
            "[cost]\nlost_flight_usd = 400.0\ndiscount_rate = 0.07\n",
        ),
    );
    let fs = f.to_str().unwrap();
    let csv = ok(&[
        "fleet", "simulate", "--fleet", fs, "--format", "csv", "--table", "groups",
    ]);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "group,battery,tails,flights,flights_lost,distance_km,flight_hours,packs_bought,cost_usd,\
         residual_value_usd,cost_per_km_usd,cost_per_flight_usd,cost_per_flight_hour_usd"
    );
    assert!(
        lines.next().unwrap().starts_with("shuttle,sqrt,12,"),
        "{csv}"
    );
    let csv = ok(&[
        "fleet", "simulate", "--fleet", fs, "--format", "csv", "--table", "routes",
    ]);
    assert!(csv.starts_with("route,flights,distance_km,"), "{csv}");
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let table = ok(&["fleet", "simulate", "--fleet", fs, "--table", "years"]);
    for col in [
        "orders",
        "deliveries",
        "retirements",
        "capex_usd",
        "opex_usd",
        "lost_usd",
        "discounted_cost_usd",
    ] {
        assert!(table.contains(col), "{col}: {table}");
    }
    assert!(
        table.contains("At a discount rate of 7 % a year: NPV "),
        "{table}"
    );
    assert!(table.contains("The lost flights cost "), "{table}");
    // JSON: the groups' costs add up to the summary's
    let v: Value = serde_json::from_str(&ok(&[
        "fleet", "simulate", "--fleet", fs, "--format", "json",
    ]))
    .unwrap();
    let sum: f64 = v["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["cost_usd"].as_f64().unwrap())
        .sum();
    let total = v["summary"]["cost_usd"].as_f64().unwrap();
    assert!((sum / total - 1.0).abs() < 1e-9, "{sum} vs {total}");
    assert!(v["summary"]["npv_usd"].as_f64().unwrap() < total);
}

#[test]
fn fleet_none_is_null_in_json_and_empty_in_csv() {
    // one year: no pack reaches its end of life
    let f = write("short.toml", &example().replace("years = 8 ", "years = 1 "));
    let fs = f.to_str().unwrap();
    let o = eaplan(&["fleet", "simulate", "--fleet", fs, "--format", "json"]);
    assert!(o.status.success());
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["summary"]["mean_pack_flights"].is_null(),
        "{}",
        v["summary"]
    );
    assert!(v["summary"]["mean_pack_days"].is_null());
    let warnings = v["warnings"].to_string();
    assert!(warnings.contains("no pack retired"), "{warnings}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning: no pack retired"));
    assert!(v["packs"][0]["retired_day"].is_null());
    let csv = ok(&[
        "fleet", "simulate", "--fleet", fs, "--format", "csv", "--table", "packs",
    ]);
    let row = csv.lines().nth(1).unwrap();
    // pack,tail,installed_day,retired_day,flights,...: the retirement day is empty, not 0
    assert_eq!(row.split(',').nth(3), Some(""), "{row}");
    let table = ok(&["fleet", "simulate", "--fleet", fs]);
    assert!(
        table.contains("No pack reaches its end of life within the horizon."),
        "{table}"
    );
}

#[test]
fn fleet_bad_product_and_money_keys_exit_2_in_one_line() {
    let text = example();
    for (extra, want) in [
        ("[cost]\nlost_flight_usd = -1.0\n", "cost.lost_flight_usd"),
        ("[cost]\ndiscount_rate = 3.0\n", "cost.discount_rate"),
    ] {
        let f = write("bad.toml", &text.replace("[cost]\n", extra));
        let (code, err) = fails(&["fleet", "simulate", "--fleet", f.to_str().unwrap()]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(want), "{err}");
    }
    // a pack too heavy for the aircraft
    let heavy = "[aircraft]\noperating_mass_kg = 467.0\nmax_takeoff_mass_kg = 600.0\n\
        wing_area_m2 = 10.0\nair_density_kg_m3 = 1.1\nefficiency = 0.68\ncd0 = 0.025\nk = 0.039\n\
        [fleet]\nyears = 1\n[[route]]\nname = \"r\"\nleg_km = 30.0\nspeed_kmh = 120.0\n\
        [[battery_type]]\nname = \"big\"\nfade = \"sqrt\"\nspecific_energy_wh_per_kg = 100.0\n\
        [[group]]\nname = \"g\"\ntails = 1\nbattery = \"big\"\n\
        flights = [ { route = \"r\", per_day = 1 } ]\n";
    let f = write("heavy.toml", heavy);
    let (code, err) = fails(&["fleet", "simulate", "--fleet", f.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("a pack of 200 kg on 467 kg operating mass makes 667 kg, more than [aircraft] max_takeoff_mass_kg = 600 kg"),
        "{err}"
    );
    assert!(err.contains("heavy.toml:"), "{err}");
}

#[test]
fn fleet_service_level_and_forecast_policy() {
    let text = example().replace("lead_time_days = 60 ", "lead_time_days = 150 ");
    let f = write("service.toml", &text);
    let fs = f.to_str().unwrap();
    let out = ok(&[
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--service",
        "0.995",
        "--confidence",
        "0.8",
        "--draws",
        "8",
        "--seed",
        "3",
    ]);
    assert!(
        out.contains("with at least 99.5 % of the scheduled flights flown on 80 % of draws: "),
        "{out}"
    );
    let v: Value = serde_json::from_str(&ok(&[
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--service",
        "0.995",
        "--confidence",
        "0.8",
        "--draws",
        "8",
        "--seed",
        "3",
        "--format",
        "json",
    ]))
    .unwrap();
    assert_eq!(v["inputs"]["service"], 0.995);
    assert!(v["spares"]["probability"].as_f64().unwrap() >= 0.8);
    let (code, err) = fails(&[
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--service",
        "1.5",
        "--draws",
        "4",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("invalid service: 1.5"), "{err}");
    // forecast ordering on the same fleet: no more flights lost than ordering on retirement
    let lost = |t: &str| {
        let f = write("policy.toml", t);
        let v: Value = serde_json::from_str(&ok(&[
            "fleet",
            "simulate",
            "--fleet",
            f.to_str().unwrap(),
            "--format",
            "json",
        ]))
        .unwrap();
        v["summary"]["flights_lost"].as_u64().unwrap()
    };
    let forecast = text.replace(
        "lead_time_days = 150 ",
        "policy = \"forecast\"\nmargin_days = 20\nlead_time_days = 150 ",
    );
    assert!(lost(&forecast) <= lost(&text));
}

#[test]
fn fleet_compare_two_plans() {
    let a = write("plan-a.toml", &example());
    let b = write(
        "plan-b.toml",
        &example()
            .replace("lead_time_days = 60 ", "lead_time_days = 200 ")
            .replace("[cost]\n", "[cost]\nlost_flight_usd = 500.0\n"),
    );
    let (sa, sb) = (a.to_str().unwrap(), b.to_str().unwrap());
    let out = ok(&["fleet", "compare", "--fleet", sa, "--fleet", sb]);
    assert!(out.contains("Cost per km: A "), "{out}");
    assert!(
        out.contains("Flights lost: A 1098 flights, B 8295 flights, B − A +7197"),
        "{out}"
    );
    let v: Value = serde_json::from_str(&ok(&[
        "fleet", "compare", "--fleet", sa, "--fleet", sb, "--format", "json",
    ]))
    .unwrap();
    assert_eq!(v["command"], "fleet compare");
    let lost = v["headline"]
        .as_array()
        .unwrap()
        .iter()
        .find(|h| h["metric"] == "flights_lost")
        .unwrap();
    assert_eq!(lost["difference"], 7197.0);
    assert_eq!(v["per_year"].as_array().unwrap().len(), 8);
    let (code, err) = fails(&["fleet", "compare", "--fleet", sa]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("exactly two fleet files"), "{err}");
    // plan B as plan A with keys set: the same comparison as with B's file
    let set: Value = serde_json::from_str(&ok(&[
        "fleet",
        "compare",
        "--fleet",
        sa,
        "--set",
        "spares.lead_time_days=200",
        "--set",
        "cost.lost_flight_usd=500.0",
        "--format",
        "json",
    ]))
    .unwrap();
    assert_eq!(set["headline"], v["headline"]);
    assert_eq!(set["per_year"], v["per_year"]);
    let set_fails = |kv: &str| fails(&["fleet", "compare", "--fleet", sa, "--set", kv]);
    let (code, err) = set_fails("group[5].tails=3");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("invalid set: group[5].tails=3: group[5]: the list has 2 entries"),
        "{err}"
    );
    let (code, err) = set_fails("cost.lost_flight_usd=-1");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cost.lost_flight_usd"), "{err}");
    // a value of the wrong type: one line naming the key, the value, the unit and the range
    let (code, err) = set_fails("cost.lost_flight_usd=abc");
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        err.trim(),
        "error: invalid set: cost.lost_flight_usd=abc: string \"abc\" where \
         cost.lost_flight_usd takes a number: expected a finite number from 0 to 10000000 (USD \
         per flight)"
    );
}

#[test]
fn fleet_years_speak_the_issue_s_column_names() {
    let csv = ok(&[
        "fleet", "simulate", "--format", "csv", "--table", "years", "--fleet",
    ]
    .into_iter()
    .chain([write("years.toml", &example()).to_str().unwrap()])
    .collect::<Vec<_>>());
    let header = csv.lines().next().unwrap();
    for col in [
        "orders",
        "deliveries",
        "installs",
        "retirements",
        "capex_usd",
        "opex_usd",
        "lost_flights",
        "lost_usd",
        "discounted_cost_usd",
        // the names of before, kept (eaplan.dask and the fleet report read them)
        "replacements",
        "flights_lost",
    ] {
        assert!(header.split(',').any(|c| c == col), "{col}: {header}");
    }
}

#[test]
fn fleet_optimize_searches_the_policy_and_spares_when_asked() {
    let text = example().replace("lead_time_days = 60 ", "lead_time_days = 150 ");
    let f = write("pool.toml", &text);
    let fs = f.to_str().unwrap();
    // the speed and battery search kept small, then the pool's axes
    let opt = |more: &[&str]| {
        let mut args = vec![
            "fleet",
            "optimize",
            "--fleet",
            fs,
            "--speed",
            "120..140:20",
            "--batteries",
            "sqrt",
        ];
        args.extend(more);
        ok(&args)
    };
    let v: Value = serde_json::from_str(&opt(&[
        "--policy",
        "on-retirement,forecast",
        "--spares",
        "0..2",
        "--format",
        "json",
    ]))
    .unwrap();
    let sp = &v["spares"];
    let policy = sp["best_policy"].as_str().unwrap();
    assert!(["on-retirement", "forecast"].contains(&policy), "{sp}");
    let n = sp["best_spares"].as_u64().unwrap();
    assert!(n <= 2, "{sp}");
    assert_eq!(sp["policies_searched"].as_array().unwrap().len(), 2);
    for g in v["groups"].as_array().unwrap() {
        assert_eq!(g["best_policy"].as_str(), Some(policy), "{g}");
        assert_eq!(g["best_spares"].as_u64(), Some(n), "{g}");
    }
    // an answer on the top of the spares range says so
    if n == 2 {
        assert!(
            v["warnings"]
                .to_string()
                .contains("top of the range searched (0..2)"),
            "{}",
            v["warnings"]
        );
    }
    let table = opt(&["--policy", "forecast"]);
    assert!(table.contains("; order forecast with "), "{table}");
    for (args, want) in [
        (vec!["--policy", "later"], "invalid policy: \"later\""),
        (vec!["--spares", "5..1"], "invalid spares: 5..1:1 packs"),
        (
            vec!["--spares", "a..b"],
            "expected MIN..MAX[:STEP] in whole packs",
        ),
    ] {
        let mut all = vec!["fleet", "optimize", "--fleet", fs];
        all.extend(args);
        let (code, err) = fails(&all);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(want), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    // without [spares] there is no policy to choose
    let bare =
        text[..text.find("[spares]").unwrap()].to_string() + &text[text.find("[cost]").unwrap()..];
    let b = write("bare.toml", &bare);
    let (code, err) = fails(&[
        "fleet",
        "optimize",
        "--fleet",
        b.to_str().unwrap(),
        "--policy",
        "forecast",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no [spares] table"), "{err}");
}

#[test]
fn fleet_service_level_per_policy_names_the_policy() {
    let f = write(
        "service_policy.toml",
        &example().replace("lead_time_days = 60 ", "lead_time_days = 150 "),
    );
    let fs = f.to_str().unwrap();
    let v: Value = serde_json::from_str(&ok(&[
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--service",
        "0.995",
        "--confidence",
        "0.8",
        "--policy",
        "on-retirement,forecast",
        "--draws",
        "4",
        "--seed",
        "3",
        "--format",
        "json",
    ]))
    .unwrap();
    let rows = v["policies"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let chosen = v["policy"].as_str().unwrap();
    let row = rows.iter().find(|r| r["policy"] == chosen).unwrap();
    assert_eq!(row["spares"], v["spares"]["spares"]);
    // the chosen policy's fleet costs no more than the other's
    let cost = |r: &Value| r["cost_per_km_usd"].as_f64().unwrap();
    assert!(rows.iter().all(|r| cost(row) <= cost(r)), "{rows:?}");
    let table = ok(&[
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--service",
        "0.995",
        "--policy",
        "on-retirement,forecast",
        "--draws",
        "4",
    ]);
    assert!(
        table.starts_with(&format!("Order {chosen} with ")),
        "{table}"
    );
}

//! `eaplan optimize|lifetime --mission uam` against the real binary.

mod common;
use common::{eaplan, fails};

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

fn json(args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    serde_json::from_str(&ok(&a)).expect("valid JSON")
}

const UAM: [&str; 4] = ["--mission", "uam", "--leg", "50km"];

fn with(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = vec!["optimize"];
    v.extend(UAM);
    v.extend(extra);
    v
}

fn flights_of(row: &Value) -> Vec<u64> {
    row["scenarios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["flights"].as_u64().unwrap())
        .collect()
}

#[test]
fn optimize_table_leads_with_the_answer() {
    let out = ok(&with(&[]));
    let first = out.lines().next().unwrap();
    assert!(
        first.starts_with(
            "Most flights on the 50 km leg within DOD 50 %: sqrt at 116 km/h, 11677 flights"
        ),
        "{first}"
    );
    assert!(
        first.contains("sqrt 104–149 km/h, sqrt-exp 150–163 km/h"),
        "{first}"
    );
    let second = out.lines().nth(1).unwrap();
    assert!(second.contains("feasible 89..195 km/h"), "{second}");
    assert!(second.contains("--dod-ref design"), "{second}");
    assert!(out.contains("Best speed per scenario"));
    assert!(out.contains("149..150     sqrt      sqrt-exp"), "{out}");
    // The per-speed table only with --all (it would scroll the answer away).
    assert!(!out.lines().any(|l| l.starts_with("speed_kmh")), "{out}");
    assert!(
        out.contains("the per-speed table of 151 speeds: --all"),
        "{out}"
    );
    let out = ok(&with(&["--all"]));
    // The per-speed table: a header with one column per scenario, the end reasons, and 151
    // speed rows.
    let header = out.lines().find(|l| l.starts_with("speed_kmh")).unwrap();
    let cols: Vec<&str> = header.split_whitespace().collect();
    assert_eq!(
        cols,
        [
            "speed_kmh",
            "feasible",
            "linear",
            "sqrt",
            "sqrt-exp",
            "best_scenario",
            "end"
        ]
    );
    let start = out.lines().position(|l| l == header).unwrap();
    assert_eq!(out.lines().count() - start - 2, 151);
}

#[test]
fn optimize_json_reproduces_fig6a_with_the_design_reading() {
    let v = json(&with(&[]));
    assert_eq!(v["schema_version"], 1);
    assert_eq!(v["command"], "optimize");
    assert_eq!(v["mission"]["leg_km"], 50.0);
    assert_eq!(v["mission"]["dod_max"], 0.5);
    assert_eq!(v["mission"]["dod_ref"], "design");
    let rows = v["per_speed"].as_array().unwrap();
    assert_eq!(rows.len(), 151);
    assert_eq!(rows[0]["speed_kmh"], 50.0);
    assert_eq!(rows[150]["speed_kmh"], 200.0);
    for r in rows {
        let feasible = r["feasible"].as_bool().unwrap();
        assert_eq!(r.get("best_scenario").is_some(), feasible, "{r}");
        for s in r["scenarios"].as_array().unwrap() {
            for key in [
                "scenario",
                "flights",
                "distance_km",
                "end_reason",
                "first_dod",
            ] {
                assert!(s.get(key).is_some(), "missing {key} in {s}");
            }
            // An infeasible leg never flies, so it has no last DOD: the key is
            // left out and `end_reason` says why (never a 0 standing for none).
            let infeasible = s["end_reason"] == "infeasible";
            assert_eq!(s.get("last_dod").is_none(), infeasible, "{s}");
            if !feasible {
                assert!(infeasible, "{s}");
            }
        }
    }
    let from_sqrt: Vec<&Value> = v["crossovers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["from"] == "sqrt")
        .collect();
    assert_eq!(from_sqrt.len(), 1);
    let at = from_sqrt[0]["speed_kmh"].as_f64().unwrap();
    assert!((140.0..=155.0).contains(&at), "{at}");
    let row = rows.iter().find(|r| r["speed_kmh"] == at).unwrap();
    for n in flights_of(row) {
        assert!((6500..=7600).contains(&n), "{n} at {at} km/h");
    }
    assert_eq!(v["best"]["scenario"], "sqrt");
    assert_eq!(v["best"]["speed_kmh"], 116.0);
    let bps = v["best_per_scenario"].as_array().unwrap();
    let names: Vec<&str> = bps
        .iter()
        .map(|b| b["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["linear", "sqrt", "sqrt-exp"]);
}

#[test]
fn optimize_json_first_flight_reading_is_stated_and_differs() {
    let v = json(&with(&["--dod-ref", "first-flight"]));
    assert_eq!(v["mission"]["dod_ref"], "first-flight");
    for c in v["crossovers"].as_array().unwrap() {
        if c["from"] == "sqrt" {
            assert!(c["speed_kmh"].as_f64().unwrap() < 125.0, "{c}");
        }
    }
    let row = v["per_speed"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["speed_kmh"] == 146.0)
        .unwrap();
    assert!(flights_of(row).iter().all(|&n| n < 6000), "{row}");
}

#[test]
fn optimize_options_change_the_result() {
    let base = json(&with(&["--speed", "120..150:10"]));
    let looser = json(&with(&["--speed", "120..150:10", "--dod-max", "60%"]));
    let small = json(&with(&["--speed", "120..150:10", "--capacity", "69.3Ah"]));
    let only = json(&with(&["--speed", "120..150:10", "--scenario", "sqrt"]));
    assert_eq!(base["per_speed"].as_array().unwrap().len(), 4);
    assert_eq!(looser["mission"]["dod_max"], 0.6);
    for i in 0..4 {
        let (b, l, s) = (
            flights_of(&base["per_speed"][i]),
            flights_of(&looser["per_speed"][i]),
            flights_of(&small["per_speed"][i]),
        );
        assert!(b.iter().zip(&l).all(|(b, l)| l > b), "{b:?} {l:?}");
        assert_ne!(b, s);
        assert_eq!(flights_of(&only["per_speed"][i]), vec![b[1]]);
    }
}

#[test]
fn optimize_csv_has_one_line_per_speed_and_scenario() {
    let out = ok(&with(&["--format", "csv"]));
    let mut lines = out.lines();
    assert_eq!(
        lines.next().unwrap(),
        "speed_kmh,scenario,flights,distance_km,end_reason,first_dod,last_dod,best"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 151 * 3);
    assert!(
        rows[0].starts_with("50.0,linear,0,0.0,infeasible,"),
        "{}",
        rows[0]
    );
    let at146: Vec<&str> = rows
        .iter()
        .copied()
        .filter(|r| r.starts_with("146.0,"))
        .collect();
    assert_eq!(at146.len(), 3);
    assert!(
        at146[1].starts_with("146.0,sqrt,") && at146[1].ends_with(",true"),
        "{at146:?}"
    );
}

#[test]
fn lifetime_history_is_fig6b() {
    let out = ok(&[
        "lifetime",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "146kmh",
        "--scenario",
        "all",
        "--format",
        "csv",
    ]);
    let mut lines = out.lines();
    assert_eq!(
        lines.next().unwrap(),
        "scenario,flight,capacity_ah,soh,dod,stress"
    );
    let mut last: Option<(String, u64, f64, f64)> = None;
    let mut counts = std::collections::BTreeMap::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let (name, n, cap, dod) = (
            f[0].to_string(),
            f[1].parse::<u64>().unwrap(),
            f[2].parse::<f64>().unwrap(),
            f[4].parse::<f64>().unwrap(),
        );
        *counts.entry(name.clone()).or_insert(0u64) += 1;
        if let Some((pn, pf, pcap, pdod)) = &last {
            if *pn == name {
                assert_eq!(n, pf + 1);
                assert!(dod >= *pdod, "DOD fell at {name} {n}");
                assert!(cap <= *pcap, "capacity rose at {name} {n}");
            } else {
                assert_eq!(n, 1);
            }
        }
        last = Some((name, n, cap, dod));
    }
    assert_eq!(counts["linear"], 7332);
    assert_eq!(counts["sqrt"], 7699);
    assert_eq!(counts["sqrt-exp"], 7199);

    let table = ok(&[
        "lifetime",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "146kmh",
    ]);
    assert!(
        table.starts_with("At 146 km/h on the 50 km leg, sqrt flies the most: 7699 flights"),
        "{table}"
    );

    let v = json(&[
        "lifetime",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "146kmh",
        "--scenario",
        "sqrt",
        "--dod-ref",
        "first-flight",
    ]);
    assert_eq!(v["mission"]["dod_ref"], "first-flight");
    assert_eq!(v["summary"].as_array().unwrap().len(), 1);
    let first = &v["results"][0];
    // First-flight reading: the first stress is exactly the C-rate.
    assert_eq!(first["stress"], v["flight"]["c_rate"]);
    assert_eq!(first["dod"], v["flight"]["first_dod"]);
}

#[test]
fn bad_input_is_one_line_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["--mission", "uam", "--leg", "0km"], "'0km' for '--leg"),
        (&["--mission", "uam", "--leg", "-5km"], "'-5km' for '--leg"),
        (
            &["--mission", "uam", "--leg", "NaNkm"],
            "'NaNkm' for '--leg",
        ),
        (&["--mission", "uam", "--leg", "50"], "needs a unit"),
        (&["--mission", "uam"], "--mission uam needs the leg length"),
        (
            &[UAM[0], UAM[1], UAM[2], UAM[3], "--dod-max", "0"],
            "'0' for '--dod-max",
        ),
        (
            &[UAM[0], UAM[1], UAM[2], UAM[3], "--dod-max", "120%"],
            "(0%, 100%]",
        ),
        (
            &[UAM[0], UAM[1], UAM[2], UAM[3], "--dod-ref", "initial"],
            "'initial' for '--dod-ref <design|first-flight>': expected design or first-flight",
        ),
        (
            &[UAM[0], UAM[1], UAM[2], UAM[3], "--objective", "range"],
            "invalid objective: range applies only to the full-discharge mission",
        ),
        (&["--leg", "50km"], "--leg applies only to --mission uam"),
        (
            &["--dod-ref", "design"],
            "--dod-ref applies only to --mission uam",
        ),
        (&["--mission", "taxi"], "'taxi' for '--mission"),
    ];
    for (args, want) in cases {
        for cmd in ["optimize", "lifetime"] {
            let mut a = vec![cmd];
            a.extend_from_slice(args);
            if cmd == "lifetime" {
                a.extend(["--speed", "146kmh"]);
                if args.contains(&"--objective") {
                    continue;
                }
            }
            let (code, err) = fails(&a);
            assert_eq!(code, 2, "{a:?}: {err}");
            assert!(err.contains(want), "{a:?}: {err}");
        }
    }
}

#[test]
fn no_feasible_speed_is_exit_3() {
    let (code, err) = fails(&with(&["--speed", "50..80"]));
    assert_eq!(code, 3);
    assert_eq!(
        err,
        "error: no speed in 50..80 km/h can fly the 50 km leg within DOD 50 % (the shallowest \
         first flight, at 80 km/h, needs DOD 57.7 %)"
    );
    let (code, err) = fails(&[
        "lifetime",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "60kmh",
    ]);
    assert_eq!(code, 3);
    assert!(
        err.contains("60 km/h cannot fly the 50 km leg within DOD 50 %"),
        "{err}"
    );
    // A longer leg makes every speed infeasible.
    let (code, _) = fails(&["optimize", "--mission", "uam", "--leg", "200km"]);
    assert_eq!(code, 3);
}

#[test]
fn full_discharge_commands_are_unchanged() {
    let v = json(&[
        "optimize",
        "--scenario",
        "linear",
        "--speed",
        "90..130:5",
        "--max-cycles",
        "50",
    ]);
    assert_eq!(v["command"], "optimize");
    assert!(v.get("per_speed").is_none());
    let out = ok(&[
        "lifetime",
        "--speed",
        "100kmh",
        "--max-cycles",
        "2",
        "--format",
        "csv",
    ]);
    assert!(out.starts_with("scenario,cycle,capacity_ah"), "{out}");
}

fn svg_texts(path: &std::path::Path) -> Vec<String> {
    let svg = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("valid SVG (XML)");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

#[test]
fn plots_are_fig6a_and_fig6b() {
    let dir = std::env::temp_dir().join(format!("eaplan-uam-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = dir.join("fig6.svg");
    let mut args = with(&["--plot"]);
    args.push(a.to_str().unwrap());
    let out = ok(&args);
    assert!(
        out.starts_with("Most flights"),
        "stdout still has the answer"
    );
    let texts = svg_texts(&a);
    for label in [
        "cruise speed (km/h)",
        "flights to end of life",
        "(a) Flights to end of life, 50 km leg, DOD ≤ 50 % (Fig. 6a)",
        "most flights: sqrt at 116 km/h",
        "sqrt → sqrt-exp at 150 km/h",
        "sqrt-exp → sqrt at 104 km/h",
        "(b) DOD history at 150 km/h, 50 km leg (Fig. 6b)",
        "depth of discharge (%)",
        "flight",
        "linear",
        "sqrt",
        "sqrt-exp",
    ] {
        assert!(
            texts.iter().any(|t| t == label),
            "no label {label:?} in {texts:?}"
        );
    }

    let b = dir.join("fig6b.svg");
    ok(&[
        "lifetime",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "146kmh",
        "--plot",
        b.to_str().unwrap(),
    ]);
    let texts = svg_texts(&b);
    for label in [
        "DOD history at 146 km/h, 50 km leg (Fig. 6b)",
        "depth of discharge (%)",
        "sqrt: 7699 flights",
        "linear: 7332 flights",
        "sqrt-exp: 7199 flights",
    ] {
        assert!(
            texts.iter().any(|t| t == label),
            "no label {label:?} in {texts:?}"
        );
    }

    // Unwritable path: exit 2, nothing on stdout. No feasible speed: exit 3, no file.
    let (code, err) = fails(&with(&["--plot", "/nonexistent-dir/x.svg"]));
    assert_eq!(code, 2);
    assert!(err.contains("cannot write plot"), "{err}");
    let none = dir.join("none.svg");
    let mut args = with(&["--speed", "50..80", "--plot"]);
    args.push(none.to_str().unwrap());
    assert_eq!(fails(&args).0, 3);
    assert!(!none.exists());
    std::fs::remove_dir_all(&dir).ok();
}

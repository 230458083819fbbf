//! `--draws N --seed S` against the real binary: bands beside the nominal values in JSON and
//! CSV, reproducible from the seed on any thread count, and bad input (exit 2, one line).

mod common;

use common::refused_with;
use std::process::{Command, Output};

fn eaplan_env(args: &[&str], threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap()
}

fn eaplan(args: &[&str]) -> Output {
    eaplan_env(args, "2")
}

/// Starts `eaplan args`, sends it SIGINT after `wait_ms`, and checks that it stops within 60 s
/// with exit 130, one line naming the interruption and nothing on stdout.
#[cfg(unix)]
#[track_caller]
fn interrupted(args: &[&str], wait_ms: u64) {
    let child = Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(wait_ms));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let start = std::time::Instant::now();
    let o = child.wait_with_output().unwrap();
    assert!(start.elapsed().as_secs() < 60, "the run did not stop");
    refused_with(&o, &args, 130, "interrupted");
}

/// The default scenario with a lognormal σ = 0.1 on every fade law's alpha (the shorthand
/// form) and a normal on the capacity (the long form).
fn scenario(tag: &str) -> String {
    let base = String::from_utf8(eaplan(&["config", "--default"]).stdout).unwrap();
    let mut text = String::new();
    for (i, block) in base.split("[[fade]]").enumerate() {
        if i == 0 {
            text.push_str(&block.replace(
                "eol_soh = 0.8\n",
                "eol_soh = 0.8\nuncertainty = { capacity_ah = { normal = { sd = 1.0 } } }\n",
            ));
        } else {
            text.push_str("[[fade]]");
            text.push_str(block.trim_end());
            text.push_str("\n[fade.uncertainty]\nalpha = { lognormal = 0.1 }\n\n");
        }
    }
    let p = std::env::temp_dir().join(format!("eaplan-mc-{tag}-{}.toml", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn lifetime_bands_sit_beside_the_nominal_values_and_repeat_on_any_thread_count() {
    let cfg = scenario("life");
    let args = [
        "lifetime", "--config", &cfg, "--speed", "100kmh", "--draws", "500", "--seed", "7",
        "--format", "json",
    ];
    let one = eaplan_env(&args, "1");
    let two = eaplan_env(&args, "2");
    assert_eq!(one.stdout, two.stdout);
    let v = json(&two);
    assert_eq!(v["montecarlo"]["draws"], 500);
    assert_eq!(v["montecarlo"]["parameters"][0], "battery.capacity_ah");
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        for m in ["cycles", "total_endurance_h", "total_range_km", "final_soh"] {
            let b = &r["bands"][m];
            let (p10, p50, p90) = (
                b["p10"].as_f64().unwrap(),
                b["p50"].as_f64().unwrap(),
                b["p90"].as_f64().unwrap(),
            );
            assert!(p10 <= p50 && p50 <= p90, "{m}: {b}");
            assert!(r[m].is_number(), "{r}");
        }
        // σ = 0.1 on alpha moves the life by about ±13–26 %: the nominal sits inside P10–P90.
        let c = r["cycles"].as_f64().unwrap();
        let b = &r["bands"]["cycles"];
        assert!(
            b["p10"].as_f64().unwrap() < c && c < b["p90"].as_f64().unwrap(),
            "{r}"
        );
    }
    // Another seed, other bands.
    let other = eaplan(&[
        "lifetime", "--config", &cfg, "--speed", "100kmh", "--draws", "500", "--seed", "8",
        "--format", "json",
    ]);
    assert_ne!(other.stdout, two.stdout);
    // CSV: suffixed columns.
    let o = eaplan(&[
        "lifetime", "--config", &cfg, "--speed", "100kmh", "--draws", "50", "--format", "csv",
    ]);
    assert!(o.status.success());
    let head = String::from_utf8(o.stdout).unwrap();
    let head = head.lines().next().unwrap().to_string();
    assert!(head.contains("cycles_p10,cycles_p50,cycles_p90"), "{head}");
    // Table: the answer in words first.
    let o = eaplan(&[
        "lifetime", "--config", &cfg, "--speed", "100kmh", "--draws", "50",
    ]);
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(t.starts_with("Scenario linear at 100 km/h: "), "{t}");
    assert!(t.contains("(P10–P90 "), "{t}");
    let _ = std::fs::remove_file(cfg);
}

#[test]
fn optimize_bands_on_both_missions() {
    let cfg = scenario("opt");
    let v = json(&eaplan(&[
        "optimize", "--config", &cfg, "--draws", "40", "--seed", "1", "--format", "json",
    ]));
    let rows = v["results"].as_array().unwrap();
    let p: f64 = rows.iter().map(|r| r["p_best"].as_f64().unwrap()).sum();
    assert!((p - 1.0).abs() < 1e-12, "{p}");
    for r in rows {
        assert!(r["bands"]["speed_kmh"]["p50"].is_number(), "{r}");
    }
    let v = json(&eaplan(&[
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "100..150:10",
        "--config",
        &cfg,
        "--draws",
        "20",
        "--format",
        "json",
    ]));
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows[0]["row"], "best");
    assert!(
        rows[0]["bands"]["speed_kmh"]["p50"].is_number(),
        "{}",
        rows[0]
    );
    let p: f64 = rows[1..]
        .iter()
        .map(|r| r["p_best"].as_f64().unwrap())
        .sum();
    assert!((p + rows[0]["p_infeasible"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    // A narrow window: the same nominal rows, and a warning when draws reach its edge.
    let v = json(&eaplan(&[
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "100..150:5",
        "--config",
        &cfg,
        "--draws",
        "20",
        "--draw-window",
        "5kmh",
        "--format",
        "json",
    ]));
    let rows = v["results"].as_array().unwrap();
    let b = &rows[0]["bands"]["speed_kmh"];
    let best = rows[0]["speed_kmh"].as_f64().unwrap();
    assert!(b["p10"].as_f64().unwrap() >= best - 5.0 && b["p90"].as_f64().unwrap() <= best + 5.0);
    let edge = rows[0]["p_best_on_grid_edge"].as_f64().unwrap();
    let warned = v["warnings"].as_array().unwrap().iter().any(|w| {
        w.as_str()
            .unwrap()
            .contains("on the edge of the speeds flown")
    });
    assert_eq!(edge > 0.0, warned, "{v}");
    let o = eaplan(&[
        "optimize",
        "--config",
        &cfg,
        "--draws",
        "5",
        "--draw-window",
        "5kmh",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_file(cfg);
}

#[test]
fn bad_monte_carlo_input_exits_2_with_one_line() {
    let cfg = scenario("bad");
    for (args, says) in [
        (
            vec!["--draws", "0"],
            "invalid draws = 0: expected 1 to 10000000",
        ),
        (vec!["--draws", "10000001"], "invalid draws = 10000001"),
        (
            vec!["--draws", "-3"],
            "invalid value '-3' for '--draws <N>': expected a whole number of draws from 1 to 10000000",
        ),
        (
            vec!["--draws", "5", "--seed", "-3"],
            "invalid value '-3' for '--seed <S>': expected a whole number from 0 to",
        ),
        (vec!["--seed", "3"], "--draws"),
    ] {
        let mut a = vec!["lifetime", "--config", &cfg, "--speed", "100kmh"];
        a.extend(args);
        refused_with(&eaplan(&a), &a, 2, says);
    }
    // No uncertainty in the scenario: refused, not the nominal repeated.
    let args = ["lifetime", "--speed", "100kmh", "--draws", "10"];
    let needle = "no parameter of the scenario carries a distribution";
    refused_with(&eaplan(&args), &args, 2, needle);
    // A bad distribution in the file names the field.
    let text =
        std::fs::read_to_string(&cfg)
            .unwrap()
            .replacen("lognormal = 0.1", "lognormal = -0.1", 1);
    std::fs::write(&cfg, text).unwrap();
    let args = [
        "lifetime", "--config", &cfg, "--speed", "100kmh", "--draws", "10",
    ];
    let needle = "fade[linear].uncertainty.alpha.sigma = -0.1";
    refused_with(&eaplan(&args), &args, 2, needle);
    let _ = std::fs::remove_file(cfg);
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_a_run_with_exit_130_and_one_line() {
    let cfg = scenario("int");
    let args = [
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--config",
        &cfg,
        "--draws",
        "100000",
    ];
    interrupted(&args, 1500);
    let _ = std::fs::remove_file(cfg);
}

#[test]
fn fleet_simulate_bands_and_spares_for() {
    let init = eaplan(&["fleet", "init"]);
    let text = String::from_utf8(init.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("lead_time_days") {
                "lead_time_days = 120".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let p = std::env::temp_dir().join(format!("eaplan-mc-fleet-{}.toml", std::process::id()));
    std::fs::write(&p, text).unwrap();
    let f = p.to_str().unwrap();
    let args = [
        "fleet", "simulate", "--fleet", f, "--draws", "8", "--seed", "3", "--format", "json",
    ];
    let one = eaplan_env(&args, "1");
    assert_eq!(one.stdout, eaplan_env(&args, "2").stdout);
    let v = json(&one);
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows[0]["row"], "fleet");
    let b = &rows[0]["bands"]["packs_bought"];
    assert!(
        b["p10"].as_f64().unwrap() <= b["p90"].as_f64().unwrap(),
        "{b}"
    );
    assert!(rows[0]["p_no_flight_lost"].is_number());
    assert!(rows[1]["row"].as_str().unwrap().starts_with("year 1"));
    let v = json(&eaplan(&[
        "fleet",
        "optimize",
        "--fleet",
        f,
        "--spares-for",
        "0.9",
        "--draws",
        "8",
        "--format",
        "json",
    ]));
    let s = &v["spares"];
    assert!(s["probability"].as_f64().unwrap() >= 0.9, "{s}");
    assert!(s["spares"].as_u64().unwrap() >= 1, "{s}");
    let o = eaplan(&[
        "fleet",
        "optimize",
        "--fleet",
        f,
        "--spares-for",
        "2",
        "--draws",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("expected a probability in (0, 1]"), "{err}");
    let _ = std::fs::remove_file(p);
}

#[test]
fn sweep_bands_on_every_row_repeat_on_any_thread_count() {
    let cfg = scenario("sweep");
    let args = [
        "sweep",
        "--config",
        &cfg,
        "--speed",
        "90..110:10",
        "--draws",
        "300",
        "--seed",
        "5",
        "--format",
        "json",
    ];
    let one = eaplan_env(&args, "1");
    let two = eaplan_env(&args, "2");
    assert_eq!(one.stdout, two.stdout);
    let v = json(&two);
    assert_eq!(v["command"], "sweep");
    assert_eq!(v["montecarlo"]["draws"], 300);
    assert_eq!(v["montecarlo"]["seed"], 5);
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows.len(), 9);
    // The same draws as `lifetime --draws` at each speed: row by row the same cycle bands.
    for speed in ["90", "100", "110"] {
        let life = json(&eaplan(&[
            "lifetime",
            "--config",
            &cfg,
            "--speed",
            &format!("{speed}kmh"),
            "--draws",
            "300",
            "--seed",
            "5",
            "--format",
            "json",
        ]));
        for l in life["results"].as_array().unwrap() {
            let r = rows
                .iter()
                .find(|r| {
                    r["scenario"] == l["scenario"]
                        && r["speed_kmh"].as_f64() == speed.parse::<f64>().ok()
                })
                .unwrap();
            assert_eq!(r["cycles"], l["cycles"], "{r}");
            for m in ["cycles", "total_range_km", "total_endurance_h"] {
                assert_eq!(r["bands"][m], l["bands"][m], "{speed} {m}");
            }
        }
    }
    for r in rows {
        let b = &r["bands"]["total_range_km"];
        let (p10, p90) = (b["p10"].as_f64().unwrap(), b["p90"].as_f64().unwrap());
        let nominal = r["total_range_km"].as_f64().unwrap();
        assert!(p10 < nominal && nominal < p90, "{r}");
        // The capacity is drawn (normal, sd 1 Ah around 80 Ah): P10–P90 ≈ ±1.28 Ah.
        let c = &r["bands"]["capacity_ah"];
        let w = c["p90"].as_f64().unwrap() - c["p10"].as_f64().unwrap();
        assert!((w - 2.563).abs() < 0.4, "{c}");
        assert_eq!(r["p_cycle_cap"], 0.0);
    }
    // Another seed, other bands.
    let mut other = args;
    other[8] = "6";
    assert_ne!(eaplan(&other).stdout, two.stdout);
    // CSV: the nominal columns, then the suffixed ones, one header.
    let o = eaplan(&[
        "sweep",
        "--config",
        &cfg,
        "--speed",
        "90..110:10",
        "--draws",
        "20",
        "--format",
        "csv",
    ]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let head = text.lines().next().unwrap();
    assert!(
        head.starts_with("scenario,capacity_ah,speed_kmh,current_a,c_rate,cycles,"),
        "{head}"
    );
    assert!(
        head.contains(",cycles_p10,cycles_p50,cycles_p90,") && head.ends_with(",p_cycle_cap"),
        "{head}"
    );
    assert_eq!(text.lines().count(), 10);
    // Table: the answer in words, then one column per number with its band in the cell.
    let o = eaplan(&[
        "sweep",
        "--config",
        &cfg,
        "--speed",
        "90..110:10",
        "--draws",
        "20",
    ]);
    let t = String::from_utf8(o.stdout).unwrap();
    assert!(
        t.starts_with("Scenario linear: the most lifetime range nominally at "),
        "{t}"
    );
    assert!(t.contains("nominal [P10–P90]"), "{t}");
    let header = t.lines().find(|l| l.starts_with("scenario ")).unwrap();
    assert!(!header.contains("_p10"), "{header}");
    assert!(
        t.lines()
            .any(|l| l.starts_with("sqrt ") && l.contains(" [")),
        "{t}"
    );
    // Fixed leg: flights banded, outcome probabilities per row.
    let v = json(&eaplan(&[
        "sweep",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--speed",
        "100..200:50",
        "--config",
        &cfg,
        "--draws",
        "20",
        "--format",
        "json",
    ]));
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows.len(), 9);
    for r in rows {
        let p = r["p_infeasible"].as_f64().unwrap();
        if r["end_reason"] == "infeasible" {
            // 200 km/h cannot fly 50 km within the DOD limit on any draw: 0 flights.
            assert_eq!(p, 1.0, "{r}");
            assert_eq!(r["bands"]["flights"]["p90"], 0.0, "{r}");
        } else {
            assert!(r["bands"]["flights"]["p50"].as_f64().unwrap() > 0.0, "{r}");
        }
    }
    let _ = std::fs::remove_file(cfg);
}

#[test]
fn bad_sweep_draws_exit_2_with_one_line() {
    let cfg = scenario("sweep-bad");
    for (args, says) in [
        (
            vec!["--draws", "0"],
            "invalid draws = 0: expected 1 to 10000000",
        ),
        (
            vec!["--draws", "99999999999"],
            "invalid draws = 99999999999: expected 1 to 10000000",
        ),
        (
            vec!["--draws", "5", "--speed", "50..300:0.1"],
            "rows: a banded sweep accepts at most 1000",
        ),
        (
            vec!["--draws", "5", "--plot", "x.svg"],
            "invalid plot: a figure draws the nominal answer: leave out the draws",
        ),
        (
            vec!["--draws", "5", "--power-scale", "0.9..1.1:0.1"],
            "a power-scale sweep applies only to a segments mission",
        ),
    ] {
        let mut a = vec!["sweep", "--config", &cfg];
        a.extend(args);
        let o = eaplan(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        let lines: Vec<&str> = err
            .lines()
            .filter(|l| !l.starts_with("note:") && !l.starts_with("warning:"))
            .collect();
        assert_eq!(lines.len(), 1, "{a:?}: {err}");
        assert!(lines[0].contains(says), "{a:?}: {err}");
        assert!(o.stdout.is_empty());
    }
    // A segments mission is banded in a sweep too (its own test: banded_segment_sweeps).
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_a_banded_sweep() {
    let cfg = scenario("sweep-int");
    interrupted(&["sweep", "--config", &cfg, "--draws", "5000000"], 1000);
    let _ = std::fs::remove_file(cfg);
}

/// The committed VAH01 scenario (its `[fade.uncertainty]` holds the fits' standard errors).
fn vah01() -> String {
    concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/evtol-vtc6/scenario.toml"
    )
    .to_string()
}

#[test]
fn segment_lifetime_bands_repeat_on_any_thread_count_and_keep_the_lifetime_shape() {
    let cfg = vah01();
    let args = [
        "lifetime", "--config", &cfg, "--draws", "40", "--seed", "1", "--format", "json",
    ];
    let one = eaplan_env(&args, "1");
    assert_eq!(one.stdout, eaplan_env(&args, "2").stdout);
    let v = json(&one);
    assert_eq!(v["command"], "lifetime");
    assert_eq!(v["montecarlo"]["draws"], 40);
    assert_eq!(
        v["montecarlo"]["parameters"],
        serde_json::json!(["fade[vah01].alpha", "fade[vah01].resistance_alpha"])
    );
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    // The nominal segments row, its bands and the end-reason probabilities.
    for k in [
        "scenario",
        "flights",
        "end_reason",
        "end_segment",
        "final_resistance_factor",
        "bands",
        "p_end_voltage_cutoff",
        "p_end_eol",
        "p_infeasible",
    ] {
        assert!(r.get(k).is_some(), "{k} missing in {r}");
    }
    assert_eq!(r["end_reason"], "voltage-cutoff");
    assert_eq!(r["p_end_voltage_cutoff"], 1.0);
    let b = &r["bands"];
    for m in [
        "flights",
        "total_duration_h",
        "first_dod",
        "last_dod",
        "final_soh",
        "final_resistance_factor",
    ] {
        let (p10, p50, p90) = (
            b[m]["p10"].as_f64().unwrap(),
            b[m]["p50"].as_f64().unwrap(),
            b[m]["p90"].as_f64().unwrap(),
        );
        assert!(p10 <= p50 && p50 <= p90, "{m}: {}", b[m]);
    }
    // The median life is near the nominal one (the fits' errors are centred; 40 draws).
    let nominal = r["flights"].as_f64().unwrap();
    let p50 = b["flights"]["p50"].as_f64().unwrap();
    assert!((p50 / nominal - 1.0).abs() < 0.05, "{p50} vs {nominal}");
    // CSV: the suffixed columns.
    let csv = eaplan(&[
        "lifetime", "--config", &cfg, "--draws", "8", "--format", "csv",
    ]);
    assert!(csv.status.success());
    let head = String::from_utf8(csv.stdout).unwrap();
    let head = head.lines().next().unwrap().to_string();
    for c in [
        "flights_p10",
        "final_resistance_factor_p90",
        "p_end_voltage_cutoff",
    ] {
        assert!(head.split(',').any(|h| h == c), "{c} not in {head}");
    }
}

#[test]
fn segment_lifetime_draws_need_an_uncertainty_table() {
    let text = std::fs::read_to_string(vah01()).unwrap();
    let cut = text.find("[fade.uncertainty]").unwrap();
    let end = cut + text[cut..].find("\n\n").unwrap();
    let p = std::env::temp_dir().join(format!("eaplan-mc-seg-{}.toml", std::process::id()));
    std::fs::write(&p, format!("{}{}", &text[..cut], &text[end..])).unwrap();
    let args = ["lifetime", "--config", p.to_str().unwrap(), "--draws", "5"];
    let needle = "no parameter of the scenario carries a distribution";
    refused_with(&eaplan(&args), &args, 2, needle);
}

/// The VAH01 scenario with `[pack] uncertainty` on the cell resistance as well.
fn vah01_with_pack_uncertainty(pack: &str, tag: &str) -> String {
    let text = std::fs::read_to_string(vah01()).unwrap();
    let line = "cell_resistance_ohm = 0.035077\n";
    assert!(text.contains(line), "the example's [pack] resistance line");
    let text = text.replacen(line, &format!("{line}uncertainty = {{ {pack} }}\n"), 1);
    let p = std::env::temp_dir().join(format!("eaplan-mc-pack-{tag}-{}.toml", std::process::id()));
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn the_cell_resistance_can_carry_uncertainty_and_widens_the_band() {
    let flights_band = |cfg: &str| {
        let o = eaplan(&[
            "lifetime", "--config", cfg, "--draws", "200", "--seed", "3", "--format", "json",
        ]);
        let v = json(&o);
        let b = &v["results"][0]["bands"]["flights"];
        let band = b["p90"].as_f64().unwrap() - b["p10"].as_f64().unwrap();
        (v["montecarlo"]["parameters"].clone(), band)
    };
    let cfg = vah01_with_pack_uncertainty("cell_resistance_ohm = { lognormal = 0.1 }", "r");
    let (params, wide) = flights_band(&cfg);
    let (_, narrow) = flights_band(&vah01());
    assert_eq!(
        params,
        serde_json::json!([
            "pack.cell_resistance_ohm",
            "fade[vah01].alpha",
            "fade[vah01].resistance_alpha"
        ])
    );
    // A voltage-limited life: a 10 % spread of the cell's resistance widens the flights' band.
    assert!(wide > 1.3 * narrow, "P10–P90 {wide} vs {narrow} flights");
    // Bad input: a key the pack cannot vary, and a normal that reaches a negative resistance.
    for (pack, want) in [
        ("series = { lognormal = 0.1 }", "pack.uncertainty.series"),
        (
            "cell_resistance_ohm = { normal = 0.05 }",
            "not a physical scenario",
        ),
    ] {
        let cfg = vah01_with_pack_uncertainty(pack, "bad");
        let args = ["lifetime", "--config", &cfg, "--draws", "50"];
        refused_with(&eaplan(&args), &args, 2, want);
    }
}

//! `eaplan lifetime` on segment missions: the VTC6 example's JSON, bad input (exit 2, one line
//! naming the field) and a first flight a new pack cannot fly (exit 3, naming the segment).

mod common;
use common::{eaplan, refused_with};
use std::path::{Path, PathBuf};

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/evtol-vtc6/scenario.toml")
}

/// The example scenario with `edit` applied to its text, written to a temporary file.
fn variant(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(example()).unwrap();
    let dir = std::env::temp_dir().join(format!("eaplan-segments-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, edit(text)).unwrap();
    p
}

fn fails_with(path: &Path, code: i32, needle: &str) {
    let o = eaplan(&["lifetime", "--config", path.to_str().unwrap()]);
    refused_with(&o, &path, code, needle);
}

#[test]
fn vtc6_example_gives_flights_end_reason_and_min_voltages() {
    let o = eaplan(&[
        "lifetime",
        "--config",
        example().to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = &v["summary"][0];
    assert_eq!(s["end_reason"], "voltage-cutoff");
    assert_eq!(s["end_segment"], "landing");
    let flights = s["flights"].as_u64().unwrap();
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len() as u64, flights);
    let first = results[0]["min_voltage_v"].as_f64().unwrap();
    let last = results[results.len() - 1]["min_voltage_v"]
        .as_f64()
        .unwrap();
    assert!(first > last && last >= 2.5, "{first} {last}");
    assert_eq!(results[0]["min_voltage_segment"], "landing");
    assert!(
        results[results.len() - 1]["resistance_factor"]
            .as_f64()
            .unwrap()
            > 1.0
    );
}

#[test]
fn bad_segments_are_exit_2_naming_the_field() {
    for (name, from, to, needle) in [
        (
            "zero",
            "power_w = 16.0",
            "power_w = 0.0",
            "mission.segment[1].power_w",
        ),
        (
            "negative",
            "duration_s = 800.0",
            "duration_s = -800.0",
            "mission.segment[1].duration_s",
        ),
        (
            "nan",
            "duration_s = 800.0",
            "duration_s = nan",
            "mission.segment[1].duration_s",
        ),
        (
            "inf",
            "power_w = 16.0",
            "power_w = inf",
            "mission.segment[1].power_w",
        ),
        (
            "no-r0",
            "cell_resistance_ohm",
            "# cell_resistance_ohm",
            "fade[vah01].resistance",
        ),
    ] {
        assert!(
            std::fs::read_to_string(example()).unwrap().contains(from),
            "{name}"
        );
        let p = variant(name, |t| t.replacen(from, to, 1));
        fails_with(&p, 2, needle);
    }
}

#[test]
fn no_soh_criterion_needs_a_cutoff_voltage() {
    // eol_soh = 0 (no SOH criterion) is accepted only with a voltage end of life.
    let p = variant("no-eol", |t| {
        t.replacen("cutoff_voltage_v = 2.5", "# no cutoff", 1)
            .replacen("voltage_v = 3.6", "voltage_v = 3.6\neol_soh = 0.0", 1)
    });
    fails_with(&p, 2, "battery.eol_soh");
}

#[test]
fn a_first_flight_that_reaches_the_cutoff_is_exit_3_naming_the_segment() {
    let p = variant("cutoff", |t| {
        t.replacen("cutoff_voltage_v = 2.5", "cutoff_voltage_v = 3.3", 1)
    });
    fails_with(&p, 3, "segment \"landing\"");
}

#[test]
fn a_power_scale_sweep_shortens_the_life_as_the_power_grows() {
    let o = eaplan(&[
        "sweep",
        "--config",
        example().to_str().unwrap(),
        "--power-scale",
        "0.9..1.1:0.1",
        "--format",
        "json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = v["results"].as_array().unwrap();
    let flights: Vec<u64> = r.iter().map(|x| x["flights"].as_u64().unwrap()).collect();
    assert_eq!(flights.len(), 3);
    assert!(
        flights[0] > flights[1] && flights[1] > flights[2],
        "{flights:?}"
    );
    let o = eaplan(&["sweep", "--power-scale", "0.9..1.1:0.1"]);
    assert_eq!(o.status.code(), Some(2));
}

/// `--exact` flies every segment flight by the quadrature, no table: the same end reason and
/// segment, the life within one flight of the default (the table's stated bound), and the
/// mission echoed with `exact_flights = true`; on a mission without a table it changes nothing.
#[test]
fn exact_flies_the_vtc6_life_without_the_table_within_one_flight() {
    let path = example();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "lifetime",
            "--config",
            path.to_str().unwrap(),
            "--format",
            "json",
        ];
        args.extend_from_slice(extra);
        let o = eaplan(&args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let (table, exact) = (run(&[]), run(&["--exact"]));
    let (a, b) = (&table["summary"][0], &exact["summary"][0]);
    assert_eq!(a["end_reason"], b["end_reason"]);
    assert_eq!(a["end_segment"], b["end_segment"]);
    let n = |s: &serde_json::Value| s["flights"].as_u64().unwrap();
    assert!(n(a).abs_diff(n(b)) <= 1, "{} vs {}", n(a), n(b));
    let echoed = exact.to_string();
    assert!(echoed.contains("\"exact_flights\":true"), "{echoed}");
    assert!(!table.to_string().contains("exact_flights"));
    // the paper's full discharge has no table: the same answer
    let plain = |extra: &[&str]| {
        let mut args = vec!["lifetime", "--speed", "100kmh", "--format", "json"];
        args.extend_from_slice(extra);
        let o = eaplan(&args);
        assert_eq!(o.status.code(), Some(0));
        o.stdout
    };
    assert_eq!(plain(&[]), plain(&["--exact"]));
}

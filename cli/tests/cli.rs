//! Tests against the real `eaplan` binary: exit codes, the stdout/stderr split, and the output
//! schema read back strictly (unknown or missing fields fail).

mod common;
use common::{eaplan, usage_error};
use std::io::Read;
use std::process::{Command, Output, Stdio};

use serde::Deserialize;

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepRow {
    scenario: String,
    capacity_ah: f64,
    speed_kmh: f64,
    current_a: f64,
    c_rate: f64,
    cycles: u64,
    total_endurance_h: f64,
    total_range_km: f64,
    end_reason: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OptimumRow {
    scenario: String,
    capacity_ah: f64,
    objective: String,
    speed_kmh: f64,
    current_a: f64,
    c_rate: f64,
    cycles: u64,
    total_endurance_h: f64,
    total_range_km: f64,
    end_reason: String,
    at_bound: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CycleRow {
    scenario: String,
    cycle: u64,
    capacity_ah: f64,
    soh: f64,
    endurance_h: f64,
    range_km: f64,
    cum_endurance_h: f64,
    cum_range_km: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Doc<R> {
    schema_version: u32,
    command: String,
    inputs: serde_json::Value,
    #[serde(default)]
    summary: Option<Vec<SweepRow>>,
    results: Vec<R>,
    warnings: Vec<String>,
}

#[test]
fn optimize_range_json_schema() {
    let o = eaplan(&["optimize", "--objective", "range", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: Doc<OptimumRow> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc.schema_version, 1);
    assert!(doc.warnings.is_empty(), "{:?}", doc.warnings);
    assert_eq!(doc.command, "optimize");
    assert_eq!(doc.inputs["objective"], "range");
    assert_eq!(doc.inputs["scenario"]["battery"]["capacity_ah"], 80.0);
    let names: Vec<&str> = doc.results.iter().map(|r| r.scenario.as_str()).collect();
    assert_eq!(names, ["linear", "sqrt", "sqrt-exp"]);
    let sqrt = &doc.results[1];
    assert!((sqrt.speed_kmh - 111.0).abs() <= 1.0);
    assert!(sqrt.total_range_km > 9.7e5 && sqrt.total_range_km < 9.9e5);
    assert!(!sqrt.at_bound && sqrt.objective == "range" && sqrt.end_reason == "eol");
    assert!(sqrt.cycles > 8900 && sqrt.c_rate > 0.8 && sqrt.current_a > 60.0);
    assert!(sqrt.capacity_ah == 80.0 && sqrt.total_endurance_h > 8000.0);
}

#[test]
fn optimize_table_leads_with_the_answer() {
    let o = eaplan(&[
        "optimize",
        "--objective",
        "endurance",
        "--capacity",
        "69.3Ah",
    ]);
    assert!(o.status.success());
    let out = stdout(&o);
    assert!(
        out.starts_with("Most lifetime endurance: scenario linear"),
        "{out}"
    );
    assert!(out.contains("speed_kmh"));
}

#[test]
fn sweep_csv_has_the_columns_and_rows_in_order() {
    let o = eaplan(&["sweep", "--speed", "90..110:10", "--format", "csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut r = csv::Reader::from_reader(o.stdout.as_slice());
    assert_eq!(
        r.headers().unwrap().iter().collect::<Vec<_>>(),
        [
            "scenario",
            "capacity_ah",
            "speed_kmh",
            "current_a",
            "c_rate",
            "cycles",
            "total_endurance_h",
            "total_range_km",
            "end_reason"
        ]
    );
    let rows: Vec<SweepRow> = r.deserialize().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 9);
    assert_eq!(rows[0].scenario, "linear");
    assert_eq!(rows[2].speed_kmh, 110.0);
    assert_eq!(rows[3].scenario, "sqrt");
    assert!(rows.iter().all(|r| r.cycles > 0
        && r.total_endurance_h > 0.0
        && r.total_range_km > 0.0
        && r.current_a > 0.0
        && r.c_rate > 0.0
        && r.capacity_ah == 80.0
        && r.end_reason == "eol"));
}

#[test]
fn lifetime_json_has_summary_and_history() {
    let o = eaplan(&[
        "lifetime",
        "--speed",
        "100kmh",
        "--scenario",
        "sqrt",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: Doc<CycleRow> = serde_json::from_slice(&o.stdout).unwrap();
    let summary = doc.summary.unwrap();
    assert_eq!(summary.len(), 1);
    assert_eq!(doc.results.len() as u64, summary[0].cycles);
    let last = doc.results.last().unwrap();
    assert!((last.cum_endurance_h - summary[0].total_endurance_h).abs() < 1e-6);
    assert!((last.cum_range_km - summary[0].total_range_km).abs() < 1e-6);
    assert!(
        doc.results
            .windows(2)
            .all(|w| w[1].capacity_ah <= w[0].capacity_ah
                && w[1].cycle == w[0].cycle + 1
                && w[1].soh <= w[0].soh)
    );
    assert!(
        doc.results.iter().all(|r| r.scenario == "sqrt"
            && r.endurance_h > 0.0
            && r.range_km > 0.0
            && r.soh >= 0.8)
    );
}

#[test]
fn config_default_round_trips_through_config() {
    let o = eaplan(&["config", "--default"]);
    assert!(o.status.success());
    let dir = std::env::temp_dir().join(format!("eaplan-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(&path, &o.stdout).unwrap();
    let p = path.to_str().unwrap();
    let a = eaplan(&[
        "sweep", "--speed", "100kmh", "--config", p, "--format", "csv",
    ]);
    let b = eaplan(&["sweep", "--speed", "100kmh", "--format", "csv"]);
    assert!(a.status.success(), "{}", stderr(&a));
    assert_eq!(a.stdout, b.stdout);

    // A typo in the file: one line naming the file, the line and the key.
    let typo = String::from_utf8(o.stdout)
        .unwrap()
        .replace("wing_area_m2", "wing_area");
    std::fs::write(&path, typo).unwrap();
    usage_error(&["sweep", "--config", p], "wing_area");
    usage_error(&["sweep", "--config", p], "s.toml:");
    usage_error(
        &["sweep", "--config", "/nonexistent/x.toml"],
        "invalid config: cannot read /nonexistent/x.toml: no such file",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_is_a_one_line_error_with_exit_2() {
    usage_error(&["lifetime", "--speed", "100"], "needs a unit");
    usage_error(&["lifetime", "--speed", "0kmh"], "> 0");
    usage_error(&["lifetime", "--speed", "-5kmh"], "--speed");
    usage_error(&["lifetime", "--speed", "NaNkmh"], "finite");
    usage_error(&["lifetime", "--speed", "infkmh"], "finite");
    usage_error(&["lifetime", "--speed", "100fps"], "unknown speed unit");
    usage_error(&["sweep", "--capacity", "80"], "needs a unit");
    usage_error(&["sweep", "--capacity", "80Wh"], "unknown capacity unit");
    usage_error(&["sweep", "--capacity", "0Ah"], "> 0");
    usage_error(&["sweep", "--speed", "50..150:0"], "step");
    usage_error(&["sweep", "--speed", "150..50"], "above its end");
    usage_error(
        &["sweep", "--scenario", "cubic"],
        "unknown scenario \"cubic\"",
    );
    usage_error(&["optimize", "--objective", "speed"], "--objective");
    usage_error(&["sweep", "--format", "xml"], "--format");
    usage_error(&["sweep", "--max-cycles", "0"], "--max-cycles");
    usage_error(&["frobnicate"], "frobnicate");
}

#[test]
fn closed_stdout_is_not_an_error() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(["lifetime", "--speed", "100kmh", "--format", "csv"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = child.stdout.take().unwrap();
    let mut first = [0u8; 64];
    out.read_exact(&mut first).unwrap();
    drop(out); // like `| head -c 64`
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(status.success(), "exit {status:?}: {err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn help_and_version_exit_zero() {
    assert!(eaplan(&["--help"]).status.success());
    assert!(eaplan(&["--version"]).status.success());
    assert_eq!(eaplan(&[]).status.code(), Some(2));
}

#[test]
fn plots_are_valid_svg_with_labels() {
    let dir = std::env::temp_dir().join(format!("eaplan-plot-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases: [(&[&str], &[&str]); 3] = [
        (
            &["sweep", "--speed", "60..140:10"],
            &[
                "cruise speed (km/h)",
                "total endurance (h)",
                "total range (km)",
                "sqrt-exp",
            ],
        ),
        (
            &["optimize", "--objective", "endurance"],
            &[
                "cruise speed (km/h)",
                "total endurance (h)",
                "linear",
                "km/h",
            ],
        ),
        (
            &["lifetime", "--speed", "120kmh", "--scenario", "sqrt"],
            &[
                "cycle",
                "capacity (Ah)",
                "endurance per cycle (h)",
                "range per cycle (km)",
            ],
        ),
    ];
    for (args, labels) in cases {
        let path = dir.join(format!("{}.svg", args[0]));
        let mut full: Vec<&str> = args.to_vec();
        full.extend(["--plot", path.to_str().unwrap()]);
        let o = eaplan(&full);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let svg = std::fs::read_to_string(&path).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let texts: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text())
            .collect();
        for l in labels {
            assert!(
                texts.iter().any(|t| t.contains(l)),
                "{args:?}: no label {l:?}"
            );
        }
    }
    // An unwritable path: exit 2, one line, nothing on stdout.
    usage_error(
        &["sweep", "--plot", "/nonexistent-dir/x.svg"],
        "cannot write plot",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn pack_from_flags_and_from_a_scenario_file() {
    let dir = std::env::temp_dir().join(format!("eaplan-pack-test-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("cells")).unwrap();
    let curves = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/pybamm-chen2020/constant_current.csv"
    );
    let fit = eaplan(&["discharge", "fit", "--curves", curves]);
    assert!(fit.status.success(), "{}", stderr(&fit));
    let cell = dir.join("cells/lg.json");
    std::fs::write(&cell, &fit.stdout).unwrap();

    let flags = eaplan(&[
        "sweep",
        "--speed",
        "100kmh",
        "--pack",
        "68s16p",
        "--cell",
        cell.to_str().unwrap(),
        "--cutoff-voltage",
        "2.5V",
        "--format",
        "json",
    ]);
    assert!(flags.status.success(), "{}", stderr(&flags));
    let doc: Doc<SweepRow> = serde_json::from_slice(&flags.stdout).unwrap();
    let pack = &doc.inputs["scenario"]["pack"];
    assert_eq!(pack["series"], 68);
    assert_eq!(pack["parallel"], 16);
    assert_eq!(pack["cutoff_voltage_v"], 2.5);
    assert!((doc.results[0].capacity_ah - 81.0).abs() < 0.5);

    // The same pack from a scenario file, the cell file relative to the scenario file.
    let base = String::from_utf8(eaplan(&["config", "--default"]).stdout).unwrap();
    let toml = format!(
        "{base}\n[pack]\nseries = 68\nparallel = 16\ncell_file = \"cells/lg.json\"\ncutoff_voltage_v = 2.5\n"
    );
    let scen = dir.join("pack.toml");
    std::fs::write(&scen, toml).unwrap();
    let file = eaplan(&[
        "sweep",
        "--speed",
        "100kmh",
        "--config",
        scen.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(file.status.success(), "{}", stderr(&file));
    let doc2: Doc<SweepRow> = serde_json::from_slice(&file.stdout).unwrap();
    for (a, b) in doc.results.iter().zip(&doc2.results) {
        assert_eq!(a.cycles, b.cycles);
        assert_eq!(a.total_range_km, b.total_range_km);
    }

    // Bad combinations.
    usage_error(&["sweep", "--pack", "68s16p"], "--cell");
    usage_error(&["sweep", "--cell", "electrify-1300"], "--pack");
    usage_error(
        &["sweep", "--pack", "68x16", "--cell", "electrify-1300"],
        "68s16p",
    );
    usage_error(
        &["sweep", "--pack", "68s16p", "--cell", "nope"],
        "not a built-in cell",
    );
    usage_error(
        &[
            "sweep",
            "--pack",
            "68s16p",
            "--cell",
            "electrify-1300",
            "--capacity",
            "80Ah",
        ],
        "invalid capacity_ah: cannot be combined with a pack",
    );
    std::fs::write(
        &scen,
        format!("{base}\n[pack]\nseries = 68\nparallel = 16\ncell_file = \"missing.json\"\n"),
    )
    .unwrap();
    usage_error(
        &["sweep", "--config", scen.to_str().unwrap()],
        "missing.json",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn discharge_simulate_plot() {
    let path = std::env::temp_dir().join(format!("eaplan-dis-{}.svg", std::process::id()));
    let o = eaplan(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "34W",
        "--plot",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&path).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let texts: String = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("|");
    for l in ["discharged capacity (mAh)", "voltage (V)", "current (A)"] {
        assert!(texts.contains(l), "no {l}: {texts}");
    }
    std::fs::remove_file(&path).ok();
}

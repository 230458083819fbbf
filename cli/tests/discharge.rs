//! `eaplan discharge fit | simulate` against the real binary.

use std::process::{Command, Output};

fn eaplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .output()
        .unwrap()
}

fn data(name: &str) -> String {
    format!(
        "{}/../tests/data/pybamm-chen2020/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn ok(args: &[&str]) -> String {
    let o = eaplan(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn usage_error(args: &[&str], needle: &str) {
    let o = eaplan(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    assert!(o.stdout.is_empty(), "{args:?}: stdout not empty");
    let e = String::from_utf8(o.stderr).unwrap();
    assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e}");
    assert!(e.contains(needle), "{args:?}: {e}");
}

#[test]
fn preset_reproduces_traub_table_1_as_csv() {
    let out = ok(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "34W",
        "--format",
        "csv",
    ]);
    let mut lines = out.lines();
    assert_eq!(
        lines.next(),
        Some("step,time_h,current_a,voltage_v,discharged_mah")
    );
    let row = |l: &str| {
        l.split(',')
            .map(|c| c.parse::<f64>().unwrap())
            .collect::<Vec<_>>()
    };
    let r1 = row(lines.next().unwrap());
    let r2 = row(lines.next().unwrap());
    assert!(
        (r1[3] - 11.665).abs() < 0.01 && (r1[2] - 2.914).abs() < 0.002,
        "{r1:?}"
    );
    assert!(((r1[4] - 16.19) / 16.19).abs() < 0.0015, "{r1:?}");
    assert!(
        (r2[3] - 11.601).abs() < 0.01 && (r2[2] - 2.931).abs() < 0.002,
        "{r2:?}"
    );
    assert!(((r2[4] - 32.48) / 32.48).abs() < 0.0015, "{r2:?}");
}

#[test]
fn fit_then_simulate_pybamm_9w() {
    let cell = ok(&[
        "discharge",
        "fit",
        "--curves",
        &data("constant_current.csv"),
    ]);
    let v: serde_json::Value = serde_json::from_str(&cell).unwrap();
    assert_eq!(v["schema_version"], 1);
    assert!((v["n"].as_f64().unwrap() - 0.047).abs() < 0.005);
    let dir = std::env::temp_dir().join(format!("eaplan-discharge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cell.json");
    std::fs::write(&path, &cell).unwrap();
    let p = path.to_str().unwrap();
    let out = ok(&[
        "discharge",
        "simulate",
        "--cell",
        p,
        "--power",
        "9W",
        "--cutoff-voltage",
        "2.5V",
        "--format",
        "json",
    ]);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let t = j["summary"]["endurance_h"].as_f64().unwrap() * 3600.0;
    assert!(((t - 7186.4) / 7186.4).abs() < 0.015, "{t}");
    assert_eq!(j["inputs"]["cutoff_voltage_v"], 2.5);
    assert!(j["results"].as_array().unwrap().len() > 300);
    // table form of the fit
    let table = ok(&[
        "discharge",
        "fit",
        "--curves",
        &data("constant_current.csv"),
        "--format",
        "table",
    ]);
    assert!(
        table.contains("monotone") && table.contains("warning: "),
        "{table}"
    );
    // a newer schema is refused
    let newer = cell.replacen("\"schema_version\": 1", "\"schema_version\": 9", 1);
    let np = dir.join("newer.json");
    std::fs::write(&np, newer).unwrap();
    usage_error(
        &[
            "discharge",
            "simulate",
            "--cell",
            np.to_str().unwrap(),
            "--power",
            "9W",
        ],
        "9 is newer",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = std::env::temp_dir().join(format!("eaplan-discharge-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("one.csv");
    std::fs::write(
        &f,
        "set_current_a,discharged_mah,voltage_v\n1,0,4\n1,10,3.9\n1,20,3.8\n",
    )
    .unwrap();
    let one = f.to_str().unwrap();
    usage_error(
        &["discharge", "fit", "--curves", one],
        "give it with --n VALUE",
    );
    assert!(ok(&["discharge", "fit", "--curves", one, "--n", "0.05"]).contains("\"n\": 0.05"));
    let g = dir.join("bad.csv");
    std::fs::write(
        &g,
        "set_current_a,discharged_mah,voltage_v\n1,0,4\n1,abc,3.9\n",
    )
    .unwrap();
    usage_error(
        &["discharge", "fit", "--curves", g.to_str().unwrap()],
        "bad.csv:3: column discharged_mah: \"abc\" is not a number",
    );
    usage_error(
        &["discharge", "fit", "--curves", "/nonexistent/c.csv"],
        "cannot open /nonexistent/c.csv",
    );
    usage_error(
        &[
            "discharge",
            "simulate",
            "--preset",
            "electrify-1300",
            "--power",
            "34",
        ],
        "needs a unit",
    );
    usage_error(
        &[
            "discharge",
            "simulate",
            "--preset",
            "nope",
            "--power",
            "34W",
        ],
        "unknown cell preset",
    );
    usage_error(
        &[
            "discharge",
            "simulate",
            "--preset",
            "electrify-1300",
            "--power",
            "3kW",
            "--cutoff-voltage",
            "10V",
        ],
        "cannot deliver 3000 W at D = 0",
    );
    usage_error(
        &[
            "discharge",
            "simulate",
            "--preset",
            "electrify-1300",
            "--power",
            "34W",
            "--steps-per-hour",
            "0",
        ],
        "steps-per-hour",
    );
    usage_error(&["discharge", "simulate", "--power", "34W"], "required");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn table_reports_end_reason() {
    let out = ok(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "34W",
        "--cutoff-voltage",
        "10.5V",
    ]);
    assert!(
        out.lines().nth(2).unwrap().contains("cutoff-voltage"),
        "{out}"
    );
}

//! `eaplan discharge fit | simulate` against the real binary.

mod common;
use common::{eaplan, usage_error, usage_error_of};
use std::process::{Command, Output};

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
    // table form of the fit: the table on stdout, its warnings on stderr (never on stdout: F15)
    for format in ["table", "json"] {
        let o = eaplan(&[
            "discharge",
            "fit",
            "--curves",
            &data("constant_current.csv"),
            "--format",
            format,
        ]);
        assert!(o.status.success());
        let (out, err) = (
            String::from_utf8(o.stdout).unwrap(),
            String::from_utf8(o.stderr).unwrap(),
        );
        assert!(!out.contains("warning: "), "{format}: {out}");
        assert!(err.lines().count() >= 1, "{format}: {err}");
        assert!(err.lines().all(|l| l.starts_with("warning: ")), "{err}");
        if format == "table" {
            assert!(out.contains("monotone"), "{out}");
        }
    }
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
        "cannot read /nonexistent/c.csv: no such file",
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

// ---------------------------------------------------------------------------------------------
// Regression tests of the bad-input audit (shared/audits/badinput-2026-12-15.md), fixtures made
// in a temp dir as its appendix does.

struct Scratch(std::path::PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("eaplan-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        Scratch(d)
    }
    fn write(&self, name: &str, text: &str) -> String {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The PyBaMM curves: (header, data rows), the provenance comment dropped.
fn pybamm_rows() -> (String, Vec<String>) {
    let text = std::fs::read_to_string(data("constant_current.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let hdr = lines.next().unwrap().to_string();
    (hdr, lines.map(str::to_string).collect())
}

fn csv_text(hdr: &str, rows: &[String]) -> String {
    let mut s = format!("{hdr}\n");
    for r in rows {
        s.push_str(r);
        s.push('\n');
    }
    s
}

/// The rows of the curve at `current`, voltages reversed (the audit's `rev`).
fn reversed(rows: &[String], current: &str) -> Vec<String> {
    let cr: Vec<Vec<&str>> = rows
        .iter()
        .filter(|r| r.starts_with(&format!("{current},")))
        .map(|r| r.split(',').collect())
        .collect();
    cr.iter()
        .zip(cr.iter().rev())
        .map(|(a, b)| format!("{},{}", a[..4].join(","), b[4]))
        .collect()
}

const RAT: &str = r#"{"schema_version": 1, "name": "electrify-1300", "n": 0.05, "capacity_mah": 1300.0,
 "curve": {"model": "rational", "a": 12.3063, "b": B, "c": C, "d": D, "e": E, "f": F},
 "d_range_mah": [0.0, 1300.0]}"#;

fn rational_cell(b: f64, c: f64, d: f64, e: f64, f: f64) -> String {
    RAT.replace("B", &format!("{b:e}"))
        .replace("C", &format!("{c:e}"))
        .replace("D", &format!("{d:e}"))
        .replace("E", &format!("{e:e}"))
        .replace("F", &format!("{f:e}"))
}

fn simulate_9w(cell: &str) -> Output {
    eaplan(&[
        "discharge",
        "simulate",
        "--power",
        "9W",
        "--format",
        "json",
        "--cell",
        cell,
    ])
}

#[test]
fn f5_rising_rational_cell_is_refused() {
    let s = Scratch::new("f5");
    // rat_increasing: c = +0.05, e = 0
    let cell = s.write(
        "rat_increasing.json",
        &rational_cell(-0.000328, 0.05, -4.7809e-7, 0.0, 1.4086e-10),
    );
    usage_error_of(&simulate_9w(&cell), "increases with D");
    let o = eaplan(&[
        "sweep", "--speed", "100..101", "--pack", "68s16p", "--cell", &cell,
    ]);
    usage_error_of(&o, "increases with D");
}

#[test]
fn f6_double_pole_between_samples_is_refused_fast() {
    let s = Scratch::new("f6");
    let r = 650.3_f64;
    let cell = s.write(
        "rat_double_pole.json",
        &rational_cell(-2.0 / r, -0.008112, 1.0 / (r * r), -7.7835e-7, 0.0),
    );
    let t = std::time::Instant::now();
    usage_error_of(&simulate_9w(&cell), "pole");
    assert!(t.elapsed().as_secs() < 10, "{:?}", t.elapsed());
}

#[test]
fn f7_huge_voltage_row_is_refused_and_no_null_is_written() {
    let s = Scratch::new("f7");
    let (hdr, mut rows) = pybamm_rows();
    let mut p: Vec<String> = rows[100].split(',').map(str::to_string).collect();
    p[4] = "1e308".into();
    rows[100] = p.join(",");
    let f = s.write("huge_v.csv", &csv_text(&hdr, &rows));
    for format in ["json", "table"] {
        let o = eaplan(&["discharge", "fit", "--curves", &f, "--format", format]);
        // line 102: header on line 1, data row 100 (0-based) on line 102
        usage_error_of(
            &o,
            "huge_v.csv:102: column voltage_v: voltage 1e308 V is outside",
        );
    }
    // an ordinary fit has no null anywhere
    let out = ok(&[
        "discharge",
        "fit",
        "--curves",
        &data("constant_current.csv"),
    ]);
    assert!(!out.contains("null"), "{out}");
}

#[test]
fn f8_extreme_cells_exit_2_naming_the_field() {
    let s = Scratch::new("f8");
    let base = rational_cell(-0.000328, -0.008112, -4.7809e-7, -7.7835e-7, 1.4086e-10);
    let huge_a = s.write(
        "rat_huge_a.json",
        &base.replace("\"a\": 12.3063", "\"a\": 1e308"),
    );
    usage_error_of(&simulate_9w(&huge_a), "curve.a: F(0) = a = ");
    let n1 = s.write(
        "rat_n_near1.json",
        &base.replace("\"n\": 0.05", "\"n\": 0.999999"),
    );
    usage_error_of(
        &simulate_9w(&n1),
        "invalid n = 0.999999: expected a finite number in [0, 0.5]",
    );
    let cap = s.write(
        "cap_huge.json",
        &base
            .replace("\"capacity_mah\": 1300.0", "\"capacity_mah\": 1e308")
            .replace("[0.0, 1300.0]", "[0.0, 1e308]"),
    );
    usage_error_of(&simulate_9w(&cap), "invalid capacity_mah = 1e308 mAh");
    // F2 / F12 through the march: too small a power, too fine a step
    let o = eaplan(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "1e-300W",
    ]);
    usage_error_of(&o, "steps_per_hour = 180, above the limit of 5000000 steps");
    let o = eaplan(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "34W",
        "--steps-per-hour",
        "4294967295",
    ]);
    usage_error_of(&o, "steps-per-hour");
    let o = eaplan(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "1e308W",
    ]);
    usage_error_of(&o, "invalid power = 1e308 W");
}

#[test]
fn f11_non_regular_files_are_refused() {
    let s = Scratch::new("f11");
    let dir = s.0.to_str().unwrap().to_string();
    let o = eaplan(&["discharge", "fit", "--curves", &dir]);
    usage_error_of(&o, "is a directory");
    usage_error_of(&simulate_9w(&dir), "is a directory");
    if std::path::Path::new("/dev/zero").exists() {
        let t = std::time::Instant::now();
        let o = eaplan(&["discharge", "fit", "--curves", "/dev/zero"]);
        usage_error_of(&o, "cannot read /dev/zero: is not a regular file");
        usage_error_of(&simulate_9w("/dev/zero"), "is not a regular file");
        assert!(t.elapsed().as_secs() < 10);
    }
    // a FIFO
    let fifo = s.0.join("curves.fifo");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        let o = eaplan(&["discharge", "fit", "--curves", fifo.to_str().unwrap()]);
        usage_error_of(&o, "is not a regular file");
    }
}

#[test]
fn f15_rising_curves_are_refused() {
    let s = Scratch::new("f15");
    let (hdr, rows) = pybamm_rows();
    // every curve reversed
    let mut all = Vec::new();
    for c in ["1.0000", "2.5000", "5.0000", "10.0000"] {
        all.extend(reversed(&rows, c));
    }
    let f = s.write("all_rising.csv", &csv_text(&hdr, &all));
    let o = eaplan(&["discharge", "fit", "--curves", &f]);
    usage_error_of(&o, "the 1 A curve's voltage rises by");
    // only the 1 A curve reversed: that curve is named
    let mut one = reversed(&rows, "1.0000");
    one.extend(rows.iter().filter(|r| !r.starts_with("1.0000,")).cloned());
    let f = s.write("rising.csv", &csv_text(&hdr, &one));
    let o = eaplan(&["discharge", "fit", "--curves", &f]);
    usage_error_of(
        &o,
        "rising.csv:2: column voltage_v: the 1 A curve's voltage rises by",
    );
    // rows at 1e-300 V
    let tiny: Vec<String> = rows
        .iter()
        .enumerate()
        .map(|(k, r)| {
            if k % 2 == 1 {
                let p: Vec<&str> = r.split(',').collect();
                format!("{},1e-300", p[..4].join(","))
            } else {
                r.clone()
            }
        })
        .collect();
    let f = s.write("tiny_v.csv", &csv_text(&hdr, &tiny));
    let o = eaplan(&["discharge", "fit", "--curves", &f]);
    usage_error_of(
        &o,
        "tiny_v.csv:3: column voltage_v: voltage 1e-300 V is outside",
    );
}

#[test]
fn f22_echoed_values_are_truncated() {
    let s = Scratch::new("f22");
    let (hdr, rows) = pybamm_rows();
    let mut lines: Vec<String> = rows[..10].to_vec();
    lines.push(format!("1.0000,1,1,{},4.0", "9".repeat(1_000_000)));
    lines.extend(rows[10..].iter().cloned());
    let f = s.write("longline.csv", &csv_text(&hdr, &lines));
    let o = eaplan(&["discharge", "fit", "--curves", &f]);
    usage_error_of(&o, "longline.csv:12: column discharged_mah:");
    let e = String::from_utf8(o.stderr).unwrap();
    assert!(
        e.len() < 300,
        "{} bytes: {}",
        e.len(),
        &e[..300.min(e.len())]
    );
    assert!(e.contains('…'), "{e}");
    // a 1 MB non-numeric cell
    let mut lines: Vec<String> = rows[..3].to_vec();
    lines.push(format!("1.0000,1,1,{},4.0", "x".repeat(1_000_000)));
    let f = s.write("longtext.csv", &csv_text(&hdr, &lines));
    let o = eaplan(&["discharge", "fit", "--curves", &f]);
    usage_error_of(&o, "is not a number");
    assert!(o.stderr.len() < 300, "{} bytes", o.stderr.len());
}

/// The fit's warnings are the library's list in the cell (`warnings`, what Python raises), and
/// the CLI prints exactly those words, one `warning:` line each, in every format (issue 18).
#[test]
fn the_fit_warnings_are_the_cells_word_for_word() {
    let f = data("constant_current.csv");
    for format in ["json", "table"] {
        let o = eaplan(&["discharge", "fit", "--curves", &f, "--format", format]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let printed: Vec<String> = String::from_utf8(o.stderr)
            .unwrap()
            .lines()
            .map(|l| l.strip_prefix("warning: ").unwrap().to_string())
            .collect();
        let cell: serde_json::Value =
            serde_json::from_str(&ok(&["discharge", "fit", "--curves", &f])).unwrap();
        let listed: Vec<String> = cell["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap().to_string())
            .collect();
        assert_eq!(listed.len(), 3, "{listed:?}");
        assert_eq!(printed, listed, "{format}");
    }
}

//! Regression tests of the second bad-input audit's findings on the fit surface
//! (`../shared/audits/badinput-2026-12-20.md`, G4, G9, G12; issue 18), each named after its
//! finding. Limits are tested by their refusal, never by timing a long run.

mod common;
use common::{eaplan, refused_with, usage_error};

struct Scratch(std::path::PathBuf);

impl Scratch {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("eaplan-auditfit-{tag}-{}", std::process::id()));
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

/// Two missions of a take-off (10 A for 60 s), a cruise (3 A, then 4 A in the second mission,
/// for 600 s) and a landing (10 A for 60 s), sampled every second, with the voltage
/// `v(mission, t s, discharged mAh, i A)`; columns as in the VAH01 traces.
fn missions(v: impl Fn(usize, f64, f64, f64) -> f64) -> String {
    let mut s = String::from("mission_number,t_mission_s,current_A,voltage_V\n");
    for m in 0..2 {
        let mut d = 0.0;
        for k in 0..=720 {
            let t = k as f64;
            let i = if (60.0..660.0).contains(&t) {
                3.0 + m as f64
            } else {
                10.0
            };
            s.push_str(&format!("{m},{t},{},{:.4}\n", -i, v(m, t, d, i)));
            d += i / 3.6;
        }
    }
    s
}

/// Traub's cell `V = F(D)/iⁿ`, `F = 4.2 − 0.4 D/C`, `n = 0.05`, `C = 3000` mAh.
fn falling(_: usize, _: f64, d: f64, i: f64) -> f64 {
    (4.2 - 0.4 * d / 3000.0) / i.powf(0.05)
}

const RECORD_ARGS: [&str; 8] = [
    "--time-col",
    "t_mission_s",
    "--current-col",
    "current_A",
    "--voltage-col",
    "voltage_V",
    "--record-col",
    "mission_number",
];

fn fit_records(file: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["discharge", "fit", "--records", file];
    args.extend(RECORD_ARGS);
    args.extend(extra);
    eaplan(&args)
}

#[test]
fn g9_a_voltage_that_rises_through_a_discharge_is_refused() {
    let s = Scratch::new("g9");
    let ok = s.write("ok.csv", &missions(falling));
    let o = fit_records(&ok, &["--format", "table"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // the audit's case: 3.0 + 0.003 V per sample, rising through every discharge
    let rising = s.write("rising.csv", &missions(|_, t, _, _| 3.0 + 0.003 * t / 5.0));
    refused_with(
        &fit_records(&rising, &[]),
        &rising,
        2,
        "column voltage_V: record \"0\": the voltage rises by 0.100 V (from 3.054 V at 90 s to 3.154 V at 257 s) at a steady 3.000 A, more than the 0.1 V accepted",
    );
    // a variant the audit did not list: a falling take-off, then a cruise that climbs
    let climb = s.write(
        "climb.csv",
        &missions(|m, t, d, i| {
            if i < 5.0 {
                3.7 + 4e-4 * (t - 60.0)
            } else {
                falling(m, t, d, i)
            }
        }),
    );
    refused_with(
        &fit_records(&climb, &[]),
        &climb,
        2,
        "record \"0\": the voltage rises",
    );
}

#[test]
fn g9_a_degenerate_records_fit_warns_in_words() {
    let s = Scratch::new("g9w");
    let flat = s.write("flat.csv", &missions(|_, _, _, _| 3.7));
    let o = fit_records(&flat, &["--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cell: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w: Vec<&str> = cell["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        w.iter()
            .any(|w| w.starts_with("n = 0 is at an end of the searched range")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.starts_with("F(D) falls by only 0.0000 V")),
        "{w:?}"
    );
    // the CLI prints the library's words, one line each, and nothing else
    let err = String::from_utf8(o.stderr).unwrap();
    let printed: Vec<&str> = err
        .lines()
        .map(|l| l.strip_prefix("warning: ").unwrap())
        .collect();
    assert_eq!(printed, w);
    // a sound fit of the same shape warns nothing
    let ok = s.write("ok.csv", &missions(falling));
    let o = fit_records(&ok, &["--format", "json"]);
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn g12_a_huge_value_is_echoed_short() {
    let s = Scratch::new("g12");
    let huge = format!("1{}", "0".repeat(308));
    let text = missions(falling).replacen(",-10,3.7433\n", &format!(",-10,{huge}\n"), 1);
    assert!(text.contains(&huge));
    let f = s.write("huge.csv", &text);
    let err = refused_with(
        &fit_records(&f, &[]),
        &f,
        2,
        "column voltage_V: 1e308 V is outside [0.1, 100] V",
    );
    assert!(err.len() < 200, "{err}");
    let text = missions(falling).replacen(",-10,", &format!(",-{huge},"), 1);
    let f = s.write("huge_i.csv", &text);
    let err = refused_with(
        &fit_records(&f, &[]),
        &f,
        2,
        "column current_A: |1e308| A is above",
    );
    assert!(err.len() < 200, "{err}");
}

#[test]
fn g12_a_misspelled_record_column_names_the_flag_and_the_columns() {
    let s = Scratch::new("g12r");
    let f = s.write("ok.csv", &missions(falling));
    usage_error(
        &[
            "discharge",
            "fit",
            "--records",
            &f,
            "--time-col",
            "t_mission_s",
            "--current-col",
            "current_A",
            "--voltage-col",
            "voltage_V",
            "--record-col",
            "mission_nmuber",
        ],
        "missing record column \"mission_nmuber\" (map it with --record-col); found mission_number",
    );
    // without --record-col and without a `record` column the file is one record: here its
    // time goes back at the second mission, which the message says
    usage_error(
        &[
            "discharge",
            "fit",
            "--records",
            &f,
            "--time-col",
            "t_mission_s",
            "--current-col",
            "current_A",
            "--voltage-col",
            "voltage_V",
        ],
        "time 0 s goes back from 720 s within a record",
    );
}

#[test]
fn g4_a_flight_count_beyond_the_cycle_cap_is_refused_naming_the_line() {
    let s = Scratch::new("g4");
    let f = s.write(
        "huge.csv",
        "missions_before_rpt,rpt_capacity_Ah\n0,3.09\n50,3.0\n1e300,2.9\n",
    );
    usage_error(
        &["fade", "fit", "--capacity", &f],
        "huge.csv:4: column missions_before_rpt: flights 1e300 is above the accepted 1e8 (the cycle cap of a life)",
    );
    let r = s.write("r.csv", "n,r\n0,0.03\n50,0.031\n200000000,0.032\n");
    usage_error(
        &["fade", "fit", "--resistance", &r, "--x", "n", "--y", "r"],
        "r.csv:4: column n: flights 200000000 is above the accepted 1e8",
    );
}

#[test]
fn g4_many_capacity_checks_are_fitted_on_bin_means_and_say_so() {
    // The limit of a capacity-check file (10⁶ rows) is kept; above 2000 checks the laws are
    // fitted to weighted bin means (seconds for 10⁶ rows, not minutes), which a warning states.
    let s = Scratch::new("g4b");
    let mut t = String::from("missions_before_rpt,rpt_capacity_Ah\n");
    for k in 0..3000 {
        let e = ((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0;
        t.push_str(&format!(
            "{k},{}\n",
            3.0 * (1.0 - 0.004 * f64::from(k).sqrt()) + 0.002 * e
        ));
    }
    let f = s.write("many.csv", &t);
    let o = eaplan(&["fade", "fit", "--capacity", &f, "--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["chosen"], "sqrt");
    assert_eq!(v["envelope"]["points"], 3000);
    let w = v["warnings"][0].as_str().unwrap();
    assert!(
        w.starts_with("3000 capacity checks: the laws are fitted to the means of "),
        "{w}"
    );
    let alpha = v["laws"][1]["params"]["alpha"].as_f64().unwrap();
    assert!((alpha / 0.004 - 1.0).abs() < 1e-3, "{alpha}");
}

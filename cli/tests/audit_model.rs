//! Regression tests of the bad-input audit of 2026-12-15 (issue 9) that concern the model and
//! the studies, named after their finding: F2 (pack step cap), F3 (honest UAM headline), F4 and
//! F8 (physical ranges), F10 (tiny legs), F12 (resource limits), F13 (laws that never fade),
//! F14 (packs that cannot start), F19 (a config that is not a file), F21 (validity warnings).
//! Each runs the real binary with fixtures made in a scratch directory, and every bad input must
//! give exit 2, one line on stderr, nothing on stdout, in bounded time.

mod common;

use std::path::PathBuf;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn eaplan(args: &[&str]) -> (Output, Duration) {
    let t = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .output()
        .expect("run eaplan");
    (o, t.elapsed())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit `code`, one line on stderr containing `needle`, nothing on stdout, within 20 s.
#[track_caller]
fn assert_refused(code: i32, args: &[&str], needle: &str) {
    let (o, dt) = eaplan(args);
    common::refused_with(&o, &args, code, needle);
    assert!(dt < Duration::from_secs(20), "{args:?} took {dt:?}");
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("eaplan-audit-model-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The default scenario with one line replaced, written to `dir/name.toml`.
fn config(dir: &std::path::Path, name: &str, old: &str, new: &str) -> String {
    let (o, _) = eaplan(&["config", "--default"]);
    let base = String::from_utf8(o.stdout).unwrap();
    assert!(base.contains(old), "{old}");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, base.replacen(old, new, 1)).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn f2_a_pack_march_past_its_step_cap_is_refused_not_truncated() {
    let dir = scratch("f2");
    let huge = config(
        &dir,
        "sph",
        "[[fade]]",
        "[pack]\nseries = 68\nparallel = 16\ncell_preset = \"electrify-1300\"\nsteps_per_hour = 4294967295\n\n[[fade]]",
    );
    assert_refused(
        2,
        &["sweep", "--speed", "100..101", "--config", &huge],
        "steps_per_hour",
    );
    for pack in ["10000s10000p", "1000000s1000000p"] {
        assert_refused(
            2,
            &[
                "sweep",
                "--speed",
                "100..101",
                "--pack",
                pack,
                "--cell",
                "electrify-1300",
            ],
            "steps",
        );
    }
}

#[test]
fn f3_the_headline_says_how_lives_ended_and_a_tie_is_not_a_ranking() {
    let (o, _) = eaplan(&[
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "1km",
        "--max-cycles",
        "100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    let first = out.lines().next().unwrap();
    assert!(first.starts_with("No ranking"), "{first}");
    assert!(first.contains("cycle cap of 100"), "{first}");
    assert!(!first.contains("before end of life"), "{first}");
    assert!(!out.contains("is the best battery"), "{out}");
    assert!(stderr(&o).contains("warning: "), "{}", stderr(&o));
    // A 60 km leg: the best life ends on the DOD limit, and the headline says so.
    let (o, _) = eaplan(&["optimize", "--mission", "uam", "--leg", "60km"]);
    let out = String::from_utf8(o.stdout.clone()).unwrap();
    let first = out.lines().next().unwrap();
    assert!(first.contains("needed more than DOD 50 %"), "{first}");
    // The JSON warnings carry the cap.
    let (o, _) = eaplan(&[
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "1km",
        "--max-cycles",
        "100",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = v["warnings"].as_array().unwrap();
    assert!(
        w.iter().any(|x| x.as_str().unwrap().contains("cycle cap")),
        "{w:?}"
    );
}

#[test]
fn f4_f8_inputs_outside_their_physical_range_are_refused_naming_the_input() {
    let dir = scratch("f8");
    assert_refused(
        2,
        &[
            "optimize",
            "--mission",
            "uam",
            "--leg",
            "50km",
            "--capacity",
            "1e308Ah",
        ],
        "battery.capacity_ah",
    );
    for (name, old, new, field) in [
        (
            "mass",
            "mass_kg = 600.0",
            "mass_kg = 1e300",
            "aircraft.mass_kg",
        ),
        (
            "wing",
            "wing_area_m2 = 10.0",
            "wing_area_m2 = 1e308",
            "aircraft.wing_area_m2",
        ),
        (
            "cap",
            "capacity_ah = 80.0",
            "capacity_ah = 1e308",
            "battery.capacity_ah",
        ),
        (
            "volt",
            "voltage_v = 250.0",
            "voltage_v = 1e308",
            "battery.voltage_v",
        ),
        (
            "tiny",
            "voltage_v = 250.0",
            "voltage_v = 1e-308",
            "battery.voltage_v",
        ),
    ] {
        let path = config(&dir, name, old, new);
        assert_refused(
            2,
            &["sweep", "--speed", "100..101", "--config", &path],
            field,
        );
    }
    for cap in ["1e300Ah", "1e-320Ah"] {
        assert_refused(
            2,
            &["sweep", "--speed", "100..100", "--capacity", cap],
            "capacity_ah",
        );
    }
    for speed in ["1e-300kmh", "1e300kmh"] {
        assert_refused(
            2,
            &["lifetime", "--speed", speed, "--max-cycles", "3"],
            "speed",
        );
    }
}

#[test]
fn f10_a_subnormal_leg_is_refused_at_once() {
    for leg in ["1e-320km", "1e-308km", "1e-18km"] {
        assert_refused(2, &["optimize", "--mission", "uam", "--leg", leg], "leg");
    }
}

#[test]
fn f12_requests_beyond_the_stated_limits_are_refused() {
    let dir = scratch("f12");
    let zero = config(&dir, "zero", "alpha = 0.00241", "alpha = 0.0");
    assert_refused(
        2,
        &[
            "lifetime",
            "--speed",
            "100kmh",
            "--config",
            &zero,
            "--scenario",
            "sqrt",
            "--max-cycles",
            "100000000",
        ],
        "history",
    );
    assert_refused(2, &["sweep", "--speed", "50..150:0.0001"], "at most");
    assert_refused(
        2,
        &[
            "discharge",
            "simulate",
            "--preset",
            "electrify-1300",
            "--power",
            "34W",
            "--steps-per-hour",
            "4294967295",
        ],
        "steps-per-hour",
    );
}

#[test]
fn f13_a_law_that_never_fades_answers_at_once() {
    let dir = scratch("f13");
    let zero = config(&dir, "zero", "alpha = 0.00241", "alpha = 0.0");
    let (o, dt) = eaplan(&[
        "sweep",
        "--speed",
        "100..100",
        "--config",
        &zero,
        "--scenario",
        "sqrt",
        "--max-cycles",
        "100000000",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dt < Duration::from_secs(5), "{dt:?}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["results"][0]["cycles"], 100_000_000);
    assert_eq!(v["results"][0]["end_reason"], "cycle-cap");
    // Beyond the cap's own limit: refused by the parser.
    assert_refused(
        2,
        &[
            "sweep",
            "--speed",
            "100..100",
            "--max-cycles",
            "18446744073709551615",
        ],
        "max-cycles",
    );
}

#[test]
fn f14_a_pack_that_cannot_start_is_bad_input_not_an_answer() {
    let dir = scratch("f14");
    let (o, _) = eaplan(&[
        "discharge",
        "fit",
        "--curves",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/data/pybamm-chen2020/constant_current.csv"
        ),
    ]);
    let cell = dir.join("lgm50.json");
    std::fs::write(&cell, &o.stdout).unwrap();
    let cell = cell.to_str().unwrap();
    for args in [
        vec!["sweep", "--speed", "100..101"],
        vec!["optimize"],
        vec!["optimize", "--mission", "uam", "--leg", "50km"],
        vec!["lifetime", "--speed", "100kmh"],
    ] {
        let mut a = args.clone();
        a.extend(["--pack", "68s16p", "--cell", cell, "--cutoff-voltage", "5V"]);
        assert_refused(2, &a, "cannot");
    }
    // A pack too small for the leg at every speed is a valid request no speed can fly: exit 3,
    // saying why, never "DOD inf %".
    let (o, _) = eaplan(&[
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--pack",
        "1s1p",
        "--cell",
        "electrify-1300",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(!stderr(&o).contains("inf"), "{}", stderr(&o));
}

#[test]
fn f19_a_config_that_is_not_a_file_says_what_it_is() {
    let dir = scratch("f19");
    assert_refused(
        2,
        &[
            "sweep",
            "--speed",
            "100..101",
            "--config",
            dir.to_str().unwrap(),
        ],
        "is a directory",
    );
    assert_refused(
        2,
        &["sweep", "--speed", "100..101", "--config", "/dev/null"],
        "not a regular file",
    );
}

#[test]
fn f21_answers_outside_the_model_validity_carry_a_warning() {
    let (o, _) = eaplan(&[
        "lifetime",
        "--speed",
        "1kmh",
        "--max-cycles",
        "3",
        "--format",
        "json",
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert!(w.iter().any(|x| x.contains("stall speed")), "{w:?}");
    assert!(stderr(&o).contains("warning: "), "{}", stderr(&o));
    let (o, _) = eaplan(&[
        "sweep",
        "--speed",
        "100..101",
        "--pack",
        "1s1p",
        "--cell",
        "electrify-1300",
    ]);
    assert!(stderr(&o).contains("50 C"), "{}", stderr(&o));
    // A plausible answer has no warning.
    let (o, _) = eaplan(&[
        "optimize",
        "--mission",
        "uam",
        "--leg",
        "50km",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["warnings"], serde_json::json!([]));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

#[test]
fn a_partial_scenario_file_overrides_the_defaults_and_says_which_it_used() {
    let dir = scratch("partial");
    let path = dir.join("p.toml");
    std::fs::write(&path, "[battery]\ncapacity_ah = 69.3\n").unwrap();
    let (o, _) = eaplan(&[
        "sweep",
        "--speed",
        "100..100",
        "--config",
        path.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["inputs"]["scenario"]["battery"]["capacity_ah"], 69.3);
    assert_eq!(v["inputs"]["scenario"]["battery"]["voltage_v"], 250.0);
    assert_eq!(v["results"].as_array().unwrap().len(), 3);
    let err = stderr(&o);
    assert!(
        err.starts_with("note: the scenario file leaves out [aircraft] (all keys)"),
        "{err}"
    );
    assert!(
        err.contains("battery.voltage_v") && !err.contains("battery.capacity_ah"),
        "{err}"
    );
}

/// Audit 2 (2026-12-20), finding G8: a cutoff at or above the fresh cell's open-circuit voltage
/// F(0) is bad input (exit 2) naming `pack.cutoff_voltage_v`, the value and F(0) — not exit 3
/// calling the cell's loaded voltage "the cutoff voltage"; variants below, at and far above.
#[test]
fn g8_cutoff_above_the_fresh_cell_is_bad_input_naming_the_field() {
    let vtc6 = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/evtol-vtc6/scenario.toml"
    );
    let text = std::fs::read_to_string(vtc6).unwrap();
    let dir = std::env::temp_dir().join(format!("eaplan-g8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (cutoff, code) in [("5.0", 2), ("4.5", 2), ("1e300", 2), ("4.0", 0)] {
        let path = dir.join(format!("cutoff-{cutoff}.toml"));
        let file = text.replace(
            "cutoff_voltage_v = 2.5",
            &format!("cutoff_voltage_v = {cutoff}"),
        );
        assert_ne!(file, text);
        std::fs::write(&path, file).unwrap();
        let p = path.to_str().unwrap();
        let o = common::eaplan(&["lifetime", "--config", p, "--max-cycles", "5"]);
        if code == 0 {
            // Below F(0) the pack starts; a high cutoff shortens flights, it is not an error.
            assert_ne!(o.status.code(), Some(2), "{}", common::stderr(&o));
            continue;
        }
        let err = common::refused_with(&o, &p, code, "invalid pack.cutoff_voltage_v = ");
        assert!(err.contains("F(0) = 4.44"), "{err}");
        assert!(!err.contains("3.707"), "{err}");
    }
}

/// Audit 2, finding G8: a segment whose power the fresh pack cannot deliver names its
/// `power_w` and the most the pack delivers above its cutoff (infeasible: exit 3).
#[test]
fn g8_a_segment_the_fresh_pack_cannot_power_names_its_power_w() {
    let vtc6 = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/evtol-vtc6/scenario.toml"
    );
    let text = std::fs::read_to_string(vtc6).unwrap();
    let dir = std::env::temp_dir().join(format!("eaplan-g8p-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for power in ["1000000.0", "20000.0"] {
        let path = dir.join(format!("power-{power}.toml"));
        let file = text.replace("power_w = 16.0", &format!("power_w = {power}"));
        std::fs::write(&path, file).unwrap();
        let p = path.to_str().unwrap();
        let o = common::eaplan(&["lifetime", "--config", p]);
        let err = common::refused_with(&o, &p, 3, "segment \"cruise\": its power_w = ");
        assert!(err.contains("W the fresh pack delivers"), "{err}");
    }
}

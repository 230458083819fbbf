//! Regression tests of the bad-input audit of 2026-12-15 (`shared/audits/badinput-2026-12-15.md`,
//! issue 9) that concern the command-line front end, named after their finding: F1 (units),
//! F9 (plot files), F16 (thread count), F17 (unwritable stdout), F18 (missing command),
//! F20 (cell sanitising), F22 (echoed values). Each runs the real binary.

mod common;
use common::{eaplan, json, run_with_deadline, stderr, stdout, usage_error};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_eaplan")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("audit", name)
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

/// The default scenario file with `old` replaced by `new`, written to `dir/name`.
fn config_with(dir: &Path, name: &str, old: &str, new: &str) -> PathBuf {
    let base = stdout(&eaplan(&["config", "--default"]));
    assert!(base.contains(old), "{old:?} not in the default config");
    let path = dir.join(name);
    std::fs::write(&path, base.replacen(old, new, 1)).unwrap();
    path
}

#[test]
fn f1_mega_is_not_milli() {
    // 1MW is a megawatt: exit 0 with 1e6 W, or a bad-input refusal that does not read milli.
    let o = eaplan(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "1MW",
        "--format",
        "json",
    ]);
    match o.status.code() {
        Some(0) => assert_eq!(json(&o)["summary"]["power_w"], 1e6),
        Some(2) => assert!(!stderr(&o).contains("mW"), "{}", stderr(&o)),
        c => panic!("exit {c:?}: {}", stderr(&o)),
    }
    let o = eaplan(&[
        "discharge",
        "simulate",
        "--preset",
        "electrify-1300",
        "--power",
        "2kW",
        "--format",
        "json",
    ]);
    if o.status.success() {
        assert_eq!(json(&o)["summary"]["power_w"], 2000.0);
    }
    usage_error(
        &[
            "sweep",
            "--speed",
            "100..100",
            "--capacity",
            "80MAh",
            "--scenario",
            "sqrt",
        ],
        "unknown capacity unit \"MAh\"",
    );
    usage_error(
        &[
            "discharge",
            "simulate",
            "--preset",
            "electrify-1300",
            "--power",
            "34W",
            "--cutoff-voltage",
            "10MV",
        ],
        "unknown voltage unit \"MV\"",
    );
    usage_error(
        &["sweep", "--speed", "100..100", "--capacity", "80mah"],
        "ambiguous capacity unit",
    );
    // kilo forms are understood.
    let o = eaplan(&[
        "sweep",
        "--speed",
        "100..100",
        "--capacity",
        "0.08kAh",
        "--scenario",
        "sqrt",
        "--format",
        "json",
    ]);
    assert_eq!(json(&o)["results"][0]["capacity_ah"], 80.0);
}

#[test]
fn f1_aviation_units() {
    let o = eaplan(&[
        "lifetime",
        "--speed",
        "54kt",
        "--scenario",
        "sqrt",
        "--max-cycles",
        "2",
        "--format",
        "json",
    ]);
    let v = json(&o)["inputs"]["speed_kmh"].as_f64().unwrap();
    assert!((v - 54.0 * 1.852).abs() < 1e-9, "{v}");
    let o = eaplan(&[
        "sweep",
        "--speed",
        "50kt..60kt:10kt",
        "--scenario",
        "sqrt",
        "--format",
        "json",
    ]);
    let speeds: Vec<f64> = json(&o)["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["speed_kmh"].as_f64().unwrap())
        .collect();
    assert_eq!(speeds.len(), 2, "{speeds:?}");
    assert!((speeds[0] - 92.6).abs() < 1e-6 && (speeds[1] - 111.12).abs() < 1e-6);
    usage_error(
        &["optimize", "--mission", "uam", "--leg", "27NM"],
        "write nmi",
    );
    usage_error(
        &["optimize", "--mission", "uam", "--leg", "50M"],
        "unknown distance unit \"M\"",
    );
    usage_error(&["sweep", "--speed", "50..150kt"], "both carry a unit");
    usage_error(&["sweep", "--speed", "50..150:0.0001"], "at most 100000");
}

#[test]
fn f9_failed_run_leaves_the_old_plot_and_no_file() {
    let dir = scratch("f9");
    let cfg = config_with(&dir, "huge.toml", "mass_kg = 600.0", "mass_kg = 1e300");
    let plot = dir.join("fig.svg");
    std::fs::write(&plot, "old figure").unwrap();
    let o = eaplan(&[
        "sweep",
        "--speed",
        "100..110",
        "--config",
        cfg.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(!o.status.success(), "a 1e300 kg aircraft was flown");
    assert!(o.stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&plot).unwrap(), "old figure");
    assert_eq!(listing(&dir), ["fig.svg", "huge.toml"]);

    // A successful run replaces it whole and leaves no temporary file.
    let o = eaplan(&[
        "sweep",
        "--speed",
        "100..110",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(listing(&dir), ["fig.svg", "huge.toml"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(unix)]
#[test]
fn f9_file_size_limit_leaves_no_partial_plot() {
    let dir = scratch("f9-ulimit");
    let plot = dir.join("ulimitf.svg");
    let o = Command::new("sh")
        .arg("-c")
        .arg("ulimit -f 1; exec \"$0\" sweep --speed 50..150:0.5 --plot \"$1\" > /dev/null")
        .arg(bin())
        .arg(&plot)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--plot"), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn f9_plot_must_be_svg() {
    let dir = scratch("f9-png");
    let png = dir.join("out.png");
    usage_error(&["sweep", "--plot", png.to_str().unwrap()], "FILE.svg");
    usage_error(
        &[
            "discharge",
            "simulate",
            "--preset",
            "electrify-1300",
            "--power",
            "34W",
            "--plot",
            png.to_str().unwrap(),
        ],
        "FILE.svg",
    );
    assert!(listing(&dir).is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn f16_absurd_thread_count_is_clamped() {
    for (value, warns) in [
        ("99999999999", true),
        ("abc", true),
        ("1", false),
        ("0", false),
    ] {
        let mut cmd = Command::new(bin());
        cmd.args(["sweep", "--speed", "100..101", "--format", "csv"])
            .env("RAYON_NUM_THREADS", value);
        let o = run_with_deadline(cmd, Duration::from_secs(60));
        let err = stderr(&o);
        assert!(o.status.success(), "{value}: {err}");
        assert_eq!(stdout(&o).lines().count(), 7, "{value}");
        assert_eq!(
            err.contains("warning: RAYON_NUM_THREADS"),
            warns,
            "{value}: {err}"
        );
        assert!(err.lines().count() <= 1, "{value}: {err}");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn f17_help_and_version_to_a_full_disk_fail() {
    for arg in ["--help", "--version"] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = Command::new(bin())
            .arg(arg)
            .stdout(full)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{arg}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{arg}: {err}");
        assert!(err.contains("No space left"), "{arg}: {err}");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn f17_closed_stdout_fails() {
    for args in ["sweep", "--help", "config --default"] {
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!("exec \"$0\" {args} >&-"))
            .arg(bin())
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args}: {err}");
        assert!(err.contains("stdout is closed"), "{args}: {err}");
    }
    // Redirected to /dev/null is not closed.
    let o = Command::new(bin())
        .args(["config", "--default"])
        .stdout(Stdio::null())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn f17_help_into_a_closed_pipe_is_fine() {
    let mut child = Command::new(bin())
        .arg("--help")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = child.stdout.take().unwrap();
    let mut first = [0u8; 8];
    out.read_exact(&mut first).unwrap();
    drop(out); // like `| head -c 8`
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(status.success(), "{err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn f18_missing_command_is_one_line() {
    let err = usage_error(&[], "eaplan needs a command");
    for name in ["lifetime", "sweep", "optimize", "config", "discharge"] {
        assert!(err.contains(name), "{err}");
    }
    assert!(!err.contains("help,"), "{err}");
    let err = usage_error(&["discharge"], "eaplan discharge needs a command");
    assert!(err.contains("fit, simulate"), "{err}");
}

#[test]
fn f20_formula_names_are_neutralised_in_csv() {
    let dir = scratch("f20");
    let cfg = config_with(
        &dir,
        "inj.toml",
        "name = \"sqrt\"\n",
        "name = \"=cmd|' /C calc'!A0\"\n",
    );
    let o = eaplan(&[
        "sweep",
        "--speed",
        "100..100",
        "--config",
        cfg.to_str().unwrap(),
        "--format",
        "csv",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut r = csv::Reader::from_reader(o.stdout.as_slice());
    let names: Vec<String> = r.records().map(|rec| rec.unwrap()[0].to_string()).collect();
    assert!(
        names.contains(&"'=cmd|' /C calc'!A0".to_string()),
        "{names:?}"
    );
    assert!(names.iter().all(|n| !n.starts_with('=')), "{names:?}");
    // The JSON keeps the name as it is.
    let o = eaplan(&[
        "sweep",
        "--speed",
        "100..100",
        "--config",
        cfg.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(json(&o)["results"][1]["scenario"], "=cmd|' /C calc'!A0");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn f20_a_newline_never_splits_a_table_row() {
    let dir = scratch("f20-nl");
    let cfg = config_with(&dir, "nl.toml", "name = \"sqrt\"\n", "name = \"x\\ny\"\n");
    let o = eaplan(&[
        "sweep",
        "--speed",
        "100..100",
        "--config",
        cfg.to_str().unwrap(),
    ]);
    match o.status.code() {
        // Refused at validation (the names' own rule), or printed escaped on one row.
        Some(2) => assert_eq!(stderr(&o).trim_end().lines().count(), 1),
        Some(0) => {
            let out = stdout(&o);
            assert_eq!(out.lines().count(), 2 + 3, "{out}");
            assert!(out.contains("x\\ny"), "{out}");
        }
        c => panic!("exit {c:?}: {}", stderr(&o)),
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn f22_long_values_are_cut_in_errors() {
    let long = format!("5{}kmh", "x".repeat(5000));
    let err = usage_error(&["lifetime", "--speed", &long], "unknown speed unit");
    assert!(err.len() < 400, "{} bytes: {err}", err.len());
    assert!(err.contains('…'), "{err}");
    let digits = format!("{}km", "5".repeat(5000));
    let err = usage_error(&["optimize", "--mission", "uam", "--leg", &digits], "--leg");
    assert!(err.len() < 400, "{} bytes: {err}", err.len());
    let err = usage_error(&["sweep", "--pack", &"9".repeat(5000)], "--pack");
    assert!(err.len() < 400, "{} bytes: {err}", err.len());
}

/// F9 on a full disk: a 12 KiB tmpfs cannot hold the figure; the run fails with exit 2 and
/// leaves no file. Needs root to mount (CI runs as root); skipped with a message otherwise.
#[cfg(target_os = "linux")]
#[test]
fn f9_full_disk_leaves_no_partial_plot() {
    let dir = scratch("f9-tmpfs");
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=12k", "tmpfs"])
        .arg(&dir)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    }
    let plot = dir.join("fig.svg");
    let o = eaplan(&[
        "sweep",
        "--speed",
        "100..150",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let listed = listing(&dir);
    let _ = Command::new("umount").arg(&dir).status();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("No space left"), "{}", stderr(&o));
    assert!(listed.is_empty(), "{listed:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// First-audit leftover (audit 2, "Also"): a 100,000-character `--scenario` (or `--battery`)
/// value is echoed clipped to 60 characters, on one line, for every study and for the fleet.
#[test]
fn leftover_long_scenario_name_is_echoed_clipped() {
    let long = "x".repeat(100_000);
    for args in [
        vec!["sweep", "--scenario", long.as_str()],
        vec!["lifetime", "--speed", "100kmh", "--battery", long.as_str()],
        vec!["optimize", "--scenario", long.as_str()],
    ] {
        let o = eaplan(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.len() < 300, "{} bytes: {}", err.len(), &err[..200]);
        assert!(
            err.contains(&format!("unknown scenario \"{}…\"", "x".repeat(60))),
            "{err}"
        );
    }
}

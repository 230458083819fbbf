//! Regression tests of the second bad-input audit (`shared/audits/badinput-2026-12-20.md`,
//! issue 18) on the fleet surface (`eaplan fleet simulate|optimize`), named after their finding.
//! Each runs the real binary on `fleet init`'s example edited key by key (or on the VAH01
//! protocol flown as a one-tail segment fleet), and holds the refusal to the shared rule of
//! `common::refusal_of`: exit 2 (or 3), nothing on stdout, one line on stderr.

mod common;
use common::{eaplan, eaplan_with_deadline, json, refused_with, stderr, stdout, usage_error};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch_dir("audit2", name)
}

/// `fleet init`'s example with each `(old, new)` replaced once, written to `dir/name`.
fn fleet_with(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = stdout(&eaplan(&["fleet", "init"]));
    for (old, new) in edits {
        assert!(text.contains(old), "{old:?} not in the example fleet");
        text = text.replacen(old, new, 1);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The VAH01 protocol of `examples/evtol-vtc6` as one tail flying its power segments (no
/// distance) `per_day` times a day for `years`, with `[cost]` prices; `segments` replaces the
/// three segments when given.
fn segment_fleet(
    dir: &Path,
    name: &str,
    years: u32,
    per_day: u32,
    segments: Option<&str>,
) -> PathBuf {
    let t = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/evtol-vtc6/scenario.toml"
    ))
    .unwrap();
    let head = &t[..t.find("\n[mission]").unwrap()];
    let segments = segments.unwrap_or(
        r#"{ name = "takeoff", power_w = 54.0, duration_s = 75.0 },
  { name = "cruise", power_w = 16.0, duration_s = 800.0 },
  { name = "landing", power_w = 54.0, duration_s = 105.0 },"#,
    );
    let p = dir.join(name);
    std::fs::write(
        &p,
        format!(
            r#"{head}

[fleet]
years = {years}
dod_max = 0.9

[[route]]
name = "vah01"
mission = {{ kind = "segments", segment = [
  {segments}
] }}

[[group]]
name = "solo"
tails = 1
battery = "vah01"
flights = [ {{ route = "vah01", per_day = {per_day} }} ]

[cost]
pack_usd_per_kwh = 1500.0
hourly_usd = 30.0
"#
        ),
    )
    .unwrap();
    p
}

#[test]
fn g5_fleet_file_is_a_regular_file_of_at_most_16_mib() {
    for command in ["simulate", "optimize"] {
        if Path::new("/dev/zero").exists() {
            let args = ["fleet", command, "--fleet", "/dev/zero"];
            let o = eaplan_with_deadline(&args, Duration::from_secs(5));
            refused_with(&o, &args, 2, "/dev/zero: is not a regular file");
        }
        let dir = scratch("g5");
        usage_error(
            &["fleet", command, "--fleet", dir.to_str().unwrap()],
            "is a directory, not a fleet file",
        );
        // 16 MiB + 1 byte of comment: refused before parsing, naming the limit.
        let big = dir.join("big.toml");
        let mut text = stdout(&eaplan(&["fleet", "init"]));
        text.push('#');
        text.push_str(&"x".repeat(16 * 1024 * 1024 - text.len() + 1));
        std::fs::write(&big, text).unwrap();
        usage_error(
            &["fleet", command, "--fleet", big.to_str().unwrap()],
            "above the limit of 16 MiB",
        );
        usage_error(
            &["fleet", command, "--fleet", "/nonexistent/f.toml"],
            "cannot read /nonexistent/f.toml: no such file",
        );
    }
}

/// G1: a fleet whose routes fly 0 km (power segments only): never a cost per km of 0, never
/// `inf`; the cost per flight and per flight-hour instead, cost per km left out with a warning
/// (stderr and JSON), every row's cost finite; `fleet optimize` (which minimises the cost per
/// km) refuses it in one line naming the route; the draws band the cost per flight.
#[test]
fn g1_zero_km_fleet_has_no_cost_per_km_and_no_inf() {
    let dir = scratch("g1");
    let f = segment_fleet(&dir, "seg_cost.toml", 2, 2, None);
    let fs = f.to_str().unwrap();
    let o = eaplan(&["fleet", "simulate", "--fleet", fs]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(!out.contains("inf"), "{out}");
    assert!(!out.contains("Cost per km"), "{out}");
    assert!(out.contains("Cost per flight: "), "{out}");
    assert!(
        out.contains("no cost per km: the fleet flies 0 km"),
        "{out}"
    );
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("warning: the fleet flies 0 km (route \"vah01\""),
        "{err}"
    );
    let v = json(&eaplan(&[
        "fleet", "simulate", "--fleet", fs, "--format", "json",
    ]));
    let s = &v["summary"];
    assert!(s.get("cost_per_km_usd").is_none(), "{s}");
    let net = s["cost_usd"].as_f64().unwrap() - s["residual_value_usd"].as_f64().unwrap();
    let per_flight = s["cost_per_flight_usd"].as_f64().unwrap();
    let per_hour = s["cost_per_flight_hour_usd"].as_f64().unwrap();
    assert!((per_flight / (net / s["flights"].as_f64().unwrap()) - 1.0).abs() < 1e-12);
    assert!((per_hour / (net / s["flight_hours"].as_f64().unwrap()) - 1.0).abs() < 1e-12);
    assert!(per_flight > 0.0 && per_hour > 0.0);
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].as_str()
            .unwrap()
            .contains("the cost per km is undefined")
    );
    for y in v["per_year"].as_array().unwrap() {
        assert!(y["cost_usd"].as_f64().unwrap().is_finite(), "{y}");
    }
    for table in ["years", "tails", "packs"] {
        let out = stdout(&eaplan(&[
            "fleet", "simulate", "--fleet", fs, "--format", "csv", "--table", table,
        ]));
        assert!(
            !out.contains("inf") && !out.contains("NaN"),
            "{table}: {out}"
        );
    }
    let o = eaplan(&["fleet", "optimize", "--fleet", fs]);
    refused_with(
        &o,
        &"fleet optimize",
        2,
        "this fleet flies 0 km (route \"vah01\"",
    );
    let v = json(&eaplan(&[
        "fleet", "simulate", "--fleet", fs, "--draws", "4", "--format", "json",
    ]));
    let fleet = &v["results"][0];
    assert_eq!(fleet["row"], "fleet");
    assert!(fleet.get("cost_per_km_usd").is_none(), "{fleet}");
    assert!(
        fleet["bands"]["cost_per_flight_usd"]["p50"]
            .as_f64()
            .unwrap()
            > 0.0,
        "{fleet}"
    );
    assert!(fleet["bands"].get("cost_per_km_usd").is_none(), "{fleet}");
}

/// G3: fleet group and route names have the scenario names' limits (64 characters, no control
/// characters): a long or BEL name is exit 2 naming the key, its length and the limit, in
/// `simulate` and `optimize` alike, before any table could be printed.
#[test]
fn g3_long_or_control_names_are_refused_naming_the_key() {
    let dir = scratch("g3");
    let long = "g".repeat(100_000);
    let route = "h".repeat(65_534);
    let cases: Vec<(PathBuf, &str, String)> = vec![
        (
            fleet_with(
                &dir,
                "group_long.toml",
                &[("name = \"shuttle\"", &format!("name = \"{long}\""))],
            ),
            "group[0].name",
            "(100000 characters)".into(),
        ),
        (
            fleet_with(
                &dir,
                "route_long.toml",
                &[
                    ("name = \"hop\"", &format!("name = \"{route}\"")),
                    ("route = \"hop\"", &format!("route = \"{route}\"")),
                ],
            ),
            "route[0].name",
            "(65534 characters)".into(),
        ),
        (
            fleet_with(
                &dir,
                "g70.toml",
                &[(
                    "name = \"charter\"",
                    &format!("name = \"{}\"", "c".repeat(70)),
                )],
            ),
            "group[1].name",
            "(70 characters)".into(),
        ),
        (
            fleet_with(
                &dir,
                "bel.toml",
                &[
                    ("name = \"city\"", "name = \"a\\u0007b\""),
                    (
                        "route = \"city\", per_day = 2",
                        "route = \"a\\u0007b\", per_day = 2",
                    ),
                    (
                        "route = \"city\", per_day = 3",
                        "route = \"a\\u0007b\", per_day = 3",
                    ),
                ],
            ),
            "route[1].name",
            "without control characters".into(),
        ),
    ];
    for (file, key, detail) in &cases {
        for command in ["simulate", "optimize"] {
            for table in ["tails", "packs"] {
                let mut args = vec!["fleet", command, "--fleet", file.to_str().unwrap()];
                if command == "simulate" {
                    args.extend(["--table", table]);
                }
                let e = usage_error(&args, key);
                assert!(e.contains(detail.as_str()), "{e}");
                assert!(e.contains("at most 64 characters"), "{e}");
                assert!(e.chars().count() < 300, "{e}");
                assert!(!e.contains('\u{7}'), "{e}");
            }
        }
    }
    // 64 characters are fine.
    let ok = fleet_with(
        &dir,
        "g64.toml",
        &[(
            "name = \"charter\"",
            &format!("name = \"{}\"", "c".repeat(64)),
        )],
    );
    let o = eaplan(&[
        "fleet",
        "simulate",
        "--fleet",
        ok.to_str().unwrap(),
        "--table",
        "tails",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// G7: every `[cost]` value has a stated range; a huge finite price is bad input naming the
/// key, the value as `1e308`, the unit and the range — never exit 1 "internal error" naming an
/// output column, in `simulate` and `optimize` alike.
#[test]
fn g7_huge_costs_are_bad_input_naming_the_key_and_range() {
    let dir = scratch("g7");
    let cases = [
        (
            "pack_usd_per_kwh = 1500.0",
            "pack_usd_per_kwh = 1e308",
            "cost.pack_usd_per_kwh = 1e308 USD/kWh: expected a finite number from 0 to 100000",
        ),
        (
            "hourly_usd = 30.0",
            "hourly_usd = 1e308",
            "cost.hourly_usd = 1e308 USD/h: expected a finite number from 0 to 1000000",
        ),
        (
            "energy_usd_per_kwh = 0.15",
            "energy_usd_per_kwh = 2e3",
            "cost.energy_usd_per_kwh = 2000 USD/kWh: expected a finite number from 0 to 1000",
        ),
        (
            "swap_usd = 500.0",
            "swap_usd = 1e300",
            "cost.swap_usd = 1e300 USD: expected a finite number from 0 to 10000000",
        ),
        (
            "charge_efficiency = 0.9",
            "charge_efficiency = 1e-300",
            "cost.charge_efficiency = 1e-300: expected a finite number from 0.1 to 1",
        ),
        (
            "pack_usd_per_kwh = 1500.0",
            "pack_usd_per_kwh = -1.0",
            "cost.pack_usd_per_kwh = -1 USD/kWh",
        ),
    ];
    for (i, (old, new, want)) in cases.iter().enumerate() {
        let f = fleet_with(&dir, &format!("c{i}.toml"), &[(old, new)]);
        for command in ["simulate", "optimize"] {
            let e = usage_error(&["fleet", command, "--fleet", f.to_str().unwrap()], want);
            assert!(!e.contains("internal"), "{e}");
        }
    }
    // The upper bounds themselves are accepted, and every number stays finite.
    let f = fleet_with(
        &dir,
        "max.toml",
        &[
            ("pack_usd_per_kwh = 1500.0", "pack_usd_per_kwh = 1e5"),
            ("hourly_usd = 30.0", "hourly_usd = 1e6"),
            ("swap_usd = 500.0", "swap_usd = 1e7"),
            ("energy_usd_per_kwh = 0.15", "energy_usd_per_kwh = 1e3"),
            ("charge_efficiency = 0.9", "charge_efficiency = 0.1"),
        ],
    );
    let v = json(&eaplan(&[
        "fleet",
        "simulate",
        "--fleet",
        f.to_str().unwrap(),
        "--format",
        "json",
    ]));
    assert!(
        v["summary"]["cost_per_km_usd"]
            .as_f64()
            .unwrap()
            .is_finite()
    );
}

/// G10: `calendar_per_sqrt_day` is bounded (≤ 0.05 1/√day), and no SOH is ever reported
/// below 0: a group that never flies keeps fading on the calendar (a pack retires only before
/// a flight), so its packs are reported at 0 with a warning.
#[test]
fn g10_calendar_fade_is_bounded_and_soh_never_negative() {
    let dir = scratch("g10");
    let f = fleet_with(
        &dir,
        "cal_one.toml",
        &[(
            "calendar_per_sqrt_day = 0.001",
            "calendar_per_sqrt_day = 1.0",
        )],
    );
    usage_error(
        &["fleet", "simulate", "--fleet", f.to_str().unwrap()],
        "fade[linear].calendar_per_sqrt_day = 1 1/√day: expected a finite number from 0 to 0.05",
    );
    let f = fleet_with(
        &dir,
        "idle.toml",
        &[
            (
                "calendar_per_sqrt_day = 0.001",
                "calendar_per_sqrt_day = 0.05",
            ),
            ("days_per_week = 5", "days_per_week = 0"),
        ],
    );
    let o = eaplan(&[
        "fleet",
        "simulate",
        "--fleet",
        f.to_str().unwrap(),
        "--format",
        "json",
        "--table",
        "packs",
    ]);
    let v = json(&o);
    for p in v["packs"].as_array().unwrap() {
        assert!(p["final_soh"].as_f64().unwrap() >= 0.0, "{p}");
    }
    for t in v["tails"].as_array().unwrap() {
        assert!(t["final_soh"].as_f64().unwrap() >= 0.0, "{t}");
    }
    for y in v["per_year"].as_array().unwrap() {
        assert!(y["min_soh_end"].as_f64().unwrap() >= 0.0, "{y}");
    }
    let w = v["warnings"].as_array().unwrap();
    assert!(
        w.iter().any(|w| w
            .as_str()
            .unwrap()
            .starts_with("6 packs faded below 0 % state of health")),
        "{w:?}"
    );
    assert!(stderr(&o).contains("reported at 0"), "{}", stderr(&o));
}

/// G12 (fleet part): a group's `capacity_ah` out of range names `group[1].capacity_ah` (the
/// key the user wrote, at its line), the value as `1e308` or `1e-9`, never 309 digits.
#[test]
fn g12_group_capacity_names_the_group_key() {
    let dir = scratch("g12");
    for (v, shown) in [("1e308", "1e308"), ("1e-9", "1e-9"), ("-5.0", "-5")] {
        let f = fleet_with(
            &dir,
            "cap.toml",
            &[("# capacity_ah = 90.0", &format!("capacity_ah = {v}"))],
        );
        let e = usage_error(
            &["fleet", "simulate", "--fleet", f.to_str().unwrap()],
            &format!("group[1].capacity_ah = {shown} Ah"),
        );
        assert!(!e.contains("battery.capacity_ah"), "{e}");
        assert!(e.contains("cap.toml:61:"), "{e}");
        assert!(e.len() < 200, "{e}");
    }
}

/// G13 (fleet part): two segments of a route's mission with one name are refused, naming the
/// key path of the second (`end_segment` would be ambiguous).
#[test]
fn g13_duplicate_segment_names_in_a_route_are_refused() {
    let dir = scratch("g13");
    let f = segment_fleet(
        &dir,
        "dup.toml",
        2,
        2,
        Some(
            r#"{ name = "takeoff", power_w = 54.0, duration_s = 75.0 },
  { name = "cruise", power_w = 16.0, duration_s = 800.0 },
  { name = "takeoff", power_w = 54.0, duration_s = 105.0 },"#,
        ),
    );
    for command in ["simulate", "optimize"] {
        let e = usage_error(
            &["fleet", command, "--fleet", f.to_str().unwrap()],
            "route[0].mission.segment[2].name: duplicate segment name \"takeoff\"",
        );
        // located at the second "takeoff"
        let text = std::fs::read_to_string(&f).unwrap();
        let line = text
            .lines()
            .position(|l| l.contains("duration_s = 105.0"))
            .unwrap()
            + 1;
        assert!(e.contains(&format!("dup.toml:{line}:")), "{e}");
    }
}

/// G2: `fleet optimize --speed` answers inside the range asked; when the file's speeds
/// (outside it) cost less, or the optimum sits on an end of the range, warnings say so on stderr
/// and in JSON; a range where no speed flies a route is exit 3 naming the route.
#[test]
fn g2_fleet_optimize_answers_inside_the_speed_range_or_warns() {
    let dir = scratch("g2");
    let f = fleet_with(&dir, "fleet.toml", &[]);
    let fs = f.to_str().unwrap();
    let args = [
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--speed",
        "60..100:20",
        "--batteries",
        "sqrt,linear",
    ];
    let o = eaplan(&[&args[..], &["--format", "json"]].concat());
    let v = json(&o);
    for r in v["routes"].as_array().unwrap() {
        let best = r["best_speed_kmh"].as_f64().unwrap();
        assert!((60.0..=100.0).contains(&best), "{r}");
    }
    let w: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        w.iter().any(|w| w.starts_with("the file's speeds (hop at 120 km/h, city at 130 km/h, outside the range searched, 60..100 km/h)")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.contains("is the top of the range searched (60..100 km/h)")),
        "{w:?}"
    );
    assert!(v["saving_usd_per_km"].as_f64().unwrap() < 0.0, "{v}");
    let err = stderr(&o);
    assert_eq!(err.lines().count(), w.len(), "{err}");
    assert!(err.lines().all(|l| l.starts_with("warning: ")), "{err}");
    let table = stdout(&eaplan(&args));
    assert!(
        table.contains("more than the file's speeds outside the range searched"),
        "{table}"
    );
    assert!(!table.contains("(as in the file)"), "{table}");
    let o = eaplan(&[
        "fleet",
        "optimize",
        "--fleet",
        fs,
        "--speed",
        "4000..5000:500",
    ]);
    refused_with(
        &o,
        &"--speed 4000..5000:500",
        3,
        "no speed in 4000..5000 km/h can fly route \"hop\" (30 km) within dod_max 50 %",
    );
}

/// G6: runs are limited by the work they imply (flights × draws, marched segment flights
/// weighed by their cost), refused up front in one line naming the estimate and the limit:
/// each of the audit's runs of minutes to days is refused within seconds.
#[test]
fn g6_runs_beyond_the_work_limit_are_refused_before_they_start() {
    let dir = scratch("g6");
    let big = fleet_with(
        &dir,
        "tails1e6.toml",
        &[("years = 8", "years = 5"), ("tails = 12", "tails = 999994")],
    );
    let seg = segment_fleet(&dir, "seg1000.toml", 100, 1000, None);
    let example = fleet_with(&dir, "fleet.toml", &[]);
    let (big, seg, example) = (
        big.to_str().unwrap(),
        seg.to_str().unwrap(),
        example.to_str().unwrap(),
    );
    let runs: [&[&str]; 5] = [
        &["fleet", "simulate", "--fleet", big],
        &["fleet", "simulate", "--fleet", seg],
        &[
            "fleet", "simulate", "--fleet", example, "--draws", "10000000",
        ],
        &[
            "fleet",
            "optimize",
            "--fleet",
            example,
            "--spares-for",
            "0.99",
            "--draws",
            "10000000",
        ],
        &["fleet", "optimize", "--fleet", big],
    ];
    for args in runs {
        let o = eaplan_with_deadline(args, Duration::from_secs(10));
        let e = refused_with(&o, &args, 2, "flight-equivalents of work");
        assert!(
            e.contains("above the limit of 1e10: refused before it starts"),
            "{e}"
        );
    }
}

/// G11 (the fleet's flag): `--spares-for -0.1`, `99%` and `2` get the flag's range, not clap's
/// "unexpected argument '-0'" or "invalid float literal".
#[test]
fn g11_spares_for_out_of_range_gets_its_range() {
    let dir = scratch("g11");
    let f = fleet_with(&dir, "fleet.toml", &[]);
    for v in ["-0.1", "99%", "2", "0", "x"] {
        let e = usage_error(
            &[
                "fleet",
                "optimize",
                "--fleet",
                f.to_str().unwrap(),
                "--spares-for",
                v,
                "--draws",
                "2",
            ],
            "expected a probability in (0, 1]",
        );
        assert!(
            !e.contains("unexpected argument") && !e.contains("float literal"),
            "{e}"
        );
    }
}

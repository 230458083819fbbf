//! The JSON schema of every command, pinned: the top-level keys in order, the keys of each
//! table's rows, and the keys of `inputs`. A change here is a schema change: bump
//! `schema_version` (cli/src/output.rs) or add keys only, and update README's "JSON output".

use std::process::Command;

use serde_json::Value;

fn json(args: &[&str]) -> Value {
    let o = Command::new(env!("CARGO_BIN_EXE_eaplan"))
        .args(args)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn keys(v: &Value) -> Vec<String> {
    match v {
        Value::Object(m) => m.keys().cloned().collect(),
        Value::Array(a) => a.first().map(keys).unwrap_or_default(),
        _ => Vec::new(),
    }
}

fn sorted(v: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = v.iter().map(|s| s.to_string()).collect();
    v.sort();
    v
}

struct Case<'a> {
    args: &'a [&'a str],
    top: &'a [&'a str],
    inputs: &'a [&'a str],
    tables: &'a [(&'a str, &'a [&'a str])],
}

const SWEEP_ROW: &[&str] = &[
    "scenario",
    "capacity_ah",
    "speed_kmh",
    "current_a",
    "c_rate",
    "cycles",
    "total_endurance_h",
    "total_range_km",
    "end_reason",
];
const LEG_ROW: &[&str] = &[
    "scenario",
    "capacity_ah",
    "speed_kmh",
    "leg_km",
    "dod_max",
    "flights",
    "distance_km",
    "end_reason",
    "first_dod",
    "last_dod",
];
const STUDY_INPUTS: &[&str] = &["scenario", "mission", "speed_kmh", "max_cycles"];

#[test]
fn every_command_has_its_pinned_schema() {
    let cases = [
        Case {
            args: &["sweep", "--speed", "100..101"],
            top: &["schema_version", "command", "inputs", "results", "warnings"],
            inputs: STUDY_INPUTS,
            tables: &[("results", SWEEP_ROW)],
        },
        Case {
            args: &[
                "sweep",
                "--mission",
                "uam",
                "--leg",
                "50km",
                "--speed",
                "120..121",
            ],
            top: &["schema_version", "command", "inputs", "results", "warnings"],
            inputs: STUDY_INPUTS,
            tables: &[("results", LEG_ROW)],
        },
        Case {
            args: &["lifetime", "--speed", "100kmh", "--max-cycles", "2"],
            top: &[
                "schema_version",
                "command",
                "inputs",
                "summary",
                "results",
                "warnings",
            ],
            inputs: STUDY_INPUTS,
            tables: &[
                ("summary", SWEEP_ROW),
                (
                    "results",
                    &[
                        "scenario",
                        "cycle",
                        "capacity_ah",
                        "soh",
                        "endurance_h",
                        "range_km",
                        "cum_endurance_h",
                        "cum_range_km",
                    ],
                ),
            ],
        },
        Case {
            args: &[
                "lifetime",
                "--mission",
                "uam",
                "--leg",
                "50km",
                "--speed",
                "146kmh",
                "--max-cycles",
                "2",
            ],
            top: &[
                "schema_version",
                "command",
                "inputs",
                "mission",
                "flight",
                "summary",
                "results",
                "warnings",
            ],
            inputs: STUDY_INPUTS,
            tables: &[
                ("mission", &["leg_km", "dod_max", "dod_ref"]),
                ("flight", &["speed_kmh", "charge_ah", "c_rate", "first_dod"]),
                (
                    "summary",
                    &[
                        "scenario",
                        "speed_kmh",
                        "flights",
                        "distance_km",
                        "end_reason",
                        "first_dod",
                        "last_dod",
                    ],
                ),
                (
                    "results",
                    &["scenario", "flight", "capacity_ah", "soh", "dod", "stress"],
                ),
            ],
        },
        Case {
            args: &["optimize"],
            top: &["schema_version", "command", "inputs", "results", "warnings"],
            inputs: &[
                "scenario",
                "mission",
                "objective",
                "speed_kmh",
                "max_cycles",
            ],
            tables: &[(
                "results",
                &[
                    "scenario",
                    "capacity_ah",
                    "objective",
                    "speed_kmh",
                    "current_a",
                    "c_rate",
                    "cycles",
                    "total_endurance_h",
                    "total_range_km",
                    "end_reason",
                    "at_bound",
                ],
            )],
        },
        Case {
            args: &[
                "optimize",
                "--mission",
                "uam",
                "--leg",
                "50km",
                "--speed",
                "140..150:5",
            ],
            top: &[
                "schema_version",
                "command",
                "inputs",
                "mission",
                "per_speed",
                "results",
                "crossovers",
                "best",
                "best_per_scenario",
                "warnings",
            ],
            inputs: STUDY_INPUTS,
            tables: &[
                (
                    "per_speed",
                    &["speed_kmh", "feasible", "scenarios", "best_scenario"],
                ),
                (
                    "results",
                    &[
                        "speed_kmh",
                        "scenario",
                        "flights",
                        "distance_km",
                        "end_reason",
                        "first_dod",
                        "last_dod",
                        "best",
                    ],
                ),
                (
                    "crossovers",
                    &["speed_kmh", "previous_speed_kmh", "from", "to"],
                ),
                ("best", &["scenario", "speed_kmh", "flights", "distance_km"]),
                (
                    "best_per_scenario",
                    &["scenario", "speed_kmh", "flights", "distance_km"],
                ),
            ],
        },
        Case {
            args: &[
                "lifetime",
                "--config",
                concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/../examples/evtol-vtc6/scenario.toml"
                ),
                "--draws",
                "2",
            ],
            top: &[
                "schema_version",
                "command",
                "inputs",
                "montecarlo",
                "results",
                "warnings",
            ],
            inputs: &["scenario", "mission", "max_cycles"],
            tables: &[
                (
                    "montecarlo",
                    &["draws", "seed", "parameters", "quantile_rel_error"],
                ),
                (
                    "results",
                    &[
                        "scenario",
                        "capacity_ah",
                        "power_scale",
                        "flights",
                        "end_reason",
                        "end_segment",
                        "total_duration_h",
                        "first_dod",
                        "last_dod",
                        "final_soh",
                        "final_resistance_factor",
                        "charge_min",
                        "charge_cc_min",
                        "charge_cv_min",
                        "bands",
                        "p_end_voltage_cutoff",
                        "p_end_eol",
                        "p_end_dod_limit",
                        "p_end_cycle_cap",
                        "p_infeasible",
                    ],
                ),
            ],
        },
    ];
    for c in cases {
        let v = json(c.args);
        assert_eq!(keys(&v), c.top, "{:?}: top-level keys", c.args);
        assert_eq!(v["schema_version"], 1, "{:?}", c.args);
        assert_eq!(
            sorted(
                &keys(&v["inputs"])
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
            ),
            sorted(c.inputs),
            "{:?}: inputs",
            c.args
        );
        for (table, row) in c.tables {
            assert_eq!(keys(&v[*table]), *row, "{:?}: {table}", c.args);
        }
        assert!(v["warnings"].is_array(), "{:?}", c.args);
    }
}

/// The scenario file with uncertainty tables that the README's banded examples use.
const UNCERTAIN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/uncertain.toml");

#[test]
fn banded_sweeps_have_their_pinned_schema() {
    const MC_TOP: &[&str] = &[
        "schema_version",
        "command",
        "inputs",
        "montecarlo",
        "results",
        "warnings",
    ];
    const MC: &[&str] = &["draws", "seed", "parameters", "quantile_rel_error"];
    const Q: &[&str] = &["p10", "p50", "p90"];
    for (args, row, banded, events) in [
        (
            &[
                "sweep", "--speed", "100..101", "--draws", "3", "--config", UNCERTAIN,
            ][..],
            SWEEP_ROW,
            &[
                "capacity_ah",
                "current_a",
                "c_rate",
                "cycles",
                "total_endurance_h",
                "total_range_km",
            ][..],
            &["p_cycle_cap"][..],
        ),
        (
            &[
                "sweep",
                "--mission",
                "uam",
                "--leg",
                "50km",
                "--speed",
                "120..121",
                "--draws",
                "3",
                "--config",
                UNCERTAIN,
            ][..],
            LEG_ROW,
            &[
                "capacity_ah",
                "flights",
                "distance_km",
                "first_dod",
                "last_dod",
            ][..],
            &["p_cycle_cap", "p_dod_limit", "p_infeasible"][..],
        ),
    ] {
        let v = json(args);
        assert_eq!(keys(&v), MC_TOP, "{args:?}");
        assert_eq!(keys(&v["montecarlo"]), MC, "{args:?}");
        assert_eq!(
            sorted(
                &keys(&v["inputs"])
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
            ),
            sorted(STUDY_INPUTS),
            "{args:?}"
        );
        let mut want: Vec<&str> = row.to_vec();
        want.push("bands");
        want.extend(events);
        assert_eq!(keys(&v["results"]), want, "{args:?}");
        let first = &v["results"][0];
        assert_eq!(keys(&first["bands"]), banded, "{args:?}");
        for m in banded {
            assert_eq!(keys(&first["bands"][*m]), Q, "{args:?} {m}");
        }
        // One row per nominal row: 2 speeds × 3 scenarios.
        assert_eq!(v["results"].as_array().unwrap().len(), 6, "{args:?}");
    }
}

//! `eaplan discharge fit --records`: a cell from any discharge records (here the VAH01 mission
//! traces), read back by `discharge simulate --cell`; bad input is exit 2 naming the column.

mod common;
use common::{eaplan, refused_with};
use std::path::{Path, PathBuf};

fn traces() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/cmu-evtol-vah01/mission_traces_VAH01.csv");
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("SKIPPED: {} not found (the VAH01 data)", p.display());
        None
    }
}

#[test]
fn vah01_traces_fit_a_cell_that_simulates() {
    let Some(p) = traces() else { return };
    let p = p.to_str().unwrap();
    let base = [
        "discharge",
        "fit",
        "--records",
        p,
        "--time-col",
        "t_mission_s",
        "--current-col",
        "current_A",
        "--voltage-col",
        "voltage_V",
        "--record-col",
        "mission_number",
    ];
    let o = eaplan(&base);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let cell: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let n = cell["n"].as_f64().unwrap();
    let r = cell["resistance_ohm"].as_f64().unwrap();
    assert!((0.0..0.3).contains(&n), "n = {n}");
    // The ohmic step resistance of a VTC6 is ≈ 10–20 mΩ (below the 1 s DCIR of 24 mΩ).
    assert!((0.005..0.03).contains(&r), "R = {r}");
    let file = std::env::temp_dir().join(format!("eaplan-records-{}.json", std::process::id()));
    std::fs::write(&file, &o.stdout).unwrap();
    let o = eaplan(&[
        "discharge",
        "simulate",
        "--cell",
        file.to_str().unwrap(),
        "--power",
        "16W",
        "--cutoff-voltage",
        "2.5V",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_missing_column_is_exit_2_naming_it() {
    let file = std::env::temp_dir().join(format!("eaplan-records-bad-{}.csv", std::process::id()));
    std::fs::write(&file, "t,current_a,voltage_v\n0,1,4\n").unwrap();
    let o = eaplan(&["discharge", "fit", "--records", file.to_str().unwrap()]);
    refused_with(&o, &file, 2, "missing time column \"time_s\"");
    let o = eaplan(&["discharge", "fit"]);
    assert_eq!(o.status.code(), Some(2));
}

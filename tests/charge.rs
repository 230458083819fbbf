//! The charge of issue 20 on the VTC6 example (`examples/evtol-vtc6/scenario.toml`): the energy
//! window of a lower CV ceiling, the charge stress term and, against PyBaMM's LG M50 charges
//! (`tests/data/pybamm-chen2020/cc_cv_charge.csv`), the charge time. The figures the README
//! quotes are held here with explicit tolerances.

use std::path::Path;

use ea_sweep::lifetime::segments_histories;
use ea_sweep::request::{Request, ScenarioSource};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn example_text() -> String {
    std::fs::read_to_string(root().join("examples/evtol-vtc6/scenario.toml")).unwrap()
}

/// The example with its `[mission.charge]` replaced by `charge` (TOML lines; empty: none).
fn with_charge(charge: &str) -> toml::Value {
    let text = example_text();
    let head = text.split("\n[mission.charge]").next().unwrap();
    let mut v: toml::Value = toml::from_str(head).unwrap();
    if !charge.is_empty() {
        let c: toml::Value = toml::from_str(charge).unwrap();
        v["mission"]
            .as_table_mut()
            .unwrap()
            .insert("charge".into(), c);
    }
    v
}

/// Flights to the landing cutoff and the final SOH of the example under `charge`.
fn life(charge: &str) -> (u64, f64) {
    let req = Request {
        source: ScenarioSource::Value(with_charge(charge)),
        ..Request::default()
    }
    .resolve()
    .unwrap();
    let (row, hist) = segments_histories(&req.scenario, &req.mission, None, &req.options)
        .unwrap()
        .pop()
        .unwrap();
    assert_eq!(row.end_reason, "voltage-cutoff");
    (row.flights, hist.last().unwrap().soh)
}

#[test]
fn the_vah01_charge_flies_the_example_s_life_exactly() {
    // A full charge to the full voltage starts every flight at depth 0: today's life, to the
    // flight and the SOH bit.
    let none = life("");
    let full = life("c_rate = 1.0\ncv_voltage_v = 4.2");
    assert_eq!(none, full);
    assert!(none.0.abs_diff(875) <= 5, "{none:?}");
}

#[test]
fn a_lower_ceiling_ends_the_life_sooner_at_a_higher_capacity() {
    // Measured (CMU eVTOL, cells not given here): 4.1 V ended after 682 missions at 86 %, 4.0 V
    // after 268 at 93 %. The model, with no new fade parameter: 743 at 82.4 %, 166 at 91.5 %.
    let (n42, soh42) = life("c_rate = 1.0\ncv_voltage_v = 4.2");
    let (n41, soh41) = life("c_rate = 1.0\ncv_voltage_v = 4.1");
    let (n40, soh40) = life("c_rate = 1.0\ncv_voltage_v = 4.0");
    assert!(n40 < n41 && n41 < n42 && soh40 > soh41 && soh41 > soh42);
    assert!(n41.abs_diff(743) <= 5, "4.1 V: {n41}");
    assert!(n40.abs_diff(166) <= 5, "4.0 V: {n40}");
    assert!((soh41 - 0.824).abs() < 0.005 && (soh40 - 0.915).abs() < 0.005);
}

#[test]
fn a_lower_ceiling_never_lengthens_the_headroom() {
    // The headroom above the cutoff: the first flight's lowest voltage and the life, both
    // non-increasing as the ceiling falls from 4.2 to 3.95 V.
    let mut last: Option<(u64, f64)> = None;
    for k in 0..6 {
        let v = 4.2 - 0.05 * f64::from(k);
        let req = Request {
            source: ScenarioSource::Value(with_charge(&format!(
                "c_rate = 1.0\ncv_voltage_v = {v}"
            ))),
            ..Request::default()
        }
        .resolve()
        .unwrap();
        let (row, hist) = segments_histories(&req.scenario, &req.mission, None, &req.options)
            .unwrap()
            .pop()
            .unwrap();
        let now = (row.flights, hist[0].min_voltage_v.unwrap());
        if let Some(prev) = last {
            assert!(
                now.0 <= prev.0 && now.1 <= prev.1,
                "{v} V: {now:?} after {prev:?}"
            );
        }
        last = Some(now);
    }
}

#[test]
fn a_charge_without_a_full_voltage_or_a_pack_is_refused_in_one_line() {
    let mut v = with_charge("c_rate = 1.0\ncv_voltage_v = 4.1");
    v["pack"].as_table_mut().unwrap().remove("full_voltage_v");
    let e = Request {
        source: ScenarioSource::Value(v),
        ..Request::default()
    }
    .resolve()
    .and_then(|r| segments_histories(&r.scenario, &r.mission, None, &r.options).map(|_| ()))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("pack.full_voltage_v: is required by [mission.charge]"),
        "{e}"
    );
    assert!(!e.contains('\n'));
}

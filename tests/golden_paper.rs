//! Golden tests: every number of the full-discharge study of Paek, Kim & Raj (Section 4 text and
//! Figs. 2–5; the table "Reproduction of the full-discharge study" in README.md lists each
//! figure beside eaplan's value), with explicit tolerances:
//! totals within 0.5 %, speeds within 1 km/h, cycle counts within 0.5 %.
//!
//! The model uses standard gravity (W = 600 kg × 9.80665 m/s²); the paper's totals come out
//! 0.1–0.3 % higher, consistent with g = 9.8. The paper's S1 cycle count at the endurance optimum
//! (8807) contradicts its own total endurance; the model gives ≈ 8070, and the test checks the
//! transposition 8087 instead (see `s1_cycle_count_misprint`).

use ea_model::lifetime::LifetimeOptions;
use ea_model::params::ScenarioSpec;
use ea_sweep::optimize::{Objective, OptimumRow, SpeedBounds, optimize};
use ea_sweep::sweep::{speed_grid, sweep};

const TOTAL_TOL: f64 = 0.005;
const CYCLE_TOL: f64 = 0.005;
const SPEED_TOL_KMH: f64 = 1.0;

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

fn optimum(capacity_ah: f64, objective: Objective) -> Vec<OptimumRow> {
    optimize(
        &ScenarioSpec::default(),
        objective,
        &SpeedBounds::default(),
        &[capacity_ah],
        &LifetimeOptions::default(),
    )
    .unwrap()
}

fn by_name<'a>(rows: &'a [OptimumRow], name: &str) -> &'a OptimumRow {
    rows.iter().find(|r| r.scenario == name).unwrap()
}

#[test]
fn endurance_optimum_80ah() {
    let rows = optimum(80.0, Objective::Endurance);
    // (scenario, total endurance h, cycles); S1 cycles checked separately.
    for (name, total_h, cycles) in [
        ("sqrt", 9347.0, Some(9331.0)),
        ("linear", 8408.0, None),
        ("sqrt-exp", 7797.0, Some(7547.0)),
    ] {
        let r = by_name(&rows, name);
        // Paper: 99.8 km/h for every scenario (Eq. 6 gives ≈ 100.0 km/h).
        assert!(
            (r.speed_kmh - 99.8).abs() <= SPEED_TOL_KMH,
            "{name}: {}",
            r.speed_kmh
        );
        assert!(
            rel(r.total_endurance_h, total_h) < TOTAL_TOL,
            "{name}: {}",
            r.total_endurance_h
        );
        if let Some(c) = cycles {
            assert!(rel(r.cycles as f64, c) < CYCLE_TOL, "{name}: {}", r.cycles);
        }
        // Paper: 69.3 A ≈ 0.88 C at that speed.
        assert!(rel(r.current_a, 69.3) < 0.005, "{name}: {}", r.current_a);
        assert!((r.c_rate - 0.87).abs() < 0.01, "{name}: {}", r.c_rate);
    }
    // The ranking of the paper: S2 > S1 > S3.
    let e = |n| by_name(&rows, n).total_endurance_h;
    assert!(e("sqrt") > e("linear") && e("linear") > e("sqrt-exp"));
}

#[test]
fn s1_cycle_count_misprint() {
    let rows = optimum(80.0, Objective::Endurance);
    let c = by_name(&rows, "linear").cycles as f64;
    // 8807 printed; 8087 is what the paper's own total endurance implies.
    assert!(rel(c, 8087.0) < CYCLE_TOL, "{c}");
    assert!(rel(c, 8807.0) > 0.05, "{c}");
}

#[test]
fn endurance_optimum_69_3ah() {
    let rows = optimum(69.3, Objective::Endurance);
    for (name, total_h) in [("linear", 6300.0), ("sqrt-exp", 6198.0), ("sqrt", 6078.0)] {
        let r = by_name(&rows, name);
        assert!(
            rel(r.total_endurance_h, total_h) < TOTAL_TOL,
            "{name}: {}",
            r.total_endurance_h
        );
        // "all ≈ 7000 cycles"
        assert!(rel(r.cycles as f64, 7000.0) < 0.01, "{name}: {}", r.cycles);
    }
    let e = |n| by_name(&rows, n).total_endurance_h;
    assert!(e("linear") > e("sqrt-exp") && e("sqrt-exp") > e("sqrt"));
}

#[test]
fn range_optimum_80ah() {
    let rows = optimum(80.0, Objective::Range);
    for (name, speed, total_km, cycles) in [
        ("sqrt", 111.0, 9.85e5, 9011.0),
        ("linear", 116.0, 9.07e5, 7798.0),
        ("sqrt-exp", 120.0, 8.59e5, 7355.0),
    ] {
        let r = by_name(&rows, name);
        assert!(
            (r.speed_kmh - speed).abs() <= SPEED_TOL_KMH,
            "{name}: {}",
            r.speed_kmh
        );
        assert!(
            rel(r.total_range_km, total_km) < TOTAL_TOL,
            "{name}: {}",
            r.total_range_km
        );
        assert!(
            rel(r.cycles as f64, cycles) < CYCLE_TOL,
            "{name}: {}",
            r.cycles
        );
        assert!(!r.at_bound);
    }
}

#[test]
fn range_optimal_speeds_on_the_paper_grid_match_exactly() {
    // On a 1 km/h grid the optimal speeds of the paper are reproduced exactly.
    let speeds = speed_grid(50.0, 150.0, 1.0).unwrap();
    let rows = sweep(
        &ScenarioSpec::default(),
        &speeds,
        &[],
        &LifetimeOptions::default(),
    )
    .unwrap();
    for (name, v) in [("sqrt", 111.0), ("linear", 116.0), ("sqrt-exp", 120.0)] {
        let best = rows
            .iter()
            .filter(|r| r.scenario == name)
            .max_by(|a, b| a.total_range_km.total_cmp(&b.total_range_km))
            .unwrap();
        assert_eq!(best.speed_kmh, v, "{name}");
    }
    for name in ["sqrt", "linear", "sqrt-exp"] {
        let best = rows
            .iter()
            .filter(|r| r.scenario == name)
            .max_by(|a, b| a.total_endurance_h.total_cmp(&b.total_endurance_h))
            .unwrap();
        assert_eq!(best.speed_kmh, 100.0, "{name}");
    }
}

#[test]
fn range_optimum_69_3ah() {
    let rows = optimum(69.3, Objective::Range);
    for (name, total_km) in [("linear", 6.80e5), ("sqrt-exp", 6.75e5), ("sqrt", 6.40e5)] {
        let r = by_name(&rows, name);
        assert!(
            rel(r.total_range_km, total_km) < TOTAL_TOL,
            "{name}: {}",
            r.total_range_km
        );
    }
    let x = |n| by_name(&rows, n).total_range_km;
    assert!(x("linear") > x("sqrt-exp") && x("sqrt-exp") > x("sqrt"));
}

//! Physics invariants across the crates: closed forms against the lifetime engine with fade
//! switched off, the optimiser against a dense grid, monotonicity in stress.

use ea_model::lifetime::LifetimeOptions;
use ea_model::params::{FadeSpec, LawKind, ScenarioSpec};
use ea_model::units::{ah_to_coulomb, ms_to_kmh};
use ea_sweep::optimize::{Objective, SpeedBounds, optimize};
use ea_sweep::sweep::{full_discharge_lifetime, speed_grid};
use proptest::prelude::*;

fn no_fade_spec() -> ScenarioSpec {
    ScenarioSpec {
        fade: vec![FadeSpec::new("none", LawKind::Linear, 0.0)],
        ..Default::default()
    }
}

#[test]
fn closed_forms_equal_the_engine_without_fade() {
    // One cycle without fade is the beginning-of-life flight: Eq. 6/7 and Eq. 9/10.
    let spec = no_fade_spec();
    let s = spec.validate().unwrap();
    let one = LifetimeOptions::with_max_cycles(1).unwrap();
    let q0 = ah_to_coulomb(80.0);
    let bounds = SpeedBounds::default();

    let e = optimize(&spec, Objective::Endurance, &bounds, &[], &one).unwrap();
    let ve = ms_to_kmh(s.aircraft.endurance_speed_ms());
    assert!(
        (e[0].speed_kmh - ve).abs() < 0.01,
        "{} vs {ve}",
        e[0].speed_kmh
    );
    let e_star_h = s.aircraft.max_endurance_s(q0, 250.0) / 3600.0;
    assert!((e[0].total_endurance_h / e_star_h - 1.0).abs() < 1e-9);

    let r = optimize(&spec, Objective::Range, &bounds, &[], &one).unwrap();
    let vr = ms_to_kmh(s.aircraft.range_speed_ms());
    assert!(
        (r[0].speed_kmh - vr).abs() < 0.01,
        "{} vs {vr}",
        r[0].speed_kmh
    );
    let r_star_km = s.aircraft.max_range_m(q0, 250.0) / 1000.0;
    assert!((r[0].total_range_km / r_star_km - 1.0).abs() < 1e-9);

    // And N cycles without fade are N beginning-of-life flights, stopped by the cap.
    let n = LifetimeOptions::with_max_cycles(500).unwrap();
    let (_, l) = full_discharge_lifetime(&s, &s.fades[0], ve, &n).unwrap();
    assert_eq!(l.stop, ea_model::lifetime::StopReason::CycleCap);
    assert!((l.total_duration_s / 3600.0 / (500.0 * e_star_h) - 1.0).abs() < 1e-9);
}

#[test]
fn optimizer_agrees_with_dense_grid() {
    // Brent on the continuous envelope vs a 0.01 km/h grid of the integer-cycle totals.
    let spec = ScenarioSpec::default();
    let s = spec.validate().unwrap();
    let opts = LifetimeOptions::default();
    for objective in [Objective::Endurance, Objective::Range] {
        let rows = optimize(&spec, objective, &SpeedBounds::default(), &[], &opts).unwrap();
        for (row, f) in rows.iter().zip(&s.fades) {
            let grid = speed_grid(row.speed_kmh - 1.5, row.speed_kmh + 1.5, 0.01).unwrap();
            let best = grid
                .iter()
                .map(|&v| {
                    let (_, l) = full_discharge_lifetime(&s, f, v, &opts).unwrap();
                    let val = match objective {
                        Objective::Endurance => l.total_duration_s,
                        Objective::Range | Objective::Flights => l.total_distance_m,
                    };
                    (v, val)
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(
                (best.0 - row.speed_kmh).abs() <= 0.1,
                "{} {}: optimiser {} km/h, grid {} km/h",
                f.name,
                objective.as_str(),
                row.speed_kmh,
                best.0
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn faster_fade_never_gives_more_cycles(
        speed in 60.0f64..150.0, a1 in 1e-5f64..1e-4, k in 1.1f64..4.0
    ) {
        let mut spec = no_fade_spec();
        spec.fade[0].alpha = a1;
        let mut fast = spec.clone();
        fast.fade[0].alpha = a1 * k;
        let opts = LifetimeOptions::default();
        let (s1, s2) = (spec.validate().unwrap(), fast.validate().unwrap());
        let (_, slow) = full_discharge_lifetime(&s1, &s1.fades[0], speed, &opts).unwrap();
        let (_, quick) = full_discharge_lifetime(&s2, &s2.fades[0], speed, &opts).unwrap();
        prop_assert!(quick.cycles <= slow.cycles);
        prop_assert!(quick.total_duration_s <= slow.total_duration_s);
    }

    #[test]
    fn bigger_pack_gives_at_least_as_much_endurance(speed in 60.0f64..150.0, cap in 20.0f64..200.0) {
        // Same 1C current (fixed explicitly), more charge: lower C-rate and more per cycle.
        let mut spec = ScenarioSpec::default();
        spec.battery.one_c_current_a = Some(80.0);
        spec.battery.capacity_ah = cap;
        let mut big = spec.clone();
        big.battery.capacity_ah = cap * 1.5;
        let opts = LifetimeOptions::default();
        let (a, b) = (spec.validate().unwrap(), big.validate().unwrap());
        for i in 0..a.fades.len() {
            let (_, small) = full_discharge_lifetime(&a, &a.fades[i], speed, &opts).unwrap();
            let (_, large) = full_discharge_lifetime(&b, &b.fades[i], speed, &opts).unwrap();
            prop_assert!(large.total_duration_s >= small.total_duration_s);
        }
    }
}

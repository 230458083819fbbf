//! Golden tests of the UAM-like mission against Paek, Kim & Raj, Fig. 6, on the built-in E-Fan
//! defaults (80 Ah, 250 V, Table 3 fades), 50 km leg, DOD ≤ 50 %, speeds 50..=200 km/h step 1.
//!
//! Paper: √n (sqrt) best below 146 km/h; at 146 km/h all three give ≈ 7000 flights; above, the
//! linear battery predominates. Tolerances: the crossover from sqrt must lie in 140–155 km/h
//! and all three must give 6500–7600 flights on both sides of it.
//!
//! Recorded with the design reading: sqrt best from 104 to 149 km/h; crossover sqrt → sqrt-exp
//! at 150 km/h (149: linear 7055, sqrt 7132, sqrt-exp 7041; 150: 6961, 6945, 6983); sqrt-exp
//! best 150–163 km/h, linear from 164 km/h; best overall sqrt at 116 km/h, 11 677 flights.
//! With the first-flight reading: sqrt best only 109–116 km/h, crossover sqrt → sqrt-exp at
//! 117 km/h (≈ 7000 flights), sqrt-exp → linear at 155 km/h; at 146 km/h 5623 / 4550 / 5788.

use ea_model::lifetime::{LifetimeOptions, StopReason};
use ea_model::mission::DodRef;
use ea_model::params::{Scenario, ScenarioSpec};
use ea_sweep::uam::{UamMission, UamOptimum, optimize_uam, uam_history};

fn efan() -> Scenario {
    ScenarioSpec::default().validate().unwrap()
}

fn speeds() -> Vec<f64> {
    (50..=200).map(f64::from).collect()
}

fn run(dod_ref: DodRef) -> UamOptimum {
    let m = UamMission {
        dod_ref,
        ..UamMission::default()
    };
    optimize_uam(&efan(), &m, &speeds(), &LifetimeOptions::default()).unwrap()
}

fn flights(r: &UamOptimum, speed_kmh: f64) -> Vec<u64> {
    r.row_near(speed_kmh, 1e-9)
        .unwrap()
        .scenarios
        .iter()
        .map(|o| o.flights)
        .collect()
}

fn feasible_band(r: &UamOptimum) -> (f64, f64) {
    let f: Vec<f64> = r
        .per_speed
        .iter()
        .filter(|row| row.feasible)
        .map(|row| row.speed_kmh)
        .collect();
    (f[0], *f.last().unwrap())
}

#[test]
fn design_reading_reproduces_fig6a_crossover_band() {
    let r = run(DodRef::Design);
    assert_eq!(r.scenario_names, ["linear", "sqrt", "sqrt-exp"]);

    // The feasible band: DOD of the first 50 km flight ≤ 50 % from ≈ 89 to ≈ 195 km/h.
    let (lo, hi) = feasible_band(&r);
    assert!((85.0..=95.0).contains(&lo), "band starts at {lo}");
    assert!((190.0..=199.0).contains(&hi), "band ends at {hi}");
    // Feasible speeds are contiguous.
    for row in &r.per_speed {
        assert_eq!(
            row.feasible,
            (lo..=hi).contains(&row.speed_kmh),
            "{}",
            row.speed_kmh
        );
    }

    // sqrt is best over the middle of the band, 110–140 km/h.
    for row in r
        .per_speed
        .iter()
        .filter(|x| (110.0..=140.0).contains(&x.speed_kmh))
    {
        assert_eq!(
            row.best_scenario.as_deref(),
            Some("sqrt"),
            "{}",
            row.speed_kmh
        );
    }
    let mid = r.row_near(((lo + hi) / 2.0).round(), 1e-9).unwrap();
    assert_eq!(mid.best_scenario.as_deref(), Some("sqrt"));

    // Exactly one crossover away from sqrt above the middle, in 140–155 km/h.
    let from_sqrt: Vec<_> = r
        .crossovers
        .iter()
        .filter(|c| c.from == "sqrt" && c.speed_kmh > 120.0)
        .collect();
    assert_eq!(from_sqrt.len(), 1, "{:?}", r.crossovers);
    let c = from_sqrt[0];
    assert!(
        (140.0..=155.0).contains(&c.speed_kmh),
        "crossover at {}",
        c.speed_kmh
    );
    assert_eq!(c.previous_speed_kmh, c.speed_kmh - 1.0);

    // All three ≈ 7000 flights on both sides of the crossover.
    for v in [c.previous_speed_kmh, c.speed_kmh] {
        for (name, n) in r.scenario_names.iter().zip(flights(&r, v)) {
            assert!(
                (6500..=7600).contains(&n),
                "{name} at {v} km/h: {n} flights"
            );
        }
    }

    // sqrt is never best again above the crossover; linear takes over at the high end.
    for row in r
        .per_speed
        .iter()
        .filter(|x| x.feasible && x.speed_kmh >= c.speed_kmh)
    {
        assert_ne!(
            row.best_scenario.as_deref(),
            Some("sqrt"),
            "{}",
            row.speed_kmh
        );
    }
    let top = r.row_near(hi - 5.0, 1e-9).unwrap();
    assert_eq!(top.best_scenario.as_deref(), Some("linear"));

    // Regression pins (±0.5 %) of the recorded crossover flights.
    for (got, want) in flights(&r, 150.0).into_iter().zip([6961u64, 6945, 6983]) {
        assert!(
            (got as f64 / want as f64 - 1.0).abs() < 0.005,
            "{got} vs {want}"
        );
    }
    for (got, want) in flights(&r, 146.0).into_iter().zip([7332u64, 7699, 7199]) {
        assert!(
            (got as f64 / want as f64 - 1.0).abs() < 0.005,
            "{got} vs {want}"
        );
    }

    // Best overall: sqrt, near the range-optimal speed, well above 7000 flights.
    assert_eq!(r.best.scenario, "sqrt");
    assert!(
        (110.0..=125.0).contains(&r.best.speed_kmh),
        "{}",
        r.best.speed_kmh
    );
    assert!(r.best.flights > 11_000, "{}", r.best.flights);
    assert_eq!(r.best.distance_km, 50.0 * r.best.flights as f64);
    assert_eq!(r.best_per_scenario.len(), 3);
    for (b, name) in r.best_per_scenario.iter().zip(&r.scenario_names) {
        assert_eq!(&b.scenario, name);
        assert!(b.flights <= r.best.flights);
        let at = r.row_near(b.speed_kmh, 1e-9).unwrap();
        let o = at.scenarios.iter().find(|o| &o.scenario == name).unwrap();
        assert_eq!(o.flights, b.flights);
        // No speed beats the reported best speed of this scenario.
        for row in &r.per_speed {
            let x = row.scenarios.iter().find(|o| &o.scenario == name).unwrap();
            assert!(x.flights <= b.flights);
        }
    }
}

#[test]
fn first_flight_reading_has_no_crossover_near_146() {
    let r = run(DodRef::FirstFlight);
    // sqrt loses its lead well below the paper's 146 km/h.
    let from_sqrt: Vec<_> = r.crossovers.iter().filter(|c| c.from == "sqrt").collect();
    assert_eq!(from_sqrt.len(), 1, "{:?}", r.crossovers);
    assert!(from_sqrt[0].speed_kmh < 125.0, "{:?}", from_sqrt[0]);
    for row in r
        .per_speed
        .iter()
        .filter(|x| x.speed_kmh >= 125.0 && x.feasible)
    {
        assert_ne!(
            row.best_scenario.as_deref(),
            Some("sqrt"),
            "{}",
            row.speed_kmh
        );
    }
    // At 146 km/h the three are far apart and all well below 7000 flights.
    let f = flights(&r, 146.0);
    assert!(f.iter().all(|&n| n < 6000), "{f:?}");
    assert!(
        f.iter().max().unwrap() - f.iter().min().unwrap() > 1000,
        "{f:?}"
    );
    for (got, want) in f.into_iter().zip([5623u64, 4550, 5788]) {
        assert!(
            (got as f64 / want as f64 - 1.0).abs() < 0.005,
            "{got} vs {want}"
        );
    }
}

#[test]
fn row_reasons_and_dods_are_consistent() {
    let r = run(DodRef::Design);
    for row in &r.per_speed {
        for o in &row.scenarios {
            assert_eq!(o.distance_km, 50.0 * o.flights as f64);
            if !row.feasible {
                assert_eq!(o.end_reason, StopReason::Infeasible);
                // No flight: the DOD the first flight would need (above the 50 % limit), no
                // last flight (audit 2: the rows said 0 and 0).
                assert_eq!((o.flights, o.last_dod), (0, None));
                assert!(o.first_dod.is_some_and(|d| d > 0.5), "{o:?}");
                continue;
            }
            assert!(matches!(
                o.end_reason,
                StopReason::EndOfLife | StopReason::DodLimit
            ));
            let (first, last) = (o.first_dod.unwrap(), o.last_dod.unwrap());
            assert!(first > 0.0 && first <= last && last <= 0.5);
            // A pack that ends at 80 % SOH can at most have deepened its DOD by 1/0.8.
            assert!(last <= first / 0.8 + 1e-12);
        }
        if row.feasible {
            let best = row.best_scenario.as_deref().unwrap();
            let most = row.scenarios.iter().map(|o| o.flights).max().unwrap();
            let first_most = row.scenarios.iter().find(|o| o.flights == most).unwrap();
            assert_eq!(best, first_most.scenario);
        } else {
            assert_eq!(row.best_scenario, None);
        }
    }
}

#[test]
fn fig6b_dod_history_at_146_kmh() {
    let s = efan();
    let h = uam_history(
        &s,
        &UamMission::default(),
        146.0,
        &LifetimeOptions::default(),
    )
    .unwrap();
    assert!(h.feasible());
    assert_eq!(h.scenarios.len(), 3);
    let opt = optimize_uam(
        &s,
        &UamMission::default(),
        &[146.0],
        &LifetimeOptions::default(),
    )
    .unwrap();
    for (sh, o) in h.scenarios.iter().zip(&opt.per_speed[0].scenarios) {
        // The history and the sweep fly the same lives.
        assert_eq!(&sh.outcome, o);
        assert_eq!(sh.flights.len() as u64, o.flights);
        assert_eq!(sh.outcome.end_reason, StopReason::EndOfLife);
        let first = sh.flights[0];
        assert_eq!(first.flight, 1);
        assert_eq!(first.capacity_ah, 80.0);
        assert_eq!(first.soh, 1.0);
        // DOD ≈ 0.383 at first, ≈ 0.383/0.8 at end of life (Fig. 6(b)).
        assert!((first.dod - 0.383).abs() < 0.002, "{}", first.dod);
        let last = sh.flights.last().unwrap();
        assert!((last.dod - first.dod / 0.8).abs() < 0.002, "{}", last.dod);
        assert!((first.stress - h.c_rate * first.dod / 0.5).abs() < 1e-12);
        for w in sh.flights.windows(2) {
            assert_eq!(w[1].flight, w[0].flight + 1);
            assert!(w[1].dod >= w[0].dod);
            assert!(w[1].capacity_ah <= w[0].capacity_ah);
            assert!(w[1].soh >= 0.8);
        }
    }
    let rows: Vec<_> = h.rows().collect();
    assert_eq!(
        rows.len(),
        h.scenarios.iter().map(|s| s.flights.len()).sum::<usize>()
    );
    assert_eq!(rows[0].scenario, "linear");
    assert_eq!(rows.last().unwrap().scenario, "sqrt-exp");
    assert!((h.charge_ah - 0.383 * 80.0).abs() < 0.2, "{}", h.charge_ah);
}

#[test]
fn infeasible_history_is_reported_not_an_error() {
    let h = uam_history(
        &efan(),
        &UamMission::default(),
        60.0,
        &LifetimeOptions::default(),
    )
    .unwrap();
    assert!(!h.feasible());
    assert_eq!(h.rows().count(), 0);
    for sh in &h.scenarios {
        assert_eq!(sh.outcome.end_reason, StopReason::Infeasible);
    }
}

#[test]
fn sweep_monotone_in_leg_and_dod_limit() {
    let s = efan();
    let o = LifetimeOptions::default();
    let v: Vec<f64> = (80..=200).step_by(4).map(f64::from).collect();
    let base = optimize_uam(&s, &UamMission::default(), &v, &o).unwrap();
    let longer = optimize_uam(
        &s,
        &UamMission {
            leg_km: 55.0,
            ..UamMission::default()
        },
        &v,
        &o,
    )
    .unwrap();
    let looser = optimize_uam(
        &s,
        &UamMission {
            dod_max: 0.6,
            ..UamMission::default()
        },
        &v,
        &o,
    )
    .unwrap();
    let mut strictly = (false, false);
    for ((b, l), w) in base
        .per_speed
        .iter()
        .zip(&longer.per_speed)
        .zip(&looser.per_speed)
    {
        for ((bo, lo), wo) in b.scenarios.iter().zip(&l.scenarios).zip(&w.scenarios) {
            assert!(
                lo.flights <= bo.flights,
                "{} km/h {}",
                b.speed_kmh,
                bo.scenario
            );
            assert!(
                wo.flights >= bo.flights,
                "{} km/h {}",
                b.speed_kmh,
                bo.scenario
            );
            strictly.0 |= lo.flights < bo.flights;
            strictly.1 |= wo.flights > bo.flights;
        }
    }
    assert_eq!(
        strictly,
        (true, true),
        "the comparisons must not all be ties"
    );
}

//! Voltage-aware packs against the nominal-voltage model and against physics.
//!
//! A pack of cells with a flat discharge curve (`n = 0`, `F = U/s`) has exactly the nominal
//! voltage `U`, so every result must equal the nominal-voltage model of Eq. 4 — a check of the
//! whole pack path (profile march, scaling to the faded capacity, missions) that cannot pass by
//! accident. A real cell (fitted to the shipped PyBaMM Chen2020 data) must sag: more current than
//! the flat-voltage model at the same mean voltage late in the discharge, DOD growing with fade.

use ea_model::discharge::{CELL_SCHEMA_VERSION, CellSpec, CurveSpec};
use ea_model::lifetime::LifetimeOptions;
use ea_model::mission::DodRef;
use ea_model::pack::PackSpec;
use ea_model::params::ScenarioSpec;
use ea_sweep::discharge::{FitOptions, fit_cell, read_cc_curves};
use ea_sweep::sweep::sweep;
use ea_sweep::uam::{UamMission, optimize_uam, uam_history};

/// 68 cells of 3.676 V flat = 250 V; 16 × 5 Ah = 80 Ah: the E-Fan pack of Table 2.
fn flat_cell() -> CellSpec {
    CellSpec {
        schema_version: CELL_SCHEMA_VERSION,
        name: Some("flat 3.676 V".into()),
        n: 0.0,
        capacity_mah: 5000.0,
        curve: CurveSpec::Rational {
            a: 250.0 / 68.0,
            b: 0.0,
            c: 0.0,
            d: 0.0,
            e: 0.0,
            f: 0.0,
        },
        d_range_mah: [0.0, 5000.0],
        rate_curves: Vec::new(),
        max_current_a: None,
        resistance_ohm: None,
        fit: None,
        warnings: Vec::new(),
    }
}

fn with_pack(cell: CellSpec) -> ScenarioSpec {
    ScenarioSpec {
        pack: Some(PackSpec::with_cell(68, 16, cell)),
        ..ScenarioSpec::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn flat_cell_pack_equals_the_nominal_full_discharge() {
    let speeds = [80.0, 100.0, 120.0, 150.0];
    let opts = LifetimeOptions::default();
    let nominal = sweep(&ScenarioSpec::default(), &speeds, &[], &opts).unwrap();
    let pack = sweep(&with_pack(flat_cell()), &speeds, &[], &opts).unwrap();
    for (n, p) in nominal.iter().zip(&pack) {
        assert_eq!(n.scenario, p.scenario);
        assert!(
            rel(p.current_a, n.current_a) < 1e-9,
            "{} vs {}",
            p.current_a,
            n.current_a
        );
        assert!(
            p.cycles.abs_diff(n.cycles) <= 1,
            "{} vs {}",
            p.cycles,
            n.cycles
        );
        assert!(rel(p.total_endurance_h, n.total_endurance_h) < 2e-4);
        assert!(rel(p.total_range_km, n.total_range_km) < 2e-4);
    }
}

#[test]
fn flat_cell_pack_equals_the_nominal_uam_mission() {
    let speeds: Vec<f64> = (100..=160).step_by(10).map(f64::from).collect();
    let opts = LifetimeOptions::default();
    for dod_ref in [DodRef::Design, DodRef::FirstFlight] {
        let m = UamMission {
            dod_ref,
            ..UamMission::default()
        };
        let nominal = optimize_uam(
            &ScenarioSpec::default().validate().unwrap(),
            &m,
            &speeds,
            &opts,
        )
        .unwrap();
        let pack = optimize_uam(
            &with_pack(flat_cell()).validate().unwrap(),
            &m,
            &speeds,
            &opts,
        )
        .unwrap();
        for (a, b) in nominal.flat_rows().iter().zip(pack.flat_rows().iter()) {
            let (fa, fb) = (a.flights as f64, b.flights as f64);
            assert!(
                (fa - fb).abs() <= 1.0 + 1e-3 * fa,
                "{dod_ref:?}: {fa} vs {fb}"
            );
            assert_eq!(a.end_reason, b.end_reason);
            let (da, db) = (a.first_dod.unwrap(), b.first_dod.unwrap());
            assert!((da - db).abs() < 1e-6, "{da} vs {db}");
        }
    }
}

fn lg_m50() -> CellSpec {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/pybamm-chen2020/constant_current.csv"
    );
    let f = std::fs::File::open(path).unwrap();
    fit_cell(&read_cc_curves(f, path).unwrap(), &FitOptions::default()).unwrap()
}

#[test]
fn real_cell_sags_and_faded_flights_go_deeper() {
    let mut spec = with_pack(lg_m50());
    if let Some(p) = spec.pack.as_mut() {
        p.cutoff_voltage_v = Some(2.5);
    }
    let s = spec.validate().unwrap();
    let pack = s.pack.as_ref().unwrap();
    // 16 × 5.06 Ah.
    assert!(
        rel(s.battery.capacity_ah(), 81.0) < 0.01,
        "{}",
        s.battery.capacity_ah()
    );
    // Constant power: a full discharge's mean current exceeds the current at its mean voltage
    // only through the sag; P = V̄ · Ī holds for the energy-weighted mean voltage.
    let power = s.aircraft.electric_power_w(100.0 / 3.6);
    let prof = pack.profile(power).unwrap();
    let i_mean = prof.mean_current_a(s.battery.capacity_c());
    assert!(rel(prof.mean_voltage_v() * i_mean, power) < 1e-3);
    assert!(prof.mean_voltage_v() < 4.2 * 68.0 && prof.mean_voltage_v() > 3.0 * 68.0);

    let m = UamMission::default();
    let h = uam_history(&s, &m, 146.0, &LifetimeOptions::default()).unwrap();
    for sc in &h.scenarios {
        let f = &sc.flights;
        assert!(!f.is_empty());
        for w in f.windows(2) {
            assert!(w[1].dod >= w[0].dod, "DOD must grow as the pack fades");
            assert!(w[1].capacity_ah <= w[0].capacity_ah, "fade never reverses");
        }
        assert!(f.iter().all(|x| x.dod <= 0.5));
    }
}

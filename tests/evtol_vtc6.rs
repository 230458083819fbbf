//! Validation of the segments mission against the real cell: the CMU eVTOL VAH01 protocol on a
//! Sony-Murata VTC6 (`examples/evtol-vtc6/scenario.toml`, fitted by
//! `cargo run --release --example evtol_vtc6_fit` from `../shared/data/cmu-evtol-vah01/`).
//!
//! The stated errors (README, "eVTOL validation") are regression-guarded here with explicit
//! tolerances: if the model or the fit changes them, this test fails and the README must be
//! updated with the new figures. Tests that need the measured data skip, with a message, when
//! `../shared/data` is absent.

use std::path::{Path, PathBuf};

use ea_sweep::lifetime::{SegmentFlightRow, segments_histories};
use ea_sweep::request::{Request, ScenarioSource};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn data() -> Option<PathBuf> {
    let d = root().join("../shared/data/cmu-evtol-vah01");
    if d.join("landing_summary_VAH01.csv").is_file() {
        Some(d)
    } else {
        eprintln!(
            "SKIPPED: {} not found (the CMU eVTOL VAH01 data); the measured comparison was not run",
            d.display()
        );
        None
    }
}

fn life() -> (ea_sweep::sweep::SegmentsRow, Vec<SegmentFlightRow>) {
    let req = Request {
        source: ScenarioSource::File(root().join("examples/evtol-vtc6/scenario.toml")),
        ..Request::default()
    }
    .resolve()
    .unwrap();
    segments_histories(&req.scenario, &req.mission, None, &req.options)
        .unwrap()
        .pop()
        .unwrap()
}

/// Flights to the 2.5 V landing cutoff predicted by the committed scenario (measured: 829).
const PREDICTED_FLIGHTS: u64 = 875;

#[test]
fn the_committed_scenario_ends_at_the_landing_cutoff() {
    let (summary, rows) = life();
    assert_eq!(summary.end_reason, "voltage-cutoff");
    assert_eq!(summary.end_segment.as_deref(), Some("landing"));
    assert!(
        summary.flights.abs_diff(PREDICTED_FLIGHTS) <= 2,
        "{} flights",
        summary.flights
    );
    // Physics: the landing is the lowest point of every flight, the lowest voltage falls with
    // age (within 1 mV of march noise), and the resistance and DOD grow.
    assert!(
        rows.iter()
            .all(|r| r.min_voltage_segment.as_deref() == Some("landing"))
    );
    for w in rows.windows(2) {
        assert!(w[1].min_voltage_v.unwrap() <= w[0].min_voltage_v.unwrap() + 1e-3);
        assert!(w[1].resistance_factor >= w[0].resistance_factor);
    }
    let last = rows.last().unwrap();
    assert!(last.min_voltage_v.unwrap() >= 2.5 && last.dod > rows[0].dod);
}

#[test]
fn landing_voltage_and_life_against_vah01() {
    let Some(dir) = data() else { return };
    let (summary, rows) = life();
    let text = std::fs::read_to_string(dir.join("landing_summary_VAH01.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (cm, cv) = (col("mission_number"), col("landing_min_voltage_V"));
    let mut errors = Vec::new();
    for l in lines.filter(|l| !l.is_empty()) {
        let f: Vec<&str> = l.split(',').collect();
        let m: usize = f[cm].parse().unwrap();
        let measured: f64 = f[cv].parse().unwrap();
        let predicted = rows[m - 1].min_voltage_v.unwrap();
        errors.push((m, predicted - measured));
    }
    assert_eq!(errors.len(), 59);
    let rmse = (errors.iter().map(|(_, e)| e * e).sum::<f64>() / 59.0).sqrt();
    let max = errors.iter().fold(0.0f64, |a, (_, e)| a.max(e.abs()));
    // The README's figures: RMSE 0.036 V, worst 0.075 V (at the last missions, predicted too
    // high), flights +5.5 % (875 vs 829).
    assert!((rmse - 0.0360).abs() < 0.003, "RMSE {rmse:.4} V");
    assert!((max - 0.0750).abs() < 0.005, "max |error| {max:.4} V");
    let first = errors[0].1;
    assert!(first.abs() < 0.05, "mission 1 error {first:.4} V");
    let late = errors.iter().find(|(m, _)| *m == 829).unwrap().1;
    assert!(
        late > 0.05,
        "the model is late at the end of life: {late:.4} V"
    );
    let rel = summary.flights as f64 / 829.0 - 1.0;
    assert!((rel - 0.055).abs() < 0.005, "flights error {rel:.3}");
}

/// `examples/evtol-vtc6/capacity.csv` (written by the example): the capacity law fitted to the
/// first 30 % of VAH01's capacity checks and its P10–P90 band, against the checks that followed.
/// The committed prediction is what `ea_fit::fade::fit_capacity` gives now on those checks, and
/// the README's figures hold.
#[test]
fn the_early_capacity_law_against_the_checks_that_followed() {
    use ea_fit::fade::{CapacityLaw, FadeFitOptions, fit_capacity};
    let text = std::fs::read_to_string(root().join("examples/evtol-vtc6/capacity.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 18);
    let fitted: Vec<&Vec<f64>> = rows.iter().filter(|r| r[col("in_fit")] == 1.0).collect();
    assert_eq!(fitted.len(), 6, "the first ceil(0.3 x 18) checks");
    let (x, y): (Vec<f64>, Vec<f64>) = fitted
        .iter()
        .map(|r| (r[col("mission")], r[col("measured_capacity_ah")]))
        .unzip();
    let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
    let chosen = &f.laws[f.chosen];
    // the measured capacities in the file are rounded to 0.1 mAh: the refit moves by less
    let pred = |n: f64| chosen.params[0] * chosen.law.soh(&chosen.params, n);
    for r in &rows {
        let n = r[col("mission")];
        let p = r[col("predicted_capacity_ah")];
        assert!(
            (pred(n) - p).abs() < 2e-3,
            "mission {n}: {p} vs {}",
            pred(n)
        );
        assert!(r[col("p10_ah")] <= p && p <= r[col("p90_ah")], "{r:?}");
    }
    // The README's figures: the power law is chosen; held out, it is low by at most 1.2 %
    // (RMSE 21 mAh), −0.5 % at mission 829, and every held-out check lies inside P10–P90;
    // the sqrt law from the same checks is +3.7 % at 829.
    assert_eq!(chosen.law, CapacityLaw::Power);
    let held: Vec<&Vec<f64>> = rows.iter().filter(|r| r[col("in_fit")] == 0.0).collect();
    let errs: Vec<f64> = held.iter().map(|r| r[col("error_pct")]).collect();
    let worst = errs.iter().fold(0.0f64, |a, e| a.max(e.abs()));
    assert!((worst - 1.20).abs() < 0.05, "worst {worst} %");
    let rmse =
        (held.iter().map(|r| r[col("error_ah")].powi(2)).sum::<f64>() / held.len() as f64).sqrt();
    assert!((rmse - 0.0209).abs() < 0.001, "RMSE {rmse} Ah");
    let last = rows.last().unwrap();
    assert!((last[col("error_pct")] + 0.49).abs() < 0.05, "{last:?}");
    assert!(
        (last[col("sqrt_error_pct")] - 3.68).abs() < 0.05,
        "{last:?}"
    );
    let inside = held
        .iter()
        .filter(|r| {
            let c = r[col("measured_capacity_ah")];
            r[col("p10_ah")] <= c && c <= r[col("p90_ah")]
        })
        .count();
    assert_eq!(inside, 12);
}

fn vah01_mission() -> (ea_sweep::request::Resolved, ea_model::mission::Segments) {
    let req = Request {
        source: ScenarioSource::File(root().join("examples/evtol-vtc6/scenario.toml")),
        ..Request::default()
    }
    .resolve()
    .unwrap();
    let ea_model::mission::AnyMission::Segments(m) =
        req.mission.build_without_speed(&req.scenario).unwrap()
    else {
        panic!("a segments mission")
    };
    (req, *m)
}

#[test]
fn quadrature_flights_equal_the_step_march() {
    let (req, quad) = vah01_mission();
    assert!(quad.uses_quadrature());
    let step = quad.clone().with_step_march();
    assert!(!step.uses_quadrature());
    let q0 = req.scenario.battery.capacity_c();
    let (mut worst_q, mut worst_v) = (0.0f64, 0.0f64);
    for hk in 0..=20 {
        for rk in 0..=20 {
            let h = 1.0 - 0.3 * f64::from(hk) / 20.0;
            let r = 1.0 + 0.6 * f64::from(rk) / 20.0;
            let (a, b) = (quad.fly(h * q0, r), step.fly(h * q0, r));
            match (a, b) {
                (
                    ea_model::mission::SegmentsOutcome::Flew {
                        charge_c: qa,
                        voltage: va,
                    },
                    ea_model::mission::SegmentsOutcome::Flew {
                        charge_c: qb,
                        voltage: vb,
                    },
                ) => {
                    let (va, vb) = (va.unwrap(), vb.unwrap());
                    assert_eq!(va.segment, vb.segment);
                    worst_q = worst_q.max((qa / qb - 1.0).abs());
                    worst_v = worst_v.max((va.min_voltage_v - vb.min_voltage_v).abs());
                }
                (a, b) => assert_eq!(a, b, "h {h} r {r}"),
            }
        }
    }
    eprintln!("worst charge {worst_q:e} voltage {worst_v:e}");
    assert!(worst_q < 1e-5 && worst_v < 1e-3, "{worst_q:e} {worst_v:e}");
}

/// The whole VAH01 life by quadrature against the step march (1 s): the same end, the same
/// number of flights, and every flight's lowest voltage within 10 µV (measured: 1 µV; the charge
/// per flight within 5·10⁻⁷ of the march's, the end of life the same flight).
#[test]
fn quadrature_life_equals_the_step_march_life() {
    let (req, quad) = vah01_mission();
    let step = quad.clone().with_step_march();
    let f = &req.scenario.fades[0];
    let fly = |m: ea_model::mission::Segments| {
        let mut h = Vec::new();
        let m = ea_model::mission::AnyMission::Segments(Box::new(m));
        let s = ea_sweep::study::life(&req.scenario, f, &m, &req.options, Some(&mut h)).unwrap();
        (s, h)
    };
    let ((sa, ha), (sb, hb)) = (fly(quad), fly(step));
    assert_eq!(sa.stop, sb.stop);
    assert!(
        sa.cycles.abs_diff(sb.cycles) <= 1,
        "{} vs {}",
        sa.cycles,
        sb.cycles
    );
    let mut worst = 0.0f64;
    for (a, b) in ha.iter().zip(&hb) {
        let (va, vb) = (a.flight.voltage.unwrap(), b.flight.voltage.unwrap());
        assert_eq!(va.segment, vb.segment);
        worst = worst.max((va.min_voltage_v - vb.min_voltage_v).abs());
        assert!((a.flight.charge_c / b.flight.charge_c - 1.0).abs() < 5e-6);
    }
    eprintln!("{} vs {} flights, worst {worst:e} V", sa.cycles, sb.cycles);
    assert!(worst < 1e-5, "{worst:e} V");
}

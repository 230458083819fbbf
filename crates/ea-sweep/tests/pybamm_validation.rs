//! Validation of the Traub fit and constant-power march against PyBaMM's DFN model (Chen2020
//! parameter set, LG M50 cell): fit the constant-current file, march 9 W and 18 W to 2.5 V, and
//! compare endurance and voltage trace with PyBaMM's own constant-power discharges.

use std::fs::File;
use std::path::PathBuf;

use ea_model::discharge::{
    CurveSpec, DischargeRow, MarchOptions, RateBehaviour, StopReason, simulate,
};
use ea_sweep::discharge::{FitOptions, ModelChoice, fit_cell, read_cc_curves};

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/pybamm-chen2020")
        .join(name)
}

/// (time_s, voltage_v) of a reference constant-power file.
fn reference(name: &str) -> Vec<(f64, f64)> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(data(name))
        .unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c.eq_ignore_ascii_case(n)).unwrap();
    let (t, v) = (col("time_s"), col("voltage_v"));
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            (r[t].parse().unwrap(), r[v].parse().unwrap())
        })
        .collect()
}

/// The march's voltage as a function of time: `V_j` is the voltage of the state reached at
/// `t_{j−1}` (Eq. 5 uses `D_{j−1}`), the last row is the end of the discharge.
fn trace(v_start: f64, rows: &[DischargeRow]) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, v_start)];
    for w in rows.windows(2) {
        out.push((w[0].time_h * 3600.0, w[1].voltage_v));
    }
    let last = rows.last().unwrap();
    out.push((last.time_h * 3600.0, last.voltage_v));
    out
}

fn interp(tr: &[(f64, f64)], t: f64) -> f64 {
    let k = tr.partition_point(|p| p.0 <= t).clamp(1, tr.len() - 1);
    let ((t0, v0), (t1, v1)) = (tr[k - 1], tr[k]);
    if t1 == t0 {
        v1
    } else {
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }
}

struct Outcome {
    endurance_err: f64,
    mean_v_err: f64,
}

fn compare(
    power: f64,
    file: &str,
    rate: RateBehaviour,
    spec: &ea_model::discharge::CellSpec,
) -> Outcome {
    let cell = spec.validate().unwrap();
    let opts = MarchOptions {
        cutoff_voltage_v: Some(2.5),
        rate,
        ..MarchOptions::default()
    };
    let mut rows = Vec::new();
    let s = simulate(&cell, power, &opts, Some(&mut rows)).unwrap();
    let r = reference(file);
    let t_ref = r.last().unwrap().0;
    let t_model = s.endurance_h * 3600.0;
    let v_start = power / rows[0].current_a;
    let tr = trace(v_start, &rows);
    let t_end = t_ref.min(t_model);
    let errs: Vec<f64> = r
        .iter()
        .filter(|p| p.0 <= t_end)
        .map(|&(t, v)| (interp(&tr, t) - v).abs())
        .collect();
    let mean_v_err = errs.iter().sum::<f64>() / errs.len() as f64;
    let endurance_err = (t_model - t_ref) / t_ref;
    println!(
        "{power} W {rate:?}: endurance {t_model:.0} s vs PyBaMM {t_ref:.0} s ({:+.2} %), mean |dV| {:.1} mV, stop {}",
        endurance_err * 100.0,
        mean_v_err * 1000.0,
        s.stop.as_str()
    );
    assert!(s.stop == StopReason::CutoffVoltage || s.stop == StopReason::CapacityUsed);
    assert!((s.energy_wh - power * s.endurance_h).abs() < 1e-9);
    Outcome {
        endurance_err,
        mean_v_err,
    }
}

fn fitted(model: ModelChoice) -> ea_model::discharge::CellSpec {
    let f = File::open(data("constant_current.csv")).unwrap();
    let cc = read_cc_curves(f, "constant_current.csv").unwrap();
    assert_eq!(cc.curves.len(), 4);
    let spec = fit_cell(
        &cc,
        &FitOptions {
            model,
            ..FitOptions::default()
        },
    )
    .unwrap();
    println!(
        "model {:?}: n = {:.4}, curve {}, fit {:?}, warnings {:#?}",
        model,
        spec.n,
        spec.curve.model_name(),
        spec.fit,
        spec.warnings
    );
    spec
}

#[test]
fn pybamm_constant_power_9w_and_18w() {
    let spec = fitted(ModelChoice::Auto);
    // the reference notes: best n ≈ 0.047 on this cell
    assert!((spec.n - 0.047).abs() < 0.005, "n = {}", spec.n);
    for (p, file) in [
        (9.0, "constant_power_9W.csv"),
        (18.0, "constant_power_18W.csv"),
    ] {
        let rate = compare(p, file, RateBehaviour::Auto, &spec);
        let plain = compare(p, file, RateBehaviour::Plain, &spec);
        assert!(
            rate.endurance_err.abs() < 0.015,
            "{p} W: {:.4}",
            rate.endurance_err
        );
        assert!(rate.mean_v_err < 0.030, "{p} W: {:.4} V", rate.mean_v_err);
        // Traub's plain collapse (every curve used where it has data) still gets the endurance
        // within the target on this cell, but its voltage trace is off by the collapse residual
        // (≈ 50 mV); the rate-aware behaviour follows the trace several times better.
        assert!(
            plain.endurance_err.abs() < 0.015,
            "{p} W plain: {:.4}",
            plain.endurance_err
        );
        assert!(rate.mean_v_err < 0.5 * plain.mean_v_err, "{p} W");
    }
}

#[test]
fn pybamm_rational_is_rejected_or_sound() {
    let cc = read_cc_curves(File::open(data("constant_current.csv")).unwrap(), "cc").unwrap();
    match fit_cell(
        &cc,
        &FitOptions {
            model: ModelChoice::Rational,
            ..FitOptions::default()
        },
    ) {
        Ok(spec) => {
            assert!(matches!(spec.curve, CurveSpec::Rational { .. }));
            spec.validate().unwrap();
        }
        Err(e) => {
            let msg = e.to_string();
            println!("rational: {msg}");
            assert!(msg.contains("rational form of Eq. 4 does not fit"), "{msg}");
        }
    }
    let m = fitted(ModelChoice::Monotone);
    assert!(matches!(m.curve, CurveSpec::Monotone { .. }));
}

/// Segment flights by quadrature on the fitted LG M50 cell: a monotone curve with many knots
/// (small panels, the segment ends often in a different panel than the plain integral says), so
/// the quadrature's panel walk is tested where it is hardest. With the rate-aware behaviour the
/// step march flies every flight; with `rate = "plain"` the quadrature agrees with it.
#[test]
fn segment_quadrature_on_the_fitted_cell_equals_the_step_march() {
    use ea_model::mission::{SegmentSpec, Segments, SegmentsOutcome, SegmentsSpec};
    let spec = fitted(ModelChoice::Monotone);
    let CurveSpec::Monotone { d_mah, .. } = &spec.curve else {
        panic!("a monotone curve")
    };
    assert!(d_mah.len() > 50, "{} knots", d_mah.len());
    let mission = SegmentsSpec {
        segment: vec![
            SegmentSpec::power("takeoff", 60.0, 75.0),
            SegmentSpec::power("cruise", 15.0, 1300.5),
            SegmentSpec::power("landing", 55.0, 104.3),
        ],
        dod_max: 1.0,
        dod_ref: ea_model::mission::DodRef::Design,
        power_scale: 1.0,
        charge: None,
        exact_flights: false,
    };
    for rate in [RateBehaviour::Auto, RateBehaviour::Plain] {
        let s = ea_model::params::ScenarioSpec {
            pack: Some(ea_model::pack::PackSpec {
                cutoff_voltage_v: Some(2.5),
                cell_resistance_ohm: Some(0.02),
                rate,
                ..ea_model::pack::PackSpec::with_cell(1, 1, spec.clone())
            }),
            ..ea_model::params::ScenarioSpec::default()
        }
        .validate()
        .unwrap();
        let quad = Segments::new(&mission, &s, None).unwrap();
        assert_eq!(quad.uses_quadrature(), rate == RateBehaviour::Plain);
        let step = quad.clone().with_step_march();
        let q0 = s.battery.capacity_c();
        let (mut flew, mut worst_q, mut worst_v) = (0, 0.0f64, 0.0f64);
        for hk in 0..=12 {
            for rk in 0..=8 {
                let (h, r) = (1.0 - 0.025 * f64::from(hk), 1.0 + 0.25 * f64::from(rk));
                match (quad.fly(h * q0, r), step.fly(h * q0, r)) {
                    (
                        SegmentsOutcome::Flew {
                            charge_c: a,
                            voltage: Some(va),
                        },
                        SegmentsOutcome::Flew {
                            charge_c: b,
                            voltage: Some(vb),
                        },
                    ) => {
                        flew += 1;
                        assert_eq!(va.segment, vb.segment);
                        worst_q = worst_q.max((a / b - 1.0).abs());
                        worst_v = worst_v.max((va.min_voltage_v - vb.min_voltage_v).abs());
                    }
                    (a, b) => assert_eq!(a, b, "h {h} r {r}"),
                }
            }
        }
        println!("{rate:?}: {flew} flights flew, worst charge {worst_q:e}, voltage {worst_v:e} V");
        assert!(flew > 40, "{flew}");
        assert!(worst_q < 1e-5 && worst_v < 1e-4, "{worst_q:e} {worst_v:e}");
    }
}

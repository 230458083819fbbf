//! Capacity-law fits: synthetic data with a known truth, and the real VAH01 capacity checks.

use ea_fit::fade::{CapacityLaw, FadeFitOptions, fit_capacity, flights_to};

/// Deterministic noise in [−1, 1].
fn noise(k: usize) -> f64 {
    ((k * 7919 + 13) % 101) as f64 / 50.0 - 1.0
}

#[test]
fn synthetic_sqrt_law_is_recovered_and_chosen() {
    let (q0, alpha) = (3.0, 0.002);
    let x: Vec<f64> = (0..=20).map(|k| 50.0 * k as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, n)| q0 * (1.0 - alpha * n.sqrt()) + 0.002 * noise(k))
        .collect();
    let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
    let best = &f.laws[f.chosen];
    assert_eq!(best.law, CapacityLaw::Sqrt, "{:?}", f.laws);
    let se = best.std_errors.as_ref().unwrap();
    assert!((best.params[0] - q0).abs() < 4.0 * se[0], "{best:?}");
    assert!((best.params[1] - alpha).abs() < 4.0 * se[1], "{best:?}");
    assert!(best.rmse_ah < 0.003, "{best:?}");
    // truth: SOH 0.8 at ((1 − 0.8)/α)² = 10 000 flights
    let p = &f.prediction;
    let (p10, p50, p90) = (p.flights_p10, p.flights_p50, p.flights_p90);
    assert_eq!((p.lower_bound, p.band), ([false; 3], true), "{p:?}");
    assert!(p10 <= p50 && p50 <= p90, "{p:?}");
    assert!(p10 < 10_000.0 * 1.05 && p90 > 10_000.0 * 0.95, "{p:?}");
    assert!((p50 - 10_000.0).abs() < 0.05 * 10_000.0, "{p:?}");
    // the far extrapolation is flagged
    assert!(
        f.warnings.iter().any(|w| w.contains("extrapolation")),
        "{:?}",
        f.warnings
    );
    assert_eq!(f.flights_range, [0.0, 1000.0]);
    // every law reports finite criteria
    for l in &f.laws {
        assert!(
            l.aic.is_finite() && l.bic.is_finite() && l.rmse_ah.is_finite(),
            "{l:?}"
        );
    }
}

#[test]
fn synthetic_linear_and_power_laws_are_recovered() {
    let x: Vec<f64> = (0..=15).map(|k| 100.0 * k as f64).collect();
    let lin: Vec<f64> = x.iter().map(|n| 2.5 * (1.0 - 1e-4 * n)).collect();
    let f = fit_capacity(&x, &lin, &FadeFitOptions::default()).unwrap();
    let l = f
        .laws
        .iter()
        .find(|l| l.law == CapacityLaw::Linear)
        .unwrap();
    assert!((l.params[1] - 1e-4).abs() < 1e-9, "{l:?}");
    assert!((f.prediction.flights_p50 - 2000.0).abs() < 1e-3);
    let pw: Vec<f64> = x.iter().map(|n| 2.5 * (1.0 - 3e-3 * n.powf(0.7))).collect();
    let f = fit_capacity(&x, &pw, &FadeFitOptions::default()).unwrap();
    let p = f.laws.iter().find(|l| l.law == CapacityLaw::Power).unwrap();
    assert!((p.params[2] - 0.7).abs() < 1e-6, "{p:?}");
    // stress scaling: α at unit stress is α/s
    let opts = FadeFitOptions {
        stress: Some(2.0),
        ..FadeFitOptions::default()
    };
    let f = fit_capacity(&x, &lin, &opts).unwrap();
    let l = f
        .laws
        .iter()
        .find(|l| l.law == CapacityLaw::Linear)
        .unwrap();
    assert_eq!(l.unit_stress_alphas[0].0, "alpha");
    assert!((l.unit_stress_alphas[0].1 - 5e-5).abs() < 1e-9);
}

#[test]
fn bad_series_are_refused() {
    let o = FadeFitOptions::default();
    assert!(
        fit_capacity(&[0.0, 1.0], &[3.0, 2.9], &o)
            .unwrap_err()
            .to_string()
            .contains("at least 3")
    );
    let e = fit_capacity(&[0.0, 5.0, 5.0], &[3.0, 2.9, 2.8], &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("point 3") && e.contains("must increase"), "{e}");
    let e = fit_capacity(&[0.0, 5.0, 6.0], &[3.0, f64::NAN, 2.8], &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("point 2"), "{e}");
    let bad = FadeFitOptions {
        eol_soh: 1.2,
        ..o.clone()
    };
    assert!(fit_capacity(&[0.0, 5.0, 6.0], &[3.0, 2.9, 2.8], &bad).is_err());
    // a 3-point series skips the laws it cannot determine, and says so
    let f = fit_capacity(&[0.0, 50.0, 100.0], &[3.0, 2.9, 2.85], &o).unwrap();
    assert!(f.laws.iter().all(|l| l.params.len() < 3), "{:?}", f.laws);
    assert!(
        f.warnings.iter().any(|w| w.contains("sqrt-exp: skipped")),
        "{:?}",
        f.warnings
    );
    // a flat series never reaches the threshold: the horizon as a lower bound, a warning, no NaN
    let f = fit_capacity(&[0.0, 50.0, 100.0, 150.0], &[3.0, 3.0, 3.0, 3.0], &o).unwrap();
    let p = &f.prediction;
    assert_eq!(p.flights_p50, ea_fit::fade::MAX_FLIGHTS, "{p:?}");
    assert!(p.lower_bound[1], "{p:?}");
    assert!(
        f.warnings
            .iter()
            .any(|w| w.contains("P50 flights to SOH 0.8 are beyond the search horizon of 1e8 flights: 1e8 is given as a lower bound")),
        "{:?}",
        f.warnings
    );
    assert!(flights_to(CapacityLaw::Linear, &[3.0, 0.0], 0.8).is_none());
}

#[test]
fn vah01_capacity_checks() {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/cmu-evtol-vah01"
    );
    let path = std::path::Path::new(dir).join("rpt_capacity_VAH01.csv");
    if !path.exists() {
        eprintln!(
            "skipped: {} is absent (the shared CMU eVTOL data)",
            path.display()
        );
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let hdr: Vec<&str> = lines.next().unwrap().split(',').collect();
    let xi = hdr
        .iter()
        .position(|h| *h == "missions_before_rpt")
        .unwrap();
    let yi = hdr.iter().position(|h| *h == "rpt_capacity_Ah").unwrap();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for l in lines {
        let c: Vec<&str> = l.split(',').collect();
        x.push(c[xi].parse::<f64>().unwrap());
        y.push(c[yi].parse::<f64>().unwrap());
    }
    assert_eq!(x.len(), 18);
    let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
    assert_eq!(f.laws.len(), 4);
    let best = &f.laws[f.chosen];
    // the measured series is concave (fast early fade): not the linear law
    assert_ne!(best.law, CapacityLaw::Linear, "{:?}", f.laws);
    // RPT capacities scatter by ~5 mAh; the chosen law fits within 15 mAh RMS
    assert!(best.rmse_ah < 0.015, "{best:?}");
    let sqrt = f.laws.iter().find(|l| l.law == CapacityLaw::Sqrt).unwrap();
    assert!((sqrt.params[0] - 3.09).abs() < 0.05, "{sqrt:?}");
    // 81.5 % at 829 missions, measured: 80 % must come later, within a few hundred missions
    let p = &f.prediction;
    let p50 = p.flights_p50;
    assert!(p50 > 829.0 && p50 < 1500.0, "{p:?}");
    assert!(p.flights_p10 <= p50 && p50 <= p.flights_p90, "{p:?}");
    // fitted on the first 30 % of the checks (6 of 18), the sqrt law predicts the last one
    let f30 = fit_capacity(&x[..6], &y[..6], &FadeFitOptions::default()).unwrap();
    let s30 = f30
        .laws
        .iter()
        .find(|l| l.law == CapacityLaw::Sqrt)
        .unwrap();
    let pred = s30.params[0] * CapacityLaw::Sqrt.soh(&s30.params, 829.0);
    eprintln!(
        "VAH01: sqrt from 6 checks predicts {pred:.4} Ah at 829 missions, measured {:.4} Ah",
        y[17]
    );
    assert!((pred - y[17]).abs() < 0.1, "{pred} vs {}", y[17]);
}

#[test]
fn synthetic_resistance_growth_is_recovered_and_chosen() {
    use ea_fit::fade::{ResistanceGrowth, fit_resistance};
    let x: Vec<f64> = (0..=16).map(|k| 50.0 * k as f64).collect();
    for (truth, alpha) in [
        (ResistanceGrowth::Linear, 4e-4),
        (ResistanceGrowth::Sqrt, 1.2e-2),
    ] {
        let r0 = 0.03;
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, &n)| r0 * truth.factor(&[r0, alpha], n) + 2e-4 * noise(k))
            .collect();
        let f = fit_resistance(&x, &y, Some(2.0)).unwrap();
        let best = &f.laws[f.chosen];
        assert_eq!(best.law, truth, "{:?}", f.laws);
        let se = best.std_errors.as_ref().unwrap();
        assert!((best.params[0] - r0).abs() < 4.0 * se[0], "{best:?}");
        assert!((best.params[1] - alpha).abs() < 4.0 * se[1], "{best:?}");
        assert!(se[1] < 0.1 * alpha, "{best:?}");
        assert!(best.rmse_ohm < 3e-4, "{best:?}");
        assert_eq!(best.alpha_unit_stress, Some(best.params[1] / 2.0));
        assert_eq!(f.flights_range, [0.0, 800.0]);
        assert_eq!(f.points, 17);
    }
}

#[test]
fn resistance_fit_refuses_bad_input_naming_the_point() {
    use ea_fit::fade::fit_resistance;
    let cases: [(&[f64], &[f64], &str); 5] = [
        (
            &[0.0, 10.0],
            &[0.03, 0.031],
            "2 resistance measurements: at least 3",
        ),
        (
            &[0.0, 10.0, 10.0],
            &[0.03, 0.031, 0.032],
            "point 3: flights 10 after 10",
        ),
        (
            &[0.0, 10.0, 20.0],
            &[0.03, f64::NAN, 0.032],
            "point 2: resistance NaN",
        ),
        (
            &[0.0, f64::NAN, 20.0],
            &[0.03, 0.03, 0.032],
            "point 2: flights NaN",
        ),
        (
            &[0.0, 10.0, 20.0],
            &[0.03, 0.0, 0.032],
            "point 2: resistance 0 ohm",
        ),
    ];
    for (x, y, want) in cases {
        let e = fit_resistance(x, y, None).unwrap_err().to_string();
        assert!(e.contains(want), "{want}: {e}");
    }
    assert!(fit_resistance(&[0.0, 1.0, 2.0], &[1.0, 1.0, 1.0], Some(0.0)).is_err());
}

#[test]
fn a_parameter_on_its_bound_is_worded_with_short_numbers() {
    // A pure square-root fade: the sqrt-exp law's knee scale runs to its upper bound 2 n_max.
    let x: Vec<f64> = (0..=20).map(|k| 20.0 * k as f64).collect();
    let y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, n)| 3.0 * (1.0 - 0.002 * n.sqrt()) + 0.001 * noise(k))
        .collect();
    let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
    let on_bound: Vec<&String> = f
        .warnings
        .iter()
        .filter(|w| w.contains("sits on its bound"))
        .collect();
    assert!(!on_bound.is_empty(), "{:?}", f.warnings);
    for w in on_bound {
        // `beta = 800 sits on its bound 800`, never `8.000000e2`
        assert!(!w.contains("00000e"), "{w}");
    }
}

#[test]
fn a_knee_is_said_and_a_smooth_fade_is_not() {
    // √n fade to flight 600, then a steep linear drop (a knee): 0.03 % of Q0 per flight.
    let (q0, alpha) = (3.0, 0.002);
    let smooth = |n: f64| q0 * (1.0 - alpha * n.sqrt());
    let x: Vec<f64> = (0..=16).map(|k| 50.0 * k as f64).collect();
    let knee_y: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, &n)| smooth(n) - 3e-4 * q0 * (n - 600.0).max(0.0) + 0.001 * noise(k))
        .collect();
    let f = fit_capacity(&x, &knee_y, &FadeFitOptions::default()).unwrap();
    let knee: Vec<&String> = f
        .warnings
        .iter()
        .filter(|w| w.starts_with("knee:"))
        .collect();
    assert_eq!(knee.len(), 1, "{:?}", f.warnings);
    assert!(knee[0].contains("from flight 650"), "{}", knee[0]);
    // The same checks without the knee, over many noise phases: never a knee.
    for shift in 0..20 {
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(k, &n)| smooth(n) + 0.002 * noise(k + shift))
            .collect();
        let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
        assert!(
            !f.warnings.iter().any(|w| w.starts_with("knee:")),
            "shift {shift}: {:?}",
            f.warnings
        );
    }
}

/// A standard normal deviate from a xorshift stream (Box–Muller).
fn gauss(state: &mut u64) -> f64 {
    let mut u = || {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let (a, b) = (u(), u());
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

#[test]
fn the_knee_rule_rarely_cries_wolf_on_smooth_fades() {
    // 300 smooth fades (linear, √n, power z = 0.7; 8 to 20 checks; Gaussian noise of 0.05 to
    // 0.3 % of Q0): a knee is said for at most 2 % of them.
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut said = 0;
    let total = 300;
    for k in 0..total {
        let m = 8 + k % 13;
        let x: Vec<f64> = (0..m).map(|i| 60.0 * i as f64).collect();
        let n_max = x[m - 1];
        let sd = 3.0 * (5e-4 + 2.5e-3 * ((k * 37) % 100) as f64 / 100.0);
        let y: Vec<f64> = x
            .iter()
            .map(|&n| {
                let soh = match k % 3 {
                    0 => 1.0 - 0.15 * n / n_max,
                    1 => 1.0 - 0.15 * (n / n_max).sqrt(),
                    _ => 1.0 - 0.15 * (n / n_max).powf(0.7),
                };
                3.0 * soh + sd * gauss(&mut state)
            })
            .collect();
        let f = fit_capacity(&x, &y, &FadeFitOptions::default()).unwrap();
        said += usize::from(f.warnings.iter().any(|w| w.starts_with("knee:")));
    }
    eprintln!("{said} knees said of {total} smooth fades");
    assert!(
        said * 50 <= total,
        "{said} knees said of {total} smooth fades"
    );
}

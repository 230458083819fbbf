//! Calibration of `fade fit`'s P10–P90 on synthetic packs drawn from known laws (issue 21,
//! item 1): the 80 % interval of the mixture of the laws must hold the true flights to SOH 0.8
//! in 80 ± 5 % of 2000 packs for data drawn from each of the four laws in turn, and the
//! chosen law alone (no mixture) must not — so the test fails if the mixture is dropped.
//!
//! A pack: `Q0 = 3 Ah (±1 %)`, a true life (SOH 0.8) log-uniform in 500–2000 flights, the law's
//! parameters set to it (the power law's `z` uniform in 0.4–0.9; the √n + exponential law with
//! `β` uniform in [0.5, 1] of the life, inside the fit's searched `[n_max/20, 2 n_max]`, its
//! exponential 30–60 % of the fade at the end of life), 12–20 capacity checks evenly over the
//! first half of the life, 5 mAh of Gaussian noise.
//!
//! Measured (200 draws per law), the laws weighed by their Akaike weights (the default,
//! `Evidence::Akaike`; reasons stated before it was measured in the module docs of
//! `ea_fit::fade`): linear 82.65 %, √n 79.85 %, √n + exponential 77.15 %, power 77.25 % for the
//! mixture against 70.45 %, 76.4 %, 65.75 % and 73.6 % for the chosen law alone (the true law's
//! own band: 79.05 %, 79.25 %, 91.05 %, 76.8 %). Every law is inside 80 ± 5 %, and the chosen
//! law alone is outside it for the linear and the knee laws, so the test fails if the mixture
//! is dropped.
//!
//! With the Schwarz weights (`Evidence::Schwarz`, the default before; the first ignored test
//! below reproduces it): 83.5 %, 79.7 %, 74.7 % and 77.2 %: the knee law short of the target,
//! the simpler laws, which cannot see a knee beyond the checks, keeping enough weight to lift
//! P10 above the truth. Stacking the laws on their predictions of the later half of the checks
//! (`Evidence::Stacking`) covered less, measured once: 76.3 %, 77.8 %, 54.2 % and 70.2 %; the
//! second ignored test reproduces it.

use ea_fit::fade::{CapacityLaw, Evidence, FadeFitOptions, fit_capacity, flights_to};

/// splitmix64 and Box–Muller: the packs' own deterministic stream.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// Pack `seed` of law `g`: its checks `(flights, Ah)` and its true flights to SOH 0.8.
fn pack(g: CapacityLaw, seed: u64) -> (Vec<f64>, Vec<f64>, f64) {
    let mut r = Rng(seed * 7919 + 17);
    let q0 = 3.0 * (1.0 + 0.01 * r.normal());
    let life = 500.0 * 4f64.powf(r.uniform());
    let p = match g {
        CapacityLaw::Linear => vec![q0, 0.2 / life],
        CapacityLaw::Sqrt => vec![q0, 0.2 / life.sqrt()],
        CapacityLaw::Power => {
            let z = 0.4 + 0.5 * r.uniform();
            vec![q0, 0.2 / life.powf(z), z]
        }
        CapacityLaw::SqrtExp => {
            let beta = life / (1.0 + r.uniform());
            let f = 0.3 + 0.3 * r.uniform();
            vec![
                q0,
                (1.0 - f) * 0.2 / life.sqrt(),
                f * 0.2 / (life / beta).exp(),
                beta,
            ]
        }
    };
    let truth = flights_to(g, &p, 0.8).expect("every synthetic pack reaches SOH 0.8");
    let checks = 12 + (r.uniform() * 8.4) as usize;
    let last = 0.5 * truth;
    let x: Vec<f64> = (0..checks)
        .map(|i| last * i as f64 / (checks - 1) as f64)
        .collect();
    let y = x
        .iter()
        .map(|&n| p[0] * g.soh(&p, n) + 0.005 * r.normal())
        .collect();
    (x, y, truth)
}

/// Of `packs` packs of law `g`: how many P10–P90 intervals hold the truth, of the mixture, of
/// the chosen law alone (its own percentiles in `per_law`) and of the true law's own
/// percentiles, on every available core, the laws weighed by `evidence`.
fn coverage(g: CapacityLaw, packs: u64, evidence: Evidence) -> (f64, f64, f64) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    let counts: Vec<(u64, u64, u64)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                s.spawn(move || {
                    let (mut mixed, mut chosen, mut own_law) = (0, 0, 0);
                    for seed in (t..packs).step_by(threads as usize) {
                        let (x, y, truth) = pack(g, seed);
                        let o = FadeFitOptions {
                            draws: 200,
                            evidence,
                            ..FadeFitOptions::default()
                        };
                        let f = fit_capacity(&x, &y, &o).unwrap();
                        let p = &f.prediction;
                        assert_eq!(p.evidence, evidence);
                        mixed += u64::from(p.flights_p10 <= truth && truth <= p.flights_p90);
                        let own = p.per_law[f.chosen].percentiles.unwrap();
                        let (lo, hi) = (
                            own[0].unwrap_or(f64::INFINITY),
                            own[2].unwrap_or(f64::INFINITY),
                        );
                        chosen += u64::from(lo <= truth && truth <= hi);
                        if let Some(l) = p.per_law.iter().find(|l| l.law == g)
                            && let Some([Some(lo), _, hi]) = l.percentiles
                        {
                            own_law +=
                                u64::from(lo <= truth && truth <= hi.unwrap_or(f64::INFINITY));
                        }
                    }
                    (mixed, chosen, own_law)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let (m, c, o) = counts
        .iter()
        .fold((0, 0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
    let n = packs as f64;
    (m as f64 / n, c as f64 / n, o as f64 / n)
}

#[test]
fn the_mixture_of_the_laws_covers_the_true_life_80_percent_of_the_time() {
    const PACKS: u64 = 2000;
    let evidence = FadeFitOptions::default().evidence;
    assert_eq!(evidence, Evidence::Akaike, "the default weights");
    let mut report = Vec::new();
    for g in CapacityLaw::ALL {
        let (mixed, chosen, own) = coverage(g, PACKS, evidence);
        eprintln!(
            "{:8}: P10–P90 of the mixture holds the truth in {:.2} % of {PACKS} packs, of the chosen law alone in {:.2} %, of the true law's own band in {:.2} %",
            g.name(),
            100.0 * mixed,
            100.0 * chosen,
            100.0 * own
        );
        report.push((g, mixed, chosen));
    }
    for &(g, mixed, _) in &report {
        assert!((0.75..=0.85).contains(&mixed), "{g:?}: {report:?}");
    }
    // the chosen law alone is not calibrated: without the mixture this test fails
    let outside: Vec<CapacityLaw> = report
        .iter()
        .filter(|&&(_, _, chosen)| !(0.75..=0.85).contains(&chosen))
        .map(|r| r.0)
        .collect();
    assert!(
        outside.contains(&CapacityLaw::Linear) && outside.contains(&CapacityLaw::SqrtExp),
        "{report:?}"
    );
}

/// The same calibration with the Schwarz weights ([`Evidence::Schwarz`], the default before
/// the Akaike weights): the knee law's packs covered in 74.7 %, short of 80 ± 5 %. Not run by
/// default (as slow as the test above); run with
/// `cargo test -p ea-fit --test coverage schwarz -- --ignored --nocapture`. It holds the
/// measured numbers (to the 0.1 % they were reported at).
#[test]
#[ignore = "the Schwarz weights' calibration, reported in the module docs; as slow as the default test"]
fn the_schwarz_weights_cover_the_knee_laws_packs_too_little() {
    const PACKS: u64 = 2000;
    for (g, measured) in [
        (CapacityLaw::Linear, 0.835),
        (CapacityLaw::Sqrt, 0.797),
        (CapacityLaw::SqrtExp, 0.747),
        (CapacityLaw::Power, 0.772),
    ] {
        let (mixed, ..) = coverage(g, PACKS, Evidence::Schwarz);
        eprintln!(
            "{:8}: P10–P90 of the Schwarz mixture holds the truth in {:.2} % of {PACKS} packs",
            g.name(),
            100.0 * mixed
        );
        assert!(
            (mixed - measured).abs() <= 0.0005 + 1e-9,
            "{g:?}: {mixed} vs {measured}"
        );
    }
}

/// The same calibration with the laws weighed by stacking on the later half of the checks
/// ([`Evidence::Stacking`]), which was measured below the Schwarz weights' coverage for every
/// law (module docs of `ea_fit::fade`): not run by default (it costs as much as the test above); run with
/// `cargo test -p ea-fit --test coverage -- --ignored --nocapture`. It holds the measured
/// numbers, so a change to the stacking that moves them shows here.
#[test]
#[ignore = "the stacking's calibration, reported in the module docs; as slow as the Schwarz test"]
fn stacking_on_the_later_checks_covers_less_than_the_schwarz_weights() {
    const PACKS: u64 = 2000;
    for (g, measured) in [
        (CapacityLaw::Linear, 0.7635),
        (CapacityLaw::Sqrt, 0.778),
        (CapacityLaw::SqrtExp, 0.5425),
        (CapacityLaw::Power, 0.702),
    ] {
        let (mixed, ..) = coverage(g, PACKS, Evidence::Stacking);
        eprintln!(
            "{:8}: P10–P90 of the stacked mixture holds the truth in {:.1} % of {PACKS} packs",
            g.name(),
            100.0 * mixed
        );
        assert!(
            (mixed - measured).abs() < 1e-9,
            "{g:?}: {mixed} vs {measured}"
        );
    }
}

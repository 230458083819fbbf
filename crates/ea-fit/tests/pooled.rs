//! The pooled fit across packs (`ea_fit::pooled`, issue 21 §2) on synthetic populations drawn
//! from known laws and a known spread `σ`: the fit recovers `σ` within its standard error as
//! often as a standard error promises, a pack with many checks tends to its own fit, the 80 %
//! interval of a new pack's posterior holds its true life in 80 ± 5 % of 2000 packs per law, and
//! bad input is refused in one line naming the pack.
//!
//! A population: `Q0 = 3 Ah (±1 %)`, a typical life (SOH 0.8) of 1000 flights, the law's shape
//! fixed (power `z = 0.6`; √n + exponential `β` = 800 flights with the exponential 40 % of the
//! fade at the typical end of life), each pack's α (and α₄) times `e^{σ z}`, `z ~ N(0, 1)`;
//! checks every 40 flights up to `last`, 5 mAh of Gaussian noise.

use ea_fit::fade::{CapacityLaw, FadeFitOptions, fit_capacity, flights_to};
use ea_fit::pooled::{Covariate, PoolPack, PooledOptions, fit_pooled};

/// splitmix64 and Box–Muller.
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

/// The typical pack's parameters of law `g` (Q0 = 1): life 1000 flights to SOH 0.8.
fn typical(g: CapacityLaw) -> Vec<f64> {
    let life: f64 = 1000.0;
    match g {
        CapacityLaw::Linear => vec![1.0, 0.2 / life],
        CapacityLaw::Sqrt => vec![1.0, 0.2 / life.sqrt()],
        CapacityLaw::Power => vec![1.0, 0.2 / life.powf(0.6), 0.6],
        CapacityLaw::SqrtExp => {
            let beta = 800.0;
            vec![
                1.0,
                0.6 * 0.2 / life.sqrt(),
                0.4 * 0.2 / (life / beta).exp(),
                beta,
            ]
        }
    }
}

/// A pack of law `g` with factor `e^{sigma z}`: its checks every 40 flights up to `last`
/// (`None`: up to its true life) and its true flights to SOH 0.8.
fn pack(
    g: CapacityLaw,
    sigma: f64,
    r: &mut Rng,
    last: Option<f64>,
    name: String,
) -> (PoolPack, f64) {
    let mut p = typical(g);
    let f = (sigma * r.normal()).exp();
    p[0] = 3.0 * (1.0 + 0.01 * r.normal());
    p[1] *= f;
    if g == CapacityLaw::SqrtExp {
        p[2] *= f;
    }
    let truth = flights_to(g, &p, 0.8).expect("a synthetic pack reaches SOH 0.8");
    let last = last.unwrap_or(truth);
    let flights: Vec<f64> = (0..)
        .map(|k| 40.0 * k as f64)
        .take_while(|&n| n <= last)
        .collect();
    let capacity_ah = flights
        .iter()
        .map(|&n| p[0] * g.soh(&p, n) + 0.005 * r.normal())
        .collect();
    (
        PoolPack {
            name,
            flights,
            capacity_ah,
        },
        truth,
    )
}

fn population(g: CapacityLaw, sigma: f64, packs: usize, r: &mut Rng) -> Vec<PoolPack> {
    (0..packs)
        .map(|j| pack(g, sigma, r, None, format!("p{j}")).0)
        .collect()
}

fn one_law(g: CapacityLaw) -> PooledOptions {
    PooledOptions {
        laws: vec![g],
        ..PooledOptions::default()
    }
}

#[test]
fn the_spread_is_recovered_within_its_standard_error() {
    // 40 populations of 15 packs, σ = 0.3: the z-scores (σ̂ − σ)/se(σ̂) within 1 in about 68 %
    // of them and within 2 in about 95 %
    let sigma = 0.3;
    for g in [CapacityLaw::Sqrt, CapacityLaw::Linear] {
        let mut r = Rng(11);
        let z: Vec<f64> = (0..40)
            .map(|_| {
                let f = fit_pooled(&population(g, sigma, 15, &mut r), &one_law(g)).unwrap();
                let l = &f.laws[0];
                (l.sigma - sigma) / l.sigma_se.expect("a standard error")
            })
            .collect();
        let within = |k: f64| z.iter().filter(|v| v.abs() < k).count() as f64 / z.len() as f64;
        eprintln!(
            "{g:?}: within 1 se {:.3}, within 2 se {:.3}",
            within(1.0),
            within(2.0)
        );
        assert!((0.5..=0.85).contains(&within(1.0)), "{g:?} {z:?}");
        assert!(within(2.0) >= 0.85, "{g:?} {z:?}");
    }
}

#[test]
fn a_pack_with_many_checks_tends_to_its_own_fit() {
    let mut r = Rng(5);
    let g = CapacityLaw::Sqrt;
    let mut packs = population(g, 0.3, 8, &mut r);
    // the last pack: a check every flight to its end of life
    let (mut big, _) = pack(g, 0.3, &mut r, None, "big".into());
    let p = typical(g);
    let last = big.flights[big.flights.len() - 1];
    big.flights = (0..=last as usize).map(|k| k as f64).collect();
    big.capacity_ah = big
        .flights
        .iter()
        .map(|&n| 3.0 * (1.0 - 1.7 * p[1] * n.sqrt()) + 0.005 * r.normal())
        .collect();
    packs.push(big.clone());
    let f = fit_pooled(&packs, &one_law(g)).unwrap();
    let own = fit_capacity(&big.flights, &big.capacity_ah, &FadeFitOptions::default()).unwrap();
    let own_sqrt = own.laws.iter().find(|l| l.law == g).unwrap();
    let l = &f.laws[0];
    let post = &f.packs[packs.len() - 1];
    let alpha = l.params[1] * post.factor.p50;
    let se = own_sqrt.std_errors.as_ref().unwrap()[1];
    assert!(
        (alpha - own_sqrt.params[1]).abs() < 2.0 * se,
        "{alpha} vs {} ± {se}",
        own_sqrt.params[1]
    );
    // its band is narrow: a few standard errors of its own α
    assert!(
        (post.factor.p90 - post.factor.p10) * l.params[1] < 8.0 * se,
        "{post:?}"
    );
    // and a pack of a few checks keeps a band of the order of the spread
    let few = &packs[0];
    let small = f
        .posterior("few", &few.flights[..3], &few.capacity_ah[..3])
        .unwrap();
    let ratio = |p: &ea_fit::pooled::PackPosterior| p.factor.p90 / p.factor.p10;
    assert!(
        ratio(&small) > 1.05 && ratio(&small) > 3.0 * (ratio(post) - 1.0) + 1.0,
        "{small:?}"
    );
    assert!(ratio(&f.prior) > ratio(&small), "{:?}", f.prior);
}

/// Of 2000 new packs of law `g` (50 populations of 15 packs, 40 new packs each, their checks
/// over the first 30 % of their life), the fraction whose P10–P90 holds the true life.
fn coverage(g: CapacityLaw) -> f64 {
    let mut hits = 0;
    let mut all = 0;
    for k in 0..50 {
        let mut r = Rng(1000 + k);
        let pop = population(g, 0.3, 15, &mut r);
        let f = fit_pooled(&pop, &one_law(g)).unwrap();
        for j in 0..40 {
            let mut p = typical(g);
            let fac = (0.3 * r.normal()).exp();
            p[0] = 3.0 * (1.0 + 0.01 * r.normal());
            p[1] *= fac;
            if g == CapacityLaw::SqrtExp {
                p[2] *= fac;
            }
            let truth = flights_to(g, &p, 0.8).unwrap();
            let x: Vec<f64> = (0..)
                .map(|k| 40.0 * k as f64)
                .take_while(|&n| n <= 0.3 * truth)
                .collect();
            let y: Vec<f64> = x
                .iter()
                .map(|&n| p[0] * g.soh(&p, n) + 0.005 * r.normal())
                .collect();
            let post = f.posterior(&format!("new{j}"), &x, &y).unwrap();
            let [lo, _, hi] = post.prediction.flights;
            hits += usize::from(lo <= truth && truth <= hi);
            all += 1;
        }
    }
    hits as f64 / all as f64
}

#[test]
fn the_80_percent_interval_of_a_new_pack_holds_its_life_in_80_percent_of_packs() {
    for g in CapacityLaw::ALL {
        let c = coverage(g);
        eprintln!("{g:?}: P10–P90 coverage {:.1} %", 100.0 * c);
        assert!((0.75..=0.85).contains(&c), "{g:?}: {c}");
    }
}

#[test]
fn bad_input_is_refused_naming_the_pack() {
    let mut r = Rng(3);
    let pop = population(CapacityLaw::Sqrt, 0.3, 3, &mut r);
    let e = fit_pooled(&pop[..1], &PooledOptions::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "1 cell: a pooled fit needs at least 2 cells or packs (a spread between them)"
    );
    let mut short = pop.clone();
    short[1].flights.truncate(2);
    short[1].capacity_ah.truncate(2);
    let e = fit_pooled(&short, &PooledOptions::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "cell p1: 2 capacity checks: a pooled fit needs at least 3 per cell"
    );
    let mut nan = pop.clone();
    nan[2].capacity_ah[1] = f64::NAN;
    let e = fit_pooled(&nan, &PooledOptions::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "cell p2: point 2: capacity NaN Ah must be a finite number > 0"
    );
}

/// A fleet pack's checks `(h, soh)` at factor `f`: SOH = 1 − f·h + noise (±`noise`, a fixed
/// pattern).
fn fleet_checks(f: f64, hs: &[f64], noise: f64) -> Vec<(f64, f64)> {
    hs.iter()
        .enumerate()
        .map(|(k, &h)| (h, 1.0 - f * h + noise * [0.0, 1.0, -1.0, 0.5, -0.5][k % 5]))
        .collect()
}

fn sse_of(c: &[(f64, f64)]) -> impl Fn(f64) -> f64 + '_ {
    move |b: f64| {
        c.iter()
            .map(|(h, y)| (y - (1.0 - b.exp() * h)).powi(2))
            .sum()
    }
}

#[test]
fn one_fleet_pack_with_many_checks_converges_to_its_own_fit() {
    use ea_fit::pooled::factor_posterior;
    let hs: Vec<f64> = (1..=200).map(|n| 0.004 * f64::from(n * 5).sqrt()).collect();
    for truth in [0.7, 1.3, 2.5] {
        let c = fleet_checks(truth, &hs, 0.005);
        let b = factor_posterior(&sse_of(&c), 0.15, 0.005).band();
        assert!((b.p50 / truth - 1.0).abs() < 0.01, "{truth}: {b:?}");
        assert!(b.p90 / b.p10 < 1.02, "{truth}: {b:?}");
        // a few checks leave it wider
        let few = factor_posterior(&sse_of(&c[..3]), 0.15, 0.005).band();
        assert!(few.p90 / few.p10 > b.p90 / b.p10, "{few:?} vs {b:?}");
    }
}

#[test]
fn a_check_that_contradicts_the_prior_widens_the_band() {
    use ea_fit::pooled::factor_posterior;
    let hs = [0.05];
    let agree = fleet_checks(1.0, &hs, 0.0);
    let contra = fleet_checks(3.0, &hs, 0.0);
    let pa = factor_posterior(&sse_of(&agree), 0.15, 0.01);
    let pc = factor_posterior(&sse_of(&contra), 0.15, 0.01);
    let (a, c) = (pa.band(), pc.band());
    assert!(
        pa.wide_weight < 0.2 && pc.wide_weight > 0.5,
        "{pa:?} {pc:?}"
    );
    let width = |b: &ea_fit::pooled::FactorBand| (b.p90 / b.p10).ln();
    // the plain Gaussian prior alone puts the pack between prior and check, narrowly
    let p = ea_fit::pooled::factor_posterior_with_tail(&sse_of(&contra), 0.15, 0.01, 0.0).band();
    assert!(
        p.p90 < 2.7,
        "the plain prior's compromise misses the check's own 3: {p:?}"
    );
    assert!(width(&c) > 1.5 * width(&p), "{c:?} vs plain {p:?}");
    assert!(width(&c) > width(&a), "{c:?} vs agreeing {a:?}");
    assert!(
        c.p10 < p.p50 && c.p90 > 3.0,
        "the band spans the compromise and the check: {c:?}"
    );
    // agreeing, the average is the plain posterior to within its tail
    let pa0 = ea_fit::pooled::factor_posterior_with_tail(&sse_of(&agree), 0.15, 0.01, 0.0).band();
    assert!(
        (width(&a) / width(&pa0) - 1.0).abs() < 0.15,
        "{a:?} vs {pa0:?}"
    );
    // no checks: the prior, median 1
    let p = factor_posterior(&|_| 0.0, 0.15, 0.01).band();
    assert!(
        (p.p50 - 1.0).abs() < 1e-3 && p.p10 < 0.85 && p.p90 > 1.15,
        "{p:?}"
    );
}

/// A fold of the bits of every number of a fit (FNV-style): equal only when bit-identical.
fn fit_bits(f: &ea_fit::pooled::PooledFit) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        h ^= v.to_bits();
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    for l in &f.laws {
        for &p in &l.params {
            eat(p);
        }
        for v in [
            l.mu,
            l.mu_se,
            l.sigma,
            l.sigma_se.unwrap_or(-1.0),
            l.noise_ah,
            l.bic,
            l.weight,
            l.log_marginal,
        ] {
            eat(v);
        }
    }
    for p in f.packs.iter().chain([&f.prior]) {
        for v in [
            p.q0_ah,
            p.factor.mean,
            p.factor.p10,
            p.factor.p50,
            p.factor.p90,
        ] {
            eat(v);
        }
        for v in p.prediction.flights {
            eat(v);
        }
    }
    h
}

#[test]
fn without_covariates_the_fit_is_bit_identical_to_before_them() {
    // pinned from the fit as it was before covariates were added (every law, 15 √n packs)
    let mut r = Rng(3);
    let f = fit_pooled(
        &population(CapacityLaw::Sqrt, 0.3, 15, &mut r),
        &PooledOptions::default(),
    )
    .unwrap();
    let post = f
        .posterior("new", &[0.0, 40.0, 80.0, 120.0], &[3.0, 2.95, 2.93, 2.91])
        .unwrap();
    let h = fit_bits(&f) ^ post.prediction.flights[1].to_bits() ^ post.factor.p90.to_bits();
    eprintln!("bits {h:#x}");
    assert_eq!(h, 0x40dd_9651_8c9c_d207);
}

/// A √n population of `packs` packs whose log-rate is `slope · (x − 5) + σ z`, `x` uniform in
/// `[0, 10]`: the packs and the covariate's values.
fn covariate_population(
    slope: f64,
    sigma: f64,
    packs: usize,
    r: &mut Rng,
) -> (Vec<PoolPack>, Vec<f64>) {
    let g = CapacityLaw::Sqrt;
    let xs: Vec<f64> = (0..packs).map(|_| 10.0 * r.uniform()).collect();
    let pop = xs
        .iter()
        .enumerate()
        .map(|(j, &x)| {
            let mut p = typical(g);
            p[0] = 3.0 * (1.0 + 0.01 * r.normal());
            p[1] *= (slope * (x - 5.0) + sigma * r.normal()).exp();
            let truth = flights_to(g, &p, 0.8).expect("reaches SOH 0.8");
            let flights: Vec<f64> = (0..)
                .map(|k| 40.0 * k as f64)
                .take_while(|&n| n <= truth)
                .collect();
            let capacity_ah = flights
                .iter()
                .map(|&n| p[0] * g.soh(&p, n) + 0.005 * r.normal())
                .collect();
            PoolPack {
                name: format!("p{j}"),
                flights,
                capacity_ah,
            }
        })
        .collect();
    (pop, xs)
}

fn with_covariate(xs: &[f64], reference: Option<f64>) -> PooledOptions {
    PooledOptions {
        covariates: vec![Covariate {
            name: "load_a".into(),
            values: xs.to_vec(),
            reference,
        }],
        ..one_law(CapacityLaw::Sqrt)
    }
}

#[test]
fn a_known_slope_and_spread_are_recovered_within_their_standard_errors() {
    // 40 populations of 20 packs, slope 0.1 per unit (a factor e^1 over the range), σ = 0.2
    let (slope, sigma) = (0.1, 0.2);
    let mut r = Rng(23);
    let mut zs = Vec::new();
    let mut zb = Vec::new();
    let mut wider = 0;
    for _ in 0..40 {
        let (pop, xs) = covariate_population(slope, sigma, 20, &mut r);
        let f = fit_pooled(&pop, &with_covariate(&xs, Some(5.0))).unwrap();
        let l = &f.laws[0];
        let c = &l.covariates[0];
        assert_eq!(c.name, "load_a");
        assert_eq!(c.reference, 5.0);
        zs.push((l.sigma - sigma) / l.sigma_se.expect("a standard error of sigma"));
        zb.push((c.slope - slope) / c.slope_se.expect("a standard error of the slope"));
        // without the covariate the spread takes the slope's share too
        let plain = fit_pooled(&pop, &one_law(CapacityLaw::Sqrt)).unwrap();
        if plain.laws[0].sigma > l.sigma {
            wider += 1;
        }
        // each pack's prior is at its own covariate, the population's at the reference
        assert_eq!(f.packs[0].covariates, vec![xs[0]]);
        assert_eq!(f.prior.covariates, vec![5.0]);
    }
    let within = |z: &[f64], k: f64| z.iter().filter(|v| v.abs() < k).count() as f64 / 40.0;
    eprintln!(
        "sigma: within 1 se {:.3}, 2 se {:.3}; slope: within 1 se {:.3}, 2 se {:.3}; plain sigma wider in {wider} of 40",
        within(&zs, 1.0),
        within(&zs, 2.0),
        within(&zb, 1.0),
        within(&zb, 2.0)
    );
    for (what, z) in [("sigma", &zs), ("slope", &zb)] {
        assert!((0.5..=0.9).contains(&within(z, 1.0)), "{what} {z:?}");
        assert!(within(z, 2.0) >= 0.85, "{what} {z:?}");
    }
    assert!(wider >= 38, "{wider}");
}

#[test]
fn a_new_packs_prior_follows_its_covariate() {
    let mut r = Rng(31);
    let (pop, xs) = covariate_population(0.1, 0.2, 20, &mut r);
    let f = fit_pooled(&pop, &with_covariate(&xs, None)).unwrap();
    let l = &f.laws[0];
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    assert_eq!(l.covariates[0].reference, mean);
    assert_eq!(f.covariate_names(), vec!["load_a".to_string()]);
    // no checks: the prior at x; a higher load fades faster, so a shorter life
    let lo = f.posterior_at("lo", &[], &[], &[1.0]).unwrap();
    let hi = f.posterior_at("hi", &[], &[], &[9.0]).unwrap();
    assert!(hi.prediction.flights[1] < lo.prediction.flights[1]);
    let ratio = hi.factor.p50 / lo.factor.p50;
    let want = (8.0 * l.covariates[0].slope).exp();
    assert!((ratio / want - 1.0).abs() < 0.02, "{ratio} {want}");
    // at the reference it is the population prior
    let at_ref = f.posterior_at("ref", &[], &[], &[mean]).unwrap();
    assert_eq!(at_ref.prediction.flights, f.prior.prediction.flights);
    // the prior narrower than without the covariate
    let plain = fit_pooled(&pop, &one_law(CapacityLaw::Sqrt)).unwrap();
    let w = |p: &ea_fit::pooled::PackPosterior| p.factor.p90 / p.factor.p10;
    assert!(
        w(&f.prior) < w(&plain.prior),
        "{} {}",
        w(&f.prior),
        w(&plain.prior)
    );
    assert!(f.posterior_at("x", &[], &[], &[]).is_err());
    assert!(f.posterior_at("x", &[], &[], &[f64::NAN]).is_err());
}

#[test]
fn bad_covariates_are_refused_in_one_line() {
    let mut r = Rng(37);
    let (pop, xs) = covariate_population(0.1, 0.2, 8, &mut r);
    let msg = |o: PooledOptions| fit_pooled(&pop, &o).unwrap_err().to_string();
    let e = msg(with_covariate(&xs[..7], None));
    assert!(
        e.contains("load_a") && e.contains("7 values for 8 cells"),
        "{e}"
    );
    let mut nan = xs.clone();
    nan[2] = f64::INFINITY;
    let e = msg(with_covariate(&nan, None));
    assert!(e.contains("cell p2") && e.contains("finite"), "{e}");
    let e = msg(with_covariate(&[4.0; 8], None));
    assert!(e.contains("is 4 for every cell"), "{e}");
    let e = msg(with_covariate(&xs, Some(f64::NAN)));
    assert!(e.contains("reference"), "{e}");
    let e = fit_pooled(&pop[..3], &with_covariate(&xs[..3], None))
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 4 cells"), "{e}");
    let mut two = with_covariate(&xs, None);
    let doubled: Vec<f64> = xs.iter().map(|v| 2.0 * v + 1.0).collect();
    two.covariates.push(Covariate {
        name: "twice".into(),
        values: doubled,
        reference: None,
    });
    let e = msg(two);
    assert!(e.contains("collinear"), "{e}");
    assert!(!e.contains('\n'), "{e}");
    // outside the range: a warning, not an error
    let f = fit_pooled(&pop, &with_covariate(&xs, Some(100.0))).unwrap();
    assert!(
        f.warnings.iter().any(|w| w.contains("extrapolation")),
        "{:?}",
        f.warnings
    );
}

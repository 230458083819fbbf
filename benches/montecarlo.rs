//! Monte Carlo benchmarks (issue 12 targets; run: `cargo bench --bench montecarlo`).
//!
//! * `montecarlo full-discharge 10^6 lives`: 10⁶ draws of the `sqrt` scenario with a lognormal
//!   σ = 0.1 on alpha, each one closed-form lifetime at 100 km/h, folded into the sketches, on
//!   the whole pool (target ≤ 1 s on 2 cores), next to the same 10⁶ lives without the Monte
//!   Carlo machinery (the closed form called in a loop over pre-drawn alphas) so that the
//!   ratio is the cost of sampling, validating and sketching;
//! * `montecarlo uam 10 draws`: ten draws of the default `optimize --mission uam --leg 50km`
//!   (151 speeds × 3 scenarios ≈ 1.77 M flights each): ×100 is the library time of
//!   `--draws 1000`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ea_model::mission::{FixedLegSpec, MissionSpec};
use ea_model::params::ScenarioSpec;
use ea_model::uncertainty::Distribution;
use ea_sweep::montecarlo::{Draws, Silent, lifetimes, optimize_uam};
use ea_sweep::request::{Request, ScenarioSource};

fn uncertain(mission: MissionSpec, scenarios: &[&str]) -> ea_sweep::request::Resolved {
    let mut spec = ScenarioSpec::default();
    for f in &spec.fade {
        let alpha = format!("fade[{}].alpha", f.name);
        spec.uncertainty
            .insert(alpha, Distribution::Lognormal { sigma: 0.1 });
    }
    Request {
        source: ScenarioSource::Spec(Box::new(spec)),
        scenarios: scenarios.iter().map(|s| s.to_string()).collect(),
        mission,
        ..Request::default()
    }
    .resolve()
    .unwrap()
}

fn bench_full_discharge(c: &mut Criterion) {
    let req = uncertain(MissionSpec::full_discharge(), &["sqrt"]);
    let n = 1_000_000;
    let mut g = c.benchmark_group("montecarlo full-discharge 10^6 lives");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    g.throughput(Throughput::Elements(n));
    g.bench_function("lifetimes (sample, validate, closed form, sketch)", |b| {
        b.iter(|| lifetimes(black_box(&req), 100.0, &Draws::new(n, 1), &Silent).unwrap())
    });
    // Baseline: the closed form alone over the same alphas, in parallel.
    let sampler = ea_model::uncertain::ScenarioSampler::new(&req.spec).unwrap();
    let alphas: Vec<f64> = (0..n).map(|k| sampler.draw(1, k).fade[0].alpha).collect();
    let m = MissionSpec::full_discharge()
        .build(&req.scenario, ea_model::units::kmh_to_ms(100.0))
        .unwrap();
    let ea_model::mission::AnyMission::FullDischarge(fd) = &m else {
        unreachable!()
    };
    let opts = req.options;
    let battery = req.scenario.battery;
    g.bench_function("closed form only", |b| {
        use rayon::prelude::*;
        b.iter(|| {
            alphas
                .par_iter()
                .map(|&a| {
                    let f = ea_model::fade::Fade::sqrt(a).unwrap();
                    ea_model::closed_form::full_discharge(&battery, &f, fd, &opts).cycles
                })
                .sum::<u64>()
        })
    });
    g.finish();
}

fn bench_uam(c: &mut Criterion) {
    let req = uncertain(MissionSpec::fixed_leg(50.0), &["all"]);
    let leg = FixedLegSpec::default();
    let speeds = ea_sweep::sweep::speed_grid(50.0, 200.0, 1.0).unwrap();
    let nominal = ea_sweep::uam::optimize_uam(&req.scenario, &leg, &speeds, &req.options).unwrap();
    let mut g = c.benchmark_group("montecarlo uam 10 draws");
    g.sample_size(10);
    g.bench_function("151 speeds × 3 per draw", |b| {
        b.iter(|| {
            optimize_uam(
                black_box(&req),
                &leg,
                &speeds,
                nominal.best.speed_kmh,
                &Draws::new(10, 1),
                &Silent,
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench_full_discharge, bench_uam);
criterion_main!(benches);

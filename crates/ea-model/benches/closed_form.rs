//! Closed-form vs loop full-discharge lifetimes (run: `cargo bench -p ea-model --bench
//! closed_form`).
//!
//! `paper sweep`: the paper's 303 lifetimes (default scenario, 80 Ah, 50..150 km/h step 1 × the
//! three fade laws of Table 3) on one thread, once with the engine's loop
//! ([`ea_model::lifetime::simulate`]) and once with [`ea_model::closed_form::full_discharge`], in
//! the same process: the figure to read is the ratio (issue 12 target: closed form ≤ 100 µs).
//!
//! `monte carlo`: 10⁴ draws of the sqrt-exp lifetime at 100 km/h with lognormal α3 and α4
//! (σ = 0.1), each from its own [`ea_model::uncertainty::DrawRng`], gathered in quantile
//! sketches of cycles and range: the per-draw cost of a banded answer on one thread (issue 12
//! target: 10⁶ lifetimes ≤ 1 s on two cores, i.e. ≤ 2 µs per draw per core).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ea_model::closed_form::full_discharge;
use ea_model::fade::Fade;
use ea_model::lifetime::{LifetimeOptions, simulate};
use ea_model::mission::FullDischarge;
use ea_model::params::ScenarioSpec;
use ea_model::uncertainty::{Distribution, DrawRng, QuantileSketch};
use ea_model::units::kmh_to_ms;
use ea_model::with_law;

fn bench_sweep(c: &mut Criterion) {
    let s = ScenarioSpec::default().validate().unwrap();
    let opts = LifetimeOptions::default();
    let missions: Vec<FullDischarge> = (50..=150)
        .map(|kmh| FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(kmh as f64)).unwrap())
        .collect();
    let mut g = c.benchmark_group("paper sweep (303 lifetimes)");
    g.throughput(Throughput::Elements(
        (missions.len() * s.fades.len()) as u64,
    ));
    g.bench_function("loop", |b| {
        b.iter(|| {
            let mut cycles = 0;
            for f in &s.fades {
                for m in &missions {
                    cycles += with_law!(&f.fade, |law| simulate(
                        black_box(&s.battery),
                        law,
                        black_box(m),
                        &opts,
                        None
                    ))
                    .cycles;
                }
            }
            cycles
        })
    });
    g.bench_function("closed form", |b| {
        b.iter(|| {
            let mut cycles = 0;
            for f in &s.fades {
                for m in &missions {
                    cycles +=
                        full_discharge(black_box(&s.battery), &f.fade, black_box(m), &opts).cycles;
                }
            }
            cycles
        })
    });
    g.finish();
    let mut g = c.benchmark_group("closed form by law (101 lifetimes)");
    g.throughput(Throughput::Elements(missions.len() as u64));
    for f in &s.fades {
        g.bench_function(&f.name, |b| {
            b.iter(|| {
                missions
                    .iter()
                    .map(|m| full_discharge(black_box(&s.battery), &f.fade, m, &opts).cycles)
                    .sum::<u64>()
            })
        });
    }
    g.finish();
}

fn bench_monte_carlo(c: &mut Criterion) {
    let s = ScenarioSpec::default().validate().unwrap();
    let opts = LifetimeOptions::default();
    let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(100.0)).unwrap();
    let d = Distribution::Lognormal { sigma: 0.1 };
    let draws = 10_000u64;
    let mut g = c.benchmark_group("monte carlo (10^4 draws)");
    g.throughput(Throughput::Elements(draws));
    g.bench_function("sqrt-exp closed form + sketches", |b| {
        b.iter(|| {
            let mut cycles = QuantileSketch::new(1e-3).unwrap();
            let mut range = QuantileSketch::new(1e-3).unwrap();
            for k in 0..draws {
                let mut rng = DrawRng::for_draw(2026, k);
                let a3 = d.sample(2.0e-3, &mut rng);
                let a4 = d.sample(3.1e-5, &mut rng);
                let law = Fade::sqrt_exp(a3, a4, 1000.0).unwrap();
                let r = full_discharge(&s.battery, &law, &m, &opts);
                cycles.add(r.cycles as f64);
                range.add(r.total_distance_m);
            }
            (cycles.bands(), range.bands())
        })
    });
    g.finish();
}

criterion_group!(benches, bench_sweep, bench_monte_carlo);
criterion_main!(benches);

//! Closed-form vs loop full-discharge lifetimes (run: `cargo bench -p ea-model --bench
//! closed_form`).
//!
//! `paper sweep`: the paper's 303 lifetimes (default scenario, 80 Ah, 50..150 km/h step 1 × the
//! three fade laws of Table 3) on one thread, once with the engine's loop
//! ([`ea_model::lifetime::simulate`]) and once with [`ea_model::closed_form::full_discharge`], in
//! the same process: the figure to read is the ratio (issue 12 target: closed form ≤ 100 µs).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ea_model::closed_form::full_discharge;
use ea_model::lifetime::{LifetimeOptions, simulate};
use ea_model::mission::FullDischarge;
use ea_model::params::ScenarioSpec;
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

criterion_group!(benches, bench_sweep);
criterion_main!(benches);

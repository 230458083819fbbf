//! UAM fixed-leg benchmarks (run: `cargo bench --bench uam`).
//!
//! * `uam optimisation 151 speeds × 3`: the default `eaplan optimize --mission uam --leg 50km`
//!   computation (50..=200 km/h step 1 × the three Table 3 scenarios, ≈ 1.77 M flights), on one
//!   thread and on the whole pool, next to the same lives flown one `simulate` call at a time
//!   (what `optimize_uam` would do without `simulate_lanes`), so the ratio is the gain of
//!   interleaving independent lives.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ea_model::lifetime::{LifetimeOptions, simulate, simulate_many, simulate_nominal_legs};
use ea_model::mission::{AnyMission, MissionSpec, NominalLeg};
use ea_model::params::ScenarioSpec;
use ea_model::with_law;
use ea_sweep::sweep::speed_grid;
use ea_sweep::uam::{UamMission, optimize_uam};

fn bench_uam(c: &mut Criterion) {
    let s = ScenarioSpec::default().validate().unwrap();
    let m = UamMission::default();
    let speeds = speed_grid(50.0, 200.0, 1.0).unwrap();
    let opts = LifetimeOptions::default();
    let r = optimize_uam(&s, &m, &speeds, &opts).unwrap();
    let flights: u64 = r
        .per_speed
        .iter()
        .flat_map(|row| row.scenarios.iter())
        .map(|o| o.flights)
        .sum();
    let legs = ea_sweep::study::missions(&s, &MissionSpec::FixedLeg(m), &speeds).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();

    let mut g = c.benchmark_group("uam optimisation 151 speeds × 3");
    g.throughput(Throughput::Elements(flights));
    g.bench_function("sequential", |b| {
        b.iter(|| one.install(|| optimize_uam(black_box(&s), &m, &speeds, &opts).unwrap()))
    });
    g.bench_function("parallel", |b| {
        b.iter(|| optimize_uam(black_box(&s), &m, &speeds, &opts).unwrap())
    });
    g.bench_function("one simulate per life, sequential", |b| {
        b.iter(|| {
            let mut n = 0u64;
            for leg in &legs {
                for f in &s.fades {
                    n += with_law!(&f.fade, |law| simulate(
                        black_box(&s.battery),
                        law,
                        leg,
                        &opts,
                        None
                    ))
                    .cycles;
                }
            }
            n
        })
    });
    g.finish();

    // The engine alone on the same 453 lives, one thread: the 16 SIMD lanes that share one fade
    // cursor (what the studies use) against the four interleaved `Life::step` lanes.
    let nominal: Vec<NominalLeg> = legs
        .iter()
        .map(|m| match m {
            AnyMission::NominalLeg(l) => *l,
            _ => unreachable!("the default scenario flies nominal legs"),
        })
        .collect();
    let mut g = c.benchmark_group("fixed-leg lives 151 speeds × 3");
    g.throughput(Throughput::Elements(flights));
    g.bench_function("vector lanes sharing a cursor", |b| {
        b.iter(|| {
            let mut n = 0u64;
            for f in &s.fades {
                n += with_law!(&f.fade, |law| simulate_nominal_legs(
                    black_box(&s.battery),
                    law,
                    &nominal,
                    &opts
                ))
                .iter()
                .map(|l| l.cycles)
                .sum::<u64>();
            }
            n
        })
    });
    g.bench_function("four interleaved Life::step lanes", |b| {
        b.iter(|| {
            let mut n = 0u64;
            for f in &s.fades {
                n += with_law!(&f.fade, |law| simulate_many(
                    black_box(&s.battery),
                    law,
                    &nominal,
                    &opts
                ))
                .iter()
                .map(|l| l.cycles)
                .sum::<u64>();
            }
            n
        })
    });
    g.finish();
}

criterion_group!(benches, bench_uam);
criterion_main!(benches);

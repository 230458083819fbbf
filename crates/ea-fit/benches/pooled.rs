//! The issue-21 speed target of `fade fit --pooled`: 15 packs × 30 capacity checks, every law
//! fitted (the default), ≤ 1 s.
//!
//! `cargo bench -p ea-fit --bench pooled`. A synthetic √n population (σ = 0.3 on the rate,
//! 0.005 Ah check noise, a check every 40 flights), made here so the bench needs no data file.

use criterion::{Criterion, criterion_group, criterion_main};
use ea_fit::pooled::{PoolPack, PooledOptions, fit_pooled};

/// 15 packs of 3 Ah, `Q = Q0 (1 − α f √n)` with `α = 0.2/√1000` and `f = e^{0.3 z}`, 30
/// checks each at 0, 40, …, 1160 flights.
fn population() -> Vec<PoolPack> {
    // the project's counter-based draws: the same numbers on every run
    let mut r = ea_model::uncertainty::DrawRng::for_draw(21, 0);
    (0..15)
        .map(|j| {
            let f = (0.3 * r.standard_normal()).exp();
            let q0 = 3.0 * (1.0 + 0.01 * r.standard_normal());
            let flights: Vec<f64> = (0..30).map(|k| 40.0 * f64::from(k)).collect();
            let capacity_ah = flights
                .iter()
                .map(|&n| {
                    q0 * (1.0 - 0.2 / 1000f64.sqrt() * f * n.sqrt()) + 0.005 * r.standard_normal()
                })
                .collect();
            PoolPack {
                name: format!("p{j}"),
                flights,
                capacity_ah,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let packs = population();
    let options = PooledOptions::default();
    let f = fit_pooled(&packs, &options).expect("fits");
    eprintln!(
        "pooled: {} packs, {} checks, chosen {:?}",
        packs.len(),
        f.checks,
        f.laws[f.chosen].law
    );
    let mut g = c.benchmark_group("pooled");
    g.sample_size(10);
    g.bench_function("15_packs_30_checks_every_law", |b| {
        b.iter(|| fit_pooled(&packs, &options).expect("fits"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! The issue-21 speed target of `fade fit --pooled`: 15 packs × 30 capacity checks, every law
//! fitted (the default), ≤ 1 s.
//!
//! `cargo bench -p ea-fit --bench pooled`. A synthetic √n population (σ = 0.3 on the rate,
//! 0.005 Ah check noise, a check every 40 flights), made here so the bench needs no data file.

use criterion::{Criterion, criterion_group, criterion_main};
use ea_fit::pooled::{PoolPack, PooledOptions, fit_pooled};

/// A splitmix64 uniform and a Box–Muller normal: the population is the same on every run.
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

/// 15 packs of 3 Ah, `Q = Q0 (1 − α f √n)` with `α = 0.2/√1000` and `f = e^{0.3 z}`, 30
/// checks each at 0, 40, …, 1160 flights.
fn population() -> Vec<PoolPack> {
    let mut r = Rng(21);
    (0..15)
        .map(|j| {
            let f = (0.3 * r.normal()).exp();
            let q0 = 3.0 * (1.0 + 0.01 * r.normal());
            let flights: Vec<f64> = (0..30).map(|k| 40.0 * f64::from(k)).collect();
            let capacity_ah = flights
                .iter()
                .map(|&n| q0 * (1.0 - 0.2 / 1000f64.sqrt() * f * n.sqrt()) + 0.005 * r.normal())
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

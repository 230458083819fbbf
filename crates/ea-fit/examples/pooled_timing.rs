//! The time of a pooled fit of 15 packs × 30 checks (every law), against the single fit of one
//! 30-check pack in the same run: `cargo run --release -p ea-fit --example pooled_timing`.

use std::time::Instant;

use ea_fit::fade::{FadeFitOptions, fit_capacity};
use ea_fit::pooled::{PoolPack, PooledOptions, fit_pooled};

fn main() {
    // 15 packs of a √n law, factors spread over ±40 %, a deterministic ±2 mAh ripple
    let packs: Vec<PoolPack> = (0..15)
        .map(|j| {
            let f = 0.6 + 0.8 * j as f64 / 14.0;
            let flights: Vec<f64> = (0..30).map(|k| 20.0 * k as f64).collect();
            let capacity_ah = flights
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    3.0 * (1.0 - 0.006 * f * n.sqrt()) + 0.002 * (1.7 * (k + 3 * j) as f64).sin()
                })
                .collect();
            PoolPack {
                name: format!("p{j}"),
                flights,
                capacity_ah,
            }
        })
        .collect();
    let runs = 5;
    let t = Instant::now();
    for _ in 0..runs {
        fit_capacity(
            &packs[0].flights,
            &packs[0].capacity_ah,
            &FadeFitOptions::default(),
        )
        .unwrap();
    }
    let single = t.elapsed().as_secs_f64() / runs as f64;
    let t = Instant::now();
    for _ in 0..runs {
        fit_pooled(&packs, &PooledOptions::default()).unwrap();
    }
    let pooled = t.elapsed().as_secs_f64() / runs as f64;
    println!(
        "single fit of 30 checks {:.1} ms; pooled fit of 15 x 30 checks {:.1} ms ({:.1} x)",
        1e3 * single,
        1e3 * pooled,
        pooled / single
    );
}

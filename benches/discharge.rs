//! Traub discharge benchmarks (run: `cargo bench --bench discharge`).
//!
//! * `discharge fit pybamm`: read + fit of the PyBaMM Chen2020 constant-current file (3077 rows,
//!   4 currents): n by Brent on Eq. 3, rational attempt (LM), monotone fall-back, rate curves.
//! * `discharge march 10k steps`: 10,000-step constant-power marches, throughput in steps (target:
//!   under 100 ns a step) — Traub's rational preset, and the fitted PyBaMM cell plain (monotone
//!   F) and rate-aware (two monotone curves and a log-current interpolation per step).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ea_model::discharge::{MarchOptions, RateBehaviour, presets, simulate};
use ea_sweep::discharge::{FitOptions, fit_cell, read_cc_curves};

const CURVES: &str = include_str!("../tests/data/pybamm-chen2020/constant_current.csv");

fn fit(c: &mut Criterion) {
    c.bench_function("discharge fit pybamm", |b| {
        b.iter(|| {
            let data = read_cc_curves(black_box(CURVES.as_bytes()), "cc").unwrap();
            fit_cell(&data, &FitOptions::default()).unwrap()
        })
    });
}

fn march(c: &mut Criterion) {
    let pybamm = fit_cell(
        &read_cc_curves(CURVES.as_bytes(), "cc").unwrap(),
        &FitOptions::default(),
    )
    .unwrap()
    .validate()
    .unwrap();
    let electrify = presets::electrify_1300().validate().unwrap();
    // Steps per hour chosen so that each march runs ≈ 10,000 steps to its end.
    let cases = [
        (
            "electrify-1300 rational 34 W",
            &electrify,
            34.0,
            26_000,
            RateBehaviour::Auto,
        ),
        (
            "pybamm plain monotone 9 W",
            &pybamm,
            9.0,
            5_020,
            RateBehaviour::Plain,
        ),
        (
            "pybamm rate-aware 9 W",
            &pybamm,
            9.0,
            5_020,
            RateBehaviour::Auto,
        ),
    ];
    let mut g = c.benchmark_group("discharge march 10k steps");
    for (name, cell, p, n, rate) in cases {
        let o = MarchOptions {
            steps_per_hour: n,
            cutoff_voltage_v: Some(2.5),
            rate,
            ..MarchOptions::default()
        };
        let steps = simulate(cell, p, &o, None).unwrap().steps;
        g.throughput(Throughput::Elements(steps));
        g.bench_function(name, |b| {
            b.iter(|| simulate(black_box(cell), black_box(p), &o, None).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, fit, march);
criterion_main!(benches);

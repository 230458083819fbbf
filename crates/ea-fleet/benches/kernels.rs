//! Issue 22 item 3, "no dependence on one instruction": the 10,000-tail fleet of
//! `benches/fleet.rs` (2.19·10⁸ flight-steps) on one thread with each way the vector lanes read
//! their shared unit table (`ea_model::lifetime::packs::LaneKernel`: an AVX2 gather per four
//! lanes, AVX2 arithmetic with scalar loads, the portable loop), beside the same fleet with one
//! `Life` per tail and the default engine (jumps), all in one criterion run; every kernel gives the same packs bit for bit
//! (checked here before timing).
//!
//! `cargo bench -p ea-fleet --bench kernels`; the numpy loop of the same rules
//! (`python crates/ea-fleet/benches/numpy_baseline.py`) run right after gives the ratio to numpy
//! on the same machine.

use criterion::{Criterion, criterion_group, criterion_main};
use ea_fleet::{Engine, FleetSpec, simulate, simulate_with_lives};
use ea_model::lifetime::packs::LaneKernel;

fn kernels(c: &mut Criterion) {
    // Every flight flown (`--exact`), so that the kernels' reads are what is timed; the
    // default engine (jumps) beside them.
    let mut spec = FleetSpec::from_toml(include_str!("big_fleet.toml"), "big.toml").expect("valid");
    let jumping = spec.clone();
    spec.engine = Engine::Exact;
    let want = simulate(&spec).expect("runs");
    let with = |kernel| {
        let mut s = spec.clone();
        s.lane_kernel = kernel;
        s
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    let mut g = c.benchmark_group("fleet kernels (10k tails, one thread)");
    g.sample_size(10);
    for (name, kernel) in [
        ("gather", LaneKernel::Gather),
        ("loads", LaneKernel::Loads),
        ("portable", LaneKernel::Portable),
    ] {
        let s = with(kernel);
        let got = simulate(&s).expect("runs");
        assert_eq!(got.packs, want.packs, "{name}: the same packs");
        assert_eq!(got.summary, want.summary, "{name}: the same summary");
        g.bench_function(name, |b| {
            b.iter(|| one.install(|| simulate(&s).expect("runs")))
        });
    }
    g.bench_function("default: jumps, Auto kernel", |b| {
        b.iter(|| one.install(|| simulate(&jumping).expect("runs")))
    });
    g.bench_function("Life per tail", |b| {
        b.iter(|| one.install(|| simulate_with_lives(&spec).expect("runs")))
    });
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);

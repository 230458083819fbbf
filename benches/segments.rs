//! Segments-mission benchmark (run: `cargo bench --bench segments`).
//!
//! `vah01 life`: the whole life of the committed VTC6 scenario (`examples/evtol-vtc6/`), 1141
//! flights of take-off 75 s / cruise 800 s / landing 105 s at 1 s steps (≈ 1.12 M march steps)
//! to the 2.5 V landing cutoff, with resistance growth: every flight is marched (see
//! `ea_model::mission::segments`, "Cost"). Throughput is in flights. Measured: 44 ms per life
//! (≈ 39 ns per march step) on the project's 2-core machine; the target was 10 ms.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ea_model::lifetime::{LifetimeOptions, simulate_with};
use ea_model::with_law;

fn bench_vah01(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/evtol-vtc6/scenario.toml");
    let spec = ea_sweep::config::load_file(&path).unwrap();
    let s = spec.validate().unwrap();
    let m = spec
        .mission
        .as_ref()
        .unwrap()
        .build_without_speed(&s)
        .unwrap();
    let f = &s.fades[0];
    let opts = LifetimeOptions::default();
    let run = || {
        with_law!(&f.fade, |law| simulate_with(
            &s.battery,
            law,
            f.resistance,
            black_box(&m),
            &opts,
            None
        ))
    };
    let flights = run().cycles;
    let mut g = c.benchmark_group("vah01 life");
    g.throughput(Throughput::Elements(flights));
    g.sample_size(20);
    g.bench_function("1 s steps, resistance growth", |b| {
        b.iter(|| black_box(run()))
    });
    g.finish();
}

criterion_group!(benches, bench_vah01);
criterion_main!(benches);

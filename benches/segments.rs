//! Segments-mission benchmark (run: `cargo bench --bench segments`).
//!
//! `vah01 life`: the whole life of the committed VTC6 scenario (`examples/evtol-vtc6/`), 1141
//! flights of take-off 75 s / cruise 800 s / landing 105 s at 1 s steps to the 2.5 V landing
//! cutoff, with resistance growth. `quadrature` is the default (each flight that flies is the
//! integral of the 1 s march, see `ea_model::mission::quadrature`); `1 s step march` flies every
//! flight step by step (≈ 1.12 M march steps), the baseline, in the same process. Throughput is
//! in flights. Figures in the README ("Performance"); the target was 10 ms per life.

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
    let ea_model::mission::AnyMission::Segments(quad) = m else {
        panic!("a segments mission")
    };
    assert!(quad.uses_quadrature());
    let step = quad.clone().with_step_march();
    let f = &s.fades[0];
    let opts = LifetimeOptions::default();
    let run = |m: &ea_model::mission::Segments| {
        with_law!(&f.fade, |law| simulate_with(
            &s.battery,
            law,
            f.resistance,
            black_box(m),
            &opts,
            None
        ))
    };
    let flights = run(&quad).cycles;
    assert_eq!(flights, run(&step).cycles);
    let mut g = c.benchmark_group("vah01 life");
    g.throughput(Throughput::Elements(flights));
    g.sample_size(20);
    g.bench_function("quadrature, resistance growth", |b| {
        b.iter(|| black_box(run(&quad)))
    });
    g.bench_function("1 s step march, resistance growth", |b| {
        b.iter(|| black_box(run(&step)))
    });
    g.finish();
}

criterion_group!(benches, bench_vah01);
criterion_main!(benches);

//! Lifetime-engine benchmarks (run: `cargo bench --bench lifetime`).
//!
//! * `sqrt-exp lifetime @100 km/h`: one full-discharge lifetime, throughput in cycle steps, next to
//!   a straightforward baseline loop (direct Eq. 18 with `exp` and `sqrt` every cycle, division
//!   for Q/I) run in the same process, so the figure to read is the ratio.
//! * `paper sweep`: 50..150 km/h step 1 × 3 scenarios = 303 lifetimes (≈ 2.2 M cycle steps),
//!   on one thread and on the whole pool; and `Study` (what `eaplan.sweep()` and `eaplan sweep`
//!   ask: request resolved, question checked, the sweep, its rows as a typed table, the
//!   answer's inputs), the baseline of the Python call's overhead (`py/bench/bench_call.py`).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ea_model::lifetime::{LifetimeOptions, simulate};
use ea_model::mission::FullDischarge;
use ea_model::params::ScenarioSpec;
use ea_model::units::kmh_to_ms;
use ea_model::with_law;
use ea_sweep::montecarlo::Silent;
use ea_sweep::request::Request;
use ea_sweep::study::{Axis, Question, Speeds, Study};
use ea_sweep::sweep::{speed_grid, sweep};

/// The loop a first implementation would write: recompute everything every cycle.
fn baseline_sqrt_exp(q0: f64, i: f64, v: f64, c_rate: f64, eol: f64) -> (u64, f64, f64) {
    let (a3, a4, beta) = (2.0e-3, 3.1e-5, 1000.0);
    let (mut q, mut n, mut e, mut r) = (q0, 0u64, 0.0, 0.0);
    while q >= eol * q0 {
        n += 1;
        e += q / i;
        r += v * q / i;
        let nf = n as f64;
        q -= q0 * c_rate * (a3 / (2.0 * nf.sqrt()) + a4 / beta * (nf / beta).exp());
    }
    (n, e, r)
}

fn bench_lifetime(c: &mut Criterion) {
    let s = ScenarioSpec::default().validate().unwrap();
    let f = s.fades.iter().find(|f| f.name == "sqrt-exp").unwrap();
    let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(100.0)).unwrap();
    let opts = LifetimeOptions::default();
    let cycles = with_law!(&f.fade, |law| simulate(&s.battery, law, &m, &opts, None)).cycles;
    let mut g = c.benchmark_group("sqrt-exp lifetime @100 km/h");
    g.throughput(Throughput::Elements(cycles));
    g.bench_function("ea-model engine", |b| {
        b.iter(|| {
            with_law!(&f.fade, |law| simulate(
                black_box(&s.battery),
                law,
                black_box(&m),
                &opts,
                None
            ))
        })
    });
    g.bench_function("baseline loop", |b| {
        b.iter(|| {
            baseline_sqrt_exp(
                black_box(s.battery.capacity_c()),
                black_box(m.current_a()),
                m.speed_ms(),
                m.c_rate(),
                s.battery.eol_soh(),
            )
        })
    });
    g.finish();
}

fn bench_sweep(c: &mut Criterion) {
    let spec = ScenarioSpec::default();
    let speeds = speed_grid(50.0, 150.0, 1.0).unwrap();
    let opts = LifetimeOptions::default();
    let steps: u64 = sweep(&spec, &speeds, &[], &opts)
        .unwrap()
        .iter()
        .map(|r| r.cycles)
        .sum();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("paper sweep 303 lifetimes");
    g.throughput(Throughput::Elements(steps));
    // The timing loop runs inside the one-thread pool: `install` per iteration would time the
    // hand-over to the pool's thread (tens of µs when the machine is busy), not the study.
    g.bench_function("sequential", |b| {
        one.install(|| b.iter(|| sweep(black_box(&spec), &speeds, &[], &opts).unwrap()))
    });
    g.bench_function("parallel", |b| {
        b.iter(|| sweep(black_box(&spec), &speeds, &[], &opts).unwrap())
    });
    // The whole study of `eaplan.sweep()` (and of `eaplan.sweep(speed_kmh=100)`, 3 lives), as
    // the wheel asks it.
    let study = |speeds: Speeds| {
        let question = Question::Sweep {
            axis: Axis::Speed(speeds),
            capacities_ah: Vec::new(),
        };
        let resolved = Request::default().resolve().unwrap();
        Study::new(resolved, question, None)
            .unwrap()
            .run(&Silent)
            .unwrap()
    };
    assert!(!study(Speeds::Default).sections.is_empty());
    let at_100 = Speeds::Grid((100.0, 100.0, 1.0));
    g.bench_function("Study, sequential", |b| {
        one.install(|| b.iter(|| study(Speeds::Default)))
    });
    g.bench_function("Study, parallel", |b| b.iter(|| study(Speeds::Default)));
    g.bench_function("Study at 100 km/h (3 lives), parallel", |b| {
        b.iter(|| study(at_100.clone()))
    });
    g.finish();
}

criterion_group!(benches, bench_lifetime, bench_sweep);
criterion_main!(benches);

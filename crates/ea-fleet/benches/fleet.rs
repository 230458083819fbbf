//! The issue-10 scale target: 10,000 tails × 10 years × 6 flights a day (2.19·10⁸ flights) with
//! pack-to-pack variation, calendar fade and a spares pool, simulated whole.
//!
//! `cargo bench -p ea-fleet --bench fleet`; ns per flight-step = time / flight-steps (printed).
//! The whole simulation on the default pool and on one thread (per core), and the baseline in
//! the same process: the same fleet with every pack flown as one `Life` per tail; and the same
//! fleet with jumps (`FleetSpec::jumps`) on one thread.

use criterion::{Criterion, criterion_group, criterion_main};
use ea_fleet::{Engine, FleetSpec, simulate, simulate_with_lives};

/// The benchmark fleet: two groups of 5,000 tails on two routes, 6 flights a day every day.
pub const BIG: &str = include_str!("big_fleet.toml");

fn bench(c: &mut Criterion) {
    let mut spec = FleetSpec::from_toml(BIG, "big.toml").expect("valid fleet");
    spec.engine = Engine::Exact;
    let r = simulate(&spec).expect("runs");
    let steps = r.summary.flights + r.summary.flights_lost;
    eprintln!(
        "fleet: {} flights, {} lost, {} replacements, {} packs; {steps} flight-steps per run",
        r.summary.flights,
        r.summary.flights_lost,
        r.summary.replacements,
        r.packs.len()
    );
    let mut jumping = spec.clone();
    jumping.engine = Engine::Jumps;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    let mut g = c.benchmark_group("fleet");
    g.sample_size(10);
    g.bench_function("10k_tails_10y_6_per_day", |b| {
        b.iter(|| simulate(&spec).expect("runs"))
    });
    g.bench_function("10k_tails_10y_6_per_day one thread", |b| {
        b.iter(|| one.install(|| simulate(&spec).expect("runs")))
    });
    g.bench_function("10k_tails_10y_6_per_day one thread, jumps", |b| {
        b.iter(|| one.install(|| simulate(&jumping).expect("runs")))
    });
    g.bench_function("10k_tails_10y_6_per_day one thread, Life per tail", |b| {
        b.iter(|| one.install(|| simulate_with_lives(&spec).expect("runs")))
    });
    g.finish();
}

/// The issue-22 segment-route fleet: the air-taxi example scaled to 500 tails × 10 years
/// (hover + cruise + hover routes at nominal voltage, spares, pack variation).
pub const AIR_TAXI_500: &str = include_str!("air_taxi_500.toml");

/// The 500-tail segment fleet flown in the vector lanes as nominal legs (what `simulate` does;
/// exact, and with jumps) against the same fleet with one `Life` per tail (the store segment
/// routes flew in before, bit for bit the same packs as the exact lanes), in one run; a
/// Monte Carlo of 2 draws (3 simulations, exact); and the spares search of the 40-tail
/// example over 4 draws.
///
/// `cargo bench -p ea-fleet --bench fleet -- air_taxi --warm-up-time 1 --measurement-time 4`
fn segments(c: &mut Criterion) {
    let mut spec = FleetSpec::from_toml(AIR_TAXI_500, "air_taxi_500.toml").expect("valid fleet");
    spec.engine = Engine::Exact;
    let r = simulate(&spec).expect("runs");
    eprintln!(
        "air taxi: {} flights, {} lost, {} replacements",
        r.summary.flights, r.summary.flights_lost, r.summary.replacements
    );
    let mut jumping = spec.clone();
    jumping.engine = Engine::Jumps;
    // issue 20: the same fleet with a 2C charge on every route and a charge term on every
    // battery (k = 0.5, c_ref = 1C: every flight's stress × √2: the per-flight work is the
    // same as without, but its packs wear out sooner, so it retires and buys more)
    let mut charged = jumping.clone();
    for r in &mut charged.route {
        r.charge = Some(ea_model::charge::ChargeSpec::cc_cv(2.0, 4.2));
    }
    for f in &mut charged.fade {
        f.charge = Some(ea_model::charge::ChargeStressSpec {
            k: 0.5,
            c_ref: 1.0,
            c_rate: None,
        });
    }
    let worn = simulate(&charged).expect("runs");
    assert!(worn.summary.packs_bought > r.summary.packs_bought);
    // the same charge with k = 0: the same packs as the plain fleet, so what differs is the
    // charge phase's own cost (its validation: turnaround, end-of-life state)
    let mut unworn = charged.clone();
    for f in &mut unworn.fade {
        f.charge.as_mut().expect("set above").k = 0.0;
    }
    let same = simulate(&unworn).expect("runs");
    assert_eq!(
        same.summary.packs_bought,
        simulate(&jumping).expect("runs").summary.packs_bought
    );
    let draws = ea_sweep::montecarlo::Draws::new(2, 1);
    let mut g = c.benchmark_group("air_taxi_500_tails_10y");
    g.sample_size(10);
    g.bench_function("simulate, vector lanes", |b| {
        b.iter(|| simulate(&spec).expect("runs"))
    });
    g.bench_function("simulate, vector lanes, jumps", |b| {
        b.iter(|| simulate(&jumping).expect("runs"))
    });
    g.bench_function("simulate, vector lanes, jumps, 2C charge, k = 0", |b| {
        b.iter(|| simulate(&unworn).expect("runs"))
    });
    g.bench_function(
        "simulate, vector lanes, jumps, 2C charge with charge wear",
        |b| b.iter(|| simulate(&charged).expect("runs")),
    );
    g.bench_function("simulate, Life per tail", |b| {
        b.iter(|| simulate_with_lives(&spec).expect("runs"))
    });
    g.bench_function("2 draws, vector lanes", |b| {
        b.iter(|| {
            ea_fleet::montecarlo::simulate_draws(&spec, &draws, &ea_sweep::montecarlo::Silent)
                .expect("runs")
        })
    });
    // `fleet optimize --spares-for 0.99` on the 40-tail example: one run per draw with an
    // unlimited pool decides every spares count (`montecarlo::spares_for`)
    let air40 = FleetSpec::from_toml(
        include_str!("../../../examples/fleet-air-taxi/fleet.toml"),
        "fleet.toml",
    )
    .expect("valid fleet");
    let four = ea_sweep::montecarlo::Draws::new(4, 0);
    g.bench_function(
        "40 tails, 6 y: spares for P(no flight lost) 0.99, 4 draws",
        |b| {
            b.iter(|| {
                ea_fleet::montecarlo::spares_for(&air40, 0.99, &four, &ea_sweep::montecarlo::Silent)
                    .expect("runs")
            })
        },
    );
    g.finish();
}

criterion_group!(benches, bench, segments);
criterion_main!(benches);

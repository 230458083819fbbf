//! UAM fixed-leg benchmarks (run: `cargo bench --bench uam`).
//!
//! * `pack fixed-leg lives 31 speeds × 3`: fixed legs of a voltage-aware pack, each flight a
//!   look-up in the fresh pack's power profile;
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

/// A closure that flies the lives of every fade law of scenario `$s` on `$legs` with the batch
/// engine `$simulate` and counts their cycles.
macro_rules! cycles {
    ($simulate:ident, $s:expr, $legs:expr, $opts:expr) => {
        || {
            let mut n = 0u64;
            for f in &$s.fades {
                n += with_law!(&f.fade, |law| $simulate(
                    black_box(&$s.battery),
                    law,
                    $legs,
                    $opts
                ))
                .iter()
                .map(|l| l.cycles)
                .sum::<u64>();
            }
            n
        }
    };
}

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
        b.iter(cycles!(simulate_nominal_legs, s, &nominal, &opts))
    });
    g.bench_function("four interleaved Life::step lanes", |b| {
        b.iter(cycles!(simulate_many, s, &nominal, &opts))
    });
    g.finish();

    // Issue 20: the same lives charged at 2C before every flight, with a charge term on every
    // law (k = 0.5, c_ref = 1C: the law's α × √2, applied once at validation), so the lives are
    // shorter; the throughput is per flight flown, the comparable figure (no per-flight cost).
    let mut spec = ScenarioSpec::default();
    for f in &mut spec.fade {
        f.charge = Some(ea_model::charge::ChargeStressSpec {
            k: 0.5,
            c_ref: 1.0,
            c_rate: None,
        });
    }
    let charged = MissionSpec::FixedLeg(ea_model::mission::FixedLegSpec {
        charge: Some(ea_model::charge::ChargeSpec::cc_cv(2.0, 4.2)),
        ..m
    });
    spec.mission = Some(charged.clone());
    let sc = spec.validate().unwrap();
    let charged_legs: Vec<NominalLeg> = ea_sweep::study::missions(&sc, &charged, &speeds)
        .unwrap()
        .iter()
        .map(|m| match m {
            AnyMission::NominalLeg(l) => *l,
            _ => unreachable!("the default scenario flies nominal legs"),
        })
        .collect();
    let charged_flights = cycles!(simulate_nominal_legs, sc, &charged_legs, &opts)();
    assert!(charged_flights < flights);
    let mut g = c.benchmark_group("fixed-leg lives 151 speeds × 3, 2C charge, k = 0.5");
    g.throughput(Throughput::Elements(charged_flights));
    g.bench_function("vector lanes sharing a cursor", |b| {
        b.iter(cycles!(simulate_nominal_legs, sc, &charged_legs, &opts))
    });
    g.finish();
}

/// Fixed legs of a voltage-aware pack: every flight looks its depth up in the fresh pack's
/// constant-power profile (`PowerProfile::fraction_at`). A small UAV-like pack (Traub's cell,
/// 3s40p) under the E-Fan polar scaled to 2 kg and 0.5 m², 2 km legs at 40..190 km/h step 5,
/// the three Table 3 laws (93 lives of at most 20 000 flights), interleaved four at a time on
/// one thread.
fn bench_pack_legs(c: &mut Criterion) {
    let mut spec = ScenarioSpec::default();
    spec.aircraft.mass_kg = 2.0;
    spec.aircraft.wing_area_m2 = 0.5;
    spec.pack = Some(ea_model::pack::PackSpec {
        steps_per_hour: 360,
        ..ea_model::pack::PackSpec::with_cell(3, 40, ea_model::discharge::presets::electrify_1300())
    });
    let s = spec.validate().unwrap();
    let legs: Vec<AnyMission> = (0..31)
        .map(|k| {
            MissionSpec::fixed_leg(2.0)
                .build(&s, ea_model::units::kmh_to_ms(40.0 + 5.0 * f64::from(k)))
                .unwrap()
        })
        .collect();
    assert!(legs.iter().all(|m| matches!(m, AnyMission::PackLeg(_))));
    // The cap bounds the work (these lives are long); a capped flight costs what any other does.
    let opts = LifetimeOptions::with_max_cycles(20_000).unwrap();
    let fly = cycles!(simulate_many, s, &legs, &opts);
    let mut g = c.benchmark_group("pack fixed-leg lives 31 speeds × 3");
    g.throughput(Throughput::Elements(fly()));
    g.sample_size(20);
    g.bench_function("four interleaved Life::step lanes", |b| b.iter(fly));
    g.finish();
}

criterion_group!(benches, bench_uam, bench_pack_legs);
criterion_main!(benches);

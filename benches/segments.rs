//! Segments-mission benchmark (run: `cargo bench --bench segments`).
//!
//! `vah01 life`: the whole life of the committed VTC6 scenario (`examples/evtol-vtc6/`), its
//! flights of take-off 75 s / cruise 800 s / landing 105 s at 1 s steps to the 2.5 V landing
//! cutoff, with resistance growth and the VAH01 charge phase (`[mission.charge]`: 1C to 4.2 V,
//! CV to C/30, and the fade law's charge term); `no charge phase` is the same life with
//! `[mission.charge]` removed (every flight starts full), in the same run (issue 20: the
//! charge phase's cost, target ≤ 2 ms a life). `table` is the default (issue 22: each flight
//! the table can guarantee is interpolated from the mission's table of flights, see
//! `ea_model::mission::segment_table`; `table` reuses the table the first iteration built, `table
//! built in the life` starts every life from an empty one); `quadrature` is the exact path (each
//! flight that flies is the integral of the 1 s march, see `ea_model::mission::quadrature`,
//! `Segments::with_exact_flights`); `1 s step march` flies every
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
    // The exact path (issue 22, item 2): every flight by quadrature, no table of flights.
    let exact = (*quad).clone().with_exact_flights();
    assert!(quad.uses_table() && !exact.uses_table());
    assert!(run(&exact).cycles.abs_diff(flights) <= 1);
    // A mission whose table is still empty: what a life costs that builds it.
    let fresh = || (*quad).clone().with_exact_flights().with_table();
    // the same life without its charge phase (issue 20): `[mission.charge]` removed, so every
    // flight starts full and the fade law's charge term is not applied
    let mut bare_spec = spec.mission.clone().unwrap();
    if let ea_model::mission::MissionSpec::Segments(seg) = &mut bare_spec {
        seg.charge = None;
    }
    let ea_model::mission::AnyMission::Segments(bare) = bare_spec.build_without_speed(&s).unwrap()
    else {
        panic!("a segments mission")
    };
    assert!(bare.charge().is_none() && quad.charge().is_some());
    let bare_exact = (*bare).clone().with_exact_flights();
    let mut g = c.benchmark_group("vah01 life");
    g.throughput(Throughput::Elements(flights));
    g.sample_size(20);
    g.bench_function("table, resistance growth", |b| {
        b.iter(|| black_box(run(&quad)))
    });
    g.bench_function("table built in the life, resistance growth", |b| {
        b.iter_batched(
            fresh,
            |m| black_box(run(&m)),
            criterion::BatchSize::SmallInput,
        )
    });
    g.bench_function("quadrature, resistance growth", |b| {
        b.iter(|| black_box(run(&exact)))
    });
    g.bench_function("table, resistance growth, no charge phase", |b| {
        b.iter(|| black_box(run(&bare)))
    });
    g.bench_function("quadrature, resistance growth, no charge phase", |b| {
        b.iter(|| black_box(run(&bare_exact)))
    });
    g.bench_function("1 s step march, resistance growth", |b| {
        b.iter(|| black_box(run(&step)))
    });
    g.finish();
}

/// What an envelope check costs: flying the lives again (`envelope_check`, the path every
/// command took before) against reading the lives the study flew (`study_warnings`, the path
/// they take now), on the VAH01 life (an envelope added to its block) and on the default
/// fixed-leg sweep (151 speeds × 3 laws, an envelope on one block). The difference is what
/// each command saves per run.
fn bench_envelope(c: &mut Criterion) {
    use ea_model::mission::{FixedLegSpec, MissionSpec};
    use ea_model::params::Envelope;
    use ea_sweep::study::{envelope_check, lives, missions, study_warnings};
    let env = Envelope {
        flights: Some([0.0, 829.0]),
        c_rate: Some([0.5, 2.0]),
        dod: Some([0.3, 0.7]),
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/evtol-vtc6/scenario.toml");
    let mut spec = ea_sweep::config::load_file(&path).unwrap();
    spec.fade[0].envelope = Some(env);
    let s = spec.validate().unwrap();
    let mission = spec.mission.clone().unwrap();
    let opts = LifetimeOptions::default();
    let m = vec![mission.build_without_speed(&s).unwrap()];
    let l = lives(&s, &m, &opts);
    let mut g = c.benchmark_group("envelope check, vah01 life");
    g.sample_size(10);
    g.bench_function("fly again (envelope_check)", |b| {
        b.iter(|| black_box(envelope_check(&s, &mission, None, &opts).unwrap()))
    });
    g.bench_function("the study's lives (study_warnings)", |b| {
        b.iter(|| black_box(study_warnings(&s, &mission, None, &m, &l)))
    });
    g.finish();

    let mut spec = ea_model::params::ScenarioSpec::default();
    spec.fade[1].envelope = Some(env);
    let s = spec.validate().unwrap();
    let leg = MissionSpec::FixedLeg(FixedLegSpec {
        leg_km: 50.0,
        ..FixedLegSpec::default()
    });
    let speeds: Vec<f64> = (50..=200).map(f64::from).collect();
    let m = missions(&s, &leg, &speeds).unwrap();
    let l = lives(&s, &m, &opts);
    let mut g = c.benchmark_group("envelope check, 50 km leg sweep");
    g.sample_size(20);
    g.bench_function("fly again (envelope_check)", |b| {
        b.iter(|| black_box(envelope_check(&s, &leg, Some(&speeds), &opts).unwrap()))
    });
    g.bench_function("the study's lives (study_warnings)", |b| {
        b.iter(|| black_box(study_warnings(&s, &leg, Some(&speeds), &m, &l)))
    });
    g.finish();
}

criterion_group!(benches, bench_vah01, bench_envelope);
criterion_main!(benches);

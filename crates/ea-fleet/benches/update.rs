//! The issue-21 speed target of `fleet update`: a 1,000-tail fleet with 10 capacity checks per
//! tail's first pack, ≤ 2 s.
//!
//! `cargo bench -p ea-fleet --bench update`. The fleet and checks of
//! `scripts/fleet-update-fixture.py` (the air-taxi example with 600 city and 400 regional
//! tails, all in service from day 1; a check every 30 flights up to 300, SOH of the √n law
//! with a per-tail factor `e^{0.15 z}` and ±0.005 of noise), made here with this file's own
//! draws (`ea_model::uncertainty::DrawRng`; the same construction, not the script's draws).

use criterion::{Criterion, criterion_group, criterion_main};
use ea_fleet::FleetSpec;
use ea_fleet::update::{UpdateOptions, update};
use ea_io::fleet_checks::{FleetCheck, FleetChecks, Measured};

const AIR_TAXI: &str = include_str!("../../../examples/fleet-air-taxi/fleet.toml");

fn fixture() -> (FleetSpec, FleetChecks) {
    let text = AIR_TAXI
        .replace("tails = 24", "tails = 600")
        .replace("tails = 16", "tails = 400")
        .replace("in_service_from_year = 2", "");
    let spec = FleetSpec::from_toml(&text, "fu1000.toml").expect("valid fleet");
    // the project's counter-based draws: the same numbers on every run
    let mut r = ea_model::uncertainty::DrawRng::for_draw(21, 0);
    let mut checks = Vec::new();
    for (group, tails) in [("city", 600), ("regional", 400)] {
        for t in 1..=tails {
            let f = (0.15 * r.standard_normal()).exp();
            for k in 1..=10 {
                let n = 30.0 * f64::from(k);
                let soh = 1.0 - f * 0.178 * (n / 4688.0).sqrt() - 0.001 * (n / 10.0).sqrt();
                checks.push(FleetCheck {
                    tail: format!("{group}-{t}"),
                    pack: 1,
                    flights: Some(n),
                    date: None,
                    measured: Measured::Soh(soh + 0.01 * (r.uniform() - 0.5)),
                    dcir_mohm: None,
                    line: checks.len() as u64 + 2,
                });
            }
        }
    }
    let checks = FleetChecks {
        source: "checks.csv".into(),
        checks,
    };
    (spec, checks)
}

fn bench(c: &mut Criterion) {
    let (spec, checks) = fixture();
    let o = UpdateOptions::default();
    let u = update(&spec, &checks, &o).expect("updates");
    eprintln!(
        "update: {} tails, {} checks, {} rotation(s): {}",
        u.tails.len(),
        u.checks,
        u.rotations.len(),
        u.rotations_note
    );
    let mut g = c.benchmark_group("update");
    g.sample_size(10);
    g.bench_function("1000_tails_10_checks_each", |b| {
        b.iter(|| update(&spec, &checks, &o).expect("updates"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

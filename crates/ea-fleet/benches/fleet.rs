//! The issue-10 scale target: 10,000 tails × 10 years × 6 flights a day (2.19·10⁸ flights) with
//! pack-to-pack variation, calendar fade and a spares pool, simulated whole.
//!
//! `cargo bench -p ea-fleet --bench fleet`; ns per flight-step = time / flights.

use criterion::{Criterion, criterion_group, criterion_main};
use ea_fleet::{FleetSpec, simulate};

/// The benchmark fleet: two groups of 5,000 tails on two routes, 6 flights a day every day.
pub const BIG: &str = r#"
[[fade]]
name = "sqrt"
law = "sqrt"
alpha = 2.41e-3
calendar_per_sqrt_day = 0.001

[[fade]]
name = "sqrt-exp"
law = "sqrt-exp"
alpha = 2.0e-3
alpha_exp = 3.1e-5
beta = 1000.0
calendar_per_sqrt_day = 0.001

[fleet]
years = 10
seed = 1

[[route]]
name = "hop"
leg_km = 30.0
speed_kmh = 120.0

[[route]]
name = "city"
leg_km = 50.0
speed_kmh = 130.0

[[group]]
name = "a"
tails = 5000
battery = "sqrt"
flights = [ { route = "hop", per_day = 4 }, { route = "city", per_day = 2 } ]
alpha_spread = 0.1

[[group]]
name = "b"
tails = 5000
battery = "sqrt-exp"
flights = [ { route = "city", per_day = 6 } ]
alpha_spread = 0.1

[spares]
initial = 50
lead_time_days = 30

[cost]
pack_usd_per_kwh = 400.0
energy_usd_per_kwh = 0.15
swap_usd = 500.0
hourly_usd = 300.0
"#;

fn bench(c: &mut Criterion) {
    let spec = FleetSpec::from_toml(BIG, "big.toml").expect("valid fleet");
    let r = simulate(&spec).expect("runs");
    let steps = r.summary.flights + r.summary.flights_lost;
    eprintln!(
        "fleet: {} flights, {} lost, {} replacements, {} packs",
        r.summary.flights,
        r.summary.flights_lost,
        r.summary.replacements,
        r.packs.len()
    );
    let mut g = c.benchmark_group("fleet");
    g.sample_size(10);
    g.bench_function("10k_tails_10y_6_per_day", |b| {
        b.iter(|| simulate(&spec).expect("runs"))
    });
    g.finish();
    eprintln!("flight-steps per run: {steps}");
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Runs the benchmark fleet once (for `perf stat` / `time`): `cargo run --release -p ea-fleet
//! --example fleet_big`.

use ea_fleet::{FleetSpec, simulate};

/// The fleet of the criterion bench (`benches/fleet.rs`), one file for both.
const BIG: &str = include_str!("../benches/big_fleet.toml");

fn main() {
    let spec = FleetSpec::from_toml(BIG, "big.toml").expect("valid fleet");
    let r = simulate(&spec).expect("runs");
    println!(
        "{} flights, {} lost, {} replacements, cost {:.4} USD/km, {:.4} USD per flight",
        r.summary.flights,
        r.summary.flights_lost,
        r.summary.replacements,
        r.summary.cost_per_km_usd.unwrap_or(f64::NAN),
        r.summary.cost_per_flight_usd
    );
}

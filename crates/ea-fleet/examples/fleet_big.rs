//! Runs the benchmark fleet once (for `perf stat` / `time`): `cargo run --release -p ea-fleet
//! --example fleet_big`.

use ea_fleet::{FleetSpec, simulate};

const BIG: &str = r#"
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

fn main() {
    let spec = FleetSpec::from_toml(BIG, "big.toml").expect("valid fleet");
    let r = simulate(&spec).expect("runs");
    println!(
        "{} flights, {} lost, {} replacements, cost {:.4} USD/km",
        r.summary.flights,
        r.summary.flights_lost,
        r.summary.replacements,
        r.summary.cost_per_km_usd
    );
}

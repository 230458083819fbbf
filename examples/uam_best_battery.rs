//! Which battery gives the most flights of a fixed leg, and at which cruise speed, from Rust.
//!
//! Run: `cargo run --release --example uam_best_battery -- 50` (the leg in km).

use ea_model::mission::{FixedLegSpec, MissionSpec};
use ea_sweep::request::{Request, defaults::Study};
use ea_sweep::uam::optimize_uam;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let leg_km: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(50.0);
    let leg = FixedLegSpec {
        leg_km,
        ..FixedLegSpec::default()
    };
    let req = Request {
        mission: MissionSpec::FixedLeg(leg),
        ..Request::default()
    }
    .resolve()?;
    let speeds = req.speeds(Study::Optimize, None)?;
    let r = optimize_uam(&req.scenario, &leg, &speeds, &req.options)?;
    println!(
        "{} km leg: {} at {} km/h, {} flights ({} crossovers along {} speeds)",
        leg_km,
        r.best.scenario,
        r.best.speed_kmh,
        r.best.flights,
        r.crossovers.len(),
        speeds.len()
    );
    Ok(())
}

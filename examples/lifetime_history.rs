//! One pack's life on the paper's full-discharge mission, cycle by cycle (Figs. 3 and 5).
//!
//! Run: `cargo run --release --example lifetime_history`.

use ea_model::lifetime::{LifetimeOptions, simulate};
use ea_model::mission::MissionSpec;
use ea_model::params::ScenarioSpec;
use ea_model::units::kmh_to_ms;
use ea_model::with_law;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let s = ScenarioSpec::default().validate()?;
    let mission = MissionSpec::full_discharge().build(&s, kmh_to_ms(100.0))?;
    for f in &s.fades {
        let mut h = Vec::new();
        let life = with_law!(&f.fade, |law| simulate(
            &s.battery,
            law,
            &mission,
            &LifetimeOptions::default(),
            Some(&mut h)
        ));
        let every = (h.len() / 4).max(1);
        print!(
            "{:9} {} cycles, {:.0} h:",
            f.name,
            life.cycles,
            life.total_duration_s / 3600.0
        );
        for r in h.iter().step_by(every) {
            print!("  n={} SOH={:.3}", r.cycle, r.soh);
        }
        println!();
    }
    Ok(())
}

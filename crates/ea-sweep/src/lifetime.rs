//! Per-cycle lifetime histories (Paek, Kim & Raj, Figs. 3 and 5).

use ea_model::lifetime::{CycleRecord, LifetimeOptions, simulate};
use ea_model::params::ScenarioSpec;
use ea_model::units::COULOMB_PER_AH;
use ea_model::with_law;
use rayon::prelude::*;
use serde::Serialize;

use crate::Error;
use crate::sweep::{SweepRow, full_discharge_mission, row};

/// One cycle of a full-discharge lifetime: the row of `eaplan lifetime`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleRow {
    /// Fade scenario name.
    pub scenario: String,
    /// Cycle number, from 1.
    pub cycle: u64,
    /// Capacity at the start of the cycle, Ah.
    pub capacity_ah: f64,
    /// State of health at the start of the cycle.
    pub soh: f64,
    /// Endurance of this cycle, h.
    pub endurance_h: f64,
    /// Range of this cycle, km.
    pub range_km: f64,
    /// Cumulative endurance, h.
    pub cum_endurance_h: f64,
    /// Cumulative range, km.
    pub cum_range_km: f64,
}

impl CycleRow {
    fn new(scenario: &str, c: &CycleRecord) -> Self {
        Self {
            scenario: scenario.to_string(),
            cycle: c.cycle,
            capacity_ah: c.capacity_c / COULOMB_PER_AH,
            soh: c.soh,
            endurance_h: c.flight.duration_s / 3600.0,
            range_km: c.flight.distance_m / 1000.0,
            cum_endurance_h: c.cum_duration_s / 3600.0,
            cum_range_km: c.cum_distance_m / 1000.0,
        }
    }
}

/// A lifetime of each fade scenario of `spec` at `speed_kmh`: its summary and its history.
///
/// # Errors
/// A speed that is not finite and positive, or an unphysical spec.
pub fn full_discharge_histories(
    spec: &ScenarioSpec,
    speed_kmh: f64,
    options: &LifetimeOptions,
) -> Result<Vec<(SweepRow, Vec<CycleRow>)>, Error> {
    let scenario = spec.validate()?;
    let mission = full_discharge_mission(&scenario, speed_kmh)?;
    Ok(scenario
        .fades
        .par_iter()
        .map(|f| {
            let mut h = Vec::new();
            let s = with_law!(&f.fade, |law| simulate(
                &scenario.battery,
                law,
                &mission,
                options,
                Some(&mut h)
            ));
            let rows = h.iter().map(|c| CycleRow::new(&f.name, c)).collect();
            (row(&scenario, f, speed_kmh, &mission, &s), rows)
        })
        .collect())
}

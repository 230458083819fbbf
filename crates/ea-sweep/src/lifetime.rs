//! Per-cycle lifetime histories (Paek, Kim & Raj, Figs. 3 and 5).

use ea_model::lifetime::{CycleRecord, LifetimeOptions, LifetimeSummary};
use ea_model::mission::{AnyMission, MissionSpec};
use ea_model::params::{Scenario, ScenarioSpec};
use ea_model::units::COULOMB_PER_AH;
use rayon::prelude::*;
use serde::Serialize;

use crate::Error;
use crate::sweep::{SweepRow, row};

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

/// A lifetime of each fade scenario of `spec` at `speed_kmh` on the full-discharge mission: its
/// summary and its history.
///
/// # Errors
/// A speed outside the accepted range, a cycle cap too large for a history, or an unphysical
/// spec.
pub fn full_discharge_histories(
    spec: &ScenarioSpec,
    speed_kmh: f64,
    options: &LifetimeOptions,
) -> Result<Vec<(SweepRow, Vec<CycleRow>)>, Error> {
    let scenario = spec.validate()?;
    let runs = histories(&scenario, &MissionSpec::FullDischarge, speed_kmh, options)?;
    Ok(runs
        .into_iter()
        .zip(&scenario.fades)
        .map(|((mission, summary, h), f)| {
            let rows = h.iter().map(|c| CycleRow::new(&f.name, c)).collect();
            (row(&scenario, f, speed_kmh, &mission, &summary), rows)
        })
        .collect())
}

/// The life of every fade scenario of `scenario` on `mission` at `speed_kmh`, flight by flight,
/// in scenario order (lives in parallel): the mission flown, its summary and its records.
///
/// # Errors
/// Invalid mission or speed, or a cycle cap too large for a history.
pub fn histories(
    scenario: &Scenario,
    mission: &MissionSpec,
    speed_kmh: f64,
    options: &LifetimeOptions,
) -> Result<Vec<(AnyMission, LifetimeSummary, Vec<CycleRecord>)>, Error> {
    crate::study::check_history_cap(options)?;
    let m = crate::study::missions(scenario, mission, &[speed_kmh])?
        .pop()
        .ok_or_else(|| Error::invalid("speed", "no speed to evaluate"))?;
    scenario
        .fades
        .par_iter()
        .map(|f| {
            let mut h = Vec::new();
            let s = crate::study::life(scenario, f, &m, options, Some(&mut h))?;
            Ok((m.clone(), s, h))
        })
        .collect()
}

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
    full_discharge_histories_checked(spec, speed_kmh, options).map(|(r, _)| r)
}

/// One full-discharge life: its summary row and its cycle rows.
pub type CycleHistory = (SweepRow, Vec<CycleRow>);

/// One segments life: its summary row and its flight rows.
pub type SegmentsHistory = (crate::sweep::SegmentsRow, Vec<SegmentFlightRow>);

/// [`full_discharge_histories`] with the warnings of the lives it flew
/// ([`crate::study::study_warnings`]), found without flying them again.
///
/// # Errors
/// As [`full_discharge_histories`].
pub fn full_discharge_histories_checked(
    spec: &ScenarioSpec,
    speed_kmh: f64,
    options: &LifetimeOptions,
) -> Result<(Vec<CycleHistory>, Vec<String>), Error> {
    let scenario = spec.validate()?;
    // the file's full discharge with its charge, when it states one
    let mission = match &spec.mission {
        Some(m @ MissionSpec::FullDischarge(_)) => m.clone(),
        _ => MissionSpec::full_discharge(),
    };
    let runs = histories(&scenario, &mission, speed_kmh, options)?;
    let warnings = history_warnings(&scenario, &mission, Some(speed_kmh), &runs);
    let rows = runs
        .into_iter()
        .zip(&scenario.fades)
        .map(|((mission, summary, h), f)| {
            let rows = h.iter().map(|c| CycleRow::new(&f.name, c)).collect();
            (row(&scenario, &f.name, speed_kmh, &mission, &summary), rows)
        })
        .collect();
    Ok((rows, warnings))
}

/// The warnings of the lives of [`histories`] (one mission, one life per fade scenario):
/// [`crate::study::study_warnings`] on that mission and those lives.
pub fn history_warnings(
    scenario: &Scenario,
    mission: &MissionSpec,
    speed_kmh: Option<f64>,
    runs: &[(AnyMission, LifetimeSummary, Vec<CycleRecord>)],
) -> Vec<String> {
    let Some((m, _, _)) = runs.first() else {
        return Vec::new();
    };
    let lives: Vec<LifetimeSummary> = runs.iter().map(|r| r.1).collect();
    let speeds = speed_kmh.map(|v| [v]);
    crate::study::study_warnings(
        scenario,
        mission,
        speeds.as_ref().map(|v| &v[..]),
        std::slice::from_ref(m),
        &lives,
    )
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

crate::sweep::row_with_charge! {
/// One flight of a segments lifetime: the row of `eaplan lifetime` on a segments mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentFlightRow {
    /// Fade scenario name.
    pub scenario: String,
    /// Flight number, from 1.
    pub flight: u64,
    /// Capacity at the start of the flight, Ah.
    pub capacity_ah: f64,
    /// State of health at the start of the flight.
    pub soh: f64,
    /// Internal resistance relative to the fresh pack at the start of the flight.
    pub resistance_factor: f64,
    /// Charge drawn, Ah.
    pub charge_ah: f64,
    /// Depth of discharge.
    pub dod: f64,
    /// Fade stress of the flight.
    pub stress: f64,
    /// Lowest cell voltage of the flight, V (absent at nominal voltage).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_voltage_v: Option<f64>,
    /// Segment of the lowest voltage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_voltage_segment: Option<String>,
    /// Cumulative flight time, h.
    pub cum_duration_h: f64,
}
/// With `[mission.charge]`: the charge that refills this flight, min, at its capacity and
/// resistance (CC, CV and rests; left out without a charge, and explained in a warning when
/// it cannot be computed).
charge_min
}

impl SegmentFlightRow {
    fn new(scenario: &str, mission: &AnyMission, c: &CycleRecord) -> Self {
        let charge = crate::sweep::ChargeColumns::of(mission.charge_time(
            c.flight.charge_c,
            c.capacity_c,
            c.resistance_factor,
        ));
        Self {
            scenario: scenario.to_string(),
            flight: c.cycle,
            capacity_ah: c.capacity_c / COULOMB_PER_AH,
            soh: c.soh,
            resistance_factor: c.resistance_factor,
            charge_ah: c.flight.charge_c / COULOMB_PER_AH,
            dod: c.flight.dod,
            stress: c.flight.stress,
            min_voltage_v: c.flight.voltage.map(|v| v.min_voltage_v),
            min_voltage_segment: c
                .flight
                .voltage
                .and_then(|v| mission.segment_name(v.segment))
                .map(str::to_string),
            cum_duration_h: c.cum_duration_s / 3600.0,
            charge_min: charge.charge_min,
            charge_cc_min: charge.charge_cc_min,
            charge_cv_min: charge.charge_cv_min,
        }
    }
}

/// The life of every fade scenario of `scenario` on the segments `mission`, flight by flight
/// (lives in parallel): a summary row and the flight rows of each. `speed_kmh` is the study
/// speed for cruise segments without their own (`None` when all state one).
///
/// # Errors
/// Not a segments mission, a speed needed but missing or out of range, a cycle cap too large
/// for a history, or a first flight that a new pack cannot fly ([`Error::FirstFlight`], exit 3,
/// naming the segment).
pub fn segments_histories(
    scenario: &Scenario,
    mission: &MissionSpec,
    speed_kmh: Option<f64>,
    options: &LifetimeOptions,
) -> Result<Vec<(crate::sweep::SegmentsRow, Vec<SegmentFlightRow>)>, Error> {
    segments_histories_checked(scenario, mission, speed_kmh, options).map(|(r, _)| r)
}

/// A segments history: its rows and, per fade scenario, the summary of the life.
type SegmentsRun = (
    crate::sweep::SegmentsRow,
    Vec<SegmentFlightRow>,
    LifetimeSummary,
);

/// [`segments_histories`] with the warnings of the lives it flew
/// ([`crate::study::study_warnings`]: validity envelope, every life infeasible), found without
/// flying them again.
///
/// # Errors
/// As [`segments_histories`].
pub fn segments_histories_checked(
    scenario: &Scenario,
    mission: &MissionSpec,
    speed_kmh: Option<f64>,
    options: &LifetimeOptions,
) -> Result<(Vec<SegmentsHistory>, Vec<String>), Error> {
    let MissionSpec::Segments(spec) = mission else {
        return Err(Error::invalid(
            "mission",
            format!(
                "a segments history needs a segments mission, not {}",
                mission.kind_name()
            ),
        ));
    };
    crate::study::check_history_cap(options)?;
    crate::study::check_resistance(scenario, mission)?;
    let m = match speed_kmh {
        Some(v) => {
            let v = crate::study::check_speed("speed", v)?;
            mission.build(scenario, ea_model::units::kmh_to_ms(v))?
        }
        None => mission.build_without_speed(scenario)?,
    };
    crate::study::check_first_flight(&m)?;
    let runs: Vec<SegmentsRun> = scenario
        .fades
        .par_iter()
        .map(|f| {
            let mut h = Vec::new();
            let s = crate::study::life(scenario, f, &m, options, Some(&mut h))?;
            let row =
                crate::sweep::segments_row(scenario, &f.name, speed_kmh, spec.power_scale, &m, &s);
            let rows = h
                .iter()
                .map(|c| SegmentFlightRow::new(&f.name, &m, c))
                .collect();
            Ok((row, rows, s))
        })
        .collect::<Result<_, Error>>()?;
    let lives: Vec<LifetimeSummary> = runs.iter().map(|r| r.2).collect();
    // No speed plausibility: the study speed serves only cruise segments without their own.
    let warnings =
        crate::study::study_warnings(scenario, mission, None, std::slice::from_ref(&m), &lives);
    Ok((runs.into_iter().map(|(r, h, _)| (r, h)).collect(), warnings))
}

//! One study layer over any mission: the missions of a scenario at a list of speeds, and the
//! lives of every fade scenario on them. [`crate::sweep`], [`crate::lifetime`],
//! [`crate::optimize`] and [`crate::uam`] are all built on these two functions, so nominal
//! voltage vs pack, full discharge vs fixed leg, and the lane-interleaved engine are decided in
//! one place.
//!
//! Limits (refused with [`crate::Error::Invalid`] beyond them): at most [`MAX_SPEEDS`] speeds
//! per request, speeds within [`MIN_SPEED_KMH`]`..=`[`MAX_SPEED_KMH`] km/h, and histories of at
//! most [`MAX_HISTORY_FLIGHTS`] flights per life.

use ea_model::lifetime::{
    CycleRecord, LANES, LifetimeOptions, LifetimeSummary, simulate_lanes_with, simulate_with,
};
use ea_model::mission::{AnyMission, MissionSpec};
use ea_model::params::{NamedFade, Scenario};
use ea_model::units::kmh_to_ms;
use ea_model::with_law;
use rayon::prelude::*;

use crate::Error;

/// Most speeds one request may evaluate.
pub const MAX_SPEEDS: usize = 100_000;
/// Lowest cruise speed accepted, km/h.
pub const MIN_SPEED_KMH: f64 = 0.1;
/// Highest cruise speed accepted, km/h.
pub const MAX_SPEED_KMH: f64 = 5000.0;
/// Longest per-flight history one life may record (one row per flight).
pub const MAX_HISTORY_FLIGHTS: u64 = 1_000_000;

/// Checks a speed, km/h.
///
/// # Errors
/// Not finite, or outside [`MIN_SPEED_KMH`]`..=`[`MAX_SPEED_KMH`].
pub fn check_speed(field: &str, speed_kmh: f64) -> Result<f64, Error> {
    Ok(ea_model::error::in_range(
        field,
        speed_kmh,
        "km/h",
        MIN_SPEED_KMH,
        MAX_SPEED_KMH,
    )?)
}

/// Checks a list of speeds: not empty, at most [`MAX_SPEEDS`], each valid.
///
/// # Errors
/// As [`check_speed`], or an empty or too long list.
pub fn check_speeds(speeds_kmh: &[f64]) -> Result<(), Error> {
    if speeds_kmh.is_empty() {
        return Err(Error::invalid(
            "speed",
            "no speeds to evaluate: give at least one speed in km/h",
        ));
    }
    if speeds_kmh.len() > MAX_SPEEDS {
        return Err(Error::invalid(
            "speed",
            format!(
                "{} speeds: at most {MAX_SPEEDS} are accepted",
                speeds_kmh.len()
            ),
        ));
    }
    speeds_kmh
        .iter()
        .try_for_each(|&v| check_speed("speed", v).map(|_| ()))
}

/// The mission of `scenario` at every speed of `speeds_kmh`, in order (pack marches in
/// parallel).
///
/// # Errors
/// Invalid mission parameters or speeds, or a voltage-aware pack that cannot start at any of
/// the speeds: its cutoff voltage is above what the fresh cells give at that power, or the
/// cells cannot deliver it at all (bad input, not an infeasible mission: audit finding F14).
pub fn missions(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
) -> Result<Vec<AnyMission>, Error> {
    mission.validate()?;
    check_resistance(scenario, mission)?;
    check_speeds(speeds_kmh)?;
    let built: Vec<AnyMission> = speeds_kmh
        .par_iter()
        .map(|&v| mission.build(scenario, kmh_to_ms(v)))
        .collect::<Result<_, _>>()?;
    if let Some(first) = built.first()
        && built.iter().all(|m| !m.can_start())
    {
        check_first_flight(first)?;
    }
    if scenario.pack.is_some() && !built.iter().any(AnyMission::can_start) {
        let why = built
            .iter()
            .find_map(AnyMission::start_problem)
            .unwrap_or("it cannot deliver the power");
        let (lo, hi) = span(speeds_kmh);
        return Err(Error::invalid(
            "pack",
            format!(
                "the fresh pack cannot start a flight at any speed in {}..{} km/h: {why}",
                ea_model::error::fmt_short(lo),
                ea_model::error::fmt_short(hi)
            ),
        ));
    }
    Ok(built)
}

/// Lowest and highest of a list of speeds.
pub fn span(speeds_kmh: &[f64]) -> (f64, f64) {
    speeds_kmh
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// The life of every fade scenario of `scenario` on every mission of `missions`: speed-major,
/// then scenario order. Lives of one law run [`LANES`] at a time in the interleaved engine
/// ([`simulate_lanes`]), chunks in parallel; the result does not depend on the thread count.
pub fn lives(
    scenario: &Scenario,
    missions: &[AnyMission],
    options: &LifetimeOptions,
) -> Vec<LifetimeSummary> {
    let nf = scenario.fades.len();
    let chunks = missions.len().div_ceil(LANES);
    let battery = &scenario.battery;
    let batches: Vec<[Option<LifetimeSummary>; LANES]> = (0..nf * chunks)
        .into_par_iter()
        .map(|t| {
            let (fade, chunk) = (t / chunks, t % chunks);
            let lanes: [Option<&AnyMission>; LANES] =
                std::array::from_fn(|i| missions.get(chunk * LANES + i));
            let f = &scenario.fades[fade];
            with_law!(&f.fade, |law| simulate_lanes_with(
                battery,
                law,
                f.resistance,
                lanes,
                options
            ))
        })
        .collect();
    let mut out = Vec::with_capacity(missions.len() * nf);
    for speed in 0..missions.len() {
        for fade in 0..nf {
            out.extend(batches[fade * chunks + speed / LANES][speed % LANES]);
        }
    }
    out
}

/// One life of `fade` on `mission`, with its per-flight history when `history` is given.
///
/// # Errors
/// A history requested with a cycle cap above [`MAX_HISTORY_FLIGHTS`].
pub fn life(
    scenario: &Scenario,
    fade: &NamedFade,
    mission: &AnyMission,
    options: &LifetimeOptions,
    history: Option<&mut Vec<CycleRecord>>,
) -> Result<LifetimeSummary, Error> {
    if history.is_some() {
        check_history_cap(options)?;
    }
    Ok(with_law!(&fade.fade, |law| simulate_with(
        &scenario.battery,
        law,
        fade.resistance,
        mission,
        options,
        history
    )))
}

/// Refuses a resistance-growth law on a mission that would not fly it: only segment missions
/// march the aged resistance, and silence would be worse than an error.
///
/// # Errors
/// A `[[fade]]` with `resistance` flown on another mission.
pub fn check_resistance(scenario: &Scenario, mission: &MissionSpec) -> Result<(), Error> {
    if let Some(f) = scenario.fades.iter().find(|f| f.resistance.is_some())
        && !matches!(mission, MissionSpec::Segments(_))
    {
        return Err(Error::invalid(
            format!("fade[{}].resistance", f.name),
            format!(
                "resistance growth is flown only by segment missions ([mission] kind = \
                 \"segments\"), not by the {} mission",
                mission.kind_name()
            ),
        ));
    }
    Ok(())
}

/// Refuses a segments mission whose first flight cannot be flown on a new pack (exit 3): the
/// message names the segment.
///
/// # Errors
/// [`Error::FirstFlight`] when the fresh pack cannot fly it.
pub fn check_first_flight(mission: &AnyMission) -> Result<(), Error> {
    if let AnyMission::Segments(m) = mission
        && let Some(why) = m.start_problem()
    {
        return Err(Error::FirstFlight {
            message: format!("the segments mission cannot be flown: {why}"),
        });
    }
    Ok(())
}

/// Refuses a per-flight history whose cycle cap could exceed [`MAX_HISTORY_FLIGHTS`] rows.
///
/// # Errors
/// `options.max_cycles > MAX_HISTORY_FLIGHTS`.
pub fn check_history_cap(options: &LifetimeOptions) -> Result<(), Error> {
    if options.max_cycles > MAX_HISTORY_FLIGHTS {
        return Err(Error::invalid(
            "max_cycles",
            format!(
                "{} with a per-flight history: a history keeps one row per flight, at most \
                 {MAX_HISTORY_FLIGHTS} (lower --max-cycles)",
                options.max_cycles
            ),
        ));
    }
    Ok(())
}

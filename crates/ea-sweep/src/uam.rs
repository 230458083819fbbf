//! UAM-like fixed-leg mission: which battery gives the most flights, at which cruise speed
//! (Paek, Kim & Raj, Section 4, Fig. 6).
//!
//! Every flight covers the same leg at a constant speed within a depth-of-discharge limit; the
//! physics is [`ea_model::mission::FixedLeg`] (equations, the assumption on `DOD_initial` and its
//! two readings are documented there). This module sweeps a list of cruise speeds × the fade
//! scenarios of a [`Scenario`] in parallel (rayon; results in input order) and reports:
//!
//! * per speed: flights, distance, why each life ended, first and last DOD per scenario, and the
//!   scenario with the most flights ([`UamSpeedRow`]);
//! * the crossovers: where the best scenario changes between adjacent feasible speeds
//!   ([`UamCrossover`]);
//! * the best (scenario, speed) overall and the best speed of each scenario ([`UamBest`]);
//! * the per-flight history of one speed, the data of Fig. 6(b) ([`uam_history`]).
//!
//! A speed whose first flight already needs more than the DOD limit is *infeasible*: reported in
//! its row, not an error. Only when no speed at all is feasible does [`optimize_uam`] fail, with
//! [`Error::NoFeasibleSpeed`].

use ea_model::lifetime::{CycleRecord, LifetimeOptions, LifetimeSummary, StopReason};
use ea_model::mission::{AnyMission, FixedLegSpec, MissionSpec};
use ea_model::params::Scenario;
use ea_model::units::coulomb_to_ah;
use serde::Serialize;

use crate::Error;
use crate::sweep::ChargeColumns;

/// The fixed-leg mission as a user states it (now [`ea_model::mission::FixedLegSpec`]; this
/// name stays for one release).
pub type UamMission = FixedLegSpec;

/// Errors of the UAM optimisation: the crate's one [`Error`] (this name stays for one release).
pub type UamError = Error;

fn no_feasible_speed(mission: &UamMission, speeds_kmh: &[f64], first_dods: &[f64]) -> Error {
    let (lo, hi) = crate::study::span(speeds_kmh);
    let (k, &dod) = first_dods
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .unwrap_or((0, &f64::NAN));
    Error::NoFeasibleSpeed {
        min_speed_kmh: lo,
        max_speed_kmh: hi,
        leg_km: mission.leg_km,
        dod_max: mission.dod_max,
        shallowest_speed_kmh: speeds_kmh.get(k).copied().unwrap_or(f64::NAN),
        shallowest_dod: dod,
    }
}

/// The error of a grid on which no speed flies `mission`: [`Error::NoFeasibleSpeed`] on a fixed
/// leg, [`Error::FirstFlight`] naming the shallowest first flight (or the march's own words) on
/// a segments mission.
fn no_feasible(
    mission: &MissionSpec,
    legs: &[AnyMission],
    speeds_kmh: &[f64],
    first_dods: &[f64],
) -> Error {
    match mission {
        MissionSpec::FixedLeg(m) => no_feasible_speed(m, speeds_kmh, first_dods),
        _ => {
            let (lo, hi) = crate::study::span(speeds_kmh);
            let why = match legs.iter().find_map(AnyMission::start_problem) {
                Some(p) => format!("a new pack cannot fly it: {p}"),
                None => {
                    let (k, &dod) = first_dods
                        .iter()
                        .enumerate()
                        .min_by(|a, b| a.1.total_cmp(b.1))
                        .unwrap_or((0, &f64::NAN));
                    let limit = match mission {
                        MissionSpec::Segments(s) => s.dod_max,
                        _ => 1.0,
                    };
                    format!(
                        "the shallowest first flight, at {} km/h, needs DOD {} against the \
                         limit of {} %",
                        fmt_num(speeds_kmh.get(k).copied().unwrap_or(f64::NAN)),
                        crate::words::fraction_percent(dod),
                        fmt_num(100.0 * limit)
                    )
                }
            };
            Error::FirstFlight {
                message: format!(
                    "no speed in {}..{} km/h can fly the {} mission ({why})",
                    fmt_num(lo),
                    fmt_num(hi),
                    mission.kind_name()
                ),
            }
        }
    }
}

/// A number for a message (at most 6 decimals, trailing zeros dropped): the model's one
/// formatter.
use ea_model::error::fmt_short as fmt_num;

pub(crate) fn no_feasible_message(
    lo: f64,
    hi: f64,
    leg_km: f64,
    dod_max: f64,
    speed_kmh: f64,
    dod: f64,
) -> String {
    let (leg, limit) = (fmt_num(leg_km), fmt_num(100.0 * dod_max));
    if !dod.is_finite() {
        let at = if lo == hi {
            format!("{} km/h", fmt_num(lo))
        } else {
            format!("any speed in {}..{} km/h", fmt_num(lo), fmt_num(hi))
        };
        return format!(
            "the fresh pack cannot fly the {leg} km leg at {at}: it reaches its cutoff voltage \
             or can no longer deliver the cruise power before the leg ends"
        );
    }
    if lo == hi {
        format!(
            "{} km/h cannot fly the {leg} km leg within DOD {limit} %: its first flight needs \
             DOD {}",
            fmt_num(lo),
            crate::words::fraction_percent(dod)
        )
    } else {
        format!(
            "no speed in {}..{} km/h can fly the {leg} km leg within DOD {limit} % (the \
             shallowest first flight, at {} km/h, needs DOD {})",
            fmt_num(lo),
            fmt_num(hi),
            fmt_num(speed_kmh),
            crate::words::fraction_percent(dod)
        )
    }
}

/// The life of one fade scenario at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UamOutcome {
    /// Scenario name.
    pub scenario: String,
    /// Flights flown before end of life (0 when infeasible).
    pub flights: u64,
    /// Total distance, km (`flights × leg`).
    pub distance_km: f64,
    /// Why the life ended: `eol`, `dod-limit`, `cycle-cap` or `infeasible`.
    pub end_reason: StopReason,
    /// DOD of the first flight; when none could be flown, the DOD it would need (above the
    /// limit; left out when not even that is known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_dod: Option<f64>,
    /// DOD of the last flight flown (left out when none was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_dod: Option<f64>,
    /// With `[mission.charge]`: the charge that refills the first flight of the fresh pack
    /// (`charge_min`, `charge_cc_min`, `charge_cv_min`; left out without a charge, and explained
    /// in a warning when it cannot be computed).
    #[serde(flatten)]
    pub charge: ChargeColumns,
}

impl UamOutcome {
    /// The outcome of a life on `mission`, a pack of `q0_c` coulombs; an infeasible life
    /// reports the DOD its first flight needs on a new pack.
    fn new(scenario: &str, s: &LifetimeSummary, mission: &AnyMission, q0_c: f64) -> Self {
        let (first_dod, last_dod) = crate::sweep::dods(s, mission.first_dod(q0_c));
        Self {
            scenario: scenario.to_string(),
            flights: s.cycles,
            distance_km: s.total_distance_m / 1000.0,
            end_reason: s.stop,
            first_dod,
            last_dod,
            charge: ChargeColumns::first_flight(mission, s, q0_c),
        }
    }

    /// Whether at least one flight was flown.
    pub fn feasible(&self) -> bool {
        self.flights > 0
    }
}

/// All scenarios at one cruise speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UamSpeedRow {
    /// Cruise speed, km/h.
    pub speed_kmh: f64,
    /// Whether any scenario flies at least one flight.
    pub feasible: bool,
    /// One outcome per scenario, in scenario order.
    pub scenarios: Vec<UamOutcome>,
    /// The scenario with the most flights (ties: the first in scenario order); `None` when
    /// infeasible (left out of serialised output).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best_scenario: Option<String>,
}

/// A change of the best scenario between two adjacent feasible speeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UamCrossover {
    /// The first speed at which `to` is best, km/h.
    pub speed_kmh: f64,
    /// The previous feasible speed, at which `from` was best, km/h.
    pub previous_speed_kmh: f64,
    /// Best scenario below.
    pub from: String,
    /// Best scenario from `speed_kmh` on.
    pub to: String,
}

/// A best (scenario, speed) pair.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UamBest {
    /// Scenario name.
    pub scenario: String,
    /// Cruise speed, km/h.
    pub speed_kmh: f64,
    /// Flights to end of life.
    pub flights: u64,
    /// Total distance, km.
    pub distance_km: f64,
}

/// The best (battery, speed) over a grid of cruise speeds: the result of [`grid_optimum`] on a
/// fixed leg (Fig. 6(a)) or a segments mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridOptimum {
    /// The mission flown.
    pub mission: MissionSpec,
    /// Scenario names, in order.
    pub scenario_names: Vec<String>,
    /// One row per speed, in input order.
    pub per_speed: Vec<UamSpeedRow>,
    /// Changes of the best scenario along the feasible speeds, in speed-list order.
    pub crossovers: Vec<UamCrossover>,
    /// Most flights overall (ties: the first speed in the list, then the first scenario).
    pub best: UamBest,
    /// The speed giving each scenario the most flights (ties: the first speed), in scenario
    /// order; a scenario that flies at no speed is left out.
    pub best_per_scenario: Vec<UamBest>,
}

/// The result of [`optimize_uam`]: a [`GridOptimum`] on a fixed leg (this name stays for one
/// release).
pub type UamOptimum = GridOptimum;

crate::sweep::row_with_charge! {
/// One (speed, scenario) line of the per-speed table, flat: the CSV row of
/// `eaplan optimize --mission uam`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UamFlatRow<'a> {
    /// Cruise speed, km/h.
    pub speed_kmh: f64,
    /// Scenario name.
    pub scenario: &'a str,
    /// Flights to end of life (0 when infeasible).
    pub flights: u64,
    /// Total distance, km.
    pub distance_km: f64,
    /// `eol`, `dod-limit`, `cycle-cap` or `infeasible`.
    pub end_reason: &'static str,
    /// DOD of the first flight (infeasible: the one it would need; left out when unknown).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_dod: Option<f64>,
    /// DOD of the last flight flown (left out when none was).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_dod: Option<f64>,
    /// Whether this scenario is the best at this speed.
    pub best: bool,
}
/// With `[mission.charge]`: the charge that refills the first flight of the fresh pack,
/// min (CC, CV and rests; left out without a charge, and explained in a warning when it
/// cannot be computed).
charge_min
}

impl GridOptimum {
    /// The per-speed table flattened to one row per speed and scenario, speed-major.
    pub fn flat_rows(&self) -> Vec<UamFlatRow<'_>> {
        self.per_speed
            .iter()
            .flat_map(|r| {
                r.scenarios.iter().map(move |o| UamFlatRow {
                    speed_kmh: r.speed_kmh,
                    scenario: &o.scenario,
                    flights: o.flights,
                    distance_km: o.distance_km,
                    end_reason: o.end_reason.as_str(),
                    first_dod: o.first_dod,
                    last_dod: o.last_dod,
                    best: r.best_scenario.as_deref() == Some(o.scenario.as_str()),
                    charge_min: o.charge.charge_min,
                    charge_cc_min: o.charge.charge_cc_min,
                    charge_cv_min: o.charge.charge_cv_min,
                })
            })
            .collect()
    }

    /// The row of the first speed within `tol_kmh` of `speed_kmh`.
    pub fn row_near(&self, speed_kmh: f64, tol_kmh: f64) -> Option<&UamSpeedRow> {
        self.per_speed
            .iter()
            .find(|r| (r.speed_kmh - speed_kmh).abs() <= tol_kmh)
    }
}

/// The legs of `mission` at every speed of `speeds_kmh` on `scenario`, checked as
/// [`grid_optimum`] checks them.
pub(crate) fn grid_legs(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
) -> Result<Vec<AnyMission>, Error> {
    if scenario.fades.is_empty() {
        return Err(Error::invalid(
            "scenario",
            "at least one fade scenario is required",
        ));
    }
    if let MissionSpec::FullDischarge(_) = mission {
        return Err(Error::invalid(
            "mission",
            "a grid optimum flies a fixed-leg or a segments mission (the full-discharge \
             optimum is found by Brent's method: crate::optimize)",
        ));
    }
    crate::study::missions(scenario, mission, speeds_kmh)
}

/// Every leg × every fade law of `scenario`, speed-major then scenario order.
fn fly_all(
    scenario: &Scenario,
    legs: &[AnyMission],
    options: &LifetimeOptions,
) -> Vec<LifetimeSummary> {
    crate::study::lives(scenario, legs, options)
}

/// Flies the fixed leg `mission` at every speed of `speeds_kmh` with every fade scenario of
/// `scenario`, in parallel, and finds the best battery per speed, the crossovers and the
/// optimum: [`grid_optimum`] on a fixed leg.
///
/// # Errors
/// As [`grid_optimum`].
pub fn optimize_uam(
    scenario: &Scenario,
    mission: &UamMission,
    speeds_kmh: &[f64],
    options: &LifetimeOptions,
) -> Result<UamOptimum, Error> {
    grid_optimum(
        scenario,
        &MissionSpec::FixedLeg(*mission),
        speeds_kmh,
        options,
    )
}

/// Flies `mission` (a fixed leg, or a segments mission whose cruise segments take the study
/// speed) at every speed of `speeds_kmh` with every fade scenario of `scenario`, in parallel,
/// and finds the battery with the most flights per speed, the crossovers where it changes and
/// the optimum.
///
/// # Errors
/// [`Error::Model`] for an invalid mission or speed, an empty speed list or no fade scenario;
/// a full-discharge mission; [`Error::NoFeasibleSpeed`] (a fixed leg) or
/// [`Error::FirstFlight`] (segments) when not one speed can fly the mission.
pub fn grid_optimum(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
    options: &LifetimeOptions,
) -> Result<GridOptimum, Error> {
    let legs = grid_legs(scenario, mission, speeds_kmh)?;
    grid_optimum_of(scenario, mission, speeds_kmh, &legs, options)
}

/// [`grid_optimum`] on the legs [`grid_legs`] built.
pub(crate) fn grid_optimum_of(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
    legs: &[AnyMission],
    options: &LifetimeOptions,
) -> Result<GridOptimum, Error> {
    let nf = scenario.fades.len();
    let summaries = fly_all(scenario, legs, options);

    let names = scenario.fade_names();
    let q0 = scenario.battery.capacity_c();
    let per_speed: Vec<UamSpeedRow> = speeds_kmh
        .iter()
        .zip(summaries.chunks_exact(nf))
        .zip(legs)
        .map(|((&speed_kmh, sums), leg)| {
            let outcomes: Vec<UamOutcome> = names
                .iter()
                .zip(sums)
                .map(|(n, s)| UamOutcome::new(n, s, leg, q0))
                .collect();
            let best = best_index(&outcomes);
            UamSpeedRow {
                speed_kmh,
                feasible: best.is_some(),
                best_scenario: best.map(|i| names[i].clone()),
                scenarios: outcomes,
            }
        })
        .collect();

    let mut best: Option<UamBest> = None;
    let mut best_per: Vec<Option<UamBest>> = vec![None; nf];
    let mut crossovers = Vec::new();
    let mut prev: Option<(f64, &str)> = None;
    for row in &per_speed {
        let Some(row_best) = row.best_scenario.as_deref() else {
            continue;
        };
        if let Some((prev_speed, prev_best)) = prev.filter(|&(_, b)| b != row_best) {
            crossovers.push(UamCrossover {
                speed_kmh: row.speed_kmh,
                previous_speed_kmh: prev_speed,
                from: prev_best.to_string(),
                to: row_best.to_string(),
            });
        }
        prev = Some((row.speed_kmh, row_best));
        for (j, o) in row.scenarios.iter().enumerate() {
            if !o.feasible() {
                continue;
            }
            let candidate = || UamBest {
                scenario: o.scenario.clone(),
                speed_kmh: row.speed_kmh,
                flights: o.flights,
                distance_km: o.distance_km,
            };
            if best_per[j].as_ref().is_none_or(|b| o.flights > b.flights) {
                best_per[j] = Some(candidate());
            }
            if best.as_ref().is_none_or(|b| o.flights > b.flights) {
                best = Some(candidate());
            }
        }
    }

    let Some(best) = best else {
        let dods: Vec<f64> = legs.iter().map(|l| l.first_dod(q0)).collect();
        return Err(no_feasible(mission, legs, speeds_kmh, &dods));
    };
    Ok(GridOptimum {
        mission: mission.clone(),
        scenario_names: names,
        per_speed,
        crossovers,
        best,
        best_per_scenario: best_per.into_iter().flatten().collect(),
    })
}

/// Index of the outcome with the most flights (first on ties), `None` if none flies.
fn best_index(outcomes: &[UamOutcome]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, o) in outcomes.iter().enumerate() {
        if o.feasible() && best.is_none_or(|b| o.flights > outcomes[b].flights) {
            best = Some(i);
        }
    }
    best
}

/// One flight of a UAM lifetime history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UamFlightRecord {
    /// Flight number, from 1.
    pub flight: u64,
    /// Capacity at the start of the flight, Ah.
    pub capacity_ah: f64,
    /// State of health at the start of the flight.
    pub soh: f64,
    /// Depth of discharge of the flight.
    pub dod: f64,
    /// Fade stress of the flight, `(I/I_1C) · DOD/DOD_ref`.
    pub stress: f64,
}

impl From<&CycleRecord> for UamFlightRecord {
    fn from(r: &CycleRecord) -> Self {
        Self {
            flight: r.cycle,
            capacity_ah: coulomb_to_ah(r.capacity_c),
            soh: r.soh,
            dod: r.flight.dod,
            stress: r.flight.stress,
        }
    }
}

/// The life of one scenario at one speed, flight by flight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UamScenarioHistory {
    /// Totals and end reason.
    pub outcome: UamOutcome,
    /// One record per flight flown.
    pub flights: Vec<UamFlightRecord>,
}

/// One row of the flat history table: `scenario, flight, capacity_ah, soh, dod, stress`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UamHistoryRow<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Flight number, from 1.
    pub flight: u64,
    /// Capacity at the start of the flight, Ah.
    pub capacity_ah: f64,
    /// State of health at the start of the flight.
    pub soh: f64,
    /// Depth of discharge of the flight.
    pub dod: f64,
    /// Fade stress of the flight.
    pub stress: f64,
}

/// Result of [`uam_history`]: the data of Fig. 6(b).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UamHistory {
    /// The mission flown.
    pub mission: UamMission,
    /// Cruise speed, km/h.
    pub speed_kmh: f64,
    /// Charge of one flight, Ah.
    pub charge_ah: f64,
    /// C-rate `I/I_1C` of the flight.
    pub c_rate: f64,
    /// DOD the leg needs on the new pack, `q/Q0` (above `dod_max`: infeasible).
    pub first_dod: f64,
    /// One history per scenario, in scenario order.
    pub scenarios: Vec<UamScenarioHistory>,
}

impl UamHistory {
    /// Every flight of every scenario, scenario by scenario, as flat table rows.
    pub fn rows(&self) -> impl Iterator<Item = UamHistoryRow<'_>> {
        self.scenarios.iter().flat_map(|h| {
            h.flights.iter().map(move |f| UamHistoryRow {
                scenario: &h.outcome.scenario,
                flight: f.flight,
                capacity_ah: f.capacity_ah,
                soh: f.soh,
                dod: f.dod,
                stress: f.stress,
            })
        })
    }

    /// Whether the first flight is possible at this speed.
    pub fn feasible(&self) -> bool {
        self.scenarios.iter().any(|h| h.outcome.feasible())
    }

    /// This history, or [`Error::NoFeasibleSpeed`] when not even the first flight is
    /// possible at its speed.
    ///
    /// # Errors
    /// The speed cannot fly the leg within the DOD limit.
    pub fn require_feasible(self) -> Result<Self, Error> {
        if self.feasible() {
            Ok(self)
        } else {
            Err(no_feasible_speed(
                &self.mission,
                &[self.speed_kmh],
                &[self.first_dod],
            ))
        }
    }
}

/// Flies `mission` at `speed_kmh` with every fade scenario of `scenario` (in parallel) and
/// records every flight. An infeasible speed gives empty histories with the end reason
/// `infeasible`, not an error.
///
/// # Errors
/// An invalid leg, DOD limit or speed, or no fade scenario.
pub fn uam_history(
    scenario: &Scenario,
    mission: &UamMission,
    speed_kmh: f64,
    options: &LifetimeOptions,
) -> Result<UamHistory, Error> {
    if scenario.fades.is_empty() {
        return Err(Error::invalid(
            "scenario",
            "at least one fade scenario is required",
        ));
    }
    let runs = crate::lifetime::histories(
        scenario,
        &MissionSpec::FixedLeg(*mission),
        speed_kmh,
        options,
    )?;
    let q0 = scenario.battery.capacity_c();
    let leg = runs
        .first()
        .map(|r| r.0.clone())
        .ok_or_else(|| Error::invalid("scenario", "at least one fade scenario is required"))?;
    let scenarios = runs
        .iter()
        .zip(&scenario.fades)
        .map(|((_, summary, records), f)| UamScenarioHistory {
            outcome: UamOutcome::new(&f.name, summary, &leg, q0),
            flights: records.iter().map(UamFlightRecord::from).collect(),
        })
        .collect();
    Ok(UamHistory {
        mission: *mission,
        speed_kmh,
        charge_ah: coulomb_to_ah(leg.first_charge_c(q0)),
        c_rate: leg.c_rate(),
        first_dod: leg.first_dod(q0),
        scenarios,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ea_model::lifetime::simulate;
    use ea_model::mission::DodRef;
    use ea_model::params::ScenarioSpec;
    use ea_model::with_law;

    fn efan() -> Scenario {
        ScenarioSpec::default().validate().unwrap()
    }

    /// The grid optimum of the default 50 km leg of the E-Fan at `speeds`.
    fn default_leg(speeds: &[f64]) -> Result<UamOptimum, Error> {
        optimize_uam(
            &efan(),
            &UamMission::default(),
            speeds,
            &LifetimeOptions::default(),
        )
    }

    #[test]
    fn no_feasible_speed_message_names_range_leg_and_limit() {
        let speeds: Vec<f64> = (50..=80).map(f64::from).collect();
        let e = default_leg(&speeds).unwrap_err();
        assert!(matches!(e, UamError::NoFeasibleSpeed { .. }), "{e:?}");
        assert!(e.is_infeasible());
        assert_eq!(
            e.to_string(),
            "no speed in 50..80 km/h can fly the 50 km leg within DOD 50 % (the shallowest \
             first flight, at 80 km/h, needs DOD 57.7 %)"
        );
        let m = UamMission {
            dod_max: 0.45,
            ..UamMission::default()
        };
        let e = optimize_uam(&efan(), &m, &[60.0], &LifetimeOptions::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "60 km/h cannot fly the 50 km leg within DOD 45 %: its first flight needs DOD 94.2 %"
        );
        // 80 km/h: D = 565.1 N, q = D·50 km/(0.68·250 V) = 166 206 C = 57.7 % of 288 000 C.
        // The history of an infeasible speed is not an error until it is required.
        let h = uam_history(&efan(), &m, 60.0, &LifetimeOptions::default()).unwrap();
        assert!(!h.feasible());
        let e2 = h.require_feasible().unwrap_err();
        assert_eq!(e2, e);
        let ok = uam_history(&efan(), &m, 130.0, &LifetimeOptions::default()).unwrap();
        assert!(ok.require_feasible().is_ok());
    }

    #[test]
    fn bad_inputs_are_errors_naming_field_value_unit_and_range() {
        let s = efan();
        let o = LifetimeOptions::default();
        let msg = |m: UamMission, speeds: &[f64]| {
            optimize_uam(&s, &m, speeds, &o).unwrap_err().to_string()
        };
        let d = UamMission::default();
        assert_eq!(
            msg(UamMission { leg_km: 0.0, ..d }, &[146.0]),
            "invalid leg = 0 km: expected a finite number > 0"
        );
        assert_eq!(
            msg(
                UamMission {
                    leg_km: f64::NAN,
                    ..d
                },
                &[146.0]
            ),
            "invalid leg = NaN km: expected a finite number > 0"
        );
        assert_eq!(
            msg(UamMission { leg_km: -5.0, ..d }, &[146.0]),
            "invalid leg = -5 km: expected a finite number > 0"
        );
        assert_eq!(
            msg(UamMission { dod_max: 0.0, ..d }, &[146.0]),
            "invalid dod_max = 0: expected a finite number in (0, 1]"
        );
        assert_eq!(
            msg(UamMission { dod_max: 1.2, ..d }, &[146.0]),
            "invalid dod_max = 1.2: expected a finite number in (0, 1]"
        );
        assert_eq!(
            msg(d, &[146.0, -1.0]),
            "invalid speed = -1 km/h: expected a finite number from 0.1 to 5000"
        );
        assert!(msg(d, &[]).contains("no speeds to evaluate"));
        assert!(uam_history(&s, &d, f64::INFINITY, &o).is_err());
    }

    #[test]
    fn crossovers_join_adjacent_feasible_rows_with_different_bests() {
        let speeds: Vec<f64> = (50..=200).step_by(5).map(f64::from).collect();
        let r = default_leg(&speeds).unwrap();
        assert_eq!(r.per_speed.len(), speeds.len());
        for (row, &v) in r.per_speed.iter().zip(&speeds) {
            assert_eq!(row.speed_kmh, v, "results must come back in input order");
        }
        assert!(!r.crossovers.is_empty());
        for c in &r.crossovers {
            let at = r.row_near(c.speed_kmh, 0.0).unwrap();
            let before = r.row_near(c.previous_speed_kmh, 0.0).unwrap();
            assert_eq!(at.best_scenario.as_deref(), Some(c.to.as_str()));
            assert_eq!(before.best_scenario.as_deref(), Some(c.from.as_str()));
            assert_ne!(c.from, c.to);
            assert_eq!(c.speed_kmh - c.previous_speed_kmh, 5.0);
        }
        // Every change of best along the feasible rows is reported, and nothing else.
        let bests: Vec<&str> = r
            .per_speed
            .iter()
            .filter_map(|row| row.best_scenario.as_deref())
            .collect();
        let changes = bests.windows(2).filter(|w| w[0] != w[1]).count();
        assert_eq!(changes, r.crossovers.len());
    }

    #[test]
    fn lockstep_lives_equal_the_engine_bit_for_bit() {
        // Every speed of the default grid (feasible, DOD-limited and infeasible lives), every
        // law, both readings, a tight cycle cap too: the batch must be the engine, exactly.
        let s = efan();
        let speeds: Vec<f64> = (50..=200).map(f64::from).collect();
        let mut stops = std::collections::HashSet::new();
        for (m, cap) in [
            (UamMission::default(), LifetimeOptions::default()),
            (
                UamMission {
                    dod_ref: DodRef::FirstFlight,
                    leg_km: 30.0,
                    dod_max: 0.9,
                    charge: None,
                },
                LifetimeOptions::with_max_cycles(5000).unwrap(),
            ),
        ] {
            let legs = grid_legs(&s, &MissionSpec::FixedLeg(m), &speeds).unwrap();
            let got = fly_all(&s, &legs, &cap);
            assert_eq!(got.len(), speeds.len() * 3);
            for (k, g) in got.iter().enumerate() {
                let (leg, fade) = (&legs[k / 3], &s.fades[k % 3].fade);
                let want = with_law!(fade, |law| simulate(&s.battery, law, leg, &cap, None));
                assert_eq!(*g, want, "speed {} fade {}", speeds[k / 3], k % 3);
                assert_eq!(
                    g.total_distance_m.to_bits(),
                    want.total_distance_m.to_bits()
                );
                stops.insert(g.stop);
            }
        }
        // Every way a life can end was exercised.
        assert_eq!(stops.len(), 4, "{stops:?}");
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let speeds: Vec<f64> = (80..=200).step_by(7).map(f64::from).collect();
        let (s, m, o) = (efan(), UamMission::default(), LifetimeOptions::default());
        let par = optimize_uam(&s, &m, &speeds, &o).unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| optimize_uam(&s, &m, &speeds, &o).unwrap());
        assert_eq!(par, one);
        let flat = par.flat_rows();
        assert_eq!(flat.len(), speeds.len() * 3);
        assert_eq!((flat[0].speed_kmh, flat[0].scenario), (80.0, "linear"));
        assert_eq!((flat[4].speed_kmh, flat[4].scenario), (87.0, "sqrt"));
        for (f, r) in flat
            .iter()
            .zip(par.per_speed.iter().flat_map(|r| r.scenarios.iter()))
        {
            assert_eq!(f.flights, r.flights);
        }
        assert_eq!(
            flat.iter().filter(|f| f.best).count(),
            par.per_speed.iter().filter(|r| r.feasible).count()
        );
    }

    #[test]
    fn an_infeasible_speed_between_two_feasible_ones_is_skipped() {
        // 60 km/h cannot fly the leg; 150 km/h (sqrt-exp best) and 140 km/h (sqrt best) are
        // adjacent feasible speeds of this list.
        let r = default_leg(&[140.0, 60.0, 160.0]).unwrap();
        assert!(!r.per_speed[1].feasible);
        assert_eq!(r.per_speed[1].best_scenario, None);
        assert_eq!(r.crossovers.len(), 1);
        let c = &r.crossovers[0];
        assert_eq!((c.previous_speed_kmh, c.speed_kmh), (140.0, 160.0));
        assert_eq!((c.from.as_str(), c.to.as_str()), ("sqrt", "sqrt-exp"));
    }
}

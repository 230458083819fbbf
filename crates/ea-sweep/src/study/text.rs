//! The answers in words, and the row types of the views made for people (the best speed per
//! battery, the crossovers between two speeds, the wide per-speed table): what the CLI's text
//! output leads with, worded once here.

use ea_model::lifetime::StopReason;
use ea_model::mission::{DodRef, MissionSpec};
use serde::Serialize;
use serde_json::{Map, Value};

use crate::optimize::{Objective, OptimumRow};
use crate::uam::{GridOptimum, UamBest, UamCrossover, UamHistory, UamOutcome};
use crate::words::{fraction_percent as pct, human_number as num};

/// The reading of the paper's `DOD_initial` a fixed-leg or segments mission uses, in words.
pub(crate) fn reading(dod_ref: DodRef, dod_max: f64) -> String {
    match dod_ref {
        DodRef::Design => format!(
            "fade stress = C-rate × DOD/{} (--dod-ref design; --dod-ref first-flight is the other \
             reading of the paper)",
            pct(dod_max)
        ),
        DodRef::FirstFlight => "fade stress = C-rate × DOD/DOD of the first flight \
                                (--dod-ref first-flight; --dod-ref design is the default)"
            .to_string(),
    }
}

/// `(dod_ref, dod_max)` of a mission that has a DOD limit.
pub(crate) fn dod_policy(m: &MissionSpec) -> (DodRef, f64) {
    match m {
        MissionSpec::FixedLeg(l) => (l.dod_ref, l.dod_max),
        MissionSpec::Segments(s) => (s.dod_ref, s.dod_max),
        MissionSpec::FullDischarge(_) => (DodRef::Design, 1.0),
    }
}

/// What a grid optimum flies, for a sentence: `the 50 km leg within DOD 50 %`.
fn what_is_flown(m: &MissionSpec) -> String {
    match m {
        MissionSpec::FixedLeg(l) => {
            format!("the {} km leg within DOD {}", num(l.leg_km), pct(l.dod_max))
        }
        MissionSpec::Segments(s) => {
            let names: Vec<&str> = s.segment.iter().map(|g| g.name.as_str()).collect();
            let cruise: f64 = s.segment.iter().filter_map(|g| g.distance_km).sum();
            format!(
                "the {} mission{} within DOD {}",
                names.join(" + "),
                if cruise > 0.0 {
                    format!(" ({} km of cruise)", num(cruise))
                } else {
                    String::new()
                },
                pct(s.dod_max)
            )
        }
        MissionSpec::FullDischarge(_) => "the full discharge".into(),
    }
}

/// How a life that gave its flights ended, in words for a headline (audit F3: a cap or a DOD
/// limit is not "end of life").
fn ending(reason: StopReason, dod_max: f64, max_cycles: u64) -> String {
    match reason {
        StopReason::EndOfLife => "before end of life".into(),
        StopReason::DodLimit => format!(
            "before the faded pack needed more than DOD {} for the flight (SOH still above end \
             of life)",
            pct(dod_max)
        ),
        StopReason::CycleCap => format!(
            "when the cycle cap of {max_cycles} stopped the count (end of life not reached: \
             raise --max-cycles)"
        ),
        StopReason::Infeasible => "(infeasible)".into(),
        StopReason::VoltageCutoff { .. } => "before a flight reached the cutoff voltage".into(),
    }
}

/// The one-to-two-sentence answer that leads a grid optimum's table.
pub(crate) fn grid_optimum(r: &GridOptimum, max_cycles: u64) -> Vec<String> {
    let (dod_ref, dod_max) = dod_policy(&r.mission);
    let b = &r.best;
    let best_row = r.row_near(b.speed_kmh, 0.0);
    let best_reason = best_row
        .and_then(|row| row.scenarios.iter().find(|o| o.scenario == b.scenario))
        .map_or(StopReason::EndOfLife, |o| o.end_reason);
    let tied: Vec<&str> = best_row
        .map(|row| {
            row.scenarios
                .iter()
                .filter(|o| o.flights == b.flights && o.scenario != b.scenario)
                .map(|o| o.scenario.as_str())
                .collect()
        })
        .unwrap_or_default();
    let flown = what_is_flown(&r.mission);
    let mut s = if tied.is_empty() {
        format!(
            "Most flights on {flown}: {} at {} km/h, {} flights ({} km) {}.",
            b.scenario,
            num(b.speed_kmh),
            b.flights,
            num(b.distance_km),
            ending(best_reason, dod_max, max_cycles),
        )
    } else {
        format!(
            "No ranking on {flown}: at {} km/h {} and {} tie at {} flights ({} km) {}.",
            num(b.speed_kmh),
            b.scenario,
            tied.join(", "),
            b.flights,
            num(b.distance_km),
            ending(best_reason, dod_max, max_cycles),
        )
    };
    // Runs of the same best scenario along the feasible speeds, in speed-list order.
    let mut bands: Vec<(&str, f64, f64)> = Vec::new();
    for row in &r.per_speed {
        let Some(best) = row.best_scenario.as_deref() else {
            continue;
        };
        match bands.last_mut() {
            Some((name, _, end)) if *name == best => *end = row.speed_kmh,
            _ => bands.push((best, row.speed_kmh, row.speed_kmh)),
        }
    }
    if !tied.is_empty() {
        // A tie is not a ranking: no best battery to name.
    } else if bands.len() == 1 {
        s.push_str(&format!(
            " {} is the best battery at every feasible speed (ties go to the first scenario).",
            b.scenario
        ));
    } else {
        let list: Vec<String> = bands
            .iter()
            .map(|(name, a, z)| {
                if a == z {
                    format!("{name} at {} km/h", num(*a))
                } else {
                    format!("{name} {}–{} km/h", num(*a), num(*z))
                }
            })
            .collect();
        s.push_str(&format!(" Best battery by speed: {}.", list.join(", ")));
    }
    let (feasible, total) = (
        r.per_speed.iter().filter(|x| x.feasible).count(),
        r.per_speed.len(),
    );
    let mut second = String::new();
    if feasible < total {
        let f: Vec<f64> = r
            .per_speed
            .iter()
            .filter(|x| x.feasible)
            .map(|x| x.speed_kmh)
            .collect();
        let what = match r.mission {
            MissionSpec::FixedLeg(_) => "the leg",
            _ => "the mission",
        };
        second.push_str(&format!(
            "{feasible} of {total} speeds can fly {what} on a new pack (feasible {}..{} km/h); ",
            num(f[0]),
            num(f[f.len() - 1])
        ));
    }
    second.push_str(&reading(dod_ref, dod_max));
    second.push('.');
    vec![s, second]
}

/// The answer that leads a fixed-leg history.
pub(crate) fn leg_history(h: &UamHistory) -> Vec<String> {
    let m = &h.mission;
    let mut order: Vec<&UamOutcome> = h.scenarios.iter().map(|s| &s.outcome).collect();
    // Most flights first; ties keep scenario order (stable sort).
    order.sort_by_key(|o| std::cmp::Reverse(o.flights));
    let top = order[0];
    let others: Vec<String> = order[1..]
        .iter()
        .map(|o| format!("{} {}", o.scenario, o.flights))
        .collect();
    let tie = order.get(1).is_some_and(|o| o.flights == top.flights);
    let who = if tie {
        let tied: Vec<&str> = order
            .iter()
            .filter(|o| o.flights == top.flights)
            .map(|o| o.scenario.as_str())
            .collect();
        format!(
            "{} tie at {} flights ({} km): no ranking",
            tied.join(" and "),
            top.flights,
            num(top.distance_km)
        )
    } else {
        format!(
            "{} flies the most: {} flights ({} km){}",
            top.scenario,
            top.flights,
            num(top.distance_km),
            if others.is_empty() {
                String::new()
            } else {
                format!(", against {}", others.join(", "))
            }
        )
    };
    let first = format!(
        "At {} km/h on the {} km leg, {who}. Each flight draws {} Ah at {} C; the DOD grows \
         from {} on the new pack to {} ({}) when its life ends ({}).",
        num(h.speed_kmh),
        num(m.leg_km),
        num(h.charge_ah),
        num(h.c_rate),
        pct(h.first_dod),
        top.last_dod.map_or_else(|| "-".into(), pct),
        top.scenario,
        top.end_reason.as_str(),
    );
    vec![first, format!("{}.", reading(m.dod_ref, m.dod_max))]
}

/// The headline of a full-discharge optimum: the scenario of the most lifetime range or
/// endurance (a tie is said as one).
pub(crate) fn full_discharge_optimum(rows: &[OptimumRow], objective: Objective) -> Vec<String> {
    let key = |r: &OptimumRow| match objective {
        Objective::Endurance => r.total_endurance_h,
        _ => r.total_range_km,
    };
    let Some(best) = rows.iter().max_by(|x, y| key(x).total_cmp(&key(y))) else {
        return Vec::new();
    };
    let tied: Vec<&str> = rows
        .iter()
        .filter(|r| key(r) == key(best) && r.scenario != best.scenario)
        .map(|r| r.scenario.as_str())
        .collect();
    let totals = format!(
        "{} cycles, {} h, {} km",
        best.cycles,
        num(best.total_endurance_h),
        num(best.total_range_km)
    );
    vec![if tied.is_empty() {
        format!(
            "Most lifetime {}: scenario {} at {:.1} km/h ({totals}).",
            objective.as_str(),
            best.scenario,
            best.speed_kmh,
        )
    } else {
        format!(
            "No ranking of the lifetime {}: scenarios {} and {} tie ({totals}).",
            objective.as_str(),
            best.scenario,
            tied.join(", ")
        )
    }]
}

/// Row of the best-speed-per-scenario view.
#[derive(Serialize)]
pub(crate) struct BestRow<'a> {
    scenario: &'a str,
    speed_kmh: f64,
    flights: u64,
    distance_km: f64,
}

impl<'a> From<&'a UamBest> for BestRow<'a> {
    fn from(b: &'a UamBest) -> Self {
        Self {
            scenario: &b.scenario,
            speed_kmh: b.speed_kmh,
            flights: b.flights,
            distance_km: b.distance_km,
        }
    }
}

/// Row of the crossover view: the two speeds as one range.
#[derive(Serialize)]
pub(crate) struct CrossoverRow<'a> {
    between_kmh: String,
    from: &'a str,
    to: &'a str,
}

impl<'a> From<&'a UamCrossover> for CrossoverRow<'a> {
    fn from(c: &'a UamCrossover) -> Self {
        Self {
            between_kmh: format!("{}..{}", num(c.previous_speed_kmh), num(c.speed_kmh)),
            from: &c.from,
            to: &c.to,
        }
    }
}

/// The wide per-speed row: flights per scenario as columns, and why each life ended.
#[derive(Serialize)]
pub(crate) struct WideRow {
    speed_kmh: f64,
    feasible: bool,
    #[serde(flatten)]
    flights: Map<String, Value>,
    best_scenario: String,
    end: String,
}

/// The wide per-speed table of a grid optimum.
pub(crate) fn wide_rows(r: &GridOptimum) -> Vec<WideRow> {
    r.per_speed
        .iter()
        .map(|row| WideRow {
            speed_kmh: row.speed_kmh,
            feasible: row.feasible,
            flights: row
                .scenarios
                .iter()
                .map(|o| (o.scenario.clone(), Value::from(o.flights)))
                .collect(),
            best_scenario: row.best_scenario.clone().unwrap_or_else(|| "-".into()),
            end: row
                .scenarios
                .iter()
                .map(|o| o.end_reason.as_str())
                .collect::<Vec<_>>()
                .join("/"),
        })
        .collect()
}

/// Row of the per-scenario summary of a fixed-leg history.
#[derive(Serialize)]
pub(crate) struct LegSummaryRow<'a> {
    scenario: &'a str,
    speed_kmh: f64,
    flights: u64,
    distance_km: f64,
    end_reason: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    first_dod: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    last_dod: Option<f64>,
}

/// The per-scenario summaries of a fixed-leg history.
pub(crate) fn leg_summaries(h: &UamHistory) -> Vec<LegSummaryRow<'_>> {
    h.scenarios
        .iter()
        .map(|s| LegSummaryRow {
            scenario: &s.outcome.scenario,
            speed_kmh: h.speed_kmh,
            flights: s.outcome.flights,
            distance_km: s.outcome.distance_km,
            end_reason: s.outcome.end_reason.as_str(),
            first_dod: s.outcome.first_dod,
            last_dod: s.outcome.last_dod,
        })
        .collect()
}

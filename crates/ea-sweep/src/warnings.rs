//! The warnings of the studies, worded once: the CLI prints them on stderr (`warning: …`) and in
//! its JSON `warnings`, the Python package returns them in a result's `warnings` list and
//! through `warnings.warn`, with the same text.
//!
//! A warning is an answer that hit a cap, a bound, an extrapolation or a validity envelope
//! (ARCHITECTURE.md, rule 6); the numbers stay as computed.

use ea_model::lifetime::StopReason;

use crate::Error;
use crate::montecarlo::McStats;
use crate::optimize::{Objective, OptimumRow};
use crate::request::Resolved;
use crate::study;
use crate::uam::{UamHistory, UamOptimum};
use ea_model::mission::AnyMission;
use ea_model::params::Scenario;

/// The plausibility and validity-envelope warnings of the request's mission flown at
/// `speeds_kmh` ([`crate::study::plausibility_warnings`] then [`crate::study::envelope_check`]).
///
/// # Errors
/// Invalid speeds or a mission that cannot be built at them.
pub fn study(req: &Resolved, speeds_kmh: &[f64]) -> Result<Vec<String>, Error> {
    let missions = crate::study::missions(&req.scenario, &req.mission, speeds_kmh)?;
    let mut out = crate::study::plausibility_warnings(&req.scenario, &missions, speeds_kmh);
    out.extend(crate::study::envelope_check(
        &req.scenario,
        &req.mission,
        Some(speeds_kmh),
        &req.options,
    )?);
    Ok(out)
}

/// One per full-discharge optimum on a speed bound.
pub fn optima_on_bound(rows: &[OptimumRow], objective: Objective) -> Vec<String> {
    rows.iter()
        .filter(|r| r.at_bound)
        .map(|r| {
            format!(
                "the {} optimum of scenario {} sits on the speed bound {} km/h; widen --speed",
                objective.as_str(),
                r.scenario,
                r.speed_kmh
            )
        })
        .collect()
}

/// Lives of a grid optimum that stopped at the cycle cap (their counts are lower bounds).
pub fn uam_cycle_cap(o: &UamOptimum, max_cycles: u64) -> Option<String> {
    let capped = o
        .per_speed
        .iter()
        .flat_map(|row| &row.scenarios)
        .filter(|s| s.end_reason == StopReason::CycleCap)
        .count();
    study::cycle_cap_warning(
        capped,
        o.per_speed.len() * o.scenario_names.len(),
        max_cycles,
    )
}

pub use crate::words::percent;

/// Draws of a fixed-leg Monte Carlo ([`crate::montecarlo::optimize_uam`]) whose best speed is
/// on the edge of the speeds flown.
pub fn draws_on_grid_edge(stats: &McStats, speeds_kmh: &[f64]) -> Option<String> {
    let p = stats
        .probability("best_on_grid_edge")
        .filter(|&p| p > 0.0)?;
    let (lo, hi) = crate::study::span(speeds_kmh);
    Some(format!(
        "{} of draws found their best speed on the edge of the speeds flown ({}..{} km/h): \
         their optimum may lie outside (widen --draw-window or --speed)",
        percent(p),
        ea_model::error::fmt_short(lo),
        ea_model::error::fmt_short(hi)
    ))
}

/// Draws of a banded sweep ([`crate::sweep_bands::sweep`]) that reached the cycle cap: the
/// largest share over the rows.
pub fn sweep_draws_at_cycle_cap(stats: &McStats, max_cycles: u64) -> Option<String> {
    let worst = stats
        .layout
        .events
        .iter()
        .filter(|e| e.starts_with("cycle_cap:"))
        .filter_map(|e| stats.probability(e))
        .fold(0.0_f64, f64::max);
    (worst > 0.0).then(|| {
        format!(
            "up to {} of draws of a row reached the cycle cap ({max_cycles} flights, \
             --max-cycles): their cycles and totals are lower bounds",
            percent(worst)
        )
    })
}

/// Draws of a segments lifetime Monte Carlo ([`crate::montecarlo::segments_lifetimes`]) whose new
/// pack cannot fly the first flight: they are left out of the bands.
pub fn segments_infeasible_draws(stats: &McStats) -> Option<String> {
    let p = stats.probability("infeasible").filter(|&p| p > 0.0)?;
    Some(format!(
        "{} of the draws cannot fly the first flight on a new pack; their numbers are left out \
         of the bands",
        percent(p)
    ))
}

/// The warnings of a fixed-leg history ([`crate::uam::uam_history`]) from what it already
/// holds (the leg's C-rate, each life's flights and first DOD): plausibility at its speed and
/// each block's validity envelope. Nothing is flown or built again.
pub fn uam_history_warnings(scenario: &Scenario, h: &UamHistory) -> Vec<String> {
    let mut out = study::plausibility_warnings_at(scenario, &[(h.speed_kmh, h.c_rate)]);
    let samples: Vec<study::EnvelopeSample> = h
        .scenarios
        .iter()
        .enumerate()
        .filter(|(_, s)| s.outcome.feasible())
        .map(|(fi, s)| study::EnvelopeSample {
            fade: fi,
            flights: Some(s.outcome.flights as f64),
            c_rate: Some(h.c_rate),
            first_dod: s.outcome.first_dod,
        })
        .collect();
    out.extend(study::envelope_warnings_of(
        &scenario.fades,
        "lives",
        &samples,
    ));
    out
}

/// The warnings of the answer of [`crate::uam::optimize_uam`], its best speed: plausibility
/// and each block's validity envelope from the lives the study flew there (flights and first
/// DOD of its row). Only the leg's C-rate is not in the result: the one mission at that speed
/// is built for it (one march with a pack; no life is flown again).
///
/// # Errors
/// The mission cannot be built (it was, for the study).
pub fn uam_optimum_warnings(scenario: &Scenario, r: &UamOptimum) -> Result<Vec<String>, Error> {
    let v = r.best.speed_kmh;
    let leg = study::missions(scenario, &r.mission, &[v])?;
    let c = leg.first().map_or(f64::NAN, AnyMission::c_rate);
    let mut out = study::plausibility_warnings_at(scenario, &[(v, c)]);
    if let Some(row) = r.per_speed.iter().find(|row| row.speed_kmh == v) {
        let samples: Vec<study::EnvelopeSample> = row
            .scenarios
            .iter()
            .enumerate()
            .filter(|(_, o)| o.feasible())
            .map(|(fi, o)| study::EnvelopeSample {
                fade: fi,
                flights: Some(o.flights as f64),
                c_rate: Some(c),
                first_dod: o.first_dod,
            })
            .collect();
        out.extend(study::envelope_warnings_of(
            &scenario.fades,
            "lives",
            &samples,
        ));
    }
    Ok(out)
}

/// The warnings of a mission's charge (`[mission.charge]`, issue 20): a charge time that cannot
/// be computed (no resistance) or is uncalibrated (the DC `cell_resistance_ohm` standing in for
/// `charge_resistance_ohm`); per fade law, a law without a charge term (the charge rate then
/// does not change its fade) and a charge rate outside the rates its term was fitted on (an
/// extrapolation). None without a charge.
pub fn charge_warnings(
    scenario: &Scenario,
    mission: &ea_model::mission::MissionSpec,
) -> Vec<String> {
    let Some(c) = mission.charge() else {
        return Vec::new();
    };
    let rate = ea_model::error::fmt_short(c.c_rate);
    let mut out = Vec::new();
    if scenario.pack.is_none() {
        // No cell curve: the window is to_soc alone and the time cannot be computed (the
        // full-discharge and fixed-leg missions accept a charge without a pack; ea_model::mission).
        out.push(format!(
            "no charge time (charge_min) and no CV window: the nominal-voltage battery (no \
             [pack]) has no rest-voltage curve or charge resistance, so cv_voltage_v = {} V is \
             read as a full charge and only to_soc = {} narrows the window (add a [pack] with a \
             cell file, full_voltage_v and charge_resistance_ohm to model both)",
            ea_model::error::fmt_short(c.cv_voltage_v),
            ea_model::error::fmt_short(c.to_soc.unwrap_or(1.0))
        ));
    }
    if let Some(pack) = &scenario.pack {
        if pack.charge_resistance_ohm().is_none() {
            out.push(
                "no charge time (charge_min): the pack states neither charge_resistance_ohm nor \
                 cell_resistance_ohm, the charge model's one parameter"
                    .to_string(),
            );
        } else if !pack.charge_resistance_stated() {
            out.push(format!(
                "the charge time (charge_min) takes the pack's cell_resistance_ohm = {} ohm as \
                 its charge resistance: a DC resistance, not fitted to charges, so the time is \
                 uncalibrated (set [pack] charge_resistance_ohm, e.g. from eaplan charge fit)",
                ea_model::error::fmt_short(pack.cell_resistance_ohm().unwrap_or(f64::NAN))
            ));
        }
    }
    out.extend(scenario.fades.iter().filter_map(|f| match &f.charge {
        None => Some(format!(
            "fade law \"{}\" has no charge term ([[fade]] charge = {{ k, c_ref }}): the \
                 {rate}C charge sets the energy window but does not change its fade",
            f.name
        )),
        Some(term) if !term.covers(c.c_rate) => {
            let [lo, hi] = term.seen.unwrap_or([c.c_rate, c.c_rate]);
            Some(format!(
                "the {rate}C charge is outside the charge rates fade law \"{}\"'s charge \
                     term was fitted on ({}C to {}C): its factor (c_rate / c_ref)^k = {} is an \
                     extrapolation",
                f.name,
                ea_model::error::fmt_short(lo),
                ea_model::error::fmt_short(hi),
                ea_model::error::fmt_short(term.factor(c.c_rate))
            ))
        }
        Some(_) => None,
    }));
    out
}

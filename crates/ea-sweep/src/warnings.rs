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
use crate::uam::UamOptimum;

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

/// Lives of a fixed-leg optimum that stopped at the cycle cap (their counts are lower bounds).
pub fn uam_cycle_cap(o: &UamOptimum, max_cycles: u64) -> Option<String> {
    let capped = o
        .per_speed
        .iter()
        .flat_map(|row| &row.scenarios)
        .filter(|s| s.end_reason == StopReason::CycleCap)
        .count();
    (capped > 0).then(|| {
        format!(
            "{capped} of {} lives stopped at the cycle cap of {max_cycles} before end of life; \
             their flight counts are lower bounds (raise --max-cycles)",
            o.per_speed.len() * o.scenario_names.len()
        )
    })
}

/// A whole percentage, `37 %`.
pub fn percent(p: f64) -> String {
    format!("{:.0} %", 100.0 * p)
}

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

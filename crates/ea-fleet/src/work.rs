//! The work a fleet run implies, refused up front beyond [`MAX_WORK`] (audit 2, G6).
//!
//! A run's work is counted in *flight-equivalents*: one flight of a nominal-voltage fixed leg
//! flown in the vector lanes is 1, and every other piece of work is weighed by what it costs on
//! the same machine:
//!
//! ```text
//! W = Σ_groups tails · ( flying days · Σ_slots w(leg)  +  days · W_TAIL_DAY )
//! ```
//!
//! | work | weight | measured (2-core machine under load, release build) |
//! |---|---|---|
//! | a nominal fixed-leg flight in the vector lanes (a segment route without a pack too) | [`W_LANE_FLIGHT`] = 1 | 100,006 tails × 1 year: 2.19·10⁸ flights in 7.0 s, 32 ns |
//! | a nominal flight in the `Life` store (schedules too long for the lanes, shelf-aged spares) | [`W_LIFE_FLIGHT`] = 2 | 10,000 tails on a hover route: 42 ns |
//! | a fixed leg of a voltage-aware pack | [`W_PACK_LEG`] = 10 | 1,006 tails × 2 years: 2.3·10⁶ flights in 0.64 s, 280 ns |
//! | a segment flight of a pack computed by quadrature | [`W_QUADRATURE`] = 500 | VAH01, one tail × 1000 a day: 14 µs |
//! | one step of a segment flight marched step by step | [`W_MARCH_STEP`] = 5 | VAH01 at 2 s steps (490 per flight): 74 µs a flight |
//! | a day of a tail (calendar fade, books) | [`W_TAIL_DAY`] = 0.5 | 100,001 tails × 10 years, none flying: 10 ns |
//!
//! A plain simulation is refused when `W > MAX_WORK`; `--draws N` when `W·(N + 1)` is (the
//! nominal run and N draws); `fleet optimize` when `W` times its fewest evaluations (the file,
//! one pass over every flown route's speed grid and every group's candidate batteries) is; a
//! spares search when `W` times its first two evaluations of `N` draws is. [`MAX_WORK`] = 10¹⁰
//! is about five minutes of the slowest work above on that machine under load, 1.5 minutes
//! without (10⁶ tails × 1 year of the `fleet init` schedule, 2.4·10⁹, ran in 23 s and 650 MB);
//! accepted runs that last show their progress.

use crate::Error;
use crate::spec::Plan;
use ea_model::lifetime::packs::flies;
use ea_model::mission::AnyMission;

/// Most flight-equivalents one request may imply (module docs).
pub const MAX_WORK: f64 = 1e10;
/// Weight of a nominal fixed-leg flight in the vector lanes (the unit).
pub const W_LANE_FLIGHT: f64 = 1.0;
/// Weight of a nominal-voltage flight in the `Life` store.
pub const W_LIFE_FLIGHT: f64 = 2.0;
/// Weight of a fixed-leg flight of a voltage-aware pack.
pub const W_PACK_LEG: f64 = 10.0;
/// Weight of a segment flight of a voltage-aware pack computed by quadrature.
pub const W_QUADRATURE: f64 = 500.0;
/// Weight of one step of a segment flight marched step by step.
pub const W_MARCH_STEP: f64 = 5.0;
/// Weight of one day of one tail.
pub const W_TAIL_DAY: f64 = 0.5;

/// The work of one simulation of `plan`, flight-equivalents.
pub(crate) fn of_plan(plan: &Plan) -> f64 {
    plan.groups
        .iter()
        .map(|g| {
            let flying = (1..=plan.days)
                .filter(|&d| flies(g.days_per_week, d))
                .count() as f64;
            let lanes = crate::sim::flies_in_lanes(g, plan);
            let day: f64 = g
                .slots
                .iter()
                .map(|&s| weight(&g.legs[s], lanes, plan.pack_steps_per_hour))
                .sum();
            f64::from(g.tails) * (flying * day + f64::from(plan.days) * W_TAIL_DAY)
        })
        .sum()
}

/// The weight of one flight of `leg` (module docs).
fn weight(leg: &AnyMission, lanes: bool, steps_per_hour: Option<u32>) -> f64 {
    match leg {
        AnyMission::NominalLeg(_) if lanes => W_LANE_FLIGHT,
        AnyMission::PackLeg(_) => W_PACK_LEG,
        AnyMission::Segments(m) => match steps_per_hour {
            None if lanes => W_LANE_FLIGHT,
            None => W_LIFE_FLIGHT,
            Some(_) if m.uses_quadrature() => W_QUADRATURE,
            Some(n) => (W_MARCH_STEP * m.duration_s() * f64::from(n) / 3600.0).max(W_LIFE_FLIGHT),
        },
        _ => W_LIFE_FLIGHT,
    }
}

/// `Ok` when `runs` fleet simulations of `per_run` flight-equivalents each (`what` says which
/// runs, e.g. `"(1000 draws + the nominal run)"`) are within [`MAX_WORK`], else bad input
/// stating the estimate and the limit.
pub(crate) fn check(per_run: f64, runs: f64, what: &str) -> Result<(), Error> {
    let work = per_run * runs;
    if work <= MAX_WORK {
        return Ok(());
    }
    let how = if runs == 1.0 {
        "one fleet simulation".to_string()
    } else {
        format!("{} per fleet simulation × {what}", sci(per_run))
    };
    Err(Error::Invalid {
        field: "fleet".into(),
        message: format!(
            "the run implies about {} flight-equivalents of work ({how}), above the limit of \
             {}: refused before it starts (a nominal fixed-leg flight is 1, a tail-day {}, a \
             marched segment flight about {}); fewer tails, years or flights a day{}",
            sci(work),
            sci(MAX_WORK),
            W_TAIL_DAY,
            W_QUADRATURE,
            if what.contains("draws") {
                ", or fewer draws"
            } else {
                ""
            }
        ),
    })
}

/// `2.4e12`: two significant digits.
fn sci(x: f64) -> String {
    let s = format!("{x:.1e}");
    s.replace(".0e", "e")
}

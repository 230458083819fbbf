//! # ea-fleet — fleet battery planning for electric aircraft
//!
//! How many packs does an operator buy over the next years and when, how many spares keep every
//! aircraft flying, what does a flight-km cost once battery wear is counted, and at which cruise
//! speed and with which battery should each route be flown? [`simulate`] answers the first
//! three for a fleet file ([`FleetSpec`]); [`optimize()`] the last.
//!
//! # The rules (the contract of [`simulate`])
//!
//! 1. Days `d = 1 … 365·years`. A tail flies on day `d` when `(d−1) mod 7 < days_per_week`.
//!    Tails are taken in file order (groups in order, tails 1…n within a group); a tail's
//!    flights of a day in the listed order (all `per_day` flights of the first entry, then the
//!    next).
//! 2. Each flight is the fixed-leg flight of `--mission uam` for that route (same physics, same
//!    DOD and stress rules, nominal voltage or the pack march; [`spec::route_mission`]): charge
//!    `q`, `DOD = q/Q`, fade stress `(I/I_1C)·DOD/DOD_ref` (times the battery's charge term
//!    `(c_rate/c_ref)^k` at the rate the route charges the pack, when both are stated:
//!    [`turnaround`], "Charge wear"), capacity fade of the pack's law at
//!    the pack's own flight count (1 for its first flight). Every flight is one
//!    [`ea_model::lifetime::Life::step`], the engine's single step function, under
//!    [`Engine::Exact`] (`--exact`); by default ([`Engine::Jumps`]) the vector lanes jump the
//!    stretches of days in which no pack can stop, every pack ending for the same reason and
//!    each retired pack's life within ±1 flight of the exact engine's (the bound, its reason
//!    and its tests: [`Engine`]). With the mass
//!    split (`[aircraft] operating_mass_kg`, [`products`]) a group's aircraft flies at
//!    `operating_mass_kg` + the pack mass of its battery type.
//! 3. Calendar fade: at the end of every day, a pack in service loses
//!    `Q0·a·(√d_p − √(d_p − 1))`, `a` = the battery's `calendar_per_sqrt_day`, `d_p` = days it
//!    has been in service including this one (the day it is installed counts as its day 1;
//!    days the tail does not fly count). On the shelf a pack ages by `[spares]
//!    shelf_fade_per_year = s` (fraction of capacity per 365 days, default 0: **packs on the
//!    shelf do not age**): a pack that went on the shelf on day `d_s` (day 1 for the initial
//!    spares, its arrival day for an order) and is installed on day `d` enters service at SOH
//!    `max(0, 1 − s·(d − d_s)/365)` (linear, the storage rating of a data sheet; its in-service
//!    calendar clock starts at installation as above). The shelf is used first in, first out.
//!    A pack that arrives for a grounded tail never waits. A shelf-aged pack below the retirement
//!    limit retires unflown by rule 4 (its 0 flights in the pack rows, its own order by rule 5).
//! 4. Before each flight, a pack whose SOH is below the battery's `eol_soh`, or which would need
//!    more than `dod_max` for this flight, retires (`end_reason` `eol` or `dod-limit`). The tail
//!    takes a spare at once if the shelf has one; otherwise it is grounded, and its flights are
//!    lost until a pack arrives.
//! 5. Spares follow a base-stock rule, one pool per pack type (a battery name with its
//!    capacity). `[spares] policy = "on-retirement"` (the default): every retirement orders
//!    one new pack of its type, which arrives at the start of day `d + lead_time_days`
//!    (`lead_time_days = 0`: at once). `policy = "forecast"`: at the end of every block of
//!    [`sim::BLOCK_DAYS`] days (but the last), each pack in service whose replacement is not on
//!    order yet forecasts its end of life by extrapolating its own loss to date linearly in its
//!    days in service (`1 − SOH` over `d` days: `d·(SOH − limit)/(1 − SOH)` days left, `limit`
//!    the group's `eol_soh`, or the SOH at which a route's first-flight charge needs more than
//!    `dod_max`); when that falls within `lead_time_days + margin_days`, it orders its
//!    replacement then (arriving `lead_time_days` later, to the pool like any order). When
//!    such a pack retires it orders nothing; a retirement not foreseen orders one, as
//!    on-retirement. The linear extrapolation foresees a concave fade (sqrt) early and a knee
//!    (sqrt-exp) late: `margin_days` widens the window. Orders ahead of packs still in
//!    service at the end are packs bought beyond on-retirement's (on the shelf or on order
//!    there, at full residual value). Arriving packs go first to grounded tails of that type,
//!    first come first served (by day, then tail order), then to the shelf. Without
//!    `[spares]` a new pack is there the moment it is needed.
//!    `[spares] max_orders_per_year = N` (optional, per pack type): at most `N` orders are
//!    placed in each 365-day year (the day-1 purchases and a later group's first packs are not
//!    orders); an order beyond it waits, oldest first, and is placed on the first day of the
//!    next year with room (arriving `lead_time_days` later, to a grounded tail before the
//!    shelf even without a lead time), and it is booked and paid in the year it is placed. An
//!    order still waiting at the end is neither bought nor counted in the residual value; a
//!    binding cap warns ([`warnings::orders_capped`]). A cap that never binds changes nothing,
//!    and a cap never lowers the flights lost of a fleet without pack-to-pack variation (both
//!    tested).
//! 6. Money: packs bought = initial packs (one per tail, bought the day its group enters
//!    service: `[[group]] in_service_from_year`, default year 1) + initial spares (per pack
//!    type, day 1) + orders placed in the horizon. Pack price = the battery type's `pack_usd`,
//!    else its `usd_per_kwh` (default `[cost] pack_usd_per_kwh`) `× capacity_ah × voltage_v /
//!    1000` ([`products`]). Energy of a flight = `q·U/charge_efficiency` (`U` the nominal
//!    voltage). Cost = packs × price + replacements × swap + energy × tariff + flight hours ×
//!    hourly + flights lost × `lost_flight_usd` (default 0: the cost of today, bit for bit).
//!    Spares are capital: bought when ordered, credited at the end. Residual value at the end
//!    (by SOH, linear): for each pack in service, price × max(0, (SOH − eol)/(1 − eol)) (a new
//!    pack is worth its price, one at the end of its life nothing), plus packs on order at full
//!    price and packs on the shelf by the same rule at their shelf-aged SOH at the end (rule 3;
//!    full price without shelf fade). Cost per flight = (cost − residual) / flights flown, cost per
//!    flight-hour = (cost − residual) / flight hours: always reported.
//!    Cost per km = (cost − residual) / km flown, reported only when the fleet flies a
//!    distance: a fleet whose routes are all power segments without a cruise distance flies
//!    0 km, its cost per km is undefined, and it is left out of the report (JSON: no
//!    `cost_per_km_usd` key) with a warning that names the routes ([`warnings::no_distance`]);
//!    never 0, never infinite. `fleet optimize` minimises the cost per km, so it refuses such a
//!    fleet.
//! 7. Money over time, at `[cost] discount_rate = r` per year (default 0): the purchases of a
//!    year's first day (initial packs and spares) are paid at `t = y − 1` years, every other
//!    cost of year `y` at its end, `t = y`; the residual value is received at the end of the
//!    horizon. NPV = Σ cost·(1 + r)^−t − residual·(1 + r)^−years; the annualised cost is the
//!    constant yearly payment of the same NPV, `NPV·r/(1 − (1 + r)^−years)` (`NPV/years` at
//!    `r = 0`), and the annualised cost per km is that over the mean km a year. At `r = 0` the
//!    NPV is `cost − residual` and the annualised cost per km the cost per km (to rounding).
//!    The year rows ([`report::YearRow`]) give the books: orders (year 1 with the day-1
//!    purchases), deliveries, installs (`replacements`), retirements, capex, opex, the lost
//!    flights' cost and the discounted cost; the group and route rows split the money by the
//!    rules of [`report::GroupRow`] and [`report::RouteRow`].
//!
//! Pack-to-pack variation: `[[group]] alpha_spread = σ` multiplies every α of each new pack by
//! the log-normal factor `exp(σ z)` (median 1), `z` a standard normal drawn from the
//! counter-based generator of the Monte Carlo draws, [`ea_model::uncertainty::DrawRng`], keyed
//! by (`[fleet] seed`, tail, pack ordinal on that tail) and draw 0 ([`sim::pack_normal`]), so
//! the result does not depend on thread count.
//!
//! Outputs are aggregates only (per fleet, year, pack and tail; no per-flight storage): see
//! [`report`]. A value that does not exist is `None` (JSON `null`, CSV empty, Python NaN), never
//! 0: a pack's `retired_day` while it is still in service at the end of the horizon, the mean
//! pack life (which counts the packs that retired in the horizon) when none did (with a
//! warning, [`warnings::no_retirement`]), a year's SOH when no tail has a pack in service.
//!
//! # Method
//! See [`sim`] for how the fleet is flown in parallel and the pool resolved in order, and
//! [`optimize`](mod@optimize) for the speed and battery search.

pub mod answer;
pub mod calendar;
pub mod charge_rates;
pub mod chargers;
pub mod compare;
pub mod document;
pub mod montecarlo;
pub mod optimize;
pub mod options;
pub mod products;
pub mod report;
pub mod sim;
pub mod spec;
pub mod timeline;
pub mod turnaround;
pub mod update;
pub mod warnings;
pub mod work;

pub use optimize::{
    FleetOptimum, GroupChoice, OptimizeOptions, RouteChoice, SparesChoice, optimize,
};
pub use report::FleetReport;
pub use spec::FleetSpec;
pub use spec::{Engine, Policy};

use ea_model::ModelError;
pub use ea_sweep::ErrorKind;

/// Everything that can go wrong in a fleet study.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A fleet file problem, located: `file:line:column: message`.
    #[error(transparent)]
    Config(#[from] ea_sweep::ConfigError),
    /// An unphysical parameter.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A malformed request or a limit exceeded.
    #[error("invalid {field}: {message}")]
    Invalid {
        /// The field or argument.
        field: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// A failure of the sweep layer (cell files).
    #[error(transparent)]
    Sweep(#[from] ea_sweep::Error),
    /// A bad data file (the checks of `fleet update`), located `file:line: column c: …`.
    #[error(transparent)]
    Io(#[from] ea_io::Error),
    /// A valid request that the fleet cannot fly (e.g. no speed of the range searched flies a
    /// route within `dod_max`): exit 3 in the CLI.
    #[error("{message}")]
    Infeasible {
        /// What cannot be flown, and the closest the request came.
        message: String,
    },
    /// The optimiser failed.
    #[error("optimiser failed: {0}")]
    Optimizer(String),
    /// A bug.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// The class of this error, as [`ea_sweep::Error::kind`]: what a front end maps to its exit
    /// code or exception (bad input exit 2, infeasible exit 3, a bug exit 1, interrupted exit
    /// 130), never re-wording the message.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Sweep(e) => e.kind(),
            Error::Infeasible { .. } => ErrorKind::Infeasible,
            Error::Optimizer(_) | Error::Internal(_) => ErrorKind::Internal,
            Error::Config(_) | Error::Model(_) | Error::Invalid { .. } | Error::Io(_) => {
                ErrorKind::BadInput
            }
        }
    }

    /// Whether the error is bad input ([`ErrorKind::BadInput`]).
    ///
    /// Deprecated: use [`Error::kind`], which also tells an infeasible request and an
    /// interrupted run apart. (Not marked `#[deprecated]` while `py/src/lib.rs` still calls it:
    /// the workspace builds with `-D warnings`.)
    pub fn is_usage(&self) -> bool {
        self.kind() == ErrorKind::BadInput
    }
}

/// Simulates the fleet of `spec` by the rules above.
///
/// # Errors
/// An invalid spec (see [`FleetSpec::from_toml`]), more work than [`work::MAX_WORK`]
/// (refused before the run starts), or more than [`sim::MAX_PACKS`] packs.
pub fn simulate(spec: &FleetSpec) -> Result<FleetReport, Error> {
    simulate_with_progress(spec, &ea_sweep::montecarlo::Silent)
}

/// [`simulate`], reporting the days simulated to `progress` after every block of
/// [`sim::BLOCK_DAYS`] days (the total is [`FleetSpec::days`]) and stopping with
/// `Error::Sweep(ea_sweep::Error::Interrupted)` when it is cancelled.
///
/// # Errors
/// As [`simulate`], or an interrupted run.
pub fn simulate_with_progress(
    spec: &FleetSpec,
    progress: &dyn ea_sweep::montecarlo::Progress,
) -> Result<FleetReport, Error> {
    let plan = spec.plan(None)?;
    let w = work::of_plan(&plan);
    work::check(w, 1.0, "")?;
    sim::run_capped(&plan, sim::MAX_PACKS, false, progress)
}

/// The work one simulation of `spec` implies, flight-equivalents ([`work`]).
///
/// # Errors
/// An invalid spec.
pub fn work_estimate(spec: &FleetSpec) -> Result<f64, Error> {
    Ok(work::of_plan(&spec.plan(None)?))
}

/// [`simulate`] with a lower bound on pack rows than [`sim::MAX_PACKS`] (for tests of the
/// refusal).
#[doc(hidden)]
pub fn simulate_with_pack_cap(spec: &FleetSpec, max_packs: usize) -> Result<FleetReport, Error> {
    let plan = spec.plan(None)?;
    sim::run_capped(&plan, max_packs, false, &ea_sweep::montecarlo::Silent)
}

/// [`simulate`] with every group's packs flown one [`ea_model::lifetime::Life`] per tail,
/// never in the vector lanes (for tests that hold the two stores equal; the Life store
/// steps every flight whatever [`FleetSpec::engine`] says).
#[doc(hidden)]
pub fn simulate_with_lives(spec: &FleetSpec) -> Result<FleetReport, Error> {
    let plan = spec.plan(None)?;
    sim::run_capped(&plan, sim::MAX_PACKS, true, &ea_sweep::montecarlo::Silent)
}

/// A commented example fleet file that [`FleetSpec::from_toml`] accepts (`eaplan fleet init`).
pub const EXAMPLE_TOML: &str = include_str!("example.toml");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_error_has_the_class_its_front_ends_map() {
        let cases = [
            (
                Error::Config(ea_sweep::ConfigError::at("f.toml", "", None, "x".into())),
                ErrorKind::BadInput,
            ),
            (
                Error::Invalid {
                    field: "fleet".into(),
                    message: "x".into(),
                },
                ErrorKind::BadInput,
            ),
            (
                Error::Model(ea_model::error::positive("x", -1.0, "").unwrap_err()),
                ErrorKind::BadInput,
            ),
            (
                Error::Sweep(ea_sweep::Error::Interrupted),
                ErrorKind::Interrupted,
            ),
            (
                Error::Sweep(ea_sweep::Error::FirstFlight {
                    message: "x".into(),
                }),
                ErrorKind::Infeasible,
            ),
            (
                Error::Infeasible {
                    message: "x".into(),
                },
                ErrorKind::Infeasible,
            ),
            (
                Error::Io(ea_io::input_err("k.csv", Some(2), None, "x".into())),
                ErrorKind::BadInput,
            ),
            (Error::Optimizer("x".into()), ErrorKind::Internal),
            (Error::Internal("x".into()), ErrorKind::Internal),
        ];
        for (e, kind) in cases {
            assert_eq!(e.kind(), kind, "{e}");
            assert_eq!(e.is_usage(), kind == ErrorKind::BadInput, "{e}");
        }
    }
}

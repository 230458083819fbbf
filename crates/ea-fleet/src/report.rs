//! What [`crate::simulate`] returns: per-fleet, per-year, per-pack and per-tail aggregates
//! (no per-flight storage), units in the field names.

use serde::Serialize;

/// The answer in numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Tails (aircraft) in the fleet.
    pub tails: u64,
    /// Days simulated (365 × years).
    pub days: u32,
    /// Flights flown.
    pub flights: u64,
    /// Scheduled flights not flown: the tail had no pack (stock-out), or its base's chargers
    /// dropped them ([`crate::chargers`]).
    pub flights_lost: u64,
    /// Distance flown, km.
    pub distance_km: f64,
    /// Time in the air, h.
    pub flight_hours: f64,
    /// Packs bought: one per tail at day 1, the initial spares of every pack type, and one per
    /// retirement in the horizon.
    pub packs_bought: u64,
    /// Packs installed on a tail after its first (swaps done).
    pub replacements: u64,
    /// Energy bought at the charger, kWh (`q·U/charge_efficiency`).
    pub energy_kwh: f64,
    /// Total cost, USD (packs + swaps + energy + flight hours + lost flights), undiscounted.
    pub cost_usd: f64,
    /// Flights lost × `[cost] lost_flight_usd`, USD (part of `cost_usd`; 0 by default).
    pub lost_usd: f64,
    /// Value left at the end, USD: packs in service at `price·max(0, (SOH−eol)/(1−eol))`, packs
    /// on the shelf or on order at full price.
    pub residual_value_usd: f64,
    /// `(cost − residual) / distance`, USD/km; `None` (no JSON key, a warning instead) when
    /// the fleet flies 0 km (crate docs, rule 6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cost_per_km_usd: Option<f64>,
    /// `(cost − residual) / flights`, USD per flight.
    pub cost_per_flight_usd: f64,
    /// `(cost − residual) / flight hours`, USD per flight-hour.
    pub cost_per_flight_hour_usd: f64,
    /// Net present value of the plan, USD: every year's cost discounted at `[cost]
    /// discount_rate` (day-1 purchases at t = 0, the rest of year `y` at the end of year `y`),
    /// less the residual value discounted from the end of the horizon. Equal to `cost_usd −
    /// residual_value_usd` (to rounding) at `discount_rate = 0`.
    pub npv_usd: f64,
    /// The constant yearly payment with the same NPV over the horizon, USD per year:
    /// `npv · r / (1 − (1 + r)^−years)` (`npv / years` at `r = 0`).
    pub annualised_cost_usd: f64,
    /// `annualised_cost_usd` over the mean km flown per year, USD/km; `None` (no JSON key) when
    /// the fleet flies 0 km. At `r = 0` it equals `cost_per_km_usd` (to rounding).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub annualised_cost_per_km_usd: Option<f64>,
    /// Mean flights of the packs that retired in the horizon; `None` (JSON `null`, CSV empty,
    /// Python NaN) when none did: the mean of no pack is undefined, never 0.
    pub mean_pack_flights: Option<f64>,
    /// Mean days from installation to retirement of the packs that retired; `None` when none
    /// did.
    pub mean_pack_days: Option<f64>,
}

/// The cost split (sums to `cost_usd`), USD.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CostSplit {
    /// Packs bought × price.
    pub battery_usd: f64,
    /// Energy × tariff.
    pub energy_usd: f64,
    /// Flight hours × hourly cost.
    pub time_usd: f64,
    /// Replacements × swap cost.
    pub swaps_usd: f64,
    /// Flights lost × `lost_flight_usd`.
    pub lost_usd: f64,
    /// Residual value credited at the end.
    pub residual_value_usd: f64,
}

/// One 365-day year.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct YearRow {
    /// Year, from 1.
    pub year: u32,
    /// Flights flown.
    pub flights: u64,
    /// Flights lost to stock-outs and to a base's chargers ([`crate::chargers`]).
    pub flights_lost: u64,
    /// Distance, km.
    pub distance_km: f64,
    /// Packs installed after the first, this year (the installs; the same as `installs`).
    pub replacements: u64,
    /// Packs ordered this year (year 1: one per tail and the initial spares of every pack type,
    /// bought at day 1; then the orders of the procurement policy).
    pub orders: u64,
    /// Packs delivered this year (year 1: those of day 1; an order arrives `lead_time_days`
    /// after it is placed, and one due after the horizon is on order at the end).
    pub deliveries: u64,
    /// Packs retired this year.
    pub retirements: u64,
    /// Mean SOH at the end of the year over the tails with a pack in service; `None` (JSON
    /// `null`, CSV empty) when no tail has one.
    pub mean_soh_end: Option<f64>,
    /// Lowest SOH at the end of the year over the tails with a pack in service; `None` when
    /// no tail has one.
    pub min_soh_end: Option<f64>,
    /// Packs ordered this year × their price, USD.
    pub capex_usd: f64,
    /// Swaps, energy and flight hours of this year, USD.
    pub opex_usd: f64,
    /// Flights lost this year × `lost_flight_usd`, USD.
    pub lost_usd: f64,
    /// Cost booked this year, USD: `capex + opex + lost` (the initial packs and spares in year 1).
    pub cost_usd: f64,
    /// This year's cost discounted to day 1 at `[cost] discount_rate`, USD (day-1 purchases
    /// at t = 0, the rest at the end of the year); equal to `cost_usd` at rate 0.
    pub discounted_cost_usd: f64,
    /// Packs installed after the first, this year (the name for `replacements`).
    pub installs: u64,
    /// Flights lost to stock-outs and to a base's chargers (the name for `flights_lost`).
    pub lost_flights: u64,
}

/// One group over the whole horizon (`fleet simulate --table groups`). Its money: its own
/// packs (one per tail and one per retirement of its tails), swaps, energy, flight hours and
/// lost flights; the initial spares of a pack type, and the value of that type's packs on the
/// shelf or on order at the end, are shared among the groups of that type by their tails.
/// The rows add up to the fleet's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupRow {
    /// Group name.
    pub group: String,
    /// Its battery: a `[[battery_type]]` or `[[fade]]` name.
    pub battery: String,
    /// Tails.
    pub tails: u32,
    /// Flights flown.
    pub flights: u64,
    /// Flights lost to stock-outs and to a base's chargers ([`crate::chargers`]).
    pub flights_lost: u64,
    /// Distance, km.
    pub distance_km: f64,
    /// Time in the air, h.
    pub flight_hours: f64,
    /// Packs bought for its tails (initial packs and one per retirement), without spares.
    pub packs_bought: u64,
    /// Its cost, USD (rule above).
    pub cost_usd: f64,
    /// Its residual value, USD.
    pub residual_value_usd: f64,
    /// `(cost − residual) / km`, USD/km; `None` when it flies 0 km.
    pub cost_per_km_usd: Option<f64>,
    /// `(cost − residual) / flights`, USD; `None` when it flies none.
    pub cost_per_flight_usd: Option<f64>,
    /// `(cost − residual) / flight hours`, USD/h; `None` when it flies none.
    pub cost_per_flight_hour_usd: Option<f64>,
}

/// One route over the whole horizon, summed over the groups that fly it (`fleet simulate
/// --table routes`). Flights are counted per route; a group's flight hours, km and energy go
/// to its routes by their flights × each flight's first-flight duration, distance and charge
/// (exact for every mission whose flights do not change with age, i.e. all but
/// voltage-aware packs, whose totals are kept); the group's pack, swap and lost-flight money
/// less its residual value ([`GroupRow`]) goes to its routes by their share of its charge
/// throughput (flights × charge per flight), the driver of wear. The rows add up to the
/// fleet's summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RouteRow {
    /// Route name.
    pub route: String,
    /// Flights flown.
    pub flights: u64,
    /// Distance, km.
    pub distance_km: f64,
    /// Time in the air, h.
    pub flight_hours: f64,
    /// Energy bought at the charger, kWh.
    pub energy_kwh: f64,
    /// Its cost less its share of residual value, USD (rule above).
    pub net_cost_usd: f64,
    /// `net cost / km`, USD/km; `None` when it flies 0 km (power segments only).
    pub cost_per_km_usd: Option<f64>,
    /// `net cost / flights`, USD; `None` when no flight of it is flown.
    pub cost_per_flight_usd: Option<f64>,
    /// `net cost / flight hours`, USD/h; `None` when no flight of it is flown.
    pub cost_per_flight_hour_usd: Option<f64>,
}

/// One pack's life on one tail.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PackRow {
    /// `<tail>#<n>`: the n-th pack installed on that tail.
    pub pack: String,
    /// The tail it flew on.
    pub tail: String,
    /// Day it was installed (1 for the initial packs).
    pub installed_day: u32,
    /// Day it retired (before a flight of that day); `None` (JSON `null`) only for a pack still
    /// in service at the end of the horizon.
    pub retired_day: Option<u32>,
    /// Flights it flew.
    pub flights: u64,
    /// `eol`, `dod-limit` or `in-service`.
    pub end_reason: &'static str,
    /// SOH when it retired, or at the end of the horizon.
    pub final_soh: f64,
    /// Its SOH when it was installed: 1, or less for a spare that aged on the shelf
    /// (`[spares] shelf_fade_per_year`, crate docs rule 3).
    pub installed_soh: f64,
}

/// One tail.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TailRow {
    /// `<group>-<n>`.
    pub tail: String,
    /// Its group.
    pub group: String,
    /// Flights flown.
    pub flights: u64,
    /// Flights lost to stock-outs and to a base's chargers ([`crate::chargers`]).
    pub flights_lost: u64,
    /// Packs installed after the first.
    pub replacements: u64,
    /// SOH of the pack in service at the end (of its last pack when grounded at the end).
    pub final_soh: f64,
}

/// SOH of one group at one day (for the plot).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SohSample {
    /// Group name.
    pub group: String,
    /// Day (end of).
    pub day: u32,
    /// Median SOH over the group's tails with a pack in service.
    pub median_soh: f64,
    /// Lowest.
    pub min_soh: f64,
    /// Highest.
    pub max_soh: f64,
    /// 10th percentile over the same tails ([`crate::timeline::p10_p90`]).
    pub p10_soh: f64,
    /// 90th percentile.
    pub p90_soh: f64,
    /// Of those tails, how many fly a pack that has flown more than the last flight of the
    /// data its `[[fade]]` block was fitted on (`envelope.flights`): its SOH from there on is
    /// the law's extrapolation. Present only when the block states `envelope.flights`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub packs_beyond_data: Option<u64>,
}

/// Spare packs on the shelf of one pack type at one day (for the plot).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShelfSample {
    /// Pack type: `<battery> <capacity> Ah`.
    pub pack_type: String,
    /// Day (end of).
    pub day: u32,
    /// Packs on the shelf.
    pub packs: u64,
}

/// Everything a fleet simulation reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FleetReport {
    /// Totals.
    pub summary: Summary,
    /// Cost split.
    pub cost_split: CostSplit,
    /// One row per year.
    pub per_year: Vec<YearRow>,
    /// One row per pack, by tail then installation order.
    pub packs: Vec<PackRow>,
    /// One row per tail, in fleet order.
    pub tails: Vec<TailRow>,
    /// One row per group, in file order.
    pub groups: Vec<GroupRow>,
    /// One row per route some group flies, in file order.
    pub routes: Vec<RouteRow>,
    /// SOH per group sampled every [`crate::sim::BLOCK_DAYS`] days (plot data).
    pub soh_samples: Vec<SohSample>,
    /// Shelf per pack type at the same days (plot data; empty without `[spares]`).
    pub shelf_samples: Vec<ShelfSample>,
    /// Replacements per quarter (91.25-day quarters of 365-day years), from quarter 1.
    pub replacements_per_quarter: Vec<u64>,
    /// Packs ordered per quarter, from quarter 1, beyond the day-1 purchases (a group's first
    /// packs and the initial spares): one per retirement under the on-retirement policy (held
    /// to a later year by `max_orders_per_year`), ahead of a retirement under the forecast
    /// policy, one per retirement on its day without `[spares]`.
    pub orders_per_quarter: Vec<u64>,
    /// Packs delivered per quarter, from quarter 1, beyond the day-1 purchases: an order
    /// arrives `lead_time_days` after it is placed (at once without `[spares]`); one still on
    /// its way at the end is in no quarter.
    pub deliveries_per_quarter: Vec<u64>,
    /// The turnaround of every group's routes: flight, charge and ground time, flights per day
    /// and the day they fill ([`crate::turnaround`]); empty (and left out of JSON) when the
    /// file states no charge, `ground_min` or operating day.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub turnaround: Vec<crate::turnaround::TurnaroundRow>,
    /// One row per `[[base]]`: its chargers, the charger-hours its groups ask for, the waits
    /// for a free charger and the flights its queue loses ([`crate::chargers`]); empty (and
    /// left out of JSON) without `[[base]]`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bases: Vec<crate::chargers::BaseRow>,
    /// Where the fleet flew a battery outside the validity envelope of its `[[fade]]` block
    /// ([`crate::sim`]: pack lives beyond the data's flights, route legs outside its C-rate or
    /// DOD range), one sentence per block and quantity; empty inside every envelope.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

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
    /// Scheduled flights not flown because the tail had no pack (stock-out).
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
    /// Total cost, USD (packs + swaps + energy + flight hours).
    pub cost_usd: f64,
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
    /// Mean flights of the packs that retired in the horizon (0 when none did).
    pub mean_pack_flights: f64,
    /// Mean days from installation to retirement of the packs that retired (0 when none did).
    pub mean_pack_days: f64,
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
    /// Flights lost to stock-outs.
    pub flights_lost: u64,
    /// Distance, km.
    pub distance_km: f64,
    /// Packs installed after the first, this year.
    pub replacements: u64,
    /// Mean SOH at the end of the year over the tails with a pack in service (0 when none).
    pub mean_soh_end: f64,
    /// Lowest SOH at the end of the year over the tails with a pack in service (0 when none).
    pub min_soh_end: f64,
    /// Cost booked this year, USD (the initial packs and spares in year 1).
    pub cost_usd: f64,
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
    /// Flights lost to stock-outs.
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
    /// SOH per group sampled every [`crate::sim::BLOCK_DAYS`] days (plot data).
    pub soh_samples: Vec<SohSample>,
    /// Shelf per pack type at the same days (plot data; empty without `[spares]`).
    pub shelf_samples: Vec<ShelfSample>,
    /// Replacements per quarter (91.25-day quarters of 365-day years), from quarter 1.
    pub replacements_per_quarter: Vec<u64>,
    /// Where the fleet flew a battery outside the validity envelope of its `[[fade]]` block
    /// ([`crate::sim`]: pack lives beyond the data's flights, route legs outside its C-rate or
    /// DOD range), one sentence per block and quantity; empty inside every envelope.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

//! The fleet's story over time for the report (issue 23): orders, deliveries, retirements and
//! installs per quarter, spares on the shelf and tails grounded at the end of every block, and
//! each group's end-of-life SOH, derived from a finished [`FleetReport`] and its fleet file.
//!
//! Nothing here runs the fleet again, and nothing is estimated: every figure is read off the
//! report's rows by the rules of the [crate docs](crate).
//!
//! - A quarter is a 91.25-day quarter of a 365-day year, `q = ⌊4(d − 1)/365⌋` for day `d`, as
//!   [`FleetReport::replacements_per_quarter`].
//! - Retirements: the packs whose `retired_day` falls in the quarter; installs: the packs
//!   installed after a tail's first ([`FleetReport::replacements_per_quarter`]).
//! - Orders and deliveries (rules 5 and 6): the day-1 purchases of every year (a group's first
//!   packs on the day it enters service, the initial spares at day 1), then the orders and
//!   deliveries the simulator booked on their days ([`FleetReport::orders_per_quarter`],
//!   [`FleetReport::deliveries_per_quarter`]): under the on-retirement policy one order on
//!   every retirement day (or at the start of a later year beyond `max_orders_per_year`),
//!   under the forecast policy the orders placed ahead of a retirement at a block's end; a
//!   delivery `lead_time_days` after its order when that is within the horizon (at once
//!   without `[spares]`).
//! - A tail is grounded on day `d` from the day its pack retired to the day before its next
//!   pack was installed (to the end without one); at the end of day `d` when its last pack retired on or before `d` and
//!   its next pack (if any) was installed after `d` (rule 4: a retirement happens before a
//!   flight; a pack from the shelf is installed the same day): `tails_grounded` counts the
//!   tails grounded at the end of the block's last day, `grounded_tail_days` the days of
//!   all its tails' spells within the block.
//!
//! The quarter sums equal the year rows' `orders`, `deliveries`, `retirements` and
//! `replacements` (tested).

use crate::report::FleetReport;
use crate::sim::{quarter_of, quarters};
use crate::spec::Policy;
use crate::{Error, FleetSpec};

/// One quarter of the horizon.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Quarter {
    /// Quarter, from 1.
    pub quarter: u32,
    /// Its first day.
    pub first_day: u32,
    /// Packs ordered (day-1 purchases included).
    pub orders: u64,
    /// Packs delivered (day-1 purchases included).
    pub deliveries: u64,
    /// Packs retired.
    pub retirements: u64,
    /// Packs installed on a tail after its first.
    pub installs: u64,
}

/// The fleet at the end of one block of [`crate::sim::BLOCK_DAYS`] days.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BlockSample {
    /// Day (end of).
    pub day: u32,
    /// Spare packs on the shelf, all pack types; `None` without `[spares]` (no shelf: a pack is
    /// there the moment it is needed).
    pub spares_on_shelf: Option<u64>,
    /// Tails grounded waiting for a pack at the end of the day.
    pub tails_grounded: u64,
    /// Days of the block (from the day after the previous sample to this one).
    pub block_days: u32,
    /// Tail-days grounded in the block (a spell shorter than a block shows here, not
    /// always at its end); positive exactly when flights were lost in the block.
    pub grounded_tail_days: u64,
}

/// What [`timeline`] returns.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Timeline {
    /// Days of the horizon.
    pub days: u32,
    /// One row per quarter, from quarter 1.
    pub quarters: Vec<Quarter>,
    /// One row per block end, the days of [`FleetReport::soh_samples`].
    pub blocks: Vec<BlockSample>,
    /// Per group, in file order: its name and the SOH below which its packs retire (`eol_soh`,
    /// or higher where a route's first-flight charge would need more than `dod_max`).
    pub eol_soh: Vec<(String, f64)>,
    /// Per group, in file order: the last flight of the data its `[[fade]]` block was fitted
    /// on (`envelope.flights`), flights; `None` when the block does not state it.
    pub last_data_flight: Vec<Option<f64>>,
    /// `[spares] lead_time_days`; `None` without `[spares]`.
    pub lead_time_days: Option<u32>,
    /// The procurement policy in words: `on-retirement`, `forecast` or `instant` (no
    /// `[spares]`).
    pub policy: &'static str,
}

/// The 10th and 90th percentiles of `v` (linear between order statistics: rank `q·(n − 1)`);
/// `(0, 0)` for no value, as the median of [`FleetReport::soh_samples`]. Sorts `v`.
pub fn p10_p90(v: &mut [f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    v.sort_unstable_by(f64::total_cmp);
    let at = |q: f64| {
        let r = q * (n - 1) as f64;
        let (i, f) = (r.floor() as usize, r - r.floor());
        let j = (i + 1).min(n - 1);
        v[i] + f * (v[j] - v[i])
    };
    (at(0.1), at(0.9))
}

/// The timeline of report `r` of fleet `spec` (module docs).
///
/// # Errors
/// An invalid spec (it is the one `r` was simulated from, so only a mismatch of the two).
pub fn timeline(spec: &FleetSpec, r: &FleetReport) -> Result<Timeline, Error> {
    let plan = spec.plan(None)?;
    let days = plan.days;
    let nq = quarters(days);
    let policy = match (&spec.spares, plan.spares) {
        (_, None) => "instant",
        (Some(s), Some(_)) if s.policy == Policy::Forecast => "forecast",
        _ => "on-retirement",
    };
    let lead = plan.spares.map(|(_, lead)| lead);
    let mut orders = vec![0u64; nq];
    let mut deliveries = vec![0u64; nq];
    let mut retirements = vec![0u64; nq];
    // day-1 purchases: a group's first packs when it enters service, the initial spares
    for g in &plan.groups {
        let q = quarter_of(g.start_day);
        orders[q] += u64::from(g.tails);
        deliveries[q] += u64::from(g.tails);
    }
    if let Some((initial, _)) = plan.spares {
        let n = u64::from(initial) * plan.types.len() as u64;
        orders[0] += n;
        deliveries[0] += n;
    }
    for (q, (o, d)) in orders.iter_mut().zip(&mut deliveries).enumerate() {
        *o += r.orders_per_quarter.get(q).copied().unwrap_or(0);
        *d += r.deliveries_per_quarter.get(q).copied().unwrap_or(0);
    }
    for p in &r.packs {
        if let Some(d) = p.retired_day {
            retirements[quarter_of(d)] += 1;
        }
    }
    let quarters = (0..nq)
        .map(|q| Quarter {
            quarter: q as u32 + 1,
            first_day: (q as f64 * 91.25).floor() as u32 + 1,
            orders: orders[q],
            deliveries: deliveries[q],
            retirements: retirements[q],
            installs: r.replacements_per_quarter.get(q).copied().unwrap_or(0),
        })
        .collect();
    // grounded spells per tail: (from the retirement day, to the day before the next install)
    let mut spells: Vec<(u32, u32)> = Vec::new();
    for (i, p) in r.packs.iter().enumerate() {
        if let Some(d) = p.retired_day {
            let next = r.packs.get(i + 1).filter(|n| n.tail == p.tail);
            let until = next.map_or(days + 1, |n| n.installed_day);
            if until > d {
                spells.push((d, until));
            }
        }
    }
    let mut sample_days: Vec<u32> = r.soh_samples.iter().map(|s| s.day).collect();
    sample_days.dedup();
    let mut prev = 0u32;
    let blocks = sample_days
        .iter()
        .map(|&day| {
            let from = prev + 1;
            prev = day;
            BlockSample {
                day,
                block_days: day + 1 - from,
                grounded_tail_days: spells
                    .iter()
                    .map(|&(a, b)| u64::from(b.min(day + 1).saturating_sub(a.max(from))))
                    .sum(),
                spares_on_shelf: plan.spares.map(|_| {
                    r.shelf_samples
                        .iter()
                        .filter(|s| s.day == day)
                        .map(|s| s.packs)
                        .sum()
                }),
                tails_grounded: spells.iter().filter(|(a, b)| *a <= day && day < *b).count() as u64,
            }
        })
        .collect();
    Ok(Timeline {
        days,
        quarters,
        blocks,
        eol_soh: plan
            .groups
            .iter()
            .map(|g| (g.name.clone(), g.soh_limit))
            .collect(),
        last_data_flight: plan
            .groups
            .iter()
            .map(|g| plan.last_data_flight(g))
            .collect(),
        lead_time_days: lead,
        policy,
    })
}

#[cfg(test)]
mod tests {
    use super::p10_p90;

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let mut v: Vec<f64> = (0..=10).rev().map(f64::from).collect();
        assert_eq!(p10_p90(&mut v), (1.0, 9.0));
        assert_eq!(p10_p90(&mut [0.5]), (0.5, 0.5));
        assert_eq!(p10_p90(&mut []), (0.0, 0.0));
        let (a, b) = p10_p90(&mut [0.0, 1.0]);
        assert!((a - 0.1).abs() < 1e-15 && (b - 0.9).abs() < 1e-15);
    }
}

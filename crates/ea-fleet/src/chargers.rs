//! Chargers at a base: a charger power limit and a daily charger budget (issue 20, item 4).
//!
//! # The file
//!
//! ```toml
//! [[base]]
//! name = "vertiport"
//! chargers = 2             # integer ≥ 1
//! charger_power_kw = 150   # > 0, optional: unlimited when absent
//!
//! [[group]]
//! name = "taxi"
//! base = "vertiport"       # optional: a group without a base has chargers enough
//! ```
//!
//! A **group** names its base, not a route: a route is a flight, flown by groups that may sit
//! at different bases, while a group's tails are identical aircraft that share one schedule,
//! one operating day and one parking place, so the charges a base must give are a sum over its
//! groups. A file without `[[base]]` (and a group without `base`) flies today's fleet, bit for
//! bit (tested on `examples/fleet-air-taxi`).
//!
//! # The power limit
//!
//! A pack of nominal energy `E = Ah · V / 1000` kWh charged at `c_rate` C draws `c_rate · E` kW
//! in its CC phase. On a charger of `charger_power_kw = P` the CC rate is capped,
//!
//! ```text
//! c_rate' = min(c_rate, P / E)
//! ```
//!
//! and the charge is timed by the turnaround's model ([`crate::turnaround`]) at `c_rate'`: the
//! CV tail is that of the cell model at the capped CC current (its current, and so its power,
//! only falls below the CC one, so the cap never binds in it; nominal energy stands for the
//! pack's voltage, an approximation of the CC power within the voltage's swing over the
//! charge). The capped charge is the tail's turnaround: it fills the operating day by the
//! turnaround rule (a `per_day` beyond the day is refused, `per_day = "max"` flies fewer), and
//! it never shortens a turnaround (a slower charge never is shorter, [`ea_model::charge`]).
//!
//! # The queue: a daily charger budget
//!
//! This build does **not** simulate the time of day of every landing. It balances, once at
//! validation on the schedule of a flying day, the charger-hours a base has against those its
//! tails ask for:
//!
//! ```text
//! capacity  C = chargers · H                     H: the longest operating day of the base's
//!                                                   groups (24 h for a group without one)
//! demand    D = Σ_groups tails · Σ_slots t_charger(slot)
//! ```
//!
//! where `t_charger` is the slot's charge on the charger, its CC and CV phases (the rests
//! before and after are off the charger; a route without a charge takes no charger). While
//! `D > C` a flight slot is dropped, in this fixed order: the **latest slot of the day first**
//! (a later landing waits longest for a free charger), and at the same slot the groups in
//! **reverse file order** (the first group of the file is served first); a slot that takes no
//! charger is never dropped. A dropped slot is lost by every tail of its group on every flying
//! day: counted in `flights_lost` (and costed by `[cost] lost_flight_usd`) as a flight lost to a
//! stock-out is, and its pack does not fly it. The flights that remain are flown in their
//! order.
//!
//! Because the drop order does not depend on the number of chargers and `D` falls along it,
//! more chargers never drop more slots (tested on a sweep). Limits, stated: the budget ignores
//! that chargers idle while every tail is in the air (so it can be optimistic for a fleet that
//! lands at once) and that a charge cannot straddle the end of the day; it takes every tail of
//! the base as flying the day (days_per_week and in_service_from_year are not netted out: a
//! group not yet in service still holds its share); it drops whole slots of a group (every
//! tail's), so it may lose up to `tails − 1` flights more a day than a per-tail queue would.
//!
//! ```
//! use ea_fleet::chargers::{capped_c_rate, dropped_slots, Demand};
//! assert_eq!(capped_c_rate(2.0, Some(50.0), 50.0), 1.0); // a 50 kW charger on a 50 kWh pack
//! assert_eq!(capped_c_rate(2.0, None, 50.0), 2.0);
//! // one group of 2 tails, 3 charges of 1 h a day each; 1 charger for 3 h: 2 slots go
//! let d = [Demand { tails: 2, charger_s: vec![3600.0; 3] }];
//! assert_eq!(dropped_slots(&d, 3.0 * 3600.0), vec![vec![1, 2]]);
//! ```

use serde::{Deserialize, Serialize};

/// `[[base]]`: where a group's tails charge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// Base name (a group's `base`).
    pub name: String,
    /// Chargers at the base, 1 … [`MAX_CHARGERS`].
    #[serde(deserialize_with = "chargers_count")]
    pub chargers: u32,
    /// Most power one charger gives, kW (> 0; absent: unlimited).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charger_power_kw: Option<f64>,
}

/// Most chargers at one base (a bound of the file: one per tail of the largest fleet).
pub const MAX_CHARGERS: u32 = 1_000_000;

/// A whole number of chargers: anything else (a fraction, a negative or an oversized count)
/// refused in words naming the range (0 is refused at validation, naming the key).
fn chargers_count<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    struct V;
    const WANT: &str = "a whole number of chargers in 1..=1000000";
    impl serde::de::Visitor<'_> for V {
        type Value = u32;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str(WANT)
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u32, E> {
            u32::try_from(v)
                .ok()
                .filter(|&n| n <= MAX_CHARGERS)
                .ok_or_else(|| E::invalid_value(serde::de::Unexpected::Unsigned(v), &WANT))
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u32, E> {
            u64::try_from(v)
                .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &WANT))
                .and_then(|v| self.visit_u64(v))
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<u32, E> {
            Err(E::invalid_value(serde::de::Unexpected::Float(v), &WANT))
        }
    }
    d.deserialize_any(V)
}

/// One base of the report: its chargers and what their budget cost the fleet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaseRow {
    /// Base name.
    pub base: String,
    /// Chargers.
    pub chargers: u32,
    /// Charger power limit, kW (`None`: unlimited).
    pub charger_power_kw: Option<f64>,
    /// Tails of the groups at the base.
    pub tails: u64,
    /// Charger-hours the base has a day: chargers × its operating day, h.
    pub charger_h_per_day: f64,
    /// Charger-hours its scheduled flights ask for a flying day, h.
    pub charge_h_demanded_per_day: f64,
    /// Flights its tails are scheduled a flying day (before the budget).
    pub flights_per_day: u64,
    /// Of those, lost to the charger budget a flying day.
    pub flights_lost_per_day: u64,
    /// Flights lost to the charger budget over the horizon (part of `flights_lost`).
    pub flights_lost: u64,
}

/// The CC rate a charger of `power_kw` (`None`: unlimited) gives a pack of `energy_kwh`
/// nominal energy asking for `c_rate`, C: `min(c_rate, power / energy)`.
pub fn capped_c_rate(c_rate: f64, power_kw: Option<f64>, energy_kwh: f64) -> f64 {
    match power_kw {
        Some(p) if energy_kwh > 0.0 => c_rate.min(p / energy_kwh),
        _ => c_rate,
    }
}

/// A group's share of its base's chargers: its tails and, per slot of a flying day in flying
/// order, the time one charge holds a charger, s.
#[derive(Debug, Clone, PartialEq)]
pub struct Demand {
    /// Tails of the group.
    pub tails: u32,
    /// Charger time of each slot's charge, s (0: no charge).
    pub charger_s: Vec<f64>,
}

/// The slots of each group dropped by the daily budget of `capacity_s` charger-seconds (module
/// docs): per group, the dropped slot indices in increasing order.
pub fn dropped_slots(groups: &[Demand], capacity_s: f64) -> Vec<Vec<usize>> {
    let mut demand: f64 = groups
        .iter()
        .map(|g| f64::from(g.tails) * g.charger_s.iter().sum::<f64>())
        .sum();
    let mut out = vec![Vec::new(); groups.len()];
    let longest = groups.iter().map(|g| g.charger_s.len()).max().unwrap_or(0);
    let over = |d: f64| d > capacity_s * (1.0 + 1e-12);
    'drop: for s in (0..longest).rev() {
        for (gi, g) in groups.iter().enumerate().rev() {
            if !over(demand) {
                break 'drop;
            }
            match g.charger_s.get(s) {
                Some(&t) if t > 0.0 && g.tails > 0 => {
                    demand -= f64::from(g.tails) * t;
                    out[gi].push(s);
                }
                _ => {}
            }
        }
    }
    for d in &mut out {
        d.reverse();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn enough_capacity_drops_nothing_and_none_drops_every_charge() {
        let d = [
            Demand {
                tails: 3,
                charger_s: vec![600.0, 0.0, 600.0],
            },
            Demand {
                tails: 1,
                charger_s: vec![300.0],
            },
        ];
        assert_eq!(dropped_slots(&d, 4200.0), vec![Vec::<usize>::new(), vec![]]);
        // the slot without a charge is never dropped
        assert_eq!(dropped_slots(&d, 0.0), vec![vec![0, 2], vec![0]]);
        // latest slot first, then the last group at the same slot
        assert_eq!(
            dropped_slots(&d, 3800.0),
            vec![vec![2], Vec::<usize>::new()]
        );
        assert_eq!(dropped_slots(&d, 2000.0), vec![vec![2], vec![0]]);
    }

    proptest! {
        #[test]
        fn more_capacity_never_drops_more(
            groups in proptest::collection::vec(
                (1u32..5, proptest::collection::vec(0.0f64..3600.0, 0..6)), 1..4),
            c1 in 0.0f64..1e5, extra in 0.0f64..1e5,
        ) {
            let d: Vec<Demand> = groups
                .into_iter()
                .map(|(tails, charger_s)| Demand { tails, charger_s })
                .collect();
            let lost = |c: f64| -> u64 {
                dropped_slots(&d, c)
                    .iter()
                    .zip(&d)
                    .map(|(s, g)| s.len() as u64 * u64::from(g.tails))
                    .sum()
            };
            prop_assert!(lost(c1 + extra) <= lost(c1));
        }
    }
}

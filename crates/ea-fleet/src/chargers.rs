//! Chargers at a base: a charger power limit and a queue in which flights wait for a free
//! charger (issue 20, item 4).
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
//! # The queue: flights wait for a free charger
//!
//! Once at validation, the base's flying day is simulated event by event, deterministically,
//! on the schedule the fleet resolved (its slots, in flying order, with their times on a new
//! pack, [`crate::turnaround`]):
//!
//! ```text
//! tail k of a group of n tails starts its day at  o_k = k · c_1 / n   (c_1: the first slot's
//!                                                                      flight + ground time)
//! and may fly until                               o_k + H             (H: its operating day)
//! each slot:  depart D → land L = D + f → off the charger for rest_before → ask for a
//!             charger at R = L + rest_before → wait W = S − R for the first free charger
//!             → charge t_charger (CC + CV) from S → rest_after + ground_min → next departure
//! ```
//!
//! * **The stagger.** A group's tails share one schedule; flown in lock step they would all
//!   land, and queue, at once, which no operator with fewer chargers than tails plans. The
//!   stagger spreads a group's first landings evenly over its first cycle (tail 0 at the start
//!   of the day), so a group whose chargers suffice on average (`n · t_charger ≤ chargers ·
//!   cycle`) waits nothing; each tail's operating day is shifted with it (it starts later and
//!   ends later by `o_k`), so the stagger never shortens a day. Groups of one base are not
//!   staggered against each other (each group's tail 0 starts at 0).
//! * **The queue is FIFO** by the time a tail asks for a charger; ties go to the earlier
//!   landing, then the group earlier in the file, then the lower tail index. Any free charger
//!   serves (they are identical); a charge, once begun, is not interrupted. A slot whose route
//!   has no charge takes no charger and does not queue.
//! * **The day.** A flight that would not land by the end of its tail's operating day
//!   (`operating_hours_per_day` of the group, else of the fleet) is **lost**, and so are that
//!   tail's later slots. Without an operating day the day is the longer of 24 h and the
//!   tail's day without waits (`Σ slots (f + ground time)`): the queue loses only flights its
//!   waits push out, never one the schedule itself does not fit. The charge after a flight
//!   flown is always given, also when it ends after the day (overnight).
//!
//! **From tails to the group.** The simulator flies every tail of a group on the same slots
//! (the vector lanes share one slot list), so a group loses, from the end of its day, the
//! **largest** number of slots any of its tails lost (a tail always loses the last slots of
//! its day): each tail then flies only slots it flew in the queue, conservatively. Against the
//! queue's own count, tail by tail, this loses up to `(n − 1) · lost_max` flights more a day;
//! the base's row gives both (`flights_lost_per_day`, what the fleet books and costs as lost
//! flights, and `queue_flights_lost_per_day`, the queue's own), with the mean and the longest
//! wait per charge. A lost slot is lost by every tail of its group on every flying day:
//! counted in `flights_lost` (and costed by `[cost] lost_flight_usd`) as a flight lost to a
//! stock-out is, and its pack does not fly it.
//!
//! **More chargers never lose more flights.** A FIFO queue with charges of different lengths
//! is not monotone in its servers: a charger more can let a long charge in earlier and push a
//! short one past the end of the day. An operator can always leave chargers idle, so a base of
//! `N` chargers flies the queue of the `m ≤ N` chargers that loses the fewest flights (booked,
//! then the queue's own; ties to the larger `m`), reported as `chargers_used`: the plan with
//! `N + 1` chargers chooses among more, so never loses more (tested by a sweep and a property
//! test). `N` at or above the base's tails waits nothing (a tail holds one charger at most);
//! the search runs only when `N` loses flights, and stops at [`MAX_SEARCH_CHARGES`] charges
//! simulated, said in a warning ([`crate::warnings::chargers_search_capped`]) — beyond it the
//! invariant holds only over the counts searched.
//!
//! **Limits, stated.** One flying day stands for all: charge times are a new pack's (an aged
//! pack's longer charge, `charge_min_eol`, would wait and lose more); every tail of the base
//! flies the day (days_per_week and in_service_from_year are not netted out: a group not yet
//! in service still holds its share, conservatively); the stagger is a rule, not an optimised
//! timetable (a planner can do better, or worse by flying in lock step); a charger serves one
//! pack at a time at the capped rate (no power sharing between chargers).
//!
//! ```
//! use ea_fleet::chargers::{capped_c_rate, queue_day, QueueGroup, Slot};
//! assert_eq!(capped_c_rate(2.0, Some(50.0), 50.0), 1.0); // a 50 kW charger on a 50 kWh pack
//! assert_eq!(capped_c_rate(2.0, None, 50.0), 2.0);
//! // 2 tails, 3 flights of 10 min a day each with a 40 min charge, a 150 min day: 1 charger
//! let min = |m: f64| 60.0 * m;
//! let slot = Slot { flight_s: min(10.0), before_s: 0.0, charger_s: min(40.0), after_s: 0.0 };
//! let g = [QueueGroup { tails: 2, slots: vec![slot; 3], day_s: Some(min(150.0)) }];
//! let q = queue_day(&g, 1);
//! assert_eq!(q.lost, vec![vec![0, 1]]); // tail 1's third flight would land after its day
//! assert_eq!((q.charges, q.wait_max_s / 60.0), (5, 30.0));
//! assert_eq!(q.flights_lost(&g), 2); // the group loses its last slot, on both tails
//! assert_eq!(queue_day(&g, 2).wait_total_s, 0.0); // a charger per tail: nobody waits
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

/// One base of the report: its chargers, its queue and what the queue cost the fleet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaseRow {
    /// Base name.
    pub base: String,
    /// Chargers.
    pub chargers: u32,
    /// Chargers the plan uses (module docs: fewer than `chargers` where using fewer loses
    /// fewer flights).
    pub chargers_used: u32,
    /// Charger power limit, kW (`None`: unlimited).
    pub charger_power_kw: Option<f64>,
    /// Tails of the groups at the base.
    pub tails: u64,
    /// Charger-hours the base has a day: chargers × its longest operating day (24 h for a
    /// group without one), h.
    pub charger_h_per_day: f64,
    /// Charger-hours its scheduled flights ask for a flying day (before any is lost), h.
    pub charge_h_demanded_per_day: f64,
    /// Flights its tails are scheduled a flying day (before the queue).
    pub flights_per_day: u64,
    /// Of those, lost to the queue a flying day as the fleet books them: per group, its tails
    /// × the most slots one of its tails lost (module docs).
    pub flights_lost_per_day: u64,
    /// The queue's own count, tail by tail, of the flights lost a flying day
    /// (≤ `flights_lost_per_day`).
    pub queue_flights_lost_per_day: u64,
    /// Flights lost to the queue over the horizon (part of `flights_lost`).
    pub flights_lost: u64,
    /// Charges given a flying day.
    pub charges_per_day: u64,
    /// Mean wait for a free charger per charge, min (0 without a charge).
    pub mean_wait_min: f64,
    /// Longest wait for a free charger, min.
    pub max_wait_min: f64,
    /// The search over fewer chargers stopped at [`MAX_SEARCH_CHARGES`] (module docs).
    #[serde(skip)]
    pub search_capped: bool,
}

/// The CC rate a charger of `power_kw` (`None`: unlimited) gives a pack of `energy_kwh`
/// nominal energy asking for `c_rate`, C: `min(c_rate, power / energy)`.
pub fn capped_c_rate(c_rate: f64, power_kw: Option<f64>, energy_kwh: f64) -> f64 {
    match power_kw {
        Some(p) if energy_kwh > 0.0 => c_rate.min(p / energy_kwh),
        _ => c_rate,
    }
}

/// One flight slot of a tail's day at a base, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    /// The flight, s.
    pub flight_s: f64,
    /// Off the charger between landing and the charge (the charge's `rest_before_min`), s.
    pub before_s: f64,
    /// On the charger, CC + CV, s (0: the slot takes no charger).
    pub charger_s: f64,
    /// Off the charger after the charge (`rest_after_min` + the route's `ground_min`), s.
    pub after_s: f64,
}

impl Slot {
    /// The slot without a wait: flight and ground time, s.
    pub fn cycle_s(&self) -> f64 {
        self.flight_s + self.before_s + self.charger_s + self.after_s
    }
}

/// A group at a base: its tails fly the same slots.
#[derive(Debug, Clone, PartialEq)]
pub struct QueueGroup {
    /// Tails of the group.
    pub tails: u32,
    /// Its slots of a flying day, in flying order.
    pub slots: Vec<Slot>,
    /// Its operating day, s (`None`: not bounded, module docs).
    pub day_s: Option<f64>,
}

impl QueueGroup {
    /// The day a tail may fly, s: the operating day, else the longer of 24 h and the day
    /// without waits.
    fn limit_s(&self) -> f64 {
        self.day_s.unwrap_or_else(|| {
            let own: f64 = self.slots.iter().map(Slot::cycle_s).sum();
            own.max(3600.0 * crate::turnaround::MAX_OPERATING_HOURS)
        })
    }

    /// Tail `k`'s start of day, s (the stagger, module docs).
    fn offset_s(&self, k: u32) -> f64 {
        self.slots
            .first()
            .map_or(0.0, |s| f64::from(k) * s.cycle_s() / f64::from(self.tails))
    }
}

/// One flying day of a base's queue.
#[derive(Debug, Clone, PartialEq)]
pub struct QueueDay {
    /// Chargers it was flown with.
    pub chargers: u32,
    /// Per group, per tail: the slots lost (the last ones of its day).
    pub lost: Vec<Vec<u32>>,
    /// Charges given.
    pub charges: u64,
    /// Sum of the waits for a free charger, s.
    pub wait_total_s: f64,
    /// Longest wait, s.
    pub wait_max_s: f64,
}

impl QueueDay {
    /// Per group, the slots it loses from the end of its day: the most any of its tails lost.
    pub fn group_lost(&self) -> Vec<u32> {
        self.lost
            .iter()
            .map(|t| t.iter().copied().max().unwrap_or(0))
            .collect()
    }

    /// Flights lost a flying day as the fleet books them: Σ tails × [`Self::group_lost`].
    pub fn flights_lost(&self, groups: &[QueueGroup]) -> u64 {
        self.group_lost()
            .iter()
            .zip(groups)
            .map(|(&n, g)| u64::from(n) * u64::from(g.tails))
            .sum()
    }

    /// The queue's own count of flights lost a flying day, tail by tail.
    pub fn tail_flights_lost(&self) -> u64 {
        self.lost.iter().flatten().map(|&n| u64::from(n)).sum()
    }

    /// Mean wait per charge, s (0 without a charge).
    pub fn wait_mean_s(&self) -> f64 {
        if self.charges == 0 {
            0.0
        } else {
            self.wait_total_s / self.charges as f64
        }
    }
}

/// Most charges the search over fewer chargers simulates for one base (module docs).
pub const MAX_SEARCH_CHARGES: u64 = 4_000_000;

/// A tail asking for a charger: ordered by the time it asks, then its landing, its group and
/// its index (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ask {
    at_s: f64,
    landed_s: f64,
    group: usize,
    tail: u32,
    slot: usize,
}

impl Eq for Ask {}

impl Ord for Ask {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.at_s
            .total_cmp(&o.at_s)
            .then(self.landed_s.total_cmp(&o.landed_s))
            .then(self.group.cmp(&o.group))
            .then(self.tail.cmp(&o.tail))
    }
}

impl PartialOrd for Ask {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

/// A charger's free time, s, ordered for a min-heap.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Free(f64);

impl Eq for Free {}

impl Ord for Free {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.total_cmp(&self.0)
    }
}

impl PartialOrd for Free {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

/// One flying day of `groups` on `chargers` chargers (≥ 1), by the queue of the module docs.
pub fn queue_day(groups: &[QueueGroup], chargers: u32) -> QueueDay {
    use std::collections::BinaryHeap;
    let tails: u64 = groups.iter().map(|g| u64::from(g.tails)).sum();
    // a tail holds one charger at most: chargers beyond the tails are never asked for
    let used = u64::from(chargers.max(1)).min(tails.max(1)) as usize;
    let mut free: BinaryHeap<Free> = std::iter::repeat_n(Free(f64::NEG_INFINITY), used).collect();
    let mut asks = BinaryHeap::new();
    let mut out = QueueDay {
        chargers,
        lost: groups.iter().map(|g| vec![0; g.tails as usize]).collect(),
        charges: 0,
        wait_total_s: 0.0,
        wait_max_s: 0.0,
    };
    // fly tail `k` of group `gi` from slot `s`, departing at `dep_s`, to its next charge
    let fly = |gi: usize, k: u32, mut s: usize, mut dep_s: f64, lost: &mut [Vec<u32>]| {
        let g = &groups[gi];
        let end_s = g.offset_s(k) + g.limit_s();
        while let Some(sl) = g.slots.get(s) {
            let landed_s = dep_s + sl.flight_s;
            if landed_s > end_s + 1e-9 * end_s.abs() {
                lost[gi][k as usize] = (g.slots.len() - s) as u32;
                return None;
            }
            if sl.charger_s > 0.0 {
                return Some(Ask {
                    at_s: landed_s + sl.before_s,
                    landed_s,
                    group: gi,
                    tail: k,
                    slot: s,
                });
            }
            dep_s = landed_s + sl.before_s + sl.after_s;
            s += 1;
        }
        None
    };
    for (gi, g) in groups.iter().enumerate() {
        for k in 0..g.tails {
            if let Some(a) = fly(gi, k, 0, g.offset_s(k), &mut out.lost) {
                asks.push(std::cmp::Reverse(a));
            }
        }
    }
    while let Some(std::cmp::Reverse(a)) = asks.pop() {
        let Some(Free(at)) = free.pop() else {
            unreachable!("a base has at least one charger")
        };
        let start_s = a.at_s.max(at);
        let wait_s = start_s - a.at_s;
        let sl = groups[a.group].slots[a.slot];
        let done_s = start_s + sl.charger_s;
        free.push(Free(done_s));
        out.charges += 1;
        out.wait_total_s += wait_s;
        out.wait_max_s = out.wait_max_s.max(wait_s);
        if let Some(next) = fly(
            a.group,
            a.tail,
            a.slot + 1,
            done_s + sl.after_s,
            &mut out.lost,
        ) {
            asks.push(std::cmp::Reverse(next));
        }
    }
    out
}

/// The day a base of `chargers` chargers plans (module docs): the queue of the `m ≤ chargers`
/// chargers that loses the fewest flights (booked, then the queue's own; ties to the larger
/// `m`); `true` when the search stopped at [`MAX_SEARCH_CHARGES`].
pub fn base_day(groups: &[QueueGroup], chargers: u32) -> (QueueDay, bool) {
    let tails: u64 = groups.iter().map(|g| u64::from(g.tails)).sum();
    let top = u64::from(chargers.max(1)).min(tails.max(1)) as u32;
    let key = |q: &QueueDay| (q.flights_lost(groups), q.tail_flights_lost());
    let mut best = queue_day(groups, top);
    best.chargers = chargers;
    let mut spent = best.charges;
    let mut capped = false;
    for m in (1..top).rev() {
        if key(&best).0 == 0 {
            break;
        }
        if spent >= MAX_SEARCH_CHARGES {
            capped = true;
            break;
        }
        let q = queue_day(groups, m);
        spent += q.charges;
        if key(&q) < key(&best) {
            best = q;
        }
    }
    (best, capped)
}

/// The warnings of the bases' rows: flights lost to the queue
/// ([`crate::warnings::chargers_short`]) and a search stopped at its bound.
pub(crate) fn warnings(rows: &[BaseRow]) -> Vec<String> {
    let mut out = Vec::new();
    for b in rows {
        if b.flights_lost_per_day > 0 {
            out.push(crate::warnings::chargers_short(b));
        }
        if b.search_capped {
            out.push(crate::warnings::chargers_search_capped(
                &b.base,
                b.chargers,
                MAX_SEARCH_CHARGES,
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slot(flight_min: f64, charge_min: f64, after_min: f64) -> Slot {
        Slot {
            flight_s: 60.0 * flight_min,
            before_s: 0.0,
            charger_s: 60.0 * charge_min,
            after_s: 60.0 * after_min,
        }
    }

    #[test]
    fn a_slot_without_a_charge_takes_no_charger() {
        let g = [QueueGroup {
            tails: 3,
            slots: vec![slot(10.0, 0.0, 5.0); 4],
            day_s: Some(3600.0),
        }];
        let q = queue_day(&g, 1);
        assert_eq!((q.charges, q.wait_total_s), (0, 0.0));
        assert_eq!(q.lost, vec![vec![0, 0, 0]]);
    }

    #[test]
    fn lock_step_landings_queue_by_group_then_tail() {
        // two groups of one tail each, same slot: both land at 10 min; group 0 first
        let g = vec![
            QueueGroup {
                tails: 1,
                slots: vec![slot(10.0, 20.0, 0.0)],
                day_s: None,
            };
            2
        ];
        let q = queue_day(&g, 1);
        assert_eq!(q.wait_max_s, 1200.0);
        assert_eq!(q.wait_total_s, 1200.0);
        // without an operating day nothing is lost, however long the wait
        assert_eq!(q.tail_flights_lost(), 0);
    }

    #[test]
    fn rest_before_the_charge_is_off_the_charger() {
        let mut s = slot(10.0, 20.0, 0.0);
        s.before_s = 600.0;
        let g = [QueueGroup {
            tails: 2,
            slots: vec![s],
            day_s: None,
        }];
        // tail 1 starts 20 min later (40 min cycle / 2): asks at 40 min, free at 40 min
        let q = queue_day(&g, 1);
        assert_eq!(q.wait_total_s, 0.0);
    }

    /// A case found by a random search: the raw queue with 2 chargers loses more than with 1
    /// (a long charge let in earlier pushes others past their day); the plan with 2 keeps to 1.
    #[test]
    fn the_raw_queue_is_not_monotone_and_the_plan_is() {
        let s = |f: f64, c: f64, a: f64| Slot {
            flight_s: f,
            before_s: 0.0,
            charger_s: c,
            after_s: a,
        };
        let g = [
            QueueGroup {
                tails: 4,
                slots: vec![s(1860.0, 480.0, 120.0), s(1320.0, 3120.0, 180.0)],
                day_s: Some(10336.339641608298),
            },
            QueueGroup {
                tails: 4,
                slots: vec![s(2340.0, 120.0, 600.0), s(1140.0, 2760.0, 1020.0)],
                day_s: Some(9018.232220415026),
            },
            QueueGroup {
                tails: 3,
                slots: vec![s(2280.0, 2700.0, 1020.0), s(2160.0, 3540.0, 780.0)],
                day_s: Some(15280.571191906929),
            },
        ];
        let (one, two) = (queue_day(&g, 1), queue_day(&g, 2));
        assert_eq!((one.flights_lost(&g), two.flights_lost(&g)), (4, 7));
        let (plan, capped) = base_day(&g, 2);
        assert!(!capped);
        assert_eq!((plan.chargers, plan.flights_lost(&g)), (1, 4));
        assert_eq!(base_day(&g, 3).0.chargers, 3);
    }

    #[test]
    fn the_warnings_say_the_waits_the_idle_chargers_and_a_stopped_search() {
        let mut b = BaseRow {
            base: "port".into(),
            chargers: 3,
            chargers_used: 3,
            charger_power_kw: None,
            tails: 4,
            charger_h_per_day: 36.0,
            charge_h_demanded_per_day: 20.0,
            flights_per_day: 40,
            flights_lost_per_day: 0,
            queue_flights_lost_per_day: 0,
            flights_lost: 0,
            charges_per_day: 40,
            mean_wait_min: 12.34,
            max_wait_min: 20.0,
            search_capped: false,
        };
        // waits alone are no warning
        assert!(warnings(std::slice::from_ref(&b)).is_empty());
        b.flights_lost_per_day = 4;
        b.queue_flights_lost_per_day = 3;
        b.flights_lost = 2920;
        b.chargers_used = 2;
        b.search_capped = true;
        let w = warnings(&[b]);
        assert_eq!(w.len(), 2);
        assert_eq!(
            w[0],
            "base \"port\": with 3 chargers (the plan leaves 1 idle: using them would lose more) \
             its tails wait up to 20 min (mean 12.3 min) per charge for a free charger, and 4 \
             flights a flying day, 2920 in the horizon, are lost because they would land after \
             the operating day (counted in flights_lost; 3 a day tail by tail, the group losing \
             its tails' most); more chargers or fewer flights would fly them"
        );
        assert!(
            w[1].contains("stopped at 4000000 charges simulated"),
            "{}",
            w[1]
        );
    }
}

//! Chargers at a base ([`ea_fleet::chargers`], issue 20 item 4): more chargers never lose more
//! flights, a charger power limit never shortens a turnaround, chargers enough (or a base no
//! group uses) is the fleet without a base, the lost flights are the flights not flown, and the
//! queue on a day computed by hand.

use ea_fleet::{FleetReport, FleetSpec, simulate};

mod common;

/// The air-taxi example, smaller ([`common::small_taxi`]), a 2C charge on every route, both
/// groups at base `port` and `base` (a `[[base]]` block or nothing) appended.
fn taxi(base: &str) -> String {
    let mut t = common::with_route_keys(
        &common::small_taxi(&common::air_taxi()),
        "charge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
    );
    if !base.is_empty() {
        for g in ["city", "regional"] {
            t = t.replace(
                &format!("name = \"{g}\"\n"),
                &format!("name = \"{g}\"\nbase = \"port\"\n"),
            );
        }
    }
    format!("{t}\n{base}\n")
}

fn run(text: &str) -> FleetReport {
    simulate(&FleetSpec::from_toml(text, "fleet.toml").unwrap()).unwrap()
}

fn port(chargers: u32, power_kw: Option<f64>) -> String {
    let p = power_kw.map_or(String::new(), |p| format!("charger_power_kw = {p}\n"));
    format!("[[base]]\nname = \"port\"\nchargers = {chargers}\n{p}")
}

/// The report as JSON without its `bases` rows.
fn without_bases(r: &FleetReport) -> serde_json::Value {
    let mut v = serde_json::to_value(r).unwrap();
    v.as_object_mut().unwrap().remove("bases");
    v
}

#[test]
fn more_chargers_never_lose_more_flights() {
    let mut last: Option<(u64, u64)> = None;
    let mut scheduled = None;
    let mut queue_lost = Vec::new();
    for n in 1..=7 {
        let r = run(&taxi(&port(n, Some(20.0))));
        let b = &r.bases[0];
        assert_eq!((b.base.as_str(), b.chargers), ("port", n));
        assert_eq!(b.tails, 7);
        assert_eq!(b.flights_per_day, 4 * 10 + 3 * 6);
        // the queue's losses are flights lost: flown + lost is the schedule, whatever n
        let s = (r.summary.flights, r.summary.flights_lost);
        assert!(s.1 >= b.flights_lost, "{n}: {s:?} {}", b.flights_lost);
        // and costed as lost flights (900 USD each in the example's [cost])
        assert_eq!(r.summary.lost_usd, s.1 as f64 * 900.0, "{n} chargers");
        let per_group: u64 = r.groups.iter().map(|g| g.flights_lost).sum();
        let per_tail: u64 = r.tails.iter().map(|t| t.flights_lost).sum();
        assert_eq!((per_group, per_tail), (s.1, s.1), "{n} chargers");
        let total = s.0 + s.1;
        assert_eq!(*scheduled.get_or_insert(total), total, "{n} chargers");
        if let Some((lost_day, lost)) = last {
            assert!(b.flights_lost_per_day <= lost_day, "{n} chargers");
            assert!(b.flights_lost <= lost, "{n} chargers");
        }
        last = Some((b.flights_lost_per_day, b.flights_lost));
        queue_lost.push(b.flights_lost_per_day);
        // the queue's own count, tail by tail, never exceeds what the group books
        assert!(b.queue_flights_lost_per_day <= b.flights_lost_per_day);
        assert!(b.chargers_used <= n && b.mean_wait_min <= b.max_wait_min);
        assert!(b.charges_per_day <= b.flights_per_day);
        eprintln!(
            "{n} chargers ({} used): demand {:.1} h of {:.1} h, wait mean {:.1} min, max {:.1} min, \
             lost {} a day ({} tail by tail), {} in all, {s:?}",
            b.chargers_used,
            b.charge_h_demanded_per_day,
            b.charger_h_per_day,
            b.mean_wait_min,
            b.max_wait_min,
            b.flights_lost_per_day,
            b.queue_flights_lost_per_day,
            b.flights_lost
        );
        if n == 7 {
            // a charger per tail: nobody waits, nothing is lost, every flight is charged
            assert_eq!((b.mean_wait_min, b.max_wait_min), (0.0, 0.0));
            assert_eq!(b.charges_per_day, b.flights_per_day);
        }
    }
    // the sweep crosses the limit: one charger loses flights, seven lose none
    assert!(queue_lost[0] > 0, "{queue_lost:?}");
    assert_eq!(queue_lost[6], 0, "{queue_lost:?}");
}

#[test]
fn a_charger_power_limit_never_shortens_a_turnaround() {
    let free = run(&taxi(&port(100, None)));
    assert!(!free.turnaround.is_empty());
    let mut before = free.turnaround.clone();
    // 158 kWh packs at 2C draw 316 kW: 400 kW does not bind, the others do, more and more
    for p in [400.0, 300.0, 150.0, 60.0, 25.0] {
        let r = run(&taxi(&port(100, Some(p))));
        for (a, b) in before.iter().zip(&r.turnaround) {
            assert_eq!((&a.group, &a.route), (&b.group, &b.route));
            assert!(
                b.turnaround_min >= a.turnaround_min,
                "{p} kW: {} < {}",
                b.turnaround_min,
                a.turnaround_min
            );
            let e_kwh = 225.7 * 700.0 / 1000.0;
            assert!(b.charge_c_rate.unwrap() <= (p / e_kwh).min(2.0) * (1.0 + 1e-12));
        }
        if p == 400.0 {
            assert_eq!(
                without_bases(&r),
                without_bases(&free),
                "400 kW does not bind"
            );
        } else {
            assert!(
                r.turnaround[0].turnaround_min > before[0].turnaround_min,
                "{p} kW"
            );
        }
        before = r.turnaround;
    }
}

#[test]
fn chargers_enough_or_an_unused_base_is_the_fleet_without_a_base() {
    let none = run(&taxi(""));
    assert!(none.bases.is_empty());
    let enough = run(&taxi(&port(1000, None)));
    assert_eq!(enough.bases[0].flights_lost, 0);
    assert_eq!(without_bases(&enough), without_bases(&none));
    // a base no group names
    let unused = run(&format!("{}\n{}", taxi(""), port(1, Some(1.0))));
    assert_eq!(unused.bases[0].tails, 0);
    assert_eq!(without_bases(&unused), without_bases(&none));
    assert!(
        serde_json::to_value(&none).unwrap().get("bases").is_none(),
        "no bases key without [[base]]"
    );
}

mod queue {
    //! The queue itself ([`ea_fleet::chargers::queue_day`], [`ea_fleet::chargers::base_day`]):
    //! a day computed by hand, a charger per tail waits nothing, and more chargers never lose
    //! more flights.
    use ea_fleet::chargers::{QueueGroup, Slot, base_day, queue_day};
    use proptest::prelude::*;

    const MIN: f64 = 60.0;

    fn slot(flight_min: f64, charge_min: f64, after_min: f64) -> Slot {
        Slot {
            flight_s: flight_min * MIN,
            before_s: 0.0,
            charger_s: charge_min * MIN,
            after_s: after_min * MIN,
        }
    }

    /// 2 tails, 1 charger, 3 slots of a 10 min flight and a 40 min charge, a 150 min day
    /// (3 × 50 min: the schedule fits it without waits). The stagger starts tail 1 at
    /// 1 · 50 / 2 = 25 min, its day ends at 25 + 150 = 175 min; tail 0's at 150. By hand (min):
    ///
    /// ```text
    /// T0 departs 0, lands 10, asks 10: charger free → charges 10–50, departs 50, lands 60
    /// T1 departs 25, lands 35, asks 35: busy to 50 → waits 15, charges 50–90, departs 90, lands 100
    /// T0 asks 60: busy to 90 → waits 30, charges 90–130, departs 130, lands 140 ≤ 150
    /// T1 asks 100: busy to 130 → waits 30, charges 130–170, departs 170, would land 180 > 175:
    ///    its third flight is lost
    /// T0 asks 140: busy to 170 → waits 30, charges 170–210 (after its day: overnight), done
    /// ```
    ///
    /// Five charges wait 0 + 15 + 30 + 30 + 30 = 105 min: mean 21, max 30. The queue loses one
    /// flight (T1's third); the group flies its tails on one slot list, so it loses its last
    /// slot on both tails: 2 flights booked.
    #[test]
    fn two_tails_one_charger_by_hand() {
        let g = [QueueGroup {
            tails: 2,
            slots: vec![slot(10.0, 40.0, 0.0); 3],
            day_s: Some(150.0 * MIN),
        }];
        let q = queue_day(&g, 1);
        assert_eq!(q.lost, vec![vec![0, 1]]);
        assert_eq!(q.charges, 5);
        assert_eq!(q.wait_total_s, 105.0 * MIN);
        assert_eq!(q.wait_max_s, 30.0 * MIN);
        assert_eq!(q.wait_mean_s(), 21.0 * MIN);
        assert_eq!(q.group_lost(), vec![1]);
        assert_eq!((q.flights_lost(&g), q.tail_flights_lost()), (2, 1));
        // fewer chargers than 1 is no choice: the plan is the queue's
        assert_eq!(base_day(&g, 1), (q, false));
        // a charger per tail: no wait, no loss
        let two = queue_day(&g, 2);
        assert_eq!(
            (two.charges, two.wait_total_s, two.flights_lost(&g)),
            (6, 0.0, 0)
        );
        // a 10 min ground time after each charge (60 min cycles, a 180 min day, tail 1 at 30):
        // T0 10–50 | T1 asks 40, waits 10, 50–90 | T0 asks 70, waits 20, 90–130 | T1 asks 110,
        // waits 20, 130–170 | T0 asks 150, waits 20, 170–210 | T1 departs 180, lands 190 ≤ 210,
        // asks 190, waits 20, 210–250: nothing lost, 90 min of waits over 6 charges
        let g = [QueueGroup {
            tails: 2,
            slots: vec![slot(10.0, 40.0, 10.0); 3],
            day_s: Some(180.0 * MIN),
        }];
        let q = queue_day(&g, 1);
        assert_eq!((q.tail_flights_lost(), q.charges), (0, 6));
        assert_eq!((q.wait_total_s, q.wait_max_s), (90.0 * MIN, 20.0 * MIN));
    }

    /// Groups of 1–4 tails, 1–5 slots each of flights 5–60 min, charges 0–60 min (0: no
    /// charge) and ground times 0–20 min, an operating day of 1–1.6 times its schedule (or
    /// none).
    fn groups() -> impl Strategy<Value = Vec<QueueGroup>> {
        let slot = (
            5.0f64..60.0,
            prop_oneof![Just(0.0), 1.0f64..60.0],
            0.0f64..20.0,
            0.0f64..5.0,
        )
            .prop_map(|(f, c, a, b)| Slot {
                flight_s: f * MIN,
                before_s: b * MIN,
                charger_s: c * MIN,
                after_s: a * MIN,
            });
        let group = (
            1u32..5,
            proptest::collection::vec(slot, 1..6),
            proptest::option::of(1.0f64..1.6),
        )
            .prop_map(|(tails, slots, slack)| {
                let own: f64 = slots.iter().map(Slot::cycle_s).sum();
                QueueGroup {
                    tails,
                    slots,
                    day_s: slack.map(|x| x * own),
                }
            });
        proptest::collection::vec(group, 1..4)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        #[test]
        fn more_chargers_never_lose_more_flights(g in groups()) {
            let tails: u32 = g.iter().map(|x| x.tails).sum();
            let mut last = u64::MAX;
            for n in 1..=tails + 1 {
                let (q, capped) = base_day(&g, n);
                prop_assert!(!capped);
                let lost = q.flights_lost(&g);
                prop_assert!(lost <= last, "{n} chargers lose {lost} > {last}");
                prop_assert!(q.tail_flights_lost() <= lost);
                prop_assert!(q.chargers <= n);
                last = lost;
            }
        }

        #[test]
        fn a_charger_per_tail_waits_nothing_and_loses_nothing(g in groups()) {
            let tails: u32 = g.iter().map(|x| x.tails).sum();
            for n in [tails, tails + 3] {
                let q = queue_day(&g, n);
                prop_assert_eq!(q.wait_total_s, 0.0);
                prop_assert_eq!(q.tail_flights_lost(), 0);
                let charges: u64 = g
                    .iter()
                    .map(|x| u64::from(x.tails) * x.slots.iter().filter(|s| s.charger_s > 0.0).count() as u64)
                    .sum();
                prop_assert_eq!(q.charges, charges);
            }
        }
    }
}

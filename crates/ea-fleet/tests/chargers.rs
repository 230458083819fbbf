//! Chargers at a base ([`ea_fleet::chargers`], issue 20 item 4): more chargers never lose more
//! flights, a charger power limit never shortens a turnaround, chargers enough (or a base no
//! group uses) is the fleet without a base, and the lost flights are the flights not flown.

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
    for n in 1..=6 {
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
        eprintln!(
            "{n} chargers: demand {:.1} h of {:.1} h, lost {} a day, {} in all, {s:?}",
            b.charge_h_demanded_per_day,
            b.charger_h_per_day,
            b.flights_lost_per_day,
            b.flights_lost
        );
    }
    // the sweep crosses the limit: one charger loses flights, six lose none
    assert!(queue_lost[0] > 0, "{queue_lost:?}");
    assert_eq!(queue_lost[5], 0, "{queue_lost:?}");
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

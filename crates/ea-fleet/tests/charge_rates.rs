//! `fleet optimize --charge-rate` in the library ([`ea_fleet::charge_rates`], issue 20 item 4):
//! the best rate against a brute force, the turnaround's monotonicity, the nominal point
//! against `simulate`, the day rule (a count refused, `"max"` flies fewer), the bad ranges and
//! the CV axis on the VTC6 pack; and the VTC6 charge time said uncalibrated (item 3).

use ea_fleet::charge_rates::{ChargeRateOptions, ChargeRates, charge_rates};
use ea_fleet::{FleetSpec, simulate};

mod common;

/// The air-taxi fleet, smaller (2 years, 4 + 3 tails) to keep the debug tests short, with an
/// operating day of `hours`, 5 min of ground time and a 2C charge on every route;
/// `short_per_day` is the city group's short-route entry (`6` or `"max"`).
fn taxi(hours: f64, short_per_day: &str) -> FleetSpec {
    FleetSpec::from_toml(&taxi_text(hours, short_per_day), "fleet.toml").unwrap()
}

/// The text of [`taxi`].
fn taxi_text(hours: f64, short_per_day: &str) -> String {
    let t = common::taxi_with(
        &format!("operating_hours_per_day = {hours}"),
        "ground_min = 5.0\ncharge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
    );
    common::small_taxi(&t).replace(
        "{ route = \"short\", per_day = 6 }",
        &format!("{{ route = \"short\", per_day = {short_per_day} }}"),
    )
}

fn with_rate(spec: &FleetSpec, route: &str, c: f64) -> FleetSpec {
    let mut s = spec.clone();
    let r = s.route.iter_mut().find(|r| r.name == route).unwrap();
    r.charge.as_mut().unwrap().c_rate = c;
    s
}

fn run(spec: &FleetSpec, lo: f64, hi: f64, step: f64) -> ChargeRates {
    charge_rates(spec, &ChargeRateOptions::new((lo, hi, step))).unwrap()
}

#[test]
fn a_brute_force_over_the_rates_finds_nothing_cheaper_than_the_best() {
    let spec = taxi(8.0, "\"max\"");
    let t = run(&spec, 0.5, 3.0, 0.5);
    assert_eq!(t.objective, "cost_per_km_usd");
    assert_eq!(t.best.len(), 3, "{:?}", t.best);
    for b in &t.best {
        let best = b.cost_per_km_usd.unwrap();
        let mut brute = f64::INFINITY;
        for k in 0..6 {
            let c = 0.5 + 0.5 * f64::from(k);
            let cost = simulate(&with_rate(&spec, &b.route, c))
                .unwrap()
                .summary
                .cost_per_km_usd
                .unwrap();
            brute = brute.min(cost);
            if c == b.c_rate {
                assert_eq!(cost, best, "{}", b.route);
            }
        }
        assert_eq!(brute, best, "{}: brute force {brute}, best {best}", b.route);
        // the split adds up to the cost per km
        let row = t
            .rows
            .iter()
            .find(|r| r.route == b.route && r.c_rate == b.c_rate)
            .unwrap();
        let sum = row.battery_per_km_usd.unwrap()
            + row.energy_per_km_usd.unwrap()
            + row.aircraft_hours_per_km_usd.unwrap()
            + row.lost_flights_per_km_usd.unwrap();
        assert!((sum - best).abs() <= 1e-9 * best, "{sum} vs {best}");
    }
    // without draws the probability is absent, and said why
    assert!(t.rows.iter().all(|r| r.p_no_flight_lost.is_none()));
    assert!(t.absent["p_no_flight_lost"].contains("--draws"));
}

#[test]
fn a_faster_charge_never_lengthens_the_turnaround_and_max_flies_more() {
    let spec = taxi(8.0, "\"max\"");
    let t = run(&spec, 0.5, 3.0, 0.25);
    for route in ["short", "medium", "long"] {
        let rows: Vec<_> = t.rows.iter().filter(|r| r.route == route).collect();
        assert_eq!(rows.len(), 11);
        for w in rows.windows(2) {
            assert!(w[1].c_rate > w[0].c_rate);
            let (a, b) = (w[0].turnaround_min.unwrap(), w[1].turnaround_min.unwrap());
            assert!(
                b <= a,
                "{route}: {} C {a} min, {} C {b} min",
                w[0].c_rate,
                w[1].c_rate
            );
        }
    }
    // the route at "max": flights a day never fall with a faster charge, and do rise
    let short: Vec<u64> = t
        .rows
        .iter()
        .filter(|r| r.route == "short")
        .map(|r| r.flights_per_day.unwrap())
        .collect();
    assert!(short.windows(2).all(|w| w[1] >= w[0]), "{short:?}");
    assert!(short[10] > short[0], "{short:?}");
}

#[test]
fn the_nominal_point_of_a_fleet_whose_day_fits_is_the_file_fleet() {
    let spec = taxi(16.0, "6");
    let file = simulate(&spec).unwrap().summary;
    let t = run(&spec, 1.0, 3.0, 0.5);
    for route in ["short", "medium", "long"] {
        let row = t
            .rows
            .iter()
            .find(|r| r.route == route && r.c_rate == 2.0)
            .unwrap();
        assert_eq!(row.cost_per_km_usd, file.cost_per_km_usd, "{route}");
        assert_eq!(row.lost_flights, Some(file.flights_lost), "{route}");
        assert_eq!(
            row.packs_per_year,
            Some(file.packs_bought as f64 / 2.0),
            "{route}"
        );
        assert_eq!(row.pack_life_flights, file.mean_pack_flights, "{route}");
        assert!(row.refused.is_none());
    }
}

#[test]
fn a_rate_whose_turnaround_overflows_the_day_is_refused_and_never_chosen() {
    // 5 h: at 2C the city group's 6 short + 4 medium flights fit (3.8 h); with the short
    // route at 0.5C they do not (5.5 h)
    let spec = taxi(5.0, "6");
    simulate(&spec).unwrap();
    let t = run(&spec, 0.5, 2.0, 0.5);
    let slow = t
        .rows
        .iter()
        .find(|r| r.route == "short" && r.c_rate == 0.5)
        .unwrap();
    let why = slow.refused.as_deref().unwrap();
    assert!(why.contains("operating day"), "{why}");
    assert!(slow.cost_per_km_usd.is_none() && slow.turnaround_min.is_none());
    let v = serde_json::to_value(slow).unwrap();
    assert!(v.get("cost_per_km_usd").is_none(), "{v}");
    let fast = t
        .rows
        .iter()
        .find(|r| r.route == "short" && r.c_rate == 2.0)
        .unwrap();
    assert!(fast.refused.is_none() && fast.cost_per_km_usd.is_some());
    for b in &t.best {
        let row = t
            .rows
            .iter()
            .find(|r| r.route == b.route && r.c_rate == b.c_rate)
            .unwrap();
        assert!(row.refused.is_none(), "{b:?}");
    }
}

#[test]
fn bad_ranges_are_refused_naming_the_flag_value_unit_and_range() {
    let spec = taxi(8.0, "6");
    let e = |c: (f64, f64, f64), cv: Option<(f64, f64, f64)>| {
        charge_rates(
            &spec,
            &ChargeRateOptions {
                c_rate: c,
                cv_voltage_v: cv,
                draws: None,
            },
        )
        .unwrap_err()
    };
    for (c, want) in [
        (
            (0.0, 3.0, 0.25),
            "range start 0 C: expected a value in 0.01..20 C",
        ),
        ((-1.0, 3.0, 0.25), "range start -1 C"),
        ((0.5, 1e308, 0.25), "range end 1e308 C"),
        (
            (0.5, 3.0, 0.0),
            "range step 0 C: expected a finite step > 0 C",
        ),
        ((3.0, 0.5, 0.25), "its start is above its end"),
        ((0.5, 3.0, 0.001), "has 2501 points: at most 201"),
    ] {
        let err = e(c, None);
        assert_eq!(err.kind(), ea_fleet::ErrorKind::BadInput);
        let m = err.to_string();
        assert!(m.starts_with("invalid charge_rate: "), "{m}");
        assert!(m.contains(want), "{c:?}: {m}");
        assert!(!m.contains('\n'));
    }
    // the nominal-voltage pack has no CV voltage to search
    let m = e((0.5, 3.0, 0.5), Some((4.0, 4.2, 0.05))).to_string();
    assert!(
        m.starts_with("invalid cv: ") && m.contains("no [pack]"),
        "{m}"
    );
}

/// The VAH01 protocol as a one-tail fleet of one year with a charge (the voltage-aware VTC6
/// pack, [`common::vah01_fleet`]).
fn vah01(charge: &str) -> FleetSpec {
    let route = common::vah01_route(&format!("charge = {charge}"));
    FleetSpec::from_toml(&common::vah01_fleet(1, &route), "fleet.toml").unwrap()
}

#[test]
fn the_cv_axis_is_bounded_by_the_cell_and_a_zero_km_fleet_is_priced_per_flight() {
    let spec = vah01("{ c_rate = 1.0, cv_voltage_v = 4.2 }");
    let opts = |cv: (f64, f64, f64)| ChargeRateOptions {
        c_rate: (1.0, 2.0, 1.0),
        cv_voltage_v: Some(cv),
        draws: None,
    };
    // the VTC6 [pack]: full_voltage_v = 4.2 V, and its cutoff
    let full = spec.pack.as_ref().unwrap().full_voltage_v.unwrap();
    let m = charge_rates(&spec, &opts((4.0, 4.3, 0.05)))
        .unwrap_err()
        .to_string();
    assert!(
        m.starts_with("invalid cv: range end 4.3 V: expected a value in ")
            && m.contains(&format!("..{full} V")),
        "{m}"
    );
    let m = charge_rates(&spec, &opts((1.0, 4.2, 0.05)))
        .unwrap_err()
        .to_string();
    assert!(m.starts_with("invalid cv: range start 1 V"), "{m}");
    let t = charge_rates(&spec, &opts((4.1, 4.2, 0.1))).unwrap();
    assert_eq!(t.objective, "cost_per_flight_usd");
    assert_eq!(t.rows.len(), 4);
    assert!(t.absent.contains_key("cost_per_km_usd"));
    assert_eq!(t.best.len(), 1);
    assert!(t.best[0].cost_per_km_usd.is_none());
    // the CV axis acts (the ceiling moves the CV hold), and at either ceiling a faster charge
    // is never longer
    let at = |c: f64, v: f64| {
        t.rows
            .iter()
            .find(|r| r.c_rate == c && (r.cv_voltage_v - v).abs() < 1e-9)
            .unwrap()
            .turnaround_min
            .unwrap()
    };
    assert_ne!(at(1.0, 4.1), at(1.0, 4.2));
    for v in [4.1, 4.2] {
        assert!(
            at(2.0, v) <= at(1.0, v),
            "{v} V: {} vs {}",
            at(2.0, v),
            at(1.0, v)
        );
    }
}
#[test]
fn the_vtc6_charge_time_is_said_uncalibrated_once() {
    let r = simulate(&vah01("{ c_rate = 1.0, cv_voltage_v = 4.2 }")).unwrap();
    let w: Vec<_> = r
        .warnings
        .iter()
        .filter(|w| w.contains("uncalibrated"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    assert!(w[0].contains("cell_resistance_ohm") && w[0].contains("charge_resistance_ohm"));
    // a stated charge resistance (as from eaplan charge fit) is calibrated: no warning
    let mut s = vah01("{ c_rate = 1.0, cv_voltage_v = 4.2 }");
    s.pack.as_mut().unwrap().charge_resistance_ohm = Some(0.05);
    let r = simulate(&s).unwrap();
    assert!(
        r.warnings.iter().all(|w| !w.contains("uncalibrated")),
        "{:?}",
        r.warnings
    );
}

/// A fade law's charge term is not applied by a fleet (issue 20, not yet): the run says so once
/// per law flown at a rate where its factor is not 1, and not for a law without a term or with
/// its `c_ref` at the routes' rate (2C here).
#[test]
fn a_charge_term_the_fleet_does_not_apply_is_warned() {
    let text = taxi_text(16.0, "6");
    let plain = simulate(&FleetSpec::from_toml(&text, "fleet.toml").unwrap()).unwrap();
    assert!(
        !plain.warnings.iter().any(|w| w.contains("charge term")),
        "{:?}",
        plain.warnings
    );
    let term = |c_ref: &str| {
        text.replacen(
            "alpha = 1.0e-2\n",
            &format!("alpha = 1.0e-2\ncharge = {{ k = 0.5, c_ref = {c_ref} }}\n"),
            1,
        )
    };
    let at_rate = simulate(&FleetSpec::from_toml(&term("2.0"), "fleet.toml").unwrap()).unwrap();
    assert!(
        !at_rate.warnings.iter().any(|w| w.contains("charge term")),
        "{:?}",
        at_rate.warnings
    );
    let text = term("1.0");
    let with_term = FleetSpec::from_toml(&text, "fleet.toml").unwrap();
    let r = simulate(&with_term).unwrap();
    let said: Vec<_> = r
        .warnings
        .iter()
        .filter(|w| w.contains("charge term"))
        .collect();
    assert_eq!(said.len(), 1, "{:?}", r.warnings);
    assert!(
        said[0]
            .starts_with("battery \"nmc\": its charge term (k = 0.5, c_ref = 1 C) is not applied"),
        "{}",
        said[0]
    );
}

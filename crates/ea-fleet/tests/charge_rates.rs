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

/// `text` with the "nmc" battery's law given a charge term `charge = { k, c_ref }`, or its α
/// multiplied by `alpha_factor` instead.
fn nmc(text: &str, charge: Option<(f64, f64)>, alpha_factor: f64) -> FleetSpec {
    let law = format!("alpha = {:e}\n", 1.0e-2 * alpha_factor);
    let law = match charge {
        Some((k, c_ref)) => format!("{law}charge = {{ k = {k}, c_ref = {c_ref} }}\n"),
        None => law,
    };
    FleetSpec::from_toml(&text.replacen("alpha = 1.0e-2\n", &law, 1), "fleet.toml").unwrap()
}

/// A fade law's charge term wears every route's packs by `(c_rate / c_ref)^k` at the rate the
/// route charges them (issue 20, item 3 in a fleet): at `c_ref` (or `k = 0`) the fleet is the
/// one without a term, bit for bit; at 2C with `k = 0.5, c_ref = 1` it is the fleet whose law
/// is √2 times faster (the stress carried by the leg against the law scaled: every pack's life
/// within one flight and its end reason equal; rounding apart, they are the same product); a
/// battery without a term is said to be flown without charge wear, once per route.
#[test]
fn a_charge_term_wears_the_packs_of_every_route_at_its_rate() {
    let text = taxi_text(16.0, "6");
    let plain = simulate(&nmc(&text, None, 1.0)).unwrap();
    let absent: Vec<_> = plain
        .warnings
        .iter()
        .filter(|w| w.contains("has no charge term"))
        .collect();
    // both groups fly battery type "nmc-158" (law "nmc"), on the three routes
    assert_eq!(absent.len(), 3, "{:?}", plain.warnings);
    assert!(
        absent[0].starts_with("route \"short\": battery \"nmc\" has no charge term"),
        "{}",
        absent[0]
    );
    let rows = |r: &ea_fleet::FleetReport| {
        r.packs
            .iter()
            .map(|p| (p.pack.clone(), p.flights, p.end_reason, p.final_soh))
            .collect::<Vec<_>>()
    };
    // at c_ref, and with k = 0, the term's factor is exactly 1: the packs are the plain ones
    for (k, c_ref) in [(0.5, 2.0), (0.0, 1.0)] {
        let r = simulate(&nmc(&text, Some((k, c_ref)), 1.0)).unwrap();
        assert_eq!(rows(&r), rows(&plain), "k = {k}, c_ref = {c_ref}");
        assert_eq!(r.summary.cost_per_km_usd, plain.summary.cost_per_km_usd);
    }
    let worn = simulate(&nmc(&text, Some((0.5, 1.0)), 1.0)).unwrap();
    let scaled = simulate(&nmc(&text, None, 2f64.sqrt())).unwrap();
    let (w, s) = (rows(&worn), rows(&scaled));
    assert_eq!(w.len(), s.len());
    for (a, b) in w.iter().zip(&s) {
        assert_eq!((&a.0, a.2), (&b.0, b.2), "{a:?} {b:?}");
        assert!(a.1.abs_diff(b.1) <= 1, "{a:?} {b:?}");
    }
    assert!(
        worn.summary.packs_bought > plain.summary.packs_bought,
        "√2 faster fade buys more packs: {} vs {}",
        worn.summary.packs_bought,
        plain.summary.packs_bought
    );
    let nmc_life = |r: &ea_fleet::FleetReport| {
        let (n, f) = r
            .packs
            .iter()
            .filter(|p| p.tail.starts_with("city") && p.retired_day.is_some())
            .fold((0u64, 0u64), |(n, f), p| (n + 1, f + p.flights));
        f as f64 / n as f64
    };
    assert!(nmc_life(&worn) < 0.8 * nmc_life(&plain));
    assert!(
        !worn
            .warnings
            .iter()
            .any(|w| w.contains("route \"short\": battery \"nmc\" has no")),
        "{:?}",
        worn.warnings
    );
}

/// A charge rate outside the rates the term was fitted on is an extrapolation, said once per
/// route; inside them nothing is said.
#[test]
fn a_charge_rate_outside_the_terms_data_is_warned() {
    let text = taxi_text(16.0, "6").replacen(
        "alpha = 1.0e-2\n",
        "alpha = 1.0e-2\ncharge = { k = 0.3, c_ref = 1.0, c_rate = [0.5, 1.5] }\n",
        1,
    );
    let r = simulate(&FleetSpec::from_toml(&text, "fleet.toml").unwrap()).unwrap();
    let said: Vec<_> = r
        .warnings
        .iter()
        .filter(|w| w.contains("outside the charge rates"))
        .collect();
    assert_eq!(said.len(), 3, "{:?}", r.warnings);
    assert!(
        said[0].starts_with(
            "route \"short\": battery \"nmc\" is charged at 2 C, outside the charge rates its \
             charge term was fitted on (0.5 C to 1.5 C): its factor (c_rate / c_ref)^k = 1.231"
        ),
        "{}",
        said[0]
    );
    let inside = FleetSpec::from_toml(
        &text.replace("c_rate = [0.5, 1.5]", "c_rate = [0.5, 2.0]"),
        "f",
    )
    .unwrap();
    let r = simulate(&inside).unwrap();
    assert!(
        !r.warnings
            .iter()
            .any(|w| w.contains("outside the charge rates"))
    );
}

/// The wear is per route: charging the short route faster wears the packs of the group that
/// flies it (city: short + medium) and leaves the first packs of the group that does not
/// (regional: medium + long) as they were (its later packs wait on the spares pool the city
/// group draws on, so their days move).
#[test]
fn a_faster_charge_on_one_route_wears_only_the_packs_that_fly_it() {
    let text = taxi_text(16.0, "6");
    let base = nmc(&text, Some((0.5, 1.0)), 1.0);
    let packs = |c: f64, tails: &str| {
        let r = simulate(&with_rate(&base, "short", c)).unwrap();
        r.packs
            .iter()
            .filter(|p| p.tail.starts_with(tails))
            .map(|p| (p.pack.clone(), p.flights, p.final_soh.to_bits()))
            .collect::<Vec<_>>()
    };
    let mean =
        |v: &[(String, u64, u64)]| v.iter().map(|p| p.1 as f64).sum::<f64>() / v.len() as f64;
    let (slow, fast) = (packs(1.0, "city"), packs(3.0, "city"));
    assert!(
        fast.len() > slow.len() || mean(&fast) < mean(&slow),
        "city at 3C: {} packs, mean {} flights; at 1C: {} packs, mean {}",
        fast.len(),
        mean(&fast),
        slow.len(),
        mean(&slow)
    );
    let first = |v: Vec<(String, u64, u64)>| {
        v.into_iter()
            .filter(|p| p.0.ends_with("#1"))
            .map(|p| (p.0, p.1))
            .collect::<Vec<_>>()
    };
    let regional = first(packs(1.0, "regional"));
    assert!(!regional.is_empty());
    assert_eq!(regional, first(packs(3.0, "regional")));
}

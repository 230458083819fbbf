//! Segment-mission routes: a one-tail fleet equals the lifetime engine flight for flight
//! (capacity fade and resistance growth), and a route with both forms or neither is refused
//! naming the route.

use ea_fleet::{FleetSpec, simulate};
use ea_model::lifetime::{LifetimeOptions, StopReason, simulate_with};

mod common;

/// The VAH01 fleet of [`common::vah01_fleet`] over 10 years flying `route`.
fn vah01_fleet(route: &str) -> String {
    common::vah01_fleet(10, route)
}

/// The VAH01 segment route without a charge.
fn segment_route() -> String {
    common::vah01_route("")
}

#[test]
fn one_tail_on_a_segment_route_equals_the_lifetime_flight_for_flight() {
    let s = FleetSpec::from_toml(&vah01_fleet(&segment_route()), "f.toml").unwrap();
    let r = simulate(&s).unwrap();
    let sc = s.scenario().validate().unwrap();
    let f = sc.fades.iter().find(|f| f.name == "vah01").unwrap();
    assert!(f.resistance.is_some());
    let route = s.route[0].mission.as_ref().unwrap();
    let m = ea_fleet::spec::segment_route_mission(&sc, route, None).unwrap();
    let life = ea_model::with_law!(&f.fade, |law| simulate_with(
        &sc.battery,
        law,
        f.resistance,
        &m,
        &LifetimeOptions::default(),
        None
    ));
    // the VAH01 life ends on the landing voltage, as the measured cell did
    assert!(
        matches!(life.stop, StopReason::VoltageCutoff { .. }),
        "{:?}",
        life.stop
    );
    assert!(life.final_resistance_factor > 1.05, "{life:?}");
    let first = &r.packs[0];
    assert_eq!(first.flights, life.cycles, "{first:?} vs {life:?}");
    assert_eq!(first.final_soh, life.final_soh);
    assert_eq!(first.end_reason, "voltage-cutoff");
    // one flight a day: retired before the first flight after `cycles` flights
    assert_eq!(first.retired_day, Some(life.cycles as u32 + 1));
    assert_eq!(r.summary.cost_usd, 0.0);
    // without the resistance law the same pack lives longer: the fleet flies it
    let no_growth = simulate(
        &FleetSpec::from_toml(
            &vah01_fleet(&segment_route())
                .lines()
                .filter(|l| !l.starts_with("resistance = {") && !l.starts_with("resistance_alpha"))
                .collect::<Vec<_>>()
                .join("\n"),
            "f.toml",
        )
        .unwrap(),
    )
    .unwrap();
    assert!(
        no_growth.packs[0].flights > first.flights,
        "{} vs {}",
        no_growth.packs[0].flights,
        first.flights
    );
    // distance per flight is the segments' cruise distance: 0 for power segments
    assert_eq!(r.summary.distance_km, 0.0);
}

#[test]
fn a_route_with_both_forms_or_neither_is_refused_naming_it() {
    let both = segment_route().replace(
        "name = \"vah01\"\n",
        "name = \"vah01\"\nleg_km = 10.0\nspeed_kmh = 100.0\n",
    );
    let neither = "[[route]]\nname = \"vah01\"\nspeed_kmh = 100.0";
    let bad_kind = "[[route]]\nname = \"vah01\"\nmission = { kind = \"full-discharge\" }";
    let no_speed = "[[route]]\nname = \"vah01\"\nleg_km = 10.0";
    for (route, want) in [
        (both.as_str(), "route \"vah01\" has both leg_km and mission"),
        (neither, "route \"vah01\" has neither leg_km nor mission"),
        (
            bad_kind,
            "mission kind \"full-discharge\" is not a route mission",
        ),
        (no_speed, "route \"vah01\": a fixed leg needs speed_kmh"),
    ] {
        let e = FleetSpec::from_toml(&vah01_fleet(route), "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.toml:"), "{e}");
        assert!(e.contains(want), "{want}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
}

/// G1 (audit 2): a fleet that flies 0 km (power segments only) has no cost per km — not 0, not
/// infinite: it reports the cost per flight and per flight-hour, and a warning naming the
/// route; `optimize`, which minimises the cost per km, refuses it. A fleet that also flies a
/// fixed leg has a cost per km again.
#[test]
fn g1_zero_km_fleet_reports_cost_per_flight_and_hour_not_per_km() {
    let text = format!(
        "{}\n[cost]\npack_usd_per_kwh = 1500.0\nhourly_usd = 30.0\n",
        vah01_fleet(&segment_route())
    );
    let s = FleetSpec::from_toml(&text, "f.toml").unwrap();
    let r = simulate(&s).unwrap();
    let m = &r.summary;
    assert_eq!(m.distance_km, 0.0);
    assert_eq!(m.cost_per_km_usd, None);
    let net = m.cost_usd - m.residual_value_usd;
    assert!(net > 0.0 && net.is_finite(), "{m:?}");
    assert_eq!(m.cost_per_flight_usd, net / m.flights as f64);
    assert_eq!(m.cost_per_flight_hour_usd, net / m.flight_hours);
    // 30 USD per aircraft-hour dominates: a little above 30 USD per flight-hour.
    assert!((30.0..31.0).contains(&m.cost_per_flight_hour_usd), "{m:?}");
    let w: Vec<&String> = r.warnings.iter().filter(|w| w.contains("0 km")).collect();
    assert_eq!(w.len(), 1, "{:?}", r.warnings);
    assert!(
        w[0].contains("route \"vah01\" flies power segments"),
        "{}",
        w[0]
    );
    let e = ea_fleet::optimize(&s, &ea_fleet::OptimizeOptions::default()).unwrap_err();
    assert_eq!(e.kind(), ea_fleet::ErrorKind::BadInput, "{e}");
    assert!(e.to_string().contains("this fleet flies 0 km"), "{e}");
    // With fixed legs beside it (the example fleet), the fleet flies km: a cost per km, no
    // warning.
    let mixed = ea_fleet::EXAMPLE_TOML.replace(
        "[spares]",
        "[[route]]\nname = \"lift\"\nmission = { kind = \"segments\", segment = [ { name = \
         \"hover\", power_w = 50000.0, duration_s = 60.0 } ] }\n\n[[group]]\nname = \
         \"lifter\"\ntails = 2\nbattery = \"sqrt\"\nflights = [ { route = \"lift\", per_day \
         = 4 } ]\n\n[spares]",
    );
    let r = simulate(&FleetSpec::from_toml(&mixed, "f.toml").unwrap()).unwrap();
    assert!(r.summary.distance_km > 0.0);
    let per_km = r.summary.cost_per_km_usd.expect("a cost per km");
    assert!(per_km.is_finite() && per_km > 0.0, "{per_km}");
    assert!(
        !r.warnings.iter().any(|w| w.contains("0 km")),
        "{:?}",
        r.warnings
    );
}

//! The turnaround (issue 20, item 4): a route's charge, its ground time and the operating day
//! ([`ea_fleet::turnaround`]).

use ea_fleet::{FleetSpec, simulate};

mod common;
use common::{air_taxi, taxi_with};

fn report_json(text: &str) -> serde_json::Value {
    let s = FleetSpec::from_toml(text, "fleet.toml").unwrap();
    serde_json::to_value(simulate(&s).unwrap()).unwrap()
}

fn err(text: &str) -> String {
    FleetSpec::from_toml(text, "fleet.toml")
        .unwrap_err()
        .to_string()
}

/// `v` without its turnaround rows and warnings (what the turnaround adds).
fn flown(mut v: serde_json::Value) -> serde_json::Value {
    let o = v.as_object_mut().unwrap();
    o.remove("turnaround");
    o.remove("warnings");
    v
}

#[test]
fn a_fleet_without_a_turnaround_has_no_turnaround_rows() {
    let v = report_json(&air_taxi());
    assert!(v.get("turnaround").is_none());
}

#[test]
fn a_schedule_that_fits_its_day_is_the_same_fleet_bit_for_bit() {
    let base = report_json(&air_taxi());
    let with = report_json(&taxi_with(
        "operating_hours_per_day = 16.0",
        "ground_min = 10.0\ncharge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
    ));
    assert_eq!(flown(base.clone()), flown(with.clone()));
    let rows = with["turnaround"].as_array().unwrap();
    // city flies short and medium, regional medium and long
    assert_eq!(rows.len(), 4);
    for r in rows {
        let t = r["turnaround_min"].as_f64().unwrap();
        let c = r["charge_min"].as_f64().unwrap();
        assert!((t - c - 10.0).abs() < 1e-9, "{r}");
        assert!(r["day_h"].as_f64().unwrap() <= 16.0);
        assert!(r["cv_min"].is_null(), "nominal pack: CC only");
    }
    let w: Vec<&str> = with["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        w.iter()
            .any(|w| w.starts_with("route \"short\": the pack has no cell curve")),
        "{w:?}"
    );
}

#[test]
fn the_nominal_charge_is_the_charge_drawn_over_the_cc_current() {
    // CC time = q / (c_rate · I_1C): doubling the rate halves it; the flight's charge is the
    // energy of the flight at the nominal voltage, so q / Q0 = the route's first DOD.
    let one = report_json(&taxi_with(
        "",
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2 }",
    ));
    let two = report_json(&taxi_with(
        "",
        "charge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
    ));
    for (a, b) in one["turnaround"]
        .as_array()
        .unwrap()
        .iter()
        .zip(two["turnaround"].as_array().unwrap())
    {
        let (ca, cb) = (a["cc_min"].as_f64().unwrap(), b["cc_min"].as_f64().unwrap());
        assert!((ca / cb - 2.0).abs() < 1e-12, "{ca} {cb}");
        // at 1C the CC minutes are 60 × the DOD of the flight
        let dod = ca / 60.0;
        assert!(dod > 0.05 && dod < 0.8, "{dod}");
    }
    let short = &one["turnaround"][0];
    assert_eq!(short["route"], "short");
    // the short flight: 2 min of hover and 25 km at 200 km/h, 9.5 min
    assert!((short["flight_min"].as_f64().unwrap() - 9.5).abs() < 1e-9);
}

#[test]
fn per_day_beyond_the_day_is_refused_in_one_line_naming_group_route_and_limit() {
    // city: 6 short + 4 medium; with a 2 h charge at C/2 ... a 4 h day cannot hold them
    let text = taxi_with(
        "operating_hours_per_day = 2.0",
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2 }",
    );
    let e = err(&text);
    assert!(!e.contains('\n'), "{e}");
    assert!(e.starts_with("fleet.toml:"), "{e}");
    assert!(
        e.contains("group[0].flights[") && e.contains(".per_day = "),
        "{e}"
    );
    assert!(e.contains("group \"city\" flies route \""), "{e}");
    assert!(e.contains("operating day of 2 h"), "{e}");
    assert!(e.contains("at most "), "{e}");
    assert!(e.contains(" min "), "{e}");
}

#[test]
fn per_day_max_flies_what_fits_and_equals_the_same_count_written() {
    let max = taxi_with("operating_hours_per_day = 8.0", "ground_min = 5.0").replace(
        "{ route = \"short\", per_day = 6 }",
        "{ route = \"short\", per_day = \"max\" }",
    );
    let s = FleetSpec::from_toml(&max, "fleet.toml").unwrap();
    let r = simulate(&s).unwrap();
    let row = r
        .turnaround
        .iter()
        .find(|t| t.group == "city" && t.route == "short")
        .unwrap();
    assert!(row.per_day_max);
    // 8 h less 4 medium flights of 14 + 5 min leave 404 min: 27 of 9.5 + 5 min (14.5)
    let medium = 4.0 * (14.0 + 5.0);
    let want = ((480.0 - medium) / 14.5f64).floor() as u32;
    assert_eq!(row.per_day, want);
    assert!(
        row.day_h <= 8.0 && row.day_h + 14.5 / 60.0 > 8.0,
        "{}",
        row.day_h
    );
    assert!(
        r.warnings.iter().any(|w| w.contains(&format!(
            "per_day = \"max\" flies route \"short\" {want} times a day"
        ))),
        "{:?}",
        r.warnings
    );
    let written = max.replace(
        "{ route = \"short\", per_day = \"max\" }",
        &format!("{{ route = \"short\", per_day = {want} }}"),
    );
    assert_eq!(flown(report_json(&max)), flown(report_json(&written)));
}

#[test]
fn per_day_max_needs_a_day_room_for_one_flight_and_only_one_entry() {
    let one = air_taxi().replace(
        "{ route = \"short\", per_day = 6 }",
        "{ route = \"short\", per_day = \"max\" }",
    );
    let e = err(&one);
    assert!(
        e.contains("group[0].flights[0].per_day = \"max\": needs an operating day"),
        "{e}"
    );
    let two = one.replace(
        "{ route = \"medium\", per_day = 4 }",
        "{ route = \"medium\", per_day = \"max\" }",
    );
    let e = err(&two.replace("seed = 19\n", "seed = 19\noperating_hours_per_day = 8.0\n"));
    assert!(e.contains("group[0].flights[1].per_day = \"max\""), "{e}");
    assert!(e.contains("one flights entry at \"max\""), "{e}");
    // 4 medium flights of 14 min fill 56 min of a 1 h day: less than one short flight left
    let tight = one.replace("seed = 19\n", "seed = 19\noperating_hours_per_day = 1.0\n");
    let e = err(&tight);
    assert!(e.contains("less than one flight of route \"short\""), "{e}");
    assert!(!e.contains('\n'));
}

#[test]
fn bad_turnaround_values_are_refused_naming_key_value_unit_and_range() {
    let cases = [
        (
            taxi_with("", "ground_min = -1.0"),
            "route[0].ground_min = -1 min: expected a finite number from 0 to 1440",
        ),
        (
            taxi_with("", "ground_min = nan"),
            "route[0].ground_min = NaN min",
        ),
        (
            taxi_with("operating_hours_per_day = 0.0", ""),
            "fleet.operating_hours_per_day = 0 h: expected a finite number in (0, 24]",
        ),
        (
            taxi_with("operating_hours_per_day = 25.0", ""),
            "fleet.operating_hours_per_day = 25 h",
        ),
        (
            taxi_with("", "charge = { c_rate = 50.0, cv_voltage_v = 4.2 }"),
            "route[0].charge.c_rate = 50 C: expected a finite number from 0.01 to 20",
        ),
        (
            taxi_with(
                "",
                "charge = { c_rate = 1.0, cv_voltage_v = 4.2, to_soc = 0.8 }",
            ),
            "route[0].charge.to_soc = 0.8: a partial charge needs a voltage-aware [pack]",
        ),
        (
            air_taxi().replace(
                "in_service_from_year = 2",
                "in_service_from_year = 2\noperating_hours_per_day = -3.0",
            ),
            "group[1].operating_hours_per_day = -3 h",
        ),
    ];
    for (text, want) in cases {
        let e = err(&text);
        assert!(e.contains(want), "want {want}\n got {e}");
        assert!(e.starts_with("fleet.toml:"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}

/// The VAH01 protocol as a one-tail fleet over 3 years ([`common::vah01_fleet`]), with
/// `route_extra` (e.g. its `charge`) on its route.
fn vah01_fleet(route_extra: &str) -> String {
    common::vah01_fleet(3, &common::vah01_route(route_extra))
}

#[test]
fn a_segment_route_charges_by_the_cell_model_and_a_full_charge_flies_as_before() {
    let base = report_json(&vah01_fleet(""));
    let full = report_json(&vah01_fleet(
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2 }",
    ));
    assert_eq!(flown(base.clone()), flown(full.clone()));
    let row = &full["turnaround"][0];
    let (cc, cv) = (
        row["cc_min"].as_f64().unwrap(),
        row["cv_min"].as_f64().unwrap(),
    );
    assert!(cc > 0.0 && cv > 0.0, "{row}");
    // the same charge as the segments mission's own [mission.charge] gives
    let spec = FleetSpec::from_toml(
        &vah01_fleet("charge = { c_rate = 1.0, cv_voltage_v = 4.2 }"),
        "f.toml",
    )
    .unwrap();
    let sc = spec.scenario().validate().unwrap();
    let m = spec.route[0].flown_mission(true).unwrap();
    let leg = ea_fleet::spec::segment_route_mission(&sc, &m, None).unwrap();
    let q0 = sc.battery.capacity_c();
    let t = leg.charge_time(leg.first_charge_c(q0), q0, 1.0).unwrap();
    assert_eq!(cc, t.cc_s / 60.0);
    assert_eq!(cv, t.cv_s / 60.0);
    // a faster charge never takes longer; the flight is 16.3 min
    let fast = report_json(&vah01_fleet(
        "charge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
    ));
    assert!(fast["turnaround"][0]["charge_min"].as_f64() <= row["charge_min"].as_f64());
    assert!((row["flight_min"].as_f64().unwrap() - 980.0 / 60.0).abs() < 1e-9);
    // a lower ceiling on a segment route: the energy window of ea-model, fewer flights
    let low = report_json(&vah01_fleet(
        "charge = { c_rate = 1.0, cv_voltage_v = 4.0 }",
    ));
    let flights = |v: &serde_json::Value| v["summary"]["flights"].as_u64().unwrap();
    assert!(flights(&low) <= flights(&full));
    // the mission's own charge is the same charge; both at once are refused
    let own = vah01_fleet("").replace(
        "] }\n\n[[group]]",
        "], charge = { c_rate = 1.0, cv_voltage_v = 4.2 } }\n\n[[group]]",
    );
    assert_eq!(flown(report_json(&own)), flown(full.clone()));
    assert_eq!(report_json(&own)["turnaround"], full["turnaround"]);
    let both = vah01_fleet("charge = { c_rate = 1.0, cv_voltage_v = 4.2 }").replace(
        "] }\n\n[[group]]",
        "], charge = { c_rate = 1.0, cv_voltage_v = 4.2 } }\n\n[[group]]",
    );
    assert!(
        err(&both).contains("states a charge twice"),
        "{}",
        err(&both)
    );
}

/// The VAH01 fleet with its route a fixed leg of 10 km at 50 km/h flown by a small UAV on the
/// VTC6 cell, `route_extra` on the route.
fn vtc6_leg_fleet(route_extra: &str) -> String {
    vah01_fleet(route_extra)
        .replace(
            "mission = { kind = \"segments\", segment = [\n  { name = \"takeoff\", power_w = 54.0, duration_s = 75.0 },\n  { name = \"cruise\", power_w = 16.0, duration_s = 800.0 },\n  { name = \"landing\", power_w = 54.0, duration_s = 105.0 },\n] }",
            "leg_km = 10.0\nspeed_kmh = 50.0",
        )
        .replace("mass_kg = 600.0", "mass_kg = 0.6")
        .replace("wing_area_m2 = 10.0", "wing_area_m2 = 0.3")
        .replace("capacity_ah = 3.089338", "capacity_ah = 3.089338\neol_soh = 0.8")
}

#[test]
fn a_fixed_leg_on_a_pack_flies_the_charge_s_window_as_a_scenario_s_leg_does() {
    let base = report_json(&vtc6_leg_fleet(""));
    let full = report_json(&vtc6_leg_fleet(
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2 }",
    ));
    // a full charge flies the same fleet
    assert_eq!(flown(base.clone()), flown(full.clone()));
    let flights = |v: &serde_json::Value| v["summary"]["flights"].as_u64().unwrap();
    let packs = |v: &serde_json::Value| v["summary"]["packs_bought"].as_u64();
    // a lower ceiling and a partial charge: accepted, never more flights per pack
    let charge_min = |v: &serde_json::Value| v["turnaround"][0]["charge_min"].as_f64().unwrap();
    for c in [
        "charge = { c_rate = 1.0, cv_voltage_v = 4.0 }",
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2, to_soc = 0.6 }",
    ] {
        let low = report_json(&vtc6_leg_fleet(c));
        assert!(flights(&low) <= flights(&full), "{c}");
        assert!(packs(&low) >= packs(&full), "{c}: {low}");
        // the window is flown and charged: a charge that stops lower is a different charge
        assert_ne!(charge_min(&low), charge_min(&full), "{c}");
    }
    // a partial charge stops before the CV hold
    let part = report_json(&vtc6_leg_fleet(
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2, to_soc = 0.6 }",
    ));
    assert_eq!(
        part["turnaround"][0]["cv_min"].as_f64(),
        Some(0.0),
        "{part}"
    );
    // a ceiling the cell model refuses: the scenario's words, named by the route's key
    let e = err(&vtc6_leg_fleet(
        "charge = { c_rate = 1.0, cv_voltage_v = 4.3 }",
    ));
    assert!(
        e.contains(
            "route[0].charge.cv_voltage_v: 4.3 V is above the pack's full_voltage_v = 4.2 V"
        ),
        "{e}"
    );
    assert!(!e.contains('\n'));
}

#[test]
fn the_end_of_life_charge_is_never_shorter_with_resistance_growth() {
    // the VAH01 law grows the resistance: the aged pack's charge is longer
    for text in [
        vah01_fleet("charge = { c_rate = 1.0, cv_voltage_v = 4.2 }"),
        vtc6_leg_fleet("charge = { c_rate = 1.0, cv_voltage_v = 4.2 }"),
    ] {
        let v = report_json(&text);
        let row = &v["turnaround"][0];
        let (fresh, eol) = (
            row["charge_min"].as_f64().unwrap(),
            row["charge_min_eol"].as_f64().unwrap(),
        );
        assert!(eol > fresh, "{row}");
        let g = row["ground_min"].as_f64().unwrap();
        assert!((row["turnaround_min_eol"].as_f64().unwrap() - (eol + g)).abs() < 1e-9);
    }
    // no resistance growth, no fade of the charge drawn (nominal voltage, CC only): equal
    let v = report_json(&taxi_with(
        "operating_hours_per_day = 16.0",
        "ground_min = 10.0\ncharge = { c_rate = 2.0, cv_voltage_v = 4.2 }",
    ));
    for row in v["turnaround"].as_array().unwrap() {
        assert_eq!(row["charge_min_eol"], row["charge_min"], "{row}");
        assert_eq!(row["turnaround_min_eol"], row["turnaround_min"], "{row}");
    }
    // a day that fits at the end of life: no warning of it
    let w = v["warnings"].to_string();
    assert!(!w.contains("at the end of life"), "{w}");
}

#[test]
fn a_day_that_overflows_at_the_end_of_life_is_warned_not_refused() {
    // one flight of 16.3 min and its charge: fresh about 56 min; give a day that fits it fresh
    // and not at the end of life (the aged charge is longer)
    let probe = report_json(&vah01_fleet(
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2 }",
    ));
    let row = &probe["turnaround"][0];
    let (f, fresh, eol) = (
        row["flight_min"].as_f64().unwrap(),
        row["turnaround_min"].as_f64().unwrap(),
        row["turnaround_min_eol"].as_f64().unwrap(),
    );
    let hours = (f + 0.5 * (fresh + eol)) / 60.0;
    let text = vah01_fleet("charge = { c_rate = 1.0, cv_voltage_v = 4.2 }").replace(
        "dod_max = 0.9\n",
        &format!("dod_max = 0.9\noperating_hours_per_day = {hours}\n"),
    );
    let v = report_json(&text);
    let w = v["warnings"].to_string();
    assert!(
        w.contains("group \\\"solo\\\": at the end of life its packs charge longer"),
        "{w}"
    );
    assert!(w.contains("0 of its 1 flights a day fit then"), "{w}");
    // the fleet flown is the one without the day (the rule only warns)
    let free = report_json(&vah01_fleet(
        "charge = { c_rate = 1.0, cv_voltage_v = 4.2 }",
    ));
    assert_eq!(flown(v), flown(free));
}

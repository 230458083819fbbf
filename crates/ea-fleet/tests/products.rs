//! Batteries as products (issue 19, item 1): a `[[battery_type]]` prices and weighs its pack,
//! and with `[aircraft] operating_mass_kg` the pack's mass enters every flight's power.
//! Invariants: a dearer type never lowers the cost; a heavier pack never lowers the energy a
//! flight draws; a type that states only the defaults gives the numbers of its `[[fade]]`.

use ea_fleet::{FleetSpec, simulate};

/// The `fleet init` example with `extra` appended and every group flying `battery`.
fn example_with(extra: &str, battery: &str) -> String {
    let mut text = String::new();
    for line in ea_fleet::EXAMPLE_TOML.lines() {
        if line.starts_with("battery = ") {
            text.push_str(&format!("battery = \"{battery}\"\n"));
        } else {
            text.push_str(line);
            text.push('\n');
        }
    }
    text.push_str(extra);
    text
}

/// The E-Fan of the built-in presets written out, with the mass split: 467 kg without the pack.
const SPLIT_AIRCRAFT: &str = "\n[aircraft]\noperating_mass_kg = 467.0\nwing_area_m2 = 10.0\n\
    air_density_kg_m3 = 1.1\nefficiency = 0.68\ncd0 = 0.025\nk = 0.039\n";

fn run(text: &str) -> ea_fleet::FleetReport {
    simulate(&FleetSpec::from_toml(text, "f.toml").unwrap()).unwrap()
}

fn err(text: &str) -> String {
    FleetSpec::from_toml(text, "f.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn a_type_with_only_defaults_gives_the_numbers_of_its_fade() {
    let plain = run(&example_with("", "sqrt"));
    let typed = run(&example_with(
        "\n[[battery_type]]\nname = \"cells-a\"\nfade = \"sqrt\"\n",
        "cells-a",
    ));
    // the pool is named by the type; every number is the same, bit for bit
    assert_eq!(plain.summary, typed.summary);
    assert_eq!(plain.cost_split, typed.cost_split);
    assert_eq!(plain.per_year, typed.per_year);
    assert_eq!(plain.packs, typed.packs);
    // a price per pack equal to the [cost] price per kWh: the same money
    let priced = run(&example_with(
        "\n[[battery_type]]\nname = \"cells-a\"\nfade = \"sqrt\"\npack_usd = 30000.0\n",
        "cells-a",
    ));
    // 1500 USD/kWh × 80 Ah × 250 V = 30 000 USD
    assert_eq!(plain.summary, priced.summary);
}

#[test]
fn a_dearer_type_never_lowers_the_cost() {
    let mut last: Option<ea_fleet::FleetReport> = None;
    for usd in [0.0, 10_000.0, 20_000.0, 40_000.0, 80_000.0] {
        let r = run(&example_with(
            &format!("\n[[battery_type]]\nname = \"t\"\nfade = \"sqrt\"\npack_usd = {usd:.1}\n"),
            "t",
        ));
        if let Some(p) = &last {
            // the same packs, each dearer: more battery money, and the residual value cannot
            // make up for it (it is at most the price of the packs still held)
            assert_eq!(r.summary.packs_bought, p.summary.packs_bought);
            assert!(r.cost_split.battery_usd > p.cost_split.battery_usd);
            let (a, b) = (
                r.summary.cost_per_km_usd.unwrap(),
                p.summary.cost_per_km_usd.unwrap(),
            );
            assert!(a >= b, "{usd} USD: {a} < {b} USD/km");
            assert!(r.summary.cost_usd >= p.summary.cost_usd);
        }
        last = Some(r);
    }
    // twice the price per kWh: at least the cost
    let one = run(&example_with(
        "\n[[battery_type]]\nname = \"t\"\nfade = \"sqrt\"\nusd_per_kwh = 700.0\n",
        "t",
    ));
    let two = run(&example_with(
        "\n[[battery_type]]\nname = \"t\"\nfade = \"sqrt\"\nusd_per_kwh = 1400.0\n",
        "t",
    ));
    assert!(two.summary.cost_per_km_usd >= one.summary.cost_per_km_usd);
    assert!((two.cost_split.battery_usd - 2.0 * one.cost_split.battery_usd).abs() < 1e-6);
}

/// A one-group fleet flying `route` with a pack of `mass_kg` on the split aircraft.
fn heavy(route: &str, mass_kg: f64, mtow: &str) -> String {
    format!(
        "{SPLIT_AIRCRAFT}{mtow}disk_area_m2 = 6.0\nfigure_of_merit = 0.7\n\n\
         [fleet]\nyears = 1\ndod_max = 0.9\n\n{route}\n\n\
         [[battery_type]]\nname = \"t\"\nfade = \"sqrt\"\npack_mass_kg = {mass_kg:.1}\n\n\
         [[group]]\nname = \"g\"\ntails = 2\nbattery = \"t\"\n\
         flights = [ {{ route = \"r\", per_day = 2 }} ]\n"
    )
}

const LEG: &str = "[[route]]\nname = \"r\"\nleg_km = 30.0\nspeed_kmh = 120.0";
const HOVER_CRUISE: &str = "[[route]]\nname = \"r\"\nmission = { kind = \"segments\", segment = [\n\
    { name = \"up\", kind = \"hover\", duration_s = 40.0 },\n\
    { name = \"cruise\", distance_km = 20.0, speed_kmh = 130.0 },\n\
    { name = \"down\", kind = \"hover\", duration_s = 40.0 },\n] }";

#[test]
fn a_heavier_pack_never_lowers_the_power_of_a_flight() {
    for route in [LEG, HOVER_CRUISE] {
        let mut last = 0.0;
        for mass in [60.0, 100.0, 133.0, 180.0, 250.0] {
            let r = run(&heavy(route, mass, ""));
            // energy per flight = power × time at the pack: fixed durations and distances, so
            // the power of the flight
            let per_flight = r.summary.energy_kwh / r.summary.flights as f64;
            assert!(
                per_flight > last,
                "{route}: {mass} kg draws {per_flight} kWh a flight, no more than {last}"
            );
            last = per_flight;
        }
    }
    // the split at the E-Fan's own pack mass (600 − 467 = 133 kg) flies the E-Fan of the
    // presets: the same energy as the unsplit file
    let split = run(&heavy(LEG, 133.0, ""));
    let plain = run(
        "[fleet]\nyears = 1\ndod_max = 0.9\n[[route]]\nname = \"r\"\nleg_km = 30.0\n\
         speed_kmh = 120.0\n[[group]]\nname = \"g\"\ntails = 2\nbattery = \"sqrt\"\n\
         flights = [ { route = \"r\", per_day = 2 } ]\n",
    );
    assert!((split.summary.energy_kwh / plain.summary.energy_kwh - 1.0).abs() < 1e-12);
}

#[test]
fn a_pack_too_heavy_for_the_aircraft_is_refused_in_one_line() {
    let e = err(&heavy(LEG, 200.0, "max_takeoff_mass_kg = 600.0\n"));
    assert!(!e.contains('\n'), "{e}");
    assert!(
        e.contains("group[0].battery = \"t\": a pack of 200 kg on 467 kg operating mass makes 667 kg, more than [aircraft] max_takeoff_mass_kg = 600 kg"),
        "{e}"
    );
    assert!(e.starts_with("f.toml:"), "{e}");
    // within the limit it flies
    run(&heavy(LEG, 133.0, "max_takeoff_mass_kg = 600.0\n"));
}

#[test]
fn bad_battery_types_name_the_key_value_unit_and_range() {
    let typed = |keys: &str| {
        example_with(
            &format!("\n[[battery_type]]\nname = \"t\"\nfade = \"sqrt\"\n{keys}\n"),
            "t",
        )
    };
    for (keys, want) in [
        ("pack_usd = -1.0", "battery_type[0].pack_usd"),
        ("pack_usd = 1e308", "1e308"),
        ("usd_per_kwh = 1e9", "battery_type[0].usd_per_kwh"),
        ("capacity_ah = 0.0", "battery_type[0].capacity_ah"),
        ("pack_usd = 1.0\nusd_per_kwh = 2.0", "give one of the two"),
        ("pack_mass_kg = 100.0", "operating_mass_kg"),
    ] {
        let e = err(&typed(keys));
        assert!(e.contains(want), "{keys}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    let e = err(&typed("specific_energy_wh_per_kg = 5.0").replacen(
        "\n[battery]\n",
        &format!("{SPLIT_AIRCRAFT}\n[battery]\n"),
        1,
    ));
    assert!(
        e.contains("battery_type[0].specific_energy_wh_per_kg") && e.contains("Wh/kg"),
        "{e}"
    );
    // unknown fade, a name used twice, both masses, and a bare [[fade]] under the split
    let e = err(&example_with(
        "\n[[battery_type]]\nname = \"t\"\nfade = \"sqrtt\"\n",
        "t",
    ));
    assert!(
        e.contains("battery_type[0].fade = \"sqrtt\": unknown fade law"),
        "{e}"
    );
    let e = err(&example_with(
        "\n[[battery_type]]\nname = \"sqrt\"\nfade = \"sqrt\"\n",
        "sqrt",
    ));
    assert!(e.contains("also a [[fade]] name"), "{e}");
    let e = err(&heavy(LEG, 100.0, "mass_kg = 600.0\n"));
    assert!(
        e.contains("aircraft.mass_kg = 600 kg and operating_mass_kg = 467 kg are both given"),
        "{e}"
    );
    let e = err(&heavy(LEG, 100.0, "").replace("battery = \"t\"", "battery = \"sqrt\""));
    assert!(e.contains("this battery states no mass"), "{e}");
    // an unknown battery lists the types too
    let e = err(&example_with(
        "\n[[battery_type]]\nname = \"t\"\nfade = \"sqrt\"\n",
        "nope",
    ));
    assert!(
        e.contains("[[battery_type]] names t or the [[fade]] names"),
        "{e}"
    );
}

#[test]
fn a_file_with_types_and_the_split_round_trips() {
    let text = heavy(HOVER_CRUISE, 120.0, "max_takeoff_mass_kg = 700.0\n");
    let a = FleetSpec::from_toml(&text, "f.toml").unwrap();
    let again = FleetSpec::from_toml(&toml::to_string(&a).unwrap(), "g.toml").unwrap();
    assert_eq!(simulate(&a).unwrap(), simulate(&again).unwrap());
}

//! `ea_fleet::optimize` against brute force on its own grid.

use ea_fleet::{FleetSpec, OptimizeOptions, optimize, simulate};

const FLEET: &str = r#"
[[fade]]
name = "lin"
law = "linear"
alpha = 4.0e-4
calendar_per_sqrt_day = 0.002

[[fade]]
name = "root"
law = "sqrt"
alpha = 8.0e-3

[fleet]
years = 2

[[route]]
name = "r"
leg_km = 40.0
speed_kmh = 100.0

[[group]]
name = "g"
tails = 4
battery = "lin"
flights = [ { route = "r", per_day = 5 } ]

[cost]
pack_usd_per_kwh = 1500.0
energy_usd_per_kwh = 0.2
swap_usd = 300.0
hourly_usd = 20.0
"#;

fn cost_at(spec: &FleetSpec, v: f64, battery: &str) -> f64 {
    let mut s = spec.clone();
    s.route[0].speed_kmh = Some(v);
    s.group[0].battery = battery.into();
    simulate(&s).map_or(f64::INFINITY, |r| r.summary.cost_per_km_usd.unwrap())
}

#[test]
fn optimum_is_no_worse_than_any_grid_point_and_is_what_simulate_gives() {
    let spec = FleetSpec::from_toml(FLEET, "opt.toml").unwrap();
    let opts = OptimizeOptions {
        speed_min_kmh: 80.0,
        speed_max_kmh: 180.0,
        speed_step_kmh: 5.0,
        batteries: vec!["all".into()],
        ..OptimizeOptions::default()
    };
    let o = optimize(&spec, &opts).unwrap();
    let r = &o.routes[0];
    assert_eq!(r.speed_kmh, 100.0);
    assert!((80.0..=180.0).contains(&r.best_speed_kmh));
    let best_battery = &o.groups[0].best_battery;
    // Brute force over the grid and both batteries.
    let mut brute = f64::INFINITY;
    for b in ["lin", "root"] {
        for k in 0..=20 {
            brute = brute.min(cost_at(&spec, 80.0 + 5.0 * f64::from(k), b));
        }
    }
    assert!(
        o.best_cost_per_km_usd <= brute * (1.0 + 1e-12),
        "{o:?} vs {brute}"
    );
    // The reported optimum is what a plain simulation at that speed and battery gives.
    let again = cost_at(&spec, r.best_speed_kmh, best_battery);
    assert!((again / o.best_cost_per_km_usd - 1.0).abs() < 1e-12);
    // And the file's cost is what the file gives.
    let file = simulate(&spec).unwrap().summary.cost_per_km_usd.unwrap();
    assert_eq!(o.file_cost_per_km_usd, file);
    assert!((o.saving_usd_per_km - (file - o.best_cost_per_km_usd)).abs() < 1e-12);
    // An interior optimum: neither end of the range, and no bound to warn about.
    assert!(r.best_speed_kmh > 80.0 && r.best_speed_kmh < 180.0, "{r:?}");
    assert!(o.warnings.is_empty(), "{:?}", o.warnings);
}

#[test]
fn bad_requests_are_refused() {
    let spec = FleetSpec::from_toml(FLEET, "opt.toml").unwrap();
    let o = OptimizeOptions {
        speed_step_kmh: 0.0,
        ..Default::default()
    };
    assert!(optimize(&spec, &o).is_err());
    let o = OptimizeOptions {
        speed_min_kmh: 300.0,
        ..Default::default()
    };
    assert!(optimize(&spec, &o).is_err());
    let o = OptimizeOptions {
        batteries: vec!["nimh".into()],
        ..Default::default()
    };
    let e = optimize(&spec, &o).unwrap_err().to_string();
    assert!(e.contains("unknown battery \"nimh\""), "{e}");
}

/// G2 (audit 2): the answer lies in the range searched. With the file's speed (100 km/h)
/// above the range 60..90 km/h, the best speed is in the range; when the file's fleet is
/// cheaper, a warning says so and the saving is negative; an optimum at the top of the range
/// warns; a range where nothing flies the route is `Infeasible`.
#[test]
fn g2_answer_lies_in_the_range_searched_or_warns() {
    let spec = FleetSpec::from_toml(FLEET, "opt.toml").unwrap();
    let opts = OptimizeOptions {
        speed_min_kmh: 60.0,
        speed_max_kmh: 90.0,
        speed_step_kmh: 5.0,
        batteries: vec!["lin".into()],
        ..OptimizeOptions::default()
    };
    let o = optimize(&spec, &opts).unwrap();
    let r = &o.routes[0];
    assert!((60.0..=90.0).contains(&r.best_speed_kmh), "{r:?}");
    assert_eq!(o.file_cost_per_km_usd, cost_at(&spec, 100.0, "lin"));
    assert!(
        (o.saving_usd_per_km - (o.file_cost_per_km_usd - o.best_cost_per_km_usd)).abs() < 1e-15
    );
    // the interior optimum of the first test lies above 90 km/h: the top of this range is best
    assert_eq!(r.best_speed_kmh, 90.0, "{r:?}");
    assert!(o.best_cost_per_km_usd > o.file_cost_per_km_usd, "{o:?}");
    assert!(o.saving_usd_per_km < 0.0);
    assert!(
        o.warnings.iter().any(|w| w.starts_with(
            "the file's speeds (r at 100 km/h, outside the range searched, 60..90 km/h)"
        )),
        "{:?}",
        o.warnings
    );
    assert!(
        o.warnings.iter().any(|w| w
            .contains("route \"r\": the best speed, 90 km/h, is the top of the range searched")),
        "{:?}",
        o.warnings
    );
    // Nothing in 2000..3000 km/h flies the 40 km leg within dod_max: infeasible, naming it.
    let far = OptimizeOptions {
        speed_min_kmh: 2000.0,
        speed_max_kmh: 3000.0,
        speed_step_kmh: 500.0,
        ..opts
    };
    let e = optimize(&spec, &far).unwrap_err();
    assert_eq!(e.kind(), ea_fleet::ErrorKind::Infeasible, "{e}");
    let e = e.to_string();
    assert!(
        e.starts_with(
            "no speed in 2000..3000 km/h can fly route \"r\" (40 km) within dod_max 50 %"
        ),
        "{e}"
    );
    assert!(
        e.contains("the shallowest first flight, at 2000 km/h, needs DOD"),
        "{e}"
    );
}

/// A small eVTOL fleet (the mass split, a battery type): hover + cruise + hover routes whose
/// cruise speed `fleet optimize` searches (issue 19, item 4).
fn evtol(speed_kmh: f64, extra_types: &str) -> String {
    format!(
        r#"
[aircraft]
operating_mass_kg = 1500.0
max_takeoff_mass_kg = 2400.0
wing_area_m2 = 10.7
air_density_kg_m3 = 1.1
efficiency = 0.8
cd0 = 0.03
k = 0.045
disk_area_m2 = 40.0
figure_of_merit = 0.7

[battery]
capacity_ah = 225.7
voltage_v = 700.0
eol_soh = 0.8

[[fade]]
name = "nmc"
law = "sqrt"
alpha = 1.0e-2

[[battery_type]]
name = "nmc-158"
fade = "nmc"
pack_usd = 95000.0
specific_energy_wh_per_kg = 225.0
{extra_types}
[fleet]
years = 2
dod_max = 0.8

[[route]]
name = "short"
mission = {{ kind = "segments", segment = [
  {{ name = "up", kind = "hover", duration_s = 60.0 }},
  {{ name = "cruise", distance_km = 25.0, speed_kmh = {speed_kmh:.1} }},
  {{ name = "down", kind = "hover", duration_s = 60.0 }},
] }}

[[route]]
name = "long"
mission = {{ kind = "segments", segment = [
  {{ name = "up", kind = "hover", duration_s = 60.0 }},
  {{ name = "cruise", distance_km = 60.0, speed_kmh = {speed_kmh:.1} }},
  {{ name = "down", kind = "hover", duration_s = 60.0 }},
] }}

[[group]]
name = "g"
tails = 2
battery = "nmc-158"
flights = [ {{ route = "short", per_day = 4 }}, {{ route = "long", per_day = 3 }} ]

[cost]
energy_usd_per_kwh = 0.12
hourly_usd = 200.0
"#
    )
}

fn grid(lo: f64, hi: f64, step: f64) -> OptimizeOptions {
    OptimizeOptions {
        speed_min_kmh: lo,
        speed_max_kmh: hi,
        speed_step_kmh: step,
        batteries: vec!["all".into()],
        ..OptimizeOptions::default()
    }
}

/// The fleet cost per km with route `short` at `a` and `long` at `b` km/h, by simulation of the
/// file with the two cruise speeds written in (the reference: not the optimiser's overrides).
fn segment_cost(a: f64, b: f64) -> f64 {
    // `{a:?}`: the shortest text that reads back as the same f64
    let text = evtol(200.0, "")
        .replacen(
            "distance_km = 25.0, speed_kmh = 200.0",
            &format!("distance_km = 25.0, speed_kmh = {a:?}"),
            1,
        )
        .replacen(
            "distance_km = 60.0, speed_kmh = 200.0",
            &format!("distance_km = 60.0, speed_kmh = {b:?}"),
            1,
        );
    simulate(&FleetSpec::from_toml(&text, "ref.toml").unwrap())
        .map_or(f64::INFINITY, |r| r.summary.cost_per_km_usd.unwrap())
}

#[test]
fn segment_routes_get_their_cruise_speed_optimised_inside_the_range() {
    let spec = FleetSpec::from_toml(&evtol(200.0, ""), "evtol.toml").unwrap();
    let o = optimize(&spec, &grid(150.0, 260.0, 10.0)).unwrap();
    for r in &o.routes {
        assert_eq!(r.mission, "segments");
        assert!(r.optimised, "{r:?}");
        assert_eq!(r.speed_kmh, 200.0);
        assert!((150.0..=260.0).contains(&r.best_speed_kmh), "{r:?}");
    }
    let (a, b) = (o.routes[0].best_speed_kmh, o.routes[1].best_speed_kmh);
    // what simulate gives at the answer, written into the file
    let at = segment_cost(a, b);
    assert!(
        (at / o.best_cost_per_km_usd - 1.0).abs() < 1e-12,
        "{at} vs {o:?}"
    );
    // no worse than any point of the grid (brute force over both routes' speeds)
    let mut brute = f64::INFINITY;
    for i in 0..12 {
        for j in 0..12 {
            brute = brute.min(segment_cost(
                150.0 + 10.0 * f64::from(i),
                150.0 + 10.0 * f64::from(j),
            ));
        }
    }
    assert!(
        o.best_cost_per_km_usd <= brute * (1.0 + 1e-12),
        "{o:?} vs {brute}"
    );
    assert!(o.best_cost_per_km_usd <= o.file_cost_per_km_usd);
    // inside the range and off its ends: no bound warning
    assert!(
        !o.warnings.iter().any(|w| w.contains("range searched")),
        "{:?}",
        o.warnings
    );
}

#[test]
fn segment_speeds_on_a_bound_or_below_stall_say_so() {
    let spec = FleetSpec::from_toml(&evtol(200.0, ""), "evtol.toml").unwrap();
    // far too slow a range: the best is its top, and it lies below the stall speed (≈ 154 km/h
    // at 2,202 kg); the file's 200 km/h, outside the range, costs less
    let o = optimize(&spec, &grid(100.0, 130.0, 10.0)).unwrap();
    for r in &o.routes {
        assert!((100.0..=130.0).contains(&r.best_speed_kmh), "{r:?}");
    }
    let all = o.warnings.join("\n");
    assert!(
        all.contains("route \"long\": the best speed, 130 km/h, is the top of the range searched"),
        "{all}"
    );
    assert!(all.contains("route \"short\": the best speed, 129.848 km/h, is within one grid step of the top of the range searched"), "{all}");
    assert!(all.contains("the file's speeds (short at 200 km/h, long at 200 km/h, outside the range searched, 100..130 km/h)"), "{all}");
    assert!(all.contains("route \"long\" of group \"g\" (2202 kg at take-off): 1 of 1 speeds (from 130 km/h) are below the stall speed of about 154 km/h"), "{all}");
    assert!(o.saving_usd_per_km < 0.0);
    // a simulation below stall warns too
    let slow = FleetSpec::from_toml(&evtol(120.0, ""), "slow.toml").unwrap();
    let w = simulate(&slow).unwrap().warnings.join("\n");
    assert!(w.contains("route \"long\" of group \"g\""), "{w}");
    assert!(w.contains("below the stall speed"), "{w}");
    // no speed of the range flies: infeasible (exit 3), naming the route
    let e = optimize(&spec, &grid(15.0, 25.0, 5.0)).unwrap_err();
    assert_eq!(e.kind(), ea_fleet::ErrorKind::Infeasible, "{e}");
    assert!(
        e.to_string()
            .contains("its segments, cruising at that speed"),
        "{e}"
    );
}

#[test]
fn a_battery_too_heavy_to_choose_says_why() {
    let heavy = "\n[[battery_type]]\nname = \"lfp-158\"\nfade = \"nmc\"\npack_usd = 10.0\n\
                 specific_energy_wh_per_kg = 150.0\n";
    let spec = FleetSpec::from_toml(&evtol(200.0, heavy), "evtol.toml").unwrap();
    let o = optimize(&spec, &grid(180.0, 220.0, 20.0)).unwrap();
    // nearly free, but 1,053 kg on 1,500 kg is more than the 2,400 kg limit
    assert_eq!(o.groups[0].best_battery, "nmc-158");
    let all = o.warnings.join("\n");
    assert!(
        all.contains("group \"g\" cannot fly battery \"lfp-158\" (not chosen)"),
        "{all}"
    );
    assert!(all.contains("max_takeoff_mass_kg = 2400 kg"), "{all}");
}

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

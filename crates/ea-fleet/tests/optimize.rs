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
    // An interior optimum: neither end of the range.
    assert!(r.best_speed_kmh > 80.0 && r.best_speed_kmh < 180.0, "{r:?}");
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

//! The forecast procurement policy (issue 19, item 5) against order-on-retirement on a wave
//! fleet: every pack installed on day 1, the first packs retiring together, a 90-day lead time.

use ea_fleet::{FleetSpec, simulate};

fn wave(spares: u32, policy: &str, margin: u32, spread: f64, law: &str) -> String {
    let fade = match law {
        "sqrt" => "law = \"sqrt\"\nalpha = 2.41e-3",
        "linear" => "law = \"linear\"\nalpha = 2.86e-5",
        _ => "law = \"sqrt-exp\"\nalpha = 2.0e-3\nalpha_exp = 3.1e-5\nbeta = 1000.0",
    };
    let policy = if policy == "forecast" {
        format!("policy = \"forecast\"\nmargin_days = {margin}\n")
    } else {
        String::new()
    };
    format!(
        "[[fade]]\nname = \"b\"\n{fade}\ncalendar_per_sqrt_day = 0.001\n\
         [fleet]\nyears = 5\nseed = 7\n\
         [[route]]\nname = \"r\"\nleg_km = 40.0\nspeed_kmh = 120.0\n\
         [[group]]\nname = \"taxi\"\ntails = 40\nbattery = \"b\"\nalpha_spread = {spread}\n\
         flights = [ {{ route = \"r\", per_day = 8 }} ]\n\
         [spares]\ninitial = {spares}\nlead_time_days = 90\n{policy}\
         [cost]\npack_usd_per_kwh = 400.0\nlost_flight_usd = 900.0\n"
    )
}

fn run(text: &str) -> ea_fleet::FleetReport {
    simulate(&FleetSpec::from_toml(text, "wave.toml").unwrap()).unwrap()
}

#[test]
fn forecast_never_loses_more_flights_than_on_retirement_on_a_wave_fleet() {
    let mut rows = Vec::new();
    for law in ["sqrt", "linear", "sqrt-exp"] {
        for spread in [0.0, 0.1, 0.3] {
            for spares in [0, 2, 8] {
                for margin in [0, 30] {
                    let base = run(&wave(spares, "on-retirement", 0, spread, law));
                    let ahead = run(&wave(spares, "forecast", margin, spread, law));
                    let (b, a) = (&base.summary, &ahead.summary);
                    assert!(
                        a.flights_lost <= b.flights_lost,
                        "{law} σ {spread} spares {spares} margin {margin}: forecast loses {} > {}",
                        a.flights_lost,
                        b.flights_lost
                    );
                    // every pack ordered ahead that is still in service at the end is a pack
                    // bought beyond what on-retirement buys
                    let in_service = ahead
                        .packs
                        .iter()
                        .filter(|p| p.retired_day.is_none())
                        .count();
                    assert!(a.packs_bought <= b.packs_bought + in_service as u64);
                    rows.push((
                        law,
                        spread,
                        spares,
                        margin,
                        b.flights_lost,
                        a.flights_lost,
                        b.packs_bought,
                        a.packs_bought,
                    ));
                }
            }
        }
    }
    // the wave: on-retirement with no spare loses flights that forecast keeps
    let (_, _, _, _, lost_b, lost_a, _, _) = rows[0];
    assert!(lost_b > 0 && lost_a < lost_b, "{:?}", rows[0]);
    for r in &rows {
        println!("{r:?}");
    }
}

#[test]
fn forecast_orders_are_booked_as_orders_and_bad_keys_are_refused() {
    let r = run(&wave(0, "forecast", 0, 0.1, "sqrt"));
    let orders: u64 = r.per_year.iter().map(|y| y.orders).sum();
    assert_eq!(orders, r.summary.packs_bought);
    let capex: f64 = r.per_year.iter().map(|y| y.capex_usd).sum();
    assert!((capex / r.cost_split.battery_usd - 1.0).abs() < 1e-12);
    // orders run ahead of retirements in the wave's first year of retirements
    assert!(
        r.per_year.iter().any(|y| y.orders > y.retirements),
        "{:?}",
        r.per_year
    );
    for (from, to, want) in [
        (
            "policy = \"forecast\"",
            "policy = \"later\"",
            "unknown variant `later`",
        ),
        (
            "margin_days = 0",
            "margin_days = 99999",
            "spares.margin_days = 99999 days: expected 0..=1825",
        ),
    ] {
        let text = wave(0, "forecast", 0, 0.1, "sqrt").replace(from, to);
        let e = FleetSpec::from_toml(&text, "wave.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
    let text = wave(0, "on-retirement", 0, 0.1, "sqrt").replace(
        "lead_time_days = 90\n",
        "lead_time_days = 90\nmargin_days = 5\n",
    );
    let e = FleetSpec::from_toml(&text, "wave.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a margin applies only to policy = \"forecast\""),
        "{e}"
    );
}

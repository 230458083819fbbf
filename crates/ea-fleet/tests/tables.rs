//! The tables a planner reads (issue 19, item 3): groups and routes add up to the fleet, a
//! one-group one-route fleet's rows are its summary, and a group entering service later flies
//! as a shorter fleet of its own.

use ea_fleet::{FleetSpec, simulate};

fn run(text: &str) -> ea_fleet::FleetReport {
    simulate(&FleetSpec::from_toml(text, "f.toml").unwrap()).unwrap()
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        "{what}: {a} vs {b}"
    );
}

#[test]
fn groups_and_routes_add_up_to_the_fleet() {
    for lead in ["60", "200"] {
        let text = ea_fleet::EXAMPLE_TOML
            .replace("lead_time_days = 60 ", &format!("lead_time_days = {lead} "))
            .replace("[cost]\n", "[cost]\nlost_flight_usd = 300.0\n");
        let r = run(&text);
        let s = &r.summary;
        assert_eq!(r.groups.len(), 2);
        let sum =
            |f: &dyn Fn(&ea_fleet::report::GroupRow) -> f64| r.groups.iter().map(f).sum::<f64>();
        close(sum(&|g| g.cost_usd), s.cost_usd, "group cost");
        close(
            sum(&|g| g.residual_value_usd),
            s.residual_value_usd,
            "group residual",
        );
        close(sum(&|g| g.distance_km), s.distance_km, "group km");
        close(sum(&|g| g.flight_hours), s.flight_hours, "group hours");
        assert_eq!(r.groups.iter().map(|g| g.flights).sum::<u64>(), s.flights);
        assert_eq!(
            r.groups.iter().map(|g| g.flights_lost).sum::<u64>(),
            s.flights_lost
        );
        let spares = 2; // one per pack type
        assert_eq!(
            r.groups.iter().map(|g| g.packs_bought).sum::<u64>() + spares,
            s.packs_bought
        );
        // routes: hop (shuttle only) and city (both groups)
        assert_eq!(r.routes.len(), 2);
        let net = s.cost_usd - s.residual_value_usd;
        close(
            r.routes.iter().map(|x| x.net_cost_usd).sum(),
            net,
            "route cost",
        );
        close(
            r.routes.iter().map(|x| x.distance_km).sum(),
            s.distance_km,
            "route km",
        );
        close(
            r.routes.iter().map(|x| x.flight_hours).sum(),
            s.flight_hours,
            "route hours",
        );
        close(
            r.routes.iter().map(|x| x.energy_kwh).sum(),
            s.energy_kwh,
            "route energy",
        );
        assert_eq!(r.routes.iter().map(|x| x.flights).sum::<u64>(), s.flights);
        // the per-tail rows agree: each group's flights are its tails'
        for g in &r.groups {
            let tails: u64 = r
                .tails
                .iter()
                .filter(|t| t.group == g.group)
                .map(|t| t.flights)
                .sum();
            assert_eq!(tails, g.flights);
        }
        // hop flies 30 km, city 50 km: the km of a route are its flights × its leg
        let hop = r.routes.iter().find(|x| x.route == "hop").unwrap();
        close(hop.distance_km, 30.0 * hop.flights as f64, "hop km");
        let city = r.routes.iter().find(|x| x.route == "city").unwrap();
        close(city.distance_km, 50.0 * city.flights as f64, "city km");
    }
}

#[test]
fn one_group_on_one_route_has_the_summary_as_its_rows() {
    let r = run(
        "[fleet]\nyears = 6\n[[route]]\nname = \"r\"\nleg_km = 40.0\nspeed_kmh = 120.0\n\
         [[group]]\nname = \"g\"\ntails = 5\nbattery = \"sqrt\"\nalpha_spread = 0.2\n\
         flights = [ { route = \"r\", per_day = 3 } ]\n\
         [spares]\ninitial = 1\nlead_time_days = 30\n\
         [cost]\npack_usd_per_kwh = 500.0\nenergy_usd_per_kwh = 0.2\nhourly_usd = 40.0\nswap_usd = 100.0\n",
    );
    let (s, g, x) = (&r.summary, &r.groups[0], &r.routes[0]);
    close(g.cost_usd, s.cost_usd, "cost");
    close(
        g.cost_per_km_usd.unwrap(),
        s.cost_per_km_usd.unwrap(),
        "group per km",
    );
    close(
        x.cost_per_km_usd.unwrap(),
        s.cost_per_km_usd.unwrap(),
        "route per km",
    );
    close(
        x.cost_per_flight_usd.unwrap(),
        s.cost_per_flight_usd,
        "route per flight",
    );
    close(
        x.cost_per_flight_hour_usd.unwrap(),
        s.cost_per_flight_hour_usd,
        "route per hour",
    );
}

#[test]
fn a_group_entering_service_later_flies_as_a_shorter_fleet() {
    let fleet = |years: u32, from: u32| {
        format!(
            "[fleet]\nyears = {years}\nseed = 3\n[[route]]\nname = \"r\"\nleg_km = 40.0\n\
             speed_kmh = 120.0\n[[group]]\nname = \"g\"\ntails = 7\nbattery = \"sqrt\"\n\
             alpha_spread = 0.2\nin_service_from_year = {from}\n\
             flights = [ {{ route = \"r\", per_day = 4 }} ]\n\
             [spares]\ninitial = 1\nlead_time_days = 40\n[cost]\npack_usd_per_kwh = 500.0\n"
        )
    };
    for lives in [false, true] {
        let sim = |t: &str| {
            let spec = FleetSpec::from_toml(t, "f.toml").unwrap();
            if lives {
                ea_fleet::simulate_with_lives(&spec).unwrap()
            } else {
                simulate(&spec).unwrap()
            }
        };
        let late = sim(&fleet(6, 3));
        let short = sim(&fleet(4, 1));
        // years 1 and 2: no flight; the spare of day 1 (500 USD/kWh × 20 kWh) is all they buy
        let (y1, y2) = (&late.per_year[0], &late.per_year[1]);
        assert_eq!(
            (y1.flights, y1.orders, y1.capex_usd),
            (0, 1, 10_000.0),
            "{y1:?}"
        );
        assert_eq!((y2.flights, y2.orders, y2.capex_usd), (0, 0, 0.0), "{y2:?}");
        assert_eq!(y1.mean_soh_end, None);
        for (a, b) in late.per_year[2..].iter().zip(&short.per_year) {
            assert_eq!(a.flights, b.flights);
            assert_eq!(a.flights_lost, b.flights_lost);
            assert_eq!(a.replacements, b.replacements);
            assert_eq!(a.retirements, b.retirements);
            assert_eq!(a.mean_soh_end, b.mean_soh_end);
        }
        // its first packs are bought in year 3, with the year's orders
        assert_eq!(late.per_year[2].orders, short.per_year[0].orders - 1);
        assert_eq!(
            late.per_year[2].capex_usd,
            short.per_year[0].capex_usd - 10_000.0
        );
        let days = |r: &ea_fleet::FleetReport| {
            r.packs
                .iter()
                .map(|p| (p.installed_day, p.retired_day, p.flights))
                .collect::<Vec<_>>()
        };
        let shifted: Vec<_> = days(&short)
            .into_iter()
            .map(|(i, r, n)| (i + 730, r.map(|d| d + 730), n))
            .collect();
        assert_eq!(days(&late), shifted);
        assert_eq!(late.summary.packs_bought, short.summary.packs_bought);
    }
    let e = FleetSpec::from_toml(&fleet(6, 7), "f.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("group[0].in_service_from_year = 7: expected a year of the horizon, 1..=6"),
        "{e}"
    );
}

#[test]
fn compare_gives_the_difference_of_two_plans() {
    let a = FleetSpec::from_toml(ea_fleet::EXAMPLE_TOML, "a.toml").unwrap();
    let b = FleetSpec::from_toml(
        &ea_fleet::EXAMPLE_TOML
            .replace("lead_time_days = 60 ", "lead_time_days = 200 ")
            .replace("[cost]\n", "[cost]\nlost_flight_usd = 500.0\n"),
        "b.toml",
    )
    .unwrap();
    let same = ea_fleet::compare::compare(&a, &a).unwrap();
    for h in &same.headline {
        assert_eq!(h.difference, Some(0.0), "{h:?}");
    }
    let c = ea_fleet::compare::compare(&a, &b).unwrap();
    let (ra, rb) = (simulate(&a).unwrap(), simulate(&b).unwrap());
    let row = |m: &str| c.headline.iter().find(|h| h.metric == m).unwrap().clone();
    let lost = row("flights_lost");
    assert_eq!(lost.a, Some(ra.summary.flights_lost as f64));
    assert_eq!(lost.b, Some(rb.summary.flights_lost as f64));
    assert_eq!(
        lost.difference,
        Some(rb.summary.flights_lost as f64 - ra.summary.flights_lost as f64)
    );
    let km = row("cost_per_km_usd");
    assert_eq!(
        km.difference,
        Some(rb.summary.cost_per_km_usd.unwrap() - ra.summary.cost_per_km_usd.unwrap())
    );
    assert_eq!(
        km.change_pct,
        Some(100.0 * km.difference.unwrap() / km.a.unwrap())
    );
    assert_eq!(c.per_year.len(), 8);
    for (y, (x, z)) in c.per_year.iter().zip(ra.per_year.iter().zip(&rb.per_year)) {
        assert_eq!(y.cost_difference_usd, Some(z.cost_usd - x.cost_usd));
        assert_eq!(y.b_flights_lost, Some(z.flights_lost));
    }
    // a shorter plan: its later years are none, never 0
    let short = FleetSpec::from_toml(
        &ea_fleet::EXAMPLE_TOML.replace("years = 8 ", "years = 3 "),
        "s.toml",
    )
    .unwrap();
    let c = ea_fleet::compare::compare(&a, &short).unwrap();
    assert_eq!(c.per_year.len(), 8);
    assert_eq!(c.per_year[5].b_cost_usd, None);
    assert_eq!(c.per_year[5].cost_difference_usd, None);
    // the short plan retires no pack: no mean pack life, no difference
    let m = c
        .headline
        .iter()
        .find(|h| h.metric == "mean_pack_flights")
        .unwrap();
    assert_eq!((m.b, m.difference), (None, None));
    assert!(
        c.warnings
            .iter()
            .any(|w| w.starts_with("plan B: no pack retired")),
        "{:?}",
        c.warnings
    );
}

//! The spares pool's optional rules (issue 19): shelf ageing (rule 3), a cap on the orders of a
//! year (rule 5), and the forecast policy on the air-taxi operator of the issue.

use ea_fleet::{Engine, FleetReport, FleetSpec, simulate, simulate_with_lives};

/// A wave fleet: 40 tails whose first packs retire together, a 90-day lead time; `extra` is
/// added to `[spares]`.
fn wave(tails: u32, years: u32, spares: u32, spread: f64, extra: &str) -> String {
    format!(
        "[[fade]]\nname = \"b\"\nlaw = \"sqrt\"\nalpha = 2.41e-3\ncalendar_per_sqrt_day = 0.001\n\
         [fleet]\nyears = {years}\nseed = 7\n\
         [[route]]\nname = \"r\"\nleg_km = 40.0\nspeed_kmh = 120.0\n\
         [[group]]\nname = \"taxi\"\ntails = {tails}\nbattery = \"b\"\nalpha_spread = {spread}\n\
         flights = [ {{ route = \"r\", per_day = 8 }} ]\n\
         [spares]\ninitial = {spares}\nlead_time_days = 90\n{extra}\
         [cost]\npack_usd_per_kwh = 400.0\nlost_flight_usd = 900.0\n"
    )
}

fn run(text: &str) -> FleetReport {
    simulate(&FleetSpec::from_toml(text, "pool.toml").unwrap()).unwrap()
}

/// [`run`] by the exact engine (`--exact`): what the tests that hold a lane fleet bit for bit
/// to the `Life` store (which a shelf-fade fleet flies in) compare.
fn run_exact(text: &str) -> FleetReport {
    let mut s = FleetSpec::from_toml(text, "pool.toml").unwrap();
    s.engine = Engine::Exact;
    simulate(&s).unwrap()
}

// ---------------------------------------------------------------------------------------------
// Shelf ageing
// ---------------------------------------------------------------------------------------------

#[test]
fn shelf_fade_off_reproduces_the_fleet_of_today_exactly() {
    for (spares, spread) in [(0, 0.0), (3, 0.1), (8, 0.3)] {
        let today = run(&wave(40, 5, spares, spread, ""));
        let off = run(&wave(40, 5, spares, spread, "shelf_fade_per_year = 0.0\n"));
        assert_eq!(off, today, "spares {spares} σ {spread}");
        assert!(today.packs.iter().all(|p| p.installed_soh == 1.0));
    }
}

#[test]
fn a_pack_that_never_waits_on_the_shelf_does_not_age() {
    // No initial spares and no lead time: every pack goes to the shelf and onto its tail on
    // the day it is ordered. The fleet then flies in the Life store (shelf fade on) and equals
    // the vector lanes' fleet without shelf fade bit for bit.
    let today =
        run_exact(&wave(40, 5, 0, 0.1, "").replace("lead_time_days = 90", "lead_time_days = 0"));
    let aged = run_exact(
        &wave(40, 5, 0, 0.1, "shelf_fade_per_year = 0.03\n")
            .replace("lead_time_days = 90", "lead_time_days = 0"),
    );
    // the two stores fly every pack alike; their sums of hours, km and energy may differ in
    // the last bit (summed flight by flight, or as counts times a flight)
    assert_eq!(aged.packs, today.packs);
    assert_eq!(aged.tails, today.tails);
    let (a, t) = (&aged.summary, &today.summary);
    assert_eq!(
        (a.flights, a.flights_lost, a.packs_bought),
        (t.flights, t.flights_lost, t.packs_bought)
    );
    for (x, y) in [
        (a.cost_usd, t.cost_usd),
        (a.energy_kwh, t.energy_kwh),
        (a.residual_value_usd, t.residual_value_usd),
        (a.cost_per_km_usd.unwrap(), t.cost_per_km_usd.unwrap()),
    ] {
        assert!((x / y - 1.0).abs() < 1e-12, "{x} vs {y}");
    }
    let mut spec = FleetSpec::from_toml(&wave(40, 5, 0, 0.1, ""), "w").unwrap();
    spec.engine = Engine::Exact;
    assert_eq!(
        simulate_with_lives(&spec).unwrap().packs,
        simulate(&spec).unwrap().packs
    );
}

#[test]
fn a_spare_that_waited_enters_service_at_the_stated_soh_and_is_valued_by_it() {
    // The reference, written from the rule: one tail, one spare on the shelf from day 1; its
    // first pack retires on day D (as without shelf fade: the first pack does not wait), the
    // spare is installed that day at SOH 1 − s (D − 1)/365.
    let s = 0.04;
    let text = |extra: &str| wave(1, 8, 1, 0.0, extra);
    let plain = run_exact(&text(""));
    let aged = run_exact(&text(&format!("shelf_fade_per_year = {s}\n")));
    let d = plain.packs[0].retired_day.unwrap();
    assert_eq!(aged.packs[0], plain.packs[0]);
    let second = &aged.packs[1];
    assert_eq!(second.installed_day, d);
    let want = 1.0 - s * f64::from(d - 1) / 365.0;
    assert_eq!(second.installed_soh, want, "{second:?}");
    // it starts lower, so it retires sooner (the limit is the same)
    let plain_second = &plain.packs[1];
    assert!(
        second.flights < plain_second.flights,
        "{second:?} vs {plain_second:?}"
    );

    // Residual value: two spares that wait the whole horizon (a year in which no pack
    // retires), each worth price · (SOH − eol)/(1 − eol) at SOH 1 − s · 365/365.
    let one_year = |extra: &str| run_exact(&wave(1, 1, 2, 0.0, extra));
    let fresh = one_year("");
    let old = one_year(&format!("shelf_fade_per_year = {s}\n"));
    assert!(fresh.packs.iter().all(|p| p.retired_day.is_none()));
    // one tail's pack and two spares, all bought on day 1
    let price = fresh.cost_split.battery_usd / 3.0;
    let eol = 0.8;
    let shelf_soh: f64 = 1.0 - s * 365.0 / 365.0;
    let in_service = fresh.summary.residual_value_usd - 2.0 * price;
    let want = in_service + 2.0 * price * ((shelf_soh - eol) / (1.0 - eol));
    let got = old.summary.residual_value_usd;
    assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
    assert!(got < fresh.summary.residual_value_usd);
}

#[test]
fn a_spare_spent_on_the_shelf_retires_unflown_and_the_run_goes_on() {
    // 50 % a year: a spare older than 146 days is below the 80 % end of life when it is taken.
    let r = run(&wave(40, 5, 6, 0.1, "shelf_fade_per_year = 0.5\n"));
    let unflown: Vec<_> = r.packs.iter().filter(|p| p.flights == 0).collect();
    assert!(!unflown.is_empty());
    for p in &unflown {
        assert!(p.installed_soh < 0.8, "{p:?}");
        assert_eq!(p.retired_day, Some(p.installed_day), "{p:?}");
        assert_eq!(p.end_reason, "eol", "{p:?}");
    }
    let e = FleetSpec::from_toml(
        &wave(40, 5, 6, 0.1, "shelf_fade_per_year = 0.8\n"),
        "w.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("spares.shelf_fade_per_year") && e.contains("0.8") && e.contains("per year"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
}

// ---------------------------------------------------------------------------------------------
// A cap on the orders of a year
// ---------------------------------------------------------------------------------------------

#[test]
fn a_cap_never_lowers_the_flights_lost_and_a_cap_that_never_binds_changes_nothing() {
    for policy in ["", "policy = \"forecast\"\nmargin_days = 30\n"] {
        for spares in [0, 4] {
            let free = run(&wave(40, 5, spares, 0.0, policy));
            let most = free.per_year.iter().map(|y| y.orders).max().unwrap();
            // year 1 also books the day-1 purchases; a cap of `most` never binds
            let unbinding = run(&wave(
                40,
                5,
                spares,
                0.0,
                &format!("{policy}max_orders_per_year = {most}\n"),
            ));
            assert_eq!(unbinding, free, "{policy} spares {spares}");
            let mut binding = 0;
            for cap in [1, 3, 8, 20] {
                let capped = run(&wave(
                    40,
                    5,
                    spares,
                    0.0,
                    &format!("{policy}max_orders_per_year = {cap}\n"),
                ));
                let (c, f) = (&capped.summary, &free.summary);
                assert!(
                    c.flights_lost >= f.flights_lost,
                    "{policy} spares {spares} cap {cap}: {} < {}",
                    c.flights_lost,
                    f.flights_lost
                );
                // every year keeps to the cap (year 1 beside its day-1 purchases)
                for y in &capped.per_year {
                    let day1 = if y.year == 1 {
                        40 + u64::from(spares)
                    } else {
                        0
                    };
                    assert!(y.orders - day1 <= cap, "cap {cap}: {y:?}");
                }
                if c.flights_lost > f.flights_lost {
                    binding += 1;
                    assert!(
                        capped
                            .warnings
                            .iter()
                            .any(|w| w.contains("max_orders_per_year")),
                        "{:?}",
                        capped.warnings
                    );
                }
            }
            assert!(binding > 0, "{policy} spares {spares}: no cap binds");
        }
    }
    let e = FleetSpec::from_toml(&wave(4, 2, 0, 0.0, "max_orders_per_year = 0\n"), "w.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("spares.max_orders_per_year = 0: expected at least 1"),
        "{e}"
    );
}

#[test]
fn orders_held_back_are_placed_the_next_year_and_paid_then() {
    let free = run(&wave(40, 5, 0, 0.0, ""));
    let capped = run(&wave(40, 5, 0, 0.0, "max_orders_per_year = 5\n"));
    let orders = |r: &FleetReport| r.per_year.iter().map(|y| y.orders).sum::<u64>();
    // each order is placed once: at most as many in all, the rest still waiting at the end
    assert!(orders(&capped) <= orders(&free));
    assert_eq!(orders(&capped), capped.summary.packs_bought);
    let capex: f64 = capped.per_year.iter().map(|y| y.capex_usd).sum();
    assert!((capex / capped.cost_split.battery_usd - 1.0).abs() < 1e-12);
    for y in &capped.per_year[1..] {
        assert!(y.orders <= 5, "{y:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// The forecast policy on the air-taxi operator of the issue
// ---------------------------------------------------------------------------------------------

const AIR_TAXI: &str = include_str!("../../../examples/fleet-air-taxi/fleet.toml");

#[test]
fn forecast_never_loses_more_flights_than_on_retirement_on_the_air_taxi_fleet() {
    let base = FleetSpec::from_toml(AIR_TAXI, "fleet-air-taxi.toml").unwrap();
    for spares in [0, 4, 12] {
        let mut on_ret = base.clone();
        on_ret.spares.as_mut().unwrap().initial = spares;
        let mut ahead = on_ret.clone();
        let sp = ahead.spares.as_mut().unwrap();
        sp.policy = ea_fleet::Policy::Forecast;
        sp.margin_days = 30;
        let (b, a) = (simulate(&on_ret).unwrap(), simulate(&ahead).unwrap());
        let (bs, as_) = (&b.summary, &a.summary);
        assert!(
            as_.flights_lost <= bs.flights_lost,
            "spares {spares}: forecast loses {} > {}",
            as_.flights_lost,
            bs.flights_lost
        );
        // When it buys more packs: every retirement is one order, placed at the retirement
        // (on-retirement) or ahead of it (forecast); forecast also orders ahead of packs still
        // in service at the end (on the shelf or on order then, at full residual value), and
        // the flights it keeps wear out more packs within the horizon.
        let retired = |r: &ea_fleet::FleetReport| {
            r.packs.iter().filter(|p| p.retired_day.is_some()).count() as u64
        };
        let in_service = a.packs.iter().filter(|p| p.retired_day.is_none()).count() as u64;
        let first = 40 + u64::from(spares);
        assert_eq!(bs.packs_bought, first + retired(&b), "spares {spares}");
        let ahead_of_in_service = as_.packs_bought - (first + retired(&a));
        assert!(ahead_of_in_service <= in_service, "spares {spares}");
        assert!(
            retired(&a) >= retired(&b) && as_.flights >= bs.flights,
            "spares {spares}"
        );
        println!(
            "spares {spares}: flights lost {} -> {}, packs bought {} -> {} ({} more retired by \
             the flights kept, {ahead_of_in_service} ordered ahead of packs in service at the end)",
            bs.flights_lost,
            as_.flights_lost,
            bs.packs_bought,
            as_.packs_bought,
            retired(&a) - retired(&b),
        );
    }
}

// ---------------------------------------------------------------------------------------------
// fleet optimize over the policy and the spares
// ---------------------------------------------------------------------------------------------

#[test]
fn optimize_over_policy_and_spares_is_no_worse_than_any_candidate() {
    use ea_fleet::{OptimizeOptions, Policy, optimize};
    let text = wave(12, 5, 1, 0.1, "").replace("lost_flight_usd = 900.0", "lost_flight_usd = 60.0");
    let spec = FleetSpec::from_toml(&text, "w.toml").unwrap();
    let opts = OptimizeOptions {
        speed_min_kmh: 120.0,
        speed_max_kmh: 120.0,
        speed_step_kmh: 1.0,
        batteries: Vec::new(),
        policies: vec![Policy::OnRetirement, Policy::Forecast],
        spares: Some((0, 6, 2)),
    };
    let o = optimize(&spec, &opts).unwrap();
    let sp = o.spares.as_ref().unwrap();
    let cost = |p: Policy, n: u32| {
        let mut s = spec.clone();
        let x = s.spares.as_mut().unwrap();
        x.policy = p;
        x.initial = n;
        simulate(&s).unwrap().summary.cost_per_km_usd.unwrap()
    };
    let best = Policy::from_name(sp.best_policy).unwrap();
    assert_eq!(cost(best, sp.best_spares), o.best_cost_per_km_usd);
    // brute force over the whole grid: nothing cheaper
    for p in [Policy::OnRetirement, Policy::Forecast] {
        for n in [0, 2, 4, 6] {
            assert!(cost(p, n) >= o.best_cost_per_km_usd, "{p:?} {n}: {o:?}");
        }
    }
    assert!(
        o.groups
            .iter()
            .all(|g| g.best_spares == Some(sp.best_spares))
    );
    // a range whose top is chosen warns; policies that cannot differ tie, with a warning
    let dear = FleetSpec::from_toml(
        &text.replace("lost_flight_usd = 60.0", "lost_flight_usd = 90000.0"),
        "w.toml",
    )
    .unwrap();
    let o = optimize(
        &dear,
        &OptimizeOptions {
            spares: Some((0, 1, 1)),
            policies: vec![Policy::OnRetirement],
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(o.spares.as_ref().unwrap().best_spares, 1, "{o:?}");
    assert!(
        o.warnings
            .iter()
            .any(|w| w.contains("top of the range searched (0..1)")),
        "{:?}",
        o.warnings
    );
    let one_year = FleetSpec::from_toml(&wave(12, 1, 1, 0.1, ""), "w.toml").unwrap();
    let o = optimize(
        &one_year,
        &OptimizeOptions {
            spares: None,
            ..opts
        },
    )
    .unwrap();
    assert!(
        o.warnings.iter().any(|w| w.contains("ties with")),
        "{:?}",
        o.warnings
    );
}

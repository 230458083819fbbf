//! Money over time (issue 19, item 2): the price of a lost flight, the discount rate (NPV and
//! the annualised cost), and the years' books (orders, deliveries, capex, opex).

mod common;
use ea_fleet::{Engine, FleetSpec, simulate};

fn example(lead_days: u32, cost_extra: &str) -> String {
    ea_fleet::EXAMPLE_TOML
        .replace(
            "lead_time_days = 60 ",
            &format!("lead_time_days = {lead_days} "),
        )
        .replace("[cost]\n", &format!("[cost]\n{cost_extra}\n"))
}

fn run(text: &str) -> ea_fleet::FleetReport {
    simulate(&FleetSpec::from_toml(text, "f.toml").unwrap()).unwrap()
}

/// `eaplan fleet simulate --fleet <(eaplan fleet init)` of main before issue 19 (commit
/// a472398), and the same with `lead_time_days = 200`: the cost per km to the last bit.
const TODAY: [(u32, f64, u64); 2] = [
    (60, 0.34843302308534724, 1098),
    (200, 0.3489341978729351, 8295),
];

/// Recorded by the exact engine, so flown by it (`--exact`).
#[test]
fn lost_flight_usd_0_gives_todays_cost_per_km_exactly() {
    for (lead, per_km, lost) in TODAY {
        for extra in ["", "lost_flight_usd = 0.0\ndiscount_rate = 0.0"] {
            let mut s = FleetSpec::from_toml(&example(lead, extra), "f.toml").unwrap();
            s.engine = Engine::Exact;
            let r = simulate(&s).unwrap();
            assert_eq!(r.summary.flights_lost, lost);
            assert_eq!(
                r.summary.cost_per_km_usd,
                Some(per_km),
                "lead {lead} {extra:?}"
            );
            assert_eq!(r.summary.lost_usd, 0.0);
        }
    }
}

#[test]
fn a_lost_flight_costs_its_price() {
    let base = run(&example(200, ""));
    let priced = run(&example(200, "lost_flight_usd = 400.0"));
    let lost = base.summary.flights_lost as f64;
    assert!(lost > 0.0);
    // the same fleet, flown the same: only the price of the lost flights is added
    assert_eq!(priced.summary.flights, base.summary.flights);
    assert_eq!(priced.summary.lost_usd, 400.0 * lost);
    assert_eq!(priced.cost_split.lost_usd, 400.0 * lost);
    let d = priced.summary.cost_usd - base.summary.cost_usd;
    assert!((d / (400.0 * lost) - 1.0).abs() < 1e-12, "{d}");
    let per_km = |r: &ea_fleet::FleetReport| r.summary.cost_per_km_usd.unwrap();
    let want = 400.0 * lost / base.summary.distance_km;
    assert!(((per_km(&priced) - per_km(&base)) / want - 1.0).abs() < 1e-9);
    // per year: the lost flights of the year at their price, in the year's cost
    for (a, b) in priced.per_year.iter().zip(&base.per_year) {
        assert_eq!(a.lost_usd, 400.0 * a.flights_lost as f64);
        assert!((a.cost_usd - b.cost_usd - a.lost_usd).abs() <= 1e-9 * a.cost_usd);
    }
}

#[test]
fn discount_rate_0_makes_the_npv_the_undiscounted_total() {
    for lead in [60, 200] {
        let r = run(&example(lead, "lost_flight_usd = 250.0"));
        let s = &r.summary;
        let net = s.cost_usd - s.residual_value_usd;
        assert!(
            (s.npv_usd / net - 1.0).abs() < 1e-12,
            "{} vs {net}",
            s.npv_usd
        );
        assert!((s.annualised_cost_usd * 8.0 / net - 1.0).abs() < 1e-12);
        let a = s.annualised_cost_per_km_usd.unwrap();
        assert!((a / s.cost_per_km_usd.unwrap() - 1.0).abs() < 1e-12);
        for y in &r.per_year {
            assert_eq!(y.discounted_cost_usd, y.cost_usd);
        }
    }
}

/// The NPV of the books, computed here from the year rows by the stated convention: the
/// day-1 purchases at t = 0, the rest of year y at the end of year y, the residual value at
/// the end of the horizon.
#[test]
fn the_npv_discounts_each_year_and_the_residual() {
    let r = run(&example(60, "discount_rate = 0.08"));
    let s = &r.summary;
    // day-1 purchases: one pack per tail and one spare per pack type, at the example's prices
    let price = 1500.0 * 80.0 * 250.0 / 1000.0;
    let initial = (18.0 + 2.0) * price;
    let mut npv = 0.0;
    for y in &r.per_year {
        let at0 = if y.year == 1 { initial } else { 0.0 };
        npv += at0 + (y.cost_usd - at0) / 1.08f64.powi(y.year as i32);
        assert!(y.discounted_cost_usd <= y.cost_usd);
        assert!(
            (y.capex_usd + y.opex_usd + y.lost_usd - y.cost_usd).abs() <= 1e-9 * y.cost_usd,
            "{y:?}"
        );
    }
    npv -= s.residual_value_usd / 1.08f64.powi(8);
    assert!(
        (s.npv_usd / npv - 1.0).abs() < 1e-12,
        "{} vs {npv}",
        s.npv_usd
    );
    assert!(s.npv_usd < s.cost_usd - s.residual_value_usd);
    let crf = 0.08 / (1.0 - 1.08f64.powi(-8));
    assert!((s.annualised_cost_usd / (npv * crf) - 1.0).abs() < 1e-12);
    let per_km = s.annualised_cost_usd / (s.distance_km / 8.0);
    assert!((s.annualised_cost_per_km_usd.unwrap() / per_km - 1.0).abs() < 1e-12);
}

#[test]
fn the_years_count_orders_deliveries_installs_and_retirements() {
    for lead in [0, 60, 200] {
        let r = run(&example(lead, ""));
        let s = &r.summary;
        let orders: u64 = r.per_year.iter().map(|y| y.orders).sum();
        let deliveries: u64 = r.per_year.iter().map(|y| y.deliveries).sum();
        let retirements: u64 = r.per_year.iter().map(|y| y.retirements).sum();
        let installs: u64 = r.per_year.iter().map(|y| y.replacements).sum();
        // every pack bought is ordered in some year; one order per retirement (on-retirement)
        assert_eq!(orders, s.packs_bought, "lead {lead}");
        assert_eq!(
            retirements,
            r.packs.iter().filter(|p| p.retired_day.is_some()).count() as u64
        );
        assert_eq!(orders, 18 + 2 + retirements);
        assert_eq!(installs, s.replacements);
        // year 1 orders the day-1 packs and its retirements' packs
        assert_eq!(r.per_year[0].orders, 20 + r.per_year[0].retirements);
        // what is not delivered is on order at the end (at most the lead time's orders)
        assert!(deliveries <= orders);
        if lead == 0 {
            assert_eq!(deliveries, orders);
        }
        // a delivery goes to a grounded tail or the shelf: never more installs than
        // deliveries after day 1
        assert!(installs <= deliveries - 18);
        let capex: f64 = r.per_year.iter().map(|y| y.capex_usd).sum();
        assert!((capex / r.cost_split.battery_usd - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_fleet_whose_packs_do_not_retire_has_no_mean_pack_life() {
    let text = ea_fleet::EXAMPLE_TOML.replace("years = 8 ", "years = 1 ");
    let r = run(&text);
    assert!(r.packs.iter().all(|p| p.retired_day.is_none()));
    assert_eq!(r.summary.mean_pack_flights, None);
    assert_eq!(r.summary.mean_pack_days, None);
    assert!(
        r.warnings.iter().any(|w| w.contains("no pack retired")),
        "{:?}",
        r.warnings
    );
    let json = serde_json::to_value(&r.summary).unwrap();
    assert!(json["mean_pack_flights"].is_null());
}

#[test]
fn bad_money_names_the_key_value_unit_and_range() {
    for (extra, want) in [
        ("lost_flight_usd = -5.0", "cost.lost_flight_usd"),
        ("lost_flight_usd = 1e308", "1e308"),
        ("discount_rate = -0.01", "cost.discount_rate"),
        ("discount_rate = 1.5", "per year"),
    ] {
        let e = FleetSpec::from_toml(&example(60, extra), "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{extra}: {e}");
        assert!(e.starts_with("f.toml:"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}

/// A fleet file's `[fade.uncertainty]` and `[battery] uncertainty` are drawn by `fleet simulate
/// --draws` (`FleetSpec::uncertainty`, gathered as a scenario gathers them), not read and
/// dropped: σ = 0.3 on the `nmc` law's α widens the band of packs bought against the same
/// fleet without it, and a table that names the other law or the battery is kept under its own
/// path; a file without tables draws only the pack-to-pack spread, as before.
#[test]
fn the_fleet_files_uncertainty_tables_are_drawn() {
    let base = common::small_taxi(&common::air_taxi());
    let with = base.replacen(
        "alpha = 1.0e-2\n",
        "alpha = 1.0e-2\nuncertainty = { alpha = { lognormal = 0.3 } }\n",
        1,
    );
    let spec = |t: &str| ea_fleet::FleetSpec::from_toml(t, "fleet.toml").unwrap();
    let (plain, drawn) = (spec(&base), spec(&with));
    assert!(plain.uncertainty.is_empty());
    assert_eq!(
        drawn
            .uncertainty
            .iter()
            .map(|e| e.0.to_string())
            .collect::<Vec<_>>(),
        vec!["fade[nmc].alpha".to_string()]
    );
    let draws = ea_sweep::montecarlo::Draws::new(40, 5);
    let width = |s: &ea_fleet::FleetSpec| {
        let st =
            ea_fleet::montecarlo::simulate_draws(s, &draws, &ea_sweep::montecarlo::Silent).unwrap();
        let b = st.bands("fleet", "packs_bought").unwrap();
        b.p90 - b.p10
    };
    let (w0, w1) = (width(&plain), width(&drawn));
    assert!(
        w1 > 2.0 * w0.max(0.5),
        "band of packs bought: {w1} with σ = 0.3 on α, {w0} without"
    );
    // the battery's own table, under its own path
    let batt = base.replacen(
        "eol_soh = 0.8\n",
        "eol_soh = 0.8\nuncertainty = { capacity_ah = { normal = 5.0 } }\n",
        1,
    );
    assert_eq!(
        spec(&batt)
            .uncertainty
            .iter()
            .map(|e| e.0.to_string())
            .collect::<Vec<_>>(),
        vec!["battery.capacity_ah".to_string()]
    );
}

/// Plan B of `fleet compare --set` keeps plan A's uncertainty tables (the fleet's `Serialize`
/// leaves them out, so the round trip through the file used to drop them), and a `--set` of a
/// table's key changes that table only.
#[test]
fn plan_b_of_a_set_keeps_the_uncertainty_tables() {
    let base = common::small_taxi(&common::air_taxi());
    let with = base
        .replacen(
            "alpha = 1.0e-2\n",
            "alpha = 1.0e-2\nuncertainty = { alpha = { lognormal = 0.3 } }\n",
            1,
        )
        .replacen(
            "eol_soh = 0.8\n",
            "eol_soh = 0.8\nuncertainty = { capacity_ah = { normal = 5.0 } }\n",
            1,
        );
    let a = ea_fleet::FleetSpec::from_toml(&with, "fleet.toml").unwrap();
    assert_eq!(a.uncertainty.iter().count(), 2);
    let b = ea_fleet::compare::with_sets(&a, &["cost.lost_flight_usd=5000".into()], "b").unwrap();
    assert_eq!(b.uncertainty, a.uncertainty);
    assert_eq!(b.uncertainty_tables(), a.uncertainty_tables());
    let c = ea_fleet::compare::with_sets(
        &a,
        &["battery.uncertainty.capacity_ah.normal=2.0".into()],
        "c",
    )
    .unwrap();
    assert_ne!(
        c.uncertainty_tables().battery,
        a.uncertainty_tables().battery
    );
    assert_eq!(c.uncertainty_tables().fade, a.uncertainty_tables().fade);
    let plain = ea_fleet::FleetSpec::from_toml(&base, "fleet.toml").unwrap();
    let d =
        ea_fleet::compare::with_sets(&plain, &["cost.lost_flight_usd=5000".into()], "d").unwrap();
    assert!(d.uncertainty.is_empty());
}

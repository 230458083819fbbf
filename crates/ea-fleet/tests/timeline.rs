//! The report's timeline (`ea_fleet::timeline`) adds up to the year rows of the same run.

use ea_fleet::{FleetSpec, simulate, timeline::timeline};

fn check(text: &str, ahead: bool) {
    let spec = FleetSpec::from_toml(text, "t.toml").unwrap();
    let r = simulate(&spec).unwrap();
    let t = timeline(&spec, &r).unwrap();
    assert_eq!(t.quarters.len(), r.per_year.len() * 4);
    for y in &r.per_year {
        let qs = &t.quarters[(y.year as usize - 1) * 4..y.year as usize * 4];
        let sum = |f: &dyn Fn(&ea_fleet::timeline::Quarter) -> u64| qs.iter().map(f).sum::<u64>();
        assert_eq!(sum(&|q| q.retirements), y.retirements, "year {}", y.year);
        assert_eq!(sum(&|q| q.installs), y.replacements, "year {}", y.year);
        assert_eq!(sum(&|q| q.orders), y.orders, "year {}", y.year);
        assert_eq!(sum(&|q| q.deliveries), y.deliveries, "year {}", y.year);
    }
    if ahead {
        // forecast: some replacement is ordered in an earlier quarter than its retirement
        let (mut o, mut ret) = (0u64, 0u64);
        let day1: u64 = t.quarters[0].orders - r.orders_per_quarter[0];
        let early = t.quarters.iter().any(|q| {
            o += q.orders;
            ret += q.retirements;
            o - day1 > ret
        });
        assert!(early, "no order ahead of its retirement: {:?}", t.quarters);
    } else {
        // on retirement (or instant): a quarter's orders beyond the day-1 purchases are its
        // retirements
        for (q, row) in t.quarters.iter().enumerate() {
            assert_eq!(
                r.orders_per_quarter[q],
                row.retirements,
                "quarter {}",
                q + 1
            );
        }
    }
    // grounded tails: the lost flights happen only while some tail is grounded
    let lost: u64 = r.summary.flights_lost;
    for (i, b) in t.blocks.iter().enumerate() {
        assert!(b.tails_grounded as u32 <= spec.group.iter().map(|g| g.tails).sum::<u32>());
        assert!(b.grounded_tail_days >= b.tails_grounded, "block {i}");
    }
    let grounded: u64 = t.blocks.iter().map(|b| b.grounded_tail_days).sum();
    assert_eq!(
        lost > 0,
        grounded > 0,
        "lost {lost}, grounded tail-days {grounded}"
    );
    // every lost flight is on a grounded tail-day; a grounded day loses at most a day's flights
    let most_per_day: u64 = spec
        .group
        .iter()
        .map(|g| {
            g.flights
                .iter()
                .map(|f| u64::from(f.per_day.count().unwrap_or(0)))
                .sum::<u64>()
        })
        .max()
        .unwrap();
    assert!(
        lost <= grounded * most_per_day,
        "lost {lost}, grounded {grounded}"
    );
    assert_eq!(t.blocks.iter().map(|b| b.block_days).sum::<u32>(), t.days);
    assert_eq!(t.blocks.len(), r.soh_samples.len() / spec.group.len());
    for s in &r.soh_samples {
        assert!(s.min_soh <= s.p10_soh && s.p10_soh <= s.median_soh, "{s:?}");
        assert!(s.median_soh <= s.p90_soh && s.p90_soh <= s.max_soh, "{s:?}");
    }
}

#[test]
fn the_example_fleet_on_retirement_with_a_lead_time() {
    check(ea_fleet::EXAMPLE_TOML, false);
}

#[test]
fn instant_replacement_and_forecast() {
    let base = ea_fleet::EXAMPLE_TOML;
    let no_spares: String = {
        let mut out = String::new();
        let mut skip = false;
        for line in base.lines() {
            if line.starts_with('[') {
                skip = line.trim() == "[spares]";
            }
            if !skip {
                out.push_str(line);
                out.push('\n');
            }
        }
        out
    };
    check(&no_spares, false);
    let forecast = base.replace("[spares]\n", "[spares]\npolicy = \"forecast\"\n");
    assert_ne!(forecast, base);
    check(&forecast, true);
}

/// The example fleet with `envelope.flights = [0, hi]` on the `sqrt` block (group `shuttle`).
fn with_envelope(hi: f64) -> String {
    let base = ea_fleet::EXAMPLE_TOML;
    let out = base.replacen(
        "alpha = 2.41e-3\n",
        &format!("alpha = 2.41e-3\nenvelope = {{ flights = [0.0, {hi:?}] }}\n"),
        1,
    );
    assert_ne!(out, base);
    out
}

#[test]
fn packs_beyond_the_fitted_data_are_counted_where_the_block_states_its_flights() {
    let hi = 1500.0;
    let spec = FleetSpec::from_toml(&with_envelope(hi), "t.toml").unwrap();
    let r = simulate(&spec).unwrap();
    let t = timeline(&spec, &r).unwrap();
    assert_eq!(t.last_data_flight, vec![Some(hi), None]);
    let shuttle: Vec<_> = r
        .soh_samples
        .iter()
        .filter(|s| s.group == "shuttle")
        .collect();
    assert!(
        r.soh_samples
            .iter()
            .filter(|s| s.group == "charter")
            .all(|s| s.packs_beyond_data.is_none())
    );
    let counts: Vec<u64> = shuttle
        .iter()
        .map(|s| s.packs_beyond_data.unwrap())
        .collect();
    // a pack passes 1500 flights in its ~250th day at 6 a day, and the packs live longer
    assert!(counts.iter().any(|&n| n > 0), "{counts:?}");
    assert!(counts.iter().all(|&n| n <= 12), "{counts:?}");
    let packs = |day: u32| {
        r.packs
            .iter()
            .filter(move |p| p.tail.starts_with("shuttle-") && p.installed_day <= day)
    };
    for s in &shuttle {
        // never more than the packs installed by then that end their life beyond the data
        let could = packs(s.day).filter(|p| p.flights as f64 > hi).count() as u64;
        assert!(s.packs_beyond_data.unwrap() <= could, "{s:?}: {could}");
        // and none before a pack could have flown that many flights at 6 a day
        if f64::from(s.day) * 6.0 <= hi {
            assert_eq!(s.packs_beyond_data, Some(0), "{s:?}");
        }
    }
    // at the last day exactly the packs still in service beyond the data
    let end = shuttle.last().unwrap();
    assert_eq!(end.day, t.days);
    let in_service = packs(t.days)
        .filter(|p| p.retired_day.is_none() && p.flights as f64 > hi)
        .count() as u64;
    assert_eq!(end.packs_beyond_data, Some(in_service));
    // the run itself is unchanged by the envelope but for the counts and the warning
    let plain = simulate(&FleetSpec::from_toml(ea_fleet::EXAMPLE_TOML, "t.toml").unwrap()).unwrap();
    assert_eq!(plain.summary, r.summary);
    assert!(
        plain
            .soh_samples
            .iter()
            .all(|s| s.packs_beyond_data.is_none())
    );
}

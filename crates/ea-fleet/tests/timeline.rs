//! The report's timeline (`ea_fleet::timeline`) adds up to the year rows of the same run.

use ea_fleet::{FleetSpec, simulate, timeline::timeline};

fn check(text: &str, exact: bool) {
    let spec = FleetSpec::from_toml(text, "t.toml").unwrap();
    let r = simulate(&spec).unwrap();
    let t = timeline(&spec, &r).unwrap();
    assert_eq!(t.quarters.len(), r.per_year.len() * 4);
    for y in &r.per_year {
        let qs = &t.quarters[(y.year as usize - 1) * 4..y.year as usize * 4];
        let sum = |f: &dyn Fn(&ea_fleet::timeline::Quarter) -> u64| qs.iter().map(f).sum::<u64>();
        assert_eq!(sum(&|q| q.retirements), y.retirements, "year {}", y.year);
        assert_eq!(sum(&|q| q.installs), y.replacements, "year {}", y.year);
        if exact {
            assert_eq!(sum(&|q| q.orders.unwrap()), y.orders, "year {}", y.year);
            assert_eq!(
                sum(&|q| q.deliveries.unwrap()),
                y.deliveries,
                "year {}",
                y.year
            );
        } else {
            assert!(
                qs.iter()
                    .all(|q| q.orders.is_none() && q.deliveries.is_none())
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
        .map(|g| g.flights.iter().map(|f| u64::from(f.per_day)).sum::<u64>())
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
    check(ea_fleet::EXAMPLE_TOML, true);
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
    check(&no_spares, true);
    let forecast = base.replace("[spares]\n", "[spares]\npolicy = \"forecast\"\n");
    assert_ne!(forecast, base);
    check(&forecast, false);
}

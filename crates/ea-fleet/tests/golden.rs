//! Golden tests of the fleet simulator against a deliberately simple reference implementation
//! of the rules (day by day, tail by tail, flight by flight, direct fade formulas, no blocks, no
//! threads), hand-computed cases, invariants, equality with the single-pack lifetime engine,
//! thread-count independence and bad input.

use ea_fleet::report::FleetReport;
use ea_fleet::{Engine, FleetSpec, simulate};
use ea_model::fade::{Fade, FadeLaw};
use ea_model::lifetime::{LifetimeOptions, StopReason};
use ea_model::mission::{DodPolicy, DodRef, FixedLeg};
use ea_model::units::kmh_to_ms;

// ---------------------------------------------------------------------------------------------
// The reference simulator.
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
struct RefPack {
    tail: usize,
    installed: u32,
    retired: Option<u32>,
    flights: u64,
    reason: &'static str,
    soh: f64,
}

#[derive(Debug, Clone, Default)]
struct RefOut {
    packs: Vec<RefPack>,
    lost: Vec<u64>,
    flights: Vec<u64>,
    replacements: u64,
    packs_bought: u64,
    cost_usd: f64,
    residual_usd: f64,
    distance_km: f64,
    energy_kwh: f64,
}

struct RefTail {
    group: usize,
    q0: f64,
    q: f64,
    n: u64,
    dp: u32,
    has: bool,
    installed: u32,
    ordinal: u64,
    factor: f64,
}

/// The rules of the ea-fleet crate docs, written as plainly as possible. Nominal-voltage legs
/// only; fade by the law's direct decrement `ΔQ(n)/Q0` (not the block cursor).
#[allow(clippy::needless_range_loop)]
fn reference(spec: &FleetSpec) -> RefOut {
    let sc = spec.scenario().validate().unwrap();
    let days = 365 * spec.fleet.years;
    let policy = DodPolicy::new(spec.fleet.dod_max, spec.fleet.dod_ref).unwrap();
    struct G {
        fade: Fade,
        cal: f64,
        legs: Vec<FixedLeg>,
        dpw: u32,
        spread: f64,
        eol: f64,
        q0: f64,
        price: f64,
        ty: usize,
        volt: f64,
    }
    let mut types: Vec<(String, u64)> = Vec::new();
    let mut groups = Vec::new();
    for g in &spec.group {
        let fs = spec.fade.iter().find(|f| f.name == g.battery).unwrap();
        let mut bs = spec.battery.clone();
        if let Some(c) = g.capacity_ah {
            bs.capacity_ah = c;
        }
        let battery = bs.validate().unwrap();
        let mut legs = Vec::new();
        for fl in &g.flights {
            let r = spec.route.iter().find(|r| r.name == fl.route).unwrap();
            let leg = FixedLeg::new(
                &sc.aircraft,
                &battery,
                r.leg_km.expect("a fixed-leg route") * 1000.0,
                kmh_to_ms(r.speed_kmh.expect("a fixed-leg route")),
                policy,
            )
            .unwrap();
            for _ in 0..fl.per_day.count().unwrap_or(0) {
                legs.push(leg);
            }
        }
        let key = (fs.name.clone(), battery.capacity_c().to_bits());
        let ty = match types.iter().position(|t| *t == key) {
            Some(t) => t,
            None => {
                types.push(key);
                types.len() - 1
            }
        };
        groups.push(G {
            fade: fs.validate().unwrap(),
            cal: fs.calendar_per_sqrt_day.unwrap_or(0.0),
            legs,
            dpw: g.days_per_week,
            spread: g.alpha_spread,
            eol: battery.eol_soh(),
            q0: battery.capacity_c(),
            price: spec.cost.pack_usd_per_kwh * battery.capacity_ah() * battery.voltage_v()
                / 1000.0,
            ty,
            volt: battery.voltage_v(),
        });
    }
    let factor = |gi: usize, tail: usize, ordinal: u64| {
        let s = groups[gi].spread;
        if s > 0.0 {
            let key = ea_model::uncertainty::StreamKey {
                draw: 0,
                tail: tail as u32,
                pack: ordinal as u32,
            };
            (s * ea_fleet::sim::pack_normal(spec.fleet.seed, key)).exp()
        } else {
            1.0
        }
    };
    let mut tails = Vec::new();
    for (gi, g) in spec.group.iter().enumerate() {
        for _ in 0..g.tails {
            let t = tails.len();
            tails.push(RefTail {
                group: gi,
                q0: groups[gi].q0,
                q: groups[gi].q0,
                n: 0,
                dp: 0,
                has: true,
                installed: 1,
                ordinal: 1,
                factor: factor(gi, t, 1),
            });
        }
    }
    let nt = tails.len();
    let mut out = RefOut {
        lost: vec![0; nt],
        flights: vec![0; nt],
        ..Default::default()
    };
    let (initial, lead) = spec
        .spares
        .as_ref()
        .map_or((0, 0), |s| (s.initial, s.lead_time_days));
    let mut shelf = vec![u64::from(initial); types.len()];
    let mut arrivals: Vec<(u32, usize)> = Vec::new();
    let mut grounded: Vec<Vec<usize>> = vec![Vec::new(); types.len()];
    let c = &spec.cost;
    let mut cost = 0.0;
    let mut km = 0.0;
    let mut energy_kwh = 0.0;
    out.packs_bought = nt as u64;
    for t in &tails {
        cost += groups[t.group].price;
    }
    if spec.spares.is_some() {
        out.packs_bought += u64::from(initial) * types.len() as u64;
        cost += f64::from(initial)
            * types
                .iter()
                .enumerate()
                .map(|(ty, _)| groups.iter().find(|g| g.ty == ty).unwrap().price)
                .sum::<f64>();
    }
    let new_pack = |t: &mut RefTail, day: u32, f: f64| {
        t.q = t.q0;
        t.n = 0;
        t.dp = 0;
        t.has = true;
        t.installed = day;
        t.ordinal += 1;
        t.factor = f;
    };
    for d in 1..=days {
        // Start of day: arrivals.
        let today: Vec<(u32, usize)> = arrivals.iter().copied().filter(|a| a.0 == d).collect();
        arrivals.retain(|a| a.0 != d);
        for (_, ty) in today {
            if grounded[ty].is_empty() {
                shelf[ty] += 1;
            } else {
                let ti = grounded[ty].remove(0);
                let f = factor(tails[ti].group, ti, tails[ti].ordinal + 1);
                new_pack(&mut tails[ti], d, f);
                out.replacements += 1;
                cost += c.swap_usd;
            }
        }
        for ti in 0..nt {
            let gi = tails[ti].group;
            let g = &groups[gi];
            if (d - 1) % 7 < g.dpw {
                for leg in &g.legs {
                    let t = &mut tails[ti];
                    if !t.has {
                        out.lost[ti] += 1;
                        continue;
                    }
                    let soh = t.q / t.q0;
                    let dod = leg.charge_c() / t.q;
                    let reason = if soh < g.eol {
                        Some("eol")
                    } else if dod > policy.dod_max() {
                        Some("dod-limit")
                    } else {
                        None
                    };
                    if let Some(reason) = reason {
                        out.packs.push(RefPack {
                            tail: ti,
                            installed: t.installed,
                            retired: Some(d),
                            flights: t.n,
                            reason,
                            soh,
                        });
                        t.has = false;
                        out.packs_bought += 1;
                        cost += g.price;
                        if spec.spares.is_none() || lead == 0 {
                            if spec.spares.is_some() {
                                shelf[g.ty] += 1;
                            }
                        } else {
                            arrivals.push((d + lead, g.ty));
                        }
                        let take = if spec.spares.is_none() {
                            true
                        } else if shelf[g.ty] > 0 {
                            shelf[g.ty] -= 1;
                            true
                        } else {
                            false
                        };
                        if take {
                            let f = factor(gi, ti, t.ordinal + 1);
                            new_pack(t, d, f);
                            out.replacements += 1;
                            cost += c.swap_usd;
                        } else {
                            grounded[g.ty].push(ti);
                            out.lost[ti] += 1;
                            continue;
                        }
                    }
                    // Fly.
                    let dod = leg.charge_c() / t.q;
                    t.n += 1;
                    let dod_ref = match spec.fleet.dod_ref {
                        DodRef::Design => policy.dod_max(),
                        DodRef::FirstFlight => leg.charge_c() / t.q0,
                    };
                    let stress = leg.c_rate() * dod / dod_ref;
                    let dec = match g.fade {
                        Fade::Linear(l) => l.decrement(t.n),
                        Fade::Sqrt(l) => l.decrement(t.n),
                        Fade::SqrtExp(l) => l.decrement(t.n),
                    };
                    t.q -= t.q0 * t.factor * dec * stress;
                    out.flights[ti] += 1;
                    km += leg.leg_m() / 1000.0;
                    let e = leg.charge_c() * g.volt / 3.6e6 / c.charge_efficiency;
                    energy_kwh += e;
                    cost += e * c.energy_usd_per_kwh + leg.duration_s() / 3600.0 * c.hourly_usd;
                }
            } else if !tails[ti].has {
                // Not a flying day: nothing lost.
            }
            let t = &mut tails[ti];
            if t.has {
                t.dp += 1;
                let dp = f64::from(t.dp);
                t.q -= t.q0 * g.cal * (dp.sqrt() - (dp - 1.0).sqrt());
            }
        }
    }
    let mut residual = 0.0;
    for (ti, t) in tails.iter().enumerate() {
        let g = &groups[t.group];
        if t.has {
            let soh = t.q / t.q0;
            out.packs.push(RefPack {
                tail: ti,
                installed: t.installed,
                retired: None,
                flights: t.n,
                reason: "in-service",
                soh,
            });
            residual += g.price * ((soh - g.eol) / (1.0 - g.eol)).max(0.0);
        }
    }
    for (_, ty) in &arrivals {
        residual += groups.iter().find(|g| g.ty == *ty).unwrap().price;
    }
    for (ty, n) in shelf.iter().enumerate() {
        residual += *n as f64 * groups.iter().find(|g| g.ty == ty).unwrap().price;
    }
    out.packs
        .sort_by_key(|p| (p.tail, p.installed, p.retired.unwrap_or(u32::MAX)));
    out.cost_usd = cost;
    out.residual_usd = residual;
    out.distance_km = km;
    out.energy_kwh = energy_kwh;
    out
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-12),
        "{what}: {a} vs {b}"
    );
}

/// The two pack stores agree: the vector lanes (what `simulate` uses for nominal fixed legs) and
/// one `Life` per tail fly every pack bit for bit (same rows, same SOH bits); the totals, which
/// the lanes book as flight counts × per-flight values and the lives as running sums, agree to
/// 1e-12 relative.
fn assert_stores_agree(spec: &FleetSpec, lanes: &FleetReport) {
    let lives = ea_fleet::simulate_with_lives(spec).unwrap();
    assert_eq!(lanes.packs, lives.packs, "pack rows");
    assert_eq!(lanes.tails, lives.tails, "tail rows");
    assert_eq!(lanes.soh_samples, lives.soh_samples, "SOH samples");
    assert_eq!(lanes.shelf_samples, lives.shelf_samples, "shelf");
    let (a, b) = (&lanes.summary, &lives.summary);
    assert_eq!(
        (a.flights, a.flights_lost, a.replacements, a.packs_bought),
        (b.flights, b.flights_lost, b.replacements, b.packs_bought)
    );
    for (x, y, what) in [
        (a.distance_km, b.distance_km, "distance"),
        (a.flight_hours, b.flight_hours, "hours"),
        (a.energy_kwh, b.energy_kwh, "energy"),
        (a.cost_usd, b.cost_usd, "cost"),
        (a.residual_value_usd, b.residual_value_usd, "residual"),
    ] {
        close(x, y, 1e-12, what);
    }
}

/// The jumping lanes (the default engine, [`Engine::Jumps`]) against the exact engine's report `exact`: every
/// tail has the same packs, each ended for the same reason; each pack's life within ±1 flight
/// of the exact one's, its installation and retirement within a day per pack before it on the
/// tail (a stop one flight later can fall on the next day and delay what follows).
fn assert_jumps_agree(spec: &FleetSpec, exact: &FleetReport) {
    let mut s = spec.clone();
    s.engine = Engine::Jumps;
    let got = simulate(&s).unwrap();
    assert_eq!(got.packs.len(), exact.packs.len(), "pack count");
    let mut index = 0;
    for (k, (a, b)) in got.packs.iter().zip(&exact.packs).enumerate() {
        assert_eq!(
            (&a.tail, a.end_reason),
            (&b.tail, b.end_reason),
            "{a:?} vs {b:?}"
        );
        index = if k > 0 && exact.packs[k - 1].tail == b.tail {
            index + 1
        } else {
            0
        };
        let drift = index as u32;
        assert!(
            a.installed_day.abs_diff(b.installed_day) <= drift,
            "{a:?} vs {b:?}"
        );
        let flights = if b.retired_day.is_some() {
            1
        } else {
            u64::from(drift) * 8 + 1
        };
        assert!(a.flights.abs_diff(b.flights) <= flights, "{a:?} vs {b:?}");
        match (a.retired_day, b.retired_day) {
            (Some(x), Some(y)) => assert!(x.abs_diff(y) <= drift + 1, "{a:?} vs {b:?}"),
            (x, y) => assert_eq!(x, y, "{a:?} vs {b:?}"),
        }
    }
}

/// The fleet simulator equals the reference: every pack's days, flights and end reason exactly;
/// SOH to 1e-9; money to 1e-9 relative. Both pack stores are held to it (and to each other).
///
/// The bit-identity is the exact engine's: `spec` is flown with [`Engine::Exact`] (and held to
/// the jumping default by [`assert_jumps_agree`]).
fn assert_matches_reference(spec: &FleetSpec) -> FleetReport {
    let spec = &exact(spec);
    let r = simulate(spec).unwrap();
    assert_stores_agree(spec, &r);
    assert_jumps_agree(spec, &r);
    let want = reference(spec);
    let names = spec.tail_names();
    assert_eq!(r.packs.len(), want.packs.len(), "pack count");
    for (got, exp) in r.packs.iter().zip(&want.packs) {
        assert_eq!(got.tail, names[exp.tail]);
        assert_eq!(got.installed_day, exp.installed, "{got:?} vs {exp:?}");
        assert_eq!(got.retired_day, exp.retired, "{got:?} vs {exp:?}");
        assert_eq!(got.flights, exp.flights, "{got:?} vs {exp:?}");
        assert_eq!(got.end_reason, exp.reason, "{got:?} vs {exp:?}");
        assert!((got.final_soh - exp.soh).abs() < 1e-9, "{got:?} vs {exp:?}");
    }
    for (i, t) in r.tails.iter().enumerate() {
        assert_eq!(t.flights_lost, want.lost[i], "lost of {}", t.tail);
        assert_eq!(t.flights, want.flights[i], "flights of {}", t.tail);
    }
    let s = &r.summary;
    assert_eq!(s.flights_lost, want.lost.iter().sum::<u64>());
    assert_eq!(s.replacements, want.replacements);
    assert_eq!(s.packs_bought, want.packs_bought);
    close(s.distance_km, want.distance_km, 1e-12, "distance");
    close(s.energy_kwh, want.energy_kwh, 1e-9, "energy");
    close(s.cost_usd, want.cost_usd, 1e-9, "cost");
    close(s.residual_value_usd, want.residual_usd, 1e-9, "residual");
    let net = want.cost_usd - want.residual_usd;
    close(
        s.cost_per_km_usd.expect("a fleet that flies km"),
        net / want.distance_km,
        1e-9,
        "cost per km",
    );
    close(
        s.cost_per_flight_usd,
        net / s.flights as f64,
        1e-9,
        "per flight",
    );
    close(
        s.cost_per_flight_hour_usd,
        net / s.flight_hours,
        1e-9,
        "per flight-hour",
    );
    let per_year: f64 = r.per_year.iter().map(|y| y.cost_usd).sum();
    close(
        per_year,
        s.cost_usd,
        1e-9,
        "per-year cost sums to the total",
    );
    r
}

/// A small fleet whose packs wear out in weeks: two groups, two routes, spares, calendar fade,
/// pack variation.
fn small_fleet(initial: u32, lead: u32, calendar: f64, spread: f64) -> String {
    format!(
        r#"
[[fade]]
name = "fast"
law = "linear"
alpha = 2.0e-3
calendar_per_sqrt_day = {calendar}

[[fade]]
name = "root"
law = "sqrt"
alpha = 2.0e-2
calendar_per_sqrt_day = {calendar}

[fleet]
years = 1
seed = 7

[[route]]
name = "short"
leg_km = 30.0
speed_kmh = 110.0

[[route]]
name = "long"
leg_km = 50.0
speed_kmh = 140.0

[[route]]
name = "far"
leg_km = 65.0
speed_kmh = 140.0

[[group]]
name = "a"
tails = 11
battery = "fast"
flights = [ {{ route = "short", per_day = 3 }}, {{ route = "long", per_day = 2 }} ]
days_per_week = 5
alpha_spread = {spread}

[[group]]
name = "b"
tails = 3
battery = "root"
capacity_ah = 90.0
flights = [ {{ route = "far", per_day = 4 }} ]
alpha_spread = {spread}

[spares]
initial = {initial}
lead_time_days = {lead}

[cost]
pack_usd_per_kwh = 300.0
energy_usd_per_kwh = 0.2
charge_efficiency = 0.9
swap_usd = 250.0
hourly_usd = 150.0
"#
    )
}

fn spec(text: &str) -> FleetSpec {
    FleetSpec::from_toml(text, "test.toml").unwrap()
}

/// `spec` flown by the exact engine (`--exact`): every pack bit for bit `Life::step`.
fn exact(spec: &FleetSpec) -> FleetSpec {
    let mut s = spec.clone();
    s.engine = Engine::Exact;
    s
}

#[test]
fn small_fleets_equal_the_reference() {
    for (initial, lead, cal, spread) in [
        (1, 30, 0.004, 0.2),
        (0, 10, 0.0, 0.0),
        (3, 0, 0.01, 0.3),
        (2, 120, 0.002, 0.1),
    ] {
        let s = spec(&small_fleet(initial, lead, cal, spread));
        let r = assert_matches_reference(&s);
        assert!(
            r.summary.replacements > 10,
            "the test must exercise the pool"
        );
    }
}

#[test]
fn stock_outs_happen_and_match_the_reference() {
    let s = spec(&small_fleet(1, 90, 0.004, 0.2));
    let r = assert_matches_reference(&s);
    assert!(r.summary.flights_lost > 0);
}

#[test]
fn instant_replacement_equals_the_reference() {
    let text = small_fleet(0, 0, 0.003, 0.25);
    let i = text.find("[spares]").unwrap();
    let j = text.find("[cost]").unwrap();
    let text = format!("{}{}", &text[..i], &text[j..]);
    let r = assert_matches_reference(&spec(&text));
    assert_eq!(r.summary.flights_lost, 0);
}

/// Two tails, one pack per tail, calendar fade only (no cycle fade), 1 flight a day: every pack
/// retires at the start of day `installed + 91` (1 − 0.021·√91 < 0.8 < 1 − 0.021·√90).
const HAND: &str = r#"
[[fade]]
name = "calendar"
law = "linear"
alpha = 0.0
calendar_per_sqrt_day = 0.021

[fleet]
years = 1

[[route]]
name = "r"
leg_km = 40.0
speed_kmh = 120.0

[[group]]
name = "t"
tails = 2
battery = "calendar"
flights = [ { route = "r", per_day = 1 } ]

[spares]
initial = 1
lead_time_days = 200

[cost]
pack_usd_per_kwh = 400.0
swap_usd = 1000.0
"#;

#[test]
fn hand_computed_replacements_lost_flights_and_costs() {
    let s = spec(HAND);
    let r = assert_matches_reference(&s);
    let days: Vec<(String, u32, Option<u32>)> = r
        .packs
        .iter()
        .map(|p| (p.tail.clone(), p.installed_day, p.retired_day))
        .collect();
    // Day 92: t-1 retires first and takes the one spare; t-2 is grounded. Day 183: t-1's second
    // pack retires, the shelf is empty: grounded. Day 292 (= 92 + 200): the two orders of day
    // 92 arrive: t-2 (grounded since day 92) first, then t-1. The order of day 183 arrives on
    // day 383, after the horizon.
    assert_eq!(
        days,
        vec![
            ("t-1".into(), 1, Some(92)),
            ("t-1".into(), 92, Some(183)),
            ("t-1".into(), 292, None),
            ("t-2".into(), 1, Some(92)),
            ("t-2".into(), 292, None),
        ]
    );
    assert_eq!(r.tails[0].flights_lost, 292 - 183);
    assert_eq!(r.tails[1].flights_lost, 292 - 92);
    assert_eq!(r.tails[0].flights, 91 + 91 + 74);
    assert_eq!(r.tails[1].flights, 91 + 74);
    let sm = &r.summary;
    assert_eq!(sm.replacements, 3);
    assert_eq!(sm.packs_bought, 2 + 1 + 3);
    // Price 400 USD/kWh × 80 Ah × 250 V = 8000 USD.
    close(sm.cost_usd, 6.0 * 8000.0 + 3.0 * 1000.0, 1e-12, "cost");
    // Residual: two packs in service for 74 days at SOH 1 − 0.021√74, one pack on order.
    let soh = 1.0 - 0.021 * 74f64.sqrt();
    let want = 2.0 * 8000.0 * (soh - 0.8) / 0.2 + 8000.0;
    close(sm.residual_value_usd, want, 1e-9, "residual");
    close(sm.distance_km, 40.0 * (256.0 + 165.0), 1e-12, "distance");
    close(sm.mean_pack_days.unwrap(), 91.0, 1e-12, "mean pack days");
    close(
        sm.mean_pack_flights.unwrap(),
        91.0,
        1e-12,
        "mean pack flights",
    );
    assert_eq!(r.per_year[0].replacements, 3);
}

#[test]
fn more_spares_never_lose_more_flights_longer_lead_never_fewer() {
    for lead in [5, 30, 90] {
        let mut last = u64::MAX;
        for initial in 0..5 {
            let r = simulate(&spec(&small_fleet(initial, lead, 0.004, 0.2))).unwrap();
            assert!(
                r.summary.flights_lost <= last,
                "lead {lead}, {initial} spares"
            );
            last = r.summary.flights_lost;
        }
    }
    for initial in [0, 1, 3] {
        let mut last = 0;
        for lead in [0, 5, 20, 60, 150] {
            let r = simulate(&spec(&small_fleet(initial, lead, 0.004, 0.2))).unwrap();
            assert!(
                r.summary.flights_lost >= last,
                "{initial} spares, lead {lead}"
            );
            last = r.summary.flights_lost;
        }
    }
}

#[test]
fn more_calendar_fade_never_retires_later() {
    let instant = |cal: f64| {
        let text = small_fleet(0, 0, cal, 0.2);
        let i = text.find("[spares]").unwrap();
        let j = text.find("[cost]").unwrap();
        simulate(&spec(&format!("{}{}", &text[..i], &text[j..]))).unwrap()
    };
    let mut prev: Option<FleetReport> = None;
    for cal in [0.0, 0.002, 0.005, 0.02] {
        let r = instant(cal);
        if let Some(p) = &prev {
            for (a, b) in p.tails.iter().zip(&r.tails) {
                assert!(b.replacements >= a.replacements, "{cal}: {}", a.tail);
            }
            // The k-th retirement of every tail comes no later.
            for t in &r.tails {
                let days = |rep: &FleetReport| -> Vec<u32> {
                    rep.packs
                        .iter()
                        .filter(|p| p.tail == t.tail)
                        .filter_map(|p| p.retired_day)
                        .collect()
                };
                for (x, y) in days(p).iter().zip(days(&r).iter()) {
                    assert!(y <= x, "{cal}: {} retires on day {y} after {x}", t.tail);
                }
            }
        }
        prev = Some(r);
    }
}

#[test]
fn one_tail_equals_the_uam_lifetime_flight_for_flight() {
    let text = r#"
[fleet]
years = 10

[[route]]
name = "uam"
leg_km = 50.0
speed_kmh = 130.0

[[group]]
name = "solo"
tails = 1
battery = "sqrt-exp"
flights = [ { route = "uam", per_day = 3 } ]
"#;
    let s = exact(&spec(text));
    let r = simulate(&s).unwrap();
    let sc = s.scenario().validate().unwrap();
    let fade = sc.fades.iter().find(|f| f.name == "sqrt-exp").unwrap().fade;
    let leg = ea_fleet::spec::route_mission(&sc, 50.0, 130.0, 0.5, DodRef::Design).unwrap();
    let life = ea_model::with_law!(fade, |law| ea_model::lifetime::simulate(
        &sc.battery,
        &law,
        &leg,
        &LifetimeOptions::default(),
        None
    ));
    assert_eq!(life.stop, StopReason::EndOfLife);
    let first = &r.packs[0];
    assert_eq!(first.flights, life.cycles);
    assert_eq!(first.final_soh, life.final_soh);
    assert_eq!(first.end_reason, "eol");
    // Retires before the first flight after `cycles` flights at 3 a day.
    assert_eq!(first.retired_day, Some((life.cycles / 3) as u32 + 1));
    assert_eq!(r.summary.cost_usd, 0.0);
    // The second pack is a new pack of the same law: the same life again.
    assert_eq!(r.packs[1].installed_day, first.retired_day.unwrap());
}

#[test]
fn thread_count_does_not_change_the_result() {
    // More tails than one lane chunk (ea_fleet::sim::LANES), so the threads share the work.
    let tails = 4 * ea_fleet::sim::LANES + 5;
    let s =
        spec(&small_fleet(1, 30, 0.004, 0.3).replace("tails = 11", &format!("tails = {tails}")));
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| simulate(&s).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert!(a.summary.flights_lost > 0 && a.summary.replacements > 100);
    assert_eq!(a, b);
    assert_matches_reference(&s);
}

// ---------------------------------------------------------------------------------------------
// Bad input.
// ---------------------------------------------------------------------------------------------

fn err(text: &str) -> String {
    let e = FleetSpec::from_toml(text, "f.toml")
        .unwrap_err()
        .to_string();
    assert!(!e.contains('\n'), "{e}");
    e
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn bad_input_names_the_key_and_line() {
    let base = small_fleet(1, 30, 0.004, 0.2);
    let cases: Vec<(&str, &str, &str)> = vec![
        ("tails = 3", "tail = 3", "tail"),
        (
            "battery = \"root\"",
            "battery = \"rooot\"",
            "unknown battery",
        ),
        (
            "route = \"far\", per_day = 4",
            "route = \"fra\", per_day = 4",
            "unknown route",
        ),
        ("years = 1", "years = 0", "fleet.years"),
        ("years = 1", "years = 1000", "fleet.years"),
        ("tails = 11", "tails = 0", "group[0].tails"),
        ("swap_usd = 250.0", "swap_usd = -1.0", "cost.swap_usd"),
        (
            "charge_efficiency = 0.9",
            "charge_efficiency = 1.5",
            "charge_efficiency",
        ),
        ("days_per_week = 5", "days_per_week = 8", "days_per_week"),
        (
            "alpha_spread = 0.2\n\n[[group]]",
            "alpha_spread = -0.2\n\n[[group]]",
            "alpha_spread",
        ),
        (
            "lead_time_days = 30",
            "lead_time_days = 3000",
            "lead_time_days",
        ),
        ("capacity_ah = 90.0", "capacity_ah = -90.0", "capacity_ah"),
    ];
    for (from, to, expect) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let e = err(&text);
        assert!(e.starts_with("f.toml:"), "{e}");
        assert!(e.contains(expect), "{to}: {e}");
        let key = to.split(" =").next().unwrap().trim();
        let want = line_of(&text, to.lines().next().unwrap());
        assert!(
            e.starts_with(&format!("f.toml:{want}:")),
            "{key}: expected line {want}: {e}"
        );
    }
    // Calendar fade must be finite and >= 0.
    let e = err(&small_fleet(1, 30, -0.1, 0.2));
    assert!(e.contains("calendar_per_sqrt_day"), "{e}");
}

#[test]
fn a_route_the_new_pack_cannot_fly_is_refused_at_its_line() {
    let text = small_fleet(1, 30, 0.0, 0.0).replace("leg_km = 50.0", "leg_km = 400.0");
    let e = err(&text);
    let want = line_of(&text, "route = \"long\", per_day = 2");
    assert!(e.starts_with(&format!("f.toml:{want}:")), "{e}");
    assert!(e.contains("cannot fly"), "{e}");
    assert!(e.contains("dod_max 50 %"), "{e}");
}

#[test]
fn the_example_file_parses_and_runs() {
    let s = spec(ea_fleet::EXAMPLE_TOML);
    let r = simulate(&s).unwrap();
    assert_eq!(r.summary.tails, 18);
    assert!(r.summary.cost_per_km_usd.unwrap() > 0.0);
    assert_eq!(r.tails[0].tail, "shuttle-1");
    assert_eq!(r.per_year.len(), s.fleet.years as usize);
}

#[test]
fn runaway_fade_is_refused_not_allocated() {
    // A pack that lasts a couple of flights would retire 10⁸ packs over the horizon: the bound
    // on pack rows (lowered here to 20,000, i.e. 20 per tail) stops it with an error naming
    // the tail, instead of allocating.
    let text = r#"
[[fade]]
name = "paper"
law = "linear"
alpha = 0.1

[fleet]
years = 100

[[route]]
name = "r"
leg_km = 10.0
speed_kmh = 100.0

[[group]]
name = "g"
tails = 1000
battery = "paper"
flights = [ { route = "r", per_day = 50 } ]
"#;
    let e = ea_fleet::simulate_with_pack_cap(&spec(text), 20_000)
        .unwrap_err()
        .to_string();
    assert!(e.contains("tail g-1 retired more than 20 packs"), "{e}");
}

#[test]
fn limits_and_empty_schedules_are_refused() {
    let base = small_fleet(1, 30, 0.0, 0.0);
    let e = err(&base.replace("tails = 11", "tails = 2000000"));
    assert!(e.contains("more than 1000000 tails"), "{e}");
    let e = err(&base
        .replace("days_per_week = 5", "days_per_week = 0")
        .replace(
            "route = \"far\", per_day = 4",
            "route = \"far\", per_day = 0",
        ));
    assert!(e.contains("schedules no flight"), "{e}");
    // A spec built in code (no file) names the key path.
    let mut plain: FleetSpec = toml::from_str(&base).unwrap();
    plain.group[1].battery = "nope".into();
    let e = ea_fleet::simulate(&plain).unwrap_err().to_string();
    assert!(
        e.starts_with("invalid fleet: group[1].battery = \"nope\": unknown battery"),
        "{e}"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
    #[test]
    fn random_small_fleets_equal_the_reference(
        initial in 0u32..4, lead in 0u32..120, cal in 0.0f64..0.01, spread in 0.0f64..0.5,
        seed in 0u64..1000,
    ) {
        let text = small_fleet(initial, lead, cal, spread).replace("seed = 7", &format!("seed = {seed}"));
        assert_matches_reference(&spec(&text));
    }
}

#[test]
fn a_voltage_aware_pack_flies_the_pack_march_flight_for_flight() {
    let text = r#"
[pack]
series = 68
parallel = 16
cell_preset = "electrify-1300"

[fleet]
years = 8

[[route]]
name = "uam"
leg_km = 30.0
speed_kmh = 120.0

[[group]]
name = "p"
tails = 1
battery = "sqrt"
flights = [ { route = "uam", per_day = 6 } ]
"#;
    let s = spec(text);
    let r = simulate(&s).unwrap();
    let sc = s.scenario().validate().unwrap();
    assert!(sc.pack.is_some());
    let fade = sc.fades.iter().find(|f| f.name == "sqrt").unwrap().fade;
    let leg = ea_fleet::spec::route_mission(&sc, 30.0, 120.0, 0.5, DodRef::Design).unwrap();
    assert!(matches!(leg, ea_model::mission::AnyMission::PackLeg(_)));
    let life = ea_model::with_law!(fade, |law| ea_model::lifetime::simulate(
        &sc.battery,
        &law,
        &leg,
        &LifetimeOptions::default(),
        None
    ));
    let first = &r.packs[0];
    assert!(first.retired_day.is_some(), "{first:?}");
    assert_eq!(first.flights, life.cycles);
    assert_eq!(first.final_soh, life.final_soh);
    assert_eq!(first.end_reason, end_reason(life.stop));
    // A capacity override cannot be combined with a pack.
    let e = err(&text.replace("tails = 1\n", "tails = 1\ncapacity_ah = 90.0\n"));
    assert!(e.contains("cannot be combined with a pack"), "{e}");
}

fn end_reason(s: StopReason) -> &'static str {
    match s {
        StopReason::EndOfLife => "eol",
        _ => "dod-limit",
    }
}

/// The pack-to-pack variation comes from the one counter-based generator of the draws
/// (`ea_model::uncertainty::DrawRng`, ChaCha8 keyed by seed, tail and pack, the draw as the
/// stream): a pack's normal is the first normal of its stream, pinned by a literal, and its
/// neighbours in seed, draw, tail and pack are other numbers.
#[test]
fn pack_variation_is_the_draw_rng_of_its_key() {
    use ea_fleet::sim::pack_normal;
    use ea_model::uncertainty::{DrawRng, StreamKey};
    let key = StreamKey {
        draw: 0,
        tail: 3,
        pack: 2,
    };
    let z = pack_normal(1, key);
    assert_eq!(z, DrawRng::new(1, key).standard_normal());
    assert_eq!(z.to_bits(), PACK_NORMAL_1_0_3_2, "{z:e}");
    let others = [
        pack_normal(2, key),
        pack_normal(1, StreamKey { draw: 1, ..key }),
        pack_normal(1, StreamKey { tail: 4, ..key }),
        pack_normal(1, StreamKey { pack: 3, ..key }),
    ];
    for o in others {
        assert_ne!(o, z);
    }
}

/// `pack_normal(1, StreamKey { draw: 0, tail: 3, pack: 2 })` = −0.6966341635495769.
const PACK_NORMAL_1_0_3_2: u64 = 0xbfe6_4ad3_bab7_188f;

/// Segment routes without a `[pack]` fly in the vector lanes as their nominal legs
/// (`Segments::nominal_leg`): the air-taxi example (hover + cruise + hover, spares, pack
/// variation, a group entering in year 2) and a variant with a hover-only route, the
/// first-flight stress reference and shelf-free forecast ordering fly every pack bit for bit as
/// one `Life` per tail (the segments' own plan) does.
#[test]
fn nominal_segment_routes_fly_in_the_lanes_as_the_lives_do() {
    let air_taxi = include_str!("../../../examples/fleet-air-taxi/fleet.toml");
    let s = exact(&spec(air_taxi));
    let r = simulate(&s).unwrap();
    assert!(r.summary.replacements > 0, "the example retires packs");
    assert_stores_agree(&s, &r);
    assert_jumps_agree(&s, &r);
    let variant = air_taxi
        .replace("seed = 19", "seed = 7\ndod_ref = \"first-flight\"")
        .replace("initial = 4", "initial = 1\npolicy = \"forecast\"")
        .replace(
            "[[route]]\nname = \"long\"",
            "[[route]]\nname = \"lift\"\nmission = { kind = \"segments\", segment = [\n  \
             { name = \"hover\", kind = \"hover\", duration_s = 240.0 },\n] }\n\n\
             [[route]]\nname = \"long\"",
        )
        .replace(
            "{ route = \"short\", per_day = 6 }",
            "{ route = \"short\", per_day = 5 }, { route = \"lift\", per_day = 2 }",
        );
    assert!(variant.contains("\"lift\", per_day"), "the variant applies");
    let s = exact(&spec(&variant));
    let r = simulate(&s).unwrap();
    assert!(r.summary.replacements > 0);
    assert_stores_agree(&s, &r);
    assert_jumps_agree(&s, &r);
}

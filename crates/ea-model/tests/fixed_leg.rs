//! The fixed-leg (UAM-like) mission: equations, validation and invariants over many inputs.

use ea_model::fade::Fade;
use ea_model::lifetime::{
    CycleRecord, FlightPlan, LifetimeOptions, LifetimeSummary, Mission, StopReason, simulate,
};
use ea_model::mission::{DodPolicy, DodRef, FixedLeg};
use ea_model::params::{Scenario, ScenarioSpec};
use ea_model::with_law;
use proptest::prelude::*;

fn efan() -> Scenario {
    ScenarioSpec::default().validate().unwrap()
}

fn policy(dod_max: f64, dod_ref: DodRef) -> DodPolicy {
    DodPolicy::new(dod_max, dod_ref).unwrap()
}

fn leg(s: &Scenario, leg_km: f64, speed_kmh: f64, p: DodPolicy) -> FixedLeg {
    FixedLeg::new(&s.aircraft, &s.battery, leg_km * 1000.0, speed_kmh / 3.6, p).unwrap()
}

fn fly(
    s: &Scenario,
    fade: usize,
    m: &FixedLeg,
    h: Option<&mut Vec<CycleRecord>>,
) -> LifetimeSummary {
    fly_capped(s, fade, m, h, &LifetimeOptions::default())
}

/// Short legs stress the pack so little that some lives run for millions of flights; the
/// properties cap them (a capped life is still a valid, comparable life).
const CAP: u64 = 100_000;

fn fly_capped(
    s: &Scenario,
    fade: usize,
    m: &FixedLeg,
    h: Option<&mut Vec<CycleRecord>>,
    o: &LifetimeOptions,
) -> LifetimeSummary {
    with_law!(&s.fades[fade].fade, |law| simulate(
        &s.battery, law, m, o, h
    ))
}

fn capped() -> LifetimeOptions {
    LifetimeOptions::with_max_cycles(CAP).unwrap()
}

#[test]
fn charge_dod_and_stress_follow_the_equations() {
    let s = efan();
    let v = 146.0 / 3.6;
    let i = s.aircraft.current_a(v, 250.0);
    let q = i * 50_000.0 / v;
    let m = leg(&s, 50.0, 146.0, DodPolicy::PAPER);
    assert!((m.charge_c() / q - 1.0).abs() < 1e-12);
    assert!((m.c_rate() - i / 80.0).abs() < 1e-12);
    assert!((m.duration_s() - 50_000.0 / v).abs() < 1e-9);
    let FlightPlan::Fly(f) = m.plan(1, 288_000.0) else {
        panic!("146 km/h must fly the 50 km leg");
    };
    assert!((f.dod - q / 288_000.0).abs() < 1e-12);
    assert_eq!(f.distance_m, 50_000.0);
    assert_eq!(f.charge_c, m.charge_c());
    // Design reading: stress = C-rate × DOD / 0.5.
    assert!((f.stress - (i / 80.0) * f.dod / 0.5).abs() < 1e-12);
    // A faded pack needs a deeper discharge and is stressed more.
    let FlightPlan::Fly(g) = m.plan(5000, 0.85 * 288_000.0) else {
        panic!("85 % SOH still flies at 146 km/h");
    };
    assert!((g.dod - f.dod / 0.85).abs() < 1e-12);
    assert!((g.stress / f.stress - 1.0 / 0.85).abs() < 1e-12);

    // First-flight reading: the factor starts at 1, so the first stress is the C-rate.
    let m = leg(&s, 50.0, 146.0, policy(0.5, DodRef::FirstFlight));
    let FlightPlan::Fly(f) = m.plan(1, 288_000.0) else {
        panic!("146 km/h must fly the 50 km leg");
    };
    assert!((f.stress - i / 80.0).abs() < 1e-12);
    let FlightPlan::Fly(g) = m.plan(2, 0.9 * 288_000.0) else {
        panic!("90 % SOH still flies");
    };
    assert!((g.stress - (i / 80.0) / 0.9).abs() < 1e-12);
}

#[test]
fn dod_limit_stops_and_first_flight_over_the_limit_is_infeasible() {
    let s = efan();
    let m = leg(&s, 50.0, 146.0, DodPolicy::PAPER);
    // Exactly at the limit still flies; just above it stops.
    let at_limit = m.charge_c() / 0.5;
    assert!(matches!(m.plan(1, at_limit), FlightPlan::Fly(_)));
    assert_eq!(
        m.plan(1, at_limit * (1.0 - 1e-9)),
        FlightPlan::Stop(StopReason::DodLimit)
    );
    // 60 km/h needs far more than 50 % of a new pack for 50 km.
    let slow = leg(&s, 50.0, 60.0, DodPolicy::PAPER);
    assert!(slow.dod_at(s.battery.capacity_c()) > 0.5);
    for k in 0..s.fades.len() {
        let r = fly(&s, k, &slow, None);
        assert_eq!(r.stop, StopReason::Infeasible);
        assert_eq!(r.cycles, 0);
        assert_eq!(r.total_distance_m, 0.0);
    }
    // A long leg ends on the DOD limit before the pack reaches 80 % SOH.
    let long = leg(&s, 60.0, 131.0, DodPolicy::PAPER);
    let r = fly(&s, 0, &long, None);
    assert_eq!(r.stop, StopReason::DodLimit);
    assert!(r.final_soh > 0.8, "{}", r.final_soh);
    assert!(r.last_dod <= 0.5 && r.last_dod > 0.49, "{}", r.last_dod);
}

#[test]
fn constructor_rejects_unphysical_inputs_with_named_fields() {
    let s = efan();
    let (a, b) = (&s.aircraft, &s.battery);
    let p = DodPolicy::PAPER;
    let e = FixedLeg::new(a, b, 0.0, 40.0, p).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid leg = 0 m: expected a finite number > 0"
    );
    assert!(FixedLeg::new(a, b, f64::NAN, 40.0, p).is_err());
    assert!(FixedLeg::new(a, b, f64::INFINITY, 40.0, p).is_err());
    assert!(FixedLeg::new(a, b, -1.0, 40.0, p).is_err());
    let e = FixedLeg::new(a, b, 50_000.0, -3.0, p).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid speed = -3 m/s: expected a finite number > 0"
    );
    assert!(FixedLeg::with_charge(b, 50_000.0, 40.0, 0.0, 50.0, p).is_err());
    assert!(FixedLeg::with_charge(b, 50_000.0, 40.0, 1e5, f64::NAN, p).is_err());
    for bad in [0.0, -0.1, 1.2, f64::NAN, f64::INFINITY] {
        let e = DodPolicy::new(bad, DodRef::Design).unwrap_err();
        assert!(
            e.to_string().starts_with("invalid dod_max = ")
                && e.to_string()
                    .ends_with("expected a finite number in (0, 1]"),
            "{e}"
        );
    }
    assert_eq!(DodPolicy::new(1.0, DodRef::Design).unwrap().dod_max(), 1.0);
}

#[test]
fn dod_ref_names_round_trip() {
    for r in DodRef::ALL {
        assert_eq!(r.as_str().parse::<DodRef>().unwrap(), r);
        assert_eq!(r.to_string(), r.as_str());
    }
    assert_eq!(DodRef::default(), DodRef::Design);
    assert_eq!(
        "First-Flight".parse::<DodRef>().unwrap(),
        DodRef::FirstFlight
    );
    let e = "initial".parse::<DodRef>().unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid dod_ref: unknown reading \"initial\": expected design or first-flight"
    );
}

#[test]
fn with_charge_matches_new_for_the_nominal_current() {
    let s = efan();
    let v = 120.0 / 3.6;
    let i = s.aircraft.current_a(v, s.battery.voltage_v());
    let p = DodPolicy::PAPER;
    let a = FixedLeg::new(&s.aircraft, &s.battery, 50_000.0, v, p).unwrap();
    let b = FixedLeg::with_charge(&s.battery, 50_000.0, v, i * 50_000.0 / v, i, p).unwrap();
    assert_eq!(fly(&s, 1, &a, None), fly(&s, 1, &b, None));
    // More charge per flight (e.g. voltage sag) gives fewer flights.
    let c = FixedLeg::with_charge(&s.battery, 50_000.0, v, 1.05 * i * 50_000.0 / v, i, p).unwrap();
    assert!(fly(&s, 1, &c, None).cycles < fly(&s, 1, &a, None).cycles);
}

fn dod_ref_strategy() -> impl Strategy<Value = DodRef> {
    prop_oneof![Just(DodRef::Design), Just(DodRef::FirstFlight)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn longer_leg_never_gives_more_flights(
        leg_km in 5.0f64..80.0, extra_km in 0.0f64..30.0, speed in 80.0f64..200.0,
        dod_max in 0.2f64..=1.0, r in dod_ref_strategy(), fade in 0usize..3,
    ) {
        let s = efan();
        let p = policy(dod_max, r);
        let short = fly_capped(&s, fade, &leg(&s, leg_km, speed, p), None, &capped());
        let long = fly_capped(&s, fade, &leg(&s, leg_km + extra_km, speed, p), None, &capped());
        prop_assert!(long.cycles <= short.cycles, "{} > {}", long.cycles, short.cycles);
    }

    #[test]
    fn larger_dod_limit_never_gives_fewer_flights(
        leg_km in 5.0f64..80.0, speed in 80.0f64..200.0,
        dod_max in 0.2f64..=1.0, more in 0.0f64..0.5, r in dod_ref_strategy(), fade in 0usize..3,
    ) {
        let s = efan();
        let lo = fly_capped(&s, fade, &leg(&s, leg_km, speed, policy(dod_max, r)), None, &capped());
        let hi_max = (dod_max + more).min(1.0);
        let hi = fly_capped(&s, fade, &leg(&s, leg_km, speed, policy(hi_max, r)), None, &capped());
        prop_assert!(hi.cycles >= lo.cycles, "{} < {}", hi.cycles, lo.cycles);
    }

    #[test]
    fn history_dod_grows_fade_never_reverses_and_limits_hold(
        leg_km in 5.0f64..80.0, speed in 80.0f64..200.0,
        dod_max in 0.2f64..=1.0, r in dod_ref_strategy(), fade in 0usize..3,
    ) {
        let s = efan();
        let p = policy(dod_max, r);
        let m = leg(&s, leg_km, speed, p);
        let mut h = Vec::new();
        let sum = fly_capped(&s, fade, &m, Some(&mut h), &capped());
        prop_assert_eq!(h.len() as u64, sum.cycles);
        let q0 = s.battery.capacity_c();
        let first_dod = m.charge_c() / q0;
        if first_dod > dod_max {
            prop_assert_eq!(sum.stop, StopReason::Infeasible);
        } else {
            prop_assert!(sum.cycles > 0);
            prop_assert!(matches!(
                sum.stop,
                StopReason::EndOfLife | StopReason::DodLimit | StopReason::CycleCap
            ));
            prop_assert!((sum.first_dod - first_dod).abs() < 1e-12);
        }
        let dod_ref = match r { DodRef::Design => dod_max, DodRef::FirstFlight => first_dod };
        for w in h.windows(2) {
            prop_assert!(w[1].capacity_c <= w[0].capacity_c, "fade reversed at {}", w[1].cycle);
            prop_assert!(w[1].flight.dod >= w[0].flight.dod, "DOD fell at {}", w[1].cycle);
            prop_assert!(w[1].flight.stress >= w[0].flight.stress);
        }
        for c in &h {
            prop_assert!(c.flight.dod <= dod_max);
            prop_assert!(c.soh >= s.battery.eol_soh());
            let expected = m.c_rate() * c.flight.dod / dod_ref;
            prop_assert!((c.flight.stress / expected - 1.0).abs() < 1e-9);
        }
        if let Some(last) = h.last() {
            prop_assert_eq!(last.flight.dod, sum.last_dod);
            // The life ended for its stated reason.
            match sum.stop {
                StopReason::EndOfLife => prop_assert!(sum.final_soh < s.battery.eol_soh()),
                StopReason::DodLimit => prop_assert!(m.dod_at(sum.final_capacity_c) > dod_max),
                StopReason::CycleCap => prop_assert_eq!(sum.cycles, CAP),
                other => prop_assert!(false, "unexpected stop {:?}", other),
            }
        }
    }
}

#[test]
fn fade_laws_are_used_as_given() {
    // A zero-α law never fades, so a feasible leg flies until the cycle cap.
    let s = efan();
    let m = leg(&s, 50.0, 130.0, DodPolicy::PAPER);
    let law = Fade::linear(0.0).unwrap();
    let opts = LifetimeOptions::with_max_cycles(1234).unwrap();
    let r = with_law!(&law, |l| simulate(&s.battery, l, &m, &opts, None));
    assert_eq!(r.stop, StopReason::CycleCap);
    assert_eq!(r.cycles, 1234);
    assert!((r.total_distance_m - 1234.0 * 50_000.0).abs() < 1e-3);
}

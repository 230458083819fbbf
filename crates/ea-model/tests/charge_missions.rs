//! A charge on the full-discharge and fixed-leg missions (issue 20, item 1): `k = 0` with a full
//! charge flies today's lives bit for bit; the charge stress scales the law once (closed form and
//! vector lanes stay exact); a lower ceiling or a lower `to_soc` never lengthens the headroom.

use ea_model::charge::{ChargeSpec, ChargeStressSpec};
use ea_model::input::ScenarioSpec;
use ea_model::lifetime::{LifetimeOptions, LifetimeSummary, simulate, simulate_many};
use ea_model::mission::{AnyMission, FixedLegSpec, MissionSpec};
use ea_model::params::Scenario;
use ea_model::units::kmh_to_ms;

const VTC6: &str = include_str!("../../../examples/evtol-vtc6/scenario.toml");

fn charge(c_rate: f64, cv: f64, to_soc: Option<f64>) -> ChargeSpec {
    ChargeSpec {
        to_soc,
        ..ChargeSpec::cc_cv(c_rate, cv)
    }
}

fn with_charge(m: &MissionSpec, c: Option<ChargeSpec>) -> MissionSpec {
    let mut m = m.clone();
    *m.charge_mut() = c;
    m
}

/// `spec` flying `mission`, every fade law with the charge term `k` (none: no term).
fn scenario(spec: &ScenarioSpec, mission: &MissionSpec, k: Option<f64>) -> Scenario {
    let mut s = spec.clone();
    for f in &mut s.fade {
        f.charge = k.map(|k| ChargeStressSpec {
            k,
            c_ref: 1.0,
            c_rate: None,
        });
    }
    s.mission = Some(mission.clone());
    s.validate().unwrap()
}

/// A small UAV on the VTC6 cell of the eVTOL example (its pack, fade and resistance laws), with
/// an end of life at 80 % so that full-discharge lives end.
fn vtc6_uav() -> ScenarioSpec {
    let mut s: ScenarioSpec = toml::from_str(VTC6).unwrap();
    s.aircraft.mass_kg = 0.6;
    s.aircraft.wing_area_m2 = 0.3;
    s.battery.eol_soh = 0.8;
    s.mission = None;
    s
}

fn lives(sc: &Scenario, m: &MissionSpec, kmh: f64, opts: &LifetimeOptions) -> Vec<LifetimeSummary> {
    let mission = m.build(sc, kmh_to_ms(kmh)).unwrap();
    sc.fades
        .iter()
        .map(|f| ea_model::with_law!(&f.fade, |l| simulate(&sc.battery, l, &mission, opts, None)))
        .collect()
}

fn bits(s: &LifetimeSummary) -> [u64; 6] {
    [
        s.cycles,
        s.total_duration_s.to_bits(),
        s.total_distance_m.to_bits(),
        s.total_charge_c.to_bits(),
        s.final_soh.to_bits(),
        s.last_dod.to_bits(),
    ]
}

#[test]
fn k_zero_and_a_full_charge_fly_today_s_lives_bit_for_bit() {
    let opts = LifetimeOptions::with_max_cycles(200_000).unwrap();
    // The paper's seeds (E-Fan, the three laws) at nominal voltage, and the VTC6 pack.
    let cases = [
        (ScenarioSpec::default(), 50.0, 4.2, [90.0, 130.0, 170.0]),
        (vtc6_uav(), 10.0, 4.2, [40.0, 55.0, 70.0]),
    ];
    let mut compared = 0;
    for (spec, leg_km, full, speeds) in cases {
        for m in [
            MissionSpec::full_discharge(),
            MissionSpec::fixed_leg(leg_km),
        ] {
            let plain = scenario(&spec, &m, None);
            for c in [charge(1.0, full, None), charge(2.5, full, Some(1.0))] {
                let charged = with_charge(&m, Some(c));
                let sc = scenario(&spec, &charged, Some(0.0));
                for v in speeds {
                    let want = lives(&plain, &m, v, &opts);
                    let got = lives(&sc, &charged, v, &opts);
                    for (w, g) in want.iter().zip(&got) {
                        assert_eq!(bits(w), bits(g), "{m:?} {v} km/h: {w:?} vs {g:?}");
                        compared += 1;
                    }
                    // the closed form of the full discharge, and the lanes, on the charged law
                    let mission = charged.build(&sc, kmh_to_ms(v)).unwrap();
                    for (f, w) in sc.fades.iter().zip(&want) {
                        if let AnyMission::FullDischarge(fd) = &mission {
                            let cf = ea_model::closed_form::full_discharge(
                                &sc.battery,
                                &f.fade,
                                fd,
                                &opts,
                            );
                            assert_eq!(cf.cycles, w.cycles);
                        }
                    }
                }
            }
        }
    }
    assert!(compared >= 30, "{compared}");
}

#[test]
fn the_charge_stress_scales_the_law_once_closed_form_and_lanes_included() {
    let opts = LifetimeOptions::with_max_cycles(200_000).unwrap();
    let spec = ScenarioSpec::default();
    for m in [MissionSpec::full_discharge(), MissionSpec::fixed_leg(50.0)] {
        let charged = with_charge(&m, Some(charge(2.0, 4.2, None)));
        let sc = scenario(&spec, &charged, Some(0.5));
        let plain = scenario(&spec, &m, None);
        let missions: Vec<AnyMission> = [90.0, 120.0, 150.0]
            .iter()
            .map(|&v| charged.build(&sc, kmh_to_ms(v)).unwrap())
            .collect();
        for (f, p) in sc.fades.iter().zip(&plain.fades) {
            // the law is today's times 2^0.5, once
            let want_law = p.fade.with_stress_factor(2f64.sqrt());
            assert_eq!(f.fade, want_law);
            let lanes =
                ea_model::with_law!(&f.fade, |l| simulate_many(&sc.battery, l, &missions, &opts));
            for (mission, lane) in missions.iter().zip(&lanes) {
                let one = ea_model::with_law!(&f.fade, |l| simulate(
                    &sc.battery,
                    l,
                    mission,
                    &opts,
                    None
                ));
                assert_eq!(*lane, one);
                if let AnyMission::FullDischarge(fd) = mission {
                    let cf = ea_model::closed_form::full_discharge(&sc.battery, &f.fade, fd, &opts);
                    assert_eq!(cf.cycles, one.cycles);
                }
            }
        }
    }
}

/// A nominal fixed leg flown from a partial charge: the leg fits `min(dod_max, to_soc)`.
#[test]
fn a_partial_charge_ends_a_nominal_leg_at_an_earlier_dod() {
    let opts = LifetimeOptions::with_max_cycles(200_000).unwrap();
    let spec = ScenarioSpec::default();
    let leg = |to_soc: Option<f64>| {
        MissionSpec::FixedLeg(FixedLegSpec {
            leg_km: 50.0,
            dod_max: 0.8,
            charge: to_soc.map(|s| charge(1.0, 4.2, Some(s))),
            ..FixedLegSpec::default()
        })
    };
    let mut last: Option<Vec<u64>> = None;
    let mut fewer = 0;
    for to_soc in [None, Some(0.9), Some(0.7), Some(0.6), Some(0.5), Some(0.45)] {
        let m = leg(to_soc);
        let sc = scenario(&spec, &m, Some(0.0));
        let got: Vec<u64> = lives(&sc, &m, 120.0, &opts)
            .iter()
            .map(|l| {
                if to_soc.is_some_and(|w| w < 0.8) {
                    assert!(l.last_dod <= to_soc.unwrap(), "{l:?}");
                }
                l.cycles
            })
            .collect();
        if let Some(prev) = &last {
            for (a, b) in prev.iter().zip(&got) {
                assert!(b <= a, "{to_soc:?}: {got:?} after {prev:?}");
                fewer += usize::from(b < a);
            }
        }
        last = Some(got);
    }
    assert!(fewer > 0, "a partial charge never shortened a life");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// A lower CV ceiling (or a lower to_soc) never lengthens a flight's headroom: on the VTC6
    /// pack the full discharge delivers no more of the capacity, and the fixed leg flies no
    /// more flights.
    #[test]
    fn a_lower_ceiling_never_lengthens_the_headroom(
        v in 3.9f64..4.2, dv in 0.0f64..0.2, soc in 0.6f64..1.0, dsoc in 0.0f64..0.3,
    ) {
        let opts = LifetimeOptions::with_max_cycles(100_000).unwrap();
        let spec = vtc6_uav();
        let hi = charge(1.0, v, Some(soc));
        let lo = charge(1.0, (v - dv).max(3.8), Some((soc - dsoc).max(0.3)));
        let fd = |c: ChargeSpec| {
            let m = with_charge(&MissionSpec::full_discharge(), Some(c));
            let sc = scenario(&spec, &m, None);
            let AnyMission::FullDischarge(f) = m.build(&sc, kmh_to_ms(50.0)).unwrap() else {
                unreachable!()
            };
            f.usable_fraction()
        };
        proptest::prop_assert!(fd(lo) <= fd(hi), "{lo:?} {} vs {hi:?} {}", fd(lo), fd(hi));
        let leg = |c: ChargeSpec| {
            let m = with_charge(&MissionSpec::fixed_leg(10.0), Some(c));
            let sc = scenario(&spec, &m, None);
            lives(&sc, &m, 50.0, &opts)[0].cycles
        };
        proptest::prop_assert!(leg(lo) <= leg(hi), "{} vs {}", leg(lo), leg(hi));
    }
}

#[test]
fn a_pack_mission_with_a_charge_gives_its_charge_time() {
    let spec = vtc6_uav();
    for m in [MissionSpec::full_discharge(), MissionSpec::fixed_leg(10.0)] {
        let m = with_charge(&m, Some(charge(1.0, 4.2, None)));
        let sc = scenario(&spec, &m, None);
        let mission = m.build(&sc, kmh_to_ms(50.0)).unwrap();
        assert!(mission.has_charge());
        let q0 = sc.battery.capacity_c();
        let t = mission
            .charge_time(mission.first_charge_c(q0), q0, 1.0)
            .unwrap();
        assert!(t.cc_s > 0.0 && t.cv_s > 0.0, "{t:?}");
        // an aged pack (resistance doubled) never charges faster
        let aged = mission
            .charge_time(mission.first_charge_c(q0), q0, 2.0)
            .unwrap();
        assert!(aged.total_s() >= t.total_s(), "{aged:?} vs {t:?}");
    }
    // at nominal voltage there is no cell model: no time
    let m = with_charge(&MissionSpec::fixed_leg(50.0), Some(charge(1.0, 4.2, None)));
    let sc = scenario(&ScenarioSpec::default(), &m, None);
    let mission = m.build(&sc, kmh_to_ms(120.0)).unwrap();
    assert!(mission.has_charge());
    assert!(mission.charge_time(1.0, 1.0, 1.0).is_none());
}

#[test]
fn a_charge_reads_on_every_mission_kind_and_writes_back() {
    for kind in ["full-discharge", "fixed-leg\"\nleg_km = 20.0\n#"] {
        let text = format!(
            "kind = \"{kind}\"\n[charge]\nc_rate = 1.5\ncv_voltage_v = 4.1\nto_soc = 0.9\n"
        );
        let m: MissionSpec = toml::from_str(&text).unwrap();
        let c = m.charge().unwrap();
        assert_eq!((c.c_rate, c.cv_voltage_v, c.to_soc), (1.5, 4.1, Some(0.9)));
        let back: MissionSpec = toml::from_str(&toml::to_string(&m).unwrap()).unwrap();
        assert_eq!(back, m);
    }
    // no charge: written as before
    assert_eq!(
        serde_json::to_string(&MissionSpec::full_discharge()).unwrap(),
        r#"{"kind":"full-discharge"}"#
    );
    let e = toml::from_str::<MissionSpec>("kind = \"full-discharge\"\nleg_km = 3.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("leg_km"), "{e}");
}

/// The charge term carried by the mission (`AnyMission::with_stress_factor`, as a fleet's
/// routes carry it) flies the life of the law scaled once (as a scenario's `[mission.charge]`
/// does), on every mission kind: full discharge, the nominal and the pack fixed leg, and the
/// VTC6 segments mission with its resistance law and voltage end of life. The two are the same
/// product `α · f · s` in another order, so the lives agree within one flight, end for the same
/// reason, and their final SOH within 10⁻⁹.
#[test]
fn a_stress_factor_on_the_mission_flies_the_law_scaled_by_it() {
    let opts = LifetimeOptions::with_max_cycles(200_000).unwrap();
    let f = 2f64.sqrt(); // k = 0.5, c_ref = 1, a 2C charge
    let segments: ScenarioSpec = toml::from_str(VTC6).unwrap();
    let seg_mission = segments.mission.clone().unwrap();
    let cases = [
        (
            ScenarioSpec::default(),
            MissionSpec::full_discharge(),
            120.0,
        ),
        (ScenarioSpec::default(), MissionSpec::fixed_leg(50.0), 120.0),
        (vtc6_uav(), MissionSpec::fixed_leg(10.0), 55.0),
        (segments, seg_mission, 0.0),
    ];
    let mut compared = 0;
    for (spec, m, kmh) in cases {
        let m = with_charge(&m, Some(charge(2.0, 4.2, None)));
        let scaled = scenario(&spec, &m, Some(0.5));
        let plain = scenario(&spec, &m, None);
        let build = |sc: &Scenario| {
            if kmh > 0.0 {
                m.build(sc, kmh_to_ms(kmh)).unwrap()
            } else {
                m.build_without_speed(sc).unwrap()
            }
        };
        let carried = build(&plain).with_stress_factor(f);
        let once = build(&scaled);
        for (a, b) in plain.fades.iter().zip(&scaled.fades) {
            let x = ea_model::with_law!(&a.fade, |l| simulate(
                &plain.battery,
                l,
                &carried,
                &opts,
                None
            ));
            let y = ea_model::with_law!(&b.fade, |l| simulate(
                &scaled.battery,
                l,
                &once,
                &opts,
                None
            ));
            assert_eq!(x.stop, y.stop, "{}: {x:?} {y:?}", a.name);
            assert!(x.cycles.abs_diff(y.cycles) <= 1, "{}: {x:?} {y:?}", a.name);
            assert!(
                (x.final_soh - y.final_soh).abs() < 1e-9,
                "{}: {x:?} {y:?}",
                a.name
            );
            // and the factor does wear: the plain mission flies longer
            let z = ea_model::with_law!(&a.fade, |l| simulate(
                &plain.battery,
                l,
                &build(&plain),
                &opts,
                None
            ));
            assert!(z.cycles > x.cycles, "{}: {z:?} vs {x:?}", a.name);
            compared += 1;
        }
    }
    assert!(compared >= 8, "{compared}");
}

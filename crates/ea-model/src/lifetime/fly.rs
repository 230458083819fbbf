//! One batch engine: the lives of one fade law on many missions, flown by the fastest engine
//! that gives the step engine's answer ([`fly`]), and that choice as a value ([`Engine`]).
//!
//! | engine | missions | cost per life | equal to [`super::simulate_with`] |
//! |---|---|---|---|
//! | [`Engine::ClosedForm`] | every one a full discharge, no resistance growth | O(1) (O(log 1/SOH_eol) linear law) | cycles and stop exactly, totals to 10⁻¹² + n·ε (the loop's own rounding) ([`crate::closed_form`]) |
//! | [`Engine::NominalLanes`] | every one a nominal-voltage fixed leg, no resistance growth | the flights, 16 lives per SIMD pass sharing one fade cursor | bit for bit ([`super::simulate_nominal_legs`]) |
//! | [`Engine::Steps`] | anything else (packs, segments, a mixed batch, resistance growth) | the flights, [`super::LANES`] lives interleaved through [`super::Life::step`] | bit for bit ([`super::simulate_many_with`]) |
//!
//! A resistance law that never grows (`alpha = 0`) counts as none. The engines are
//! sequential: callers split a batch into pieces for threads (the answer does not depend on
//! the split) and take [`Engine::for_missions`] to choose their own stores (the fleet's lane or
//! `Life` packs).
//!
//! ```
//! use ea_model::input::{MissionSpec, ScenarioSpec};
//! use ea_model::lifetime::{Engine, LifetimeOptions, fly, simulate};
//! use ea_model::units::kmh_to_ms;
//! use ea_model::with_law;
//!
//! // The paper's UAM leg at three speeds, the sqrt law: the vector lanes, as one life each.
//! let s = ScenarioSpec::default().validate()?;
//! let legs: Vec<_> = [100.0, 120.0, 140.0]
//!     .into_iter()
//!     .map(|v| MissionSpec::fixed_leg(50.0).build(&s, kmh_to_ms(v)))
//!     .collect::<Result<_, _>>()?;
//! assert_eq!(Engine::for_missions(&legs, None), Engine::NominalLanes);
//! let opts = LifetimeOptions::default();
//! let sqrt = &s.fades[1];
//! let lives = fly(&s.battery, sqrt, &legs, &opts);
//! for (leg, life) in legs.iter().zip(&lives) {
//!     let one = with_law!(&sqrt.fade, |law| simulate(&s.battery, law, leg, &opts, None));
//!     assert_eq!(*life, one);
//! }
//! # Ok::<(), ea_model::ModelError>(())
//! ```

use crate::battery::Battery;
use crate::closed_form;
use crate::mission::any::AnyMission;
use crate::mission::fixed_leg::NominalLeg;
use crate::mission::full_discharge::FullDischarge;
use crate::resistance::ResistanceLaw;
use crate::scenario::NamedFade;
use crate::with_law;

use super::{LifetimeOptions, LifetimeSummary, simulate_many_with, simulate_nominal_legs};

/// Which engine flies a batch of lives (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Engine {
    /// The exact closed form of constant stress ([`closed_form::full_discharge`]).
    ClosedForm,
    /// SIMD lanes of nominal fixed legs sharing one fade cursor
    /// ([`super::simulate_nominal_legs`]).
    NominalLanes,
    /// [`super::Life::step`], lives interleaved ([`super::simulate_many_with`]).
    Steps,
}

fn full_discharge(m: &AnyMission) -> Option<&FullDischarge> {
    match m {
        AnyMission::FullDischarge(f) => Some(f),
        _ => None,
    }
}

fn nominal_leg(m: &AnyMission) -> Option<NominalLeg> {
    match m {
        AnyMission::NominalLeg(l) => Some(*l),
        _ => None,
    }
}

impl Engine {
    /// The engine of `missions` flown with the resistance law `resistance` (module docs).
    pub fn for_missions(missions: &[AnyMission], resistance: Option<&ResistanceLaw>) -> Engine {
        let grows = resistance.is_some_and(|r| !r.never_grows());
        if missions.is_empty() || grows {
            Engine::Steps
        } else if missions.iter().all(|m| full_discharge(m).is_some()) {
            Engine::ClosedForm
        } else if missions.iter().all(|m| nominal_leg(m).is_some()) {
            Engine::NominalLanes
        } else {
            Engine::Steps
        }
    }

    /// `closed-form`, `nominal-lanes` or `steps`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Engine::ClosedForm => "closed-form",
            Engine::NominalLanes => "nominal-lanes",
            Engine::Steps => "steps",
        }
    }
}

/// The life of a pack of `battery` fading by `fade` (its law and resistance growth) on every
/// mission of `missions`, in input order, by [`Engine::for_missions`]'s engine. Each summary
/// is what [`super::simulate_with`] returns for that mission without a history, bit for bit
/// but for the closed form's totals (module docs).
pub fn fly(
    battery: &Battery,
    fade: &NamedFade,
    missions: &[AnyMission],
    options: &LifetimeOptions,
) -> Vec<LifetimeSummary> {
    match Engine::for_missions(missions, fade.resistance.as_ref()) {
        Engine::ClosedForm => {
            // Sized once (a `filter_map` does not tell `collect` its length).
            let mut out = Vec::with_capacity(missions.len());
            out.extend(
                missions
                    .iter()
                    .filter_map(full_discharge)
                    .map(|m| closed_form::full_discharge(battery, &fade.fade, m, options)),
            );
            out
        }
        Engine::NominalLanes => {
            let legs: Vec<NominalLeg> = missions.iter().filter_map(nominal_leg).collect();
            with_law!(&fade.fade, |law| simulate_nominal_legs(
                battery, law, &legs, options
            ))
        }
        Engine::Steps => with_law!(&fade.fade, |law| simulate_many_with(
            battery,
            law,
            fade.resistance,
            missions,
            options
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fade::{Fade, Linear, Sqrt, SqrtExp};
    use crate::input::{MissionSpec, ScenarioSpec, SegmentSpec, SegmentsSpec};
    use crate::lifetime::simulate_with;
    use crate::mission::DodRef;
    use crate::resistance::ResistanceSpec;
    use crate::scenario::Scenario;
    use crate::units::kmh_to_ms;
    use proptest::prelude::*;
    use std::sync::OnceLock;

    /// Every field bit for bit (`==` would let −0 and 0, but not NaN, through).
    fn bits(s: &LifetimeSummary) -> ([u64; 12], crate::lifetime::StopReason) {
        let f = [
            s.total_duration_s,
            s.total_distance_m,
            s.total_charge_c,
            s.final_capacity_c,
            s.final_soh,
            s.first_dod,
            s.last_dod,
            s.last_duration_s,
            s.last_distance_m,
            s.eol_fraction,
            s.final_resistance_factor,
        ];
        let mut out = [s.cycles; 12];
        for (o, x) in out.iter_mut().skip(1).zip(f) {
            *o = x.to_bits();
        }
        (out, s.stop)
    }

    /// The nominal E-Fan scenario and the small UAV pack of the lifetime tests, with a cell
    /// resistance.
    fn scenarios() -> &'static (Scenario, Scenario) {
        static S: OnceLock<(Scenario, Scenario)> = OnceLock::new();
        S.get_or_init(|| {
            let nominal = ScenarioSpec::default().validate().unwrap();
            let mut spec = crate::lifetime::tests::uav_pack();
            if let Some(p) = spec.pack.as_mut() {
                p.cell_resistance_ohm = Some(0.02);
            }
            (nominal, spec.validate().unwrap())
        })
    }

    /// Mission `kind` of `s` at speed `kmh` (0 full discharge, 1 fixed leg, 2 segments).
    fn mission(s: &Scenario, kind: u8, kmh: f64, leg_km: f64, first: bool) -> AnyMission {
        let dod_ref = if first {
            DodRef::FirstFlight
        } else {
            DodRef::Design
        };
        let spec = match kind {
            0 => MissionSpec::full_discharge(),
            1 => MissionSpec::FixedLeg(crate::input::FixedLegSpec {
                leg_km,
                dod_max: 0.8,
                dod_ref,
                charge: None,
            }),
            _ => {
                let w = if s.pack.is_some() { 30.0 } else { 60_000.0 };
                MissionSpec::Segments(SegmentsSpec {
                    segment: vec![
                        SegmentSpec::power("takeoff", 2.0 * w, 60.0),
                        SegmentSpec {
                            name: "cruise".into(),
                            kind: None,
                            power_w: None,
                            duration_s: None,
                            speed_kmh: None,
                            distance_km: Some(leg_km / 10.0),
                        },
                    ],
                    dod_max: 0.9,
                    dod_ref,
                    power_scale: 1.0,
                    charge: None,
                    exact_flights: false,
                })
            }
        };
        spec.build(s, kmh_to_ms(kmh)).unwrap()
    }

    fn law(kind: u8, alpha: f64) -> Fade {
        match kind {
            0 => Fade::Linear(Linear {
                alpha: alpha * 1e-2,
            }),
            1 => Fade::Sqrt(Sqrt { alpha }),
            _ => Fade::SqrtExp(SqrtExp {
                alpha,
                alpha_exp: alpha * 1e-2,
                beta: 1000.0,
            }),
        }
    }

    #[test]
    fn the_engine_follows_the_missions_and_the_resistance() {
        let (nominal, pack) = scenarios();
        let full = vec![mission(nominal, 0, 100.0, 50.0, false); 3];
        let legs = vec![mission(nominal, 1, 100.0, 50.0, false); 3];
        let mut mixed = legs.clone();
        mixed.push(full[0].clone());
        let grows = ResistanceSpec::Linear { alpha: 1e-4 }
            .validate("test")
            .unwrap();
        let flat = ResistanceSpec::Linear { alpha: 0.0 }
            .validate("test")
            .unwrap();
        for (missions, r, want) in [
            (&full, None, Engine::ClosedForm),
            (&full, Some(&flat), Engine::ClosedForm),
            (&full, Some(&grows), Engine::Steps),
            (&legs, None, Engine::NominalLanes),
            (&legs, Some(&grows), Engine::Steps),
            (&mixed, None, Engine::Steps),
            (&vec![], None, Engine::Steps),
            (
                &vec![mission(pack, 1, 60.0, 2.0, false)],
                None,
                Engine::Steps,
            ),
        ] {
            assert_eq!(Engine::for_missions(missions, r), want);
        }
        let f = &nominal.fades[0];
        assert!(fly(&nominal.battery, f, &[], &LifetimeOptions::default()).is_empty());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn fly_equals_simulate_with_per_mission(
            kinds in proptest::collection::vec((0u8..3, 40.0f64..180.0), 1..10),
            on_pack in proptest::bool::ANY, mixed in proptest::bool::ANY,
            law_kind in 0u8..3, alpha in 1e-4f64..4e-3, leg_km in 5.0f64..60.0,
            first in proptest::bool::ANY, cap in 1u64..20_000, grows in 0u8..3,
        ) {
            let (nominal, pack) = scenarios();
            let s = if on_pack { pack } else { nominal };
            let leg_km = if on_pack { leg_km / 20.0 } else { leg_km };
            // A uniform batch (the kind of its first mission) or a mixed one.
            let missions: Vec<AnyMission> = kinds
                .iter()
                .map(|&(k, v)| mission(s, if mixed { k } else { kinds[0].0 }, v, leg_km, first))
                .collect();
            let resistance = match grows {
                0 => None,
                1 => Some(ResistanceSpec::Linear { alpha: 0.0 }.validate("test").unwrap()),
                _ => Some(ResistanceSpec::Sqrt { alpha: 0.02 }.validate("test").unwrap()),
            };
            let fade = NamedFade {
                name: "x".into(),
                fade: law(law_kind, alpha),
                resistance,
                envelope: None,
                charge: None,
            };
            let opts = LifetimeOptions::with_max_cycles(cap).unwrap();
            let engine = Engine::for_missions(&missions, resistance.as_ref());
            let lives = fly(&s.battery, &fade, &missions, &opts);
            prop_assert_eq!(lives.len(), missions.len());
            for (m, got) in missions.iter().zip(&lives) {
                let want = with_law!(&fade.fade, |law| simulate_with(
                    &s.battery, law, resistance, m, &opts, None
                ));
                if let (Engine::ClosedForm, AnyMission::FullDischarge(fd)) = (engine, m) {
                    // The closed form's own answer, and the engine's cycles and stop
                    // (totals to 1e-12: crate::closed_form).
                    let exact = closed_form::full_discharge(&s.battery, &fade.fade, fd, &opts);
                    prop_assert_eq!(bits(got), bits(&exact));
                    prop_assert_eq!((got.cycles, got.stop), (want.cycles, want.stop));
                    let rel = (got.total_distance_m / want.total_distance_m - 1.0).abs();
                    prop_assert!(rel <= 1e-12 || got.total_distance_m == want.total_distance_m);
                } else {
                    prop_assert_eq!(bits(got), bits(&want), "{:?}: {:?} vs {:?}", engine, got, want);
                }
            }
        }
    }
}

//! The mission a user states ([`MissionSpec`]) and [`MissionSpec::build`], the one place that
//! turns it, for a validated scenario and a cruise speed, into the [`AnyMission`] every study
//! flies: nominal voltage or the pack march, full discharge, fixed leg or segments.

use serde::{Deserialize, Serialize};

use crate::charge::Charge;
use crate::error::{ModelError, positive};
use crate::mission::any::AnyMission;
use crate::mission::dod::DodPolicy;
use crate::mission::fixed_leg::FixedLeg;
use crate::mission::full_discharge::FullDischarge;
use crate::mission::segments::Segments;
use crate::scenario::Scenario;
use crate::units::ms_to_kmh;

use super::charge::ChargeSpec;
use super::flight::{FixedLegSpec, SegmentsSpec};

/// The mission flown every cycle, as a user states it (units in the names).
///
/// In TOML: `[mission] kind = "full-discharge"`, or `kind = "fixed-leg"` with `leg_km`,
/// optional `dod_max` (fraction, default 0.5) and `dod_ref` (`"design"` default, or
/// `"first-flight"`), or `kind = "segments"` with `[[mission.segment]]` tables (see
/// [`SegmentsSpec`]). Every kind takes an optional `[mission.charge]` ([`ChargeSpec`],
/// [`crate::charge`]): the charge before every flight, its stress on the fade law and the
/// energy window it leaves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum MissionSpec {
    /// Fly to full discharge at constant speed (Section 4, Figs. 2–5).
    FullDischarge(FullDischargeSpec),
    /// The same leg every flight within a DOD limit: the UAM-like mission (Fig. 6).
    FixedLeg(FixedLegSpec),
    /// Named constant-power segments flown back to back (eVTOL).
    Segments(SegmentsSpec),
}

impl Default for MissionSpec {
    /// The paper's full discharge, without a charge.
    fn default() -> Self {
        Self::full_discharge()
    }
}

/// The full-discharge mission as a user states it: nothing but its optional charge.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FullDischargeSpec {
    /// The charge before every flight, `[mission.charge]` (default none: every flight starts
    /// full). Every flight then flies the charge's energy window down to empty (see
    /// [`crate::mission`], "Full discharge").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charge: Option<ChargeSpec>,
}

/// The kind of a mission, without its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MissionKind {
    /// [`MissionSpec::FullDischarge`].
    FullDischarge,
    /// [`MissionSpec::FixedLeg`].
    FixedLeg,
    /// [`MissionSpec::Segments`].
    Segments,
}

impl MissionSpec {
    /// The paper's full discharge, without a charge.
    pub const fn full_discharge() -> Self {
        MissionSpec::FullDischarge(FullDischargeSpec { charge: None })
    }

    /// The paper's UAM mission on a leg of `leg_km`: DOD at most 50 %, design reading.
    pub fn fixed_leg(leg_km: f64) -> Self {
        MissionSpec::FixedLeg(FixedLegSpec {
            leg_km,
            ..FixedLegSpec::default()
        })
    }

    /// Which mission this is.
    pub fn kind(&self) -> MissionKind {
        match self {
            MissionSpec::FullDischarge(_) => MissionKind::FullDischarge,
            MissionSpec::FixedLeg(_) => MissionKind::FixedLeg,
            MissionSpec::Segments(_) => MissionKind::Segments,
        }
    }

    /// Stable machine name: `full-discharge`, `fixed-leg` or `segments`.
    pub fn kind_name(&self) -> &'static str {
        match self.kind() {
            MissionKind::FullDischarge => "full-discharge",
            MissionKind::FixedLeg => "fixed-leg",
            MissionKind::Segments => "segments",
        }
    }

    /// The leg, km, of a fixed-leg mission.
    pub fn leg_km(&self) -> Option<f64> {
        match self {
            MissionSpec::FixedLeg(f) => Some(f.leg_km),
            MissionSpec::FullDischarge(_) | MissionSpec::Segments(_) => None,
        }
    }

    /// The charge before every flight, `[mission.charge]`, when stated (any mission kind).
    pub fn charge(&self) -> Option<&ChargeSpec> {
        match self {
            MissionSpec::FullDischarge(f) => f.charge.as_ref(),
            MissionSpec::FixedLeg(f) => f.charge.as_ref(),
            MissionSpec::Segments(s) => s.charge.as_ref(),
        }
    }

    /// The charge before every flight, mutably (any mission kind; `None` when not stated).
    pub fn charge_mut(&mut self) -> &mut Option<ChargeSpec> {
        match self {
            MissionSpec::FullDischarge(f) => &mut f.charge,
            MissionSpec::FixedLeg(f) => &mut f.charge,
            MissionSpec::Segments(s) => &mut s.charge,
        }
    }

    /// Checks the parameters before any work.
    ///
    /// # Errors
    /// As [`FixedLegSpec::validate`] or [`SegmentsSpec::validate`].
    pub fn validate(&self) -> Result<(), ModelError> {
        self.check().map(|_| ())
    }

    /// The mission with its own values checked, once: it then builds at any number of speeds
    /// and scenarios ([`CheckedMission::build`]) without checking them again.
    ///
    /// # Errors
    /// As [`Self::validate`].
    pub fn check(&self) -> Result<CheckedMission<'_>, ModelError> {
        let charge = |c: &Option<ChargeSpec>| c.as_ref().map(ChargeSpec::validate).transpose();
        Ok(CheckedMission(match self {
            MissionSpec::FullDischarge(f) => Checked::FullDischarge(charge(&f.charge)?),
            MissionSpec::FixedLeg(f) => {
                let (leg_m, policy) = f.validate()?;
                Checked::FixedLeg(leg_m, policy, charge(&f.charge)?)
            }
            MissionSpec::Segments(s) => Checked::Segments(s, s.validate()?),
        }))
    }

    /// Whether a study must give a cruise speed (every mission but segments whose cruise
    /// segments all state their own).
    pub fn needs_speed(&self) -> bool {
        match self {
            MissionSpec::Segments(s) => s.uses_study_speed(),
            _ => true,
        }
    }

    /// [`Self::build`] without a study speed: only for missions that do not need one
    /// ([`Self::needs_speed`]).
    ///
    /// # Errors
    /// As [`Self::build`], or a mission that needs a speed.
    pub fn build_without_speed(&self, scenario: &Scenario) -> Result<AnyMission, ModelError> {
        match self {
            MissionSpec::Segments(s) => Ok(AnyMission::Segments(Box::new(Segments::new(
                s, scenario, None,
            )?))),
            _ => Err(ModelError::Invalid {
                field: "speed".into(),
                message: format!("the {} mission needs a cruise speed", self.kind_name()),
            }),
        }
    }

    /// The mission of `scenario` at cruise speed `speed_ms`: at the nominal voltage of Eq. 4, or,
    /// when the scenario has a voltage-aware pack, from the fresh pack's constant-power march at
    /// the cruise power `D v / η`.
    ///
    /// # Errors
    /// Invalid mission parameters, a speed that is not finite and positive, or a pack march
    /// that cannot be run (e.g. its step limit).
    pub fn build(&self, scenario: &Scenario, speed_ms: f64) -> Result<AnyMission, ModelError> {
        self.check()?.build(scenario, speed_ms)
    }
}

/// A [`MissionSpec`] whose own values are checked ([`MissionSpec::check`]): a study builds one
/// mission per speed (and a Monte Carlo run per draw) from it, and a `--leg` or a segment list
/// is checked once, not once per build.
#[derive(Debug, Clone, Copy)]
pub struct CheckedMission<'a>(Checked<'a>);

#[derive(Debug, Clone, Copy)]
enum Checked<'a> {
    /// The charge, when stated.
    FullDischarge(Option<Charge>),
    /// The leg, m, its DOD policy and its charge.
    FixedLeg(f64, DodPolicy, Option<Charge>),
    Segments(&'a SegmentsSpec, DodPolicy),
}

impl CheckedMission<'_> {
    /// [`MissionSpec::build`] of the checked mission.
    ///
    /// # Errors
    /// A speed that is not finite and positive, or a pack march that cannot be run.
    pub fn build(&self, scenario: &Scenario, speed_ms: f64) -> Result<AnyMission, ModelError> {
        let speed = || {
            positive("speed", speed_ms, "m/s")
                .map_err(|_| positive("speed", ms_to_kmh(speed_ms), "km/h").unwrap_err())
        };
        let (a, b) = (&scenario.aircraft, &scenario.battery);
        Ok(match (self.0, &scenario.pack) {
            (Checked::FullDischarge(charge), None) => AnyMission::FullDischarge(
                FullDischarge::new(a, b, speed()?)?.with_window(charge.map(|c| c.to_soc)),
            ),
            (Checked::FullDischarge(charge), Some(pack)) => {
                let v = speed()?;
                let profile = pack.profile(a.electric_power_w(v))?;
                let window = charge
                    .map(|c| crate::charge::PackCharge::new(pack, b, &c))
                    .transpose()?;
                AnyMission::FullDischarge(FullDischarge::from_profile_charged(
                    v, &profile, b, window,
                ))
            }
            (Checked::Segments(s, policy), _) => AnyMission::Segments(Box::new(
                Segments::with_policy(s, policy, scenario, Some(speed()?))?,
            )),
            (Checked::FixedLeg(leg_m, policy, charge), pack) => {
                let v = speed()?;
                match pack {
                    None => AnyMission::NominalLeg(
                        FixedLeg::new(a, b, leg_m, v, policy)?
                            .with_window(charge.map(|c| c.to_soc)),
                    ),
                    Some(pack) => {
                        let profile = pack.profile(a.electric_power_w(v))?;
                        let window = charge
                            .map(|c| crate::charge::PackCharge::new(pack, b, &c))
                            .transpose()?;
                        AnyMission::PackLeg(Box::new(FixedLeg::from_profile_charged(
                            profile, b, leg_m, v, policy, window,
                        )?))
                    }
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::{ScenarioSpec, SegmentSpec};
    use crate::units::kmh_to_ms;

    /// A mission checked once builds, at every speed and on every scenario, the very mission the
    /// constructors build from a spec validated each time (`FixedLeg::new` of the leg and policy
    /// of `FixedLegSpec::validate`, `Segments::new`, which validates its spec); an invalid
    /// mission is refused by `check` in the words `build` used.
    #[test]
    fn a_mission_checked_once_builds_what_each_build_checked() {
        let nominal = ScenarioSpec::default().validate().unwrap();
        let pack = crate::lifetime::tests::uav_pack().validate().unwrap();
        let segments = SegmentsSpec {
            segment: vec![
                SegmentSpec::power("takeoff", 30.0, 60.0),
                SegmentSpec::power("landing", 30.0, 60.0),
            ],
            dod_max: 1.0,
            dod_ref: crate::mission::DodRef::Design,
            power_scale: 1.0,
            charge: None,
            exact_flights: false,
        };
        let leg = FixedLegSpec {
            leg_km: 2.0,
            ..FixedLegSpec::default()
        };
        let specs = [MissionSpec::FixedLeg(leg), MissionSpec::Segments(segments)];
        let mut built = 0;
        for s in [&nominal, &pack] {
            for spec in &specs {
                let checked = spec.check().unwrap();
                for kmh in [40.0, 95.0, 150.0] {
                    let v = kmh_to_ms(kmh);
                    let expected = match spec {
                        MissionSpec::FixedLeg(f) => {
                            let (leg_m, policy) = f.validate().unwrap();
                            let (a, b) = (&s.aircraft, &s.battery);
                            match &s.pack {
                                None => FixedLeg::new(a, b, leg_m, v, policy)
                                    .map(AnyMission::NominalLeg),
                                Some(p) => FixedLeg::from_profile(
                                    p.profile(a.electric_power_w(v)).unwrap(),
                                    b,
                                    leg_m,
                                    v,
                                    policy,
                                )
                                .map(|m| AnyMission::PackLeg(Box::new(m))),
                            }
                        }
                        MissionSpec::Segments(g) => {
                            Segments::new(g, s, Some(v)).map(|m| AnyMission::Segments(Box::new(m)))
                        }
                        MissionSpec::FullDischarge(_) => unreachable!(),
                    };
                    let got = checked.build(s, v);
                    assert_eq!(
                        format!("{got:?}"),
                        format!("{expected:?}"),
                        "{spec:?} {kmh}"
                    );
                    built += usize::from(got.is_ok());
                }
            }
        }
        assert!(built >= 8, "{built} missions built");
        let bad = MissionSpec::FixedLeg(FixedLegSpec {
            leg_km: 0.0,
            ..FixedLegSpec::default()
        });
        assert_eq!(
            bad.check().unwrap_err().to_string(),
            "invalid leg = 0 km: expected a finite number > 0"
        );
    }
}

//! Missions flown by the lifetime engine.
//!
//! # Full discharge
//!
//! [`FullDischarge`] is the paper's Section 4 study: every cycle flies at constant speed `v` until
//! the pack is empty, drawing the constant current `I(v)` of Eq. 4. With capacity `Q(n)` the cycle
//! adds endurance `E = Q(n)/I` and range `R = v Q(n)/I`, and fades with the C-rate stress
//! `s = I/I_1C` (Eq. 14).
//!
//! # Fixed leg (UAM-like mission)
//!
//! [`FixedLeg`] is the paper's "practical mission resembling urban air mobility operations"
//! (Paek, Kim & Raj, end of Section 4, Fig. 6): every flight covers the same leg `L` at constant
//! speed `v`, and the pack is never drained. With the nominal-voltage current of Eq. 4
//!
//! ```text
//! I(v)  = D(v) v / (η U)                      battery current, A
//! q     = I(v) · L / v = D(v) L / (η U)       charge of one flight, C
//! DOD_n = q / Q(n)                            depth of discharge of flight n
//! stop  if DOD_n > DOD_max                    (StopReason::DodLimit; Infeasible on flight 1)
//! s_n   = (I / I_1C) · DOD_n / DOD_ref        fade stress of flight n (scales every α)
//! ```
//!
//! As the pack fades, `Q(n)` falls, so the same leg needs a deeper discharge and each flight
//! stresses the pack more: the paper multiplies the fade slopes by `DOD_now/DOD_initial` "in a
//! similar manner described in Eq. (14)", on top of the C-rate factor.
//!
//! **Assumption.** The paper does not define `DOD_initial`. Two readings are offered by
//! [`DodRef`]:
//!
//! * [`DodRef::Design`] (the default): `DOD_ref = DOD_max`, the design depth of discharge
//!   (50 % in the paper). A flight at the design depth is stressed exactly by its C-rate; a
//!   shallower one less. With the E-Fan defaults this reproduces the paper's Fig. 6(a) story
//!   (√n battery best below ≈ 146 km/h, all three ≈ 7000 flights at the crossover).
//! * [`DodRef::FirstFlight`]: `DOD_ref = q/Q0`, the DOD of the pack's first flight, so the factor
//!   starts at 1 and the stress is `(I/I_1C) · Q0/Q(n)`. With the E-Fan defaults this gives no
//!   crossover near 146 km/h.
//!
//! The charge of a flight is found by a [`LegDraw`]: at the nominal voltage `U` (constant
//! current, [`Nominal`]) or by a voltage-aware pack's constant-power march ([`PackDraw`], see
//! [`crate::pack`]). [`FixedLeg`] is one mission over either.
//!
//! # Missions as values
//!
//! A [`MissionSpec`] is what a user states (serde, units in the names): `full-discharge`, or
//! `fixed-leg` with `leg_km`, `dod_max` and `dod_ref`. [`MissionSpec::build`] turns it, for a
//! validated scenario and a cruise speed, into an [`AnyMission`], the one value every study
//! flies: it picks nominal voltage or the pack march from the scenario, in one place.
//!
//! # Segments (eVTOL missions)
//!
//! [`Segments`] flies named constant-power segments back to back (take-off, cruise, hover,
//! landing), marching a voltage-aware pack through them with a voltage end of life and
//! internal-resistance growth; see [`segments`] for its equations.

mod dod;
mod fixed_leg;
mod full_discharge;
mod quadrature;
pub mod segments;

pub use dod::{DodPolicy, DodRef};
pub use fixed_leg::{FixedLeg, LegDraw, LegFlight, Nominal, NominalLeg, PackDraw, PackLeg};
pub use full_discharge::FullDischarge;
pub use segments::{Segment, SegmentKind, SegmentSpec, Segments, SegmentsOutcome, SegmentsSpec};

use serde::{Deserialize, Serialize};

use crate::error::{ModelError, positive};
use crate::lifetime::{FlightPlan, Mission};
use crate::params::Scenario;
use crate::units::ms_to_kmh;

/// Shortest fixed leg accepted, km (1 m). Shorter legs are typos, and their subnormal charges
/// slow the arithmetic by orders of magnitude (audit finding F10).
pub const MIN_LEG_KM: f64 = 1e-3;
/// Longest fixed leg accepted, km (a quarter of the Earth's circumference).
pub const MAX_LEG_KM: f64 = 1e4;

fn default_dod_max() -> f64 {
    DodPolicy::PAPER.dod_max()
}

/// The fixed-leg (UAM-like) mission as a user states it, units in the names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedLegSpec {
    /// Length of every flight, km.
    pub leg_km: f64,
    /// Largest depth of discharge a flight may need, fraction in `(0, 1]`.
    #[serde(default = "default_dod_max")]
    pub dod_max: f64,
    /// Reference of the DOD stress factor (`design` or `first-flight`).
    #[serde(default)]
    pub dod_ref: DodRef,
}

impl Default for FixedLegSpec {
    /// The paper's mission: 50 km legs, DOD at most 50 %, stress referred to the design DOD.
    fn default() -> Self {
        Self {
            leg_km: 50.0,
            dod_max: default_dod_max(),
            dod_ref: DodRef::Design,
        }
    }
}

impl FixedLegSpec {
    /// Validates the leg and the DOD policy: the leg in metres and the policy.
    ///
    /// # Errors
    /// A leg that is not finite or outside [`MIN_LEG_KM`]`..=`[`MAX_LEG_KM`] km, or a
    /// `dod_max` outside `(0, 1]`.
    pub fn validate(&self) -> Result<(f64, DodPolicy), ModelError> {
        let leg = positive("leg", self.leg_km, "km")?;
        if !(MIN_LEG_KM..=MAX_LEG_KM).contains(&leg) {
            return Err(crate::error::out_of_range(
                "leg",
                leg,
                "km",
                crate::error::Expected::Other(format!(
                    "a leg from {MIN_LEG_KM} km (1 m) to {MAX_LEG_KM} km"
                )),
            ));
        }
        Ok((leg * 1000.0, DodPolicy::new(self.dod_max, self.dod_ref)?))
    }
}

/// The mission flown every cycle, as a user states it (units in the names).
///
/// In TOML: `[mission] kind = "full-discharge"`, or `kind = "fixed-leg"` with `leg_km`,
/// optional `dod_max` (fraction, default 0.5) and `dod_ref` (`"design"` default, or
/// `"first-flight"`), or `kind = "segments"` with `[[mission.segment]]` tables (see
/// [`SegmentsSpec`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum MissionSpec {
    /// Fly to full discharge at constant speed (Section 4, Figs. 2–5).
    #[default]
    FullDischarge,
    /// The same leg every flight within a DOD limit: the UAM-like mission (Fig. 6).
    FixedLeg(FixedLegSpec),
    /// Named constant-power segments flown back to back (eVTOL).
    Segments(SegmentsSpec),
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
            MissionSpec::FullDischarge => MissionKind::FullDischarge,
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
            MissionSpec::FullDischarge | MissionSpec::Segments(_) => None,
        }
    }

    /// Checks the parameters before any work.
    ///
    /// # Errors
    /// As [`FixedLegSpec::validate`].
    pub fn validate(&self) -> Result<(), ModelError> {
        match self {
            MissionSpec::FixedLeg(f) => {
                f.validate()?;
            }
            MissionSpec::Segments(s) => {
                s.validate()?;
            }
            MissionSpec::FullDischarge => {}
        }
        Ok(())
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
        self.validate()?;
        let v = positive("speed", speed_ms, "m/s")
            .map_err(|_| positive("speed", ms_to_kmh(speed_ms), "km/h").unwrap_err())?;
        let (a, b) = (&scenario.aircraft, &scenario.battery);
        Ok(match (self, &scenario.pack) {
            (MissionSpec::FullDischarge, None) => {
                AnyMission::FullDischarge(FullDischarge::new(a, b, v)?)
            }
            (MissionSpec::FullDischarge, Some(pack)) => {
                let profile = pack.profile(a.electric_power_w(v))?;
                AnyMission::FullDischarge(FullDischarge::from_profile(v, &profile, b))
            }
            (MissionSpec::Segments(s), _) => {
                AnyMission::Segments(Box::new(Segments::new(s, scenario, Some(v))?))
            }
            (MissionSpec::FixedLeg(f), pack) => {
                let (leg_m, policy) = f.validate()?;
                match pack {
                    None => AnyMission::NominalLeg(FixedLeg::new(a, b, leg_m, v, policy)?),
                    Some(pack) => {
                        let profile = pack.profile(a.electric_power_w(v))?;
                        AnyMission::PackLeg(Box::new(FixedLeg::from_profile(
                            profile, b, leg_m, v, policy,
                        )?))
                    }
                }
            }
        })
    }
}

/// A mission ready to fly: the one value every study passes to the lifetime engine.
#[derive(Debug, Clone)]
pub enum AnyMission {
    /// Full discharge (nominal voltage or pack).
    FullDischarge(FullDischarge),
    /// Fixed leg at nominal voltage.
    NominalLeg(NominalLeg),
    /// Fixed leg of a voltage-aware pack.
    PackLeg(Box<PackLeg>),
    /// Constant-power segments (nominal voltage or the segment march).
    Segments(Box<Segments>),
}

impl AnyMission {
    /// Cruise speed, m/s.
    pub fn speed_ms(&self) -> f64 {
        match self {
            AnyMission::FullDischarge(m) => m.speed_ms(),
            AnyMission::NominalLeg(m) => m.speed_ms(),
            AnyMission::PackLeg(m) => m.speed_ms(),
            AnyMission::Segments(m) => m.speed_ms(),
        }
    }

    /// Name of segment `k` of a segments mission (`None` for other missions).
    pub fn segment_name(&self, k: u16) -> Option<&str> {
        match self {
            AnyMission::Segments(m) => Some(m.segment_name(k)),
            _ => None,
        }
    }

    /// Battery current of the first flight on a new pack, A (0 when it cannot be flown).
    pub fn current_a(&self) -> f64 {
        match self {
            AnyMission::FullDischarge(m) => m.current_a(),
            AnyMission::NominalLeg(m) => m.first_current_a(),
            AnyMission::PackLeg(m) => m.first_current_a(),
            AnyMission::Segments(m) => m.first_current_a(),
        }
    }

    /// C-rate of the first flight on a new pack (0 when it cannot be flown).
    pub fn c_rate(&self) -> f64 {
        match self {
            AnyMission::FullDischarge(m) => m.c_rate(),
            AnyMission::NominalLeg(m) => m.c_rate(),
            AnyMission::PackLeg(m) => m.first_c_rate(),
            AnyMission::Segments(m) => m.first_current_a() / m.one_c_current_a(),
        }
    }

    /// Depth of discharge of the first flight on a new pack of capacity `q0_c` (∞ when the
    /// pack cannot fly it).
    pub fn first_dod(&self, q0_c: f64) -> f64 {
        match self {
            AnyMission::FullDischarge(m) => {
                if m.usable_fraction() > 0.0 {
                    m.usable_fraction()
                } else {
                    f64::INFINITY
                }
            }
            AnyMission::NominalLeg(m) => m.dod_at(q0_c),
            AnyMission::PackLeg(m) => m.first_dod().unwrap_or(f64::INFINITY),
            AnyMission::Segments(m) => match m.first() {
                SegmentsOutcome::Flew { charge_c, .. } => charge_c / q0_c,
                _ => f64::INFINITY,
            },
        }
    }

    /// Charge of the first flight on a new pack of capacity `q0_c`, C (0 when it cannot be
    /// flown).
    pub fn first_charge_c(&self, q0_c: f64) -> f64 {
        match self {
            AnyMission::FullDischarge(m) => m.usable_fraction() * q0_c,
            AnyMission::NominalLeg(m) => m.charge_c(),
            AnyMission::PackLeg(m) => m.first_charge_c(),
            AnyMission::Segments(m) => m.first_charge_c(),
        }
    }

    /// Whether a new pack can start this mission at all (a pack that cannot deliver the power
    /// even when full cannot).
    pub fn can_start(&self) -> bool {
        match self {
            AnyMission::FullDischarge(m) => m.usable_fraction() > 0.0,
            AnyMission::NominalLeg(_) => true,
            AnyMission::PackLeg(m) => m.profile().can_start(),
            AnyMission::Segments(m) => m.start_problem().is_none(),
        }
    }

    /// Why a fresh pack cannot start (the march's own words), when it cannot.
    pub fn start_problem(&self) -> Option<&str> {
        match self {
            AnyMission::FullDischarge(m) => m.start_problem(),
            AnyMission::NominalLeg(_) => None,
            AnyMission::PackLeg(m) => m.profile().start_problem(),
            AnyMission::Segments(m) => m.start_problem(),
        }
    }
}

impl Mission for AnyMission {
    #[inline(always)]
    fn plan(&self, flight: u64, capacity_c: f64) -> FlightPlan {
        match self {
            AnyMission::FullDischarge(m) => m.plan(flight, capacity_c),
            AnyMission::NominalLeg(m) => m.plan(flight, capacity_c),
            AnyMission::PackLeg(m) => m.plan(flight, capacity_c),
            AnyMission::Segments(m) => m.plan(flight, capacity_c),
        }
    }

    #[inline]
    fn plan_aged(&self, flight: u64, capacity_c: f64, resistance_factor: f64) -> FlightPlan {
        match self {
            AnyMission::Segments(m) => m.plan_aged(flight, capacity_c, resistance_factor),
            other => other.plan(flight, capacity_c),
        }
    }
}

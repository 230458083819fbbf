//! [`AnyMission`]: a mission ready to fly, whichever kind it is (built by
//! [`crate::input::MissionSpec::build`]).

use crate::lifetime::{FlightPlan, Mission};

use super::fixed_leg::{NominalLeg, PackLeg};
use super::full_discharge::FullDischarge;
use super::segments::{Segments, SegmentsOutcome};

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

    /// Whether the mission states a charge before every flight (`[mission.charge]`).
    pub fn has_charge(&self) -> bool {
        match self {
            AnyMission::FullDischarge(m) => m.has_charge(),
            AnyMission::NominalLeg(m) => m.has_charge(),
            AnyMission::PackLeg(m) => m.has_charge(),
            AnyMission::Segments(m) => m.charge().is_some(),
        }
    }

    /// The time of the charge that refills a flight of charge `charge_c` (C) flown with the
    /// pack at `capacity_c` (C) and relative resistance `r`; `None` without a charge, a
    /// voltage-aware pack or a charge resistance ([`Segments::charge_time`],
    /// [`crate::charge::PackCharge::time`]).
    pub fn charge_time(
        &self,
        charge_c: f64,
        capacity_c: f64,
        r: f64,
    ) -> Option<crate::charge::ChargeTime> {
        match self {
            AnyMission::Segments(m) => m.charge_time(charge_c, capacity_c, r),
            AnyMission::FullDischarge(m) => m.charge_time(charge_c, capacity_c, r),
            AnyMission::PackLeg(m) => m.charge_time(charge_c, capacity_c, r),
            AnyMission::NominalLeg(_) => None,
        }
    }

    /// The same mission with every flight's fade stress multiplied by `factor` (finite, ≥ 0):
    /// the charge term `(c_rate / c_ref)^k` of a fade law ([`crate::charge::ChargeStress`])
    /// carried by the mission rather than by the law, where missions charged at different rates
    /// share one law (the routes of a fleet group). The stress multiplies every α of the
    /// capacity and resistance laws, so a mission with factor `f` flies as the law scaled by
    /// `f` ([`crate::fade::Fade::with_stress_factor`]) up to rounding; a factor of 1 returns the
    /// mission unchanged, bit for bit.
    ///
    /// ```
    /// use ea_model::lifetime::{FlightPlan, Mission};
    /// use ea_model::mission::{AnyMission, DodPolicy, NominalLeg};
    /// use ea_model::params::ScenarioSpec;
    /// let s = ScenarioSpec::default().validate()?;
    /// let leg = NominalLeg::new(&s.aircraft, &s.battery, 50e3, 120.0 / 3.6, DodPolicy::PAPER)?;
    /// let plain = AnyMission::NominalLeg(leg);
    /// let fast = plain.clone().with_stress_factor(1.5);
    /// let q = s.battery.capacity_c();
    /// let (FlightPlan::Fly(a), FlightPlan::Fly(b)) = (plain.plan(1, q), fast.plan(1, q)) else {
    ///     unreachable!()
    /// };
    /// assert!((b.stress / a.stress - 1.5).abs() < 1e-15);
    /// assert_eq!(a.charge_c, b.charge_c); // the charge drawn is the same
    /// # Ok::<(), ea_model::ModelError>(())
    /// ```
    #[must_use]
    pub fn with_stress_factor(self, factor: f64) -> Self {
        debug_assert!(
            factor.is_finite() && factor >= 0.0,
            "stress factor {factor}"
        );
        if factor == 1.0 {
            return self;
        }
        match self {
            AnyMission::FullDischarge(m) => AnyMission::FullDischarge(m.with_stress_factor(factor)),
            AnyMission::NominalLeg(m) => AnyMission::NominalLeg(m.with_stress_factor(factor)),
            AnyMission::PackLeg(m) => AnyMission::PackLeg(Box::new(m.with_stress_factor(factor))),
            AnyMission::Segments(m) => AnyMission::Segments(Box::new(m.with_stress_factor(factor))),
        }
    }

    /// The same mission with every segment flight computed exactly, no table of flights
    /// ([`Segments::with_exact_flights`]; other missions are returned as they are).
    pub fn with_exact_flights(self) -> Self {
        match self {
            AnyMission::Segments(m) => AnyMission::Segments(Box::new(m.with_exact_flights())),
            other => other,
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

//! The fixed leg flown flight after flight within a DOD limit, generic over how the charge of a
//! flight is found: [`Nominal`] (constant current at the nominal voltage, Eq. 4) or
//! [`PackDraw`] (a voltage-aware pack's constant-power march, [`crate::pack`]). The DOD limit,
//! the stop rule and the flight record are written once, in [`FixedLeg::plan`].
//!
//! # The charge's energy window
//!
//! With a `[mission.charge]` every flight starts where the charge leaves the pack
//! ([`crate::charge`], "Energy window"), and the leg must fit what is left above empty:
//!
//! ```text
//! nominal voltage   stop if DOD_n > min(dod_max, to_soc)      (no cell curve: the CV ceiling sets no window)
//! [pack]            DOD_n = x_1(t_0 + T/h) − x_0              x_0 the charge's start fraction,
//!                                                             t_0 the fresh march's time to it
//! ```
//!
//! At nominal voltage the leg's charge and stress do not change (the same current for the same
//! time); only the limit does, so a partial charge ends the life at an earlier DOD. With a pack
//! the flight is the fresh profile's from `x_0` (the pack assumption of [`crate::pack`]: at SOH
//! `h` the fresh march's time runs `1/h` faster, so the flight spans `[t_0, t_0 + T/h]`): it
//! draws more where the curve is lower, and stops where the profile reaches the cutoff. The
//! stress is the leg's rule on that DOD. A full charge (`to_soc = 1` and, with a pack, the
//! ceiling at `full_voltage_v`) gives `x_0 = t_0 = 0` and today's flights bit for bit.

use crate::aero::Aircraft;
use crate::battery::Battery;
use crate::charge::{ChargeTime, PackCharge};
use crate::error::{ModelError, positive};
use crate::lifetime::{Flight, FlightPlan, Mission, StopReason};
use crate::pack::PowerProfile;

use super::dod::{DodPolicy, DodRef};

/// What one flight of a leg draws from a pack of a given capacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegFlight {
    /// Depth of discharge, fraction of the present capacity.
    pub dod: f64,
    /// Charge drawn, C.
    pub charge_c: f64,
    /// Fade stress `(I/I_1C) · DOD/DOD_ref`.
    pub stress: f64,
}

/// How the charge, DOD and stress of one flight of a leg are found.
pub trait LegDraw {
    /// The flight with the pack at `capacity_c` coulombs, or `None` when the pack cannot fly the
    /// leg at all (it stops before the leg ends, or its DOD is not a number).
    fn draw(&self, capacity_c: f64) -> Option<LegFlight>;

    /// Multiplies every flight's stress by `factor` (a charge term's, [`crate::charge`]).
    fn scale_stress(&mut self, factor: f64);
}

/// Constant current at the nominal voltage: every flight draws the same charge `q = I L / v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    charge_c: f64,
    c_rate: f64,
    /// `(I/I_1C) / DOD_ref`: the stress is this times `DOD_n`.
    stress_per_dod: f64,
}

impl LegDraw for Nominal {
    #[inline(always)]
    fn draw(&self, capacity_c: f64) -> Option<LegFlight> {
        let dod = self.charge_c / capacity_c;
        if dod.is_nan() {
            return None;
        }
        Some(LegFlight {
            dod,
            charge_c: self.charge_c,
            stress: self.stress_per_dod * dod,
        })
    }

    fn scale_stress(&mut self, factor: f64) {
        self.stress_per_dod *= factor;
    }
}

/// A voltage-aware pack flown at constant power (see [`crate::pack`]): a leg of duration `T` on
/// a pack at SOH `h` draws the fraction `x = x_1(T/h)` of its present capacity; `DOD = x`,
/// charge `x Q`, C-rate `x Q / (T I_1C)`, stress `C-rate × DOD / DOD_ref`.
#[derive(Debug, Clone)]
pub struct PackDraw {
    profile: PowerProfile,
    duration_s: f64,
    q0_c: f64,
    /// `1 / (T I_1C)`.
    c_rate_per_charge: f64,
    dod_ref: f64,
    /// The fresh fraction every flight starts at (the charge's window; 0 without).
    start: f64,
    /// The fresh march's time to `start`, s.
    t0_s: f64,
    /// The charge, when stated.
    charge: Option<Box<PackCharge>>,
    /// Factor on every flight's stress (1 unless [`FixedLeg::with_stress_factor`]).
    stress_factor: f64,
}

impl LegDraw for PackDraw {
    #[inline]
    fn draw(&self, capacity_c: f64) -> Option<LegFlight> {
        let soh = capacity_c / self.q0_c;
        // A NaN SOH or DOD fails these comparisons too: the leg cannot be flown.
        if soh.is_nan() || soh <= 0.0 {
            return None;
        }
        let dod = self
            .profile
            .fraction_at(self.t0_s + self.duration_s / soh)?
            - self.start;
        if dod.is_nan() || dod <= 0.0 {
            return None;
        }
        let charge_c = dod * capacity_c;
        let c_rate = charge_c * self.c_rate_per_charge;
        Some(LegFlight {
            dod,
            charge_c,
            stress: c_rate * dod / self.dod_ref * self.stress_factor,
        })
    }

    fn scale_stress(&mut self, factor: f64) {
        self.stress_factor *= factor;
    }
}

impl PackDraw {
    /// The fresh-pack profile.
    pub fn profile(&self) -> &PowerProfile {
        &self.profile
    }
}

/// A fixed leg flown at constant speed, flight after flight, within a DOD limit (Paek, Kim &
/// Raj, Section 4, Fig. 6). See the [mission module docs](crate::mission) for the equations.
#[derive(Debug, Clone, Copy)]
pub struct FixedLeg<D = Nominal> {
    leg_m: f64,
    speed_ms: f64,
    duration_s: f64,
    policy: DodPolicy,
    draw: D,
    /// The first flight on a new pack (`None`: the pack cannot fly the leg at all).
    first: Option<LegFlight>,
    one_c_current_a: f64,
    /// Whether the mission states a charge.
    charged: bool,
}

/// The fixed leg at nominal voltage.
pub type NominalLeg = FixedLeg<Nominal>;
/// The fixed leg of a voltage-aware pack.
pub type PackLeg = FixedLeg<PackDraw>;

fn leg_and_speed(leg_m: f64, speed_ms: f64) -> Result<(f64, f64), ModelError> {
    Ok((
        positive("leg", leg_m, "m")?,
        positive("speed", speed_ms, "m/s")?,
    ))
}

impl FixedLeg<Nominal> {
    /// The fixed leg `leg_m` of `aircraft` at `speed_ms`, drawing the nominal-voltage current
    /// `I = D v/(η U)` of `battery`; the charge of a flight is `q = I L / v`.
    ///
    /// # Errors
    /// A leg or speed that is not finite and positive.
    pub fn new(
        aircraft: &Aircraft,
        battery: &Battery,
        leg_m: f64,
        speed_ms: f64,
        policy: DodPolicy,
    ) -> Result<Self, ModelError> {
        let (leg, v) = leg_and_speed(leg_m, speed_ms)?;
        let current = aircraft.current_a(v, battery.voltage_v());
        Self::with_charge(battery, leg, v, current * leg / v, current, policy)
    }

    /// The fixed leg `leg_m` at `speed_ms` with an externally computed charge per flight
    /// `charge_c` (C) and effective current `current_a` (A) for the C-rate factor.
    ///
    /// # Errors
    /// Any argument that is not finite and positive.
    pub fn with_charge(
        battery: &Battery,
        leg_m: f64,
        speed_ms: f64,
        charge_c: f64,
        current_a: f64,
        policy: DodPolicy,
    ) -> Result<Self, ModelError> {
        let (leg_m, speed_ms) = leg_and_speed(leg_m, speed_ms)?;
        let charge_c = positive("charge", charge_c, "C")?;
        let c_rate = positive("current", current_a, "A")? / battery.one_c_current_a();
        let dod_ref = match policy.dod_ref() {
            DodRef::Design => policy.dod_max(),
            DodRef::FirstFlight => charge_c / battery.capacity_c(),
        };
        let draw = Nominal {
            charge_c,
            c_rate,
            stress_per_dod: c_rate / dod_ref,
        };
        Ok(Self::assemble(battery, leg_m, speed_ms, policy, draw))
    }

    /// The leg a nominal-voltage segments mission flies ([`super::Segments::nominal_leg`]):
    /// its charge, duration and distance as given (a hover-only route has no distance and may
    /// have no speed), the stress per DOD computed by the segments.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_segments(
        distance_m: f64,
        speed_ms: f64,
        duration_s: f64,
        policy: DodPolicy,
        charge_c: f64,
        stress_per_dod: f64,
        q0_c: f64,
        one_c_current_a: f64,
    ) -> Self {
        let draw = Nominal {
            charge_c,
            c_rate: charge_c / duration_s / one_c_current_a,
            stress_per_dod,
        };
        Self {
            leg_m: distance_m,
            speed_ms,
            duration_s,
            policy,
            first: draw.draw(q0_c),
            draw,
            one_c_current_a,
            charged: false,
        }
    }

    /// The same leg flown from a charge to `to_soc` (`None`: no charge): a flight whose DOD is
    /// above `min(dod_max, to_soc)` stops the life (module docs); the stress, referred to the
    /// design `dod_max`, is unchanged. `Some(1.0)` changes nothing but [`Self::has_charge`].
    pub fn with_window(mut self, to_soc: Option<f64>) -> Self {
        if let Some(w) = to_soc {
            self.charged = true;
            if w < self.policy.dod_max() {
                self.policy = DodPolicy::new(w, self.policy.dod_ref()).unwrap_or(self.policy);
            }
        }
        self
    }

    /// Charge drawn by one flight, C.
    pub fn charge_c(&self) -> f64 {
        self.draw.charge_c
    }
    /// C-rate `I/I_1C` of the flight.
    pub fn c_rate(&self) -> f64 {
        self.draw.c_rate
    }
    /// `(I/I_1C)/DOD_ref`: a flight's fade stress is this times its DOD.
    pub fn stress_per_dod(&self) -> f64 {
        self.draw.stress_per_dod
    }
    /// Depth of discharge the leg needs on a pack of capacity `capacity_c` (C).
    pub fn dod_at(&self, capacity_c: f64) -> f64 {
        self.draw.charge_c / capacity_c
    }
}

impl FixedLeg<PackDraw> {
    /// The leg `leg_m` at `speed_ms` drawing `profile` (the fresh pack at this cruise power).
    ///
    /// # Errors
    /// A leg or speed that is not finite and positive.
    pub fn from_profile(
        profile: PowerProfile,
        battery: &Battery,
        leg_m: f64,
        speed_ms: f64,
        policy: DodPolicy,
    ) -> Result<Self, ModelError> {
        Self::from_profile_charged(profile, battery, leg_m, speed_ms, policy, None)
    }

    /// [`Self::from_profile`] with every flight starting from the window `charge` leaves
    /// (`None`: no charge; module docs).
    ///
    /// # Errors
    /// A leg or speed that is not finite and positive.
    pub fn from_profile_charged(
        profile: PowerProfile,
        battery: &Battery,
        leg_m: f64,
        speed_ms: f64,
        policy: DodPolicy,
        charge: Option<PackCharge>,
    ) -> Result<Self, ModelError> {
        let (leg_m, speed_ms) = leg_and_speed(leg_m, speed_ms)?;
        let duration_s = leg_m / speed_ms;
        let charged = charge.is_some();
        let start = charge.as_ref().map_or(0.0, PackCharge::start_fraction);
        let t0_s = if start == 0.0 {
            0.0
        } else if start < profile.end_fraction() {
            super::full_discharge::time_to_fraction(&profile, start)
        } else {
            // the window is below the cutoff: no flight flies (`fraction_at` is `None` past it)
            f64::INFINITY
        };
        let first_dod = profile
            .fraction_at(t0_s + duration_s)
            .map(|x| x - start)
            .filter(|x| *x > 0.0);
        let dod_ref = match policy.dod_ref() {
            DodRef::Design => policy.dod_max(),
            DodRef::FirstFlight => first_dod.unwrap_or(policy.dod_max()),
        };
        let draw = PackDraw {
            profile,
            duration_s,
            q0_c: battery.capacity_c(),
            c_rate_per_charge: 1.0 / (duration_s * battery.one_c_current_a()),
            dod_ref,
            start,
            t0_s,
            charge: charge.map(Box::new),
            stress_factor: 1.0,
        };
        let mut leg = Self::assemble(battery, leg_m, speed_ms, policy, draw);
        leg.charged = charged;
        Ok(leg)
    }

    /// The fresh-pack profile.
    pub fn profile(&self) -> &PowerProfile {
        self.draw.profile()
    }

    /// The charge on the pack, when the mission states one.
    pub fn charge(&self) -> Option<&PackCharge> {
        self.draw.charge.as_deref()
    }

    /// The time of the charge that refills a flight of charge `charge_c` (C) flown with the pack
    /// at `capacity_c` and relative resistance `r` ([`PackCharge::time`]); `None` without a
    /// charge or a charge resistance.
    pub fn charge_time(&self, charge_c: f64, capacity_c: f64, r: f64) -> Option<ChargeTime> {
        self.draw.charge.as_ref()?.time(charge_c, capacity_c, r)
    }
}

impl<D: LegDraw> FixedLeg<D> {
    fn assemble(battery: &Battery, leg_m: f64, speed_ms: f64, policy: DodPolicy, draw: D) -> Self {
        let first = draw.draw(battery.capacity_c());
        Self {
            leg_m,
            speed_ms,
            duration_s: leg_m / speed_ms,
            policy,
            draw,
            first,
            one_c_current_a: battery.one_c_current_a(),
            charged: false,
        }
    }

    /// Whether the mission states a charge (`[mission.charge]`).
    pub fn has_charge(&self) -> bool {
        self.charged
    }

    /// The same leg with every flight's stress multiplied by `factor ≥ 0`: the charge term of a
    /// fade law ([`crate::charge`], "Charge stress") carried by the mission instead of the law,
    /// where missions charged at different rates share one law (a fleet's routes). The stress
    /// scales every α of the capacity and resistance laws, so this equals the law scaled by
    /// `factor` up to rounding; a factor of 1 changes nothing.
    #[must_use]
    pub fn with_stress_factor(mut self, factor: f64) -> Self {
        if factor != 1.0 {
            self.draw.scale_stress(factor);
            if let Some(f) = &mut self.first {
                f.stress *= factor;
            }
        }
        self
    }

    /// Leg length, m.
    pub fn leg_m(&self) -> f64 {
        self.leg_m
    }
    /// Cruise speed, m/s.
    pub fn speed_ms(&self) -> f64 {
        self.speed_ms
    }
    /// Flight time of the leg, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }
    /// The DOD limit and stress reference.
    pub fn policy(&self) -> DodPolicy {
        self.policy
    }
    /// How a flight's charge is found.
    pub fn draw_model(&self) -> &D {
        &self.draw
    }
    /// Depth of discharge of the first flight on a new pack (`None`: the pack cannot fly it).
    pub fn first_dod(&self) -> Option<f64> {
        self.first.map(|f| f.dod)
    }
    /// Charge of the first flight on a new pack, C (0 when it cannot be flown).
    pub fn first_charge_c(&self) -> f64 {
        self.first.map_or(0.0, |f| f.charge_c)
    }
    /// Mean current of the first flight on a new pack, A (0 when it cannot be flown).
    pub fn first_current_a(&self) -> f64 {
        self.first_charge_c() / self.duration_s
    }
    /// C-rate of the first flight on a new pack (0 when it cannot be flown).
    pub fn first_c_rate(&self) -> f64 {
        self.first_current_a() / self.one_c_current_a
    }
}

impl<D: LegDraw> Mission for FixedLeg<D> {
    #[inline(always)]
    fn plan(&self, _flight: u64, capacity_c: f64) -> FlightPlan {
        match self.draw.draw(capacity_c) {
            Some(f) if f.dod <= self.policy.dod_max() => FlightPlan::Fly(Flight {
                duration_s: self.duration_s,
                distance_m: self.leg_m,
                charge_c: f.charge_c,
                dod: f.dod,
                stress: f.stress,
                voltage: None,
            }),
            // Deeper than the limit, or the pack stops (cutoff voltage, power) before the leg
            // ends.
            _ => FlightPlan::Stop(StopReason::DodLimit),
        }
    }
}

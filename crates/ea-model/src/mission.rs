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
//! The charge of a flight is computed at the nominal voltage `U` (constant current). A
//! voltage-aware mission can supply its own charge per flight and effective C-rate through
//! [`FixedLeg::with_charge`].

use crate::aero::Aircraft;
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, left_open, positive};
use crate::lifetime::{Flight, FlightPlan, Mission, StopReason};
use crate::params::Battery;

/// Full discharge at constant speed and constant current (Paek, Kim & Raj, Section 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullDischarge {
    speed_ms: f64,
    current_a: f64,
    inv_current: f64,
    c_rate: f64,
    /// Fraction of the present capacity a full discharge delivers (1 at nominal voltage; below
    /// 1 when a voltage-aware pack reaches its cutoff first; 0 when it cannot start).
    usable: f64,
}

impl FullDischarge {
    /// The full-discharge mission of `aircraft` at `speed_ms` with the nominal-voltage current
    /// `I = D v/(η U)` of `battery`.
    ///
    /// # Errors
    /// A speed that is not finite and positive.
    pub fn new(aircraft: &Aircraft, battery: &Battery, speed_ms: f64) -> Result<Self, ModelError> {
        let v = positive("speed", speed_ms, "m/s")?;
        Ok(Self::with_current(
            v,
            aircraft.current_a(v, battery.voltage_v()),
            battery,
        ))
    }

    /// Full discharge at `speed_ms` drawing an externally computed constant (or effective)
    /// current `current_a`.
    pub fn with_current(speed_ms: f64, current_a: f64, battery: &Battery) -> Self {
        Self {
            speed_ms,
            current_a,
            inv_current: 1.0 / current_a,
            c_rate: current_a / battery.one_c_current_a(),
            usable: 1.0,
        }
    }

    /// Full discharge at `speed_ms` of a voltage-aware pack whose fresh constant-power discharge
    /// at this speed's power is `profile` ([`crate::pack`]): each cycle delivers the fraction
    /// `x_end` of the present capacity at the profile's mean current.
    pub fn from_profile(
        speed_ms: f64,
        profile: &crate::pack::PowerProfile,
        battery: &Battery,
    ) -> Self {
        if !profile.can_start() {
            return Self {
                speed_ms,
                current_a: 0.0,
                inv_current: 0.0,
                c_rate: 0.0,
                usable: 0.0,
            };
        }
        let current = profile.mean_current_a(battery.capacity_c());
        Self {
            usable: profile.end_fraction(),
            ..Self::with_current(speed_ms, current, battery)
        }
    }

    /// Fraction of the present capacity one cycle delivers.
    pub fn usable_fraction(&self) -> f64 {
        self.usable
    }

    /// Cruise speed, m/s.
    pub fn speed_ms(&self) -> f64 {
        self.speed_ms
    }
    /// Battery current, A.
    pub fn current_a(&self) -> f64 {
        self.current_a
    }
    /// C-rate `I/I_1C`, the fade stress of every cycle.
    pub fn c_rate(&self) -> f64 {
        self.c_rate
    }
}

impl Mission for FullDischarge {
    #[inline]
    fn plan(&self, _flight: u64, capacity_c: f64) -> FlightPlan {
        if self.usable <= 0.0 {
            return FlightPlan::Stop(StopReason::Infeasible);
        }
        let charge = self.usable * capacity_c;
        let t = charge * self.inv_current;
        FlightPlan::Fly(Flight {
            duration_s: t,
            distance_m: self.speed_ms * t,
            charge_c: charge,
            dod: self.usable,
            stress: self.c_rate,
        })
    }
}

/// Which depth of discharge the fixed-leg stress factor `DOD_now/DOD_ref` is referred to.
///
/// The paper's `DOD_initial` is not defined; see the [module docs](self) for the two readings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DodRef {
    /// `DOD_ref = DOD_max`, the design limit (default).
    #[default]
    Design,
    /// `DOD_ref = q/Q0`, the DOD of the pack's first flight.
    FirstFlight,
}

impl DodRef {
    /// Every reading, in documentation order.
    pub const ALL: [DodRef; 2] = [DodRef::Design, DodRef::FirstFlight];

    /// Stable machine name used on the command line and in CSV/JSON: `design`, `first-flight`.
    pub fn as_str(&self) -> &'static str {
        match self {
            DodRef::Design => "design",
            DodRef::FirstFlight => "first-flight",
        }
    }
}

impl std::fmt::Display for DodRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for DodRef {
    type Err = ModelError;

    /// Parses `design` or `first-flight` (ASCII case-insensitive).
    fn from_str(s: &str) -> Result<Self, ModelError> {
        let t = s.trim();
        DodRef::ALL
            .into_iter()
            .find(|r| r.as_str().eq_ignore_ascii_case(t))
            .ok_or_else(|| ModelError::Invalid {
                field: "dod_ref".into(),
                message: format!("unknown reading \"{s}\": expected design or first-flight"),
            })
    }
}

/// Depth-of-discharge limit and stress reference of a fixed-leg mission, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DodPolicy {
    dod_max: f64,
    dod_ref: DodRef,
}

impl DodPolicy {
    /// The paper's UAM policy: at most 50 % DOD, stress referred to the design limit.
    pub const PAPER: DodPolicy = DodPolicy {
        dod_max: 0.5,
        dod_ref: DodRef::Design,
    };

    /// A policy allowing flights up to `dod_max` (a fraction in `(0, 1]`).
    ///
    /// # Errors
    /// `dod_max` not finite or outside `(0, 1]`.
    pub fn new(dod_max: f64, dod_ref: DodRef) -> Result<Self, ModelError> {
        Ok(Self {
            dod_max: left_open("dod_max", dod_max, "", 0.0, 1.0)?,
            dod_ref,
        })
    }

    /// Largest depth of discharge a flight may need, fraction.
    pub fn dod_max(&self) -> f64 {
        self.dod_max
    }

    /// The stress reference reading.
    pub fn dod_ref(&self) -> DodRef {
        self.dod_ref
    }
}

impl Default for DodPolicy {
    fn default() -> Self {
        Self::PAPER
    }
}

/// A fixed leg flown at constant speed, flight after flight, within a DOD limit (Paek, Kim &
/// Raj, Section 4, Fig. 6). See the [module docs](self) for the equations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedLeg {
    leg_m: f64,
    speed_ms: f64,
    duration_s: f64,
    charge_c: f64,
    c_rate: f64,
    policy: DodPolicy,
    /// `(I/I_1C) / DOD_ref`: the stress is this times `DOD_n`.
    stress_per_dod: f64,
}

impl FixedLeg {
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
        let leg = positive("leg", leg_m, "m")?;
        let v = positive("speed", speed_ms, "m/s")?;
        let current = aircraft.current_a(v, battery.voltage_v());
        Self::with_charge(battery, leg, v, current * leg / v, current, policy)
    }

    /// The fixed leg `leg_m` at `speed_ms` with an externally computed charge per flight
    /// `charge_c` (C) and effective current `current_a` (A) for the C-rate factor, e.g. from a
    /// voltage-aware discharge model.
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
        let leg_m = positive("leg", leg_m, "m")?;
        let speed_ms = positive("speed", speed_ms, "m/s")?;
        let charge_c = positive("charge", charge_c, "C")?;
        let c_rate = positive("current", current_a, "A")? / battery.one_c_current_a();
        let dod_ref = match policy.dod_ref {
            DodRef::Design => policy.dod_max,
            DodRef::FirstFlight => charge_c / battery.capacity_c(),
        };
        Ok(Self {
            leg_m,
            speed_ms,
            duration_s: leg_m / speed_ms,
            charge_c,
            c_rate,
            policy,
            stress_per_dod: c_rate / dod_ref,
        })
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
    /// Charge drawn by one flight, C.
    pub fn charge_c(&self) -> f64 {
        self.charge_c
    }
    /// C-rate `I/I_1C` of the flight.
    pub fn c_rate(&self) -> f64 {
        self.c_rate
    }
    /// The DOD limit and stress reference.
    pub fn policy(&self) -> DodPolicy {
        self.policy
    }
    /// Depth of discharge the leg needs on a pack of capacity `capacity_c` (C).
    pub fn dod_at(&self, capacity_c: f64) -> f64 {
        self.charge_c / capacity_c
    }
}

impl Mission for FixedLeg {
    #[inline]
    fn plan(&self, _flight: u64, capacity_c: f64) -> FlightPlan {
        let dod = self.charge_c / capacity_c;
        // A NaN DOD (a pack faded to nothing) stops as well.
        if dod > self.policy.dod_max || dod.is_nan() {
            return FlightPlan::Stop(StopReason::DodLimit);
        }
        FlightPlan::Fly(Flight {
            duration_s: self.duration_s,
            distance_m: self.leg_m,
            charge_c: self.charge_c,
            dod,
            stress: self.stress_per_dod * dod,
        })
    }
}

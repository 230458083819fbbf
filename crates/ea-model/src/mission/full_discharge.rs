//! The paper's full-discharge mission (Paek, Kim & Raj, Section 4): every cycle flies at constant
//! speed until the pack is empty. See the [parent module](super) for the equations.

use crate::aero::Aircraft;
use crate::battery::Battery;
use crate::error::{ModelError, positive};
use crate::lifetime::{Flight, FlightPlan, Mission, StopReason};

/// Full discharge at constant speed and constant current (Paek, Kim & Raj, Section 4).
#[derive(Debug, Clone, PartialEq)]
pub struct FullDischarge {
    speed_ms: f64,
    current_a: f64,
    inv_current: f64,
    c_rate: f64,
    /// Fraction of the present capacity a full discharge delivers (1 at nominal voltage; below
    /// 1 when a voltage-aware pack reaches its cutoff first; 0 when it cannot start).
    usable: f64,
    /// Why a fresh pack cannot start, when it cannot.
    problem: Option<Box<str>>,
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
            problem: None,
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
                problem: Some(
                    profile
                        .start_problem()
                        .unwrap_or("the pack cannot start")
                        .into(),
                ),
            };
        }
        let current = profile.mean_current_a(battery.capacity_c());
        Self {
            usable: profile.end_fraction(),
            ..Self::with_current(speed_ms, current, battery)
        }
    }

    /// Why a fresh pack cannot start this mission, when it cannot.
    pub fn start_problem(&self) -> Option<&str> {
        self.problem.as_deref()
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
            voltage: None,
        })
    }
}

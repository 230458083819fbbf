//! Missions flown by the lifetime engine.
//!
//! [`FullDischarge`] is the paper's Section 4 study: every cycle flies at constant speed `v` until
//! the pack is empty, drawing the constant current `I(v)` of Eq. 4. With capacity `Q(n)` the cycle
//! adds endurance `E = Q(n)/I` and range `R = v Q(n)/I`, and fades with the C-rate stress
//! `s = I/I_1C` (Eq. 14).

use crate::aero::Aircraft;
use crate::error::{ModelError, positive};
use crate::lifetime::{Flight, FlightPlan, Mission};
use crate::params::Battery;

/// Full discharge at constant speed and constant current (Paek, Kim & Raj, Section 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullDischarge {
    speed_ms: f64,
    current_a: f64,
    inv_current: f64,
    c_rate: f64,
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
        }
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
        let t = capacity_c * self.inv_current;
        FlightPlan::Fly(Flight {
            duration_s: t,
            distance_m: self.speed_ms * t,
            charge_c: capacity_c,
            dod: 1.0,
            stress: self.c_rate,
        })
    }
}

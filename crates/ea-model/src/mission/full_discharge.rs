//! The paper's full-discharge mission (Paek, Kim & Raj, Section 4): every cycle flies at constant
//! speed until the pack is empty. See the [parent module](super) for the equations.
//!
//! # The charge's energy window
//!
//! With a `[mission.charge]` every cycle starts where the charge leaves the pack
//! ([`crate::charge`], "Energy window") and flies down to empty (nominal voltage) or to the
//! cutoff (a `[pack]`): it delivers the window `u_w` of the present capacity instead of the full
//! charge's `u` —
//!
//! ```text
//! nominal voltage   u_w = to_soc                      (no cell curve: the CV ceiling sets no window)
//! [pack]            u_w = x_end − x_0                 x_0 = the charge's start fraction
//! DOD               = u_w                             (of the present capacity)
//! stress            s = (I_w / I_1C) · u_w / u        (Eq. 14 read by the fixed-leg rule, DOD_ref = u)
//! ```
//!
//! `I_w` is the mean current over the window (with a pack, `u_w Q0 / (T_end − t_0)`, `t_0` the
//! fresh march's time to `x_0`; at nominal voltage the constant current). **Reading:** the
//! paper's stress `I/I_1C` is that of a full discharge; a cycle through part of it is the
//! fixed-leg rule `C-rate · DOD/DOD_ref` with the full charge's discharge as `DOD_ref`, so a
//! cycle through half the capacity fades half as much — the fade law's `α` is per cycle at unit
//! stress, and a shallower cycle is less of one. A full charge (`to_soc = 1`, the ceiling at
//! `full_voltage_v`) gives `u_w = u`, the factor exactly 1 and today's mission bit for bit.

use crate::aero::Aircraft;
use crate::battery::Battery;
use crate::charge::{ChargeTime, PackCharge};
use crate::error::{ModelError, positive};
use crate::lifetime::{Flight, FlightPlan, Mission, StopReason};

/// Full discharge at constant speed and constant current (Paek, Kim & Raj, Section 4).
#[derive(Debug, Clone, PartialEq)]
pub struct FullDischarge {
    speed_ms: f64,
    current_a: f64,
    inv_current: f64,
    c_rate: f64,
    /// Fade stress of every cycle: `c_rate`, times `u_w / u` under a charge (module docs).
    stress: f64,
    /// Fraction of the present capacity a full discharge delivers (1 at nominal voltage; below
    /// 1 when a voltage-aware pack reaches its cutoff first or a charge leaves a window; 0
    /// when it cannot start).
    usable: f64,
    /// Why a fresh pack cannot start, when it cannot.
    problem: Option<Box<str>>,
    /// Whether the mission states a charge.
    charged: bool,
    /// The charge on a voltage-aware pack (its time), when stated.
    charge: Option<Box<PackCharge>>,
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
            stress: current_a / battery.one_c_current_a(),
            usable: 1.0,
            problem: None,
            charged: false,
            charge: None,
        }
    }

    /// The same nominal-voltage mission flown from a charge to `to_soc` (`None`: no charge):
    /// every cycle delivers `u_w = to_soc` of the present capacity at stress `c_rate · to_soc`
    /// (module docs). `Some(1.0)` changes nothing but [`Self::has_charge`].
    pub fn with_window(mut self, to_soc: Option<f64>) -> Self {
        if let Some(w) = to_soc {
            self.charged = true;
            if w != 1.0 {
                self.stress = self.c_rate * (w / self.usable);
                self.usable = w;
            }
        }
        self
    }

    /// Full discharge at `speed_ms` of a voltage-aware pack whose fresh constant-power discharge
    /// at this speed's power is `profile` ([`crate::pack`]): each cycle delivers the fraction
    /// `x_end` of the present capacity at the profile's mean current.
    pub fn from_profile(
        speed_ms: f64,
        profile: &crate::pack::PowerProfile,
        battery: &Battery,
    ) -> Self {
        Self::from_profile_charged(speed_ms, profile, battery, None)
    }

    /// [`Self::from_profile`] flown from the window a charge leaves (`None`: no charge): every
    /// cycle delivers `x_end − x_0` of the present capacity at the window's mean current
    /// (module docs). A charge to the full voltage (`x_0 = 0`) flies [`Self::from_profile`]'s
    /// cycles bit for bit.
    pub fn from_profile_charged(
        speed_ms: f64,
        profile: &crate::pack::PowerProfile,
        battery: &Battery,
        charge: Option<PackCharge>,
    ) -> Self {
        let cannot = |problem: String| Self {
            speed_ms,
            current_a: 0.0,
            inv_current: 0.0,
            c_rate: 0.0,
            stress: 0.0,
            usable: 0.0,
            problem: Some(problem.into()),
            charged: false,
            charge: None,
        };
        let charged = charge.is_some();
        let x0 = charge.as_ref().map_or(0.0, PackCharge::start_fraction);
        let charge = charge.map(Box::new);
        if !profile.can_start() {
            return Self {
                charged,
                charge,
                ..cannot(
                    profile
                        .start_problem()
                        .unwrap_or("the pack cannot start")
                        .to_string(),
                )
            };
        }
        let q0 = battery.capacity_c();
        let end = profile.end_fraction();
        if x0 == 0.0 {
            let current = profile.mean_current_a(q0);
            return Self {
                usable: end,
                charged,
                charge,
                ..Self::with_current(speed_ms, current, battery)
            };
        }
        let usable = end - x0;
        if usable.is_nan() || usable <= 0.0 {
            return Self {
                charged,
                charge,
                ..cannot(format!(
                    "the charge leaves a fresh pack {:.1} % discharged, at or beyond the {:.1} % \
                     at which it reaches its cutoff at this power: a full discharge flies nothing",
                    100.0 * x0,
                    100.0 * end
                ))
            };
        }
        let t0 = time_to_fraction(profile, x0);
        let current = usable * q0 / (profile.end_time_s() - t0);
        let base = Self::with_current(speed_ms, current, battery);
        Self {
            usable,
            stress: base.c_rate * (usable / end),
            charged,
            charge,
            ..base
        }
    }

    /// The fade stress of every cycle (`c_rate`, or under a charge `c_rate · u_w / u`).
    pub fn stress(&self) -> f64 {
        self.stress
    }

    /// Whether the mission states a charge (`[mission.charge]`).
    pub fn has_charge(&self) -> bool {
        self.charged
    }

    /// The same mission with every cycle's stress multiplied by `factor ≥ 0` (the charge term
    /// of a fade law carried by the mission: [`super::FixedLeg::with_stress_factor`]); a factor
    /// of 1 changes nothing.
    #[must_use]
    pub fn with_stress_factor(mut self, factor: f64) -> Self {
        if factor != 1.0 {
            self.stress *= factor;
        }
        self
    }

    /// The charge on a voltage-aware pack, when the mission states one and has a `[pack]`.
    pub fn charge(&self) -> Option<&PackCharge> {
        self.charge.as_deref()
    }

    /// The time of the charge that refills a cycle of charge `charge_c` (C) flown with the pack
    /// at `capacity_c` and relative resistance `r` ([`PackCharge::time`]); `None` without a
    /// `[pack]` or a charge resistance.
    pub fn charge_time(&self, charge_c: f64, capacity_c: f64, r: f64) -> Option<ChargeTime> {
        self.charge.as_ref()?.time(charge_c, capacity_c, r)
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
    /// C-rate `I/I_1C` of the mean current (the fade stress of every cycle without a charge's
    /// window: [`Self::stress`]).
    pub fn c_rate(&self) -> f64 {
        self.c_rate
    }
}

/// The time at which the fresh `profile` has drawn the fraction `x` (≤ its end fraction), s, by
/// bisection on its piecewise-linear fraction (to 10⁻¹³ of the discharge's duration).
pub(super) fn time_to_fraction(profile: &crate::pack::PowerProfile, x: f64) -> f64 {
    let (mut a, mut b) = (0.0, profile.end_time_s());
    for _ in 0..200 {
        if b - a <= 1e-13 * profile.end_time_s() {
            break;
        }
        let m = 0.5 * (a + b);
        if profile.fraction_at(m).is_some_and(|f| f < x) {
            a = m;
        } else {
            b = m;
        }
    }
    b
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
            stress: self.stress,
            voltage: None,
        })
    }
}

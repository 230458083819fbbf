//! The lifetime engine: fly flight after flight, fading the pack after each, until end of life.
//!
//! For cycle `n = 1, 2, …` with the pack at capacity `Q(n)` (`Q(1) = Q0`):
//!
//! 1. if `Q(n)/Q0 <` the end-of-life SOH, stop with [`StopReason::EndOfLife`];
//! 2. ask the [`Mission`] for the flight it flies with `Q(n)`: its duration, distance, charge
//!    drawn, depth of discharge and fade stress — or a physical stop (e.g. the leg no longer fits
//!    the DOD limit), which ends the life with that reason;
//! 3. accumulate endurance and range, then fade: `Q(n+1) = Q(n) − Q0 · s_n ΔQ(n)/Q0` (Eq. 15–18).
//!
//! A law that never reaches end of life stops at the cycle cap with [`StopReason::CycleCap`]:
//! a stop reason in an `Ok` result, not an error. The loop allocates nothing unless a history is
//! requested.

use crate::error::{ModelError, positive};
use crate::fade::{FadeCursor, FadeLaw};
use crate::params::Battery;

/// Default cap on the number of cycles of one lifetime.
pub const DEFAULT_MAX_CYCLES: u64 = 1_000_000;

/// Why a lifetime ended. A physical stop, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StopReason {
    /// The state of health fell below the end-of-life threshold.
    EndOfLife,
    /// The next flight would need a depth of discharge above the mission's limit.
    DodLimit,
    /// The cycle cap was reached before end of life.
    CycleCap,
    /// Not even the first flight is possible (e.g. the leg needs more than the DOD limit on a
    /// new pack).
    Infeasible,
}

impl StopReason {
    /// Stable machine name used in CSV/JSON: `eol`, `dod-limit`, `cycle-cap`, `infeasible`.
    pub fn as_str(&self) -> &'static str {
        match self {
            StopReason::EndOfLife => "eol",
            StopReason::DodLimit => "dod-limit",
            StopReason::CycleCap => "cycle-cap",
            StopReason::Infeasible => "infeasible",
        }
    }
}

/// One flight as planned by a mission for the present capacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flight {
    /// Flight time, s.
    pub duration_s: f64,
    /// Distance flown, m.
    pub distance_m: f64,
    /// Charge drawn from the pack, C.
    pub charge_c: f64,
    /// Depth of discharge `charge / Q(n)`.
    pub dod: f64,
    /// Fade stress of this flight (multiplies every α of the fade law).
    pub stress: f64,
}

/// What a mission does with the pack at a given capacity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlightPlan {
    /// Fly this flight.
    Fly(Flight),
    /// The pack cannot fly this mission any more.
    Stop(StopReason),
}

/// A mission: what one flight is for a pack of present capacity `capacity_c`.
///
/// `flight` counts from 1, so that a schedule may vary the mission flight by flight.
pub trait Mission {
    /// Plans flight number `flight` with the pack at `capacity_c` coulombs.
    fn plan(&self, flight: u64, capacity_c: f64) -> FlightPlan;
}

/// Options of a lifetime run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LifetimeOptions {
    /// Stop after this many cycles even if end of life is not reached.
    pub max_cycles: u64,
}

impl Default for LifetimeOptions {
    fn default() -> Self {
        Self {
            max_cycles: DEFAULT_MAX_CYCLES,
        }
    }
}

impl LifetimeOptions {
    /// Options with a validated cycle cap.
    ///
    /// # Errors
    /// `max_cycles == 0`.
    pub fn with_max_cycles(max_cycles: u64) -> Result<Self, ModelError> {
        positive("max_cycles", max_cycles as f64, "cycles")?;
        Ok(Self { max_cycles })
    }
}

/// One cycle of a lifetime history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleRecord {
    /// Cycle number, from 1.
    pub cycle: u64,
    /// Capacity at the start of the cycle, C.
    pub capacity_c: f64,
    /// State of health at the start of the cycle.
    pub soh: f64,
    /// The flight flown in this cycle.
    pub flight: Flight,
    /// Cumulative flight time including this cycle, s.
    pub cum_duration_s: f64,
    /// Cumulative distance including this cycle, m.
    pub cum_distance_m: f64,
}

/// Totals of a lifetime.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LifetimeSummary {
    /// Flights flown.
    pub cycles: u64,
    /// Total flight time, s.
    pub total_duration_s: f64,
    /// Total distance, m.
    pub total_distance_m: f64,
    /// Total charge drawn, C.
    pub total_charge_c: f64,
    /// Capacity when the life ended, C.
    pub final_capacity_c: f64,
    /// State of health when the life ended.
    pub final_soh: f64,
    /// Depth of discharge of the first flight (NaN-free: 0 when no flight was flown).
    pub first_dod: f64,
    /// Depth of discharge of the last flight flown (0 when none).
    pub last_dod: f64,
    /// Why the life ended.
    pub stop: StopReason,
}

/// Flies `mission` with a pack of `battery` fading by `law` until end of life.
///
/// When `history` is given, one [`CycleRecord`] per flight is appended to it.
pub fn simulate<L: FadeLaw, M: Mission>(
    battery: &Battery,
    law: &L,
    mission: &M,
    options: &LifetimeOptions,
    mut history: Option<&mut Vec<CycleRecord>>,
) -> LifetimeSummary {
    let q0 = battery.capacity_c();
    let eol = battery.eol_soh();
    let mut cursor = law.cursor();
    let mut q = q0;
    let mut total_t = 0.0;
    let mut total_x = 0.0;
    let mut total_q = 0.0;
    let mut first_dod = 0.0;
    let mut last_dod = 0.0;
    let mut n: u64 = 0;
    let stop = loop {
        if q < eol * q0 {
            break StopReason::EndOfLife;
        }
        if n >= options.max_cycles {
            break StopReason::CycleCap;
        }
        let flight = match mission.plan(n + 1, q) {
            FlightPlan::Fly(f) => f,
            FlightPlan::Stop(reason) => {
                break if n == 0 && reason == StopReason::DodLimit {
                    StopReason::Infeasible
                } else {
                    reason
                };
            }
        };
        n += 1;
        total_t += flight.duration_s;
        total_x += flight.distance_m;
        total_q += flight.charge_c;
        if n == 1 {
            first_dod = flight.dod;
        }
        last_dod = flight.dod;
        if let Some(h) = history.as_deref_mut() {
            h.push(CycleRecord {
                cycle: n,
                capacity_c: q,
                soh: q / q0,
                flight,
                cum_duration_s: total_t,
                cum_distance_m: total_x,
            });
        }
        q -= q0 * cursor.advance(flight.stress);
    };
    LifetimeSummary {
        cycles: n,
        total_duration_s: total_t,
        total_distance_m: total_x,
        total_charge_c: total_q,
        final_capacity_c: q,
        final_soh: q / q0,
        first_dod,
        last_dod,
        stop,
    }
}

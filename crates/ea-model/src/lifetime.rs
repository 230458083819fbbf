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
//! With a resistance-growth law ([`crate::resistance`], [`Life::with_resistance`]) the life also
//! carries the relative resistance `r(n)` (`r(1) = 1`): step 2 hands it to the mission
//! ([`Mission::plan_aged`]) and step 3 advances it with the same stress,
//! `r(n+1) = r(n) + s_n Δr(n)`. It lives here, beside the capacity, because it is pack state
//! that depends on the whole stress history (so a mission, which is an immutable plan shared by
//! every fade scenario and lane, cannot hold it), and because [`Life::step`] is the one place
//! where the order of a flight is written down.
//!
//! A law that never reaches end of life stops at the cycle cap with [`StopReason::CycleCap`]:
//! a stop reason in an `Ok` result, not an error. The loop allocates nothing unless a history is
//! requested.

use crate::battery::Battery;
use crate::error::{ModelError, positive};
use crate::fade::{FadeCursor, FadeLaw};
use crate::resistance::ResistanceLaw;

mod fly;
mod lanes;
pub mod packs;

/// The fade of step 4 of [`Life::step`] as both vector forms (`lanes`, `packs`) compute it: the
/// capacity `q` after a flight of depth `dod` whose unit decrement is `unit`, on a leg of
/// stress `k` per DOD, `q − Q0 · scaled(u, k·DOD)`. The same operations on the same operands
/// as `Life::step`'s `Q0 · cursor.advance(stress)` with `stress = k·DOD`.
#[inline(always)]
fn faded<C: FadeCursor>(q: f64, q0: f64, unit: f64, k: f64, dod: f64) -> f64 {
    q - q0 * C::scaled(unit, k * dod)
}
pub use fly::{Engine, fly};
pub use lanes::{LEG_LANES, simulate_nominal_legs};

/// Default cap on the number of cycles of one lifetime.
pub const DEFAULT_MAX_CYCLES: u64 = 1_000_000;

/// Why a lifetime ended. A physical stop, not an error.
///
/// Serialises as its machine name ([`StopReason::as_str`]: `"eol"`, `"voltage-cutoff"`, …),
/// the word every CSV and JSON row carries (the segment of a voltage cutoff is a column of its
/// own where a row has it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(into = "&'static str")]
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
    /// The flight's march reached the cutoff voltage (or could not deliver a segment's power)
    /// before its last segment ended; `segment` is the index of that segment in the mission
    /// (name it with [`crate::mission::AnyMission::segment_name`]).
    VoltageCutoff {
        /// Index of the segment, from 0.
        segment: u16,
    },
}

impl StopReason {
    /// Stable machine name used in CSV/JSON: `eol`, `dod-limit`, `cycle-cap`, `infeasible`,
    /// `voltage-cutoff`.
    pub fn as_str(&self) -> &'static str {
        match self {
            StopReason::EndOfLife => "eol",
            StopReason::DodLimit => "dod-limit",
            StopReason::CycleCap => "cycle-cap",
            StopReason::Infeasible => "infeasible",
            StopReason::VoltageCutoff { .. } => "voltage-cutoff",
        }
    }
}

impl From<StopReason> for &'static str {
    fn from(r: StopReason) -> Self {
        r.as_str()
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
    /// The lowest voltage of the flight and its segment, for missions that march a
    /// voltage-aware pack through segments (`None` for the others).
    pub voltage: Option<FlightVoltage>,
}

/// The lowest cell voltage of one flight and where it occurred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightVoltage {
    /// Lowest cell voltage of the march, V.
    pub min_voltage_v: f64,
    /// Index of the segment where it occurred, from 0.
    pub segment: u16,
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

    /// Plans flight number `flight` with the pack at `capacity_c` coulombs and its internal
    /// resistance at `resistance_factor` times the fresh one. Missions that do not model the
    /// resistance ignore it (the default).
    #[inline]
    fn plan_aged(&self, flight: u64, capacity_c: f64, resistance_factor: f64) -> FlightPlan {
        let _ = resistance_factor;
        self.plan(flight, capacity_c)
    }

    /// Whether the plan depends on the flight number (a schedule), not only on the capacity.
    /// A mission that does not can be flown in O(1) by a law that never fades.
    fn varies_by_flight(&self) -> bool {
        false
    }
}

/// Largest cycle cap accepted: 10⁸ flights, a few tenths of a second per life that runs to it.
pub const MAX_CYCLES_LIMIT: u64 = 100_000_000;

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
    /// `max_cycles` of 0 or above [`MAX_CYCLES_LIMIT`].
    pub fn with_max_cycles(max_cycles: u64) -> Result<Self, ModelError> {
        positive("max_cycles", max_cycles as f64, "cycles")?;
        if max_cycles > MAX_CYCLES_LIMIT {
            return Err(ModelError::Invalid {
                field: "max_cycles".into(),
                message: format!(
                    "{max_cycles} is above the limit of {MAX_CYCLES_LIMIT} cycles per life"
                ),
            });
        }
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
    /// Internal resistance at the start of the cycle relative to the fresh pack, `r(n)` (1
    /// without a resistance law).
    pub resistance_factor: f64,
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
    /// Duration of the last flight flown, s (0 when none).
    pub last_duration_s: f64,
    /// Distance of the last flight flown, m (0 when none).
    pub last_distance_m: f64,
    /// Fraction `θ ∈ [0, 1]` of the last flight that was flown above the end-of-life SOH, found
    /// by linear interpolation of the capacity over that cycle:
    /// `θ = (Q(n) − SOH_eol Q0) / (Q(n) − Q(n+1))`. `1` for every stop other than end of life.
    pub eol_fraction: f64,
    /// Why the life ended.
    pub stop: StopReason,
    /// Relative internal resistance `r` when the life ended (1 without a resistance law).
    pub final_resistance_factor: f64,
}

impl LifetimeSummary {
    /// Totals `(duration_s, distance_m)` counting only the fraction [`Self::eol_fraction`] of the
    /// last flight: a continuous function of the mission parameters (the integer cycle count
    /// makes the plain totals jump by one flight wherever a cycle is gained or lost). Optimisers
    /// use it to find the optimum of the smooth envelope; it differs from the plain totals by
    /// less than one flight.
    pub fn continuous_totals(&self) -> (f64, f64) {
        let cut = 1.0 - self.eol_fraction;
        (
            self.total_duration_s - cut * self.last_duration_s,
            self.total_distance_m - cut * self.last_distance_m,
        )
    }
}

/// What one [`Life::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// A flight was flown: this one ([`Life::record`] adds its capacity and SOH at the start
    /// and the cumulative totals). Returned by value so that a caller that keeps no history
    /// (lanes, fleets) stores nothing of it.
    Flew(Flight),
    /// The life ended, for this reason. Further steps return the same reason.
    Stopped(StopReason),
}

/// The state of one pack between flights: the single place where the order of a flight is
/// written down (end-of-life check, cycle cap, plan, accumulate, fade).
///
/// [`simulate`] drives one life to its end; [`simulate_lanes`] interleaves several lives for
/// throughput; a fleet simulation steps one life per aircraft between its own events (calendar
/// fade via [`Life::lose_fraction`], retirement, replacement). All of them call [`Life::step`],
/// so they fly the same physics by construction.
#[derive(Debug, Clone)]
pub struct Life<C> {
    q0: f64,
    eol_q: f64,
    eol: f64,
    q: f64,
    cursor: C,
    n: u64,
    total_t: f64,
    total_x: f64,
    total_q: f64,
    first_dod: f64,
    /// DOD, duration and distance of the last flight flown (what the summary needs).
    last: (f64, f64, f64),
    q_last: f64,
    stop: Option<StopReason>,
    resistance: Option<ResistanceLaw>,
    r: f64,
    r_last: f64,
}

impl<C: FadeCursor> Life<C> {
    /// The same life with its internal resistance growing by `law` (`None`: it does not grow).
    pub fn with_resistance(mut self, law: Option<ResistanceLaw>) -> Self {
        self.resistance = law;
        self
    }

    /// Present internal resistance relative to the fresh pack, `r(n)`.
    pub fn resistance_factor(&self) -> f64 {
        self.r
    }

    /// Flies the next flight of `mission`, or ends the life:
    ///
    /// 1. SOH below end of life → [`StopReason::EndOfLife`];
    /// 2. `max_cycles` flights flown → [`StopReason::CycleCap`];
    /// 3. the mission's plan for the present capacity; a physical stop ends the life (a DOD
    ///    limit on the very first flight is [`StopReason::Infeasible`]);
    /// 4. accumulate duration, distance and charge, then fade:
    ///    `Q(n+1) = Q(n) − Q0 · s_n ΔQ(n)/Q0`, and, with a resistance law,
    ///    `r(n+1) = r(n) + s_n Δr(n)`.
    ///
    /// Always inlined: the callers that do not keep the record (lanes, fleets) then carry none
    /// of its cost.
    #[inline(always)]
    pub fn step<M: Mission + ?Sized>(&mut self, mission: &M, max_cycles: u64) -> Step {
        if let Some(r) = self.stop {
            return Step::Stopped(r);
        }
        if self.resistance.is_some() {
            self.step_live::<M, true>(mission, max_cycles)
        } else {
            self.step_live::<M, false>(mission, max_cycles)
        }
    }

    /// [`Life::step`] for a life known not to have stopped (the lanes check that themselves).
    /// `GROWS` compiles the resistance-growth update in or out: the lanes decide once per
    /// batch, so a life without a resistance law pays nothing for it.
    #[inline(always)]
    fn step_live<M: Mission + ?Sized, const GROWS: bool>(
        &mut self,
        mission: &M,
        max_cycles: u64,
    ) -> Step {
        let reason = if self.q < self.eol_q {
            StopReason::EndOfLife
        } else if self.n >= max_cycles {
            StopReason::CycleCap
        } else {
            match mission.plan_aged(self.n + 1, self.q, self.r) {
                FlightPlan::Fly(flight) => {
                    self.n += 1;
                    self.total_t += flight.duration_s;
                    self.total_x += flight.distance_m;
                    self.total_q += flight.charge_c;
                    if self.n == 1 {
                        self.first_dod = flight.dod;
                    }
                    self.last = (flight.dod, flight.duration_s, flight.distance_m);
                    self.q_last = self.q;
                    self.q -= self.q0 * self.cursor.advance(flight.stress);
                    if GROWS && let Some(law) = &self.resistance {
                        self.r_last = self.r;
                        if flight.stress > 0.0 {
                            self.r += flight.stress * law.increment(self.n);
                        }
                    }
                    return Step::Flew(flight);
                }
                FlightPlan::Stop(StopReason::DodLimit) if self.n == 0 => StopReason::Infeasible,
                FlightPlan::Stop(reason) => reason,
            }
        };
        self.stop = Some(reason);
        Step::Stopped(reason)
    }

    /// Removes the fraction `x ≥ 0` of the beginning-of-life capacity without a flight
    /// (calendar fade between flights). Fade never reverses: a negative or NaN `x` removes
    /// nothing.
    #[inline]
    pub fn lose_fraction(&mut self, x: f64) {
        if x > 0.0 {
            self.q -= self.q0 * x;
        }
    }

    /// The record of `flight`, the last flight flown (from [`Step::Flew`]): its capacity, SOH
    /// and resistance factor at the start, and the cumulative totals including it.
    pub fn record(&self, flight: Flight) -> CycleRecord {
        CycleRecord {
            cycle: self.n,
            capacity_c: self.q_last,
            soh: self.q_last / self.q0,
            flight,
            resistance_factor: self.r_last,
            cum_duration_s: self.total_t,
            cum_distance_m: self.total_x,
        }
    }

    /// Present capacity, C.
    pub fn capacity_c(&self) -> f64 {
        self.q
    }
    /// Present state of health `Q/Q0`.
    pub fn soh(&self) -> f64 {
        self.q / self.q0
    }
    /// Flights flown.
    pub fn cycles(&self) -> u64 {
        self.n
    }
    /// Why the life ended, once it has.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop
    }
    /// Ends the life from outside (e.g. a fleet retires the pack) with `reason`.
    pub fn retire(&mut self, reason: StopReason) {
        self.stop.get_or_insert(reason);
    }
}

impl<C> Life<C> {
    /// A new pack of `battery` whose fade is advanced by `cursor` (from [`FadeLaw::cursor`]).
    pub fn new(battery: &Battery, cursor: C) -> Self {
        let q0 = battery.capacity_c();
        Self {
            q0,
            eol_q: battery.eol_soh() * q0,
            eol: battery.eol_soh(),
            q: q0,
            cursor,
            n: 0,
            total_t: 0.0,
            total_x: 0.0,
            total_q: 0.0,
            first_dod: 0.0,
            last: (0.0, 0.0, 0.0),
            q_last: q0,
            stop: None,
            resistance: None,
            r: 1.0,
            r_last: 1.0,
        }
    }

    /// Totals of the life so far, ended for `stop`.
    pub fn summary(&self, stop: StopReason) -> LifetimeSummary {
        let (n, q, q_last, eol) = (self.n, self.q, self.q_last, self.eol);
        let eol_fraction = if stop == StopReason::EndOfLife && n > 0 && q_last > q {
            ((q_last - eol * self.q0) / (q_last - q)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        self.summary_with(stop, eol_fraction)
    }

    /// [`Self::summary`] with the fraction of the last flight above end of life given (a closed
    /// form knows it from its exact sums): the one place a [`LifetimeSummary`] is assembled.
    pub(crate) fn summary_with(&self, stop: StopReason, eol_fraction: f64) -> LifetimeSummary {
        let q = self.q;
        LifetimeSummary {
            cycles: self.n,
            total_duration_s: self.total_t,
            total_distance_m: self.total_x,
            total_charge_c: self.total_q,
            final_capacity_c: q,
            final_soh: q / self.q0,
            first_dod: self.first_dod,
            last_dod: self.last.0,
            last_duration_s: self.last.1,
            last_distance_m: self.last.2,
            eol_fraction,
            stop,
            final_resistance_factor: self.r,
        }
    }
}

/// What a life computed without stepping it (a closed form, the vector lanes) hands to
/// [`Life::flown`]: the state [`Life::summary`] reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Flown {
    /// Flights flown.
    pub cycles: u64,
    /// Capacity after the last flight, C.
    pub capacity_c: f64,
    /// Capacity at the start of the last flight, C.
    pub last_capacity_c: f64,
    /// Total flight time, s.
    pub duration_s: f64,
    /// Total distance, m.
    pub distance_m: f64,
    /// Total charge drawn, C.
    pub charge_c: f64,
    /// Depth of discharge of the first flight (0 when none was flown).
    pub first_dod: f64,
    /// Depth of discharge, duration (s) and distance (m) of the last flight (0 when none).
    pub last: (f64, f64, f64),
}

impl Life<()> {
    /// The life of a pack of capacity `q0_c` and end-of-life SOH `eol` that has flown `f`
    /// (no resistance growth), to be summarised as [`Life::step`]'s lives are.
    pub(crate) fn flown(q0_c: f64, eol: f64, f: Flown) -> Self {
        Self {
            q0: q0_c,
            eol_q: eol * q0_c,
            eol,
            q: f.capacity_c,
            cursor: (),
            n: f.cycles,
            total_t: f.duration_s,
            total_x: f.distance_m,
            total_q: f.charge_c,
            first_dod: f.first_dod,
            last: f.last,
            q_last: f.last_capacity_c,
            stop: None,
            resistance: None,
            r: 1.0,
            r_last: 1.0,
        }
    }
}

/// Flies `mission` with a pack of `battery` fading by `law` until end of life.
///
/// When `history` is given, one [`CycleRecord`] per flight is appended to it.
pub fn simulate<L: FadeLaw, M: Mission + ?Sized>(
    battery: &Battery,
    law: &L,
    mission: &M,
    options: &LifetimeOptions,
    history: Option<&mut Vec<CycleRecord>>,
) -> LifetimeSummary {
    simulate_with(battery, law, None, mission, options, history)
}

/// [`simulate`] with the pack's internal resistance growing by `resistance` (see
/// [`crate::resistance`]; `None`: it does not grow).
pub fn simulate_with<L: FadeLaw, M: Mission + ?Sized>(
    battery: &Battery,
    law: &L,
    resistance: Option<ResistanceLaw>,
    mission: &M,
    options: &LifetimeOptions,
    history: Option<&mut Vec<CycleRecord>>,
) -> LifetimeSummary {
    if history.is_none()
        && resistance.is_none_or(|r| r.never_grows())
        && let Some(s) = stationary(battery, law, mission, options)
    {
        return s;
    }
    let life = Life::new(battery, law.cursor()).with_resistance(resistance);
    let (life, stop) = match (resistance.is_some(), history) {
        (true, h) => fly_one::<_, M, true>(life, mission, options.max_cycles, h),
        (false, Some(h)) => fly_one::<_, M, false>(life, mission, options.max_cycles, Some(h)),
        (false, None) => fly_one::<_, M, false>(life, mission, options.max_cycles, None),
    };
    life.summary(stop)
}

/// Flies one life to its end, recording every flight when `history` is given. The resistance
/// update (`GROWS`) and the history are decided once, outside the loop.
#[inline(always)]
fn fly_one<C: FadeCursor, M: Mission + ?Sized, const GROWS: bool>(
    mut life: Life<C>,
    mission: &M,
    max_cycles: u64,
    mut history: Option<&mut Vec<CycleRecord>>,
) -> (Life<C>, StopReason) {
    // `life` is a local here (taken by value), so its scalars can live in registers across
    // the loop; through a reference they would be stored and reloaded every flight.
    let stop = loop {
        match life.step_live::<M, GROWS>(mission, max_cycles) {
            Step::Flew(flight) => {
                if let Some(h) = history.as_deref_mut() {
                    h.push(life.record(flight));
                }
            }
            Step::Stopped(reason) => break reason,
        }
    };
    (life, stop)
}

/// The life of a law that never fades on a mission that does not vary by flight: every flight is
/// the first, so the life is `max_cycles` copies of it (or its stop), computed in O(1) instead
/// of flown (`--max-cycles 18446744073709551615` on `alpha = 0` returns at once). Totals are
/// `n × flight` (the loop's running sums differ from that by rounding only).
fn stationary<L: FadeLaw, M: Mission + ?Sized>(
    battery: &Battery,
    law: &L,
    mission: &M,
    options: &LifetimeOptions,
) -> Option<LifetimeSummary> {
    if !law.never_fades() || mission.varies_by_flight() {
        return None;
    }
    let mut life = Life::new(battery, law.cursor());
    match life.step(mission, options.max_cycles) {
        Step::Stopped(r) => Some(life.summary(r)),
        Step::Flew(f) => {
            let n = options.max_cycles;
            let nf = n as f64;
            let stop = if life.capacity_c() < battery.eol_soh() * battery.capacity_c() {
                StopReason::EndOfLife
            } else {
                StopReason::CycleCap
            };
            let copies = Flown {
                cycles: n,
                capacity_c: life.capacity_c(),
                last_capacity_c: life.capacity_c(),
                duration_s: nf * f.duration_s,
                distance_m: nf * f.distance_m,
                charge_c: nf * f.charge_c,
                first_dod: f.dod,
                last: (f.dod, f.duration_s, f.distance_m),
            };
            Some(Life::flown(battery.capacity_c(), battery.eol_soh(), copies).summary(stop))
        }
    }
}

/// Flies `N` lives of the same fade law side by side, one flight of each per round, and returns
/// for each exactly what [`simulate`] returns.
///
/// One life is a chain of dependent floating-point operations, so a single life runs at the
/// latency of that chain; independent lives interleaved in one loop overlap their chains and
/// run at the processor's throughput instead (≈ 2× on the default UAM optimisation). Every
/// lane calls [`Life::step`], so the lanes equal the engine by construction. Every lane is
/// full (pad a short batch by repeating a mission): a lane that has
/// stopped costs one byte compare per round.
pub fn simulate_lanes<const N: usize, L: FadeLaw, M: Mission>(
    battery: &Battery,
    law: &L,
    missions: [&M; N],
    options: &LifetimeOptions,
) -> [LifetimeSummary; N] {
    simulate_lanes_with(battery, law, None, missions, options)
}

/// [`simulate_lanes`] with the internal resistance growing by `resistance` in every lane.
pub fn simulate_lanes_with<const N: usize, L: FadeLaw, M: Mission>(
    battery: &Battery,
    law: &L,
    resistance: Option<ResistanceLaw>,
    missions: [&M; N],
    options: &LifetimeOptions,
) -> [LifetimeSummary; N] {
    if law.never_fades() && resistance.is_none_or(|r| r.never_grows()) {
        return missions.map(|m| simulate(battery, law, m, options, None));
    }
    let mut lives: [Life<L::Cursor>; N] =
        std::array::from_fn(|_| Life::new(battery, law.cursor()).with_resistance(resistance));
    if resistance.is_some() {
        fly_lanes::<N, _, M, true>(&mut lives, &missions, options.max_cycles);
    } else {
        fly_lanes::<N, _, M, false>(&mut lives, &missions, options.max_cycles);
    }
    lives.map(|life| {
        let stop = life.stop.unwrap_or(StopReason::CycleCap);
        life.summary(stop)
    })
}

/// Rounds of one flight per live lane until every lane has stopped.
#[inline(always)]
fn fly_lanes<const N: usize, C: FadeCursor, M: Mission, const GROWS: bool>(
    lives: &mut [Life<C>; N],
    missions: &[&M; N],
    max_cycles: u64,
) {
    let mut remaining = N;
    while remaining > 0 {
        for (life, mission) in lives.iter_mut().zip(missions) {
            if life.stop.is_none()
                && let Step::Stopped(_) = life.step_live::<M, GROWS>(*mission, max_cycles)
            {
                remaining -= 1;
            }
        }
    }
}

/// Lives [`simulate_many`] interleaves per call of [`simulate_lanes`].
pub const LANES: usize = 4;

/// [`simulate`] for every mission of `missions` with the same law, [`LANES`] lives at a time;
/// summaries in input order.
pub fn simulate_many<L: FadeLaw, M: Mission>(
    battery: &Battery,
    law: &L,
    missions: &[M],
    options: &LifetimeOptions,
) -> Vec<LifetimeSummary> {
    simulate_many_with(battery, law, None, missions, options)
}

/// [`simulate_many`] with the internal resistance growing by `resistance` in every life.
///
/// A last chunk of fewer than [`LANES`] missions is flown one life at a time: padding it with
/// copies would fly up to `LANES − 1` whole lives for nothing, which for a mission that marches
/// a pack every flight costs several times the lives asked for (the same summaries: the lanes
/// equal the engine by construction).
pub fn simulate_many_with<L: FadeLaw, M: Mission>(
    battery: &Battery,
    law: &L,
    resistance: Option<ResistanceLaw>,
    missions: &[M],
    options: &LifetimeOptions,
) -> Vec<LifetimeSummary> {
    let mut out = Vec::with_capacity(missions.len());
    for chunk in missions.chunks(LANES) {
        if chunk.len() < LANES {
            out.extend(
                chunk
                    .iter()
                    .map(|m| simulate_with(battery, law, resistance, m, options, None)),
            );
            continue;
        }
        let lanes: [&M; LANES] = std::array::from_fn(|i| &chunk[i]);
        out.extend(simulate_lanes_with(
            battery, law, resistance, lanes, options,
        ));
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::fade::{Linear, Sqrt, SqrtExp};
    use crate::mission::FullDischarge;
    use crate::params::ScenarioSpec;
    use crate::units::kmh_to_ms;
    use proptest::prelude::*;

    fn efan_mission(kmh: f64) -> (Battery, FullDischarge) {
        let s = ScenarioSpec::default().validate().unwrap();
        let m = FullDischarge::new(&s.aircraft, &s.battery, kmh_to_ms(kmh)).unwrap();
        (s.battery, m)
    }

    #[test]
    fn stop_reasons_serialise_as_their_machine_names() {
        for (r, word) in [
            (StopReason::EndOfLife, "eol"),
            (StopReason::DodLimit, "dod-limit"),
            (StopReason::CycleCap, "cycle-cap"),
            (StopReason::Infeasible, "infeasible"),
            (StopReason::VoltageCutoff { segment: 2 }, "voltage-cutoff"),
        ] {
            assert_eq!(serde_json::to_value(r).unwrap(), serde_json::json!(word));
            assert_eq!(r.as_str(), word);
        }
    }

    #[test]
    fn no_fade_stops_at_cycle_cap_with_exact_totals() {
        let (b, m) = efan_mission(100.0);
        let opts = LifetimeOptions::with_max_cycles(1000).unwrap();
        let r = simulate(&b, &Linear { alpha: 0.0 }, &m, &opts, None);
        assert_eq!(r.stop, StopReason::CycleCap);
        assert_eq!(r.cycles, 1000);
        let e = b.capacity_c() / m.current_a();
        assert!((r.total_duration_s / (1000.0 * e) - 1.0).abs() < 1e-12);
        assert!((r.total_distance_m / (1000.0 * e * m.speed_ms()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn history_is_consistent_with_summary() {
        let (b, m) = efan_mission(120.0);
        let law = SqrtExp {
            alpha: 2.0e-3,
            alpha_exp: 3.1e-5,
            beta: 1000.0,
        };
        let mut h = Vec::new();
        let r = simulate(&b, &law, &m, &LifetimeOptions::default(), Some(&mut h));
        assert_eq!(r.stop, StopReason::EndOfLife);
        assert_eq!(h.len() as u64, r.cycles);
        // Capacity never rises and every flown cycle starts at or above end of life.
        for w in h.windows(2) {
            assert!(w[1].capacity_c <= w[0].capacity_c);
        }
        assert!(h.iter().all(|c| c.soh >= b.eol_soh()));
        assert!(r.final_soh < b.eol_soh());
        // Charge drawn equals capacity used: a full discharge draws the whole present capacity.
        let drawn: f64 = h.iter().map(|c| c.flight.charge_c).sum();
        let used: f64 = h.iter().map(|c| c.capacity_c).sum();
        assert!((drawn / used - 1.0).abs() < 1e-12);
        assert!((r.total_charge_c / drawn - 1.0).abs() < 1e-12);
        let last = h.last().unwrap();
        assert_eq!(last.cum_duration_s, r.total_duration_s);
        // The continuous totals differ from the plain ones by less than one flight.
        let (ct, _) = r.continuous_totals();
        assert!(ct <= r.total_duration_s && ct >= r.total_duration_s - last.flight.duration_s);
    }

    #[test]
    fn more_current_never_gives_more_cycles() {
        let law = Sqrt { alpha: 2.41e-3 };
        let mut last = u64::MAX;
        for kmh in [100.0, 110.0, 130.0, 150.0, 180.0] {
            let (b, m) = efan_mission(kmh);
            let r = simulate(&b, &law, &m, &LifetimeOptions::default(), None);
            assert!(r.cycles <= last, "{kmh} km/h: {} > {last}", r.cycles);
            last = r.cycles;
        }
    }

    /// A small UAV-like pack of Traub's cell: 3 s 40 p at 360 steps per hour, flown by the
    /// E-Fan polar scaled down to 2 kg and 0.5 m², so that its legs are feasible and its march
    /// is short.
    pub(crate) fn uav_pack() -> ScenarioSpec {
        let mut spec = ScenarioSpec::default();
        spec.aircraft.mass_kg = 2.0;
        spec.aircraft.wing_area_m2 = 0.5;
        spec.pack = Some(crate::pack::PackSpec {
            steps_per_hour: 360,
            ..crate::pack::PackSpec::with_cell(3, 40, crate::discharge::presets::electrify_1300())
        });
        spec
    }

    #[test]
    fn lanes_equal_the_engine_for_nominal_and_pack_missions() {
        use crate::mission::{AnyMission, MissionSpec};
        let nominal = ScenarioSpec::default().validate().unwrap();
        let pack = uav_pack().validate().unwrap();
        let mut kinds = std::collections::HashSet::new();
        for (s, leg_km) in [(&nominal, 50.0), (&pack, 2.0)] {
            for mission in [
                MissionSpec::full_discharge(),
                MissionSpec::fixed_leg(leg_km),
            ] {
                let missions: Vec<AnyMission> = (0..11)
                    .map(|k| {
                        mission
                            .build(s, kmh_to_ms(40.0 + 15.0 * f64::from(k)))
                            .unwrap()
                    })
                    .collect();
                for f in &s.fades {
                    let opts = LifetimeOptions::with_max_cycles(20_000).unwrap();
                    let lanes = crate::with_law!(&f.fade, |law| simulate_many(
                        &s.battery, law, &missions, &opts
                    ));
                    assert_eq!(lanes.len(), missions.len());
                    for (m, got) in missions.iter().zip(&lanes) {
                        let want = crate::with_law!(&f.fade, |law| simulate(
                            &s.battery, law, m, &opts, None
                        ));
                        assert_eq!(*got, want);
                        assert_eq!(
                            got.total_distance_m.to_bits(),
                            want.total_distance_m.to_bits()
                        );
                        kinds.insert((std::mem::discriminant(m), got.stop));
                    }
                }
            }
        }
        // Nominal and pack, full discharge and fixed leg, several ways to end.
        assert!(kinds.len() >= 6, "{kinds:?}");
    }

    proptest! {
        #[test]
        fn more_stress_never_gives_more_cycles(
            speed in 60.0f64..180.0, extra in 1.0f64..3.0, alpha in 1e-5f64..1e-4
        ) {
            let s = ScenarioSpec::default().validate().unwrap();
            let i = s.aircraft.current_a(kmh_to_ms(speed), s.battery.voltage_v());
            let law = Linear { alpha };
            let opts = LifetimeOptions::default();
            let lo = FullDischarge::with_current(kmh_to_ms(speed), i, &s.battery);
            let hi = FullDischarge::with_current(kmh_to_ms(speed), i * extra, &s.battery);
            let a = simulate(&s.battery, &law, &lo, &opts, None);
            let b = simulate(&s.battery, &law, &hi, &opts, None);
            prop_assert!(b.cycles <= a.cycles);
            prop_assert!(b.total_duration_s <= a.total_duration_s);
        }
    }
}

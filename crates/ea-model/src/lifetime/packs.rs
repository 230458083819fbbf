//! Vector lanes of packs that fly a daily schedule of nominal-voltage fixed legs, each pack with
//! its own cycle count, fade factor and calendar age: the packs of one fleet group.
//!
//! Every tail of a group flies the same slots on each flying day; slot `s` is leg `j(s)`, which
//! draws the charge `q_j` (stress per DOD `k_j = (I/I_1C)/DOD_ref`, DOD limit `DOD_max,j`). A
//! pack whose law has every α multiplied by `f` (the pack-to-pack factor), after `n` flights, is
//! checked and flown exactly as [`Life::step`](super::Life::step) checks and flies it:
//!
//! ```text
//! Q < SOH_eol Q0                          → EndOfLife
//! DOD = q_j/Q;  DOD > DOD_max,j or NaN    → DodLimit   (Infeasible before its first flight)
//! otherwise     Q ← Q − Q0 · scaled(f·u_{n+1}, k_j DOD),   n ← n + 1
//! ```
//!
//! and at the end of each day `d` it has been installed, calendar fade removes
//! `c (√d − √(d−1))` of `Q0` ([`Life::lose_fraction`](super::Life::lose_fraction), `c` per
//! √day). These are the operations of `Life::step` with a [`Factored`] cursor and of
//! `Life::lose_fraction`, in the same order on the same operands, so every pack's capacity and
//! cycle count are bit-identical to a [`Life`](super::Life) flown through the same days (a
//! property test holds them to that).
//!
//! The unit decrement `u_n` depends on the cycle number only, so one [`UnitTable`] of the nominal
//! law serves every pack: a lane reads its own entry (a scalar load per lane in AVX2 code by
//! default, chosen by measurement over an AVX2 gather per four lanes: [`LaneKernel`]) instead
//! of running a cursor of its own, whose refill costs a square root
//! and a division per flight. What is left per flight and pack is the division `q_j/Q`, four
//! multiplications and a subtraction; the checks run once per slot for all lanes, against the
//! guard `max(SOH_eol Q0, q_j/DOD_max,j)` with a margin, and only a slot in which some lane is
//! near its stop checks lane by lane.
//!
//! # Fewer steps: jumps over clear stretches ([`DaySchedule::with_jumps`])
//!
//! Between stops a pack's flights differ only in their unit decrement. Every law of this crate
//! scales its unit by the stress, `scaled(u, s) = u·s`, and the stress of a fixed leg is
//! `k_j q_j / Q`, so a flight does `Q ← Q − a_j u_n / Q` with `a_j = Q0 f k_j q_j`: not
//! additive in `Q`, but in `Q²`, up to a second-order term,
//!
//! ```text
//! Q_{n+1}² = Q_n² − 2 a_j u_n + (a_j u_n / Q_n)²
//! ```
//!
//! so `F` flights from flight `n` take `Q²` down by `2 Q0 f Σ w u` with `w = k q` the flight's
//! weight. A jump starts at a day's first slot, so with `S` slots a day and `F = D_flying S`
//! flights, slot `s` flies cycles `n + kS + s` and
//!
//! ```text
//! Σ w u = Σ_s w_s Σ_k u_{n+kS+s} = Σ_s w_s (P_S[n+s+F] − P_S[n+s]),   P_S[i+S] = P_S[i] + u_i
//! ```
//!
//! exactly, in O(1) per lane from the table's weighted strided prefix sums
//! `G[i] = Σ_s w_s P_S[i+s]`, as `G[n+F] − G[n]` ([`UnitTable::reserve_for`] registers the
//! slots' weights of a schedule of mixed legs; one leg's weight on every slot needs only the
//! plain prefix sums, `w̄ Σ u`). The second-order term of `Q²` is taken as
//! `(Q0 f)² Σ w² u² / (Q_a Q_b)` (between its values at the jump's two ends; `Σ w² u²` exactly
//! from the strided sums of `u²`), off by a relative `O(X/Q)` of a term that is itself
//! `O(X/Q)` of the fade `X` of the jump. No step control is needed for the slots' order (a
//! fresh pack, whose `u` falls fast, jumps from its first days as an old one does). The pack
//! factor (`Factored`) is a constant factor on `u`, so it stays additive. Calendar fade, a
//! loss `c·sq[t]` of `Q0` at the end of each day, is additive in `Q`, not `Q²`: a jump takes the
//! part of it that the exact interleaving puts before the flights, `Σ_i y_i (F − F_i)/F`
//! (`F_i` the flights through day `i`; O(1) from prefix sums of `sq` and of `t·sq`, and the
//! week's pattern of days off), before the flights and the rest after. This is right to
//! first order in the commutator of the two fades (moving a calendar loss `y` before a flight
//! of loss `x` lowers `Q` by `x y / Q`); the step control holds the neglected terms, of
//! order `y (X/Q)²` with `X` the jump's flight fade, below [`JUMP_TOL`]` · Q0` per jump.
//!
//! No stop is skipped, by a bound and not by the estimate: moving any calendar loss earlier
//! only lowers `Q` (above), so the capacity after the jump is at least
//! `√((Q − Y)² − 2 Q0 f Σ w u)` (all calendar fade first, no second-order term, which only
//! adds to `Q²`; with one weight `max(w) Σ u`, as `w̄` and `max(w)` may differ in rounding;
//! the prefix sums' rounding, ≈ 10⁻¹⁶ of `Σ u`, is far inside the guard's margin). A jump is
//! taken only if that bound stays at or above the day's guard (at which no flight of any slot
//! stops, as in the vector loop); `Q` falls monotonically, so no
//! flight inside meets a stop. Jumps end at whole weeks where the week has days off, at the
//! next install (`fly_days_from`'s starts) and at `d1`, and are never shorter than
//! [`MIN_JUMP_DAYS`] nor longer than [`MAX_JUMP_DAYS`]. Their length is chosen, not searched
//! for: each lane keeps its clear horizon, the days through which its bound stays at or above
//! the guard (found once from its state, by one evaluation of the bound or, near its stop, by
//! bisection; a horizon stays valid while the lane flies into it, since bounding a stretch in
//! two parts bounds higher than in one), and the step control predicts the next length from
//! the last try's largest `Y (X/Q)²`, which grows as `D³` over a short jump (`D (0.8/r)^{1/3}`
//! for a measure `r` of [`JUMP_TOL`]'s fraction); a try that fails the step control shortens to
//! its prediction, any other failure halves. The prediction only chooses `D`: every try still
//! checks every lane's bound and step error as above, so the step rule and the error bound
//! are those of the halving search it replaced (on the air-taxi bench fleet the halving
//! search spent most of its time in failed tries). After a failed try the chunk flies 1, 2,
//! 4, … (at most [`JUMP_BACKOFF_DAYS`]) days flight by flight before it tries again, since a
//! stretch that failed (a lane near its stop, a fresh pack's first days) mostly fails again
//! the next day. The days in which a
//! lane may stop are flown flight by flight, so its stop is found by the exact rule from a
//! capacity off by the jumps' error.
//!
//! The error, tested (`jumps_keep_every_life_within_one_flight`, and a property test over
//! random laws, legs, DOD limits, schedules, calendar fade and passes against the exact lanes):
//! every lane meets the same stops for the same reasons, every pack's life within ±1 flight
//! (a stop may move across the horizon's last day; on a day of mixed weights a pack installed
//! at once after a stop that moved by a flight starts at another slot, and its life depends on
//! that slot in the exact engine too, by up to ±10 flights on the air-taxi case of 8 mixed
//! slots a day, so that pack is not compared), and the fleet's golden tests hold the same
//! of every pack of the small golden fleets, the random ones and the air-taxi example
//! (`ea-fleet/tests/golden.rs`, `assert_jumps_agree`); at the horizon the capacities differ by
//! less than 0.05 of a pack's mean fade per flight on the fixed cases (≈ 0.002 without calendar
//! fade, ≈ 0.01 with `c = 10⁻³` per √day, ≈ 0.0013 on the air-taxi case, whose packs now jump
//! two thirds of their flights with calendar fade and four fifths without) and less than 0.5 on the random
//! ones. Prefix sums
//! differ from running sums in the last bits, so a jumping schedule is not bit-identical to
//! [`Life::step`](super::Life::step); without jumps (the default) every lane is.
//!
//! Four packs whose fade runs 0 %, 5 %, 10 % and 15 % faster than the nominal √n law, on four
//! 50 km legs a day with calendar fade, each flown to its end of life:
//!
//! ```
//! use ea_model::fade::{FadeLaw, Sqrt};
//! use ea_model::lifetime::packs::{fly_days, DaySchedule, PackChunk, UnitTable};
//! use ea_model::mission::{DodPolicy, NominalLeg};
//! use ea_model::params::ScenarioSpec;
//!
//! let s = ScenarioSpec::default().validate()?;
//! let leg = NominalLeg::new(&s.aircraft, &s.battery, 50e3, 120.0 / 3.6, DodPolicy::PAPER)?;
//! let days = 3650;
//! let sched = DaySchedule::new(&s.battery, &[leg], &[0, 0, 0, 0], 7, 1e-3, days);
//! let mut units = UnitTable::new(Sqrt { alpha: 2.41e-3 }.cursor());
//! units.reserve(sched.flights_in(1, days));
//! let mut packs = PackChunk::new(&s.battery, 1);
//! for lane in 0..4 {
//!     packs.install(lane, 1.0 + 0.05 * lane as f64);
//! }
//! let mut ends = Vec::new();
//! fly_days(&mut packs, &sched, &units, 1, days, &mut |p, lane, day, _slot, reason| {
//!     ends.push((lane, day, p.cycles(lane), reason));
//!     p.retire(lane);
//! });
//! // The faster a pack fades, the sooner it ends.
//! ends.sort_by_key(|e| e.0);
//! assert_eq!(ends.len(), 4);
//! assert!(ends.windows(2).all(|w| w[1].2 < w[0].2));
//! # Ok::<(), ea_model::ModelError>(())
//! ```
//!
//! [`Factored`]: crate::fade::Factored

use super::StopReason;
use crate::battery::Battery;
use crate::fade::FadeCursor;
use crate::mission::fixed_leg::NominalLeg;

/// Packs advanced together by one pass of the vector loop: enough independent divisions to keep
/// the divider busy through the latency of a flight (a division, four multiplications and a
/// subtraction, ≈ 30 cycles).
pub const PACK_LANES: usize = 16;

const W: usize = PACK_LANES;

/// Relative margin on the stop guard: far above the rounding of `q/Q` (≈ 10⁻¹⁶), far below
/// any physical difference.
const SAFE: f64 = 1.0 + 1e-9;

/// The unit decrements `u_1, u_2, …` of one fade law, handed out by its cursor once and shared
/// by every pack of the law (read-only while lanes fly).
#[derive(Debug, Clone)]
pub struct UnitTable<C> {
    cursor: C,
    /// `units[n]` is the unit decrement of flight `n + 1`.
    units: Vec<f64>,
    /// `sums[k] = Σ_{n<k} units[n]`.
    sums: Vec<f64>,
    /// `sums2[k] = Σ_{n<k} units[n]²` (the second-order term of a jump).
    sums2: Vec<f64>,
    /// Strided prefix sums of `u` and `u²`, one per stride `S` registered by
    /// [`UnitTable::reserve_for`] (the slots of a day of mixed legs), kept as long as `units`.
    strided: Vec<Strided>,
}

/// `p[i] = [Σ_{j<i, j ≡ i (mod S)} units[j], the same of units[j]²]` (so `p[i + S][0] =
/// p[i][0] + units[i]`), for `i < units.len() + S`: the flights of slot `s` of the `D` days
/// from cycle `n` (at a day's first slot) sum to `p[n + s + D S] − p[n + s]`. Both sums of an
/// index side by side: one load reads them.
///
/// With the slots' weights `w_s`, `g[i] = [Σ_s w_s p[i + s][0], Σ_s w_s² p[i + s][1]]`, so the
/// weighted sums of a jump, `Σ_s w_s (p[n + s + F] − p[n + s])`, are `g[n + F] − g[n]`: one
/// load per end instead of `S` (the same sum, rounded as a difference of prefix sums).
#[derive(Debug, Clone)]
struct Strided {
    /// The slots' weights, one per slot of a day: the stride `S` is their count.
    w: Vec<f64>,
    p: Vec<[f64; 2]>,
    g: Vec<[f64; 2]>,
}

impl Strided {
    /// Extends `p` and `g` over `units`.
    fn extend(&mut self, units: &[f64]) {
        let s = self.w.len();
        while self.p.len() < units.len() + s {
            let i = self.p.len();
            let ab = if i < s {
                [0.0, 0.0]
            } else {
                let u = units[i - s];
                let [a, b] = self.p[i - s];
                [a + u, b + u * u]
            };
            self.p.push(ab);
        }
        while self.g.len() + s <= self.p.len() {
            let i = self.g.len();
            let (mut a, mut b) = (0.0, 0.0);
            for (k, &w) in self.w.iter().enumerate() {
                a += w * self.p[i + k][0];
                b += w * w * self.p[i + k][1];
            }
            self.g.push([a, b]);
        }
    }
}

impl<C: FadeCursor> UnitTable<C> {
    /// An empty table over `cursor` (a fresh cursor of the nominal law).
    pub fn new(cursor: C) -> Self {
        Self {
            cursor,
            units: Vec::new(),
            sums: vec![0.0],
            sums2: vec![0.0],
            strided: Vec::new(),
        }
    }

    /// [`UnitTable::reserve`], and when `sched` jumps a day of mixed legs, the strided sums its
    /// jumps read (by its slots per day; without them its jumps are refused and every flight is
    /// flown).
    pub fn reserve_for(&mut self, sched: &DaySchedule, flights: usize) {
        if sched.jumps && sched.mixed && !self.strided.iter().any(|t| t.w == sched.w) {
            let mut t = Strided {
                w: sched.w.clone(),
                p: Vec::new(),
                g: Vec::new(),
            };
            t.extend(&self.units);
            self.strided.push(t);
        }
        self.reserve(flights);
    }

    /// The strided sums of the slots' weights `w`, if registered.
    fn strided(&self, w: &[f64]) -> Option<&Strided> {
        self.strided.iter().find(|t| t.w == w)
    }

    /// Makes the units of flights `1 ..= flights + 1` available (one more than asked, so that a
    /// pack that has flown `flights` can read the unit of its next flight).
    pub fn reserve(&mut self, flights: usize) {
        let want = flights.saturating_add(1);
        if want > self.units.len() {
            self.units.reserve(want - self.units.len());
            while self.units.len() < want {
                let u = self.cursor.unit();
                self.units.push(u);
                self.sums.push(self.sums[self.sums.len() - 1] + u);
                self.sums2.push(self.sums2[self.sums2.len() - 1] + u * u);
            }
            for t in &mut self.strided {
                t.extend(&self.units);
            }
        }
    }

    /// Flights whose units are available.
    pub fn len(&self) -> usize {
        self.units.len()
    }

    /// Whether no unit is available yet.
    pub fn is_empty(&self) -> bool {
        self.units.is_empty()
    }
}

/// The longest jump, days.
pub const MAX_JUMP_DAYS: u32 = 256;

/// The shortest jump, days: a try evaluates every lane's bound and estimate (three square
/// roots and three divisions per lane), about what flying a day costs, so a 1-day jump gains
/// nothing; with the length predicted (a try seldom fails) 2 days beat 4 on the air-taxi bench
/// fleet, whose fresh packs' step error allows only short jumps in their first weeks.
pub const MIN_JUMP_DAYS: u32 = 2;

/// The longest wait, days, before a jump is tried again after tries failed: the wait doubles
/// from 1 day with every failed try and is 0 after a jump. Waiting only flies days flight by
/// flight (exactly), so it changes which days are jumped, never the step control.
pub const JUMP_BACKOFF_DAYS: u32 = 16;

/// Step control of a jump, the only one: the terms its calendar split leaves out, of order
/// `Y (X/Q)²` (`Y` its calendar fade, `X` its flights' fade), stay below this fraction of `Q0`
/// (see the module docs' "Fewer steps"; the slots' order of a day of mixed legs is summed
/// exactly and needs none).
pub const JUMP_TOL: f64 = 1e-8;

/// One leg as the lanes fly it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneLeg {
    charge_c: f64,
    stress_per_dod: f64,
    dod_max: f64,
    /// `max(SOH_eol Q0, q/DOD_max) · SAFE`: a pack at or above it flies this leg without a stop.
    guard_c: f64,
}

impl LaneLeg {
    /// The leg `leg` flown by packs of `battery`.
    pub fn new(leg: &NominalLeg, battery: &Battery) -> Self {
        let dod_max = leg.policy().dod_max();
        let eol_q = battery.eol_soh() * battery.capacity_c();
        Self {
            charge_c: leg.charge_c(),
            stress_per_dod: leg.stress_per_dod(),
            dod_max,
            guard_c: eol_q.max(leg.charge_c() / dod_max) * SAFE,
        }
    }
}

/// The days a group's packs fly: the legs, the slot order of a flying day, the days of the week
/// and the calendar fade.
#[derive(Debug, Clone)]
pub struct DaySchedule {
    legs: Vec<LaneLeg>,
    slots: Vec<usize>,
    days_per_week: u32,
    calendar: f64,
    /// `√d − √(d−1)` at index `d`; 0 at index 0 (a lane without a pack).
    sq: Vec<f64>,
    /// `Σ_{t≤k} sq[t]` and `Σ_{t≤k} t·sq[t]` at index `k` (the calendar fade of a jump and
    /// where in it the fade falls).
    sq_sum: Vec<f64>,
    sq_moment: Vec<f64>,
    q0: f64,
    eol_q: f64,
    /// `max_j guard_j` over the legs of a day: a pack at or above it flies any slot.
    day_guard_c: f64,
    /// `max_j k_j q_j / day_guard`: the highest stress of a flight while the pack stays at or
    /// above the day's guard.
    day_stress: f64,
    /// Slots of each leg in a flying day.
    per_day: Vec<u32>,
    /// Whether clear stretches of days are jumped ([`DaySchedule::with_jumps`]).
    jumps: bool,
    /// How the lanes read their units ([`DaySchedule::with_kernel`]).
    kernel: LaneKernel,
    /// The weight `w_s = k q` of the flight of slot `s` (its Q² decrement per unit of
    /// `2 Q0 f u`), and its mean, largest and mean square over the slots of a day.
    w: Vec<f64>,
    w_mean: f64,
    w_max: f64,
    w2_mean: f64,
    /// Whether the slots' weights differ (a jump then sums slot by slot, from the table's
    /// strided sums; else from its plain sums with the one weight).
    mixed: bool,
}

impl DaySchedule {
    /// Packs of `battery` flying `legs[slots[s]]` in slot `s` of every day `d` with
    /// `(d − 1) mod 7 < days_per_week`, losing `calendar · (√d − √(d−1))` of `Q0` at the end of
    /// the `d`-th day installed, for at most `days` days.
    ///
    /// # Panics
    /// A slot that names no leg (the fleet builds slots from its legs).
    pub fn new(
        battery: &Battery,
        legs: &[NominalLeg],
        slots: &[usize],
        days_per_week: u32,
        calendar: f64,
        days: u32,
    ) -> Self {
        assert!(
            slots.iter().all(|&j| j < legs.len()),
            "every slot flies one of the legs"
        );
        let sq = calendar_steps(days);
        let lane_legs: Vec<LaneLeg> = legs.iter().map(|l| LaneLeg::new(l, battery)).collect();
        let day_guard_c = slots
            .iter()
            .map(|&j| lane_legs[j].guard_c)
            .fold(0.0, f64::max);
        let day_stress = slots
            .iter()
            .map(|&j| lane_legs[j].stress_per_dod * lane_legs[j].charge_c / day_guard_c * SAFE)
            .fold(0.0, f64::max);
        let per_day = (0..legs.len())
            .map(|j| slots.iter().filter(|&&s| s == j).count() as u32)
            .collect();
        let w: Vec<f64> = slots
            .iter()
            .map(|&j| lane_legs[j].stress_per_dod * lane_legs[j].charge_c)
            .collect();
        let per = 1.0 / w.len().max(1) as f64;
        let w_mean = w.iter().sum::<f64>() * per;
        let mixed = w.iter().any(|&x| x != w[0]);
        let (mut sq_sum, mut sq_moment) = (vec![0.0; sq.len()], vec![0.0; sq.len()]);
        for t in 1..sq.len() {
            sq_sum[t] = sq_sum[t - 1] + sq[t];
            sq_moment[t] = sq_moment[t - 1] + t as f64 * sq[t];
        }
        Self {
            legs: lane_legs,
            slots: slots.to_vec(),
            days_per_week,
            calendar,
            sq,
            sq_sum,
            sq_moment,
            q0: battery.capacity_c(),
            eol_q: battery.eol_soh() * battery.capacity_c(),
            day_guard_c,
            day_stress,
            per_day,
            jumps: false,
            kernel: LaneKernel::Auto,
            w_mean,
            w_max: w.iter().copied().fold(0.0, f64::max),
            w2_mean: w.iter().map(|w| w * w).sum::<f64>() * per,
            w,
            mixed,
        }
    }

    /// This schedule with clear stretches of days jumped (`true`, see the module docs' "Fewer
    /// steps") or every flight flown (`false`, the default: bit-identical to [`Life::step`]).
    ///
    /// [`Life::step`]: super::Life::step
    #[must_use]
    pub fn with_jumps(mut self, jumps: bool) -> Self {
        self.jumps = jumps;
        self
    }

    /// Whether clear stretches of days are jumped.
    pub fn jumps(&self) -> bool {
        self.jumps
    }

    /// This schedule with the lanes' unit reads done by `kernel` (the answer is the same bit
    /// for bit; only the speed differs: see [`LaneKernel`]).
    #[must_use]
    pub fn with_kernel(mut self, kernel: LaneKernel) -> Self {
        self.kernel = kernel;
        self
    }

    /// How the lanes read their units.
    pub fn kernel(&self) -> LaneKernel {
        self.kernel
    }

    /// Whether day `d` (from 1) is a flying day.
    #[inline]
    pub fn flies(&self, d: u32) -> bool {
        flies(self.days_per_week, d)
    }

    /// Flights per flying day.
    pub fn slots(&self) -> usize {
        self.slots.len()
    }

    /// Legs of the schedule.
    pub fn legs(&self) -> usize {
        self.legs.len()
    }

    /// Flights a pack can fly in days `d0 ..= d1`, at most.
    pub fn flights_in(&self, d0: u32, d1: u32) -> usize {
        // Flying days in 1 ..= d: whole weeks, then the flying days of the last partial week.
        let flying = |d: u32| (d / 7) * self.days_per_week + (d % 7).min(self.days_per_week);
        let days = if d1 < d0 {
            0
        } else {
            flying(d1) - flying(d0 - 1)
        };
        days as usize * self.slots.len()
    }
}

/// The calendar fade of the `d`-th day installed per unit of `c`, `√d − √(d−1)`, at index `d`
/// for `d = 1 ..= days` (0 at index 0: no day, no loss). Calendar fade `c √t` of `Q0` after `t`
/// days is removed in these steps, one at the end of each day.
pub fn calendar_steps(days: u32) -> Vec<f64> {
    (0..=days)
        .map(|d| {
            if d == 0 {
                0.0
            } else {
                f64::from(d).sqrt() - f64::from(d - 1).sqrt()
            }
        })
        .collect()
}

/// Whether a schedule of `days_per_week` flying days a week flies on day `d` (from 1): the week
/// starts with its flying days, `(d − 1) mod 7 < days_per_week`.
#[inline]
pub fn flies(days_per_week: u32, d: u32) -> bool {
    (d - 1) % 7 < days_per_week
}

/// [`PACK_LANES`] pack positions (one per tail) as arrays, one per quantity. A lane is live
/// while it holds a pack that flies; a dead lane keeps its last capacity with factor 0 and
/// cycle 0, so the vector loop can run over it without effect.
#[derive(Debug, Clone)]
pub struct PackChunk {
    q: [f64; W],
    n: [u32; W],
    dp: [u32; W],
    factor: [f64; W],
    live: [u32; W],
    /// Flights per leg since the last [`PackChunk::take_flights`].
    flights: Vec<[u32; W]>,
    q0: f64,
    /// Days the next jump tries first.
    jump_hint: u32,
    /// Days to fly before the next jump is tried, after one failed ([`JUMP_BACKOFF_DAYS`]).
    jump_wait: u32,
    /// The wait set by the last failure (doubling while the jumps keep failing, 0 after one
    /// succeeds).
    jump_backoff: u32,
    /// The lane that failed the last jump tried (tried first in the next).
    jump_fail: usize,
    /// Per lane, the day through which no jump that starts at or after the day it was found
    /// can stop it (its lower bound stays at or above the day's guard; see
    /// [`PackChunk::horizon`]); 0 when not known (a pack just installed).
    clear_to: [u32; W],
}

impl PackChunk {
    /// All lanes empty, for a schedule of `legs` legs and packs of `battery`.
    pub fn new(battery: &Battery, legs: usize) -> Self {
        Self::empty(battery.capacity_c(), legs)
    }

    /// A chunk like this one (same packs, same legs) with all lanes empty.
    pub fn empty_like(&self) -> Self {
        Self::empty(self.q0, self.flights.len())
    }

    fn empty(q0: f64, legs: usize) -> Self {
        Self {
            q: [q0; W],
            n: [0; W],
            dp: [0; W],
            factor: [0.0; W],
            live: [0; W],
            flights: vec![[0; W]; legs],
            q0,
            jump_hint: MAX_JUMP_DAYS,
            jump_wait: 0,
            jump_backoff: 0,
            jump_fail: 0,
            clear_to: [0; W],
        }
    }

    /// Installs a fresh pack with factor `factor ≥ 0` on every α in lane `lane`.
    pub fn install(&mut self, lane: usize, factor: f64) {
        self.q[lane] = self.q0;
        self.n[lane] = 0;
        self.dp[lane] = 0;
        self.factor[lane] = factor;
        self.live[lane] = 1;
        self.clear_to[lane] = 0;
    }

    /// Empties lane `lane`: its pack is retired. Its capacity stays readable ([`PackChunk::soh`]);
    /// its cycle count is reset (read it first).
    pub fn retire(&mut self, lane: usize) {
        // Factor 0, cycle 0 (a finite unit) and calendar day 0 (no loss): the vector loop
        // leaves the lane's capacity as it is.
        self.n[lane] = 0;
        self.dp[lane] = 0;
        self.factor[lane] = 0.0;
        self.live[lane] = 0;
    }

    /// Lane `to` becomes lane `lane` of `from`: its pack, its calendar age and its flights per
    /// leg since the last booking.
    pub fn copy_lane(&mut self, to: usize, from: &PackChunk, lane: usize) {
        self.q[to] = from.q[lane];
        self.n[to] = from.n[lane];
        self.dp[to] = from.dp[lane];
        self.factor[to] = from.factor[lane];
        self.live[to] = from.live[lane];
        self.clear_to[to] = 0;
        for (a, b) in self.flights.iter_mut().zip(&from.flights) {
            a[to] = b[lane];
        }
    }

    /// [`PackChunk::copy_lane`] for a pack that moves to another chunk and flies on there
    /// from the same day: its clear horizon moves with it (the days through which no jump can
    /// stop it depend on its own state only, see `PackChunk::horizon`).
    pub fn move_lane(&mut self, to: usize, from: &PackChunk, lane: usize) {
        self.copy_lane(to, from, lane);
        self.clear_to[to] = from.clear_to[lane];
    }

    /// The factor on every α of the pack in lane `lane` (0 for an empty lane).
    pub fn factor(&self, lane: usize) -> f64 {
        self.factor[lane]
    }

    /// Whether lane `lane` holds a flying pack.
    pub fn is_live(&self, lane: usize) -> bool {
        self.live[lane] == 1
    }

    /// Flights flown by the pack of lane `lane`.
    pub fn cycles(&self, lane: usize) -> u64 {
        u64::from(self.n[lane])
    }

    /// Days the pack of lane `lane` has been installed (its calendar age; 0 for an empty lane).
    pub fn days_installed(&self, lane: usize) -> u32 {
        self.dp[lane]
    }

    /// Present capacity of the pack of lane `lane`, C.
    pub fn capacity_c(&self, lane: usize) -> f64 {
        self.q[lane]
    }

    /// State of health `Q/Q0` of the pack of lane `lane`.
    pub fn soh(&self, lane: usize) -> f64 {
        self.q[lane] / self.q0
    }

    /// Flights of lane `lane` on leg `leg` since the last call, and resets them.
    pub fn take_flights(&mut self, lane: usize, leg: usize) -> u32 {
        std::mem::take(&mut self.flights[leg][lane])
    }

    /// The largest cycle count of a live lane (for [`UnitTable::reserve`]).
    pub fn max_cycles(&self) -> usize {
        (0..W)
            .filter(|&l| self.live[l] == 1)
            .map(|l| self.n[l] as usize)
            .max()
            .unwrap_or(0)
    }

    /// Jumps every live lane over the next `D ≤ limit` days from the start of day `d` (see the
    /// module docs' "Fewer steps"): a `D` for which no lane can stop (its lower bound stays at
    /// or above the day's guard) and every lane's step error is within [`JUMP_TOL`]. `D` is
    /// the shortest of the lanes' clear horizons ([`PackChunk::horizon`]) and the step
    /// control's prediction from the last try, shortened by the step control's prediction when
    /// a try fails. Returns `D`, 0 when no jump of [`MIN_JUMP_DAYS`] or more is allowed (the
    /// day is then flown flight by flight). Inlined into the loop that calls it, so that
    /// `fly_days_avx2` runs the lanes' square roots and divisions four to an instruction.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn jump<C: FadeCursor>(
        &mut self,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        d: u32,
        limit: u32,
    ) -> u32 {
        // Whole weeks when the week has days off, so the flights lie evenly in every jump.
        let week = if sched.days_per_week < 7 { 7 } else { 1 };
        if self.jump_wait > 0 {
            self.jump_wait -= 1;
            return 0;
        }
        // A day of mixed legs sums slot by slot from the strided sums (none registered: no
        // jump, every flight is flown).
        let strided = if sched.mixed {
            units.strided(&sched.w)
        } else {
            None
        };
        let (mut days, mut predicted) = (0, self.jump_hint);
        if strided.is_some() || !sched.mixed {
            days = self
                .jump_hint
                .min(limit)
                .min(self.horizon(sched, units, strided, d, limit));
        }
        loop {
            days -= days % week;
            if days < MIN_JUMP_DAYS {
                break;
            }
            let flying = if week == 1 {
                days
            } else {
                (d..d + days).filter(|&x| sched.flies(x)).count() as u32
            };
            let flights = flying * sched.slots.len() as u32;
            // `Σ_i (i/D − F_i/F)` over the days `i` of the jump, `F_i` the flights through day
            // `i`: how far the flights lie ahead of an even spread (0 on a 7-day week).
            let mut ahead = 0.0;
            if week > 1 && flights > 0 {
                let mut through = 0;
                for i in 1..=days {
                    through += u32::from(sched.flies(d + i - 1));
                    ahead +=
                        f64::from(i) / f64::from(days) - f64::from(through) / f64::from(flying);
                }
            }
            match self.jumped(sched, units, strided, (days, flights), ahead) {
                Ok((q, r)) => {
                    self.q = q;
                    for l in 0..W {
                        self.n[l] += self.live[l] * flights;
                        self.dp[l] += self.live[l] * days;
                    }
                    for (count, &k) in self.flights.iter_mut().zip(&sched.per_day) {
                        for l in 0..W {
                            count[l] += k * flying * self.live[l];
                        }
                    }
                    self.jump_hint = predicted_days(days, r).max(MIN_JUMP_DAYS);
                    self.jump_backoff = 0;
                    #[cfg(test)]
                    tests::JUMPED.with(|j| {
                        j.set(
                            j.get()
                                + u64::from(flights)
                                    * self.live.iter().map(|&x| u64::from(x)).sum::<u64>(),
                        );
                    });
                    return days;
                }
                // The step control failed: the length it predicts, shorter than this one.
                Err(r) if r > 1.0 => {
                    predicted = predicted_days(days, r);
                    days = predicted.min(days - 1);
                }
                Err(_) => days /= 2,
            }
        }
        // The stretch ends within a few days (a lane near its stop, a fresh pack's first days):
        // fly days before trying again, longer while the tries keep failing.
        self.jump_backoff = (self.jump_backoff * 2).clamp(1, JUMP_BACKOFF_DAYS);
        self.jump_wait = self.jump_backoff - 1;
        self.jump_hint = predicted
            .max(MIN_JUMP_DAYS.next_multiple_of(week))
            .max(2 * week);
        0
    }

    /// The days from the start of day `d` through which no live lane can stop in a jump (at
    /// most `limit`): the least of the lanes' clear horizons `clear_to − d`. A lane whose
    /// horizon is unknown or ends within [`MIN_JUMP_DAYS`] is found again from its present state:
    /// its lower bound ([`lane_clear`]) after `limit` days, else the longest clear stretch by
    /// bisection (the bound falls with the days). A horizon found earlier still holds: flying
    /// part of it and bounding the rest from there bounds higher than bounding it whole
    /// (`(a − b)² − C₁ − C₂ ≤ (√(a² − C₁) − b)² − C₂`), so it is kept until it is reached.
    fn horizon<C: FadeCursor>(
        &mut self,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        strided: Option<&Strided>,
        d: u32,
        limit: u32,
    ) -> u32 {
        let mut least = limit;
        for l in 0..W {
            if self.live[l] == 0 {
                continue;
            }
            // Unknown (0), or within the shortest jump of its end (near a stop, or the end
            // of the stretch it was found for).
            if self.clear_to[l] < d + MIN_JUMP_DAYS.min(limit) {
                let clear = |days: u32| self.lane_clear(l, sched, units, strided, d, days);
                let found = if clear(limit) {
                    limit
                } else {
                    // `lo` is clear (0 days trivially), `hi` is not: from the shortest jump
                    // up by doubling (a lane near its stop fails the first), then bisection.
                    let (mut lo, mut hi) = (0, limit);
                    let mut next = MIN_JUMP_DAYS.min(limit - 1);
                    while next > lo && next < hi {
                        if clear(next) {
                            lo = next;
                            next *= 2;
                        } else {
                            hi = next;
                        }
                    }
                    while hi - lo > 1 {
                        let mid = lo + (hi - lo) / 2;
                        if clear(mid) {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    lo
                };
                self.clear_to[l] = d + found;
            }
            least = least.min(self.clear_to[l] - d);
        }
        least
    }

    /// Whether lane `l`'s lower bound after a jump of `days` days from the start of day `d`
    /// stays at or above the day's guard ([`lane_bound`], as a try checks it); `false` when the
    /// tables do not reach.
    fn lane_clear<C: FadeCursor>(
        &self,
        l: usize,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        strided: Option<&Strided>,
        d: u32,
        days: u32,
    ) -> bool {
        if days == 0 {
            return true;
        }
        let flights = sched.flights_in(d, d + days - 1);
        let end = self.n[l] as usize + flights;
        let t1 = (self.dp[l] + days) as usize;
        let reach = units.sums.get(end).is_some()
            && sched.sq_sum.get(t1).is_some()
            && strided.is_none_or(|t| t.g.get(end).is_some());
        if !reach {
            return false;
        }
        let sums = self.jump_sums(l, sched, units, strided, (days, flights as u32));
        lane_bound(self.q[l], self.q0, sched, sums[1], sums[3])
    }

    /// The capacities after `days` days of `flights` flights and the step control's measure
    /// `r` (the largest of the lanes' `Y (X/Q)² / (JUMP_TOL Q0)`; the try passes it at
    /// `r ≤ 1`), or `Err(r)` when a lane may stop in them, its step error exceeds [`JUMP_TOL`]
    /// (`r > 1`) or `units` does not reach (or, on a day of mixed legs, holds no strided sums
    /// of its slots: [`UnitTable::reserve_for`]).
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn jumped<C: FadeCursor>(
        &mut self,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        strided: Option<&Strided>,
        (days, flights): (u32, u32),
        ahead: f64,
    ) -> Result<([f64; W], f64), f64> {
        let slots = sched.slots.len();
        if sched.mixed && strided.is_none() {
            return Err(0.0);
        }
        // Every index the live lanes read is in range: the sums grow with the cycle and the
        // day, so the largest of each is enough (a dead lane reads index 0 and `days`).
        let (mut n_max, mut t_max) = (0, days as usize);
        for l in 0..W {
            if self.live[l] == 1 {
                n_max = n_max.max(self.n[l] as usize);
                t_max = t_max.max((self.dp[l] + days) as usize);
            }
        }
        let end_max = n_max + flights as usize;
        let reach = units.sums.get(end_max).is_some()
            && sched.sq_sum.get(t_max).is_some()
            && strided.is_none_or(|t| {
                t.p.get(end_max + slots - 1).is_some() && t.g.get(end_max).is_some()
            });
        if !reach {
            return Err(0.0);
        }
        // The lane that failed the last try first: a stretch that fails mostly fails there.
        let first = self.jump_fail;
        if self.live[first] == 1 {
            let sums = self.jump_sums(first, sched, units, strided, (days, flights));
            let (ok, _, r) = self.jump_lane(first, sched, sums, days, ahead);
            if !ok {
                return Err(r);
            }
        }
        let mut sums = [[0.0; 6]; W];
        for l in 0..W {
            sums[l] = self.jump_sums(l, sched, units, strided, (days, flights));
        }
        // Branch-free over the lanes (the compiler vectorises it); a dead lane keeps its
        // capacity and passes.
        let mut out = self.q;
        let mut pass = [true; W];
        let mut rs = [0.0; W];
        for l in 0..W {
            let (ok, q, r) = self.jump_lane(l, sched, sums[l], days, ahead);
            let live = self.live[l] == 1;
            pass[l] = ok | !live;
            out[l] = if live { q } else { self.q[l] };
            rs[l] = if live { r } else { 0.0 };
        }
        let r = rs.iter().copied().fold(0.0, f64::max);
        if let Some(l) = pass.iter().position(|&ok| !ok) {
            self.jump_fail = l;
            return Err(r);
        }
        Ok((out, r))
    }

    /// Lane `l`'s sums over a jump of `days` days of `flights` flights (see
    /// [`PackChunk::jumped`], whose index checks it relies on): `2 Q0 f Σ w u`, its bound
    /// `2 Q0 f Σ w_max u`, `(Q0 f)² Σ w² u²`, the calendar sum `Σ sq` and moment `Σ i·sq`
    /// over the days, and 0.
    #[inline(always)]
    fn jump_sums<C: FadeCursor>(
        &self,
        l: usize,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        strided: Option<&Strided>,
        (days, flights): (u32, u32),
    ) -> [f64; 6] {
        let q0 = self.q0;
        let (f, n) = (self.factor[l], self.n[l] as usize);
        let end = n + flights as usize;
        // `Σ w u` and `Σ w² u²` over the flights, exactly: the jump starts at a day's first
        // slot, so slot `s` flies cycles `n + kS + s`, `Σ_s w_s (P[n+s+F] − P[n+s])` =
        // `g[n+F] − g[n]`; one weight on every slot: `w̄ Σ u` (and `mean(w²) Σ u²`).
        // `2 Q0 f Σ w u`, its bound `2 Q0 f Σ w_max u` (one weight: `w̄` and `max(w)` round
        // apart) and `(Q0 f)² Σ w² u²`.
        let a = 2.0 * q0 * f;
        let g = (q0 * f) * (q0 * f);
        let (cycled, cycled_max, corr_num) = match strided {
            None => {
                let s = units.sums[end] - units.sums[n];
                let s2 = units.sums2[end] - units.sums2[n];
                let a = a * s;
                (a * sched.w_mean, a * sched.w_max, g * sched.w2_mean * s2)
            }
            Some(t) => {
                // `g[i]` holds both weighted sums of index `i`.
                let (x, y) = (t.g[n], t.g[end]);
                let (wu, w2u2) = (y[0] - x[0], y[1] - x[1]);
                (a * wu, a * wu, g * w2u2)
            }
        };
        let (t0, t1) = (self.dp[l] as usize, (self.dp[l] + days) as usize);
        let sum = sched.sq_sum[t1] - sched.sq_sum[t0];
        let moment = sched.sq_moment[t1] - sched.sq_moment[t0] - t0 as f64 * sum;
        [cycled, cycled_max, corr_num, sum, moment, 0.0]
    }

    /// Whether lane `l` passes a jump of `days` days with `sums` ([`PackChunk::jump_sums`]):
    /// its bound stays at or above the day's guard and its step error within [`JUMP_TOL`];
    /// and its capacity after the jump. No branch: the lanes run side by side.
    #[inline(always)]
    fn jump_lane(
        &self,
        l: usize,
        sched: &DaySchedule,
        [cycled, cycled_max, corr_num, sum, moment, _]: [f64; 6],
        days: u32,
        ahead: f64,
    ) -> (bool, f64, f64) {
        let (q0, q) = (self.q0, self.q[l]);
        // Calendar fade of the days, `Σ_i y_i` with `y_i = c·sq[t0 + i]` of Q0, and the
        // part of it that comes before the flights, `Σ_i y_i (F − F_i)/F`: the even spread's
        // `Σ_i y_i (1 − i/D)` and the flights' lead.
        let cq = q0 * sched.calendar;
        let y = cq * sum;
        let dd = f64::from(days);
        let before = cq * (sum - moment / dd) + y / dd * ahead;
        let clear = lane_bound(q, q0, sched, cycled_max, sum);
        // Estimate: the calendar fade before the flights, the flights, the rest.
        let q1 = q - before;
        let first = (q1 * q1 - cycled).sqrt();
        let corr = corr_num / (q1 * first);
        let q2 = (q1 * q1 - cycled + corr).sqrt();
        // Step control: the terms the estimate leaves out are of order `y (X/Q)²`.
        let x = (q1 - q2) / q1;
        let fine = y * x * x <= JUMP_TOL * q0;
        (clear & fine, q2 - (y - before), y * x * x / (JUMP_TOL * q0))
    }

    /// Checks and flies slot `slot` for lane `l` as [`Life::step`](super::Life::step) does;
    /// `Some(reason)` when the lane stops instead.
    #[inline(always)]
    fn check_and_fly<C: FadeCursor>(
        &mut self,
        l: usize,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        j: usize,
    ) -> Option<StopReason> {
        let leg = &sched.legs[j];
        if self.q[l] < sched.eol_q {
            return Some(StopReason::EndOfLife);
        }
        let dod = leg.charge_c / self.q[l];
        if dod.is_nan() || dod > leg.dod_max {
            return Some(if self.n[l] == 0 {
                StopReason::Infeasible
            } else {
                StopReason::DodLimit
            });
        }
        let unit = units.units[self.n[l] as usize];
        self.fly::<C>(l, sched.q0, leg, unit, dod);
        self.flights[j][l] += 1;
        None
    }

    /// Step 4 of [`Life::step`](super::Life::step) for lane `l`, and the flight counted.
    #[inline(always)]
    fn fly<C: FadeCursor>(&mut self, l: usize, q0: f64, leg: &LaneLeg, unit: f64, dod: f64) {
        self.q[l] = fade::<C>(self.q[l], q0, self.factor[l], unit, leg, dod);
        self.n[l] += 1;
    }

    /// Calendar fade at the end of a day for lane `l` (nothing for a dead lane, whose `dp = 0`
    /// stays 0 and whose entry is 0): [`Life::lose_fraction`](super::Life::lose_fraction) of
    /// `c (√d − √(d−1))`.
    #[inline(always)]
    fn end_of_day(&mut self, l: usize, sched: &DaySchedule) {
        self.dp[l] += self.live[l];
        self.q[l] = calendar(
            self.q[l],
            self.q0,
            sched.calendar * sched.sq[self.dp[l] as usize],
        );
    }

    /// One slot for every live lane with stop checks lane by lane.
    #[inline(always)]
    fn slot_checked<C: FadeCursor>(
        &mut self,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        (day, s): (u32, u32),
        on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
    ) {
        let j = sched.slots[s as usize];
        for l in 0..W {
            if self.live[l] == 1 {
                self.lane_slot(l, sched, units, j, (day, s), on_stop);
            }
        }
    }

    /// Lane `l` flies slot `s` of `day` (leg `j`), or stops; after a stop the caller may
    /// install a new pack, which flies the slot.
    #[inline(always)]
    fn lane_slot<C: FadeCursor>(
        &mut self,
        l: usize,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        j: usize,
        (day, s): (u32, u32),
        on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
    ) {
        // At most two tries: the pack that stops, then the pack installed in its place, which
        // either flies or cannot fly a first flight (`Infeasible`).
        for _ in 0..2 {
            match self.check_and_fly(l, sched, units, j) {
                None => return,
                Some(reason) => {
                    on_stop(self, l, day, s, reason);
                    if !self.is_live(l) {
                        return;
                    }
                    if reason == StopReason::Infeasible {
                        break;
                    }
                }
            }
        }
        self.retire(l);
    }

    /// Whether no live lane can stop during the next flying day: over its `S` flights a pack
    /// at or above the day's guard `G` loses at most `S · Q0 · scaled(f·u_max, s_max)`, with
    /// `u_max` the larger of the units of its first and last flight of the day (every law's
    /// unit decrement is convex in the cycle number, so its maximum over the day is at an end)
    /// and `s_max` the day's highest stress at `G`; if that leaves it above `G`, no flight of
    /// the day meets a stop.
    // Index loops over the lanes of several arrays at once are what the compiler vectorises.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn day_clear<C: FadeCursor, const GATHER: bool>(
        &self,
        sched: &DaySchedule,
        units: &UnitTable<C>,
    ) -> bool {
        let last = sched.slots.len() as u32 - 1;
        let first = fetch::<GATHER>(&units.units, &self.n);
        let end = fetch::<GATHER>(&units.units, &std::array::from_fn(|l| self.n[l] + last));
        let flights = f64::from(last + 1) * SAFE * sched.q0;
        let mut clear = true;
        for l in 0..W {
            let u = first[l].max(end[l]);
            let worst = flights * C::scaled(self.factor[l] * u, sched.day_stress);
            // NaN fails `>=`, so it is not clear.
            clear &= (self.q[l] - worst >= sched.day_guard_c) | (self.live[l] == 0);
        }
        clear
    }

    /// Every slot of a flying day for all lanes, with no stop possible (see
    /// [`PackChunk::day_clear`]): step 4 of [`Life::step`](super::Life::step) for every lane, a
    /// dead lane's factor 0 leaving it as it is.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn day_flights<C: FadeCursor, const GATHER: bool>(
        &mut self,
        sched: &DaySchedule,
        units: &UnitTable<C>,
    ) {
        // On local copies, which the compiler keeps in vector registers (through `self` it
        // cannot rule out that the counts' heap array overlaps the capacities).
        let (mut q, mut n) = (self.q, self.n);
        for &j in &sched.slots {
            flight_all::<C, GATHER>(&mut q, &mut n, &self.factor, &self.live, sched, units, j);
        }
        (self.q, self.n) = (q, n);
        let live = &self.live;
        for (count, &k) in self.flights.iter_mut().zip(&sched.per_day) {
            for l in 0..W {
                count[l] += k * live[l];
            }
        }
    }

    /// One slot for all lanes on a day that is not clear as a whole: the vector flight when
    /// every live lane is at or above the leg's guard, the lane-by-lane checks otherwise.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn slot<C: FadeCursor, const GATHER: bool>(
        &mut self,
        sched: &DaySchedule,
        units: &UnitTable<C>,
        at: (u32, u32),
        on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
    ) {
        let j = sched.slots[at.1 as usize];
        let guard = sched.legs[j].guard_c;
        let mut clear = true;
        for l in 0..W {
            // NaN fails `>=`, so it is not clear.
            clear &= (self.q[l] >= guard) | (self.live[l] == 0);
        }
        if !clear {
            self.slot_checked(sched, units, at, on_stop);
            return;
        }
        let (mut q, mut n, mut count) = (self.q, self.n, self.flights[j]);
        flight_all::<C, GATHER>(&mut q, &mut n, &self.factor, &self.live, sched, units, j);
        for l in 0..W {
            count[l] += self.live[l];
        }
        (self.q, self.n, self.flights[j]) = (q, n, count);
    }

    /// Calendar fade at the end of a day for every lane ([`PackChunk::end_of_day`] as one
    /// vector pass).
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn end_of_days<const GATHER: bool>(&mut self, sched: &DaySchedule) {
        for l in 0..W {
            self.dp[l] += self.live[l];
        }
        let sq = fetch::<GATHER>(&sched.sq, &self.dp);
        for l in 0..W {
            self.q[l] = calendar(self.q[l], self.q0, sched.calendar * sq[l]);
        }
    }
}

/// Every lane flies leg `j` once (no stop possible): step 4 of [`Life::step`](super::Life::step)
/// on each, a dead lane's factor 0 leaving it as it is.
// Index loops over the lanes of several arrays at once are what the compiler vectorises.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn flight_all<C: FadeCursor, const GATHER: bool>(
    q: &mut [f64; W],
    n: &mut [u32; W],
    factor: &[f64; W],
    live: &[u32; W],
    sched: &DaySchedule,
    units: &UnitTable<C>,
    j: usize,
) {
    let leg = &sched.legs[j];
    let unit = fetch::<GATHER>(&units.units, n);
    for l in 0..W {
        q[l] = fade::<C>(q[l], sched.q0, factor[l], unit[l], leg, leg.charge_c / q[l]);
        n[l] += live[l];
    }
}

/// Whether a lane of capacity `q` stays at or above the day's guard through a jump whose flights
/// take at most `cycled_max` from `Q²` and whose days' calendar sum is `sum`: the lower bound
/// of the module docs' "Fewer steps", all calendar fade first, no second-order term
/// (`√((Q − Y)² − 2 Q0 f Σ w_max u) ≥ guard`). NaN fails.
#[inline(always)]
fn lane_bound(q: f64, q0: f64, sched: &DaySchedule, cycled_max: f64, sum: f64) -> bool {
    let y = q0 * sched.calendar * sum;
    let low = ((q - y) * (q - y) - cycled_max).sqrt();
    low >= sched.day_guard_c
}

/// The jump length the step control predicts from a try of `days` days that measured `r`
/// ([`PackChunk::jumped`]): its neglected terms `Y (X/Q)²` grow as `D³` over a short jump
/// (and slower over a long one, whose fades per day fall), so `D (0.8/r)^(1/3)` aims at 0.8
/// of [`JUMP_TOL`]; [`MAX_JUMP_DAYS`] when `r` is 0 (no calendar fade).
///
/// The cube root is the exponent's third as a first guess and five Newton steps (relative
/// error below 10⁻⁶, ample for a length in whole days; the library's `cbrt` was ≈ 3 % of a
/// Monte Carlo run's samples).
fn predicted_days(days: u32, r: f64) -> u32 {
    let max = f64::from(MAX_JUMP_DAYS);
    let x = f64::from(days).powi(3) * 0.8 / r;
    // `r > 0` and finite, and `x` a normal number below `MAX³` (else the longest jump).
    if !(r > 0.0 && x >= 1.0 && x < max * max * max) {
        return if x < 1.0 { 0 } else { MAX_JUMP_DAYS };
    }
    // ∛x from the exponent's third (within a factor 2), then Newton: y ← y − (y³ − x)/(3y²).
    let mut y = f64::from_bits((x.to_bits() - (1023 << 52)) / 3 + (1023 << 52));
    for _ in 0..5 {
        y -= (y * y * y - x) / (3.0 * y * y);
    }
    y as u32
}

/// [`Life::lose_fraction`](super::Life::lose_fraction) of `x` on the capacity `q`.
#[inline(always)]
fn calendar(q: f64, q0: f64, x: f64) -> f64 {
    if x > 0.0 { q - q0 * x } else { q }
}

/// Step 4 of [`Life::step`](super::Life::step) for a pack with `factor` on every α: its unit
/// decrement is `f·u` (a [`Factored`](crate::fade::Factored) cursor's), faded as every vector
/// form fades.
#[inline(always)]
fn fade<C: FadeCursor>(q: f64, q0: f64, factor: f64, unit: f64, leg: &LaneLeg, dod: f64) -> f64 {
    super::faded::<C>(q, q0, factor * unit, leg.stress_per_dod, dod)
}

/// `table[index[l]]` for every lane (the unit of each lane's next flight, or its calendar
/// entry).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn fetch<const GATHER: bool>(table: &[f64], index: &[u32; W]) -> [f64; W] {
    #[cfg(target_arch = "x86_64")]
    if GATHER {
        use std::arch::x86_64::{__m128i, _mm_loadu_si128, _mm256_i32gather_pd, _mm256_storeu_pd};
        let mut out = [0.0; W];
        for k in (0..W).step_by(4) {
            // SAFETY: `GATHER = true` is only instantiated by `fly_days_avx2::<_, true>`, which
            // runs on a processor with AVX2 and is called only when `fly_days_dispatch` checked
            // (`covered`) that every index it can reach in its days, unit and calendar alike, is
            // below its table's length; the loads and the store stay inside `index` and `out`.
            #[allow(unsafe_code)]
            unsafe {
                let idx = _mm_loadu_si128(index.as_ptr().add(k).cast::<__m128i>());
                let v = _mm256_i32gather_pd::<8>(table.as_ptr(), idx);
                _mm256_storeu_pd(out.as_mut_ptr().add(k), v);
            }
        }
        return out;
    }
    // A plain loop, not `std::array::from_fn`, whose closure the compiler left out of line
    // (a call per read, ≈ 20 % of a segment-route fleet's run in a profile).
    let mut out = [0.0; W];
    for l in 0..W {
        out[l] = table[index[l] as usize];
    }
    out
}

/// Flies every live lane of `chunk` through days `d0 ..= d1` of `sched` (slot by slot, calendar
/// fade at the end of each day).
///
/// A lane that stops before the flight in slot `s` of day `d` calls
/// `on_stop(chunk, lane, d, s, reason)`: the caller records the pack (read it from `chunk`) and
/// either installs a new one ([`PackChunk::install`], which then flies the slot) or empties the
/// lane ([`PackChunk::retire`]). A lane still live after a stop before its first flight
/// ([`StopReason::Infeasible`]) is emptied.
///
/// `units` must hold the units of the flights the packs can reach in these days
/// ([`UnitTable::reserve`] with [`PackChunk::max_cycles`] plus [`DaySchedule::flights_in`]), and
/// `d1` must not pass the days `sched` was made for.
///
/// # Panics
/// When `units` or `sched` do not reach that far (the vector loop checks it first and leaves
/// the reading to the bounds-checked loop, which panics at the first flight or day beyond).
pub fn fly_days<C: FadeCursor>(
    chunk: &mut PackChunk,
    sched: &DaySchedule,
    units: &UnitTable<C>,
    d0: u32,
    d1: u32,
    on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
) {
    fly_days_dispatch(chunk, sched, units, &[], d0, d1, on_stop);
}

/// The AVX2 or the portable loop, with the gathers' bounds checked.
fn fly_days_dispatch<C: FadeCursor>(
    chunk: &mut PackChunk,
    sched: &DaySchedule,
    units: &UnitTable<C>,
    starts: &[Start],
    d0: u32,
    d1: u32,
    on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
) {
    // A new pack installed in the range starts from 0, below the live lanes' count; a calendar
    // day count never exceeds the day.
    let covered = chunk.max_cycles() + sched.flights_in(d0, d1) < units.len()
        && (d1 as usize) < sched.sq.len();
    #[cfg(target_arch = "x86_64")]
    if sched.kernel != LaneKernel::Portable
        && !portable_only()
        && std::arch::is_x86_feature_detected!("avx2")
    {
        if covered && sched.kernel == LaneKernel::Gather {
            // SAFETY: `fly_days_avx2` only needs AVX2, which this processor has (checked just
            // above); the gathers' bounds were checked with `covered`.
            #[allow(unsafe_code)]
            unsafe {
                fly_days_avx2::<C, true>(chunk, sched, units, starts, d0, d1, on_stop);
            }
        } else {
            // SAFETY: `fly_days_avx2` only needs AVX2, which this processor has
            // (checked just above); its reads are bounds-checked.
            #[allow(unsafe_code)]
            unsafe {
                fly_days_avx2::<C, false>(chunk, sched, units, starts, d0, d1, on_stop);
            }
        }
        return;
    }
    let _ = covered;
    fly_days_impl::<C, false>(chunk, sched, units, starts, d0, d1, on_stop);
}

/// How the vector lanes read each pack's unit decrement `u_n` (and its calendar entry) from
/// the table they share (issue 22 item 3). Every kernel gives the same packs bit for bit (the
/// same operations in the same order, no FMA; test `every_kernel_flies_the_same_packs`); they
/// differ only in speed, and by how much depends on the processor: an AVX2 gather (one
/// instruction for four lanes' entries) was measured ≈ 8× slower on one VM of this project's
/// kind than on another while scalar code was 2.6× slower.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LaneKernel {
    /// The kernel chosen by measurement: [`LaneKernel::Loads`] (AVX2 arithmetic, one scalar
    /// load per lane) on x86-64 processors with AVX2, the portable loop elsewhere. On the
    /// developers' 2-core Xeon @ 2.00GHz VM, in one criterion run (`cargo bench -p ea-fleet
    /// --bench kernels`, load 8), the 10,000-tail fleet on one thread took 2.15 s with the
    /// loads, 3.09 s with the gather and 3.03 s with the portable loop.
    #[default]
    Auto,
    /// AVX2 with one `vgatherdpd` per four lanes (the lanes' kernel before issue 22).
    Gather,
    /// AVX2 arithmetic, each lane's entry read by a scalar load: no gather.
    Loads,
    /// The portable loop (SSE2 on x86-64), whatever the processor has.
    Portable,
}

/// [`fly_days_impl`] compiled for AVX2: with gathered units (`GATHER`, [`LaneKernel::Gather`],
/// whose bounds the caller checked) or each lane's unit read by a scalar, bounds-checked load
/// ([`LaneKernel::Loads`]). No FMA: a fused multiply-add would round differently from
/// [`Life::step`](super::Life::step).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fly_days_avx2<C: FadeCursor, const GATHER: bool>(
    chunk: &mut PackChunk,
    sched: &DaySchedule,
    units: &UnitTable<C>,
    starts: &[Start],
    d0: u32,
    d1: u32,
    on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
) {
    fly_days_impl::<C, GATHER>(chunk, sched, units, starts, d0, d1, on_stop);
}

#[inline(always)]
fn fly_days_impl<C: FadeCursor, const GATHER: bool>(
    chunk: &mut PackChunk,
    sched: &DaySchedule,
    units: &UnitTable<C>,
    mut starts: &[Start],
    d0: u32,
    d1: u32,
    on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
) {
    let slots = sched.slots.len() as u32;
    let mut d = d0;
    while d <= d1 {
        let joining = starts.first().is_some_and(|s| s.day == d);
        if !joining && starts.is_empty() && chunk.live.iter().all(|&x| x == 0) {
            return;
        }
        if sched.jumps && !joining {
            // Up to the day before the next start, through `d1`.
            let limit = starts.first().map_or(d1 + 1, |s| s.day) - d;
            let jumped = chunk.jump(sched, units, d, limit.min(d1 + 1 - d));
            if jumped > 0 {
                d += jumped;
                continue;
            }
        }
        if !sched.flies(d) {
            join(chunk, &mut starts, (d, u32::MAX));
        } else if !joining && chunk.day_clear::<C, GATHER>(sched, units) {
            chunk.day_flights::<C, GATHER>(sched, units);
        } else {
            for slot in 0..slots {
                join(chunk, &mut starts, (d, slot));
                chunk.slot::<C, GATHER>(sched, units, (d, slot), on_stop);
            }
            // A start after the last slot joins at the end of the day.
            join(chunk, &mut starts, (d, u32::MAX));
        }
        chunk.end_of_days::<GATHER>(sched);
        d += 1;
    }
}

/// Installs the packs of `starts` due at or before `(day, slot)` and drops them from the list.
#[inline]
fn join(chunk: &mut PackChunk, starts: &mut &[Start], until: (u32, u32)) {
    while let Some((s, rest)) = starts.split_first()
        && (s.day, s.slot) <= until
    {
        chunk.install(s.lane, s.factor);
        *starts = rest;
    }
}

/// Whether a fresh pack with `factor` on every α, installed before slot `s` of day `d`, surely
/// flies every flight through the end of day `d1` (so it need not be flown before the others to
/// know it does not stop): its `F` flights lose at most `Q0 · scaled(f · Σ_{n<F} u_n, s_max)`
/// (`s_max` the day's highest stress at the guard) and its `D` days at most `c √D` of `Q0`; if
/// that leaves it above the day's guard, no flight meets a stop. `false` when `units` does not
/// hold the `F` flights.
pub fn surely_flies<C: FadeCursor>(
    sched: &DaySchedule,
    units: &UnitTable<C>,
    factor: f64,
    (d, s): (u32, u32),
    d1: u32,
) -> bool {
    if d1 < d {
        return true;
    }
    let skipped = if sched.flies(d) { s as usize } else { 0 };
    let flights = sched.flights_in(d, d1).saturating_sub(skipped);
    let Some(&sum) = units.sums.get(flights) else {
        return false;
    };
    let q0 = sched.q0;
    let fade = q0 * C::scaled(factor * sum, sched.day_stress);
    let calendar = q0 * sched.calendar * f64::from(d1 - d + 1).sqrt();
    q0 - (fade + calendar) * SAFE >= sched.day_guard_c
}

/// A fresh pack to install in `lane` before slot `slot` of `day` (see [`fly_days_from`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// Lane of the chunk.
    pub lane: usize,
    /// Day of the installation.
    pub day: u32,
    /// Slot before which it is installed.
    pub slot: u32,
    /// Its factor on every α.
    pub factor: f64,
}

/// [`fly_days`] in which fresh packs join at their own time: each [`Start`] (in `(day, slot)`
/// order) installs its pack just before its slot and the pack flies on with the others. This is
/// how packs installed one by one between the parallel passes fly together, in vector passes.
pub fn fly_days_from<C: FadeCursor>(
    chunk: &mut PackChunk,
    sched: &DaySchedule,
    units: &UnitTable<C>,
    starts: &[Start],
    d1: u32,
    on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
) {
    let Some(first) = starts.first() else {
        return;
    };
    assert!(
        starts
            .windows(2)
            .all(|w| (w[0].day, w[0].slot) <= (w[1].day, w[1].slot)),
        "starts in (day, slot) order"
    );
    fly_days_dispatch(chunk, sched, units, starts, first.day, d1, on_stop);
}

/// Lane `lane` alone flies from slot `s0` of day `d0` through the end of day `d1` (a pack just
/// installed between the parallel passes), calling `on_stop` when it stops; returns as soon as
/// the lane is empty.
pub fn fly_lane<C: FadeCursor>(
    chunk: &mut PackChunk,
    lane: usize,
    sched: &DaySchedule,
    units: &UnitTable<C>,
    (d0, s0): (u32, u32),
    d1: u32,
    on_stop: &mut impl FnMut(&mut PackChunk, usize, u32, u32, StopReason),
) {
    let slots = sched.slots.len() as u32;
    for d in d0..=d1 {
        if sched.flies(d) {
            for s in if d == d0 { s0 } else { 0 }..slots {
                let j = sched.slots[s as usize];
                chunk.lane_slot(lane, sched, units, j, (d, s), on_stop);
                if !chunk.is_live(lane) {
                    return;
                }
            }
        }
        chunk.end_of_day(lane, sched);
    }
}

/// Whether this thread must fly the portable loop even where AVX2 is available: only the
/// tests ask it, to hold the two loops equal.
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn portable_only() -> bool {
    #[cfg(test)]
    return tests::PORTABLE.with(std::cell::Cell::get);
    #[cfg(not(test))]
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        /// This test thread flies the portable loop even where AVX2 is available.
        pub(super) static PORTABLE: Cell<bool> = const { Cell::new(false) };
        /// Flights this test thread jumped over, per pack.
        pub(super) static JUMPED: Cell<u64> = const { Cell::new(0) };
    }
    use crate::fade::{Factored, Fade, FadeLaw, Linear, Sqrt, SqrtExp};
    use crate::lifetime::{Life, Step};
    use crate::mission::{DodPolicy, DodRef};
    use crate::params::ScenarioSpec;
    use crate::units::kmh_to_ms;
    use proptest::prelude::*;
    use std::cell::Cell;

    type Event = (usize, u32, u32, StopReason, u64, u64);

    thread_local! {
        /// Packs this test thread flew through `fly_days_from` (to know that path is exercised).
        static DEFERRED: Cell<usize> = const { Cell::new(0) };
    }

    /// The factor of the `k`-th pack of lane `l`.
    fn factor(l: usize, k: u32) -> f64 {
        0.7 + 0.05 * ((l * 7 + k as usize * 3) % 13) as f64
    }

    #[derive(Clone, Debug)]
    struct Case {
        battery: Battery,
        legs: Vec<NominalLeg>,
        slots: Vec<usize>,
        dpw: u32,
        cal: f64,
        days: u32,
        /// Days per pass; dead lanes get a new pack at the start of the next pass, as a fleet
        /// resumes them.
        pass: u32,
        /// Whether the lanes jump clear stretches ([`DaySchedule::with_jumps`]).
        jumps: bool,
        /// How the lanes read their units ([`DaySchedule::with_kernel`]).
        kernel: LaneKernel,
    }

    /// The lanes, pass by pass as a fleet flies them: all live lanes through the pass, then
    /// each lane that was empty at its start gets a new pack at slot `start` of its first day
    /// and flies alone to its end. A stop installs a new pack at once when the next ordinal is
    /// even and empties the lane when it is odd.
    fn lanes<L: FadeLaw>(c: &Case, law: &L) -> (Vec<Event>, Vec<(u64, u64)>, Vec<u32>) {
        let sched = DaySchedule::new(&c.battery, &c.legs, &c.slots, c.dpw, c.cal, c.days)
            .with_jumps(c.jumps)
            .with_kernel(c.kernel);
        let mut units = UnitTable::new(law.cursor());
        let mut chunk = PackChunk::new(&c.battery, c.legs.len());
        let ordinal: [Cell<u32>; W] = std::array::from_fn(|_| Cell::new(1));
        for l in 0..W {
            chunk.install(l, factor(l, 1));
        }
        let mut events = Vec::new();
        let mut counts = vec![0u32; c.legs.len()];
        let start = u32::from(c.slots.len() > 1);
        let mut on_stop = |ch: &mut PackChunk, l: usize, d: u32, s: u32, r: StopReason| {
            events.push((l, d, s, r, ch.cycles(l), ch.soh(l).to_bits()));
            for (j, c) in counts.iter_mut().enumerate() {
                *c += ch.take_flights(l, j);
            }
            let o = ordinal[l].get() + 1;
            ordinal[l].set(o);
            if o.is_multiple_of(2) && r != StopReason::Infeasible {
                ch.install(l, factor(l, o));
            } else {
                ch.retire(l);
            }
        };
        let mut d0 = 1;
        while d0 <= c.days {
            let d1 = (d0 + c.pass - 1).min(c.days);
            units.reserve_for(&sched, chunk.max_cycles() + sched.flights_in(d0, d1) + 8);
            let resume: Vec<usize> = (0..W)
                .filter(|&l| !chunk.is_live(l) && sched.flies(d0))
                .collect();
            fly_days(&mut chunk, &sched, &units, d0, d1, &mut on_stop);
            // As a fleet does: a pack that surely flies to the end of the pass joins a spare
            // chunk, flown with `fly_days_from` and copied back; the others fly alone.
            let mut spare = chunk.empty_like();
            let mut starts = Vec::new();
            for &l in &resume {
                let o = ordinal[l].get() + 1;
                ordinal[l].set(o);
                let f = factor(l, o);
                if surely_flies(&sched, &units, f, (d0, start), d1) {
                    starts.push(Start {
                        lane: l,
                        day: d0,
                        slot: start,
                        factor: f,
                    });
                } else {
                    chunk.install(l, f);
                    fly_lane(&mut chunk, l, &sched, &units, (d0, start), d1, &mut on_stop);
                }
            }
            let mut stopped = false;
            fly_days_from(
                &mut spare,
                &sched,
                &units,
                &starts,
                d1,
                &mut |_, _, _, _, _| {
                    stopped = true;
                },
            );
            assert!(!stopped, "a pack that surely flies stopped");
            for s in &starts {
                chunk.copy_lane(s.lane, &spare, s.lane);
            }
            DEFERRED.with(|n| n.set(n.get() + starts.len()));
            d0 = d1 + 1;
        }
        for l in 0..W {
            for (j, c) in counts.iter_mut().enumerate() {
                *c += chunk.take_flights(l, j);
            }
        }
        let state = (0..W)
            .map(|l| (chunk.cycles(l), chunk.capacity_c(l).to_bits()))
            .collect();
        (events, state, counts)
    }

    /// The same rules with one `Life` per lane (a `Factored` cursor, `lose_fraction` at the end
    /// of each day installed), each lane flown on its own from day 1 to the end.
    fn lives<L: FadeLaw>(c: &Case, law: &L) -> (Vec<Event>, Vec<(u64, u64)>, Vec<u32>) {
        let new = |l: usize, o: u32| {
            Life::new(
                &c.battery,
                Factored {
                    inner: law.cursor(),
                    factor: factor(l, o),
                },
            )
        };
        let flies = |d: u32| (d - 1) % 7 < c.dpw;
        let start = u32::from(c.slots.len() > 1);
        let q0 = c.battery.capacity_c();
        let mut events = Vec::new();
        let mut counts = vec![0u32; c.legs.len()];
        let mut state = Vec::new();
        for l in 0..W {
            let mut life = Some(new(l, 1));
            let (mut dp, mut ordinal, mut dead_q) = (0u32, 1u32, q0);
            let mut d0 = 1;
            while d0 <= c.days {
                let d1 = (d0 + c.pass - 1).min(c.days);
                let mut first = 0;
                if life.is_none() && flies(d0) {
                    ordinal += 1;
                    life = Some(new(l, ordinal));
                    dp = 0;
                    first = start;
                }
                'days: for d in d0..=d1 {
                    if life.is_none() {
                        break;
                    }
                    if flies(d) {
                        let from = if d == d0 { first } else { 0 };
                        for s in from..c.slots.len() as u32 {
                            let j = c.slots[s as usize];
                            let mut tries = 0;
                            loop {
                                let p = life.as_mut().expect("a pack");
                                match p.step(&c.legs[j], u64::MAX) {
                                    Step::Flew(_) => {
                                        counts[j] += 1;
                                        break;
                                    }
                                    Step::Stopped(r) => {
                                        events.push((l, d, s, r, p.cycles(), p.soh().to_bits()));
                                        ordinal += 1;
                                        tries += 1;
                                        if ordinal.is_multiple_of(2)
                                            && r != StopReason::Infeasible
                                            && tries < 2
                                        {
                                            life = Some(new(l, ordinal));
                                            dp = 0;
                                        } else {
                                            // An empty lane keeps its last capacity.
                                            dead_q = p.capacity_c();
                                            life = None;
                                            continue 'days;
                                        }
                                    }
                                }
                            }
                        }
                    }
                    dp += 1;
                    let x = c.cal * (f64::from(dp).sqrt() - f64::from(dp - 1).sqrt());
                    life.as_mut().expect("a pack").lose_fraction(x);
                }
                d0 = d1 + 1;
            }
            state.push(life.map_or((0, dead_q.to_bits()), |p| {
                (p.cycles(), p.capacity_c().to_bits())
            }));
        }
        (events, state, counts)
    }

    fn case(leg_km: [f64; 2], speed_kmh: f64, dod_max: f64, slots: Vec<usize>) -> Case {
        let s = ScenarioSpec::default().validate().unwrap();
        let policy = DodPolicy::new(dod_max, DodRef::FirstFlight).unwrap();
        let legs = leg_km
            .iter()
            .map(|&km| {
                NominalLeg::new(
                    &s.aircraft,
                    &s.battery,
                    km * 1e3,
                    kmh_to_ms(speed_kmh),
                    policy,
                )
                .unwrap()
            })
            .collect();
        Case {
            battery: s.battery,
            legs,
            slots,
            dpw: 7,
            cal: 0.0,
            days: 30,
            pass: 10,
            jumps: false,
            kernel: LaneKernel::Auto,
        }
    }

    /// The lanes equal the lives, on the vector path and on the portable one.
    fn check(c: &Case, fade: &Fade) -> usize {
        PORTABLE.with(|p| p.set(true));
        let portable = crate::with_law!(fade, |law| lanes(c, law));
        PORTABLE.with(|p| p.set(false));
        let got = crate::with_law!(fade, |law| lanes(c, law));
        assert_eq!(portable, got, "the portable loop equals the vector loop");
        // every kernel flies the same packs
        for kernel in [LaneKernel::Gather, LaneKernel::Loads, LaneKernel::Portable] {
            let k = Case {
                kernel,
                ..c.clone()
            };
            let other = crate::with_law!(fade, |law| lanes(&k, law));
            assert_eq!(other, got, "{kernel:?} equals the default kernel");
        }
        let want = crate::with_law!(fade, |law| lives(c, law));
        // Events in the order each lane met them.
        let by_lane = |e: &[Event]| {
            let mut v = e.to_vec();
            v.sort_by_key(|e| (e.0, e.1, e.2));
            v
        };
        assert_eq!(by_lane(&got.0), by_lane(&want.0));
        assert_eq!(got.1, want.1, "final cycle counts and capacities");
        assert_eq!(got.2, want.2, "flights per leg");
        got.0.len()
    }

    /// The jumping lanes against the exact ones: every lane meets the same stops in the same
    /// order for the same reasons, each pack's life within ±1 flight (a lane may meet one stop
    /// more or fewer on the last day of the horizon). Returns the stops, the largest difference
    /// in capacity at the horizon of a lane whose packs flew the same flights in both (in units
    /// of that pack's mean fade per flight, `(Q0 − Q)/n`), and the share of flights jumped.
    fn check_jumps(c: &Case, fade: &Fade) -> (usize, f64, f64) {
        let mut exact_case = Case {
            jumps: false,
            ..c.clone()
        };
        let want = crate::with_law!(fade, |law| lanes(&exact_case, law));
        exact_case.jumps = true;
        JUMPED.with(|j| j.set(0));
        let got = crate::with_law!(fade, |law| lanes(&exact_case, law));
        let flown: u64 = want.2.iter().map(|&n| u64::from(n)).sum();
        let q0 = c.battery.capacity_c();
        let w: Vec<f64> = c
            .slots
            .iter()
            .map(|&j| c.legs[j].stress_per_dod() * c.legs[j].charge_c())
            .collect();
        let mixed = w.iter().any(|&x| (x - w[0]).abs() > 1e-9 * w[0]);
        let mut worst: f64 = 0.0;
        for l in 0..W {
            let of = |e: &[Event]| -> Vec<Event> {
                let mut v: Vec<Event> = e.iter().filter(|e| e.0 == l).copied().collect();
                v.sort_by_key(|e| (e.1, e.2));
                v
            };
            let (a, b) = (of(&got.0), of(&want.0));
            let common = a.len().min(b.len());
            assert!(a.len().abs_diff(b.len()) <= 1, "lane {l}: {a:?} vs {b:?}");
            for extra in a[common..].iter().chain(&b[common..]) {
                assert_eq!(
                    extra.1, c.days,
                    "lane {l}: an extra stop before the last day"
                );
            }
            // On a day of mixed weights a pack's life depends on the slot it starts at (its
            // first flights, of the largest units, fly heavier or lighter legs: ±10 flights
            // between starts on the air-taxi case below), so a pack installed at once after a
            // stop that moved by a flight is no longer the same pack: its life is not compared.
            let mut same_start = true;
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(x.3, y.3, "lane {l}: end reasons {x:?} vs {y:?}");
                assert!(
                    (mixed && !same_start) || x.4.abs_diff(y.4) <= 1,
                    "lane {l}: lives {x:?} vs {y:?}"
                );
                same_start = (x.1, x.2) == (y.1, y.2);
            }
            let same = a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| x.4 == y.4);
            let ((nx, qx), (ny, qy)) = (got.1[l], want.1[l]);
            if same && nx == ny && ny > 0 {
                let (qx, qy) = (f64::from_bits(qx), f64::from_bits(qy));
                let per_flight = (q0 - qy) / ny as f64;
                worst = worst.max((qx - qy).abs() / per_flight);
            }
        }
        let jumped = JUMPED.with(|j| j.replace(0));
        eprintln!(
            "XXX stops {} worst {worst} jumped {}",
            want.0.len(),
            jumped as f64 / flown.max(1) as f64
        );
        (want.0.len(), worst, jumped as f64 / flown.max(1) as f64)
    }

    #[test]
    fn jumps_keep_every_life_within_one_flight() {
        // Mixed legs, weekends off, calendar fade.
        let c = Case {
            days: 3000,
            pass: 73,
            cal: 1e-3,
            dpw: 5,
            ..case([30.0, 60.0], 120.0, 0.95, vec![0, 0, 1, 0, 0, 1])
        };
        let fade = Fade::Sqrt(Sqrt { alpha: 2.41e-3 });
        let (stops, worst, jumped) = check_jumps(&c, &fade);
        assert!(stops > 20, "{stops} stops");
        assert!(worst < 0.05, "capacities {worst} flights' fade apart");
        assert!(jumped > 0.7, "{jumped} of the flights jumped");
        // One leg, every day, ten years.
        let one = Case {
            days: 3650,
            pass: 365,
            cal: 2e-3,
            ..case([50.0, 50.0], 120.0, 0.9, vec![0, 0, 0, 0])
        };
        let (stops, worst, jumped) = check_jumps(&one, &Fade::Sqrt(Sqrt { alpha: 2.41e-3 }));
        assert!(stops > 20 && worst < 0.05, "{stops} stops, {worst}");
        assert!(jumped > 0.95, "{jumped} of the flights jumped");
        // Mixed legs of an air taxi, 8 flights a day, a short life (≈ 2,000 flights): the slots'
        // order is summed exactly, so these packs jump from their first days (with the
        // first-order sum and its step control, `JUMP_ORDER_TOL` of 0.01, none of their flights
        // was jumped, with calendar fade or without).
        let mut taxi = Case {
            days: 3650,
            pass: 90,
            cal: 1e-3,
            ..case([25.0, 60.0], 120.0, 0.95, vec![0, 1, 0, 1, 1, 0, 0, 1])
        };
        // Different speeds, so different currents and weights `k q` (at one speed the weights
        // of a first-flight DOD reference are equal).
        let s = ScenarioSpec::default().validate().unwrap();
        let policy = DodPolicy::new(0.95, DodRef::FirstFlight).unwrap();
        taxi.legs = [(25.0, 90.0), (60.0, 170.0)]
            .iter()
            .map(|&(km, v)| {
                NominalLeg::new(&s.aircraft, &s.battery, km * 1e3, kmh_to_ms(v), policy).unwrap()
            })
            .collect();
        let w: Vec<f64> = taxi
            .legs
            .iter()
            .map(|l| l.stress_per_dod() * l.charge_c())
            .collect();
        assert!(w[1] > 1.2 * w[0], "weights {w:?}");
        let fade = Fade::Sqrt(Sqrt { alpha: 4e-3 });
        let (stops, worst, jumped) = check_jumps(&taxi, &fade);
        assert!(stops > 100 && worst < 0.05, "{stops} stops, {worst}");
        // 0.51 with the halving search and 4-day shortest jumps, 0.68 with predicted lengths
        // and 2-day ones.
        assert!(jumped > 0.6, "{jumped} of the flights jumped");
        let (stops, worst, jumped) = check_jumps(&Case { cal: 0.0, ..taxi }, &fade);
        assert!(stops > 100 && worst < 0.05, "{stops} stops, {worst}");
        assert!(jumped > 0.78, "{jumped} of the flights jumped");
    }

    #[test]
    fn flights_in_counts_the_flying_days() {
        let mut c = case([30.0, 50.0], 110.0, 0.95, vec![0, 1, 0]);
        for dpw in 1..=7 {
            c.dpw = dpw;
            let sched = DaySchedule::new(&c.battery, &c.legs, &c.slots, dpw, 0.0, 100);
            for d0 in 1..30 {
                for d1 in d0 - 1..40 {
                    let want = (d0..=d1).filter(|&d| flies(dpw, d)).count() * 3;
                    assert_eq!(sched.flights_in(d0, d1), want, "{dpw} {d0} {d1}");
                }
            }
        }
    }

    #[test]
    fn a_busy_fleet_equals_its_lives_bit_for_bit() {
        let mut c = case([30.0, 120.0], 110.0, 0.95, vec![0, 0, 1, 0, 0, 1]);
        c.days = 400;
        c.pass = 73;
        c.cal = 1e-3;
        c.dpw = 5;
        let fade = Fade::SqrtExp(SqrtExp {
            alpha: 8e-3,
            alpha_exp: 3e-4,
            beta: 300.0,
        });
        let stops = check(&c, &fade);
        assert!(stops > 40, "{stops} stops");
    }

    #[test]
    fn packs_that_surely_fly_a_pass_fly_it_together_as_they_would_alone() {
        let mut c = case([30.0, 60.0], 120.0, 0.95, vec![0, 1, 1, 0]);
        c.days = 700;
        c.pass = 9;
        c.cal = 2e-4;
        let fade = Fade::Sqrt(Sqrt { alpha: 6e-3 });
        let stops = check(&c, &fade);
        let deferred = DEFERRED.with(Cell::get);
        assert!(
            stops > 20 && deferred > 10,
            "{stops} stops, {deferred} deferred"
        );
    }

    /// The case and law a property test draws: law `0` linear, `1` √n, else √n + exponential;
    /// the slots' legs from the bits of `pattern`.
    fn random_case(
        law: usize,
        (alpha, alpha_exp, beta): (f64, f64, f64),
        (legs_km, speed_kmh, dod_max): ([f64; 2], f64, f64),
        (pattern, slots): (u32, usize),
        (dpw, cal, days, pass): (u32, f64, u32, u32),
    ) -> (Case, Fade) {
        let fade = match law {
            0 => Fade::Linear(Linear {
                alpha: alpha * 1e-2,
            }),
            1 => Fade::Sqrt(Sqrt { alpha }),
            _ => Fade::SqrtExp(SqrtExp {
                alpha,
                alpha_exp,
                beta,
            }),
        };
        let order = (0..slots).map(|s| (pattern >> s & 1) as usize).collect();
        let mut c = case(legs_km, speed_kmh, dod_max, order);
        c.dpw = dpw;
        c.cal = cal;
        c.days = days;
        c.pass = pass;
        (c, fade)
    }

    /// Random cases: laws, legs, DOD limits, slot orders, weeks, calendar fade, days up to
    /// `days` and passes up to `pass` days.
    fn random_cases(days: u32, pass: u32) -> impl Strategy<Value = (Case, Fade)> {
        (
            (0usize..3, 1e-4f64..2e-2, 1e-6f64..1e-3, 50.0f64..2000.0),
            (5.0f64..80.0, 5.0f64..150.0, 60.0f64..180.0, 0.3f64..1.0),
            (1u32..64, 1usize..7),
            (1u32..8, 0.0f64..3e-3, 1u32..days, 1u32..pass),
        )
            .prop_map(|((law, a, ae, b), (ka, kb, v, dod), order, week)| {
                random_case(law, (a, ae, b), ([ka, kb], v, dod), order, week)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn random_schedules_equal_their_lives((c, fade) in random_cases(160, 40)) {
            check(&c, &fade);
        }

        #[test]
        fn random_schedules_jump_within_one_flight((mut c, fade) in random_cases(2000, 400)) {
            c.jumps = true;
            let (_, worst, _) = check_jumps(&c, &fade);
            prop_assert!(worst < 0.5, "capacities {} flights' fade apart", worst);
        }
    }
}

//! The fleet simulator: the rules of the [crate docs](crate), run in blocks of
//! [`BLOCK_DAYS`] days.
//!
//! In each block every tail flies in parallel (rayon, chunks of [`LANES`] tails interleaved flight
//! by flight so that their dependent floating-point chains overlap) until the end of the block
//! or its first retirement. Then, with `[spares]`, one sequential event loop resolves the pool
//! of the block in `(day, arrival before retirement, tail)` order: an arrival goes to the first
//! grounded tail of its pack type (else to the shelf); a retirement orders a pack and takes one
//! from the shelf or grounds the tail; a tail that gets a pack flies on, sequentially, to the end
//! of the block or its next retirement (whose key is never earlier than the one just resolved).
//! Flights before a retirement do not depend on the pool, so this equals flying the whole fleet
//! in rule order. Without `[spares]` a retirement installs a new pack at once, inside the
//! parallel phase.
//!
//! Determinism: every tail's state depends only on its own flights and on the pool decisions,
//! which are taken sequentially in a fixed order; pack variation is keyed by (seed, tail,
//! pack ordinal); sums are reduced in tail order. The result does not depend on the thread count.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use ea_model::fade::{FadeLaw, Linear, Sqrt, SqrtExp};
use ea_model::lifetime::{Life, Step, StopReason};
use ea_model::params::Battery;
use ea_model::with_law;
use ea_sweep::study::{EnvelopeSample, envelope_warnings_of};
use rayon::prelude::*;

use crate::Error;
use crate::report::{
    CostSplit, FleetReport, PackRow, ShelfSample, SohSample, Summary, TailRow, YearRow,
};
use crate::spec::{GroupPlan, Plan, RouteMission};

/// Days per block: a year is five blocks.
pub const BLOCK_DAYS: u32 = 73;
/// Tails interleaved in one lane group of the parallel phase.
pub const LANES: usize = 32;
/// Most pack rows one simulation keeps (≈ 120 bytes each; refused beyond: a runaway fade law).
/// Shared evenly among the tails: a tail that retires more than `MAX_PACKS / tails` packs stops
/// the run with an error.
pub const MAX_PACKS: usize = 5_000_000;

const J_PER_KWH: f64 = 3.6e6;

/// A fade law whose α can be scaled for one pack.
pub trait Scale: FadeLaw + Copy + Send + Sync {
    /// The same law with every α multiplied by `f`.
    fn scaled(&self, f: f64) -> Self;
}

impl Scale for Linear {
    fn scaled(&self, f: f64) -> Self {
        Linear {
            alpha: self.alpha * f,
        }
    }
}
impl Scale for Sqrt {
    fn scaled(&self, f: f64) -> Self {
        Sqrt {
            alpha: self.alpha * f,
        }
    }
}
impl Scale for SqrtExp {
    fn scaled(&self, f: f64) -> Self {
        SqrtExp {
            alpha: self.alpha * f,
            alpha_exp: self.alpha_exp * f,
            beta: self.beta,
        }
    }
}

/// SplitMix64 finaliser: a counter-based hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The standard normal draw of pack `ordinal` (1 = the initial pack) of tail `tail` (fleet
/// order, from 0): Box–Muller on two counter-based uniforms, so the same pack gets the same draw
/// whatever the thread count or the order of evaluation.
pub fn pack_normal(seed: u64, tail: u64, ordinal: u64) -> f64 {
    let h1 = mix(seed ^ mix(tail ^ mix(ordinal.wrapping_mul(0xD6E8_FEB8_6659_FD93))));
    let h2 = mix(h1 ^ 0xA076_1D64_78BD_642F);
    let u1 = ((h1 >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = (h2 >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Per-tail accumulators of the running year.
#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    flights: u64,
    lost: u64,
    replacements: u64,
    retirements: u64,
    duration_s: f64,
    distance_m: f64,
    energy_j: f64,
}

/// Totals of the current life already booked.
#[derive(Debug, Clone, Copy, Default)]
struct Snap {
    n: u64,
    t: f64,
    x: f64,
    q: f64,
}

#[derive(Debug, Clone)]
struct Tail<C> {
    life: Life<C>,
    /// A pack is installed and flying (not retired, not grounded).
    active: bool,
    installed: u32,
    /// End-of-day calendar steps the present pack has been through.
    dp: u32,
    ordinal: u32,
    /// Retired at `(day, slot)`, waiting for the pool.
    pending: Option<(u32, u32)>,
    /// Grounded; flights are lost from `(day, slot)` on.
    grounded: Option<(u32, u32)>,
    acc: Acc,
    snap: Snap,
    flights: u64,
    lost: u64,
    replacements: u64,
    packs: Vec<PackRow>,
    fault: bool,
    /// More retired packs than [`Ctx::max_packs_per_tail`]: the tail stops (and the run fails).
    runaway: bool,
}

/// Shared, read-only context of a run.
struct Ctx<'a> {
    seed: u64,
    /// `√d − √(d−1)`, index `d` (0 unused).
    sq: &'a [f64],
    instant: bool,
    /// [`MAX_PACKS`] shared among the tails: the bound on pack rows held in memory.
    max_packs_per_tail: usize,
}

struct GroupSim<'p, L: Scale> {
    g: &'p GroupPlan,
    law: L,
    tails: Vec<Tail<L::Cursor>>,
    names: Vec<String>,
}

fn flies(days_per_week: u32, d: u32) -> bool {
    (d - 1) % 7 < days_per_week
}

impl<'p, L: Scale> GroupSim<'p, L>
where
    L::Cursor: Send,
{
    fn new(g: &'p GroupPlan, law: L, seed: u64) -> Self {
        let mut tails = Vec::with_capacity(g.tails as usize);
        let mut names = Vec::with_capacity(g.tails as usize);
        for i in 0..g.tails as usize {
            let key = g.key_first_tail + i as u64;
            let life = new_life(&g.battery, &law, g.alpha_spread, seed, key, 1)
                .with_resistance(g.resistance);
            names.push(format!("{}-{}", g.name, i + 1));
            tails.push(Tail {
                life,
                active: true,
                installed: 1,
                dp: 0,
                ordinal: 1,
                pending: None,
                grounded: None,
                acc: Acc::default(),
                snap: Snap::default(),
                flights: 0,
                lost: 0,
                replacements: 0,
                packs: Vec::new(),
                fault: false,
                runaway: false,
            });
        }
        Self {
            g,
            law,
            tails,
            names,
        }
    }
}

fn new_life<L: Scale>(
    battery: &Battery,
    law: &L,
    spread: f64,
    seed: u64,
    tail: u64,
    ordinal: u64,
) -> Life<L::Cursor> {
    if spread > 0.0 {
        let f = (spread * pack_normal(seed, tail, ordinal)).exp();
        Life::new(battery, law.scaled(f).cursor())
    } else {
        Life::new(battery, law.cursor())
    }
}

/// Books the present life's totals since the last booking into the year accumulators.
fn book<C: ea_model::fade::FadeCursor>(t: &mut Tail<C>, voltage_v: f64) {
    let s = t.life.summary(StopReason::CycleCap);
    let a = &mut t.acc;
    a.flights += s.cycles - t.snap.n;
    a.duration_s += s.total_duration_s - t.snap.t;
    a.distance_m += s.total_distance_m - t.snap.x;
    a.energy_j += (s.total_charge_c - t.snap.q) * voltage_v;
    t.flights += s.cycles - t.snap.n;
    t.snap = Snap {
        n: s.cycles,
        t: s.total_duration_s,
        x: s.total_distance_m,
        q: s.total_charge_c,
    };
}

fn end_reason(r: StopReason) -> &'static str {
    match r {
        StopReason::EndOfLife => "eol",
        StopReason::VoltageCutoff { .. } => "voltage-cutoff",
        _ => "dod-limit",
    }
}

impl<L: Scale> GroupSim<'_, L>
where
    L::Cursor: Send + Sync,
{
    /// Retires the pack of tail `i` at `day` for `reason`.
    fn retire(
        g: &GroupPlan,
        name: &str,
        t: &mut Tail<L::Cursor>,
        day: u32,
        reason: StopReason,
        cap: usize,
    ) {
        book(t, g.battery.voltage_v());
        t.active = false;
        t.acc.retirements += 1;
        t.packs.push(PackRow {
            pack: format!("{name}#{}", t.ordinal),
            tail: name.to_string(),
            installed_day: t.installed,
            retired_day: Some(day),
            flights: t.life.cycles(),
            end_reason: end_reason(reason),
            final_soh: t.life.soh(),
        });
        if t.packs.len() >= cap {
            t.runaway = true;
        }
    }

    /// Installs a new pack on tail `t` (fleet index `gt`) at `day`.
    fn install(g: &GroupPlan, law: &L, seed: u64, gt: u64, t: &mut Tail<L::Cursor>, day: u32) {
        t.ordinal += 1;
        // The variation key: the tail's place in the whole fleet (`tail_offset` included).
        let key = gt - g.first_tail as u64 + g.key_first_tail;
        t.life = new_life(
            &g.battery,
            law,
            g.alpha_spread,
            seed,
            key,
            u64::from(t.ordinal),
        )
        .with_resistance(g.resistance);
        t.installed = day;
        t.dp = 0;
        t.snap = Snap::default();
        t.active = true;
        t.acc.replacements += 1;
        t.replacements += 1;
    }

    /// Calendar fade at the end of `day` for an active tail.
    #[inline]
    fn end_of_day(t: &mut Tail<L::Cursor>, cal: f64, sq: &[f64]) {
        t.dp += 1;
        if cal > 0.0 {
            t.life.lose_fraction(cal * sq[t.dp as usize]);
        }
    }

    /// Parallel phase: every active tail flies days `b0..=b1` until its first retirement.
    fn fly_block(&mut self, b0: u32, b1: u32, ctx: &Ctx) {
        let g = self.g;
        let law = self.law;
        let names = &self.names;
        self.tails
            .par_chunks_mut(LANES)
            .enumerate()
            .for_each(|(c, chunk)| {
                let base = c * LANES;
                fly_lanes::<L>(g, &law, ctx, &names[base..], base, chunk, b0, b1);
            });
    }

    /// Sequential: tail `i` flies from `(d0, s0)` to the end of `b1` or its next retirement;
    /// returns that retirement's `(day, slot)`.
    fn fly_one(&mut self, i: usize, d0: u32, s0: u32, b1: u32, ctx: &Ctx) -> Option<(u32, u32)> {
        let g = self.g;
        let t = &mut self.tails[i];
        let n = g.slots.len() as u32;
        for d in d0..=b1 {
            if flies(g.days_per_week, d) {
                let mut s = if d == d0 { s0 } else { 0 };
                while s < n {
                    let leg = &g.legs[g.slots[s as usize]];
                    if let Step::Stopped(r) = t.life.step(leg, u64::MAX) {
                        Self::retire(g, &self.names[i], t, d, r, ctx.max_packs_per_tail);
                        if t.runaway {
                            return None;
                        }
                        t.pending = Some((d, s));
                        return Some((d, s));
                    }
                    s += 1;
                }
            }
            Self::end_of_day(t, g.calendar, ctx.sq);
        }
        None
    }
}

/// The lane loop: `chunk` (tails `base…` of group `g`) flies days `b0..=b1`, flight slot by
/// flight slot across the lanes.
#[allow(clippy::too_many_arguments)]
fn fly_lanes<L: Scale>(
    g: &GroupPlan,
    law: &L,
    ctx: &Ctx,
    names: &[String],
    base: usize,
    chunk: &mut [Tail<L::Cursor>],
    b0: u32,
    b1: u32,
) where
    L::Cursor: Send + Sync,
{
    let cal = g.calendar;
    for d in b0..=b1 {
        if flies(g.days_per_week, d) {
            for (s, &li) in g.slots.iter().enumerate() {
                let leg: &RouteMission = &g.legs[li];
                // Unswitched on the mission kind: the lanes of a nominal-voltage leg step the
                // leg type itself, with no dispatch per flight.
                let slot = Slot {
                    g,
                    law,
                    ctx,
                    names,
                    base,
                    d,
                    s,
                    leg,
                };
                match leg {
                    ea_model::mission::AnyMission::NominalLeg(l) => slot.fly(chunk, l),
                    other => slot.fly(chunk, other),
                }
            }
        }
        if cal > 0.0 {
            for t in chunk.iter_mut() {
                if t.active {
                    GroupSim::<L>::end_of_day(t, cal, ctx.sq);
                }
            }
        } else {
            for t in chunk.iter_mut() {
                t.dp += u32::from(t.active);
            }
        }
    }
}

/// One flight slot of one day across the lanes of a chunk.
struct Slot<'a, L> {
    g: &'a GroupPlan,
    law: &'a L,
    ctx: &'a Ctx<'a>,
    names: &'a [String],
    base: usize,
    d: u32,
    s: usize,
    leg: &'a RouteMission,
}

impl<L: Scale> Slot<'_, L>
where
    L::Cursor: Send + Sync,
{
    /// Every active lane flies `mission` (the slot's leg, typed) once.
    #[inline(always)]
    fn fly<M: ea_model::lifetime::Mission>(&self, chunk: &mut [Tail<L::Cursor>], mission: &M) {
        for (k, t) in chunk.iter_mut().enumerate() {
            if !t.active {
                continue;
            }
            if let Step::Stopped(r) = t.life.step(mission, u64::MAX) {
                lane_stop::<L>(
                    self.g,
                    self.law,
                    self.ctx,
                    &self.names[k],
                    (self.base + k) as u64,
                    t,
                    self.d,
                    self.s,
                    r,
                    self.leg,
                );
            }
        }
    }
}

/// A retirement inside the lane loop (cold path).
#[cold]
#[allow(clippy::too_many_arguments)]
fn lane_stop<L: Scale>(
    g: &GroupPlan,
    law: &L,
    ctx: &Ctx,
    name: &str,
    local: u64,
    t: &mut Tail<L::Cursor>,
    d: u32,
    s: usize,
    r: StopReason,
    leg: &RouteMission,
) where
    L::Cursor: Send + Sync,
{
    GroupSim::<L>::retire(g, name, t, d, r, ctx.max_packs_per_tail);
    if t.runaway {
        return;
    }
    if ctx.instant {
        let gt = g.first_tail as u64 + local;
        GroupSim::<L>::install(g, law, ctx.seed, gt, t, d);
        if let Step::Stopped(_) = t.life.step(leg, u64::MAX) {
            // A new pack always flies its first flight (checked when the fleet was validated).
            t.fault = true;
            t.active = false;
        }
    } else {
        t.pending = Some((d, s as u32));
    }
}

/// What the driver needs from a group, whatever its fade law.
trait Engine: Send {
    fn fly_block(&mut self, b0: u32, b1: u32, ctx: &Ctx);
    fn take_pending(&mut self, out: &mut Vec<(u32, usize, u32)>);
    /// Installs a new pack on local tail `i` at `(day, slot)` (ending a grounding) and flies it
    /// to the end of `b1`; returns its next retirement.
    fn resume(&mut self, i: usize, day: u32, slot: u32, b1: u32, ctx: &Ctx) -> Option<(u32, u32)>;
    fn ground(&mut self, i: usize, day: u32, slot: u32);
    /// Books the year ending at `day_end` into `row`; returns per-tail SOH of active tails.
    fn year_end(&mut self, day_end: u32, acc: &mut YearTotals, sohs: &mut Vec<f64>);
    fn sohs(&self, out: &mut Vec<f64>);
    fn fault(&self) -> bool;
    fn runaway(&self) -> Option<&str>;
    fn finish(&mut self) -> (Vec<PackRow>, Vec<TailRow>, f64);
}

/// Year totals across tails, summed in tail order.
#[derive(Debug, Clone, Copy, Default)]
struct YearTotals {
    flights: u64,
    lost: u64,
    replacements: u64,
    duration_s: f64,
    distance_m: f64,
    energy_j: f64,
    /// Packs ordered × price.
    orders_usd: f64,
}

fn lost_between(days_per_week: u32, slots: u32, from: (u32, u32), to_day: u32) -> u64 {
    // Flights scheduled from (day, slot) of `from` up to the end of day `to_day − 1`.
    let mut n = 0u64;
    for d in from.0..to_day {
        if flies(days_per_week, d) {
            n += u64::from(slots - if d == from.0 { from.1.min(slots) } else { 0 });
        }
    }
    n
}

impl<L: Scale> Engine for GroupSim<'_, L>
where
    L::Cursor: Send + Sync,
{
    fn fly_block(&mut self, b0: u32, b1: u32, ctx: &Ctx) {
        GroupSim::fly_block(self, b0, b1, ctx);
    }

    fn take_pending(&mut self, out: &mut Vec<(u32, usize, u32)>) {
        for (i, t) in self.tails.iter_mut().enumerate() {
            if let Some((d, s)) = t.pending {
                out.push((d, self.g.first_tail + i, s));
            }
        }
    }

    fn resume(&mut self, i: usize, day: u32, slot: u32, b1: u32, ctx: &Ctx) -> Option<(u32, u32)> {
        let g = self.g;
        let gt = (g.first_tail + i) as u64;
        let t = &mut self.tails[i];
        t.pending = None;
        if let Some(from) = t.grounded.take() {
            let l = lost_between(g.days_per_week, g.slots.len() as u32, from, day);
            t.acc.lost += l;
            t.lost += l;
        }
        Self::install(g, &self.law, ctx.seed, gt, t, day);
        self.fly_one(i, day, slot, b1, ctx)
    }

    fn ground(&mut self, i: usize, day: u32, slot: u32) {
        let t = &mut self.tails[i];
        t.pending = None;
        t.grounded = Some((day, slot));
    }

    fn year_end(&mut self, day_end: u32, y: &mut YearTotals, sohs: &mut Vec<f64>) {
        let g = self.g;
        for t in self.tails.iter_mut() {
            if t.active {
                book(t, g.battery.voltage_v());
                sohs.push(t.life.soh());
            }
            if let Some(from) = t.grounded {
                let l = lost_between(g.days_per_week, g.slots.len() as u32, from, day_end + 1);
                t.acc.lost += l;
                t.lost += l;
                t.grounded = Some((day_end + 1, 0));
            }
            let a = std::mem::take(&mut t.acc);
            y.flights += a.flights;
            y.lost += a.lost;
            y.replacements += a.replacements;
            y.duration_s += a.duration_s;
            y.distance_m += a.distance_m;
            y.energy_j += a.energy_j;
            y.orders_usd += a.retirements as f64 * g_price(g);
        }
    }

    fn sohs(&self, out: &mut Vec<f64>) {
        out.extend(self.tails.iter().filter(|t| t.active).map(|t| t.life.soh()));
    }

    fn fault(&self) -> bool {
        self.tails.iter().any(|t| t.fault)
    }

    fn runaway(&self) -> Option<&str> {
        self.tails
            .iter()
            .position(|t| t.runaway)
            .map(|i| self.names[i].as_str())
    }

    fn finish(&mut self) -> (Vec<PackRow>, Vec<TailRow>, f64) {
        let g = self.g;
        let eol = g.battery.eol_soh();
        let mut packs = Vec::new();
        let mut tails = Vec::with_capacity(self.tails.len());
        let mut residual_frac = 0.0;
        for (t, name) in self.tails.iter_mut().zip(&self.names) {
            packs.append(&mut t.packs);
            let soh = t.life.soh();
            if t.active {
                packs.push(PackRow {
                    pack: format!("{name}#{}", t.ordinal),
                    tail: name.clone(),
                    installed_day: t.installed,
                    retired_day: None,
                    flights: t.life.cycles(),
                    end_reason: "in-service",
                    final_soh: soh,
                });
                residual_frac += ((soh - eol) / (1.0 - eol)).max(0.0);
            }
            tails.push(TailRow {
                tail: name.clone(),
                group: g.name.clone(),
                flights: t.flights,
                flights_lost: t.lost,
                replacements: t.replacements,
                final_soh: soh,
            });
        }
        (packs, tails, residual_frac)
    }
}

/// Price of the group's pack type is stored on the plan; the group carries its type index.
fn g_price(g: &GroupPlan) -> f64 {
    g.price_usd
}

fn engine<'p>(g: &'p GroupPlan, seed: u64) -> Box<dyn Engine + 'p> {
    with_law!(g.fade, |law| Box::new(GroupSim::new(g, law, seed)))
}

fn quantiles(v: &mut [f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let med = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (med, v[0], v[n - 1])
}

/// Runs a validated plan.
pub(crate) fn run(plan: &Plan) -> Result<FleetReport, Error> {
    run_capped(plan, MAX_PACKS)
}

/// [`run`] with another pack-row bound (tests).
pub(crate) fn run_capped(plan: &Plan, max_packs: usize) -> Result<FleetReport, Error> {
    let days = plan.days;
    let sq: Vec<f64> = (0..=days)
        .map(|d| {
            if d == 0 {
                0.0
            } else {
                (f64::from(d)).sqrt() - (f64::from(d - 1)).sqrt()
            }
        })
        .collect();
    let ctx = Ctx {
        seed: plan.seed,
        sq: &sq,
        instant: plan.spares.is_none(),
        max_packs_per_tail: (max_packs / plan.tails.max(1)).max(1),
    };
    let mut engines: Vec<Box<dyn Engine>> =
        plan.groups.iter().map(|g| engine(g, plan.seed)).collect();
    // Fleet tail index → (group, local index).
    let group_of = |gt: usize| -> (usize, usize) {
        let gi = plan
            .groups
            .partition_point(|g| g.first_tail <= gt)
            .saturating_sub(1);
        (gi, gt - plan.groups[gi].first_tail)
    };
    let ntypes = plan.types.len();
    let (initial, lead) = plan.spares.unwrap_or((0, 0));
    let mut shelf: Vec<u64> = vec![u64::from(initial); ntypes];
    let mut arrivals: VecDeque<(u32, usize)> = VecDeque::new();
    let mut grounded: Vec<VecDeque<usize>> = vec![VecDeque::new(); ntypes];
    let mut pending: Vec<(u32, usize, u32)> = Vec::new();
    let mut years: Vec<YearRow> = Vec::new();
    let mut soh_samples = Vec::new();
    let mut shelf_samples = Vec::new();
    let mut sohs: Vec<f64> = Vec::new();
    let type_names: Vec<String> = plan.types.iter().map(|t| t.name.clone()).collect();
    let mut tot = YearTotals::default();
    // Year 1 buys one pack per tail and the initial spares of every pack type.
    let mut initial_usd: f64 = plan
        .groups
        .iter()
        .map(|g| f64::from(g.tails) * g.price_usd)
        .sum();
    if plan.spares.is_some() {
        initial_usd += f64::from(initial) * plan.types.iter().map(|t| t.price_usd).sum::<f64>();
    }
    let c = &plan.cost;
    let mut b0 = 1u32;
    while b0 <= days {
        let b1 = (b0 + BLOCK_DAYS - 1).min(days);
        for e in engines.iter_mut() {
            e.fly_block(b0, b1, &ctx);
        }
        if !ctx.instant {
            pending.clear();
            for e in engines.iter_mut() {
                e.take_pending(&mut pending);
            }
            let mut heap: BinaryHeap<Reverse<(u32, usize, u32)>> =
                pending.drain(..).map(Reverse).collect();
            loop {
                let next_arrival = arrivals.front().copied().filter(|a| a.0 <= b1);
                let next_req = heap.peek().map(|r| r.0);
                let take_arrival = match (next_arrival, next_req) {
                    (Some(a), Some(r)) => a.0 <= r.0,
                    (Some(_), None) => true,
                    (None, Some(_)) => false,
                    (None, None) => break,
                };
                if take_arrival {
                    let (day, ty) = arrivals.pop_front().unwrap_or((0, 0));
                    if let Some(gt) = grounded[ty].pop_front() {
                        let (gi, i) = group_of(gt);
                        if let Some((d, s)) = engines[gi].resume(i, day, 0, b1, &ctx) {
                            heap.push(Reverse((d, gt, s)));
                        }
                    } else {
                        shelf[ty] += 1;
                    }
                } else if let Some(Reverse((d, gt, s))) = heap.pop() {
                    let (gi, i) = group_of(gt);
                    let ty = plan.groups[gi].pack_type;
                    if lead == 0 {
                        shelf[ty] += 1;
                    } else {
                        arrivals.push_back((d + lead, ty));
                    }
                    if shelf[ty] > 0 {
                        shelf[ty] -= 1;
                        if let Some((d2, s2)) = engines[gi].resume(i, d, s, b1, &ctx) {
                            heap.push(Reverse((d2, gt, s2)));
                        }
                    } else {
                        engines[gi].ground(i, d, s);
                        grounded[ty].push_back(gt);
                    }
                }
            }
            for (ty, name) in type_names.iter().enumerate() {
                shelf_samples.push(ShelfSample {
                    pack_type: name.clone(),
                    day: b1,
                    packs: shelf[ty],
                });
            }
        }
        for (g, e) in plan.groups.iter().zip(&engines) {
            sohs.clear();
            e.sohs(&mut sohs);
            let (median_soh, min_soh, max_soh) = quantiles(&mut sohs);
            soh_samples.push(SohSample {
                group: g.name.clone(),
                day: b1,
                median_soh,
                min_soh,
                max_soh,
            });
        }
        if let Some(tail) = engines.iter().find_map(|e| e.runaway()) {
            return Err(Error::Invalid {
                field: "fleet".into(),
                message: format!(
                    "tail {tail} retired more than {} packs by day {b1}: refused (at most \
                     {max_packs} pack rows per fleet; the fade laws wear a pack out within a \
                     few flights)",
                    ctx.max_packs_per_tail
                ),
            });
        }
        if b1.is_multiple_of(365) || b1 == days {
            let mut y = YearTotals::default();
            sohs.clear();
            for e in engines.iter_mut() {
                e.year_end(b1, &mut y, &mut sohs);
            }
            let year = b1.div_ceil(365);
            let n = sohs.len();
            let (mean, min) = if n == 0 {
                (0.0, 0.0)
            } else {
                (
                    sohs.iter().sum::<f64>() / n as f64,
                    sohs.iter().copied().fold(f64::INFINITY, f64::min),
                )
            };
            let energy_kwh = y.energy_j / J_PER_KWH / c.charge_efficiency;
            let cost = y.orders_usd
                + if year == 1 { initial_usd } else { 0.0 }
                + y.replacements as f64 * c.swap_usd
                + energy_kwh * c.energy_usd_per_kwh
                + y.duration_s / 3600.0 * c.hourly_usd;
            years.push(YearRow {
                year,
                flights: y.flights,
                flights_lost: y.lost,
                distance_km: y.distance_m / 1000.0,
                replacements: y.replacements,
                mean_soh_end: mean,
                min_soh_end: min,
                cost_usd: cost,
            });
            tot.flights += y.flights;
            tot.lost += y.lost;
            tot.replacements += y.replacements;
            tot.duration_s += y.duration_s;
            tot.distance_m += y.distance_m;
            tot.energy_j += y.energy_j;
            tot.orders_usd += y.orders_usd;
        }
        b0 = b1 + 1;
    }
    if engines.iter().any(|e| e.fault()) {
        return Err(Error::Internal(
            "a new pack could not fly its first flight".into(),
        ));
    }
    let mut packs = Vec::new();
    let mut tails = Vec::with_capacity(plan.tails);
    let mut residual = 0.0;
    let enveloped = plan.fades.iter().any(|f| f.envelope.is_some());
    let (mut pack_samples, mut leg_samples) = (Vec::new(), Vec::new());
    for (g, e) in plan.groups.iter().zip(engines.iter_mut()) {
        let (p, t, frac) = e.finish();
        if enveloped && plan.fades[g.fade_index].envelope.is_some() {
            pack_samples.extend(p.iter().map(|p| EnvelopeSample {
                fade: g.fade_index,
                flights: Some(p.flights as f64),
                c_rate: None,
                first_dod: None,
            }));
            leg_samples.extend(g.legs.iter().map(|l| EnvelopeSample {
                fade: g.fade_index,
                flights: None,
                c_rate: Some(l.c_rate()),
                first_dod: Some(l.first_dod(g.battery.capacity_c())),
            }));
        }
        packs.extend(p);
        tails.extend(t);
        residual += frac * g.price_usd;
    }
    for &(_, ty) in &arrivals {
        residual += plan.types[ty].price_usd;
    }
    for (ty, &n) in shelf.iter().enumerate() {
        residual += n as f64 * plan.types[ty].price_usd;
    }
    let retired: Vec<&PackRow> = packs.iter().filter(|p| p.retired_day.is_some()).collect();
    let (mean_flights, mean_days) = if retired.is_empty() {
        (0.0, 0.0)
    } else {
        let n = retired.len() as f64;
        (
            retired.iter().map(|p| p.flights as f64).sum::<f64>() / n,
            retired
                .iter()
                .map(|p| f64::from(p.retired_day.unwrap_or(0) - p.installed_day))
                .sum::<f64>()
                / n,
        )
    };
    let mut per_quarter = vec![0u64; (days as usize).div_ceil(365) * 4];
    for p in packs.iter().filter(|p| !p.pack.ends_with("#1")) {
        let q = ((p.installed_day - 1) as usize * 4) / 365;
        if let Some(x) = per_quarter.get_mut(q) {
            *x += 1;
        }
    }
    let energy_kwh = tot.energy_j / J_PER_KWH / c.charge_efficiency;
    let retirements = retired.len() as u64;
    let initial_spares = if plan.spares.is_some() {
        u64::from(initial) * ntypes as u64
    } else {
        0
    };
    let split = CostSplit {
        battery_usd: tot.orders_usd + initial_usd,
        energy_usd: energy_kwh * c.energy_usd_per_kwh,
        time_usd: tot.duration_s / 3600.0 * c.hourly_usd,
        swaps_usd: tot.replacements as f64 * c.swap_usd,
        residual_value_usd: residual,
    };
    let cost = split.battery_usd + split.energy_usd + split.time_usd + split.swaps_usd;
    let distance_km = tot.distance_m / 1000.0;
    let summary = Summary {
        tails: plan.tails as u64,
        days,
        flights: tot.flights,
        flights_lost: tot.lost,
        distance_km,
        flight_hours: tot.duration_s / 3600.0,
        packs_bought: plan.tails as u64 + initial_spares + retirements,
        replacements: tot.replacements,
        energy_kwh,
        cost_usd: cost,
        residual_value_usd: residual,
        cost_per_km_usd: if distance_km > 0.0 {
            (cost - residual) / distance_km
        } else {
            0.0
        },
        mean_pack_flights: mean_flights,
        mean_pack_days: mean_days,
    };
    Ok(FleetReport {
        summary,
        cost_split: split,
        per_year: years,
        packs,
        tails,
        soh_samples,
        shelf_samples,
        replacements_per_quarter: per_quarter,
        warnings: envelope_warnings_of(&plan.fades, "packs", &pack_samples)
            .into_iter()
            .chain(envelope_warnings_of(
                &plan.fades,
                "group routes",
                &leg_samples,
            ))
            .collect(),
    })
}

//! The fleet simulator: the rules of the [crate docs](crate), run in blocks of
//! [`BLOCK_DAYS`] days.
//!
//! In each block every tail flies in parallel (rayon over chunks of tails whose packs fly side by
//! side) until the end of the block or its first retirement. Then, with `[spares]`, one
//! sequential event loop resolves the pool of the block in `(day, arrival before retirement,
//! tail)` order: an arrival goes to the first grounded tail of its pack type (else to the
//! shelf); a retirement orders a pack and takes one from the shelf or grounds the tail; a tail
//! that gets a pack flies on, sequentially, to the end of the block or its next retirement
//! (whose key is never earlier than the one just resolved). Flights before a retirement do not
//! depend on the pool, so this equals flying the whole fleet in rule order. A new pack that
//! provably flies to the end of the block without a stop
//! ([`ea_model::lifetime::packs::surely_flies`]) has no event in the loop: it is flown after
//! it, side by side with the others given in the block. Without `[spares]`
//! a retirement installs a new pack at once, inside the parallel phase.
//!
//! How the packs of a group fly is one of two stores behind the same rules (`GroupSim`):
//!
//! - a group whose routes are all nominal-voltage fixed legs (segment routes without a `[pack]`
//!   included: every flight draws the same charge) flies its packs in the vector
//!   lanes of [`ea_model::lifetime::packs`]: one table of the nominal law's unit decrements
//!   for all packs, [`PACK_LANES`] packs per vector pass. With jumps (the default engine) the
//!   tails are regrouped by their packs' calendar age at the start of every block, so that the
//!   packs of a chunk are of about one age: a chunk jumps only as far as its youngest pack's
//!   step control allows (≈ √age days), so one fresh pack held its 15 neighbours to short
//!   jumps. A pack moves with its whole state, and every jump still holds every lane it
//!   carries to the step control and the stop bound of `packs`: the regrouping changes which
//!   days are jumped, not the error bound (the jumping runs stay within ±1 flight per pack of
//!   the exact engine, tested by `tests/golden.rs`'s `assert_jumps_agree` on fleets whose
//!   packs are regrouped every block); `--exact` keeps every tail in its own lane;
//! - any other group (voltage-aware legs, segment routes of a pack, and every group of a fleet whose
//!   spares age on the shelf, since a lane's pack starts new) steps one [`Life`] per tail,
//!   [`LANES`] tails interleaved flight by flight so that their dependent chains overlap.
//!
//! Both fly a pack with factor `f` as [`Life::step`] with a [`Factored`] cursor, so they agree
//! bit for bit on every pack (a test runs the lanes' fleets through both).
//!
//! Determinism: every tail's state depends only on its own flights and on the pool decisions,
//! which are taken sequentially in a fixed order; pack variation is keyed by (seed, draw, tail,
//! pack ordinal) ([`pack_normal`]); sums are reduced in tail order. The result does not depend on the thread count.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use ea_model::fade::{Factored, FadeLaw};
use ea_model::lifetime::packs::{
    self, DaySchedule, LaneKernel, PACK_LANES, PackChunk, Start, UnitTable, flies,
};
use ea_model::lifetime::{Life, Step, StopReason};
use ea_model::mission::{AnyMission, NominalLeg};
use ea_model::uncertainty::{DrawRng, StreamKey};
use ea_model::with_law;
use ea_sweep::montecarlo::{Progress, Silent};
use ea_sweep::study::{EnvelopeSample, envelope_warnings_of};
use rayon::prelude::*;

use crate::Error;
use crate::report::{
    CostSplit, FleetReport, GroupRow, PackRow, RouteRow, ShelfSample, SohSample, Summary, TailRow,
    YearRow,
};
use crate::spec::{GroupPlan, Plan, RouteMission};

/// Days per block: a year is five blocks.
pub const BLOCK_DAYS: u32 = 73;
/// Tails interleaved in one lane group of the [`Life`] store.
pub const LANES: usize = 32;
/// Most pack rows one simulation keeps (≈ 120 bytes each; refused beyond: a runaway fade law).
/// Shared evenly among the tails: a tail that retires more than `MAX_PACKS / tails` packs stops
/// the run with an error.
pub const MAX_PACKS: usize = 5_000_000;
/// Most flights one pack of a vector-lane group can fly in the whole run (`flying days ×
/// flights a day`): the unit table holds two `f64` per flight, the unit and the running sum
/// (≤ 64 MB, and only as far as the longest pack life so far). A longer schedule flies its
/// packs in the [`Life`] store instead.
pub const MAX_LANE_FLIGHTS: usize = 1 << 22;

const J_PER_KWH: f64 = 3.6e6;

/// The standard normal draw of the pack at `key` (`tail` in fleet order from 0, `pack` the
/// ordinal on that tail from 1 = the initial pack, `draw` the Monte Carlo draw, 0 for a plain
/// simulation) under `seed`: the first normal of the counter-based stream
/// [`DrawRng::new`]`(seed, key)` (ChaCha8 keyed by seed, tail and pack, the draw as the
/// stream; Box–Muller), so the same pack gets the same draw whatever the thread count or the
/// order of evaluation. The scenario sampler of a draw takes the stream of `pack = 0`, so a
/// pack's draw never reuses its numbers.
pub fn pack_normal(seed: u64, key: StreamKey) -> f64 {
    DrawRng::new(seed, key).standard_normal()
}

/// The factor on every α of pack `ordinal` of the group's local tail `i`: `exp(σ z)` with `z`
/// keyed by the tail's place in the whole fleet (`tail_offset` included, at most 2³² − 1 by
/// validation); 1 without spread. The tail's learned pack ([`GroupPlan::learned_ordinal`],
/// `fleet update`) takes its learned factor over [`GroupPlan::learned_scale`] instead.
pub(crate) fn pack_factor(g: &GroupPlan, keys: &Keys, i: usize, ordinal: u32) -> f64 {
    if ordinal == g.learned_ordinal.get(i).copied().unwrap_or(1)
        && let Some(first) = g.first_pack.get(i)
        && let Some(f) = first.factor(keys, g.key_first_tail + i as u64, ordinal)
    {
        return f / g.learned_scale;
    }
    if g.alpha_spread > 0.0 {
        let tail = u32::try_from(g.key_first_tail + i as u64).unwrap_or(u32::MAX);
        let key = StreamKey {
            draw: keys.draw,
            tail,
            pack: ordinal,
        };
        (g.alpha_spread * pack_normal(keys.seed, key)).exp()
    } else {
        1.0
    }
}

/// What keys the pack-to-pack variation of a run: the seed and the Monte Carlo draw.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Keys {
    pub seed: u64,
    pub draw: u64,
}

/// What the rules keep of a tail, beside its pack (which the store holds).
#[derive(Debug, Clone, Default)]
struct Meta {
    /// A pack is installed and flying (not retired, not grounded).
    active: bool,
    installed: u32,
    ordinal: u32,
    /// Retired at `(day, slot)`, waiting for the pool.
    pending: Option<(u32, u32)>,
    /// Grounded; flights are lost from `(day, slot)` on.
    grounded: Option<(u32, u32)>,
    /// The fraction of its capacity the pack in service lost on the shelf before it was
    /// installed (0 for a pack that never waited, and without shelf fade).
    shelf_loss: f64,
    /// The running year's totals of this tail (`orders_usd` is priced at the year's end).
    acc: YearTotals,
    flights: u64,
    lost: u64,
    replacements: u64,
    packs: Vec<PackRow>,
    /// Flights flown per leg of the group (empty for a group of one leg: all on leg 0).
    per_leg: Vec<u64>,
    /// A new pack could not fly its first flight.
    fault: bool,
    /// More retired packs than [`Ctx::max_packs_per_tail`]: the tail stops (and the run fails).
    runaway: bool,
}

/// Shared, read-only context of a run.
struct Ctx {
    keys: Keys,
    instant: bool,
    /// [`MAX_PACKS`] shared among the tails: the bound on pack rows held in memory.
    max_packs_per_tail: usize,
}

/// One tail's pack as the rules see it, whichever store holds it.
trait Pack {
    /// Flights flown by the pack.
    fn cycles(&self) -> u64;
    /// Its state of health.
    fn soh(&self) -> f64;
    /// Moves its flights, hours, distance and energy since the last booking into `m`.
    fn book(&mut self, g: &GroupPlan, m: &mut Meta);
    /// Replaces it by a fresh pack with `factor` on every α.
    fn renew(&mut self, g: &GroupPlan, factor: f64);
    /// Takes the fraction `x` of its initial capacity off it (shelf fade before installation).
    fn age(&mut self, x: f64);
}

fn end_reason(r: StopReason) -> &'static str {
    match r {
        StopReason::EndOfLife => "eol",
        StopReason::VoltageCutoff { .. } => "voltage-cutoff",
        _ => "dod-limit",
    }
}

/// Installs a new pack on local tail `i` at `day`, which lost the fraction `shelf_loss` of
/// its capacity on the shelf (rule 3).
fn install(
    g: &GroupPlan,
    keys: &Keys,
    (i, day): (usize, u32),
    m: &mut Meta,
    pack: &mut impl Pack,
    shelf_loss: f64,
) {
    m.ordinal += 1;
    pack.renew(g, pack_factor(g, keys, i, m.ordinal));
    if shelf_loss > 0.0 {
        pack.age(shelf_loss);
    }
    m.shelf_loss = shelf_loss;
    m.installed = day;
    m.active = true;
    m.acc.replacements += 1;
    m.replacements += 1;
}

/// The pack of local tail `i` (named `name`) stopped for `reason` before the flight in `slot`
/// of `day`: it is booked and retired; with instant replacement a new pack is installed (true:
/// the caller flies the slot with it), otherwise the tail waits for the pool.
#[allow(clippy::too_many_arguments)]
fn stop(
    g: &GroupPlan,
    ctx: &Ctx,
    i: usize,
    name: &str,
    m: &mut Meta,
    pack: &mut impl Pack,
    (day, slot): (u32, u32),
    reason: StopReason,
) -> bool {
    m.active = false;
    if reason == StopReason::Infeasible && m.shelf_loss == 0.0 {
        // Only a new pack can stop before its first flight, and every new pack flies its first
        // flight (checked when the fleet was validated): the run fails. A pack aged on the
        // shelf may not: it retires unflown (`dod-limit`).
        m.fault = true;
        return false;
    }
    pack.book(g, m);
    m.acc.retirements += 1;
    m.packs.push(PackRow {
        pack: format!("{name}#{}", m.ordinal),
        tail: name.to_string(),
        installed_day: m.installed,
        retired_day: Some(day),
        flights: pack.cycles(),
        end_reason: end_reason(reason),
        final_soh: pack.soh(),
        installed_soh: 1.0 - m.shelf_loss,
    });
    if m.packs.len() >= ctx.max_packs_per_tail {
        m.runaway = true;
        return false;
    }
    if ctx.instant {
        m.acc.orders += 1;
        install(g, &ctx.keys, (i, day), m, pack, 0.0);
        true
    } else {
        m.pending = Some((day, slot));
        false
    }
}

/// How a group's packs are held and flown.
trait Store: Send {
    /// The pack of local tail `i`.
    fn pack(&mut self, i: usize) -> impl Pack + '_;
    /// Its state of health.
    fn soh(&self, i: usize) -> f64;
    /// Flights flown by it.
    fn cycles(&self, i: usize) -> u64;
    /// Parallel phase: every active tail flies days `b0..=b1` until its first retirement.
    fn fly_block(
        &mut self,
        g: &GroupPlan,
        metas: &mut [Meta],
        names: &[String],
        ctx: &Ctx,
        b: (u32, u32),
    );
    /// Whether local tail `i`, just given a pack at `(day, slot)`, surely flies to the end of
    /// day `b1` without a stop; if so it is kept for [`Store::fly_deferred`] instead of being
    /// flown now.
    fn defer(&mut self, _i: usize, _from: (u32, u32), _b1: u32) -> bool {
        false
    }
    /// Flies the tails kept by [`Store::defer`] to the end of day `b1`, side by side; `false`
    /// if one of them stopped after all (a bug).
    fn fly_deferred(&mut self, _b1: u32) -> bool {
        true
    }
    /// Holds no flying pack on local tail `i` (a tail not yet in service).
    fn empty(&mut self, _i: usize) {}
    /// Sequential: local tail `i` (just given a pack) flies from `(day, slot)` to the end of day
    /// `b1` or its next retirement.
    #[allow(clippy::too_many_arguments)]
    fn fly_one(
        &mut self,
        g: &GroupPlan,
        m: &mut Meta,
        name: &str,
        ctx: &Ctx,
        i: usize,
        from: (u32, u32),
        b1: u32,
    );
}

/// One group: its tails' records and its packs.
struct GroupSim<'p, S> {
    g: &'p GroupPlan,
    metas: Vec<Meta>,
    names: Vec<String>,
    store: S,
}

impl<'p, S: Store> GroupSim<'p, S> {
    /// The group at day 1: every tail with its first pack (installed by `store`), or, for a
    /// group entering service later, none yet ([`Engine::enter`]).
    fn new(g: &'p GroupPlan, store: S) -> Self {
        let n = g.tails as usize;
        let mut sim = Self::at_day_1(g, store);
        if g.start_day > 1 {
            for i in 0..n {
                sim.metas[i].active = false;
                sim.store.empty(i);
            }
        }
        sim
    }

    fn at_day_1(g: &'p GroupPlan, store: S) -> Self {
        let n = g.tails as usize;
        Self {
            g,
            metas: vec![
                Meta {
                    active: true,
                    installed: 1,
                    ordinal: 1,
                    per_leg: if g.legs.len() > 1 {
                        vec![0; g.legs.len()]
                    } else {
                        Vec::new()
                    },
                    ..Meta::default()
                };
                n
            ],
            names: (1..=n).map(|i| format!("{}-{i}", g.name)).collect(),
            store,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The vector-lane store: nominal-voltage fixed legs.
// ---------------------------------------------------------------------------------------------

/// Duration, distance and charge of one flight of a leg: what a booking multiplies the flight
/// counts by.
#[derive(Debug, Clone, Copy)]
struct LegTotals {
    duration_s: f64,
    distance_m: f64,
    charge_c: f64,
}

/// The packs of a group of nominal fixed legs, [`PACK_LANES`] tails per chunk.
///
/// Which tail flies in which lane is a permutation, kept in `pos`/`tail`: the identity when
/// every flight is flown; with jumps, the tails are regrouped by their packs' calendar age at
/// the start of every block ([`LaneStore::regroup`]), since a chunk jumps as far as its
/// youngest pack allows.
struct LaneStore<C> {
    chunks: Vec<PackChunk>,
    /// Position `chunk · PACK_LANES + lane` of each local tail.
    pos: Vec<u32>,
    /// The local tail at each position ([`NO_TAIL`] for a lane without a tail).
    tail: Vec<u32>,
    sched: DaySchedule,
    units: UnitTable<C>,
    legs: Vec<LegTotals>,
    /// Tails given a pack between the parallel passes that surely fly to the end of the block:
    /// `(local tail, day, slot)` in the order they were given it.
    deferred: Vec<(usize, u32, u32)>,
}

/// A position of [`LaneStore`] that holds no tail (the last chunk's spare lanes).
const NO_TAIL: u32 = u32::MAX;

/// The pack in lane `lane` of `chunk`.
struct LanePack<'a> {
    chunk: &'a mut PackChunk,
    lane: usize,
    legs: &'a [LegTotals],
}

impl Pack for LanePack<'_> {
    fn cycles(&self) -> u64 {
        self.chunk.cycles(self.lane)
    }
    fn soh(&self) -> f64 {
        self.chunk.soh(self.lane)
    }
    fn book(&mut self, g: &GroupPlan, m: &mut Meta) {
        let v = g.battery.voltage_v();
        for (j, leg) in self.legs.iter().enumerate() {
            let n = u64::from(self.chunk.take_flights(self.lane, j));
            let x = n as f64;
            m.acc.flights += n;
            m.flights += n;
            if let Some(c) = m.per_leg.get_mut(j) {
                *c += n;
            }
            m.acc.duration_s += x * leg.duration_s;
            m.acc.distance_m += x * leg.distance_m;
            m.acc.energy_j += x * leg.charge_c * v;
        }
    }
    fn renew(&mut self, _g: &GroupPlan, factor: f64) {
        self.chunk.install(self.lane, factor);
    }
    fn age(&mut self, _x: f64) {
        // Never called: a fleet whose spares age on the shelf flies its packs in the Life store
        // (`nominal_legs`), since a lane's pack starts new.
        debug_assert!(false, "a vector lane cannot install a shelf-aged pack");
    }
}

/// [`stop`] for the pack in lane `lane` of `chunk` (local tail `i`, named `name`): the lane is
/// emptied unless a new pack was installed in it.
fn lane_stop(
    g: &GroupPlan,
    ctx: &Ctx,
    (i, name): (usize, &str),
    m: &mut Meta,
    (chunk, lane, legs): (&mut PackChunk, usize, &[LegTotals]),
    at: (u32, u32),
    reason: StopReason,
) {
    let mut pack = LanePack {
        chunk: &mut *chunk,
        lane,
        legs,
    };
    if !stop(g, ctx, i, name, m, &mut pack, at, reason) {
        chunk.retire(lane);
    }
}

impl<C: ea_model::fade::FadeCursor + Send + Sync> LaneStore<C> {
    /// The store of `g` (all of whose legs are `legs`) with every tail's first pack installed,
    /// jumping the stretches of days in which no pack can stop when `jumps`, reading units with
    /// `kernel`.
    fn new(
        g: &GroupPlan,
        legs: &[NominalLeg],
        cursor: C,
        (keys, days, jumps, kernel): (&Keys, u32, bool, LaneKernel),
    ) -> Self {
        let n = g.tails as usize;
        let mut chunks = vec![PackChunk::new(&g.battery, legs.len()); n.div_ceil(PACK_LANES)];
        for i in 0..n {
            chunks[i / PACK_LANES].install(i % PACK_LANES, pack_factor(g, keys, i, 1));
        }
        let slots = chunks.len() * PACK_LANES;
        Self {
            chunks,
            pos: (0..n as u32).collect(),
            tail: (0..slots as u32)
                .map(|p| if (p as usize) < n { p } else { NO_TAIL })
                .collect(),
            sched: DaySchedule::new(
                &g.battery,
                legs,
                &g.slots,
                g.days_per_week,
                g.calendar,
                days,
            )
            .with_jumps(jumps)
            .with_kernel(kernel),
            units: UnitTable::new(cursor),
            legs: legs
                .iter()
                .map(|l| LegTotals {
                    duration_s: l.duration_s(),
                    distance_m: l.leg_m(),
                    charge_c: l.charge_c(),
                })
                .collect(),
            deferred: Vec::new(),
        }
    }

    /// The chunk and lane of local tail `i`.
    #[inline]
    fn at(&self, i: usize) -> (usize, usize) {
        let p = self.pos[i] as usize;
        (p / PACK_LANES, p % PACK_LANES)
    }

    /// Regroups the tails by their packs' calendar age (oldest first, empty lanes last, ties
    /// by tail), so that the packs of a chunk are of about one age: a chunk's jump is as long
    /// as its youngest pack's step control allows (it falls as `√t` with the age `t`), and a
    /// fresh pack among old ones would hold them all to its short jumps and its days flown
    /// flight by flight. Moves every pack with its state ([`PackChunk::move_lane`], its clear
    /// horizon too), so each pack flies on as it would have; only the chunks' jump lengths
    /// change (each jump still within the step control of every lane it carries).
    fn regroup(&mut self) {
        let n = self.pos.len();
        let age = |i: usize| {
            let (c, l) = self.at(i);
            let ch = &self.chunks[c];
            if ch.is_live(l) {
                u64::from(ch.days_installed(l)) + 1
            } else {
                0
            }
        };
        // One key per tail: the age's complement above (oldest first), the tail below.
        let mut order: Vec<u64> = (0..n)
            .map(|i| ((u64::from(u32::MAX) - age(i)) << 32) | i as u64)
            .collect();
        order.sort_unstable();
        let tail_of = |key: u64| (key & u64::from(u32::MAX)) as u32;
        if order
            .iter()
            .enumerate()
            .all(|(p, &k)| self.pos[tail_of(k) as usize] == p as u32)
        {
            return;
        }
        let mut chunks: Vec<PackChunk> = self.chunks.iter().map(PackChunk::empty_like).collect();
        for (p, &k) in order.iter().enumerate() {
            let i = tail_of(k);
            let (c, l) = self.at(i as usize);
            chunks[p / PACK_LANES].move_lane(p % PACK_LANES, &self.chunks[c], l);
            self.pos[i as usize] = p as u32;
            self.tail[p] = i;
        }
        self.chunks = chunks;
    }
}

impl<C: ea_model::fade::FadeCursor + Send + Sync> Store for LaneStore<C> {
    fn pack(&mut self, i: usize) -> impl Pack + '_ {
        let (c, lane) = self.at(i);
        LanePack {
            chunk: &mut self.chunks[c],
            lane,
            legs: &self.legs,
        }
    }
    fn soh(&self, i: usize) -> f64 {
        let (c, l) = self.at(i);
        self.chunks[c].soh(l)
    }
    fn cycles(&self, i: usize) -> u64 {
        let (c, l) = self.at(i);
        self.chunks[c].cycles(l)
    }
    fn empty(&mut self, i: usize) {
        let (c, l) = self.at(i);
        self.chunks[c].retire(l);
    }

    fn fly_block(
        &mut self,
        g: &GroupPlan,
        metas: &mut [Meta],
        names: &[String],
        ctx: &Ctx,
        (b0, b1): (u32, u32),
    ) {
        if self.sched.jumps() {
            self.regroup();
        }
        let most = self
            .chunks
            .iter()
            .map(PackChunk::max_cycles)
            .max()
            .unwrap_or(0);
        self.units
            .reserve_for(&self.sched, most + self.sched.flights_in(b0, b1));
        let (sched, units, legs) = (&self.sched, &self.units, &self.legs[..]);
        // Each chunk's tails' metadata, by lane (the tails' positions are a permutation).
        let mut refs: Vec<Option<&mut Meta>> = metas.iter_mut().map(Some).collect();
        let tail = &self.tail;
        let mut by_chunk: Vec<[Option<&mut Meta>; PACK_LANES]> = (0..self.chunks.len())
            .map(|c| {
                std::array::from_fn(|l| match tail[c * PACK_LANES + l] {
                    NO_TAIL => None,
                    i => refs[i as usize].take(),
                })
            })
            .collect();
        self.chunks
            .par_iter_mut()
            .zip(by_chunk.par_iter_mut())
            .enumerate()
            .for_each(|(c, (chunk, metas))| {
                let base = c * PACK_LANES;
                let mut on_stop = |ch: &mut PackChunk, l: usize, d: u32, s: u32, r: StopReason| {
                    let i = tail[base + l] as usize;
                    let m = metas[l]
                        .as_deref_mut()
                        .expect("a live lane flies a tail's pack");
                    lane_stop(g, ctx, (i, &names[i]), m, (ch, l, legs), (d, s), r);
                };
                packs::fly_days(chunk, sched, units, b0, b1, &mut on_stop);
            });
    }

    fn defer(&mut self, i: usize, (d, s): (u32, u32), b1: u32) -> bool {
        let (c, l) = self.at(i);
        let factor = self.chunks[c].factor(l);
        let sure = packs::surely_flies(&self.sched, &self.units, factor, (d, s), b1);
        if sure {
            self.deferred.push((i, d, s));
        }
        sure
    }

    fn fly_deferred(&mut self, b1: u32) -> bool {
        let mut list = std::mem::take(&mut self.deferred);
        list.sort_by_key(|&(i, d, s)| (d, s, i));
        let (sched, units) = (&self.sched, &self.units);
        let (chunks, pos) = (&self.chunks, &self.pos);
        // Each group of PACK_LANES packs flies in a chunk of its own, in parallel; the results
        // go back to the packs' lanes afterwards.
        let flown: Vec<(PackChunk, bool)> = list
            .par_chunks(PACK_LANES)
            .map(|group| {
                let mut lanes = chunks[0].empty_like();
                let starts: Vec<Start> = group
                    .iter()
                    .enumerate()
                    .map(|(lane, &(i, day, slot))| Start {
                        lane,
                        day,
                        slot,
                        factor: {
                            let p = pos[i] as usize;
                            chunks[p / PACK_LANES].factor(p % PACK_LANES)
                        },
                    })
                    .collect();
                let mut sound = true;
                let mut on_stop = |ch: &mut PackChunk, l: usize, _: u32, _: u32, _: StopReason| {
                    sound = false;
                    ch.retire(l);
                };
                packs::fly_days_from(&mut lanes, sched, units, &starts, b1, &mut on_stop);
                (lanes, sound)
            })
            .collect();
        let mut sound = true;
        for (group, (lanes, ok)) in list.chunks(PACK_LANES).zip(&flown) {
            sound &= ok;
            for (lane, &(i, _, _)) in group.iter().enumerate() {
                let (c, l) = self.at(i);
                self.chunks[c].copy_lane(l, lanes, lane);
            }
        }
        sound
    }

    fn fly_one(
        &mut self,
        g: &GroupPlan,
        m: &mut Meta,
        name: &str,
        ctx: &Ctx,
        i: usize,
        from: (u32, u32),
        b1: u32,
    ) {
        let (c, lane) = self.at(i);
        let (sched, units, legs) = (&self.sched, &self.units, &self.legs[..]);
        let chunk = &mut self.chunks[c];
        let mut on_stop = |ch: &mut PackChunk, l: usize, d: u32, s: u32, r: StopReason| {
            lane_stop(g, ctx, (i, name), m, (ch, l, legs), (d, s), r);
        };
        packs::fly_lane(chunk, lane, sched, units, from, b1, &mut on_stop);
    }
}

// ---------------------------------------------------------------------------------------------
// The Life store: any mission.
// ---------------------------------------------------------------------------------------------

/// Totals of the present life already booked.
#[derive(Debug, Clone, Copy, Default)]
struct Snap {
    n: u64,
    t: f64,
    x: f64,
    q: f64,
}

/// One tail's pack as a [`Life`].
#[derive(Debug, Clone)]
struct LifeTail<C> {
    life: Life<Factored<C>>,
    /// End-of-day calendar steps the present pack has been through.
    dp: u32,
    snap: Snap,
}

/// The packs of a group, one [`Life`] per tail.
struct LifeStore<L: FadeLaw> {
    law: L,
    tails: Vec<LifeTail<L::Cursor>>,
    /// `√d − √(d−1)`, index `d` (0 unused).
    sq: Vec<f64>,
}

fn new_life<L: FadeLaw>(g: &GroupPlan, law: &L, factor: f64) -> Life<Factored<L::Cursor>> {
    Life::new(
        &g.battery,
        Factored {
            inner: law.cursor(),
            factor,
        },
    )
    .with_resistance(g.resistance)
}

/// A tail's [`Life`] with the law that renews it.
struct LifePack<'a, L: FadeLaw> {
    law: &'a L,
    t: &'a mut LifeTail<L::Cursor>,
}

impl<L: FadeLaw> Pack for LifePack<'_, L> {
    fn cycles(&self) -> u64 {
        self.t.life.cycles()
    }
    fn soh(&self) -> f64 {
        self.t.life.soh()
    }
    fn book(&mut self, g: &GroupPlan, m: &mut Meta) {
        let t = &mut *self.t;
        let s = t.life.summary(StopReason::CycleCap);
        let a = &mut m.acc;
        a.flights += s.cycles - t.snap.n;
        a.duration_s += s.total_duration_s - t.snap.t;
        a.distance_m += s.total_distance_m - t.snap.x;
        a.energy_j += (s.total_charge_c - t.snap.q) * g.battery.voltage_v();
        m.flights += s.cycles - t.snap.n;
        t.snap = Snap {
            n: s.cycles,
            t: s.total_duration_s,
            x: s.total_distance_m,
            q: s.total_charge_c,
        };
    }
    fn renew(&mut self, g: &GroupPlan, factor: f64) {
        self.t.life = new_life(g, self.law, factor);
        self.t.dp = 0;
        self.t.snap = Snap::default();
    }
    fn age(&mut self, x: f64) {
        self.t.life.lose_fraction(x);
    }
}

impl<L: FadeLaw + Send + Sync> LifeStore<L>
where
    L::Cursor: Send + Sync,
{
    fn new(g: &GroupPlan, law: L, keys: &Keys, days: u32) -> Self {
        let tails = (0..g.tails as usize)
            .map(|i| LifeTail {
                life: new_life(g, &law, pack_factor(g, keys, i, 1)),
                dp: 0,
                snap: Snap::default(),
            })
            .collect();
        Self {
            law,
            tails,
            sq: packs::calendar_steps(days),
        }
    }
}

/// Calendar fade at the end of a day for an active tail.
#[inline]
fn end_of_day<C: ea_model::fade::FadeCursor>(t: &mut LifeTail<C>, cal: f64, sq: &[f64]) {
    t.dp += 1;
    if cal > 0.0 {
        t.life.lose_fraction(cal * sq[t.dp as usize]);
    }
}

impl<L: FadeLaw + Send + Sync> Store for LifeStore<L>
where
    L::Cursor: Send + Sync,
{
    fn pack(&mut self, i: usize) -> impl Pack + '_ {
        LifePack {
            law: &self.law,
            t: &mut self.tails[i],
        }
    }
    fn soh(&self, i: usize) -> f64 {
        self.tails[i].life.soh()
    }
    fn cycles(&self, i: usize) -> u64 {
        self.tails[i].life.cycles()
    }

    fn fly_block(
        &mut self,
        g: &GroupPlan,
        metas: &mut [Meta],
        names: &[String],
        ctx: &Ctx,
        (b0, b1): (u32, u32),
    ) {
        let (law, sq) = (&self.law, &self.sq[..]);
        self.tails
            .par_chunks_mut(LANES)
            .zip(metas.par_chunks_mut(LANES))
            .enumerate()
            .for_each(|(c, (tails, metas))| {
                let lanes = Lanes {
                    g,
                    law,
                    ctx,
                    names: &names[c * LANES..],
                    base: c * LANES,
                    sq,
                };
                lanes.fly(tails, metas, b0, b1);
            });
    }

    fn fly_one(
        &mut self,
        g: &GroupPlan,
        m: &mut Meta,
        name: &str,
        ctx: &Ctx,
        i: usize,
        (d0, s0): (u32, u32),
        b1: u32,
    ) {
        let t = &mut self.tails[i];
        let n = g.slots.len() as u32;
        for d in d0..=b1 {
            if flies(g.days_per_week, d) {
                for s in if d == d0 { s0 } else { 0 }..n {
                    let li = g.slots[s as usize];
                    let leg = &g.legs[li];
                    if let Step::Stopped(r) = t.life.step(leg, u64::MAX) {
                        let mut pack = LifePack { law: &self.law, t };
                        stop(g, ctx, i, name, m, &mut pack, (d, s), r);
                        return;
                    }
                    count_leg(m, li);
                }
            }
            end_of_day(t, g.calendar, &self.sq);
        }
    }
}

/// One chunk of [`LANES`] tails of the [`Life`] store in the parallel phase.
struct Lanes<'a, L> {
    g: &'a GroupPlan,
    law: &'a L,
    ctx: &'a Ctx,
    names: &'a [String],
    base: usize,
    sq: &'a [f64],
}

impl<L: FadeLaw> Lanes<'_, L> {
    /// The chunk flies days `b0..=b1`, flight slot by flight slot across the lanes.
    fn fly(&self, tails: &mut [LifeTail<L::Cursor>], metas: &mut [Meta], b0: u32, b1: u32) {
        let g = self.g;
        for d in b0..=b1 {
            if flies(g.days_per_week, d) {
                for (s, &li) in g.slots.iter().enumerate() {
                    // Unswitched on the mission kind: the lanes of a nominal-voltage leg step the
                    // leg type itself, with no dispatch per flight.
                    let leg: &RouteMission = &g.legs[li];
                    match leg {
                        AnyMission::NominalLeg(l) => {
                            self.slot(tails, metas, (d, s as u32, li), l, leg)
                        }
                        other => self.slot(tails, metas, (d, s as u32, li), other, leg),
                    }
                }
            }
            for (t, m) in tails.iter_mut().zip(metas.iter()) {
                if m.active {
                    end_of_day(t, g.calendar, self.sq);
                }
            }
        }
    }

    /// Every active lane flies `mission` (the slot's leg, typed) once.
    #[inline(always)]
    fn slot<M: ea_model::lifetime::Mission>(
        &self,
        tails: &mut [LifeTail<L::Cursor>],
        metas: &mut [Meta],
        (d, s, li): (u32, u32, usize),
        mission: &M,
        leg: &RouteMission,
    ) {
        for (k, (t, m)) in tails.iter_mut().zip(metas.iter_mut()).enumerate() {
            if !m.active {
                continue;
            }
            if let Step::Stopped(r) = t.life.step(mission, u64::MAX) {
                self.stop(k, t, m, (d, s), r, leg);
            }
            if m.active {
                count_leg(m, li);
            }
        }
    }

    /// A retirement inside the lane loop (cold path): with instant replacement the new pack
    /// flies the slot.
    #[cold]
    fn stop(
        &self,
        k: usize,
        t: &mut LifeTail<L::Cursor>,
        m: &mut Meta,
        at: (u32, u32),
        r: StopReason,
        leg: &RouteMission,
    ) {
        let (g, ctx, i, name) = (self.g, self.ctx, self.base + k, &self.names[k]);
        let mut pack = LifePack { law: self.law, t };
        if stop(g, ctx, i, name, m, &mut pack, at, r)
            && let Step::Stopped(r) = pack.t.life.step(leg, u64::MAX)
        {
            stop(g, ctx, i, name, m, &mut pack, at, r);
        }
    }
}

/// One more flight of the tail of `m` on leg `li` (groups of several legs only).
#[inline(always)]
fn count_leg(m: &mut Meta, li: usize) {
    if let Some(c) = m.per_leg.get_mut(li) {
        *c += 1;
    }
}

// ---------------------------------------------------------------------------------------------
// The rules of a group, whichever the store.
// ---------------------------------------------------------------------------------------------

/// What the driver needs from a group, whatever its fade law and store.
trait Engine: Send {
    /// The group's tails enter service at `day` with their first packs.
    fn enter(&mut self, day: u32, ctx: &Ctx);
    fn fly_block(&mut self, b0: u32, b1: u32, ctx: &Ctx);
    fn take_pending(&mut self, out: &mut Vec<(u32, usize, u32)>);
    /// Installs a new pack, which lost the fraction `shelf_loss` of its capacity on the shelf,
    /// on local tail `i` at `(day, slot)` (ending a grounding) and flies it to the end of `b1`;
    /// returns its next retirement.
    fn resume(
        &mut self,
        at: (usize, u32, u32),
        shelf_loss: f64,
        b1: u32,
        ctx: &Ctx,
    ) -> Option<(u32, u32)>;
    fn ground(&mut self, i: usize, day: u32, slot: u32);
    /// One more pack ordered for local tail `i`.
    fn count_order(&mut self, i: usize);
    /// The local tails whose pack's forecast end of life (its fade to date extrapolated
    /// linearly in days in service to the group's SOH limit) lies within `window` days of the
    /// end of day `b1`.
    fn forecast(&self, b1: u32, window: u32, out: &mut Vec<usize>);
    /// Flies the tails whose new packs were kept back by `resume` to the end of `b1`; `false`
    /// if one of them stopped after all (a bug).
    fn fly_deferred(&mut self, b1: u32) -> bool;
    /// Books the year ending at `day_end` into `y` (the fleet's) and `gy` (the group's);
    /// appends the SOH of active tails to `sohs`.
    fn year_end(
        &mut self,
        day_end: u32,
        y: &mut YearTotals,
        gy: &mut YearTotals,
        sohs: &mut Vec<f64>,
    );
    fn sohs(&self, out: &mut Vec<f64>);
    /// How many active tails fly a pack that has flown more than `flights` flights.
    fn beyond(&self, flights: f64) -> u64;
    fn fault(&self) -> bool;
    fn runaway(&self) -> Option<&str>;
    fn finish(&mut self) -> Finished;
}

/// What a group hands to the report at the end of a run.
struct Finished {
    packs: Vec<PackRow>,
    tails: Vec<TailRow>,
    /// Σ over its packs in service of `max(0, (SOH − eol)/(1 − eol))`.
    residual_frac: f64,
    /// Flights flown per leg.
    per_leg: Vec<u64>,
}

/// Year totals: of one tail as the year runs (its `orders_usd` priced at the year's end), and
/// across tails, summed in tail order.
#[derive(Debug, Clone, Copy, Default)]
struct YearTotals {
    flights: u64,
    lost: u64,
    replacements: u64,
    retirements: u64,
    /// Packs ordered (one per retirement, or ahead of one by forecast).
    orders: u64,
    duration_s: f64,
    distance_m: f64,
    energy_j: f64,
    /// Packs ordered × price.
    orders_usd: f64,
}

impl YearTotals {
    /// Adds `o` (a tail's year, or a year) to these totals.
    fn add(&mut self, o: &YearTotals) {
        self.flights += o.flights;
        self.lost += o.lost;
        self.replacements += o.replacements;
        self.retirements += o.retirements;
        self.orders += o.orders;
        self.duration_s += o.duration_s;
        self.distance_m += o.distance_m;
        self.energy_j += o.energy_j;
        self.orders_usd += o.orders_usd;
    }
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

impl<S: Store> Engine for GroupSim<'_, S> {
    fn enter(&mut self, day: u32, ctx: &Ctx) {
        let g = self.g;
        for (i, m) in self.metas.iter_mut().enumerate() {
            self.store.pack(i).renew(g, pack_factor(g, &ctx.keys, i, 1));
            m.active = true;
            m.installed = day;
        }
    }

    fn fly_block(&mut self, b0: u32, b1: u32, ctx: &Ctx) {
        self.store
            .fly_block(self.g, &mut self.metas, &self.names, ctx, (b0, b1));
    }

    fn take_pending(&mut self, out: &mut Vec<(u32, usize, u32)>) {
        for (i, m) in self.metas.iter().enumerate() {
            if let Some((d, s)) = m.pending {
                out.push((d, self.g.first_tail + i, s));
            }
        }
    }

    fn resume(
        &mut self,
        (i, day, slot): (usize, u32, u32),
        shelf_loss: f64,
        b1: u32,
        ctx: &Ctx,
    ) -> Option<(u32, u32)> {
        let g = self.g;
        let m = &mut self.metas[i];
        m.pending = None;
        if let Some(from) = m.grounded.take() {
            let l = lost_between(g.days_per_week, g.slots.len() as u32, from, day);
            m.acc.lost += l;
            m.lost += l;
        }
        install(
            g,
            &ctx.keys,
            (i, day),
            m,
            &mut self.store.pack(i),
            shelf_loss,
        );
        if self.store.defer(i, (day, slot), b1) {
            return None;
        }
        self.store
            .fly_one(g, m, &self.names[i], ctx, i, (day, slot), b1);
        if m.runaway { None } else { m.pending }
    }

    fn fly_deferred(&mut self, b1: u32) -> bool {
        self.store.fly_deferred(b1)
    }

    fn count_order(&mut self, i: usize) {
        self.metas[i].acc.orders += 1;
    }

    fn forecast(&self, b1: u32, window: u32, out: &mut Vec<usize>) {
        let g = self.g;
        for (i, m) in self.metas.iter().enumerate().filter(|(_, m)| m.active) {
            let soh = self.store.soh(i);
            let days_in = f64::from(b1 + 1 - m.installed);
            // its loss in service (not what it lost on the shelf before)
            let loss = (1.0 - m.shelf_loss) - soh;
            if loss > 0.0 && (soh - g.soh_limit) * days_in / loss <= f64::from(window) {
                out.push(i);
            }
        }
    }

    fn ground(&mut self, i: usize, day: u32, slot: u32) {
        let m = &mut self.metas[i];
        m.pending = None;
        m.grounded = Some((day, slot));
    }

    fn year_end(
        &mut self,
        day_end: u32,
        y: &mut YearTotals,
        gy: &mut YearTotals,
        sohs: &mut Vec<f64>,
    ) {
        let g = self.g;
        let queue = if g.queue_lost > 0 {
            let from = (day_end.saturating_sub(364).max(g.start_day), 0);
            lost_between(g.days_per_week, g.queue_lost, from, day_end + 1)
        } else {
            0
        };
        for (i, m) in self.metas.iter_mut().enumerate() {
            if m.active {
                self.store.pack(i).book(g, m);
                sohs.push(self.store.soh(i));
            }
            if let Some(from) = m.grounded {
                let l = lost_between(g.days_per_week, g.slots.len() as u32, from, day_end + 1);
                m.acc.lost += l;
                m.lost += l;
                m.grounded = Some((day_end + 1, 0));
            }
            // the slots its base's chargers dropped (crate::chargers), every flying day
            m.acc.lost += queue;
            m.lost += queue;
            let mut t = std::mem::take(&mut m.acc);
            t.orders_usd = t.orders as f64 * g.price_usd;
            y.add(&t);
            gy.add(&t);
        }
    }

    fn sohs(&self, out: &mut Vec<f64>) {
        out.extend(
            self.metas
                .iter()
                .enumerate()
                .filter(|(_, m)| m.active)
                .map(|(i, _)| self.store.soh(i)),
        );
    }

    fn beyond(&self, flights: f64) -> u64 {
        self.metas
            .iter()
            .enumerate()
            .filter(|&(i, m)| m.active && self.store.cycles(i) as f64 > flights)
            .count() as u64
    }

    fn fault(&self) -> bool {
        self.metas.iter().any(|m| m.fault)
    }

    fn runaway(&self) -> Option<&str> {
        self.metas
            .iter()
            .position(|m| m.runaway)
            .map(|i| self.names[i].as_str())
    }

    fn finish(&mut self) -> Finished {
        let g = self.g;
        let eol = g.battery.eol_soh();
        let mut packs = Vec::new();
        let mut tails = Vec::with_capacity(self.metas.len());
        let mut residual_frac = 0.0;
        let mut per_leg = vec![0u64; g.legs.len()];
        for (i, (m, name)) in self.metas.iter_mut().zip(&self.names).enumerate() {
            packs.append(&mut m.packs);
            if m.per_leg.is_empty() {
                per_leg[0] += m.flights;
            } else {
                for (a, b) in per_leg.iter_mut().zip(&m.per_leg) {
                    *a += b;
                }
            }
            let soh = self.store.soh(i);
            if m.active {
                packs.push(PackRow {
                    pack: format!("{name}#{}", m.ordinal),
                    tail: name.clone(),
                    installed_day: m.installed,
                    retired_day: None,
                    flights: self.store.cycles(i),
                    end_reason: "in-service",
                    final_soh: soh,
                    installed_soh: 1.0 - m.shelf_loss,
                });
                residual_frac += ((soh - eol) / (1.0 - eol)).max(0.0);
            }
            tails.push(TailRow {
                tail: name.clone(),
                group: g.name.clone(),
                flights: m.flights,
                flights_lost: m.lost,
                replacements: m.replacements,
                final_soh: soh,
            });
        }
        Finished {
            packs,
            tails,
            residual_frac,
            per_leg,
        }
    }
}

/// The nominal fixed legs of `g`, when every route it flies is one (a segment route at nominal
/// voltage is one: [`ea_model::mission::Segments::nominal_leg`]), its packs' longest
/// possible life fits the unit table and they start new (no shelf fade: a lane's pack starts
/// at SOH 1).
fn nominal_legs(g: &GroupPlan, plan: &Plan) -> Option<Vec<NominalLeg>> {
    let days = plan.days;
    if plan.shelf_fade_per_year > 0.0 {
        return None;
    }
    let flying = (1..=days).filter(|&d| flies(g.days_per_week, d)).count();
    if flying.saturating_mul(g.slots.len()) > MAX_LANE_FLIGHTS {
        return None;
    }
    g.legs
        .iter()
        .map(|l| match l {
            AnyMission::NominalLeg(l) => Some(*l),
            // A segment route at nominal voltage is a nominal leg, bit for bit.
            AnyMission::Segments(m) => m.nominal_leg(),
            _ => None,
        })
        .collect()
}

/// Whether group `g` flies its packs in the vector lanes (else in the [`Life`] store).
pub(crate) fn flies_in_lanes(g: &GroupPlan, plan: &Plan) -> bool {
    nominal_legs(g, plan).is_some()
}

/// The engine of group `g`: vector lanes for nominal fixed legs, [`Life`]s otherwise (or
/// always, with `lives`).
fn engine<'p>(g: &'p GroupPlan, plan: &Plan, lives: bool) -> Box<dyn Engine + 'p> {
    let (keys, days) = (&plan.keys, plan.days);
    with_law!(
        g.fade,
        |law| match nominal_legs(g, plan).filter(|_| !lives) {
            Some(legs) => Box::new(GroupSim::new(
                g,
                LaneStore::new(
                    g,
                    &legs,
                    law.cursor(),
                    (keys, days, plan.jumps, plan.lane_kernel)
                )
            )) as Box<dyn Engine + 'p>,
            None => Box::new(GroupSim::new(g, LifeStore::new(g, law, keys, days))),
        }
    )
}

/// The discount factor `(1 + r)^−t` of `t` years at rate `r` per year.
fn discount(r: f64, t: f64) -> f64 {
    (1.0 + r).powf(-t)
}

/// Median, minimum and maximum of `v` (in O(n): selection, not a sort).
fn quantiles(v: &mut [f64]) -> (f64, f64, f64) {
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    let (lo, &mut upper, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let med = if n % 2 == 1 {
        upper
    } else {
        let lower = lo.iter().copied().max_by(f64::total_cmp).unwrap_or(upper);
        0.5 * (lower + upper)
    };
    let min = v.iter().copied().min_by(f64::total_cmp).unwrap_or(med);
    let max = v.iter().copied().max_by(f64::total_cmp).unwrap_or(med);
    (med, min, max)
}

/// Runs a validated plan.
pub(crate) fn run(plan: &Plan) -> Result<FleetReport, Error> {
    #[cfg(test)]
    RUNS.with(|n| n.set(n.get() + 1));
    run_capped(plan, MAX_PACKS, false, &Silent)
}

#[cfg(test)]
thread_local! {
    /// The runs of [`run`] on this thread (tests count the work of a command).
    pub(crate) static RUNS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// [`run`] with another pack-row bound (tests), with every group in the [`Life`] store when
/// `lives` (tests of the vector lanes against it), reporting the days done to `progress` after
/// every block (and stopping with [`ea_sweep::Error::Interrupted`] when it is cancelled).
pub(crate) fn run_capped(
    plan: &Plan,
    max_packs: usize,
    lives: bool,
    progress: &dyn Progress,
) -> Result<FleetReport, Error> {
    let (mut engines, pool, book) = drive(plan, max_packs, lives, progress, false)?;
    Ok(report(plan, &mut engines, &pool, book))
}

/// What a run with an unlimited spares pool says about the pool it needed
/// ([`spares_need`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SparesNeed {
    /// Flights lost in that run (by the chargers' queue: an unlimited pool grounds no tail).
    pub flights_lost: u64,
    /// The fewest initial spares per pack type with which no retirement of the run meets an
    /// empty shelf: over the pack types, the largest excess of the retirements so far over
    /// the packs put on the shelf before each one (`max_k (D_k − A_k)`, 0 at least).
    pub spares: u64,
}

/// The run of `plan` (which has `[spares]` and no shelf fade) with a pool that never runs
/// out: a retirement on an empty shelf takes a pack that has waited since day 1, as an
/// initial spare does. Its pool events are those of the run with `S` initial spares up to
/// the first retirement that meets an empty shelf there (the shelf's count decides nothing
/// else: without shelf fade a pack's wait does not age it, an arrival goes to the shelf when
/// no tail is grounded, and orders, forecasts and the yearly cap depend on the retirements
/// only), and a grounded tail loses at least the flight it stopped before. So the run with
/// `S` spares loses no flight exactly when this one loses none and `S ≥`
/// [`SparesNeed::spares`] (`montecarlo::spares_for`).
pub(crate) fn spares_need(plan: &Plan) -> Result<SparesNeed, Error> {
    debug_assert!(plan.spares.is_some() && plan.shelf_fade_per_year == 0.0);
    let (_, pool, book) = drive(plan, MAX_PACKS, false, &Silent, true)?;
    Ok(SparesNeed {
        flights_lost: book.tot.lost,
        spares: pool.need.iter().copied().max().unwrap_or(0),
    })
}

/// The run itself ([`run_capped`]), with a pool that never runs out when `unlimited`
/// ([`spares_need`]): the groups' engines, the pool and the books at the end.
#[allow(clippy::type_complexity)]
fn drive<'p>(
    plan: &'p Plan,
    max_packs: usize,
    lives: bool,
    progress: &dyn Progress,
    unlimited: bool,
) -> Result<(Vec<Box<dyn Engine + 'p>>, Pool, Book), Error> {
    let days = plan.days;
    let ctx = Ctx {
        keys: plan.keys,
        instant: plan.spares.is_none(),
        max_packs_per_tail: (max_packs / plan.tails.max(1)).max(1),
    };
    let mut engines: Vec<Box<dyn Engine + 'p>> =
        plan.groups.iter().map(|g| engine(g, plan, lives)).collect();
    let mut pool = Pool::new(plan);
    pool.unlimited = unlimited;
    let mut book = Book::new(plan);
    let mut b0 = 1u32;
    while b0 <= days {
        let b1 = (b0 + BLOCK_DAYS - 1).min(days);
        if !ctx.instant && b0 > 1 && (b0 - 1).is_multiple_of(365) {
            pool.new_year(&mut engines, b0);
        }
        for (g, e) in plan.groups.iter().zip(engines.iter_mut()) {
            // a year starts a block (365 = 5 blocks): a group enters at a block's start
            if g.start_day > 1 && g.start_day == b0 {
                e.enter(b0, &ctx);
            }
            e.fly_block(b0, b1, &ctx);
        }
        if !ctx.instant {
            pool.resolve(plan, &mut engines, b1, &ctx)?;
            if let Some(margin) = plan.forecast_margin
                && b1 < days
            {
                pool.forecast(plan, &mut engines, b1, margin);
            }
            book.shelf(plan, &pool, b1);
        }
        book.soh(plan, &engines, b1);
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
            book.year(plan, &mut engines, &mut pool, b1);
        }
        progress.advance(u64::from(b1 - b0 + 1));
        if progress.cancelled() {
            return Err(Error::Sweep(ea_sweep::Error::Interrupted));
        }
        b0 = b1 + 1;
    }
    if engines.iter().any(|e| e.fault()) {
        return Err(Error::Internal(
            "a new pack could not fly its first flight".into(),
        ));
    }
    Ok((engines, pool, book))
}

/// Quarters (91.25 days) of a horizon of `days` days, whole years' worth.
pub(crate) fn quarters(days: u32) -> usize {
    (days as usize).div_ceil(365) * 4
}

/// The quarter, from 0, of day `d` (from 1): `⌊4(d − 1)/365⌋`.
pub(crate) fn quarter_of(d: u32) -> usize {
    (d.saturating_sub(1) as usize * 4) / 365
}

/// Fleet tail index → (group, local index).
fn group_of(plan: &Plan, gt: usize) -> (usize, usize) {
    let gi = plan
        .groups
        .partition_point(|g| g.first_tail <= gt)
        .saturating_sub(1);
    (gi, gt - plan.groups[gi].first_tail)
}

/// The spares pool of every pack type (rule 5): the shelf, the orders on their way, the orders
/// waiting for next year's cap and the tails grounded waiting for a pack.
struct Pool {
    /// Per pack type: the day each pack on the shelf went there (day 1 for the initial spares),
    /// oldest first; a tail takes the oldest (first in, first out).
    shelf: Vec<VecDeque<u32>>,
    /// `(arrival day, pack type)` in order of arrival.
    arrivals: VecDeque<(u32, usize)>,
    /// Grounded fleet tails per pack type, first come first served.
    grounded: Vec<VecDeque<usize>>,
    lead: u32,
    /// Retirements of the block waiting for the pool: `(day, fleet tail, slot)`.
    pending: Vec<(u32, usize, u32)>,
    /// Packs ordered and delivered since the last year's books.
    ordered: u64,
    delivered: u64,
    /// Packs ordered and delivered per quarter of the horizon (`q = ⌊4(d − 1)/365⌋` for the
    /// order's or the arrival's day `d`), from quarter 1.
    orders_q: Vec<u64>,
    deliveries_q: Vec<u64>,
    /// Per fleet tail: its pack in service has its replacement on order already (forecast).
    ahead: Vec<bool>,
    /// `[spares] shelf_fade_per_year`.
    shelf_fade: f64,
    /// `[spares] max_orders_per_year`.
    cap: Option<u32>,
    /// Orders placed this year, per pack type.
    placed: Vec<u32>,
    /// Per pack type, the orders beyond this year's cap, oldest first: `(group, local tail)`.
    backlog: Vec<VecDeque<(usize, usize)>>,
    /// Orders that had to wait for a later year.
    held_back: u64,
    /// The shelf never runs out ([`spares_need`]): a retirement on an empty shelf takes a pack
    /// that has waited since day 1.
    unlimited: bool,
    /// Per pack type: packs put on the shelf minus packs taken (or asked for) so far.
    balance: Vec<i64>,
    /// Per pack type: the largest deficit `−balance` just after a retirement asked for a pack
    /// (the initial spares that meet every retirement so far).
    need: Vec<u64>,
}

impl Pool {
    fn new(plan: &Plan) -> Self {
        let ntypes = plan.types.len();
        let (initial, lead) = plan.spares.unwrap_or((0, 0));
        Self {
            shelf: vec![std::iter::repeat_n(1, initial as usize).collect(); ntypes],
            arrivals: VecDeque::new(),
            grounded: vec![VecDeque::new(); ntypes],
            lead,
            pending: Vec::new(),
            ordered: 0,
            delivered: 0,
            orders_q: vec![0; quarters(plan.days)],
            deliveries_q: vec![0; quarters(plan.days)],
            ahead: vec![false; plan.tails],
            shelf_fade: plan.shelf_fade_per_year,
            cap: plan.max_orders_per_year,
            placed: vec![0; ntypes],
            backlog: vec![VecDeque::new(); ntypes],
            held_back: 0,
            unlimited: false,
            balance: vec![0; ntypes],
            need: vec![0; ntypes],
        }
    }

    /// The fraction of its capacity a pack that went on the shelf on day `since` has lost by
    /// the start of day `day` (rule 3), at most 1.
    fn shelf_loss(&self, since: u32, day: u32) -> f64 {
        if self.shelf_fade == 0.0 {
            0.0
        } else {
            (self.shelf_fade * f64::from(day - since) / 365.0).min(1.0)
        }
    }

    /// The value at the start of day `day` of the packs of type `ty` on the shelf, USD: each
    /// at `price·max(0, (SOH − eol)/(1 − eol))` of its shelf-aged SOH (its price without shelf
    /// fade).
    fn shelf_value(&self, plan: &Plan, ty: usize, day: u32) -> f64 {
        let t = &plan.types[ty];
        if self.shelf_fade == 0.0 {
            return self.shelf[ty].len() as f64 * t.price_usd;
        }
        self.shelf[ty]
            .iter()
            .map(|&since| {
                let soh = 1.0 - self.shelf_loss(since, day);
                t.price_usd * ((soh - t.eol_soh) / (1.0 - t.eol_soh)).max(0.0)
            })
            .sum()
    }

    /// The block's pool events in `(day, arrival before retirement, tail)` order (module docs),
    /// then the packs given in it that surely fly to its end `b1`.
    fn resolve(
        &mut self,
        plan: &Plan,
        engines: &mut [Box<dyn Engine + '_>],
        b1: u32,
        ctx: &Ctx,
    ) -> Result<(), Error> {
        self.pending.clear();
        for e in engines.iter_mut() {
            e.take_pending(&mut self.pending);
        }
        let mut heap: BinaryHeap<Reverse<(u32, usize, u32)>> =
            self.pending.drain(..).map(Reverse).collect();
        loop {
            let next_arrival = self.arrivals.front().copied().filter(|a| a.0 <= b1);
            let next_req = heap.peek().map(|r| r.0);
            let take_arrival = match (next_arrival, next_req) {
                (Some(a), Some(r)) => a.0 <= r.0,
                (Some(_), None) => true,
                (None, Some(_)) => false,
                (None, None) => break,
            };
            if take_arrival {
                let (day, ty) = self.arrivals.pop_front().unwrap_or((0, 0));
                self.book_delivery(day);
                if let Some(gt) = self.grounded[ty].pop_front() {
                    // the pack meets the retirement that grounded the tail
                    self.balance[ty] += 1;
                    let (gi, i) = group_of(plan, gt);
                    if let Some((d, s)) = engines[gi].resume((i, day, 0), 0.0, b1, ctx) {
                        heap.push(Reverse((d, gt, s)));
                    }
                } else {
                    self.shelve(ty, day);
                }
            } else if let Some(Reverse((d, gt, s))) = heap.pop() {
                let (gi, i) = group_of(plan, gt);
                let ty = plan.groups[gi].pack_type;
                if self.ahead[gt] {
                    // its replacement was ordered ahead (forecast): on its way or here
                    self.ahead[gt] = false;
                } else {
                    self.order(&mut *engines[gi], i, (gi, ty), d);
                }
                self.balance[ty] -= 1;
                self.need[ty] = self.need[ty].max(u64::try_from(-self.balance[ty]).unwrap_or(0));
                let taken = self.shelf[ty].pop_front().or(self.unlimited.then_some(1));
                if let Some(since) = taken {
                    let loss = self.shelf_loss(since, d);
                    if let Some((d2, s2)) = engines[gi].resume((i, d, s), loss, b1, ctx) {
                        heap.push(Reverse((d2, gt, s2)));
                    }
                } else {
                    engines[gi].ground(i, d, s);
                    self.grounded[ty].push_back(gt);
                }
            }
        }
        for e in engines.iter_mut() {
            if !e.fly_deferred(b1) {
                return Err(Error::Internal(
                    "a new pack proven to fly through the block stopped in it".into(),
                ));
            }
        }
        Ok(())
    }

    /// One pack of type `ty` ordered on day `d` for local tail `i` of group `gi` (whose engine
    /// is `e`): placed (on the shelf at once without a lead time, else on its way), or, beyond
    /// this year's cap, waiting for the next year.
    fn order(&mut self, e: &mut dyn Engine, i: usize, (gi, ty): (usize, usize), d: u32) {
        if self.cap.is_some_and(|cap| self.placed[ty] >= cap) {
            self.backlog[ty].push_back((gi, i));
            self.held_back += 1;
            return;
        }
        self.placed[ty] += 1;
        self.book_order(d);
        e.count_order(i);
        if self.lead == 0 {
            self.book_delivery(d);
            self.shelve(ty, d);
        } else {
            self.arrivals.push_back((d + self.lead, ty));
        }
    }

    /// A pack of type `ty` goes on the shelf on day `day`.
    fn shelve(&mut self, ty: usize, day: u32) {
        self.shelf[ty].push_back(day);
        self.balance[ty] += 1;
    }

    /// Books one pack ordered on day `d`.
    fn book_order(&mut self, d: u32) {
        self.ordered += 1;
        if let Some(x) = self.orders_q.get_mut(quarter_of(d)) {
            *x += 1;
        }
    }

    /// Books one pack delivered on day `d`.
    fn book_delivery(&mut self, d: u32) {
        self.delivered += 1;
        if let Some(x) = self.deliveries_q.get_mut(quarter_of(d)) {
            *x += 1;
        }
    }

    /// A new year starts on day `day`: the cap counts from 0, and the orders waiting for it are
    /// placed (oldest first, up to the cap), arriving `lead_time_days` later (a waiting tail
    /// gets one then, before the shelf, even without a lead time).
    fn new_year(&mut self, engines: &mut [Box<dyn Engine + '_>], day: u32) {
        self.placed.fill(0);
        let Some(cap) = self.cap else {
            return;
        };
        for ty in 0..self.backlog.len() {
            while self.placed[ty] < cap
                && let Some((gi, i)) = self.backlog[ty].pop_front()
            {
                self.placed[ty] += 1;
                self.book_order(day);
                engines[gi].count_order(i);
                self.arrivals.push_back((day + self.lead, ty));
            }
        }
    }

    /// Orders still waiting for a later year's cap at the end.
    fn waiting(&self) -> u64 {
        self.backlog.iter().map(|b| b.len() as u64).sum()
    }

    /// The forecast policy at the end of day `b1` (crate docs, rule 5): every pack in service
    /// whose forecast end of life lies within lead time + `margin` days, and whose replacement
    /// is not on order yet, orders it now (arriving at the start of day `b1 + lead`, after
    /// every order of the block: the arrivals stay in order).
    fn forecast(
        &mut self,
        plan: &Plan,
        engines: &mut [Box<dyn Engine + '_>],
        b1: u32,
        margin: u32,
    ) {
        let mut due = Vec::new();
        for (gi, e) in engines.iter_mut().enumerate() {
            due.clear();
            e.forecast(b1, self.lead + margin, &mut due);
            let g = &plan.groups[gi];
            for &i in &due {
                let gt = g.first_tail + i;
                if !self.ahead[gt] {
                    self.ahead[gt] = true;
                    self.order(&mut **e, i, (gi, g.pack_type), b1);
                }
            }
        }
    }

    /// Adds the value of the packs on order at full price, then of those on the shelf by their
    /// SOH at the end of the horizon ([`Pool::shelf_value`]) to `residual`, USD.
    fn add_value(&self, plan: &Plan, residual: &mut f64) {
        for &(_, ty) in &self.arrivals {
            *residual += plan.types[ty].price_usd;
        }
        for ty in 0..self.shelf.len() {
            *residual += self.shelf_value(plan, ty, plan.days + 1);
        }
    }
}

/// What the run books as it goes: the year rows, the plot samples and the running totals.
struct Book {
    years: Vec<YearRow>,
    soh_samples: Vec<SohSample>,
    shelf_samples: Vec<ShelfSample>,
    /// Scratch for the SOH of the active tails.
    sohs: Vec<f64>,
    tot: YearTotals,
    /// Per year (from 1, index 0): the first packs of the tails entering service that year
    /// (all in year 1 by default) and, in year 1, the initial spares of every pack type, USD;
    /// bought on the year's first day.
    initial_usd: Vec<f64>,
    /// ... and that many packs.
    initial_packs: Vec<u64>,
    /// Σ of the years' discounted costs, USD.
    discounted_usd: f64,
    /// The whole run's totals per group.
    groups: Vec<YearTotals>,
}

impl Book {
    fn new(plan: &Plan) -> Self {
        let years = plan.days.div_ceil(365) as usize;
        let mut initial_usd = vec![0.0; years];
        let mut initial_packs = vec![0u64; years];
        // summed in group order (year 1 first), as the books before fleet growth
        initial_usd[0] = plan
            .groups
            .iter()
            .filter(|g| g.start_day == 1)
            .map(|g| f64::from(g.tails) * g.price_usd)
            .sum();
        for g in &plan.groups {
            let y = (g.start_day / 365) as usize;
            initial_packs[y] += u64::from(g.tails);
            if y > 0 {
                initial_usd[y] += f64::from(g.tails) * g.price_usd;
            }
        }
        if let Some((initial, _)) = plan.spares {
            initial_usd[0] +=
                f64::from(initial) * plan.types.iter().map(|t| t.price_usd).sum::<f64>();
            initial_packs[0] += u64::from(initial) * plan.types.len() as u64;
        }
        Self {
            years: Vec::new(),
            soh_samples: Vec::new(),
            shelf_samples: Vec::new(),
            sohs: Vec::new(),
            tot: YearTotals::default(),
            initial_usd,
            initial_packs,
            discounted_usd: 0.0,
            groups: vec![YearTotals::default(); plan.groups.len()],
        }
    }

    /// The shelf of every pack type at the end of day `b1`.
    fn shelf(&mut self, plan: &Plan, pool: &Pool, b1: u32) {
        for (ty, t) in plan.types.iter().enumerate() {
            self.shelf_samples.push(ShelfSample {
                pack_type: t.name.clone(),
                day: b1,
                packs: pool.shelf[ty].len() as u64,
            });
        }
    }

    /// Median, lowest and highest SOH of every group at the end of day `b1`.
    fn soh(&mut self, plan: &Plan, engines: &[Box<dyn Engine + '_>], b1: u32) {
        for (g, e) in plan.groups.iter().zip(engines) {
            self.sohs.clear();
            e.sohs(&mut self.sohs);
            let (median_soh, min_soh, max_soh) = quantiles(&mut self.sohs);
            let (p10_soh, p90_soh) = crate::timeline::p10_p90(&mut self.sohs);
            let last = plan.last_data_flight(g);
            self.soh_samples.push(SohSample {
                packs_beyond_data: last.map(|hi| e.beyond(hi)),
                group: g.name.clone(),
                day: b1,
                median_soh,
                min_soh,
                max_soh,
                p10_soh,
                p90_soh,
            });
        }
    }

    /// The year ending at day `b1`: its row, and its totals added to the run's.
    fn year(
        &mut self,
        plan: &Plan,
        engines: &mut [Box<dyn Engine + '_>],
        pool: &mut Pool,
        b1: u32,
    ) {
        let c = &plan.cost;
        let mut y = YearTotals::default();
        self.sohs.clear();
        for (e, gy) in engines.iter_mut().zip(self.groups.iter_mut()) {
            e.year_end(b1, &mut y, gy, &mut self.sohs);
        }
        let year = b1.div_ceil(365);
        let n = self.sohs.len();
        let (mean, min) = if n == 0 {
            (None, None)
        } else {
            (
                Some(self.sohs.iter().sum::<f64>() / n as f64),
                Some(self.sohs.iter().copied().fold(f64::INFINITY, f64::min)),
            )
        };
        let energy_kwh = y.energy_j / J_PER_KWH / c.charge_efficiency;
        let initial = self.initial_usd[year as usize - 1];
        let swaps = y.replacements as f64 * c.swap_usd;
        let energy = energy_kwh * c.energy_usd_per_kwh;
        let hours = y.duration_s / 3600.0 * c.hourly_usd;
        // summed in the order of the undiscounted books before lost flights had a price, so
        // that `lost_flight_usd = 0` gives today's numbers bit for bit
        let cost = y.orders_usd + initial + swaps + energy + hours;
        let lost_usd = y.lost as f64 * c.lost_flight_usd;
        let cost_usd = cost + lost_usd;
        let discounted = if c.discount_rate == 0.0 {
            cost_usd
        } else {
            let r = c.discount_rate;
            initial * discount(r, f64::from(year - 1))
                + (cost_usd - initial) * discount(r, f64::from(year))
        };
        self.discounted_usd += discounted;
        let (ordered, delivered) = if plan.spares.is_some() {
            (pool.ordered, pool.delivered)
        } else {
            // instant replacement: every retirement orders a pack that is there at once
            (y.retirements, y.retirements)
        };
        pool.ordered = 0;
        pool.delivered = 0;
        let day1 = self.initial_packs[year as usize - 1];
        self.years.push(YearRow {
            year,
            flights: y.flights,
            flights_lost: y.lost,
            distance_km: y.distance_m / 1000.0,
            replacements: y.replacements,
            orders: ordered + day1,
            deliveries: delivered + day1,
            retirements: y.retirements,
            mean_soh_end: mean,
            min_soh_end: min,
            capex_usd: y.orders_usd + initial,
            opex_usd: swaps + energy + hours,
            lost_usd,
            cost_usd,
            discounted_cost_usd: discounted,
            installs: y.replacements,
            lost_flights: y.lost,
        });
        self.tot.add(&y);
    }
}

/// The report of a finished run: pack and tail rows, the validity-envelope samples, residual
/// value, means, replacements per quarter and the cost split (rule 6).
fn report(
    plan: &Plan,
    engines: &mut [Box<dyn Engine + '_>],
    pool: &Pool,
    book: Book,
) -> FleetReport {
    let days = plan.days;
    let c = &plan.cost;
    let mut packs = Vec::new();
    let mut tails = Vec::with_capacity(plan.tails);
    let mut residual = 0.0;
    let enveloped = plan.fades.iter().any(|f| f.envelope.is_some());
    let (mut pack_samples, mut leg_samples) = (Vec::new(), Vec::new());
    let mut finished = Vec::with_capacity(plan.groups.len());
    for (g, e) in plan.groups.iter().zip(engines.iter_mut()) {
        let Finished {
            packs: p,
            tails: t,
            residual_frac: frac,
            per_leg,
        } = e.finish();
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
        finished.push((frac * g.price_usd, per_leg));
    }
    pool.add_value(plan, &mut residual);
    let retired: Vec<&PackRow> = packs.iter().filter(|p| p.retired_day.is_some()).collect();
    let (mean_flights, mean_days) = if retired.is_empty() {
        (None, None)
    } else {
        let n = retired.len() as f64;
        (
            Some(retired.iter().map(|p| p.flights as f64).sum::<f64>() / n),
            Some(
                retired
                    .iter()
                    .filter_map(|p| p.retired_day.map(|d| f64::from(d - p.installed_day)))
                    .sum::<f64>()
                    / n,
            ),
        )
    };
    let mut per_quarter = vec![0u64; quarters(days)];
    for p in packs.iter().filter(|p| !p.pack.ends_with("#1")) {
        if let Some(x) = per_quarter.get_mut(quarter_of(p.installed_day)) {
            *x += 1;
        }
    }
    let (orders_q, deliveries_q) = if plan.spares.is_some() {
        (pool.orders_q.clone(), pool.deliveries_q.clone())
    } else {
        // instant replacement: every retirement orders a pack that is there at once
        let mut q = vec![0u64; quarters(days)];
        for d in packs.iter().filter_map(|p| p.retired_day) {
            if let Some(x) = q.get_mut(quarter_of(d)) {
                *x += 1;
            }
        }
        (q.clone(), q)
    };
    let tot = &book.tot;
    let energy_kwh = tot.energy_j / J_PER_KWH / c.charge_efficiency;
    let initial_spares = match plan.spares {
        Some((initial, _)) => u64::from(initial) * plan.types.len() as u64,
        None => 0,
    };
    let split = CostSplit {
        battery_usd: tot.orders_usd + book.initial_usd.iter().sum::<f64>(),
        energy_usd: energy_kwh * c.energy_usd_per_kwh,
        time_usd: tot.duration_s / 3600.0 * c.hourly_usd,
        swaps_usd: tot.replacements as f64 * c.swap_usd,
        lost_usd: tot.lost as f64 * c.lost_flight_usd,
        residual_value_usd: residual,
    };
    let cost =
        split.battery_usd + split.energy_usd + split.time_usd + split.swaps_usd + split.lost_usd;
    let distance_km = tot.distance_m / 1000.0;
    let years = f64::from(days) / 365.0;
    let r = c.discount_rate;
    let npv = book.discounted_usd - residual * discount(r, years);
    let annualised = if r == 0.0 {
        npv / years
    } else {
        npv * r / (1.0 - discount(r, years))
    };
    let summary = Summary {
        tails: plan.tails as u64,
        days,
        flights: tot.flights,
        flights_lost: tot.lost,
        distance_km,
        flight_hours: tot.duration_s / 3600.0,
        packs_bought: plan.tails as u64 + initial_spares + tot.orders,
        replacements: tot.replacements,
        energy_kwh,
        cost_usd: cost,
        lost_usd: split.lost_usd,
        residual_value_usd: residual,
        cost_per_km_usd: (distance_km > 0.0).then(|| (cost - residual) / distance_km),
        npv_usd: npv,
        annualised_cost_usd: annualised,
        annualised_cost_per_km_usd: (distance_km > 0.0).then(|| annualised / (distance_km / years)),
        // Every fleet flies (the first flight of every new pack is checked), so flights and
        // hours are positive.
        cost_per_flight_usd: (cost - residual) / tot.flights.max(1) as f64,
        cost_per_flight_hour_usd: (cost - residual) / (tot.duration_s / 3600.0),
        mean_pack_flights: mean_flights,
        mean_pack_days: mean_days,
    };
    let mut warnings: Vec<String> = plan
        .warnings
        .iter()
        .cloned()
        .chain(envelope_warnings_of(&plan.fades, "packs", &pack_samples))
        .chain(envelope_warnings_of(
            &plan.fades,
            "group routes",
            &leg_samples,
        ))
        .collect();
    if pool.held_back > 0 {
        warnings.push(crate::warnings::orders_capped(
            plan.max_orders_per_year.unwrap_or(0),
            pool.held_back,
            pool.waiting(),
        ));
    }
    if summary.mean_pack_flights.is_none() {
        warnings.push(crate::warnings::no_retirement(plan.days));
    }
    if summary.cost_per_km_usd.is_none() {
        warnings.push(crate::warnings::no_distance(
            &plan.flown_routes(),
            summary.cost_per_flight_usd,
            summary.cost_per_flight_hour_usd,
        ));
    }
    let (group_rows, route_rows) = group_and_route_rows(plan, &book, pool, &finished);
    let mut r = FleetReport {
        summary,
        cost_split: split,
        per_year: book.years,
        packs,
        tails,
        groups: group_rows,
        routes: route_rows,
        soh_samples: book.soh_samples,
        shelf_samples: book.shelf_samples,
        replacements_per_quarter: per_quarter,
        orders_per_quarter: orders_q,
        deliveries_per_quarter: deliveries_q,
        turnaround: plan.turnaround.clone(),
        bases: plan.bases.clone(),
        warnings,
    };
    let below = clamp_soh(&mut r);
    if below > 0 {
        r.warnings.push(crate::warnings::soh_below_zero(below));
    }
    r
}

/// The groups' and routes' rows of the report (the split rules of [`GroupRow`] and
/// [`RouteRow`]); `finished` holds per group its packs' residual value and its flights per leg.
fn group_and_route_rows(
    plan: &Plan,
    book: &Book,
    pool: &Pool,
    finished: &[(f64, Vec<u64>)],
) -> (Vec<GroupRow>, Vec<RouteRow>) {
    use ea_model::lifetime::{FlightPlan, Mission};
    let c = &plan.cost;
    let ntypes = plan.types.len();
    // per pack type: its tails, its initial spares' price and its pool's value at the end
    let mut type_tails = vec![0u64; ntypes];
    for g in &plan.groups {
        type_tails[g.pack_type] += u64::from(g.tails);
    }
    let initial_spares = plan.spares.map_or(0, |(n, _)| n);
    let mut pool_value = vec![0.0; ntypes];
    for &(_, ty) in &pool.arrivals {
        pool_value[ty] += plan.types[ty].price_usd;
    }
    for (ty, v) in pool_value.iter_mut().enumerate() {
        *v += pool.shelf_value(plan, ty, plan.days + 1);
    }
    let ratio = |a: f64, b: f64| (b > 0.0).then(|| a / b);
    let mut groups = Vec::with_capacity(plan.groups.len());
    let n_routes = plan.routes.len();
    let mut routes = vec![(0u64, 0.0, 0.0, 0.0, 0.0); n_routes];
    let mut flown = vec![false; n_routes];
    for (gi, g) in plan.groups.iter().enumerate() {
        let t = &book.groups[gi];
        let share = f64::from(g.tails) / type_tails[g.pack_type].max(1) as f64;
        let spares_usd = f64::from(initial_spares) * plan.types[g.pack_type].price_usd * share;
        let battery = f64::from(g.tails) * g.price_usd + t.orders_usd + spares_usd;
        let energy_kwh = t.energy_j / J_PER_KWH / c.charge_efficiency;
        let energy = energy_kwh * c.energy_usd_per_kwh;
        let hours = t.duration_s / 3600.0;
        let time = hours * c.hourly_usd;
        let swaps = t.replacements as f64 * c.swap_usd;
        let lost = t.lost as f64 * c.lost_flight_usd;
        let (own_residual, per_leg) = &finished[gi];
        let residual = own_residual + pool_value[g.pack_type] * share;
        let cost = battery + energy + time + swaps + lost;
        let net = cost - residual;
        let km = t.distance_m / 1000.0;
        groups.push(GroupRow {
            group: g.name.clone(),
            battery: g.battery_name.clone(),
            tails: g.tails,
            flights: t.flights,
            flights_lost: t.lost,
            distance_km: km,
            flight_hours: hours,
            packs_bought: u64::from(g.tails) + t.orders,
            cost_usd: cost,
            residual_value_usd: residual,
            cost_per_km_usd: ratio(net, km),
            cost_per_flight_usd: ratio(net, t.flights as f64),
            cost_per_flight_hour_usd: ratio(net, hours),
        });
        // the group's money and totals to its routes (RouteRow's rule)
        let unit: Vec<(f64, f64, f64)> = g
            .legs
            .iter()
            .map(|l| match l.plan(1, g.battery.capacity_c()) {
                FlightPlan::Fly(f) => (f.duration_s, f.distance_m, f.charge_c),
                FlightPlan::Stop(_) => (0.0, 0.0, 0.0),
            })
            .collect();
        let weighted = |k: usize| -> Vec<f64> {
            let w: Vec<f64> = per_leg
                .iter()
                .zip(&unit)
                .map(|(&n, u)| n as f64 * [u.0, u.1, u.2][k])
                .collect();
            let sum: f64 = w.iter().sum();
            w.iter()
                .map(|x| if sum > 0.0 { x / sum } else { 0.0 })
                .collect()
        };
        let (wt, wx, wq) = (weighted(0), weighted(1), weighted(2));
        let wear = battery + swaps + lost - residual;
        for (j, &ri) in g.leg_routes.iter().enumerate() {
            flown[ri] = true;
            let r = &mut routes[ri];
            r.0 += per_leg[j];
            r.1 += km * wx[j];
            r.2 += hours * wt[j];
            r.3 += energy_kwh * wq[j];
            r.4 += energy * wq[j] + time * wt[j] + wear * wq[j];
        }
    }
    let routes = routes
        .into_iter()
        .enumerate()
        .filter(|&(ri, _)| flown[ri])
        .map(|(ri, (n, km, h, e, net))| RouteRow {
            route: plan.routes[ri].clone(),
            flights: n,
            distance_km: km,
            flight_hours: h,
            energy_kwh: e,
            net_cost_usd: net,
            cost_per_km_usd: ratio(net, km),
            cost_per_flight_usd: ratio(net, n as f64),
            cost_per_flight_hour_usd: ratio(net, h),
        })
        .collect();
    (groups, routes)
}

/// Every reported SOH at least 0: a pack retires only before a flight (rule 4), so one that
/// does not fly for days can fade below 0 by calendar fade alone; it is reported as 0 (an empty
/// pack). Returns the number of pack rows clamped.
fn clamp_soh(r: &mut FleetReport) -> usize {
    let clamp = |x: &mut f64| {
        let below = *x < 0.0;
        if below {
            *x = 0.0;
        }
        below
    };
    let mut packs = 0;
    for p in &mut r.packs {
        packs += usize::from(clamp(&mut p.final_soh));
    }
    for t in &mut r.tails {
        clamp(&mut t.final_soh);
    }
    for s in &mut r.soh_samples {
        clamp(&mut s.median_soh);
        clamp(&mut s.min_soh);
        clamp(&mut s.max_soh);
        clamp(&mut s.p10_soh);
        clamp(&mut s.p90_soh);
    }
    for y in &mut r.per_year {
        y.mean_soh_end.iter_mut().for_each(|x| _ = clamp(x));
        y.min_soh_end.iter_mut().for_each(|x| _ = clamp(x));
    }
    packs
}

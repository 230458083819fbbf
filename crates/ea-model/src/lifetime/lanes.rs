//! Vector lanes of nominal-voltage fixed legs that share one fade cursor.
//!
//! A fixed leg at nominal voltage draws the same charge `q` every flight, so with the pack at
//! `Q(n)` its flight is `DOD_n = q/Q(n)`, stress `s_n = k·DOD_n` (`k = (I/I_1C)/DOD_ref`) and
//! (Eq. 15–18, Section 4)
//!
//! ```text
//! Q(n+1) = Q(n) − Q0 · scaled(u_n, k q/Q(n)),      u_n = ΔQ(n)/Q0 at unit stress,
//! ```
//!
//! ending at the first of `Q(n) < SOH_eol Q0`, the cycle cap, or `DOD_n > DOD_max`. The unit
//! decrement `u_n` depends on the cycle number only, so lives of one law that start together
//! share it: one cursor serves [`LEG_LANES`] lives, and the per-life work of a flight is one
//! division, three multiplications, a subtraction and three running sums, laid out as arrays the
//! compiler turns into SIMD instructions (AVX2 where the processor has it, chosen at run time;
//! SSE2 otherwise). What stays serial is the division's latency, hidden by the independent lanes.
//!
//! This is [`Life::step`] written for a whole vector of lives of one mission kind: the same
//! checks in the same order (end of life, cycle cap, DOD limit; a DOD limit before any flight is
//! [`StopReason::Infeasible`]), the same floating-point operations on the same operands, so
//! every summary is bit-identical to [`super::simulate`]'s (a property test holds them to
//! that). Lanes that have ended keep computing (their results are no longer read), so the loop
//! has no per-lane branch; the rare round in which a lane ends takes a scalar path that writes
//! its summary.

use super::{Flown, Life, LifetimeOptions, LifetimeSummary, StopReason, simulate};
use crate::battery::Battery;
use crate::fade::{FadeCursor, FadeLaw};
use crate::mission::fixed_leg::NominalLeg;

/// Lives advanced together by one pass of the vector loop: enough independent divisions to
/// keep the divider busy through its latency (the chain of one flight is a division, three
/// multiplications and a subtraction, ≈ 30 cycles).
pub const LEG_LANES: usize = 16;

const W: usize = LEG_LANES;

/// Flights per block of shared unit decrements.
const BLOCK: usize = 16;

/// Relative margin on the stop thresholds and the block's fade bound: far above the rounding
/// of the few operations involved (≈ 10⁻¹⁶ each), far below any physical difference.
const SAFE: f64 = 1.0 + 1e-9;

/// [`super::simulate`] of every leg of `legs` with the same fade law, all lives flown together
/// with one shared cursor; summaries in input order, each bit-identical to `simulate`'s.
///
/// The live lives are kept packed: each block of 16 flights runs over them [`LEG_LANES`] at a
/// time, and lives that ended during the block are removed before the next, so a life that ends
/// early costs nothing afterwards (the work is the sum of the lives, not `N ×` the longest).
pub fn simulate_nominal_legs<L: FadeLaw>(
    battery: &Battery,
    law: &L,
    legs: &[NominalLeg],
    options: &LifetimeOptions,
) -> Vec<LifetimeSummary> {
    if law.never_fades() {
        // O(1) each (see `simulate`'s stationary life), not lives flown to the cap.
        return legs
            .iter()
            .map(|m| simulate(battery, law, m, options, None))
            .collect();
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: `fly_avx2` only needs AVX2, which this processor has (checked just above).
        #[allow(unsafe_code)]
        return unsafe { fly_avx2(battery, law, legs, options.max_cycles) };
    }
    fly(battery, law, legs, options.max_cycles)
}

/// [`fly`] compiled for AVX2: four lanes per instruction instead of SSE2's two. No FMA: a fused
/// multiply-add would round differently from [`super::simulate`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fly_avx2<L: FadeLaw>(
    battery: &Battery,
    law: &L,
    legs: &[NominalLeg],
    max_cycles: u64,
) -> Vec<LifetimeSummary> {
    fly(battery, law, legs, max_cycles)
}

/// The state of the live lives, one array per quantity (structure of arrays), padded to whole
/// vectors; lanes at and beyond `live` are padding.
struct Lanes {
    id: Vec<usize>,
    charge: Vec<f64>,
    k: Vec<f64>,
    dur: Vec<f64>,
    leg: Vec<f64>,
    dod_max: Vec<f64>,
    q_stop: Vec<f64>,
    /// `k q/Q_stop`: the highest stress a lane flies while it is above `Q_stop`.
    s_max: Vec<f64>,
    q: Vec<f64>,
    q_last: Vec<f64>,
    t: Vec<f64>,
    x: Vec<f64>,
    drawn: Vec<f64>,
}

/// One vector of lanes, copied out of [`Lanes`] for a block so that it lives in registers.
#[derive(Clone, Copy)]
struct Chunk {
    charge: [f64; W],
    k: [f64; W],
    dur: [f64; W],
    leg: [f64; W],
    dod_max: [f64; W],
    q_stop: [f64; W],
    s_max: [f64; W],
    q: [f64; W],
    q_last: [f64; W],
    t: [f64; W],
    x: [f64; W],
    drawn: [f64; W],
}

#[inline(always)]
fn take(v: &[f64], at: usize) -> [f64; W] {
    let mut a = [0.0; W];
    a.copy_from_slice(&v[at..at + W]);
    a
}

impl Lanes {
    #[inline(always)]
    fn chunk(&self, at: usize) -> Chunk {
        Chunk {
            charge: take(&self.charge, at),
            k: take(&self.k, at),
            dur: take(&self.dur, at),
            leg: take(&self.leg, at),
            dod_max: take(&self.dod_max, at),
            q_stop: take(&self.q_stop, at),
            s_max: take(&self.s_max, at),
            q: take(&self.q, at),
            q_last: take(&self.q_last, at),
            t: take(&self.t, at),
            x: take(&self.x, at),
            drawn: take(&self.drawn, at),
        }
    }

    /// Writes back the state that a block changes.
    #[inline(always)]
    fn put(&mut self, at: usize, c: &Chunk) {
        self.q[at..at + W].copy_from_slice(&c.q);
        self.q_last[at..at + W].copy_from_slice(&c.q_last);
        self.t[at..at + W].copy_from_slice(&c.t);
        self.x[at..at + W].copy_from_slice(&c.x);
        self.drawn[at..at + W].copy_from_slice(&c.drawn);
    }

    /// Keeps the lanes of `0..live` that have not ended, in order; returns how many.
    fn compact(&mut self, live: usize, ended: &[bool]) -> usize {
        let mut to = 0;
        for from in 0..live {
            if ended[from] {
                continue;
            }
            self.id[to] = self.id[from];
            for v in [
                &mut self.charge,
                &mut self.k,
                &mut self.dur,
                &mut self.leg,
                &mut self.dod_max,
                &mut self.q_stop,
                &mut self.s_max,
                &mut self.q,
                &mut self.q_last,
                &mut self.t,
                &mut self.x,
                &mut self.drawn,
            ] {
                v[to] = v[from];
            }
            to += 1;
        }
        to
    }
}

/// All lives, flown block by block until every one has ended.
#[inline(always)]
fn fly<L: FadeLaw>(
    battery: &Battery,
    law: &L,
    legs: &[NominalLeg],
    max_cycles: u64,
) -> Vec<LifetimeSummary> {
    let q0 = battery.capacity_c();
    let eol = battery.eol_soh();
    let eol_q = eol * q0;
    let m = legs.len();
    // Padding repeats the first leg, so that it computes finite numbers that nobody reads.
    let padded = m.div_ceil(W) * W;
    let leg_of = |i: usize| &legs[if i < m { i } else { 0 }];
    let each = |f: &dyn Fn(&NominalLeg) -> f64| (0..padded).map(|i| f(leg_of(i))).collect();
    let charge: Vec<f64> = each(&|l| l.charge_c());
    let dod_max: Vec<f64> = each(&|l| l.policy().dod_max());
    // A lane cannot end while `Q ≥ Q_stop = max(SOH_eol Q0, q/DOD_max)` (with a margin for the
    // rounding of `q/Q`): a block in which no live lane of a vector can reach its `Q_stop`
    // skips the per-flight checks.
    let q_stop: Vec<f64> = (0..padded)
        .map(|i| eol_q.max(charge[i] / dod_max[i]) * SAFE)
        .collect();
    let k: Vec<f64> = each(&|l| l.stress_per_dod());
    let s_max = (0..padded)
        .map(|i| k[i] * charge[i] / q_stop[i] * SAFE)
        .collect();
    let mut lanes = Lanes {
        id: (0..padded).collect(),
        k,
        s_max,
        dur: each(&|l| l.duration_s()),
        leg: each(&|l| l.leg_m()),
        charge,
        dod_max,
        q_stop,
        q: vec![q0; padded],
        q_last: vec![q0; padded],
        t: vec![0.0; padded],
        x: vec![0.0; padded],
        drawn: vec![0.0; padded],
    };
    let mut out: Vec<Option<LifetimeSummary>> = vec![None; m];
    let mut ended = vec![false; padded];
    let mut cursor = law.cursor();
    let (mut live, mut n) = (m, 0u64);
    while live > 0 {
        let units: [f64; BLOCK] = std::array::from_fn(|_| cursor.unit());
        let unit_max = units.iter().fold(0.0f64, |a, &u| a.max(u));
        let mut any_ended = false;
        for at in (0..live).step_by(W) {
            let mut c = lanes.chunk(at);
            let alive: u32 = if live - at >= W {
                u32::MAX >> (32 - W)
            } else {
                (1 << (live - at)) - 1
            };
            // Over the block a live lane loses at most `BLOCK · Q0 · scaled(u_max, k q/Q_stop)`
            // while it stays above `Q_stop`; if that leaves it above `Q_stop`, it does.
            let clear = n + BLOCK as u64 <= max_cycles
                && (0..W).all(|l| {
                    alive >> l & 1 == 0
                        || c.q[l]
                            - BLOCK as f64 * SAFE * q0 * L::Cursor::scaled(unit_max, c.s_max[l])
                            >= c.q_stop[l]
                });
            if clear {
                fly_clear::<L::Cursor>(&mut c, &units, q0);
            } else {
                let gone = fly_checked::<L::Cursor>(
                    &mut c,
                    &units,
                    q0,
                    eol,
                    n,
                    max_cycles,
                    alive,
                    |l, s| {
                        out[lanes.id[at + l]] = Some(s);
                    },
                );
                for (l, e) in ended[at..at + W].iter_mut().enumerate() {
                    *e = gone >> l & 1 == 1;
                }
                any_ended |= gone != 0;
            }
            lanes.put(at, &c);
        }
        n += BLOCK as u64;
        if any_ended {
            live = lanes.compact(live, &ended);
            ended.fill(false);
        }
    }
    out.into_iter()
        .map(|s| s.expect("every life ends before the batch does"))
        .collect()
}

/// A block in which no lane can end: flight and fade only (step 4 of [`Life::step`]).
// Index loops over the lanes of several arrays at once are what the compiler vectorises.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn fly_clear<C: FadeCursor>(c: &mut Chunk, units: &[f64; BLOCK], q0: f64) {
    // The capacity before the last flight is only read at the block's end.
    let (last, rest) = units.split_last().expect("a block has flights");
    for &unit in rest {
        for l in 0..W {
            let dod = c.charge[l] / c.q[l];
            c.fly::<C, false>(l, q0, unit, dod);
        }
    }
    for l in 0..W {
        let dod = c.charge[l] / c.q[l];
        c.fly::<C, true>(l, q0, *last, dod);
    }
}

impl Chunk {
    /// Step 4 of [`Life::step`] for lane `l`, whose flight has depth `dod` and unit decrement
    /// `unit`: accumulate, then fade by `Q0 · scaled(u, k·DOD)` (keeping the capacity before
    /// it when `KEEP_LAST`).
    #[inline(always)]
    fn fly<C: FadeCursor, const KEEP_LAST: bool>(
        &mut self,
        l: usize,
        q0: f64,
        unit: f64,
        dod: f64,
    ) {
        self.t[l] += self.dur[l];
        self.x[l] += self.leg[l];
        self.drawn[l] += self.charge[l];
        if KEEP_LAST {
            self.q_last[l] = self.q[l];
        }
        self.q[l] = super::faded::<C>(self.q[l], q0, unit, self.k[l], dod);
    }
}

/// A block in which lanes may end: every flight checked as [`Life::step`] checks it (end of
/// life, then the cap, then the DOD limit, which a NaN DOD fails as `Nominal::draw` refuses
/// it). `record(l, summary)` receives each lane that ends; returns the mask of those lanes.
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
#[inline(always)]
fn fly_checked<C: FadeCursor>(
    c: &mut Chunk,
    units: &[f64; BLOCK],
    q0: f64,
    eol: f64,
    n0: u64,
    max_cycles: u64,
    mut alive: u32,
    mut record: impl FnMut(usize, LifetimeSummary),
) -> u32 {
    let eol_q = eol * q0;
    let mut gone = 0u32;
    for (j, &unit) in units.iter().enumerate() {
        let n = n0 + j as u64;
        let mut dod = [0.0; W];
        let (mut spent, mut deep) = (0u32, 0u32);
        for l in 0..W {
            dod[l] = c.charge[l] / c.q[l];
            spent |= u32::from(c.q[l] < eol_q) << l;
            deep |= u32::from(dod[l].is_nan() || dod[l] > c.dod_max[l]) << l;
        }
        let capped = if n >= max_cycles { alive } else { 0 };
        let ending = ((spent | deep) & alive) | capped;
        if ending != 0 {
            for l in (0..W).filter(|l| ending >> l & 1 == 1) {
                let stop = if spent >> l & 1 == 1 {
                    StopReason::EndOfLife
                } else if capped != 0 {
                    StopReason::CycleCap
                } else if n == 0 {
                    StopReason::Infeasible
                } else {
                    StopReason::DodLimit
                };
                record(
                    l,
                    ended(
                        q0,
                        eol,
                        n,
                        [c.q[l], c.q_last[l]],
                        [c.t[l], c.x[l], c.drawn[l]],
                        [c.charge[l], c.dur[l], c.leg[l]],
                        stop,
                    ),
                );
            }
            alive &= !ending;
            gone |= ending;
            if alive == 0 {
                break;
            }
        }
        // Step 4 for every lane (the ended ones are no longer read).
        for l in 0..W {
            c.fly::<C, true>(l, q0, unit, dod[l]);
        }
    }
    gone
}

/// The summary of a lane that ended after `n` flights, through [`Life::summary`] so that the
/// totals are assembled exactly as the engine assembles them. The first and the last flight's
/// DOD are recomputed from the capacity they were flown at (`q/Q0` and `q/Q_last`): the same
/// division on the same operands as in the flight.
fn ended(
    q0: f64,
    eol: f64,
    n: u64,
    [q, q_last]: [f64; 2],
    [total_t, total_x, total_q]: [f64; 3],
    [charge, dur, leg]: [f64; 3],
    stop: StopReason,
) -> LifetimeSummary {
    let flew = n > 0;
    let flown = Flown {
        cycles: n,
        capacity_c: q,
        last_capacity_c: q_last,
        duration_s: total_t,
        distance_m: total_x,
        charge_c: total_q,
        first_dod: if flew { charge / q0 } else { 0.0 },
        last: if flew {
            (charge / q_last, dur, leg)
        } else {
            (0.0, 0.0, 0.0)
        },
    };
    Life::flown(q0, eol, flown).summary(stop)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fade::{Fade, Linear, Sqrt, SqrtExp};
    use crate::mission::{DodPolicy, DodRef, NominalLeg};
    use crate::params::ScenarioSpec;
    use crate::units::kmh_to_ms;
    use proptest::prelude::*;

    fn legs(leg_km: f64, speeds: &[f64], policy: DodPolicy) -> (Battery, Vec<NominalLeg>) {
        let s = ScenarioSpec::default().validate().unwrap();
        let legs = speeds
            .iter()
            .map(|&v| {
                NominalLeg::new(&s.aircraft, &s.battery, leg_km * 1e3, kmh_to_ms(v), policy)
                    .unwrap()
            })
            .collect();
        (s.battery, legs)
    }

    fn assert_bit_identical(got: &LifetimeSummary, want: &LifetimeSummary) {
        assert_eq!(got, want);
        for (a, b) in [
            (got.total_duration_s, want.total_duration_s),
            (got.total_distance_m, want.total_distance_m),
            (got.total_charge_c, want.total_charge_c),
            (got.final_capacity_c, want.final_capacity_c),
            (got.eol_fraction, want.eol_fraction),
            (got.last_dod, want.last_dod),
        ] {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    fn check(battery: &Battery, fade: &Fade, legs: &[NominalLeg], opts: &LifetimeOptions) {
        let got = crate::with_law!(fade, |law| simulate_nominal_legs(battery, law, legs, opts));
        assert_eq!(got.len(), legs.len());
        for (m, g) in legs.iter().zip(&got) {
            let want = crate::with_law!(fade, |law| simulate(battery, law, m, opts, None));
            assert_bit_identical(g, &want);
        }
    }

    #[test]
    fn the_paper_scenarios_equal_the_engine_bit_for_bit_with_every_stop() {
        let speeds: Vec<f64> = (0..37).map(|k| 50.0 + 5.0 * f64::from(k)).collect();
        let s = ScenarioSpec::default().validate().unwrap();
        let mut stops = std::collections::HashSet::new();
        for (leg_km, cap) in [(50.0, 1_000_000), (50.0, 2000), (120.0, 1_000_000)] {
            let (b, l) = legs(leg_km, &speeds, DodPolicy::PAPER);
            let opts = LifetimeOptions::with_max_cycles(cap).unwrap();
            for f in &s.fades {
                check(&b, &f.fade, &l, &opts);
                let got =
                    crate::with_law!(&f.fade, |law| simulate_nominal_legs(&b, law, &l, &opts));
                stops.extend(got.iter().map(|g| g.stop));
            }
        }
        // End of life, DOD limit, cycle cap and infeasible all occur.
        assert_eq!(stops.len(), 4, "{stops:?}");
    }

    #[test]
    fn a_law_that_never_fades_is_not_flown_to_the_cap() {
        let (b, l) = legs(50.0, &[100.0, 120.0], DodPolicy::PAPER);
        let opts = LifetimeOptions::with_max_cycles(50_000_000).unwrap();
        let got = simulate_nominal_legs(&b, &Linear { alpha: 0.0 }, &l, &opts);
        assert!(got.iter().all(|g| g.cycles == 50_000_000));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn random_laws_legs_and_limits_equal_the_engine(
            law in 0usize..3, alpha in 1e-5f64..5e-3, alpha_exp in 1e-7f64..1e-4,
            beta in 200.0f64..5000.0, leg_km in 5.0f64..150.0, n in 1usize..40,
            v0 in 40.0f64..150.0, dv in 0.5f64..6.0, dod_max in 0.2f64..1.0,
            first in proptest::bool::ANY, cap in 1u64..30_000,
        ) {
            let fade = match law {
                0 => Fade::Linear(Linear { alpha: alpha * 1e-2 }),
                1 => Fade::Sqrt(Sqrt { alpha }),
                _ => Fade::SqrtExp(SqrtExp { alpha, alpha_exp, beta }),
            };
            let dod_ref = if first { DodRef::FirstFlight } else { DodRef::Design };
            let speeds: Vec<f64> = (0..n).map(|k| v0 + dv * k as f64).collect();
            let (b, l) = legs(leg_km, &speeds, DodPolicy::new(dod_max, dod_ref).unwrap());
            check(&b, &fade, &l, &LifetimeOptions::with_max_cycles(cap).unwrap());
        }
    }
}

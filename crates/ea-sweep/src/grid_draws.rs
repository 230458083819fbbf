//! The grid optimum of one Monte Carlo draw, flying only the speeds that can be best.
//!
//! A draw of `optimize --mission uam --draws N` needs of its grid optimum only the best
//! (battery, speed), each battery's best speed and flights, and each battery's flights at the
//! nominal best speed ([`DrawOptimum`]); [`crate::uam::grid_optimum`] flies every speed with
//! every battery to find them. On nominal-voltage fixed legs most of those lives provably cannot
//! be best, and [`draw_optimum`] skips them; the answer is the same, exactly.
//!
//! # The bound
//!
//! A nominal-voltage leg draws the same charge `q` every flight, so with `c = Q0 k q` (`k` the
//! stress per DOD, [`ea_model::mission::NominalLeg::stress_per_dod`]) the engine flies
//! (`u_n` the law's unit decrement, `ea_model::lifetime::lanes`)
//!
//! ```text
//! Q(n+1) = Q(n) − c u_n / Q(n),   flight n flown iff Q(n) ≥ Q_stop = max(SOH_eol Q0, q/DOD_max)
//! ```
//!
//! (and `n ≤ max_cycles`). Squaring, `Q(n+1)² = Q(n)² − 2 c u_n + (c u_n/Q(n))²`, so a life that
//! flies `n` flights has `Q(m) ≥ Q_stop` for `m ≤ n` and
//!
//! ```text
//! 2 c S(n−1) ≤ Q0² − Q_stop² + (c² / Q_stop²) U(n−1),   S(m) = Σ_{j≤m} u_j,   U(m) = Σ_{j≤m} u_j².
//! ```
//!
//! In floating point each flight rounds its decrement (four operations) and its subtraction, so
//! the test is made with a relative margin `4 (n + 16) ε + 10⁻¹²` on both sides (the
//! subtractions' `(1 + ε)^{2n}`, the decrement's `4.5 ε`, the summation of `S` by the same
//! cursor the engine uses) and `Q_stop` lowered by 10⁻¹² (the DOD limit is tested as
//! `q/Q ≤ DOD_max`). A speed that fails the test flies fewer than `n` flights.
//!
//! # The search
//!
//! Per battery type: fly the speed of the largest `(Q0² − Q_stop²)/c` (the continuous life's
//! rank, the same for every law) and the nominal best speed; with `N` the most flights flown so
//! far, fly every other speed that passes the test for `n = N` (it might reach `N`: ties matter,
//! the first speed wins), and repeat until none is left. Every speed not flown flies fewer than
//! `N` flights, so each battery's best speed and flights are exactly those of the full grid. In
//! the paper's study (151 speeds, 50 km leg) the test leaves 1–3 speeds per battery and draw.
//!
//! Anything else — a pack (voltage-aware legs), a segments mission, a resistance law, a law that
//! never fades, a battery that flies no speed, a life that reaches the cycle cap, a value that is
//! not finite — takes the full grid ([`crate::uam::grid_optimum`]), as does `exact`.

use ea_model::fade::{FadeCursor, FadeLaw};
use ea_model::lifetime::{Engine, LifetimeOptions, LifetimeSummary, StopReason, fly};
use ea_model::mission::{AnyMission, MissionSpec};
use ea_model::params::{NamedFade, Scenario};
use ea_model::with_law;

use crate::Error;
use crate::uam::GridOptimum;

/// What a draw of a grid optimum's Monte Carlo keeps of the optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawOptimum {
    /// The best battery (index in scenario order) and speed (index in the grid) overall (ties:
    /// the first speed, then the first battery), its flights and total distance, km.
    pub best: (usize, usize, u64, f64),
    /// Per battery type: its best speed's index and flights (ties: the first speed); `None` for
    /// one that flies at no speed.
    pub per_battery: Vec<Option<(usize, u64)>>,
    /// Per battery type: flights at the nominal best speed (index `at` of the grid).
    pub at_nominal: Vec<u64>,
}

impl DrawOptimum {
    /// The draw's part of a full grid optimum `o` (`at`: the nominal best speed's index).
    pub fn of(o: &GridOptimum, at: usize) -> Self {
        let speed_index = |v: f64| o.per_speed.iter().position(|r| r.speed_kmh == v);
        let law_index = |n: &str| o.scenario_names.iter().position(|x| x == n);
        let per_battery = o
            .scenario_names
            .iter()
            .map(|n| {
                o.best_per_scenario
                    .iter()
                    .find(|b| &b.scenario == n)
                    .and_then(|b| Some((speed_index(b.speed_kmh)?, b.flights)))
            })
            .collect();
        Self {
            best: (
                law_index(&o.best.scenario).unwrap_or(usize::MAX),
                speed_index(o.best.speed_kmh).unwrap_or(usize::MAX),
                o.best.flights,
                o.best.distance_km,
            ),
            per_battery,
            at_nominal: o.per_speed[at]
                .scenarios
                .iter()
                .map(|s| s.flights)
                .collect(),
        }
    }

    /// The battery with the most flights at the nominal best speed (ties: the first), `None`
    /// when none flies there.
    pub fn best_at_nominal(&self) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, &f) in self.at_nominal.iter().enumerate() {
            if f > 0 && best.is_none_or(|b| f > self.at_nominal[b]) {
                best = Some(i);
            }
        }
        best
    }
}

/// The [`DrawOptimum`] of `mission` over `speeds_kmh` on `scenario` (`at`: the index of the
/// nominal best speed), equal to [`DrawOptimum::of`] the full [`crate::uam::grid_optimum`];
/// flying only the speeds that can be best (module docs) unless `exact`.
///
/// # Errors
/// As [`crate::uam::grid_optimum`], and `at` outside the grid.
pub fn draw_optimum(
    scenario: &Scenario,
    mission: &MissionSpec,
    speeds_kmh: &[f64],
    at: usize,
    options: &LifetimeOptions,
    exact: bool,
) -> Result<DrawOptimum, Error> {
    if at >= speeds_kmh.len() {
        return Err(Error::invalid(
            "speed",
            format!(
                "the nominal best speed's index {at} is outside the grid of {} speeds",
                speeds_kmh.len()
            ),
        ));
    }
    let legs = crate::uam::grid_legs(scenario, mission, speeds_kmh)?;
    if !exact && let Some(d) = pruned(scenario, &legs, at, options) {
        return Ok(d);
    }
    let o = crate::uam::grid_optimum_of(scenario, mission, speeds_kmh, &legs, options)?;
    Ok(DrawOptimum::of(&o, at))
}

/// What the bound needs of one leg.
#[derive(Debug, Clone, Copy)]
struct LegBound {
    /// `c = Q0 k q`, C².
    c: f64,
    /// `Q_stop`, lowered by the margin, C.
    q_stop: f64,
    /// `(Q0² − Q_stop²)/c`: the continuous life's rank.
    rank: f64,
}

/// Relative margin of the bound's test after `n` flights (module docs).
fn margin(n: u64) -> f64 {
    4.0 * (n as f64 + 16.0) * f64::EPSILON + 1e-12
}

/// Whether a life on the leg `b` of a pack of `q0` coulombs may fly `n` flights, given the sums
/// `S(n−1) = sum` and `U(n−1) = squares` of the first `n − 1` unit decrements (module docs). A
/// test that is not a number answers yes.
fn may_fly(b: &LegBound, q0: f64, n: u64, sum: f64, squares: f64) -> bool {
    let e = margin(n);
    let lhs = 2.0 * b.c * sum * (1.0 - e);
    let rhs = q0 * q0 * (1.0 + e) - b.q_stop * b.q_stop
        + b.c * b.c * squares * (1.0 + e) / (b.q_stop * b.q_stop);
    lhs <= rhs || lhs.is_nan() || rhs.is_nan()
}

/// The draw's optimum with only the speeds that can be best flown, or `None` where the bound
/// does not apply (module docs).
fn pruned(
    scenario: &Scenario,
    legs: &[AnyMission],
    at: usize,
    options: &LifetimeOptions,
) -> Option<DrawOptimum> {
    let battery = &scenario.battery;
    let q0 = battery.capacity_c();
    let eol_q = battery.eol_soh() * q0;
    let lower = 1.0 - 1e-12;
    let bounds: Vec<LegBound> = legs
        .iter()
        .map(|m| {
            let AnyMission::NominalLeg(l) = m else {
                return None;
            };
            let q = l.charge_c();
            let c = q0 * l.stress_per_dod() * q;
            let q_stop = eol_q.max(q / l.policy().dod_max()) * lower;
            let rank = (q0 * q0 - q_stop * q_stop) / c;
            (c.is_finite() && c > 0.0 && q_stop.is_finite() && q_stop > 0.0 && rank.is_finite())
                .then_some(LegBound { c, q_stop, rank })
        })
        .collect::<Option<_>>()?;
    if !(q0.is_finite() && q0 > 0.0) {
        return None;
    }
    // The first batch: the nominal best speed and the best ranked ones. One vector pass of the
    // lanes flies up to 16 lives in about the time of one (the division's latency bounds a
    // life), so a batch that holds every speed that can be best saves a second pass.
    let mut ranked: Vec<usize> = (0..bounds.len()).collect();
    ranked.sort_by(|&a, &b| bounds[b].rank.total_cmp(&bounds[a].rank));
    let mut first: Vec<usize> = vec![at];
    first.extend(
        ranked
            .iter()
            .copied()
            .filter(|&i| i != at)
            .take(FIRST_BATCH - 1),
    );
    let mut per_battery = Vec::with_capacity(scenario.fades.len());
    let mut at_nominal = Vec::with_capacity(scenario.fades.len());
    let mut best: Option<(usize, usize, u64, f64)> = None;
    for (j, f) in scenario.fades.iter().enumerate() {
        if Engine::for_missions(legs, f.resistance.as_ref()) != Engine::NominalLanes {
            return None;
        }
        let lives = with_law!(&f.fade, |law| battery_lives(
            scenario, f, law, legs, &bounds, &first, options
        ))?;
        let n_max = lives.iter().flatten().map(|s| s.cycles).max()?;
        let i = lives
            .iter()
            .position(|s| s.is_some_and(|s| s.cycles == n_max))?;
        per_battery.push(Some((i, n_max)));
        at_nominal.push(lives[at].map(|s| s.cycles)?);
        // Ties: the first speed, then the first battery.
        if best.is_none_or(|(_, bi, bn, _)| n_max > bn || (n_max == bn && i < bi)) {
            let km = lives[i].map(|s| s.total_distance_m / 1000.0)?;
            best = Some((j, i, n_max, km));
        }
    }
    Some(DrawOptimum {
        best: best?,
        per_battery,
        at_nominal,
    })
}

/// Lives flown in the first batch of each battery type: the nominal best speed and the best
/// ranked others.
const FIRST_BATCH: usize = 6;

/// The lives of battery type `fade` (law `law`) at the speeds that can be best and at `start`
/// (module docs); `None` where a life ends otherwise than by end of life, the DOD limit or
/// infeasibility, or no speed flies.
fn battery_lives<L: FadeLaw>(
    scenario: &Scenario,
    fade: &NamedFade,
    law: &L,
    legs: &[AnyMission],
    bounds: &[LegBound],
    start: &[usize],
    options: &LifetimeOptions,
) -> Option<Vec<Option<LifetimeSummary>>> {
    if law.never_fades() {
        return None;
    }
    let q0 = scenario.battery.capacity_c();
    let mut lives: Vec<Option<LifetimeSummary>> = vec![None; legs.len()];
    let mut todo: Vec<usize> = start.to_vec();
    // The running sums S(m) and U(m) of the law's unit decrements, by the engine's cursor.
    let (mut cursor, mut m, mut sum, mut squares) = (law.cursor(), 0u64, 0.0f64, 0.0f64);
    while !todo.is_empty() {
        let part: Vec<AnyMission> = todo.iter().map(|&i| legs[i].clone()).collect();
        for (&i, s) in todo
            .iter()
            .zip(fly(&scenario.battery, fade, &part, options))
        {
            if !matches!(
                s.stop,
                StopReason::EndOfLife | StopReason::DodLimit | StopReason::Infeasible
            ) {
                return None;
            }
            lives[i] = Some(s);
        }
        let n = lives.iter().flatten().map(|s| s.cycles).max()?;
        if n == 0 {
            return None;
        }
        while m + 1 < n {
            let u = cursor.unit();
            sum += u;
            squares += u * u;
            m += 1;
        }
        todo = (0..legs.len())
            .filter(|&i| lives[i].is_none() && may_fly(&bounds[i], q0, n, sum, squares))
            .collect();
    }
    Some(lives)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ea_model::mission::{DodRef, FixedLegSpec};
    use ea_model::params::ScenarioSpec;
    use proptest::prelude::*;

    /// The default scenario with each law's α times `factors`, the capacity and end-of-life
    /// SOH given.
    fn scenario(factors: [f64; 3], capacity_ah: f64, eol_soh: f64) -> Scenario {
        let mut spec = ScenarioSpec::default();
        for (f, k) in spec.fade.iter_mut().zip(factors) {
            f.alpha *= k;
        }
        spec.battery.capacity_ah = capacity_ah;
        spec.battery.eol_soh = eol_soh;
        spec.validate().unwrap()
    }

    fn leg(leg_km: f64, dod_max: f64, first_flight: bool) -> MissionSpec {
        MissionSpec::FixedLeg(FixedLegSpec {
            leg_km,
            dod_max,
            dod_ref: if first_flight {
                DodRef::FirstFlight
            } else {
                DodRef::Design
            },
            charge: None,
        })
    }

    fn grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
        crate::sweep::speed_grid(lo, hi, step).unwrap()
    }

    #[test]
    fn the_paper_study_flies_a_few_speeds_per_battery_and_gives_the_full_grids_answer() {
        let s = scenario([1.0, 1.0, 1.0], 80.0, 0.8);
        let (m, speeds) = (leg(50.0, 0.5, false), grid(50.0, 200.0, 1.0));
        let opts = LifetimeOptions::default();
        let legs = crate::uam::grid_legs(&s, &m, &speeds).unwrap();
        let full = crate::uam::grid_optimum(&s, &m, &speeds, &opts).unwrap();
        let at = speeds
            .iter()
            .position(|&v| v == full.best.speed_kmh)
            .unwrap();
        let d = pruned(&s, &legs, at, &opts).expect("the bound applies");
        assert_eq!(d, DrawOptimum::of(&full, at));
        assert_eq!(d, draw_optimum(&s, &m, &speeds, at, &opts, true).unwrap());
        // Fewer than 6 of the 151 lives of each battery are flown.
        let bounds: Vec<LegBound> = legs
            .iter()
            .map(|l| {
                let AnyMission::NominalLeg(l) = l else {
                    unreachable!()
                };
                let (q0, q) = (s.battery.capacity_c(), l.charge_c());
                let c = q0 * l.stress_per_dod() * q;
                let q_stop =
                    (s.battery.eol_soh() * q0).max(q / l.policy().dod_max()) * (1.0 - 1e-12);
                LegBound {
                    c,
                    q_stop,
                    rank: (q0 * q0 - q_stop * q_stop) / c,
                }
            })
            .collect();
        for (j, f) in s.fades.iter().enumerate() {
            let lives = with_law!(&f.fade, |law| battery_lives(
                &s,
                f,
                law,
                &legs,
                &bounds,
                &[at],
                &opts
            ))
            .unwrap();
            let flown = lives.iter().flatten().count();
            assert!(flown < 6, "{}: {flown} lives flown", f.name);
            // and the batch's lives are each the full grid's.
            for (i, l) in lives.iter().enumerate() {
                if let Some(l) = l {
                    assert_eq!(l.cycles, full.per_speed[i].scenarios[j].flights);
                }
            }
        }
    }

    #[test]
    fn a_speed_that_fails_the_test_flies_fewer_flights() {
        // The test's soundness on every speed of a grid: for n = its own flights + 1 a life
        // must fail it, and pass it for n = its flights.
        let s = scenario([1.0, 1.0, 1.0], 80.0, 0.8);
        let speeds = grid(60.0, 200.0, 5.0);
        for m in [
            leg(50.0, 0.5, false),
            leg(30.0, 0.3, true),
            leg(80.0, 0.9, false),
        ] {
            let legs = crate::uam::grid_legs(&s, &m, &speeds).unwrap();
            let q0 = s.battery.capacity_c();
            for f in &s.fades {
                let lives = fly(&s.battery, f, &legs, &LifetimeOptions::default());
                for (l, life) in legs.iter().zip(&lives) {
                    let AnyMission::NominalLeg(l) = l else {
                        unreachable!()
                    };
                    let q = l.charge_c();
                    let c = q0 * l.stress_per_dod() * q;
                    let q_stop =
                        (s.battery.eol_soh() * q0).max(q / l.policy().dod_max()) * (1.0 - 1e-12);
                    let b = LegBound {
                        c,
                        q_stop,
                        rank: 0.0,
                    };
                    let sums = |n: u64| {
                        with_law!(&f.fade, |law| {
                            let mut cur = law.cursor();
                            let (mut s, mut squares) = (0.0f64, 0.0f64);
                            for _ in 1..n {
                                let u = cur.unit();
                                s += u;
                                squares += u * u;
                            }
                            (s, squares)
                        })
                    };
                    let n = life.cycles;
                    if n > 0 {
                        let (sum, squares) = sums(n);
                        assert!(may_fly(&b, q0, n, sum, squares), "{} {n}", f.name);
                    }
                    // The bound is tight: two flights more already fail it.
                    let (sum, squares) = sums(n + 2);
                    if n > 100 {
                        assert!(!may_fly(&b, q0, n + 2, sum, squares), "{} {n}", f.name);
                    }
                }
            }
        }
    }

    #[test]
    fn what_the_bound_does_not_cover_takes_the_full_grid() {
        let opts = LifetimeOptions::default();
        let speeds = grid(80.0, 140.0, 5.0);
        // A cycle cap reached by the best life.
        let s = scenario([1.0, 1.0, 1.0], 80.0, 0.8);
        let capped = LifetimeOptions::with_max_cycles(500).unwrap();
        let m = leg(50.0, 0.5, false);
        let legs = crate::uam::grid_legs(&s, &m, &speeds).unwrap();
        assert!(pruned(&s, &legs, 3, &capped).is_none());
        assert!(pruned(&s, &legs, 3, &opts).is_some());
        let full = crate::uam::grid_optimum(&s, &m, &speeds, &capped).unwrap();
        assert_eq!(
            draw_optimum(&s, &m, &speeds, 3, &capped, false).unwrap(),
            DrawOptimum::of(&full, 3)
        );
        // No speed flies: the full grid's error.
        let m = leg(500.0, 0.5, false);
        let e = draw_optimum(&s, &m, &speeds, 0, &opts, false).unwrap_err();
        assert!(e.is_infeasible(), "{e}");
        assert!(draw_optimum(&s, &leg(50.0, 0.5, false), &speeds, 99, &opts, false).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// The pruned draw equals the full grid's on random batteries, legs, DOD limits and
        /// references, end-of-life SOH and nominal speeds (lives kept short for debug builds).
        #[test]
        fn the_pruned_draw_is_the_full_grids(
            k in prop::array::uniform3(2.0f64..12.0),
            capacity_ah in 40.0f64..140.0,
            eol_soh in 0.6f64..0.9,
            leg_km in 10.0f64..90.0,
            dod_max in 0.25f64..1.0,
            first_flight in any::<bool>(),
            lo in 50.0f64..90.0,
            at_frac in 0.0f64..1.0,
        ) {
            let s = scenario(k, capacity_ah, eol_soh);
            let m = leg(leg_km, dod_max, first_flight);
            let speeds = grid(lo, lo + 80.0, 2.0);
            let at = ((speeds.len() - 1) as f64 * at_frac) as usize;
            let opts = LifetimeOptions::default();
            let fast = draw_optimum(&s, &m, &speeds, at, &opts, false);
            let full = crate::uam::grid_optimum(&s, &m, &speeds, &opts);
            match (fast, full) {
                (Ok(d), Ok(o)) => {
                    prop_assert_eq!(d, DrawOptimum::of(&o, at));
                    // … and was found by the bound, not by the full grid.
                    let legs = crate::uam::grid_legs(&s, &m, &speeds).unwrap();
                    prop_assert!(pruned(&s, &legs, at, &opts).is_some());
                }
                (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string()),
                (a, b) => prop_assert!(false, "{:?} vs {:?}", a, b.map(|o| DrawOptimum::of(&o, at))),
            }
        }
    }
}

//! Optimal cruise speed for total lifetime endurance or range (Paek, Kim & Raj, Section 4).
//!
//! Objective, for one fade scenario flown to full discharge at constant speed `v` until end of
//! life (`N(v)` cycles, capacity `Q_k` at cycle `k`, current `I(v)` of Eq. 4):
//!
//! ```text
//! endurance   E(v) = Σ_{k=1}^{N(v)} Q_k / I(v)
//! range       R(v) = v · E(v)
//! ```
//!
//! Without fade the maxima are Eq. 6 and Eq. 9. With fade, `N(v)` is an integer, so `E` and `R`
//! jump by one flight wherever a cycle is gained or lost, and a 1-D optimiser could stop on any
//! of those teeth. The optimiser therefore maximises the continuous envelope
//! ([`ea_model::lifetime::LifetimeSummary::continuous_totals`]: only the part of the last flight
//! flown above end of life counts), whose maximum lies within a fraction of a cycle's speed
//! change of the best integer-cycle speed, and reports the integer-cycle totals at that speed.
//!
//! Method: a parallel scan of the speed bounds on a grid (default 1 km/h) brackets the best
//! grid point; argmin's Brent method then refines the envelope inside `[v_{i−1}, v_{i+1}]` ∩
//! bounds to 10⁻⁴ km/h. The integer-cycle maximum sits where a cycle is just gained, within a
//! fraction of a km/h of the envelope's maximum, so a final parallel scan of the integer-cycle
//! totals at 0.01 km/h within ±1 km/h of it (inside the bounds) picks the reported speed. The
//! result says whether the optimum sits on a bound.

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use ea_model::lifetime::{LifetimeOptions, LifetimeSummary};
use ea_model::mission::AnyMission;
use ea_model::params::{NamedFade, Scenario, ScenarioSpec};
use rayon::prelude::*;
use serde::Serialize;

use crate::Error;
use crate::sweep::{SweepRow, full_discharge_lifetime, row, scenarios_for_capacities, speed_grid};
use crate::table::SharedText;

/// What to maximise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// Total lifetime flight time.
    Endurance,
    /// Total lifetime distance.
    Range,
    /// Flights to end of life (a fixed leg or a segments mission: on a grid of speeds,
    /// [`crate::uam::grid_optimum`]).
    Flights,
}

impl Objective {
    /// `endurance` or `range`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Objective::Endurance => "endurance",
            Objective::Range => "range",
            Objective::Flights => "flights",
        }
    }
}

/// Speed bounds and scan step, km/h.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpeedBounds {
    /// Lower bound, km/h.
    pub min_kmh: f64,
    /// Upper bound, km/h.
    pub max_kmh: f64,
    /// Step of the bracketing scan, km/h.
    pub step_kmh: f64,
}

impl Default for SpeedBounds {
    /// The paper's 50–150 km/h with a 1 km/h scan.
    fn default() -> Self {
        Self {
            min_kmh: 50.0,
            max_kmh: 150.0,
            step_kmh: 1.0,
        }
    }
}

/// The optimum of one scenario: the row of `eaplan optimize`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimumRow {
    /// Fade scenario name.
    pub scenario: SharedText,
    /// Beginning-of-life capacity, Ah.
    pub capacity_ah: f64,
    /// `endurance` or `range`.
    pub objective: &'static str,
    /// Optimal cruise speed, km/h.
    pub speed_kmh: f64,
    /// Current at that speed, A.
    pub current_a: f64,
    /// `I / I_1C`.
    pub c_rate: f64,
    /// Cycles to end of life at that speed.
    pub cycles: u64,
    /// Total lifetime endurance, h.
    pub total_endurance_h: f64,
    /// Total lifetime range, km.
    pub total_range_km: f64,
    /// Why the life ended.
    pub end_reason: &'static str,
    /// Whether the optimum sits on a speed bound (the true optimum may lie outside).
    pub at_bound: bool,
}

impl OptimumRow {
    /// The optimum whose life at the optimal speed is the sweep row `r` (the same columns, as
    /// [`crate::sweep::row`] computes them), of `objective`, on a bound or not.
    fn of(r: SweepRow, objective: Objective, at_bound: bool) -> Self {
        Self {
            scenario: r.scenario,
            capacity_ah: r.capacity_ah,
            objective: objective.as_str(),
            speed_kmh: r.speed_kmh,
            current_a: r.current_a,
            c_rate: r.c_rate,
            cycles: r.cycles,
            total_endurance_h: r.total_endurance_h,
            total_range_km: r.total_range_km,
            end_reason: r.end_reason,
            at_bound,
        }
    }
}

struct Problem<'a> {
    scenario: &'a Scenario,
    fade: &'a NamedFade,
    objective: Objective,
    options: &'a LifetimeOptions,
}

impl Problem<'_> {
    /// The continuous objective (to maximise) at `speed_kmh`.
    fn value(&self, speed_kmh: f64) -> Result<f64, Error> {
        let (_, s) = full_discharge_lifetime(self.scenario, self.fade, speed_kmh, self.options)?;
        let (t, x) = s.continuous_totals();
        Ok(self.pick(t, x))
    }

    /// The continuous objective of the life on a mission already built.
    fn value_on(&self, mission: &AnyMission) -> Result<f64, Error> {
        let s = crate::study::life(self.scenario, self.fade, mission, self.options, None)?;
        let (t, x) = s.continuous_totals();
        Ok(self.pick(t, x))
    }

    /// The integer-cycle objective at `speed_kmh`.
    fn discrete_value(&self, speed_kmh: f64) -> Result<f64, Error> {
        let (_, s) = full_discharge_lifetime(self.scenario, self.fade, speed_kmh, self.options)?;
        Ok(self.pick(s.total_duration_s, s.total_distance_m))
    }

    fn pick(&self, duration_s: f64, distance_m: f64) -> f64 {
        match self.objective {
            Objective::Endurance => duration_s / 3600.0,
            Objective::Range | Objective::Flights => distance_m / 1000.0,
        }
    }
}

/// Half-width (km/h) and step (km/h) of the final integer-cycle polish around the envelope's
/// optimum.
const POLISH_HALF_WIDTH_KMH: f64 = 1.0;
const POLISH_STEP_KMH: f64 = 0.01;

impl CostFunction for Problem<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, speed_kmh: &f64) -> Result<f64, argmin::core::Error> {
        self.value(*speed_kmh)
            .map(|v| -v)
            .map_err(|e| argmin::core::Error::msg(e.to_string()))
    }
}

/// Speed within this distance of a bound (km/h) counts as on the bound.
const BOUND_TOL_KMH: f64 = 1e-3;

/// The optimal speed of one fade scenario.
///
/// # Errors
/// Invalid bounds, or a failure of the optimiser.
pub fn optimize_scenario(
    scenario: &Scenario,
    fade: &NamedFade,
    objective: Objective,
    bounds: &SpeedBounds,
    options: &LifetimeOptions,
) -> Result<OptimumRow, Error> {
    optimize_on(scenario, fade, objective, bounds, None, options).map(|o| o.0)
}

/// [`optimize_scenario`] on the missions of the scan grid when the caller built them already
/// (`grid_missions`, one per grid speed, in order), and the optimum's mission and life too.
fn optimize_on(
    scenario: &Scenario,
    fade: &NamedFade,
    objective: Objective,
    bounds: &SpeedBounds,
    grid_missions: Option<&[AnyMission]>,
    options: &LifetimeOptions,
) -> Result<(OptimumRow, AnyMission, LifetimeSummary), Error> {
    let grid = speed_grid(bounds.min_kmh, bounds.max_kmh, bounds.step_kmh)?;
    let problem = Problem {
        scenario,
        fade,
        objective,
        options,
    };
    let values: Vec<f64> = match grid_missions.filter(|m| m.len() == grid.len()) {
        Some(built) => built
            .par_iter()
            .map(|m| problem.value_on(m))
            .collect::<Result<_, _>>()?,
        None => grid
            .par_iter()
            .map(|&v| problem.value(v))
            .collect::<Result<_, _>>()?,
    };
    let (i_best, _) = values
        .iter()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |acc, (i, &f)| {
                if f > acc.1 { (i, f) } else { acc }
            },
        );
    let lo = if i_best == 0 {
        bounds.min_kmh
    } else {
        grid[i_best - 1]
    };
    let hi = if i_best + 1 == grid.len() {
        bounds.max_kmh
    } else {
        grid[i_best + 1]
    };
    let mut best_v = grid[i_best];
    let best_f = values[i_best];
    if hi > lo {
        let solver = BrentOpt::new(lo, hi).set_tolerance(f64::EPSILON.sqrt(), 1e-4);
        let res = Executor::new(
            Problem {
                scenario,
                fade,
                objective,
                options,
            },
            solver,
        )
        .configure(|s| s.max_iters(200))
        .run()
        .map_err(|e| Error::Optimizer(e.to_string()))?;
        let state = res.state();
        if let Some(v) = state.best_param
            && -state.best_cost > best_f
        {
            best_v = v;
        }
    }
    // Brent never evaluates the bracket ends; the bounds themselves were scanned above.
    for b in [bounds.min_kmh, bounds.max_kmh] {
        if (best_v - b).abs() < BOUND_TOL_KMH {
            best_v = b;
        }
    }
    // Polish on the integer-cycle totals: the envelope optimum itself stays a candidate.
    let n = (POLISH_HALF_WIDTH_KMH / POLISH_STEP_KMH).round() as i64;
    let mut candidates: Vec<f64> = (-n..=n)
        .map(|k| best_v + k as f64 * POLISH_STEP_KMH)
        .filter(|v| *v >= bounds.min_kmh && *v <= bounds.max_kmh)
        .collect();
    candidates.extend(
        [bounds.min_kmh, bounds.max_kmh]
            .iter()
            .filter(|b| (*b - best_v).abs() <= POLISH_HALF_WIDTH_KMH),
    );
    let scored: Vec<(f64, f64)> = candidates
        .par_iter()
        .map(|&v| problem.discrete_value(v).map(|f| (v, f)))
        .collect::<Result<_, _>>()?;
    let centre = best_v;
    if let Some(&(v, _)) = scored.iter().max_by(|a, b| {
        a.1.total_cmp(&b.1)
            // Ties: the speed nearest the envelope optimum.
            .then_with(|| (b.0 - centre).abs().total_cmp(&(a.0 - centre).abs()))
    }) {
        best_v = v;
    }
    let at_bound = best_v == bounds.min_kmh || best_v == bounds.max_kmh;
    let (m, s) = full_discharge_lifetime(scenario, fade, best_v, options)?;
    let row = OptimumRow::of(
        row(scenario, &fade.name, best_v, &m, &s),
        objective,
        at_bound,
    );
    Ok((row, m, s))
}

/// The optimum of every fade scenario of `spec`, for each capacity (empty: the spec's own), in
/// input order.
///
/// # Errors
/// Invalid bounds or capacities, an unphysical spec, or an optimiser failure.
pub fn optimize(
    spec: &ScenarioSpec,
    objective: Objective,
    bounds: &SpeedBounds,
    capacities_ah: &[f64],
    options: &LifetimeOptions,
) -> Result<Vec<OptimumRow>, Error> {
    optimize_checked(spec, objective, bounds, capacities_ah, options).map(|(r, _)| r)
}

/// [`optimize`] with the warnings of its answer: the model's plausibility at each optimum and
/// each block's validity envelope, from the lives flown there (nothing is flown again). The
/// missions of the scan grid are built once, for the up-front check that a pack can start
/// somewhere (audit F14), and the scan flies them.
///
/// # Errors
/// As [`optimize`].
pub fn optimize_checked(
    spec: &ScenarioSpec,
    objective: Objective,
    bounds: &SpeedBounds,
    capacities_ah: &[f64],
    options: &LifetimeOptions,
) -> Result<(Vec<OptimumRow>, Vec<String>), Error> {
    if objective == Objective::Flights {
        return Err(Error::invalid(
            "objective",
            "flights applies to a fixed-leg or segments mission: a full discharge maximises the \
             lifetime range or endurance",
        ));
    }
    let grid = speed_grid(bounds.min_kmh, bounds.max_kmh, bounds.step_kmh)?;
    let scenarios = scenarios_for_capacities(spec, capacities_ah)?;
    // The missions of the scan grid: checks the speeds and that a pack can start somewhere
    // (bad input otherwise), before any optimisation; the scan then flies these.
    let built: Vec<Vec<AnyMission>> = scenarios
        .iter()
        .map(|s| {
            crate::study::missions(s, &ea_model::mission::MissionSpec::full_discharge(), &grid)
        })
        .collect::<Result<_, _>>()?;
    let tasks: Vec<(usize, usize)> = scenarios
        .iter()
        .enumerate()
        .flat_map(|(ci, s)| (0..s.fades.len()).map(move |fi| (ci, fi)))
        .collect();
    let found: Vec<(OptimumRow, AnyMission, LifetimeSummary)> = tasks
        .par_iter()
        .map(|&(ci, fi)| {
            let s = &scenarios[ci];
            optimize_on(
                s,
                &s.fades[fi],
                objective,
                bounds,
                Some(&built[ci]),
                options,
            )
        })
        .collect::<Result<_, _>>()?;
    let mut warnings: Vec<String> = Vec::new();
    for (ci, s) in scenarios.iter().enumerate() {
        let mine: Vec<(usize, &(OptimumRow, AnyMission, LifetimeSummary))> = tasks
            .iter()
            .zip(&found)
            .filter(|(t, _)| t.0 == ci)
            .map(|(t, f)| (t.1, f))
            .collect();
        let points: Vec<(f64, f64)> = mine
            .iter()
            .map(|(_, f)| (f.0.speed_kmh, f.0.c_rate))
            .collect();
        let samples: Vec<crate::study::EnvelopeSample> = mine
            .iter()
            .map(|(fi, f)| crate::study::EnvelopeSample {
                fade: *fi,
                flights: Some(f.2.cycles as f64),
                c_rate: Some(f.1.c_rate()),
                first_dod: Some(f.2.first_dod),
            })
            .collect();
        let new = crate::study::plausibility_warnings_at(s, &points)
            .into_iter()
            .chain(crate::study::envelope_warnings_of(
                &s.fades, "lives", &samples,
            ));
        for w in new {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
    }
    Ok((found.into_iter().map(|f| f.0).collect(), warnings))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::full_discharge_lifetime;

    #[test]
    fn bound_is_reported() {
        let spec = ScenarioSpec::default();
        let b = SpeedBounds {
            min_kmh: 60.0,
            max_kmh: 90.0,
            step_kmh: 1.0,
        };
        let rows = optimize(&spec, Objective::Endurance, &b, &[], &Default::default()).unwrap();
        for r in rows {
            assert!(r.at_bound, "{r:?}");
            assert_eq!(r.speed_kmh, 90.0);
        }
    }

    #[test]
    fn optimum_beats_its_neighbours() {
        let s = ScenarioSpec::default().validate().unwrap();
        let opts = LifetimeOptions::default();
        for f in &s.fades {
            let r =
                optimize_scenario(&s, f, Objective::Range, &SpeedBounds::default(), &opts).unwrap();
            assert!(!r.at_bound);
            for dv in [-2.0, -1.0, 1.0, 2.0] {
                let (_, n) = full_discharge_lifetime(&s, f, r.speed_kmh + dv, &opts).unwrap();
                assert!(
                    n.total_distance_m / 1000.0 < r.total_range_km,
                    "{}: {} km/h ± {dv}",
                    f.name,
                    r.speed_kmh
                );
            }
        }
    }
}

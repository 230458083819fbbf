//! `fleet optimize`: the cruise speed of every route and the battery of every group that give
//! the lowest fleet cost per km.
//!
//! The objective is the fleet's `(cost − residual) / km` of [`crate::simulate`], everything else
//! as in the file. Faster flights draw more current: more fade stress per km (more packs) and
//! more energy per km (drag grows with v²); slower ones take more aircraft-hours per km
//! (`hourly_usd`). The best speed balances the two: the degradation-aware analogue of an
//! airline's cost index.
//!
//! Method (routes are coupled through the packs of a group that flies several of them, so they
//! are optimised jointly):
//!
//! 1. coordinate search on the speed grid: for each route in turn, every grid speed is
//!    simulated (in parallel) with the other routes at their present best, and the lowest cost
//!    kept (ties keep the present speed); then, for each group, every candidate battery is
//!    simulated at the present speeds; then, when asked ([`OptimizeOptions::policies`],
//!    [`OptimizeOptions::spares`]), every candidate `[spares] policy` and every initial spares
//!    count of the range, each with the rest at the present choice. Passes repeat until
//!    nothing changes (at most [`MAX_PASSES`]);
//! 2. argmin's Brent method refines each route's speed within one grid step either side of its
//!    grid optimum, the other routes fixed; a refined speed is kept only when it is strictly
//!    cheaper than the grid point (the cost is piecewise smooth: integer pack counts make it
//!    jump, so Brent converges on the smooth piece it starts in).
//!
//! The policy and spares searched are discrete axes of the same objective: with `[cost]
//! lost_flight_usd` a spare's capital trades against the flights it saves. The answer names the
//! policy and the spares per pack type (every group of that type, [`GroupChoice`]); a spares
//! count on an end of the range searched (its bottom only above 0) warns, and policies that
//! cost the same as the one chosen warn as a tie, not a ranking.
//!
//! The answer lies in the range searched. The search starts from the file's speeds where they
//! lie in the range and a new pack flies them, else (per route) from the flyable grid speed
//! nearest to the file's; when file speeds outside the range cost less than every fleet inside
//! it, the answer still keeps to the range and a warning says so (`saving_usd_per_km` is then
//! negative). A route that no speed of the grid can fly within `dod_max` is
//! [`Error::Infeasible`] (exit 3). A best speed at an end of the range, or next to a speed whose
//! first flight needs more than `dod_max`, is on a bound: a warning names the route
//! ([`crate::warnings`]).
//!
//! A speed at which a group's new pack cannot fly a route within `dod_max` is infeasible (cost
//! +∞) and never chosen. A route that flies a segment mission (`mission = { kind = "segments"
//! }`) has its speed searched when it has a cruise segment over a distance (`distance_km`):
//! every such segment then flies at the one speed chosen, its hover and power segments as the
//! file defines them (the mass of the aircraft, with the split its pack's, enters both). A
//! segment route without a distance cruise has no speed to choose and is flown as the file
//! defines it (`RouteChoice::optimised` false). A route flown below the stall speed (lift
//! coefficient above 2, the fixed-leg study's rule) warns, naming it and its group
//! ([`crate::warnings::route_below_stall`]).
//!
//! Cost: every evaluation is one whole fleet simulation (grid points in parallel), about
//! `passes × (routes × grid + groups × batteries) + routes × 30`; the built-in example (18 tails,
//! 8 years, 141 speeds) takes ≈ 900 simulations. For a large fleet, optimise a representative
//! sub-fleet or use a coarser `--speed` step.

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use rayon::prelude::*;
use serde::Serialize;

use crate::spec::{Overrides, Policy};
use crate::{Error, FleetSpec, sim};
use ea_model::error::fmt_short as num;

/// Most passes of the coordinate search.
pub const MAX_PASSES: usize = 6;
/// Most speeds on the grid.
pub const MAX_GRID: usize = 10_001;

/// What to search.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeOptions {
    /// Lowest speed tried, km/h.
    pub speed_min_kmh: f64,
    /// Highest speed tried, km/h.
    pub speed_max_kmh: f64,
    /// Grid step, km/h.
    pub speed_step_kmh: f64,
    /// Candidate batteries (`[[fade]]` names) for every group; `["all"]` = every one; empty =
    /// keep the file's.
    pub batteries: Vec<String>,
    /// Candidate procurement policies (`[spares] policy`) searched beside the speeds and
    /// batteries; empty = keep the file's.
    pub policies: Vec<Policy>,
    /// Initial spares per pack type tried (`[spares] initial`), `(min, max, step)`; `None` =
    /// keep the file's.
    pub spares: Option<(u32, u32, u32)>,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        Self {
            speed_min_kmh: 60.0,
            speed_max_kmh: 200.0,
            speed_step_kmh: 1.0,
            batteries: vec!["all".into()],
            policies: Vec::new(),
            spares: None,
        }
    }
}

/// The best speed of one route.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RouteChoice {
    /// Route name.
    pub route: String,
    /// `fixed-leg` or `segments`.
    pub mission: &'static str,
    /// Whether its speed was searched: a fixed leg, or a segment route with a cruise segment
    /// over a distance (all such segments fly at the one speed chosen), that some group flies.
    /// A segment route without one is flown as the file defines it.
    pub optimised: bool,
    /// The file's speed, km/h (of a segment route: its distance cruise segments' speed, the
    /// first when they differ; the route's `speed_kmh` or 0 without one).
    pub speed_kmh: f64,
    /// The best speed, km/h.
    pub best_speed_kmh: f64,
    /// Fleet cost per km with this route at the file's speed (everything else at the optimum),
    /// USD/km.
    pub cost_per_km_usd: f64,
    /// Fleet cost per km at the optimum, USD/km.
    pub best_cost_per_km_usd: f64,
}

/// The best battery of one group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupChoice {
    /// Group name.
    pub group: String,
    /// The file's battery.
    pub battery: String,
    /// The best battery.
    pub best_battery: String,
    /// With `[spares]`: the procurement policy of the answer (the file's unless searched).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best_policy: Option<&'static str>,
    /// With `[spares]`: the initial spares of the group's pack type in the answer (the file's
    /// unless searched; a pack type's pool serves every group of that type).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best_spares: Option<u32>,
}

/// The procurement policy and spares of the answer, when `[spares]` is searched.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SparesChoice {
    /// The file's policy.
    pub policy: &'static str,
    /// The best policy (among those searched).
    pub best_policy: &'static str,
    /// The file's initial spares per pack type.
    pub spares: u32,
    /// The best initial spares per pack type (within the range searched).
    pub best_spares: u32,
    /// The policies searched (empty: the file's kept).
    pub policies_searched: Vec<&'static str>,
    /// The spares range searched, `[min, max, step]` (`None`: the file's kept).
    pub spares_searched: Option<[u32; 3]>,
}

/// What [`optimize`] returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FleetOptimum {
    /// One per route, in file order.
    pub routes: Vec<RouteChoice>,
    /// One per group, in file order.
    pub groups: Vec<GroupChoice>,
    /// The policy and spares of the answer when `policies` or `spares` are searched
    /// ([`OptimizeOptions`]); `None` (no JSON key) otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spares: Option<SparesChoice>,
    /// Fleet cost per km as in the file, USD/km.
    pub file_cost_per_km_usd: f64,
    /// Fleet cost per km at the optimum, USD/km.
    pub best_cost_per_km_usd: f64,
    /// `file − best`, USD/km: ≥ 0 when every file speed lies in the range searched (the
    /// search starts from them); negative, with a warning, when file speeds outside the range
    /// cost less than every fleet inside it.
    pub saving_usd_per_km: f64,
    /// Fleet simulations run.
    pub evaluations: u64,
    /// The validity-envelope warnings of the chosen fleet ([`crate::FleetReport::warnings`]
    /// of its simulation, run once more for them); empty inside every envelope.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

struct Eval<'a> {
    spec: &'a FleetSpec,
    count: std::sync::atomic::AtomicU64,
}

impl Eval<'_> {
    /// Cost per km, +∞ when the overrides are infeasible.
    fn cost(&self, ov: &Overrides) -> Result<f64, Error> {
        self.count
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let Ok(plan) = self.spec.plan(Some(ov)) else {
            return Ok(f64::INFINITY);
        };
        // Speeds and batteries do not change the distance: a fleet that flies one (checked by
        // `optimize`) flies one at every candidate.
        Ok(sim::run(&plan)?
            .summary
            .cost_per_km_usd
            .unwrap_or(f64::INFINITY))
    }
}

impl Eval<'_> {
    /// The cost per km of the file's fleet; a fleet that flies 0 km has none, and nothing to
    /// minimise: refused.
    fn file_cost(&self, file: &Overrides) -> Result<f64, Error> {
        self.count
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let plan = self.spec.plan(Some(file))?;
        let r = sim::run(&plan)?;
        r.summary.cost_per_km_usd.ok_or_else(|| Error::Invalid {
            field: "fleet".into(),
            message: format!(
                "fleet optimize minimises the cost per km, and this fleet flies 0 km ({} power \
                 segments without a distance): give a cruise segment a distance_km, or see the \
                 cost per flight and per flight-hour of fleet simulate",
                crate::warnings::routes_fly(&plan.flown_routes())
            ),
        })
    }
}

struct Line<'a> {
    eval: &'a Eval<'a>,
    base: Overrides,
    route: usize,
}

impl CostFunction for Line<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, v: &f64) -> Result<f64, argmin::core::Error> {
        let mut ov = self.base.clone();
        ov.speeds_kmh[self.route] = *v;
        self.eval
            .cost(&ov)
            .map_err(|e| argmin::core::Error::msg(e.to_string()))
    }
}

/// Relative improvement below which a candidate does not replace the present choice.
const IMPROVE: f64 = 1e-12;

fn better(new: f64, old: f64) -> bool {
    new < old - IMPROVE * old.abs().max(1e-300)
}

/// The best speed per route and battery per group; see the [module docs](self).
///
/// # Errors
/// An invalid spec, an empty or oversized speed grid, an unknown battery name, or an optimiser
/// failure.
pub fn optimize(spec: &FleetSpec, opts: &OptimizeOptions) -> Result<FleetOptimum, Error> {
    spec.validate()?;
    let grid = speed_grid(opts)?;
    let candidates = candidate_batteries(spec, &opts.batteries)?;
    let pool = pool_axes(spec, opts)?;
    let file = file_overrides(spec);
    let flown = flown_routes(spec);
    // Refused up front when its fewest evaluations imply too much work (crate::work): the
    // file, one pass over every flown route's grid and every group's candidates.
    let fewest = 1
        + flown.iter().filter(|&&f| f).count() * grid.len()
        + spec.group.len() * candidates.len()
        + pool.policies.len()
        + pool.spares.len();
    let w = crate::work_estimate(spec)?;
    crate::work::check(
        w,
        fewest as f64,
        &format!("{fewest} fleet simulations, the fewest this search makes"),
    )?;
    let dods = spec.route_dods()?;
    let mut start = start_speeds(spec, &file, &flown, &grid, &dods, opts)?;
    pool.start(spec, &mut start);
    let eval = Eval {
        spec,
        count: 0.into(),
    };
    let file_cost = eval.file_cost(&file)?;
    let start_cost = if start == file {
        file_cost
    } else {
        eval.cost(&start)?
    };
    let mut search = Search {
        eval: &eval,
        flown: &flown,
        file: &file,
        cur: start,
        best: start_cost,
    };
    search.coordinates(&grid, &candidates, &pool)?;
    // the grid optimum decides whether the answer is on a bound (refinement moves it off the
    // grid by less than a step)
    let on_grid = search.cur.speeds_kmh.clone();
    search.refine(opts)?;
    let mut o = search.answer(file_cost, &pool)?;
    o.warnings.extend(search.refused(&candidates));
    o.warnings.extend(search.pool_warnings(&pool)?);
    o.warnings.extend(bound_warnings(
        spec, &o, &on_grid, &flown, &grid, &dods, opts,
    ));
    Ok(o)
}

/// The `[spares]` axes searched: candidate policies and initial spares counts (both empty when
/// not asked).
struct PoolAxes {
    policies: Vec<Policy>,
    spares: Vec<u32>,
    /// The spares range asked, `[min, max, step]`.
    range: Option<[u32; 3]>,
}

/// The `[spares]` axes of `opts`, checked: they need a `[spares]` table and a grid of at most
/// [`MAX_GRID`] counts of at most [`crate::montecarlo::MAX_SPARES`].
fn pool_axes(spec: &FleetSpec, opts: &OptimizeOptions) -> Result<PoolAxes, Error> {
    let mut policies = Vec::new();
    for &p in &opts.policies {
        if !policies.contains(&p) {
            policies.push(p);
        }
    }
    let asked = !policies.is_empty() || opts.spares.is_some();
    if asked && spec.spares.is_none() {
        return Err(Error::Invalid {
            field: if policies.is_empty() {
                "spares"
            } else {
                "policy"
            }
            .into(),
            message: "the fleet file has no [spares] table: a procurement policy and spares \
                      apply to a spares pool (add [spares] initial and lead_time_days)"
                .into(),
        });
    }
    let (spares, range) = match opts.spares {
        None => (Vec::new(), None),
        Some((lo, hi, step)) => {
            let max = crate::montecarlo::MAX_SPARES;
            if lo > hi || hi > max || step == 0 || (hi - lo) / step + 1 > MAX_GRID as u32 {
                return Err(Error::Invalid {
                    field: "spares".into(),
                    message: format!(
                        "{lo}..{hi}:{step} packs: expected MIN <= MAX <= {max}, a step >= 1 and \
                         at most {MAX_GRID} counts"
                    ),
                });
            }
            (
                (lo..=hi).step_by(step as usize).collect(),
                Some([lo, hi, step]),
            )
        }
    };
    Ok(PoolAxes {
        policies,
        spares,
        range,
    })
}

impl PoolAxes {
    fn asked(&self) -> bool {
        !self.policies.is_empty() || !self.spares.is_empty()
    }

    /// The start of the search: the file's policy when it is a candidate (else the first), the
    /// file's spares when they are on the grid (else the nearest count of it).
    fn start(&self, spec: &FleetSpec, start: &mut Overrides) {
        let Some(sp) = &spec.spares else {
            return;
        };
        if let Some(&first) = self.policies.first() {
            start.policy = Some(if self.policies.contains(&sp.policy) {
                sp.policy
            } else {
                first
            });
        }
        if !self.spares.is_empty() {
            let n = self
                .spares
                .iter()
                .copied()
                .min_by_key(|&k| (k.abs_diff(sp.initial), k))
                .unwrap_or(sp.initial);
            start.spares_initial = Some(n);
        }
    }
}

/// Where the search starts: each flown route at its file speed when that lies in the range
/// and a new pack flies it within `dod_max`, else at the flyable grid speed nearest to it, so
/// the answer lies in the range asked (audit 2, G2).
///
/// # Errors
/// [`Error::Infeasible`] when no speed of the grid flies a route within `dod_max`.
fn start_speeds(
    spec: &FleetSpec,
    file: &Overrides,
    flown: &[bool],
    grid: &[f64],
    dods: &crate::spec::RouteDods,
    opts: &OptimizeOptions,
) -> Result<Overrides, Error> {
    let (lo, hi) = (opts.speed_min_kmh, opts.speed_max_kmh);
    let mut start = file.clone();
    for r in (0..flown.len()).filter(|&r| flown[r]) {
        // a segment route whose cruise speeds differ (NaN: as in the file) starts from the grid
        let as_file = file.speeds_kmh[r].is_finite();
        let v = if as_file {
            file.speeds_kmh[r]
        } else {
            spec.route[r].shown_speed_kmh()
        };
        if as_file && (lo..=hi).contains(&v) && dods.flies(r, v) {
            continue;
        }
        let target = v.clamp(lo, hi);
        let nearest = grid
            .iter()
            .copied()
            .filter(|&g| dods.flies(r, g))
            .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()));
        match nearest {
            Some(g) => start.speeds_kmh[r] = g,
            None => {
                let (at, dod) = grid
                    .iter()
                    .map(|&g| (g, dods.first_dod(r, g)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or((lo, f64::INFINITY));
                let rs = &spec.route[r];
                return Err(Error::Infeasible {
                    message: format!(
                        "no speed in {}..{} km/h can fly route \"{}\" ({}) within dod_max {} \
                         % on a new pack: {}",
                        num(lo),
                        num(hi),
                        rs.name,
                        match rs.leg_km {
                            Some(km) => format!("{} km", num(km)),
                            None => "its segments, cruising at that speed".into(),
                        },
                        num(100.0 * dods.dod_max),
                        if dod.is_finite() {
                            format!(
                                "the shallowest first flight, at {} km/h, needs DOD {} %",
                                num(at),
                                num((1000.0 * dod).round() / 10.0)
                            )
                        } else {
                            "the pack cannot deliver the cruise power at any of them".into()
                        }
                    ),
                });
            }
        }
    }
    Ok(start)
}

/// The warnings of an answer on a bound: the file's speeds, outside the range, cheaper than
/// the answer; a route's best speed at an end of the range or next to the DOD limit.
fn bound_warnings(
    spec: &FleetSpec,
    o: &FleetOptimum,
    on_grid: &[f64],
    flown: &[bool],
    grid: &[f64],
    dods: &crate::spec::RouteDods,
    opts: &OptimizeOptions,
) -> Vec<String> {
    use crate::warnings as w;
    let (lo, hi, step) = (opts.speed_min_kmh, opts.speed_max_kmh, opts.speed_step_kmh);
    let (first, last) = (grid[0], grid[grid.len() - 1]);
    let eps = 1e-9 * step;
    let mut out = Vec::new();
    let outside: Vec<(&str, f64)> = o
        .routes
        .iter()
        .enumerate()
        .filter(|&(r, c)| flown[r] && !(lo..=hi).contains(&c.speed_kmh))
        .map(|(_, c)| (c.route.as_str(), c.speed_kmh))
        .collect();
    if !outside.is_empty() && better(o.file_cost_per_km_usd, o.best_cost_per_km_usd) {
        out.push(w::file_beats_range(
            &outside,
            (lo, hi),
            o.file_cost_per_km_usd,
            o.best_cost_per_km_usd,
        ));
    }
    for (r, c) in o.routes.iter().enumerate().filter(|&(r, _)| flown[r]) {
        let v = c.best_speed_kmh;
        let g = on_grid[r];
        let name = spec.route[r].name.as_str();
        for (upper, beyond, at_end) in [
            (true, v + step, v >= last - eps || g >= last - eps),
            (false, v - step, v <= first + eps || g <= first + eps),
        ] {
            let limit = beyond > 0.0 && !dods.flies(r, beyond);
            if limit {
                out.push(w::speed_on_dod_limit(name, v, beyond, dods.dod_max));
            } else if at_end {
                out.push(w::speed_on_range_bound(name, v, (lo, hi), upper));
            }
        }
    }
    out
}

/// The speed grid `min, min + step, …, ≤ max` of `opts`, checked.
fn speed_grid(opts: &OptimizeOptions) -> Result<Vec<f64>, Error> {
    let (lo, hi, step) = (opts.speed_min_kmh, opts.speed_max_kmh, opts.speed_step_kmh);
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
        return Err(Error::Invalid {
            field: "speed".into(),
            message: format!("range {lo}..{hi} km/h: expected 0 < min <= max, finite"),
        });
    }
    if !(step.is_finite() && step > 0.0) || ((hi - lo) / step) as usize + 1 > MAX_GRID {
        return Err(Error::Invalid {
            field: "speed".into(),
            message: format!(
                "step {step} km/h: expected > 0 and at most {MAX_GRID} speeds in {lo}..{hi} km/h"
            ),
        });
    }
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    Ok((0..n).map(|k| lo + k as f64 * step).collect())
}

/// The battery indices ([`FleetSpec::battery_names`]) of the candidate batteries (`all`: every
/// `[[battery_type]]` when the file has some, else every `[[fade]]`).
fn candidate_batteries(spec: &FleetSpec, names: &[String]) -> Result<Vec<usize>, Error> {
    let known = spec.battery_names();
    if names.iter().any(|b| b == "all") {
        let types = spec.battery_type.len();
        return Ok(if types > 0 {
            (0..types).collect()
        } else {
            (0..known.len()).collect()
        });
    }
    names
        .iter()
        .map(|b| {
            known
                .iter()
                .position(|&n| n == b)
                .ok_or_else(|| Error::Invalid {
                    field: "batteries".into(),
                    message: format!(
                        "unknown battery \"{b}\": expected all or one of {}",
                        known.join(", ")
                    ),
                })
        })
        .collect()
}

/// The fleet as the file has it.
fn file_overrides(spec: &FleetSpec) -> Overrides {
    Overrides {
        // a segment route keeps its file definition: its entry is never changed nor read
        speeds_kmh: spec
            .route
            .iter()
            .map(|r| {
                if r.is_segments() {
                    // NaN: its cruise segments as in the file (their speeds differ, or none)
                    r.file_speed_kmh().unwrap_or(f64::NAN)
                } else {
                    r.speed_kmh.unwrap_or(0.0)
                }
            })
            .collect(),
        batteries: {
            let known = spec.battery_names();
            spec.group
                .iter()
                .map(|g| known.iter().position(|&n| n == g.battery).unwrap_or(0))
                .collect()
        },
        policy: None,
        spares_initial: None,
    }
}

/// Per route: whether its speed matters, i.e. it is a fixed leg or a segment route with a
/// distance cruise ([`crate::spec::RouteSpec::tunable`]) some group flies.
fn flown_routes(spec: &FleetSpec) -> Vec<bool> {
    spec.route
        .iter()
        .map(|r| {
            r.tunable()
                && spec
                    .group
                    .iter()
                    .any(|g| g.flights.iter().any(|f| f.route == r.name))
        })
        .collect()
}

/// The search state: the present choice and its cost.
struct Search<'a> {
    eval: &'a Eval<'a>,
    flown: &'a [bool],
    /// The fleet as the file has it.
    file: &'a Overrides,
    cur: Overrides,
    best: f64,
}

impl Search<'_> {
    /// Step 1 of the module docs: coordinate search on the grid and over the batteries.
    fn coordinates(
        &mut self,
        grid: &[f64],
        candidates: &[usize],
        pool: &PoolAxes,
    ) -> Result<(), Error> {
        let eval = self.eval;
        for _ in 0..MAX_PASSES {
            let mut changed = false;
            for r in (0..self.flown.len()).filter(|&r| self.flown[r]) {
                let costs: Vec<f64> = grid
                    .par_iter()
                    .map(|&v| {
                        let mut ov = self.cur.clone();
                        ov.speeds_kmh[r] = v;
                        eval.cost(&ov)
                    })
                    .collect::<Result<_, _>>()?;
                if let Some((k, &c)) = costs
                    .iter()
                    .enumerate()
                    .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
                    && better(c, self.best)
                {
                    self.cur.speeds_kmh[r] = grid[k];
                    self.best = c;
                    changed = true;
                }
            }
            for g in 0..self.cur.batteries.len() {
                let costs: Vec<(usize, f64)> = candidates
                    .par_iter()
                    .map(|&b| {
                        let mut ov = self.cur.clone();
                        ov.batteries[g] = b;
                        eval.cost(&ov).map(|c| (b, c))
                    })
                    .collect::<Result<_, _>>()?;
                for (b, c) in costs {
                    if better(c, self.best) {
                        self.cur.batteries[g] = b;
                        self.best = c;
                        changed = true;
                    }
                }
            }
            changed |= self.axis(&pool.policies, |ov, &p| ov.policy = Some(p))?;
            changed |= self.axis(&pool.spares, |ov, &n| ov.spares_initial = Some(n))?;
            if !changed {
                break;
            }
        }
        Ok(())
    }

    /// One discrete axis of the fleet (a policy, a spares count): every candidate `set` into
    /// the present choice is simulated (in parallel), and the first strictly cheaper one kept
    /// (ties keep the present). Whether the choice changed.
    fn axis<T: Sync>(
        &mut self,
        candidates: &[T],
        set: impl Fn(&mut Overrides, &T) + Sync,
    ) -> Result<bool, Error> {
        let eval = self.eval;
        let costs: Vec<f64> = candidates
            .par_iter()
            .map(|x| {
                let mut ov = self.cur.clone();
                set(&mut ov, x);
                eval.cost(&ov)
            })
            .collect::<Result<_, _>>()?;
        let mut changed = false;
        if let Some((k, &c)) = costs
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
            && better(c, self.best)
        {
            set(&mut self.cur, &candidates[k]);
            self.best = c;
            changed = true;
        }
        Ok(changed)
    }

    /// The warnings of the `[spares]` axes: a spares count on an end of the range searched
    /// (the bottom only when above 0), and policies that tie with the one chosen (a tie is not
    /// a ranking).
    fn pool_warnings(&self, pool: &PoolAxes) -> Result<Vec<String>, Error> {
        use crate::warnings as w;
        let mut out = Vec::new();
        if let (Some([lo, hi, _]), Some(n)) = (pool.range, self.cur.spares_initial) {
            if n == hi && hi > lo {
                out.push(w::spares_on_range_bound(n, (lo, hi), true));
            } else if n == lo && lo > 0 {
                out.push(w::spares_on_range_bound(n, (lo, hi), false));
            }
        }
        if pool.policies.len() > 1
            && let Some(chosen) = self.cur.policy
        {
            let mut tied = Vec::new();
            for &p in pool.policies.iter().filter(|&&p| p != chosen) {
                let mut ov = self.cur.clone();
                ov.policy = Some(p);
                if !better(self.best, self.eval.cost(&ov)?) {
                    tied.push(p.name());
                }
            }
            if !tied.is_empty() {
                out.push(w::policies_tie(chosen.name(), &tied, self.best));
            }
        }
        Ok(out)
    }

    /// Step 2: Brent within one grid step of each route's grid optimum.
    fn refine(&mut self, opts: &OptimizeOptions) -> Result<(), Error> {
        let (lo, hi, step) = (opts.speed_min_kmh, opts.speed_max_kmh, opts.speed_step_kmh);
        for r in (0..self.flown.len()).filter(|&r| self.flown[r]) {
            let v = self.cur.speeds_kmh[r];
            let (a, b) = ((v - step).max(lo), (v + step).min(hi));
            if b <= a || !self.best.is_finite() {
                continue;
            }
            let line = Line {
                eval: self.eval,
                base: self.cur.clone(),
                route: r,
            };
            let res = Executor::new(line, BrentOpt::new(a, b).set_tolerance(1e-6, 1e-3))
                .configure(|s| s.max_iters(60))
                .run()
                .map_err(|e| Error::Optimizer(e.to_string()))?;
            let st = res.state();
            if let Some(p) = st.best_param
                && better(st.best_cost, self.best)
            {
                self.cur.speeds_kmh[r] = p;
                self.best = st.best_cost;
            }
        }
        Ok(())
    }

    /// One warning per group and candidate battery that cannot fly the group at the answer's
    /// speeds (e.g. a pack too heavy for the aircraft, or one that cannot fly a route within
    /// `dod_max`): why it was never chosen, in the words of its refusal.
    fn refused(&self, candidates: &[usize]) -> Vec<String> {
        let spec = self.eval.spec;
        let names = spec.battery_names();
        let mut out = Vec::new();
        for g in 0..self.cur.batteries.len() {
            for &b in candidates.iter().filter(|&&b| b != self.cur.batteries[g]) {
                let mut ov = self.cur.clone();
                ov.batteries[g] = b;
                if let Err(e) = spec.plan(Some(&ov)) {
                    out.push(crate::warnings::battery_cannot_fly(
                        &spec.group[g].name,
                        names[b],
                        &e.to_string(),
                    ));
                }
            }
        }
        out
    }

    /// The answer: per route the cost at its file speed (everything else at the optimum), per
    /// group the battery, and the chosen fleet's envelope warnings.
    fn answer(&self, file_cost: f64, pool: &PoolAxes) -> Result<FleetOptimum, Error> {
        let (eval, cur, best) = (self.eval, &self.cur, self.best);
        let spec = eval.spec;
        let mut routes = Vec::with_capacity(spec.route.len());
        for (r, rs) in spec.route.iter().enumerate() {
            let mut ov = cur.clone();
            ov.speeds_kmh[r] = self.file.speeds_kmh[r];
            let at_file = if self.flown[r] { eval.cost(&ov)? } else { best };
            let shown = rs.shown_speed_kmh();
            let best_speed = cur.speeds_kmh[r];
            routes.push(RouteChoice {
                route: rs.name.clone(),
                mission: if rs.is_segments() {
                    "segments"
                } else {
                    "fixed-leg"
                },
                optimised: self.flown[r],
                speed_kmh: shown,
                best_speed_kmh: if best_speed.is_finite() {
                    best_speed
                } else {
                    shown
                },
                cost_per_km_usd: at_file,
                best_cost_per_km_usd: best,
            });
        }
        let best_policy = spec
            .spares
            .as_ref()
            .map(|s| cur.policy.unwrap_or(s.policy).name());
        let best_spares = spec
            .spares
            .as_ref()
            .map(|s| cur.spares_initial.unwrap_or(s.initial));
        let groups = spec
            .group
            .iter()
            .enumerate()
            .map(|(g, gs)| GroupChoice {
                group: gs.name.clone(),
                battery: gs.battery.clone(),
                best_battery: spec.battery_names()[cur.batteries[g]].to_string(),
                best_policy,
                best_spares,
            })
            .collect();
        let spares = match (&spec.spares, pool.asked()) {
            (Some(s), true) => Some(SparesChoice {
                policy: s.policy.name(),
                best_policy: best_policy.unwrap_or(s.policy.name()),
                spares: s.initial,
                best_spares: best_spares.unwrap_or(s.initial),
                policies_searched: pool.policies.iter().map(|p| p.name()).collect(),
                spares_searched: pool.range,
            }),
            _ => None,
        };
        let evaluations = eval.count.load(std::sync::atomic::Ordering::Relaxed);
        // The chosen fleet once more, for its warnings (one simulation beside `evaluations`; not
        // counted among them). Blocks without an envelope have none: nothing to run.
        let plan = spec.plan(Some(cur))?;
        let warnings = if spec.fade.iter().any(|f| f.envelope.is_some()) {
            sim::run(&plan)?.warnings
        } else {
            // the plan's own (a route below the stall speed)
            plan.warnings
        };
        Ok(FleetOptimum {
            routes,
            groups,
            spares,
            file_cost_per_km_usd: file_cost,
            best_cost_per_km_usd: best,
            saving_usd_per_km: file_cost - best,
            evaluations,
            warnings,
        })
    }
}

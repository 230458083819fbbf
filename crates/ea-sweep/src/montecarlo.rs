//! Monte Carlo bands on the studies' answers (issue 12).
//!
//! Draw `k` of a run builds a scenario from the request's uncertainty tables with
//! [`ScenarioSampler::draw_into`]`(seed, k)` (every uncertain parameter sampled from the one
//! counter-based stream [`ea_model::uncertainty::DrawRng::for_draw`]`(seed, k)`, in the order
//! documented in [`ea_model::uncertain`]), flies the requested study on it, and folds each
//! reported number into its own [`QuantileSketch`] and each yes/no outcome into an integer count
//! ([`McStats`]). Nothing is stored per draw: memory is bounded by the sketches (a few thousand
//! buckets each) whatever the number of draws.
//!
//! **Determinism.** Draws run in chunks of [`CHUNK_DRAWS`] in parallel (rayon); a draw depends
//! only on `(spec, seed, k)`, and merging sketches adds integer counts, so the result is the
//! same on any thread count, for any chunking and in any merge order ([`McStats::merge`]): a run
//! of draws `0..n` equals the merge of runs `0..m` and `m..n`. This is what `eaplan.dask` uses
//! to spread draw ranges over a cluster.
//!
//! **Bands.** P10/P50/P90 are the sketch's quantiles, within [`REL_ERROR`] (relative) of the
//! sample's order statistics; the sample quantile itself has a sampling error of order
//! `√(q(1−q)/N)/f(x_q)`, so a band from 1000 draws is good to a few percent.
//!
//! **Bad draws.** A drawn scenario outside the physical ranges (a normal distribution can leave
//! them) stops the run with bad input naming the draw; a fixed-leg draw on which no speed can
//! fly the leg is counted (`infeasible`) and its numbers left out of the bands.
//!
//! Limits: 1 to [`MAX_DRAWS`] draws per run.

use ea_model::lifetime::{LifetimeOptions, LifetimeSummary};
use ea_model::mission::{AnyMission, FixedLegSpec, MissionSpec};
use ea_model::params::{Scenario, ScenarioSpec};
use ea_model::uncertain::ScenarioSampler;
use ea_model::uncertainty::{Bands, QuantileSketch};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Error;
use crate::optimize::{Objective, SpeedBounds, optimize_scenario};
use crate::request::Resolved;

/// Most draws of one run (each is a whole study; beyond this a run would take hours).
pub const MAX_DRAWS: u64 = 10_000_000;
/// Draws per chunk: the unit of parallel work and of progress reports (cancellation is checked
/// before every draw).
pub const CHUNK_DRAWS: u64 = 64;
/// Relative error of every sketch's quantiles.
pub const REL_ERROR: f64 = 1e-3;

/// Which draws to run: `first .. first + count` under `seed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Draws {
    /// Number of draws, `1..=`[`MAX_DRAWS`].
    pub count: u64,
    /// Seed of the streams.
    pub seed: u64,
    /// First draw number (0 for a whole run; a chunk of a distributed run starts later).
    pub first: u64,
}

impl Draws {
    /// Draws `0..count` under `seed`.
    pub fn new(count: u64, seed: u64) -> Self {
        Self {
            count,
            seed,
            first: 0,
        }
    }

    /// Checks the count (and that the range does not overflow).
    ///
    /// # Errors
    /// `count` is 0 or above [`MAX_DRAWS`].
    pub fn validate(&self) -> Result<(), Error> {
        if self.count == 0 || self.count > MAX_DRAWS {
            return Err(bad_count(self.count));
        }
        if self.first.checked_add(self.count).is_none() {
            return Err(Error::invalid(
                "draws",
                format!("first draw {} + {} overflows", self.first, self.count),
            ));
        }
        Ok(())
    }
}

/// The one error of a draw count outside `1..=`[`MAX_DRAWS`] (or not a whole number): `value` as
/// the user gave it.
pub fn bad_count(value: impl std::fmt::Display) -> Error {
    Error::invalid(
        format!("draws = {value}"),
        format!("expected 1 to {MAX_DRAWS} Monte Carlo draws (a whole number)"),
    )
}

impl McStats {
    /// Statistics serialised by a Monte Carlo run (a chunk of draws, e.g. on a cluster worker),
    /// read back; `field` names the argument they came in.
    ///
    /// # Errors
    /// Text that is not such statistics.
    pub fn from_json(field: &str, text: &str) -> Result<Self, Error> {
        serde_json::from_str(text).map_err(|e| {
            Error::invalid(
                field,
                format!(
                    "not the output of montecarlo_stats ({})",
                    crate::words::shorten_message(&e.to_string())
                ),
            )
        })
    }
}

/// Progress and cancellation of a run, polled between draws (from several threads).
pub trait Progress: Sync {
    /// `draws` more draws are done.
    fn advance(&self, _draws: u64) {}
    /// Whether to stop (the run then fails with [`Error::Interrupted`]).
    fn cancelled(&self) -> bool {
        false
    }
}

/// No progress report, never cancelled.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;
impl Progress for Silent {}

/// The numbers one draw reports: `(row, metric)` slots and named yes/no events.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Layout {
    /// The study (`lifetime`, `optimize`, `optimize-uam`).
    pub study: String,
    /// One `(row, metric)` per reported number, e.g. `("sqrt", "cycles")`.
    pub slots: Vec<(String, String)>,
    /// Event names, e.g. `best:sqrt`.
    pub events: Vec<String>,
    /// What the draws vary, in draw order: the uncertain parameters (`fade[sqrt].alpha`, …) and
    /// any other source of variation of the study.
    #[serde(default)]
    pub parameters: Vec<String>,
}

impl Layout {
    /// The layout of a study that reports `metrics` for each fade scenario of `names` (rows:
    /// the names, in order), with `events`, over the parameters `sampler` draws.
    fn per_scenario(
        study: &str,
        names: &[String],
        metrics: &[&str],
        events: Vec<String>,
        sampler: &ScenarioSampler,
    ) -> Self {
        Self {
            study: study.into(),
            slots: names
                .iter()
                .flat_map(|n| metrics.iter().map(move |m| (n.clone(), m.to_string())))
                .collect(),
            events,
            parameters: sampler.parameters().to_vec(),
        }
    }
}

/// Streaming statistics of a run (or of a chunk of one): mergeable and serialisable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McStats {
    /// What the slots and events are.
    pub layout: Layout,
    /// Draws folded in.
    pub draws: u64,
    /// One sketch per slot.
    pub values: Vec<QuantileSketch>,
    /// Draws on which each event happened.
    pub events: Vec<u64>,
}

impl McStats {
    /// Empty statistics of `layout`.
    pub fn new(layout: Layout) -> Self {
        // REL_ERROR is inside the accepted range.
        let sketch = QuantileSketch::new(REL_ERROR).unwrap_or_else(|_| unreachable!());
        Self {
            values: vec![sketch; layout.slots.len()],
            events: vec![0; layout.events.len()],
            draws: 0,
            layout,
        }
    }

    /// Adds another chunk of the same run. Exact: any split and order give the same result.
    ///
    /// # Errors
    /// The two come from different studies or requests (their layouts differ).
    pub fn merge(&mut self, other: &McStats) -> Result<(), Error> {
        if other.layout != self.layout {
            return Err(Error::invalid(
                "draws",
                "cannot merge Monte Carlo chunks of different studies or scenarios",
            ));
        }
        for (a, b) in self.values.iter_mut().zip(&other.values) {
            a.merge(b)?;
        }
        for (a, b) in self.events.iter_mut().zip(&other.events) {
            *a += b;
        }
        self.draws += other.draws;
        Ok(())
    }

    fn fold(&mut self, values: &[f64], events: &[bool]) {
        for (s, &x) in self.values.iter_mut().zip(values) {
            s.add(x);
        }
        for (c, &e) in self.events.iter_mut().zip(events) {
            *c += u64::from(e);
        }
        self.draws += 1;
    }

    /// The bands of `(row, metric)` (`None` when unknown or no draw gave a finite value).
    /// Counts ([`INTEGER_METRICS`]) are rounded to whole numbers.
    pub fn bands(&self, row: &str, metric: &str) -> Option<Bands> {
        let i = self
            .layout
            .slots
            .iter()
            .position(|(r, m)| r == row && m == metric)?;
        slot_bands(metric, &self.values[i])
    }

    /// The fraction of draws on which `event` happened (`None` when unknown or no draws).
    pub fn probability(&self, event: &str) -> Option<f64> {
        let i = self.layout.events.iter().position(|e| e == event)?;
        (self.draws > 0).then(|| self.events[i] as f64 / self.draws as f64)
    }

    /// Every row's bands and every event's probability.
    pub fn report(&self) -> McReport {
        let mut rows: Vec<McRow> = Vec::new();
        for ((row, metric), s) in self.layout.slots.iter().zip(&self.values) {
            if rows.last().is_none_or(|r| &r.row != row) {
                rows.push(McRow {
                    row: row.clone(),
                    bands: Vec::new(),
                });
            }
            if let Some(r) = rows.last_mut() {
                r.bands.push((metric.clone(), slot_bands(metric, s)));
            }
        }
        McReport {
            study: self.layout.study.clone(),
            draws: self.draws,
            rows,
            events: self
                .layout
                .events
                .iter()
                .zip(&self.events)
                .map(|(name, &count)| McEvent {
                    name: name.clone(),
                    count,
                    probability: if self.draws == 0 {
                        0.0
                    } else {
                        count as f64 / self.draws as f64
                    },
                })
                .collect(),
        }
    }
}

impl McStats {
    /// The report keyed by name, as the Python front end returns it (`eaplan.montecarlo_report`):
    /// `{"study", "draws", "bands": {row: {metric: {"p10", "p50", "p90"} | null}},
    /// "probabilities": {event: p}}`.
    pub fn report_value(&self) -> serde_json::Value {
        use serde_json::{Map, Value, json};
        let r = self.report();
        let bands: Map<String, Value> = (r.rows.iter())
            .map(|row| {
                let m = row.bands.iter().map(|(k, b)| (k.clone(), json!(b)));
                (row.row.clone(), Value::Object(m.collect()))
            })
            .collect();
        let probabilities: Map<String, Value> = (r.events.iter())
            .map(|e| (e.name.clone(), Value::from(e.probability)))
            .collect();
        json!({"study": r.study, "draws": r.draws, "bands": bands, "probabilities": probabilities})
    }
}

/// Metrics that count (cycles, flights): their bands are rounded to whole numbers (the sketch's
/// representative of a bucket is not one).
pub const INTEGER_METRICS: [&str; 6] = [
    "cycles",
    "flights",
    "flights_at_nominal_best",
    "packs_bought",
    "replacements",
    "flights_lost",
];

/// Significant figures of a reported quantile: the sketch's representative is within
/// [`REL_ERROR`] (relative) of the sample quantile, so a fifth figure would be noise (a best
/// speed of 115 km/h on a 5 km/h grid read 115.0079 before).
pub const BAND_FIGURES: i32 = 4;

/// `x` to [`BAND_FIGURES`] significant figures.
fn to_figures(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let d = BAND_FIGURES - 1 - x.abs().log10().floor() as i32;
    let f = 10f64.powi(d.abs());
    if d >= 0 {
        (x * f).round() / f
    } else {
        (x / f).round() * f
    }
}

fn slot_bands(metric: &str, s: &QuantileSketch) -> Option<Bands> {
    let b = s.bands()?;
    let r: fn(f64) -> f64 = if INTEGER_METRICS.contains(&metric) {
        f64::round
    } else {
        to_figures
    };
    Some(Bands {
        p10: r(b.p10),
        p50: r(b.p50),
        p90: r(b.p90),
    })
}

/// The bands of one row of a study (a fade scenario, or `best`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McRow {
    /// Row name.
    pub row: String,
    /// `(metric, bands)` in the study's order; `None` when no draw gave a finite value.
    pub bands: Vec<(String, Option<Bands>)>,
}

/// One event's count and probability.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McEvent {
    /// Event name.
    pub name: String,
    /// Draws on which it happened.
    pub count: u64,
    /// `count / draws`.
    pub probability: f64,
}

/// What [`McStats::report`] gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McReport {
    /// The study.
    pub study: String,
    /// Draws.
    pub draws: u64,
    /// Rows, in the study's order.
    pub rows: Vec<McRow>,
    /// Events, in the study's order.
    pub events: Vec<McEvent>,
}

/// The sampler of a resolved request.
///
/// # Errors
/// No parameter of the scenario carries a distribution: a banded answer would be the nominal
/// one repeated (bad input, so that a forgotten uncertainty table is not silently ignored).
pub fn sampler(spec: &ScenarioSpec) -> Result<ScenarioSampler, Error> {
    let s = ScenarioSampler::new(spec)?;
    if s.is_empty() {
        return Err(Error::invalid(
            "draws",
            "no parameter of the scenario carries a distribution: add an uncertainty table \
             (e.g. [fade.uncertainty] alpha = { lognormal = 0.1 }) to the scenario file",
        ));
    }
    Ok(s)
}

/// Runs `study` on every draw of `draws`, folding into statistics of `layout`: the engine of
/// every Monte Carlo study (the fleet's too). `study(k, values, events)` fills the numbers of
/// draw `k` (`values` start as NaN, left out of the bands when left so; `events` as false); it
/// must depend on `k` only, never on the order of calls. Chunks of [`CHUNK_DRAWS`] run in
/// parallel; [`Progress::cancelled`] is polled before every draw.
///
/// # Errors
/// Bad draws, what `study` returns, or [`Error::Interrupted`].
pub fn fold_draws<F>(
    layout: Layout,
    draws: &Draws,
    progress: &dyn Progress,
    study: F,
) -> Result<McStats, Error>
where
    F: Fn(u64, &mut [f64], &mut [bool]) -> Result<(), Error> + Sync,
{
    draws.validate()?;
    let (nv, ne) = (layout.slots.len(), layout.events.len());
    let chunks = draws.count.div_ceil(CHUNK_DRAWS);
    let empty = McStats::new(layout);
    (0..chunks)
        .into_par_iter()
        .try_fold(
            || empty.clone(),
            |mut acc, c| {
                let lo = draws.first + c * CHUNK_DRAWS;
                let hi = (lo + CHUNK_DRAWS).min(draws.first + draws.count);
                let (mut values, mut events) = (vec![f64::NAN; nv], vec![false; ne]);
                for k in lo..hi {
                    // One atomic load per draw: a whole study is far dearer.
                    if progress.cancelled() {
                        return Err(Error::Interrupted);
                    }
                    values.fill(f64::NAN);
                    events.fill(false);
                    study(k, &mut values, &mut events)?;
                    acc.fold(&values, &events);
                }
                progress.advance(hi - lo);
                Ok(acc)
            },
        )
        .try_reduce(
            || empty.clone(),
            |mut a, b| {
                a.merge(&b)?;
                Ok(a)
            },
        )
}

/// The error of a drawn scenario outside the physical ranges.
pub fn bad_draw(k: u64, seed: u64, e: impl std::fmt::Display) -> Error {
    Error::invalid(
        "draws",
        format!(
            "draw {k} (seed {seed}) is not a physical scenario: {e}; the distributions reach \
             outside the parameter's range (a lognormal keeps a positive quantity positive)"
        ),
    )
}

/// Runs `study` on the validated scenario of every draw.
fn run<F>(
    sampler: &ScenarioSampler,
    layout: Layout,
    draws: &Draws,
    progress: &dyn Progress,
    study: F,
) -> Result<McStats, Error>
where
    F: Fn(&Scenario, &mut [f64], &mut [bool]) -> Result<(), Error> + Sync,
{
    fold_draws(layout, draws, progress, |k, v, e| {
        let spec = sampler.draw(draws.seed, k);
        let scenario = spec.validate().map_err(|e| bad_draw(k, draws.seed, e))?;
        study(&scenario, v, e)
    })
}

/// Metrics of [`lifetimes`], per fade scenario.
pub const LIFETIME_METRICS: [&str; 4] =
    ["cycles", "total_endurance_h", "total_range_km", "final_soh"];

/// Bands on the lifetime of every fade scenario of `req` at `speed_kmh` on the request's
/// mission: rows = scenario names, metrics [`LIFETIME_METRICS`]. A full discharge uses the
/// closed form (O(1) per life).
///
/// # Errors
/// Bad draws or counts, no uncertain parameter, an invalid speed, a draw outside the physical
/// ranges, or [`Error::Interrupted`].
pub fn lifetimes(
    req: &Resolved,
    speed_kmh: f64,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    let check = || -> Result<_, Error> {
        crate::study::check_speed("speed", speed_kmh)?;
        // The mission's own values are checked once, each draw builds it on its scenario.
        Ok(req.mission.check()?)
    };
    let options = req.options;
    let study: PerScenario = ("lifetime", &LIFETIME_METRICS, no_events);
    per_scenario_run(req, study, draws, progress, check, |mission, s, v, _| {
        let m = mission.build(s, ea_model::units::kmh_to_ms(speed_kmh))?;
        for (i, f) in s.fades.iter().enumerate() {
            let life = crate::study::life(s, f, &m, &options, None)?;
            put_life(&mut v[4 * i..4 * i + 4], &life);
        }
        Ok(())
    })
}

/// A study of one row of metrics per fade scenario ([`Layout::per_scenario`]): its name, its
/// metrics, and its events given the scenario names.
type PerScenario<'a> = (&'a str, &'a [&'a str], fn(&[String]) -> Vec<String>);

/// No events.
fn no_events(_: &[String]) -> Vec<String> {
    Vec::new()
}

/// The events `best:NAME`, one per scenario.
fn best_events(names: &[String]) -> Vec<String> {
    names.iter().map(|n| format!("best:{n}")).collect()
}

/// [`run`] of the per-scenario `study` of `req`: the draws' sampler, then `check` of the
/// study's own inputs (its value is given to every draw's `study_draw`), then the layout of the
/// rows, one per fade scenario of `req`.
///
/// # Errors
/// No uncertain parameter, `check`'s error, and those of [`run`].
fn per_scenario_run<T: Sync>(
    req: &Resolved,
    (study, metrics, events): PerScenario<'_>,
    draws: &Draws,
    progress: &dyn Progress,
    check: impl FnOnce() -> Result<T, Error>,
    study_draw: impl Fn(&T, &Scenario, &mut [f64], &mut [bool]) -> Result<(), Error> + Sync,
) -> Result<McStats, Error> {
    let sampler = sampler(&req.spec)?;
    let checked = check()?;
    let names = req.scenario.fade_names();
    let layout = Layout::per_scenario(study, &names, metrics, events(&names), &sampler);
    run(&sampler, layout, draws, progress, |s, v, e| {
        study_draw(&checked, s, v, e)
    })
}

fn put_life(v: &mut [f64], s: &LifetimeSummary) {
    v[0] = s.cycles as f64;
    v[1] = s.total_duration_s / 3600.0;
    v[2] = s.total_distance_m / 1000.0;
    v[3] = s.final_soh;
}

/// Metrics of [`optimize_full_discharge`], per fade scenario.
pub const OPTIMIZE_METRICS: [&str; 4] =
    ["speed_kmh", "cycles", "total_endurance_h", "total_range_km"];

/// Bands on the optimum of every fade scenario of `req` on the full-discharge mission (rows =
/// scenario names, metrics [`OPTIMIZE_METRICS`]) and the events `best:NAME`: that scenario has
/// the largest objective on the draw (ties: the first).
///
/// # Errors
/// As [`lifetimes`], plus invalid bounds.
pub fn optimize_full_discharge(
    req: &Resolved,
    objective: Objective,
    bounds: &SpeedBounds,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    let check = || crate::sweep::speed_grid(bounds.min_kmh, bounds.max_kmh, bounds.step_kmh);
    let options = req.options;
    let study: PerScenario = ("optimize", &OPTIMIZE_METRICS, best_events);
    per_scenario_run(req, study, draws, progress, check, |_, s, v, e| {
        let mut best = (f64::NEG_INFINITY, usize::MAX);
        for (i, f) in s.fades.iter().enumerate() {
            let r = optimize_scenario(s, f, objective, bounds, &options)?;
            let score = match objective {
                Objective::Endurance => r.total_endurance_h,
                Objective::Range | Objective::Flights => r.total_range_km,
            };
            if score > best.0 {
                best = (score, i);
            }
            v[4 * i..4 * i + 4].copy_from_slice(&[
                r.speed_kmh,
                r.cycles as f64,
                r.total_endurance_h,
                r.total_range_km,
            ]);
        }
        if let Some(x) = e.get_mut(best.1) {
            *x = true;
        }
        Ok(())
    })
}

/// Bands on the fixed-leg optimisation of `req` with the leg `mission` over `speeds_kmh`:
/// [`optimize_grid`] on that leg (kept for one release; the leg is `req`'s own mission in
/// every caller of the library's [`crate::study::Study`]).
///
/// # Errors
/// As [`optimize_grid`].
pub fn optimize_uam(
    req: &Resolved,
    mission: &FixedLegSpec,
    speeds_kmh: &[f64],
    nominal_best_kmh: f64,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    let mut r = req.clone();
    r.mission = MissionSpec::FixedLeg(*mission);
    optimize_grid(&r, speeds_kmh, nominal_best_kmh, draws, progress)
}

/// Bands on the grid optimisation of `req` (a fixed leg, or a segments mission whose cruise
/// segments take the study speed) over `speeds_kmh` ([`crate::uam::grid_optimum`] on every
/// draw):
///
/// * row `best`: `speed_kmh`, `flights`, `distance_km` of the draw's best (scenario, speed);
/// * per scenario: `best_speed_kmh` and `flights` at that scenario's own best speed, and
///   `flights_at_nominal_best` at the nominal optimum's speed `nominal_best_kmh`;
///
/// and the events `best:NAME` (the scenario is best overall on the draw),
/// `best_at_nominal_speed:NAME` (it flies the most flights at `nominal_best_kmh`),
/// `infeasible` (no speed flies the mission on the draw; its numbers are left out) and
/// `best_on_grid_edge` (the draw's best speed is the lowest or highest of `speeds_kmh`: with a
/// narrowed grid, see [`window`], the true optimum may lie outside).
///
/// Cost: every draw flies every speed × scenario (the default fixed leg, 151 × 3 ≈ 1.77 M
/// flights, ≈ 8 ms on one core; a segments flight is a march, about a thousand times dearer),
/// so a narrowed grid around the nominal optimum ([`window`]) is the lever when many draws are
/// needed.
///
/// # Errors
/// As [`lifetimes`].
pub fn optimize_grid(
    req: &Resolved,
    speeds_kmh: &[f64],
    nominal_best_kmh: f64,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    let sampler = sampler(&req.spec)?;
    crate::study::check_speeds(speeds_kmh)?;
    let at = speeds_kmh
        .iter()
        .position(|&v| v == nominal_best_kmh)
        .ok_or_else(|| {
            Error::invalid(
                "speed",
                format!("the nominal best speed {nominal_best_kmh} km/h is not on the grid"),
            )
        })?;
    let names = req.scenario.fade_names();
    let mut slots: Vec<(String, String)> = ["speed_kmh", "flights", "distance_km"]
        .iter()
        .map(|m| ("best".to_string(), m.to_string()))
        .collect();
    for n in &names {
        for m in ["best_speed_kmh", "flights", "flights_at_nominal_best"] {
            slots.push((n.clone(), m.to_string()));
        }
    }
    let mut events: Vec<String> = names.iter().map(|n| format!("best:{n}")).collect();
    events.extend(names.iter().map(|n| format!("best_at_nominal_speed:{n}")));
    events.push("infeasible".into());
    events.push("best_on_grid_edge".into());
    let layout = Layout {
        study: match req.mission {
            MissionSpec::Segments(_) => "optimize-segments",
            _ => "optimize-uam",
        }
        .into(),
        slots,
        events,
        parameters: sampler.parameters().to_vec(),
    };
    let options: LifetimeOptions = req.options;
    let mission = &req.mission;
    let nf = names.len();
    let exact = req.exact;
    let (lo, hi) = crate::study::span(speeds_kmh);
    run(&sampler, layout, draws, progress, |s, v, e| {
        // Only the speeds that can be best are flown (exactly the full grid's answer), unless
        // `exact` (crate::grid_draws).
        let o = match crate::grid_draws::draw_optimum(s, mission, speeds_kmh, at, &options, exact) {
            Ok(o) => o,
            Err(err) if err.is_infeasible() => {
                e[2 * nf] = true;
                return Ok(());
            }
            Err(err) => return Err(err),
        };
        let (best_law, best_speed, flights, distance_km) = o.best;
        let best_kmh = speeds_kmh[best_speed];
        e[2 * nf + 1] = best_kmh == lo || best_kmh == hi;
        v[0] = best_kmh;
        v[1] = flights as f64;
        v[2] = distance_km;
        let at_best = o.best_at_nominal();
        for i in 0..nf {
            if let Some((k, f)) = o.per_battery[i] {
                v[3 + 3 * i] = speeds_kmh[k];
                v[4 + 3 * i] = f as f64;
            }
            v[5 + 3 * i] = o.at_nominal[i] as f64;
            e[i] = best_law == i;
            e[nf + i] = at_best == Some(i);
        }
        Ok(())
    })
}

/// The speeds of `speeds_kmh` within `half_width_kmh` of `centre_kmh` (the nominal optimum):
/// the narrowed grid of a fast fixed-leg Monte Carlo.
///
/// # Errors
/// A half-width that is not finite and positive.
pub fn window(speeds_kmh: &[f64], centre_kmh: f64, half_width_kmh: f64) -> Result<Vec<f64>, Error> {
    ea_model::error::positive("draw_window", half_width_kmh, "km/h")?;
    Ok(speeds_kmh
        .iter()
        .copied()
        .filter(|v| (v - centre_kmh).abs() <= half_width_kmh + 1e-9)
        .collect())
}

/// The mission of a request as the Monte Carlo studies need it: the fixed leg, if any.
pub fn fixed_leg(req: &Resolved) -> Option<FixedLegSpec> {
    match req.mission {
        MissionSpec::FixedLeg(m) => Some(m),
        _ => None,
    }
}

/// Metrics of [`segments_lifetimes`], per fade scenario: the numbers of a segments lifetime row
/// ([`crate::sweep::SegmentsRow`]).
pub const SEGMENTS_METRICS: [&str; 6] = [
    "flights",
    "total_duration_h",
    "first_dod",
    "last_dod",
    "final_soh",
    "final_resistance_factor",
];

/// End reasons of a segments lifetime; each is the event `end_REASON:NAME` (`-` written `_`),
/// e.g. `end_voltage_cutoff:vah01`.
pub const SEGMENTS_ENDS: [&str; 4] = ["voltage-cutoff", "eol", "dod-limit", "cycle-cap"];

/// Bands on the lifetime of every fade scenario of `req` on its segments mission (cruise
/// segments without a speed of their own at `speed_kmh`): rows = scenario names, metrics
/// [`SEGMENTS_METRICS`], events `end_REASON:NAME` ([`SEGMENTS_ENDS`]) and `infeasible` (the
/// drawn pack cannot fly the first flight: its numbers are left out of the bands).
///
/// When only `[[fade]]` parameters vary (the capacity and resistance laws, not the aircraft or
/// the battery), every draw flies the nominal mission, built once; otherwise each draw builds
/// its own.
///
/// # Errors
/// As [`lifetimes`]; a mission that is not a segments mission; a resistance law on another
/// mission.
pub fn segments_lifetimes(
    req: &Resolved,
    speed_kmh: Option<f64>,
    draws: &Draws,
    progress: &dyn Progress,
) -> Result<McStats, Error> {
    let sampler = sampler(&req.spec)?;
    if !matches!(req.mission, MissionSpec::Segments(_)) {
        return Err(Error::invalid(
            "mission",
            format!(
                "segment-mission bands need a segments mission, not {}",
                req.mission.kind_name()
            ),
        ));
    }
    crate::study::check_resistance(&req.scenario, &req.mission)?;
    let speed_ms = speed_kmh
        .map(|v| crate::study::check_speed("speed", v).map(ea_model::units::kmh_to_ms))
        .transpose()?;
    let (mission, checked) = (&req.mission, req.mission.check()?);
    let build = |s: &Scenario| -> Result<AnyMission, Error> {
        Ok(match speed_ms {
            Some(v) => checked.build(s, v)?,
            None => mission.build_without_speed(s)?,
        })
    };
    let shared = if sampler.parameters().iter().all(|p| p.starts_with("fade[")) {
        Some(build(&req.scenario)?)
    } else {
        None
    };
    let names = req.scenario.fade_names();
    let nm = SEGMENTS_METRICS.len();
    let ne = SEGMENTS_ENDS.len();
    let mut events: Vec<String> = names
        .iter()
        .flat_map(|n| {
            SEGMENTS_ENDS
                .iter()
                .map(move |r| format!("end_{}:{n}", r.replace('-', "_")))
        })
        .collect();
    events.push("infeasible".into());
    let layout = Layout::per_scenario(
        "lifetime-segments",
        &names,
        &SEGMENTS_METRICS,
        events,
        &sampler,
    );
    let options = req.options;
    run(&sampler, layout, draws, progress, |s, v, e| {
        let own;
        let m = match &shared {
            Some(m) => m,
            None => {
                own = build(s)?;
                &own
            }
        };
        if let AnyMission::Segments(seg) = m
            && seg.start_problem().is_some()
        {
            e[ne * names.len()] = true;
            return Ok(());
        }
        for (i, f) in s.fades.iter().enumerate() {
            let life = crate::study::life(s, f, m, &options, None)?;
            v[nm * i..nm * (i + 1)].copy_from_slice(&[
                life.cycles as f64,
                life.total_duration_s / 3600.0,
                life.first_dod,
                life.last_dod,
                life.final_soh,
                life.final_resistance_factor,
            ]);
            if let Some(r) = SEGMENTS_ENDS.iter().position(|r| *r == life.stop.as_str()) {
                e[ne * i + r] = true;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn quantiles_are_reported_to_the_sketch_accuracy() {
        assert_eq!(to_figures(115.007_9), 115.0);
        assert_eq!(to_figures(0.883_318), 0.8833);
        assert_eq!(to_figures(1_153_080.0), 1_153_000.0);
        assert_eq!(to_figures(-2.345_67), -2.346);
        assert_eq!(to_figures(0.0), 0.0);
        // Within the sketch's own error: rounding adds at most half a unit of the 4th figure.
        for x in [1.234_56e-7, 9.999_4, 12_345.6, 7.0e12] {
            assert!((to_figures(x) - x).abs() <= 5e-4 * x.abs(), "{x}");
        }
    }
    use crate::request::{Request, ScenarioSource};
    use ea_model::uncertain::FadeUncertainty;
    use ea_model::uncertainty::Distribution::{self, Lognormal};

    /// Φ⁻¹(0.9).
    const Z90: f64 = 1.281_551_565_544_600_4;

    /// The default scenario with a lognormal `sigma` on every fade law's alpha, flying
    /// `mission` (also the sweep bands' tests' request).
    pub(crate) fn request(sigma: f64, mission: MissionSpec) -> Resolved {
        let mut spec = ScenarioSpec::default();
        for f in &spec.fade {
            spec.uncertainty.insert(
                format!("fade[{}].alpha", f.name),
                Distribution::Lognormal { sigma },
            );
        }
        Request {
            source: ScenarioSource::Spec(Box::new(spec)),
            mission,
            ..Request::default()
        }
        .resolve()
        .unwrap()
    }

    /// The committed VAH01 scenario with its laws 4× faster (≈ 300-flight lives, for debug
    /// builds) and `sigma` lognormal on both alphas.
    fn vah01(sigma: f64, battery: Option<(&str, Distribution)>) -> Resolved {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/evtol-vtc6/scenario.toml");
        let mut spec = crate::config::load_file(&path).unwrap();
        let f = &mut spec.fade[0];
        f.alpha *= 4.0;
        if let Some(
            ea_model::resistance::ResistanceSpec::Linear { alpha }
            | ea_model::resistance::ResistanceSpec::Sqrt { alpha },
        ) = f.resistance.as_mut()
        {
            *alpha *= 4.0;
        }
        // The fade's own table is replaced (the example's covariance goes).
        let params = ["alpha", "resistance_alpha"].map(|p| (p.into(), Lognormal { sigma }));
        let table = FadeUncertainty {
            params: params.into(),
            covariance: None,
        };
        spec.uncertainty.set_fade_table(&f.name, Some(table));
        spec.uncertainty
            .set_table("battery", battery.map(|(k, d)| [(k.to_string(), d)].into()));
        Request {
            source: ScenarioSource::Spec(Box::new(spec)),
            ..Request::default()
        }
        .resolve()
        .unwrap()
    }

    #[test]
    fn segment_draws_do_not_depend_on_threads_and_centre_on_the_nominal_life() {
        let req = vah01(0.1, None);
        let d = Draws::new(96, 5);
        let on = |threads: usize| {
            on_threads(threads, || {
                segments_lifetimes(&req, None, &d, &Silent).unwrap()
            })
        };
        let one = on(1);
        assert_eq!(one, on(2));
        assert_eq!(one.layout.study, "lifetime-segments");
        let m = req.mission.build_without_speed(&req.scenario).unwrap();
        let f = &req.scenario.fades[0];
        let nominal = crate::study::life(&req.scenario, f, &m, &req.options, None).unwrap();
        let b = one.bands(&f.name, "flights").unwrap();
        // Flights fall monotonically with both alphas, whose medians are nominal: the median life
        // is the nominal one, to the sampling error of 96 draws (≈ 3 % at σ = 0.1).
        assert!(
            (b.p50 / nominal.cycles as f64 - 1.0).abs() < 0.04,
            "{b:?} vs {}",
            nominal.cycles
        );
        assert!(b.p10 < b.p50 && b.p50 < b.p90, "{b:?}");
        let r = one.bands(&f.name, "final_resistance_factor").unwrap();
        assert!(r.p10 > 1.0 && r.p10 <= r.p90, "{r:?}");
        // Every draw ends at the landing cutoff, as the nominal life does.
        assert_eq!(nominal.stop.as_str(), "voltage-cutoff");
        assert_eq!(one.probability("end_voltage_cutoff:vah01"), Some(1.0));
        assert_eq!(one.probability("end_eol:vah01"), Some(0.0));
        assert_eq!(one.probability("infeasible"), Some(0.0));
        // The first flight does not depend on the fade laws: its DOD has no spread.
        let dod = one.bands(&f.name, "first_dod").unwrap();
        assert!((dod.p90 / dod.p10 - 1.0).abs() < 2.1e-3, "{dod:?}");
    }

    #[test]
    fn segment_draws_of_the_battery_build_each_mission() {
        // A drawn 1C current changes the stress, so each draw builds its own mission: the first
        // DOD stays, the flights spread more than with the laws alone.
        let req = vah01(
            1e-9,
            Some(("one_c_current_a", Distribution::Lognormal { sigma: 0.1 })),
        );
        let stats = segments_lifetimes(&req, None, &Draws::new(32, 9), &Silent).unwrap();
        let b = stats.bands("vah01", "flights").unwrap();
        assert!(b.p90 > b.p10 * 1.05, "{b:?}");
        // Not a segments mission: refused.
        let full = request(0.1, MissionSpec::full_discharge());
        let e = segments_lifetimes(&full, None, &Draws::new(2, 1), &Silent).unwrap_err();
        assert!(e.to_string().contains("segments mission"), "{e}");
    }

    /// `f` run on a pool of `threads` threads.
    pub(crate) fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    /// Holds the statistics of `run` the same on 1 and 2 threads and in two chunks split at
    /// `split` (merged either way round); the one-thread statistics.
    pub(crate) fn same_on_threads_and_chunks(
        d: Draws,
        split: u64,
        run: impl Fn(Draws) -> McStats + Sync,
    ) -> McStats {
        let one = on_threads(1, || run(d));
        assert_eq!(on_threads(2, || run(d)), one);
        let a = on_threads(2, || run(Draws { count: split, ..d }));
        let rest = Draws {
            count: d.count - split,
            first: d.first + split,
            ..d
        };
        let b = on_threads(1, || run(rest));
        let mut ab = a.clone();
        ab.merge(&b).unwrap();
        let mut ba = b;
        ba.merge(&a).unwrap();
        assert_eq!(ab, one);
        assert_eq!(ba, one);
        one
    }

    #[test]
    fn draws_do_not_depend_on_threads_or_chunks() {
        let req = request(0.2, MissionSpec::full_discharge());
        let run = |d: Draws| lifetimes(&req, 100.0, &d, &Silent).unwrap();
        // Two chunks with a boundary inside a CHUNK_DRAWS block.
        let one = same_on_threads_and_chunks(Draws::new(1000, 77), 333, run);
        assert_eq!(one.draws, 1000);
        // Serialised and read back (what a Dask worker sends): the same statistics.
        let back: McStats = serde_json::from_str(&serde_json::to_string(&one).unwrap()).unwrap();
        assert_eq!(back, one);
        // Another seed gives other numbers.
        assert_ne!(on_threads(2, || run(Draws::new(1000, 78))), one);
    }

    #[test]
    fn lognormal_alpha_gives_the_analytic_bands_of_the_cycles() {
        // Cycles fall monotonically with alpha, so their quantiles are the lives at alpha's
        // quantiles: P50 at the nominal alpha, P10 at alpha·e^{+1.2816σ}, P90 at e^{−1.2816σ}.
        let sigma = 0.1;
        let req = request(sigma, MissionSpec::full_discharge());
        let n = 4000;
        let stats = lifetimes(&req, 100.0, &Draws::new(n, 2026), &Silent).unwrap();
        let opts = req.options;
        let m = MissionSpec::full_discharge()
            .build(&req.scenario, ea_model::units::kmh_to_ms(100.0))
            .unwrap();
        for (fi, f) in req.spec.fade.iter().enumerate() {
            let life_at = |z: f64| {
                let mut spec = req.spec.clone();
                spec.fade[fi].alpha = f.alpha * (sigma * z).exp();
                spec.uncertainty.set_fade_table(&f.name, None);
                let s = spec.validate().unwrap();
                crate::study::life(&s, &s.fades[fi], &m, &opts, None)
                    .unwrap()
                    .cycles as f64
            };
            let b = stats.bands(&f.name, "cycles").unwrap();
            // Sampling error of the alpha quantile (lognormal density), ×2 for N ∝ α^-2 or
            // ×1 for the linear law: 4 standard errors plus the sketch's 0.1 %.
            for (q, z, got) in [(0.1, Z90, b.p10), (0.5, 0.0, b.p50), (0.9, -Z90, b.p90)] {
                let density = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
                let se_rel = (q * (1.0 - q) / n as f64).sqrt() / density * sigma;
                let truth = life_at(z);
                assert!(
                    (got / truth - 1.0).abs() < 2.0 * 4.0 * se_rel + 2e-3,
                    "{} q={q}: {got} vs {truth} (se {se_rel})",
                    f.name
                );
            }
            // The nominal life is the median's.
            assert!(b.p10 < b.p50 && b.p50 < b.p90, "{b:?}");
        }
    }

    #[test]
    fn p10_p90_covers_80_percent_of_independent_lives() {
        // Truth known: the same law; the bands from seed 1 cover ≈ 80 % of lives drawn with
        // seed 2, each computed alone.
        let req = request(0.3, MissionSpec::full_discharge());
        let n = 3000;
        let b = lifetimes(&req, 90.0, &Draws::new(n, 1), &Silent)
            .unwrap()
            .bands("sqrt", "total_range_km")
            .unwrap();
        let sampler = ScenarioSampler::new(&req.spec).unwrap();
        let opts = req.options;
        let inside = (0..n)
            .filter(|&k| {
                let s = sampler.draw(2, k).validate().unwrap();
                let m = MissionSpec::full_discharge()
                    .build(&s, ea_model::units::kmh_to_ms(90.0))
                    .unwrap();
                let f = s.fades.iter().find(|f| f.name == "sqrt").unwrap();
                let x = crate::study::life(&s, f, &m, &opts, None)
                    .unwrap()
                    .total_distance_m
                    / 1000.0;
                (b.p10..=b.p90).contains(&x)
            })
            .count();
        let cover = inside as f64 / n as f64;
        assert!((cover - 0.8).abs() < 0.03, "{cover}");
    }

    #[test]
    fn bad_requests_are_refused_with_one_line() {
        let req = request(0.1, MissionSpec::full_discharge());
        for (d, says) in [
            (
                Draws::new(0, 1),
                "invalid draws = 0: expected 1 to 10000000",
            ),
            (Draws::new(MAX_DRAWS + 1, 1), "expected 1 to 10000000"),
        ] {
            let e = lifetimes(&req, 100.0, &d, &Silent).unwrap_err().to_string();
            assert!(e.contains(says), "{e}");
        }
        let plain = Request::default().resolve().unwrap();
        let e = lifetimes(&plain, 100.0, &Draws::new(10, 1), &Silent)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no parameter of the scenario carries a distribution"),
            "{e}"
        );
        // A normal that leaves the physical range names the draw.
        let mut spec = ScenarioSpec::default();
        spec.uncertainty
            .insert("battery.eol_soh", Distribution::Normal { sd: 0.5 });
        let wild = Request {
            source: ScenarioSource::Spec(Box::new(spec)),
            ..Request::default()
        }
        .resolve()
        .unwrap();
        let e = lifetimes(&wild, 100.0, &Draws::new(100, 1), &Silent).unwrap_err();
        assert!(
            e.to_string()
                .contains("is not a physical scenario: invalid battery.eol_soh"),
            "{e}"
        );
        assert!(e.to_string().starts_with("invalid draws: draw "), "{e}");
        // Chunks of different studies do not merge.
        let mut a = lifetimes(&req, 100.0, &Draws::new(5, 1), &Silent).unwrap();
        let b = lifetimes(&req, 101.0, &Draws::new(5, 1), &Silent).unwrap();
        assert_ne!(a, b);
        let c = optimize_full_discharge(
            &req,
            Objective::Range,
            &SpeedBounds::default(),
            &Draws::new(2, 1),
            &Silent,
        )
        .unwrap();
        assert!(a.merge(&c).is_err());
    }

    #[test]
    fn cancellation_stops_the_run() {
        struct Stop;
        impl Progress for Stop {
            fn cancelled(&self) -> bool {
                true
            }
        }
        let req = request(0.1, MissionSpec::full_discharge());
        let e = lifetimes(&req, 100.0, &Draws::new(1000, 1), &Stop).unwrap_err();
        assert_eq!(e, Error::Interrupted);
        assert_eq!(e.kind(), crate::ErrorKind::Interrupted);
    }

    #[test]
    fn progress_counts_every_draw() {
        use std::sync::atomic::{AtomicU64, Ordering};
        struct Count(AtomicU64);
        impl Progress for Count {
            fn advance(&self, n: u64) {
                self.0.fetch_add(n, Ordering::Relaxed);
            }
        }
        let req = request(0.1, MissionSpec::full_discharge());
        let c = Count(AtomicU64::new(0));
        lifetimes(&req, 100.0, &Draws::new(1000, 1), &c).unwrap();
        assert_eq!(c.0.load(Ordering::Relaxed), 1000);
    }

    #[test]
    fn optimum_bands_bracket_the_nominal_optimum() {
        let req = request(0.1, MissionSpec::full_discharge());
        let bounds = SpeedBounds::default();
        let stats =
            optimize_full_discharge(&req, Objective::Range, &bounds, &Draws::new(64, 5), &Silent)
                .unwrap();
        let nominal =
            crate::optimize::optimize(&req.spec, Objective::Range, &bounds, &[], &req.options)
                .unwrap();
        let total: f64 = req
            .spec
            .fade
            .iter()
            .map(|f| stats.probability(&format!("best:{}", f.name)).unwrap())
            .sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        for r in &nominal {
            let b = stats.bands(&r.scenario, "total_range_km").unwrap();
            assert!(
                b.p10 <= r.total_range_km && r.total_range_km <= b.p90,
                "{r:?} {b:?}"
            );
            let s = stats.bands(&r.scenario, "speed_kmh").unwrap();
            assert!(s.p10 >= bounds.min_kmh && s.p90 <= bounds.max_kmh, "{s:?}");
        }
    }

    #[test]
    fn uam_bands_and_probabilities() {
        let req = request(0.1, MissionSpec::fixed_leg(50.0));
        let leg = FixedLegSpec::default();
        let speeds = crate::sweep::speed_grid(100.0, 150.0, 10.0).unwrap();
        let nominal = crate::uam::optimize_uam(&req.scenario, &leg, &speeds, &req.options).unwrap();
        let d = Draws::new(40, 3);
        let stats = optimize_uam(&req, &leg, &speeds, nominal.best.speed_kmh, &d, &Silent).unwrap();
        let p = |e: &str| stats.probability(e).unwrap();
        let best: f64 = ["linear", "sqrt", "sqrt-exp"]
            .iter()
            .map(|n| p(&format!("best:{n}")))
            .sum();
        assert!((best + p("infeasible") - 1.0).abs() < 1e-12);
        let b = stats.bands("best", "speed_kmh").unwrap();
        assert!(speeds.contains(&b.p50), "{b:?}");
        let f = stats.bands("best", "flights").unwrap();
        assert!(
            f.p10 <= nominal.best.flights as f64 * 1.5 && f.p90 > 0.0,
            "{f:?}"
        );
        // Bad nominal speed.
        assert!(optimize_uam(&req, &leg, &speeds, 101.0, &d, &Silent).is_err());
        // The report groups the rows.
        let r = stats.report();
        assert_eq!(r.rows[0].row, "best");
        assert_eq!(r.rows.len(), 4);
        assert_eq!(r.events.len(), 8);
        // A window of ±10 km/h around the nominal optimum.
        let w = window(&speeds, nominal.best.speed_kmh, 10.0).unwrap();
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(window(&speeds, 120.0, 0.0).is_err());
    }

    #[test]
    fn grid_optimum_draws_flying_the_speeds_that_can_be_best_give_the_full_grids_statistics() {
        // The default (crate::grid_draws) against `exact` (every speed of every draw), with the
        // capacity drawn too and wide fade spreads, on several seeds: the same statistics.
        let mut req = request(0.3, MissionSpec::fixed_leg(50.0));
        req.spec.uncertainty.set_table(
            "battery",
            Some([("capacity_ah".to_string(), Distribution::Normal { sd: 8.0 })].into()),
        );
        let speeds = crate::sweep::speed_grid(90.0, 170.0, 2.0).unwrap();
        let nominal =
            crate::uam::grid_optimum(&req.scenario, &req.mission, &speeds, &req.options).unwrap();
        for seed in [1, 2, 17] {
            let d = Draws::new(16, seed);
            let run = |exact: bool| {
                let r = Resolved {
                    exact,
                    ..req.clone()
                };
                optimize_grid(&r, &speeds, nominal.best.speed_kmh, &d, &Silent).unwrap()
            };
            let (fast, full) = (run(false), run(true));
            assert_eq!(fast, full, "seed {seed}");
            assert!(fast.probability("best_on_grid_edge").is_some());
        }
    }
}

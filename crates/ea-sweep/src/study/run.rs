//! [`Study`]: the one place that decides, for a (question, mission kind, draws), what is flown,
//! what is refused, and what the answer says.

use ea_model::lifetime::StopReason;
use ea_model::mission::{FixedLegSpec, MissionKind, MissionSpec};
use serde::Serialize;
use serde_json::{Map, Value, json};

use super::answer::{Answer, Bands, Figure, PythonView, Section, TextRole};
use super::question::{Axis, Question, Speeds};
use super::text;
use crate::Error;
use crate::montecarlo::{self as mc, Draws, McStats, Progress};
use crate::optimize::{Objective, SpeedBounds};
use crate::request::Resolved;
use crate::request::defaults::{self, SpeedGrid};
use crate::sweep::{SweepTable, speed_grid};
use crate::sweep_bands::{BandAxis, row_name, scale_row_name};
use crate::table::{Column, Table, TypedRows, Values};
use crate::uam::GridOptimum;
use crate::words::{banded, human_number as num, percent, spoken};

/// The most work one Monte Carlo run may imply, in flight-equivalents: a nominal fixed-leg
/// flight is 1, a closed-form life [`CLOSED_FORM_WORK`], a marched flight (a pack or a segments
/// mission) [`MARCHED_FLIGHT_WORK`]. 2·10¹¹ is about three minutes of one core on this
/// project's 2-core machines (a nominal flight ≈ 1 ns); a run beyond it is refused before its
/// first draw, naming the estimate ([`Study::run`]).
pub const MAX_DRAW_WORK: f64 = 2e11;
/// Work of one closed-form life (≈ 0.1 µs), flight-equivalents.
pub const CLOSED_FORM_WORK: f64 = 100.0;
/// Work of one marched flight (a pack's fixed leg, a segments flight: ≈ 1–2 µs),
/// flight-equivalents.
pub const MARCHED_FLIGHT_WORK: f64 = 1500.0;

/// A question asked of a resolved request, checked: [`Study::run`] answers it.
#[derive(Debug, Clone)]
pub struct Study {
    req: Resolved,
    question: Question,
    draws: Option<Draws>,
    figure: bool,
    /// Whether the answer records its inputs ([`Answer::inputs`]; not for a caller that
    /// discards them: [`Study::without_inputs`]).
    inputs: bool,
    plan: Plan,
}

/// The checked cell of the (question × mission × draws) table.
#[derive(Debug, Clone)]
enum Plan {
    /// One history per battery type at one speed (full discharge or fixed leg).
    Lifetime { speed_kmh: f64 },
    /// One history per battery type of a segments mission.
    SegmentsLifetime { speed_kmh: Option<f64> },
    /// Lives over speeds.
    SweepSpeeds {
        speeds: Vec<f64>,
        grid: Option<SpeedGrid>,
        capacities: Vec<f64>,
    },
    /// Lives over power scales (segments).
    SweepPower {
        scales: Vec<f64>,
        grid: SpeedGrid,
        speed_kmh: Option<f64>,
    },
    /// Brent's method per battery type (full discharge).
    OptimizeFull {
        objective: Objective,
        bounds: SpeedBounds,
        capacities: Vec<f64>,
    },
    /// Most flights over a grid (fixed leg, segments).
    OptimizeGrid {
        speeds: Vec<f64>,
        grid: Option<SpeedGrid>,
        window_kmh: Option<f64>,
    },
}

impl Plan {
    /// The lifetime cell: a speed for every mission but a segments mission whose cruise
    /// segments state their own; a history needs a cycle cap it can hold.
    fn lifetime(req: &Resolved, speed_kmh: Option<f64>, draws: bool) -> Result<Self, Error> {
        let kind = req.kind();
        let speed = speed_kmh
            .map(|v| crate::study::check_speed("speed", v))
            .transpose()?;
        if !draws {
            crate::study::check_history_cap(&req.options)?;
        }
        match (kind, speed) {
            (MissionKind::Segments, s) => {
                if s.is_none() && req.mission.needs_speed() {
                    return Err(invalid(
                        "speed",
                        "the segments mission has a cruise segment without its own \
                         speed_kmh: give the study's cruise speed (e.g. 100 km/h)",
                    ));
                }
                // The study speed serves only cruise segments without their own.
                Ok(Plan::SegmentsLifetime {
                    speed_kmh: s.filter(|_| req.mission.needs_speed()),
                })
            }
            (_, Some(v)) => Ok(Plan::Lifetime { speed_kmh: v }),
            (_, None) => Err(invalid(
                "speed",
                format!(
                    "the {} mission needs a cruise speed (e.g. 100 km/h)",
                    req.mission.kind_name()
                ),
            )),
        }
    }

    /// The sweep cells: over speeds (every mission whose flights a speed changes; capacities on
    /// the full discharge and the fixed leg, nominal only), or over power scales (segments).
    fn sweep(
        req: &Resolved,
        axis: &Axis,
        capacities_ah: &[f64],
        draws: bool,
    ) -> Result<Self, Error> {
        let kind = req.kind();
        if draws && !capacities_ah.is_empty() {
            return Err(one_capacity_with_draws());
        }
        // With draws, one band row per scenario and point, within the limit.
        let band_rows = |points: usize, what: &str| match draws {
            true => crate::sweep_bands::check_band_rows(req.scenario.fades.len(), points, what),
            false => Ok(()),
        };
        match axis {
            Axis::Speed(s) => {
                if !capacities_ah.is_empty() && kind == MissionKind::Segments {
                    return Err(invalid(
                        "capacity_ah",
                        "a list of capacities applies to the full-discharge and \
                         fixed-leg missions; give one capacity for a segments mission",
                    ));
                }
                if kind == MissionKind::Segments && !req.mission.needs_speed() {
                    return Err(no_study_speed("sweep"));
                }
                let (speeds, grid) = speed_list(s, defaults::Study::Sweep, kind)?;
                band_rows(speeds.len(), "speed")?;
                Ok(Plan::SweepSpeeds {
                    speeds,
                    grid,
                    capacities: capacities_ah.to_vec(),
                })
            }
            Axis::PowerScale { scales, speed_kmh } => {
                if kind != MissionKind::Segments {
                    return Err(invalid(
                        "power_scale",
                        "a power-scale sweep applies only to a segments mission \
                         ([mission] kind = \"segments\")",
                    ));
                }
                if !capacities_ah.is_empty() {
                    return Err(invalid(
                        "capacity_ah",
                        "a power-scale sweep takes one capacity",
                    ));
                }
                let list = crate::sweep::scale_grid(*scales)?;
                let speed = speed_kmh
                    .map(|v| crate::study::check_speed("speed", v))
                    .transpose()?;
                band_rows(list.len(), "power scale")?;
                Ok(Plan::SweepPower {
                    scales: list,
                    grid: *scales,
                    speed_kmh: speed,
                })
            }
        }
    }

    /// The optimisation cells: Brent's method within bounds on the full discharge (range or
    /// endurance), a grid of speeds on a fixed leg or a segments mission (flights).
    fn optimize(
        req: &Resolved,
        objective: Option<Objective>,
        speeds: &Speeds,
        capacities_ah: &[f64],
        draw_window_kmh: Option<f64>,
        draws: bool,
    ) -> Result<Self, Error> {
        let kind = req.kind();
        if draw_window_kmh.is_some() && !draws {
            return Err(invalid(
                "draw_window",
                "it narrows the speeds of the draws, so it needs draws",
            ));
        }
        if draws && !capacities_ah.is_empty() {
            return Err(one_capacity_with_draws());
        }
        match kind {
            MissionKind::FullDischarge => {
                let objective = objective.unwrap_or(Objective::Range);
                if objective == Objective::Flights {
                    return Err(invalid(
                        "objective",
                        "flights applies to a fixed-leg or segments mission: a full \
                         discharge maximises the lifetime range or endurance",
                    ));
                }
                if draw_window_kmh.is_some() {
                    return Err(invalid(
                        "draw_window",
                        "it applies only to the fixed-leg and segments missions (the \
                         full-discharge optimum is found by Brent's method, not on a \
                         grid)",
                    ));
                }
                let g = match speeds {
                    Speeds::Default => defaults::speeds(defaults::Study::Optimize, kind),
                    Speeds::Grid(g) => *g,
                    Speeds::List(_) => {
                        return Err(invalid(
                            "speed",
                            "the full-discharge optimum is searched within bounds \
                             (min, max[, step]), not over a list of speeds",
                        ));
                    }
                };
                speed_grid(g.0, g.1, g.2)?;
                Ok(Plan::OptimizeFull {
                    objective,
                    bounds: SpeedBounds {
                        min_kmh: g.0,
                        max_kmh: g.1,
                        step_kmh: g.2,
                    },
                    capacities: capacities_ah.to_vec(),
                })
            }
            MissionKind::FixedLeg | MissionKind::Segments => {
                if let Some(o) = objective.filter(|o| *o != Objective::Flights) {
                    return Err(invalid(
                        "objective",
                        format!(
                            "{} applies only to the full-discharge mission: the {} \
                             mission maximises the number of flights",
                            o.as_str(),
                            req.mission.kind_name()
                        ),
                    ));
                }
                if !capacities_ah.is_empty() {
                    return Err(invalid(
                        "capacity_ah",
                        format!(
                            "a list of capacities applies only to the full-discharge \
                             mission; give one capacity for the {} mission",
                            req.mission.kind_name()
                        ),
                    ));
                }
                if kind == MissionKind::Segments && !req.mission.needs_speed() {
                    return Err(invalid(
                        "mission",
                        "no cruise segment of the segments mission takes the study \
                         speed (each states its own speed_kmh, or its power is given): \
                         there is no speed to optimise; give a cruise segment a \
                         distance_km and no speed_kmh",
                    ));
                }
                let (speeds, grid) = speed_list(speeds, defaults::Study::Optimize, kind)?;
                if let Some(w) = draw_window_kmh {
                    ea_model::error::positive("draw_window", w, "km/h")?;
                }
                Ok(Plan::OptimizeGrid {
                    speeds,
                    grid,
                    window_kmh: draw_window_kmh,
                })
            }
        }
    }
}

fn invalid(field: &str, message: impl Into<String>) -> Error {
    Error::invalid(field, message)
}

/// The speeds of `speeds` for a question on a mission of `kind`, and the grid they came from.
fn speed_list(
    speeds: &Speeds,
    study: defaults::Study,
    kind: MissionKind,
) -> Result<(Vec<f64>, Option<SpeedGrid>), Error> {
    match speeds {
        Speeds::Default => {
            let g = defaults::speeds(study, kind);
            Ok((speed_grid(g.0, g.1, g.2)?, Some(g)))
        }
        Speeds::Grid(g) => Ok((speed_grid(g.0, g.1, g.2)?, Some(*g))),
        Speeds::List(v) => {
            crate::study::check_speeds(v)?;
            Ok((v.clone(), None))
        }
    }
}

impl Study {
    /// Checks `question` against the request and the draws: every "applies only to" rule of
    /// the (question × mission × draws) table, refused here with one line before any work.
    ///
    /// # Errors
    /// Bad input ([`crate::ErrorKind::BadInput`]) naming the argument.
    pub fn new(req: Resolved, question: Question, draws: Option<Draws>) -> Result<Self, Error> {
        if let Some(d) = &draws {
            d.validate()?;
        }
        let plan = match &question {
            Question::Lifetime { speed_kmh } => Plan::lifetime(&req, *speed_kmh, draws.is_some())?,
            Question::Sweep {
                axis,
                capacities_ah,
            } => Plan::sweep(&req, axis, capacities_ah, draws.is_some())?,
            Question::Optimize {
                objective,
                speeds,
                capacities_ah,
                draw_window_kmh,
            } => Plan::optimize(
                &req,
                *objective,
                speeds,
                capacities_ah,
                *draw_window_kmh,
                draws.is_some(),
            )?,
        };
        Ok(Self {
            req,
            question,
            draws,
            figure: false,
            inputs: true,
            plan,
        })
    }

    /// The same study without its inputs in the answer ([`Answer::inputs`] left `null`): for a
    /// caller that does not return them (the Python wheel, whose answers are the tables and
    /// the warnings). The scenario and mission as JSON were a fifth of the Rust side of the
    /// paper's 303-life sweep called from Python (issue 22); nothing else changes.
    pub fn without_inputs(mut self) -> Self {
        self.inputs = false;
        self
    }

    /// The same study with the data of its figure in the answer ([`Answer::figure`]).
    ///
    /// # Errors
    /// With draws (a figure shows the nominal answer), or a cell that has no figure.
    pub fn with_figure(mut self) -> Result<Self, Error> {
        if self.draws.is_some() {
            return Err(invalid(
                "plot",
                "a figure draws the nominal answer: leave out the draws for a plot",
            ));
        }
        let kind = self.req.kind();
        let none = match (&self.plan, kind) {
            (Plan::SegmentsLifetime { .. }, _) => {
                Some("a lifetime of a segments mission has no figure yet (use CSV output)")
            }
            (Plan::SweepSpeeds { .. }, MissionKind::FixedLeg) => Some(
                "a sweep of the fixed leg has no figure; the optimisation of the fixed leg has \
                 one (Fig. 6)",
            ),
            (Plan::SweepSpeeds { capacities, .. }, MissionKind::FullDischarge)
                if !capacities.is_empty() =>
            {
                Some("a sweep over several capacities has no figure")
            }
            (Plan::SweepSpeeds { .. } | Plan::SweepPower { .. }, MissionKind::Segments) => {
                Some("a sweep of a segments mission has no figure yet")
            }
            (Plan::OptimizeGrid { .. }, MissionKind::Segments) => {
                Some("an optimisation of a segments mission has no figure yet")
            }
            (Plan::OptimizeFull { capacities, .. }, _) if !capacities.is_empty() => {
                Some("an optimisation over several capacities has no figure")
            }
            _ => None,
        };
        if let Some(why) = none {
            return Err(invalid("plot", why));
        }
        self.figure = true;
        Ok(self)
    }

    /// The resolved request.
    pub fn request(&self) -> &Resolved {
        &self.req
    }

    /// The question.
    pub fn question(&self) -> &Question {
        &self.question
    }

    /// The draws, if any.
    pub fn draws(&self) -> Option<&Draws> {
        self.draws.as_ref()
    }

    /// Answers the question: the nominal answer, and with draws their bands (`progress` is
    /// polled before every draw; a cancelled run is [`Error::Interrupted`]).
    ///
    /// # Errors
    /// A mission no speed can fly ([`crate::ErrorKind::Infeasible`]), bad draws, a run whose
    /// work exceeds [`MAX_DRAW_WORK`], or an interrupted run.
    pub fn run(&self, progress: &dyn Progress) -> Result<Answer, Error> {
        let mut nominal = self.nominal()?;
        if let Some(d) = self.draws {
            self.check_work(&nominal, &d)?;
            let stats = self.stats(&nominal, &d, progress)?;
            self.band(&mut nominal, d, stats);
        }
        Ok(nominal.answer)
    }

    /// The bands' names of `rows` by `name`; none without draws (only the bands read them, and
    /// a row name is a formatted number: 303 of them were a tenth of a Python sweep call).
    fn band_names<R>(
        &self,
        rows: impl IntoIterator<Item = R>,
        name: impl Fn(R) -> String,
    ) -> Vec<String> {
        if self.draws.is_some() {
            rows.into_iter().map(name).collect()
        } else {
            Vec::new()
        }
    }

    /// The nominal answer (no draws), with what the draws need of it.
    ///
    /// # Errors
    /// As [`Self::run`].
    pub fn nominal(&self) -> Result<Nominal, Error> {
        let (req, opts) = (&self.req, &self.req.options);
        let mut n = match &self.plan {
            Plan::Lifetime { speed_kmh } => self.lifetime(*speed_kmh)?,
            Plan::SegmentsLifetime { speed_kmh } => self.segments_lifetime(*speed_kmh)?,
            Plan::SweepSpeeds {
                speeds,
                grid,
                capacities,
            } => self.sweep_speeds(speeds, *grid, capacities)?,
            Plan::SweepPower {
                scales,
                grid,
                speed_kmh,
            } => self.sweep_power(scales, *grid, *speed_kmh)?,
            Plan::OptimizeFull {
                objective,
                bounds,
                capacities,
            } => self.optimize_full(*objective, bounds, capacities)?,
            Plan::OptimizeGrid { speeds, grid, .. } => self.optimize_grid(speeds, *grid)?,
        };
        // The inputs: the scenario as flown, the mission, the question's own, the cycle cap.
        if self.inputs {
            let mut inputs = Map::new();
            inputs.insert("scenario".into(), to_json(&req.spec));
            inputs.insert("mission".into(), to_json(&req.mission));
            for (k, v) in std::mem::take(&mut n.inputs) {
                inputs.insert(k.into(), v);
            }
            inputs.insert("max_cycles".into(), Value::from(opts.max_cycles));
            n.answer.inputs = Value::Object(inputs);
        }
        if !req.defaults_used.is_empty() {
            n.answer.notes.push(format!(
                "the scenario file leaves out {}: the built-in defaults fill them (eaplan config \
                 --default prints them)",
                req.defaults_used.join(", ")
            ));
        }
        Ok(n)
    }

    /// The Monte Carlo statistics of draws `d` (a whole run, or a chunk of one: they merge).
    ///
    /// # Errors
    /// As [`Self::run`].
    pub fn stats(
        &self,
        nominal: &Nominal,
        d: &Draws,
        progress: &dyn Progress,
    ) -> Result<McStats, Error> {
        let req = &self.req;
        match &self.plan {
            Plan::Lifetime { speed_kmh } => mc::lifetimes(req, *speed_kmh, d, progress),
            Plan::SegmentsLifetime { speed_kmh } => {
                mc::segments_lifetimes(req, *speed_kmh, d, progress)
            }
            Plan::SweepSpeeds { speeds, .. } => {
                crate::sweep_bands::sweep_axis(req, BandAxis::Speeds(speeds), d, progress)
            }
            Plan::SweepPower {
                scales, speed_kmh, ..
            } => crate::sweep_bands::sweep_axis(
                req,
                BandAxis::PowerScales {
                    scales,
                    speed_kmh: *speed_kmh,
                },
                d,
                progress,
            ),
            Plan::OptimizeFull {
                objective, bounds, ..
            } => mc::optimize_full_discharge(req, *objective, bounds, d, progress),
            Plan::OptimizeGrid { .. } => mc::optimize_grid(
                req,
                &nominal.draw_speeds,
                nominal.best_kmh.unwrap_or(f64::NAN),
                d,
                progress,
            ),
        }
    }

    /// The answer with the bands of `stats` (merged from every chunk of draws `d`): the nominal
    /// rows with their bands, the answer in words, and the warnings of the draws.
    pub fn banded(&self, mut nominal: Nominal, d: Draws, stats: McStats) -> Answer {
        self.band(&mut nominal, d, stats);
        nominal.answer
    }

    /// Refuses draws whose work (flights × draws, weighted by what a flight costs) exceeds
    /// [`MAX_DRAW_WORK`], before the first draw.
    fn check_work(&self, nominal: &Nominal, d: &Draws) -> Result<(), Error> {
        let total = nominal.work * d.count as f64;
        if total > MAX_DRAW_WORK {
            let fits = (MAX_DRAW_WORK / nominal.work.max(1.0)).floor().max(1.0);
            return Err(invalid(
                "draws",
                format!(
                    "{} draws of this study imply about {:.1e} flight-equivalents of work (one \
                     draw ≈ {:.1e}), above the limit of {:.0e} (about three minutes of one core): \
                     at most {} draws of it are accepted; narrow the study (fewer speeds, a \
                     --draw-window, a lower --max-cycles) or split the draws over a cluster \
                     (eaplan.dask)",
                    d.count, total, nominal.work, MAX_DRAW_WORK, fits as u64
                ),
            ));
        }
        Ok(())
    }

    /// Puts the bands of `stats` into the nominal answer.
    fn band(&self, nominal: &mut Nominal, d: Draws, stats: McStats) {
        let mut warnings = Vec::new();
        let headline = match &self.plan {
            Plan::Lifetime { speed_kmh } => self.lifetime_words(nominal, &stats, *speed_kmh),
            Plan::SegmentsLifetime { .. } => self.segments_words(nominal, &stats, &mut warnings),
            Plan::SweepSpeeds { .. } | Plan::SweepPower { .. } => {
                self.sweep_words(nominal, &stats, &mut warnings)
            }
            Plan::OptimizeFull { objective, .. } => self.optimum_words(nominal, &stats, *objective),
            Plan::OptimizeGrid { .. } => self.grid_words(nominal, &stats, &mut warnings),
        };
        let rows = std::mem::take(&mut nominal.band_rows);
        let row_names = std::mem::take(&mut nominal.band_row_names);
        let a = &mut nominal.answer;
        for w in warnings {
            a.warn(w);
        }
        a.headline = headline;
        a.bands = Some(Bands {
            draws: d,
            stats,
            rows,
            row_names,
            compact: matches!(
                self.plan,
                Plan::SweepSpeeds { .. } | Plan::SweepPower { .. }
            ),
        });
        // The banded rows replace the nominal sections.
        a.sections.clear();
    }

    // -----------------------------------------------------------------------------------------
    // The bands in words

    fn lifetime_words(&self, n: &Nominal, stats: &McStats, speed_kmh: f64) -> Vec<String> {
        let rows = n.band_rows.as_slice();
        let mut headline = Vec::new();
        for (f, r) in self.req.scenario.fades.iter().zip(rows) {
            headline.push(format!(
                "Scenario {} at {} km/h: {} cycles, {} km over the life (nominal {} \
                 cycles).",
                f.name,
                num(speed_kmh),
                banded(stats.bands(&f.name, "cycles")),
                banded(stats.bands(&f.name, "total_range_km")),
                r.get("cycles").and_then(Value::as_u64).unwrap_or(0)
            ));
        }
        headline
    }

    fn segments_words(
        &self,
        n: &Nominal,
        stats: &McStats,
        warnings: &mut Vec<String>,
    ) -> Vec<String> {
        let rows = n.band_rows.as_slice();
        let mut headline = Vec::new();
        for (f, r) in self.req.scenario.fades.iter().zip(rows) {
            let ends: Vec<String> = mc::SEGMENTS_ENDS
                .iter()
                .filter_map(|e| {
                    let p =
                        stats.probability(&format!("end_{}:{}", e.replace('-', "_"), f.name))?;
                    (p > 0.0).then(|| format!("{e} on {}", percent(p)))
                })
                .collect();
            let segment = r
                .get("end_segment")
                .and_then(Value::as_str)
                .map_or(String::new(), |g| format!(" in {g}"));
            headline.push(format!(
                "Scenario {}: {} flights to end of life, final resistance ×{} (nominal {} \
                 flights, {}{segment}); ends: {}.",
                f.name,
                banded(stats.bands(&f.name, "flights")),
                banded(stats.bands(&f.name, "final_resistance_factor")),
                r.get("flights").and_then(Value::as_u64).unwrap_or(0),
                r.get("end_reason").and_then(Value::as_str).unwrap_or(""),
                if ends.is_empty() {
                    "no draw flew".to_string()
                } else {
                    ends.join(", ")
                },
            ));
        }
        if let Some(w) = crate::warnings::segments_infeasible_draws(stats) {
            warnings.push(w);
        }
        headline
    }

    fn sweep_words(&self, n: &Nominal, stats: &McStats, warnings: &mut Vec<String>) -> Vec<String> {
        let (rows, row_names) = (n.band_rows.as_slice(), n.band_row_names.as_slice());
        let mut headline = Vec::new();
        let (metric, unit, what) = match self.req.kind() {
            MissionKind::FullDischarge => ("total_range_km", "km", "the most lifetime range"),
            _ => ("flights", "flights", "the most flights"),
        };
        let axis = match self.plan {
            Plan::SweepPower { .. } => "power_scale",
            _ => "speed_kmh",
        };
        for f in &self.req.scenario.fades {
            let best = rows
                .iter()
                .zip(row_names)
                .filter(|(r, _)| r.get("scenario").and_then(Value::as_str) == Some(f.name.as_str()))
                .max_by(|a, b| {
                    let x = |r: &Map<String, Value>| r.get(metric).and_then(Value::as_f64);
                    x(a.0).unwrap_or(0.0).total_cmp(&x(b.0).unwrap_or(0.0))
                });
            if let Some((r, name)) = best {
                let at = r.get(axis).and_then(Value::as_f64).unwrap_or(0.0);
                let at = if axis == "power_scale" {
                    format!("power ×{}", num(at))
                } else {
                    format!("{} km/h", num(at))
                };
                let nominal = r.get(metric).and_then(Value::as_f64).unwrap_or(0.0);
                headline.push(format!(
                    "Scenario {}: {what} nominally at {at}, {} {unit} (nominal {}).",
                    f.name,
                    banded(stats.bands(name, metric)),
                    spoken(nominal)
                ));
            }
        }
        let worst = |kind: &str| {
            row_names
                .iter()
                .filter_map(|n| stats.probability(&format!("{kind}:{n}")))
                .fold(0.0_f64, f64::max)
        };
        if let Some(w) =
            crate::warnings::sweep_draws_at_cycle_cap(stats, self.req.options.max_cycles)
        {
            warnings.push(w);
        }
        let infeasible = worst("infeasible");
        if infeasible > 0.0 {
            headline.push(format!(
                "On up to {} of draws of a row the first {} needs more than the DOD \
                 limit: those draws count 0 flights (p_infeasible per row).",
                percent(infeasible),
                if self.req.kind() == MissionKind::FixedLeg {
                    "leg"
                } else {
                    "flight"
                }
            ));
        }
        headline
    }

    fn optimum_words(&self, n: &Nominal, stats: &McStats, objective: Objective) -> Vec<String> {
        let rows = n.band_rows.as_slice();
        let mut headline = Vec::new();
        let total = match objective {
            Objective::Endurance => ("total_endurance_h", "h"),
            _ => ("total_range_km", "km"),
        };
        for r in rows {
            let name = r.get("scenario").and_then(Value::as_str).unwrap_or("");
            headline.push(format!(
                "Scenario {name}: best speed {} km/h, lifetime {} {} {}; the best \
                 battery on {} of draws.",
                banded(stats.bands(name, "speed_kmh")),
                objective.as_str(),
                banded(stats.bands(name, total.0)),
                total.1,
                percent(stats.probability(&format!("best:{name}")).unwrap_or(0.0))
            ));
        }
        headline
    }

    fn grid_words(&self, n: &Nominal, stats: &McStats, warnings: &mut Vec<String>) -> Vec<String> {
        let rows = n.band_rows.as_slice();
        let mut headline = Vec::new();
        let best_v = n.best_kmh.unwrap_or(f64::NAN);
        let odds: Vec<String> = self
            .req
            .scenario
            .fades
            .iter()
            .map(|f| {
                let p = |e: &str| stats.probability(e).unwrap_or(0.0);
                format!(
                    "{} {} ({} at {} km/h)",
                    f.name,
                    percent(p(&format!("best:{}", f.name))),
                    percent(p(&format!("best_at_nominal_speed:{}", f.name))),
                    num(best_v)
                )
            })
            .collect();
        let best = rows.first();
        let get = |k: &str| best.and_then(|r| r.get(k)).cloned().unwrap_or(Value::Null);
        headline.push(format!(
            "Most flights of {}: nominally {} at {} km/h ({} flights). Over the draws \
             the best speed is {} km/h and the most flights {}.",
            match &self.req.mission {
                MissionSpec::FixedLeg(l) => format!("the {} km leg", num(l.leg_km)),
                _ => "the segments mission".to_string(),
            },
            get("scenario").as_str().unwrap_or(""),
            num(best_v),
            get("flights"),
            banded(stats.bands("best", "speed_kmh")),
            banded(stats.bands("best", "flights")),
        ));
        headline.push(format!("The best battery: {}.", odds.join(", ")));
        if let Some(w) = crate::warnings::draws_on_grid_edge(stats, &n.draw_speeds) {
            warnings.push(w);
        }
        if let Some(p) = stats.probability("infeasible").filter(|&p| p > 0.0) {
            headline.push(format!(
                "No speed flies the {} on {} of draws (left out of the bands).",
                if self.req.kind() == MissionKind::FixedLeg {
                    "leg"
                } else {
                    "mission"
                },
                percent(p)
            ));
        }
        headline
    }

    // -----------------------------------------------------------------------------------------
    // The cells

    fn lifetime(&self, speed_kmh: f64) -> Result<Nominal, Error> {
        let (req, opts) = (&self.req, &self.req.options);
        if self.draws.is_some() {
            // Bands need the nominal life of each battery type, not its history.
            let m = crate::study::missions(&req.scenario, &req.mission, &[speed_kmh])?
                .pop()
                .ok_or_else(|| invalid("speed", "no speed to evaluate"))?;
            return self.band_lives(
                m,
                Some(speed_kmh),
                vec![("speed_kmh", json!(speed_kmh))],
                |f, life| {
                    object(json!({
                        "scenario": f.name,
                        "speed_kmh": speed_kmh,
                        "cycles": life.cycles,
                        "total_endurance_h": life.total_duration_s / 3600.0,
                        "total_range_km": life.total_distance_m / 1000.0,
                        "final_soh": life.final_soh,
                        "end_reason": life.stop.as_str(),
                    }))
                },
            );
        }
        if let MissionSpec::FixedLeg(leg) = &req.mission {
            return self.leg_history(leg, speed_kmh);
        }
        let (runs, warnings) =
            crate::lifetime::full_discharge_histories_checked(&req.spec, speed_kmh, opts)?;
        let (mut a, rows) = self.histories(runs, warnings)?;
        if self.figure {
            if rows.is_empty() {
                return Err(invalid(
                    "plot",
                    "no cycle was flown, so there is no history to plot",
                ));
            }
            a.figure = Some(Figure::Cycles { rows, speed_kmh });
        }
        Ok(Nominal {
            answer: a,
            inputs: vec![("speed_kmh", json!(speed_kmh))],
            ..Nominal::default()
        })
    }

    /// The answer of lives flown with their histories: the summary of each (a table the Python
    /// columns leave out), then every row of all; and the rows, for a figure.
    fn histories<S: Serialize, R: Serialize>(
        &self,
        runs: Vec<(S, Vec<R>)>,
        warnings: Vec<String>,
    ) -> Result<(Answer, Vec<R>), Error> {
        let (summaries, rows): (Vec<S>, Vec<Vec<R>>) = runs.into_iter().unzip();
        let rows: Vec<R> = rows.into_iter().flatten().collect();
        let mut a = self.empty_answer("results");
        a.warnings = warnings;
        a.sections = vec![
            Section::table("summary", table(&summaries)?, TextRole::Shown(None)).python_as(None),
            Section::table("results", table(&rows)?, TextRole::Shown(None)),
        ];
        Ok((a, rows))
    }

    fn leg_history(&self, leg: &FixedLegSpec, speed_kmh: f64) -> Result<Nominal, Error> {
        let (req, opts) = (&self.req, &self.req.options);
        let h = crate::uam::uam_history(&req.scenario, leg, speed_kmh, opts)?.require_feasible()?;
        let mut a = self.empty_answer("results");
        a.warnings = crate::warnings::uam_history_warnings(&req.scenario, &h);
        let mission = MissionSpec::FixedLeg(*leg);
        a.warnings
            .extend(crate::warnings::charge_warnings(&req.scenario, &mission));
        // the charge that refills the first flight (none without a charge)
        let q0 = req.scenario.battery.capacity_c();
        let charge = match leg.charge {
            Some(_) => crate::study::missions(&req.scenario, &mission, &[speed_kmh])?
                .pop()
                .map(|m| m.charge_time(m.first_charge_c(q0), q0, 1.0)),
            None => None,
        };
        let charge = crate::sweep::ChargeColumns::of(charge.flatten());
        if let Some(w) = crate::study::cycle_cap_warning(
            h.scenarios
                .iter()
                .filter(|s| s.outcome.end_reason == StopReason::CycleCap)
                .count(),
            h.scenarios.len(),
            opts.max_cycles,
        ) {
            a.warn(w);
        }
        a.headline = text::leg_history(&h);
        let rows: Vec<_> = h.rows().collect();
        a.sections = vec![
            Section::value("mission", leg_json(leg)).python_as(None),
            Section::value("flight", {
                let mut f = json!({
                    "speed_kmh": h.speed_kmh,
                    "charge_ah": h.charge_ah,
                    "c_rate": h.c_rate,
                    "first_dod": h.first_dod,
                });
                if let (Some(o), Ok(Value::Object(c))) =
                    (f.as_object_mut(), serde_json::to_value(charge))
                {
                    o.extend(c);
                }
                f
            })
            .python_as(None),
            Section::table(
                "summary",
                table(&text::leg_summaries(&h))?,
                TextRole::Shown(None),
            )
            .python_as(None),
            Section::table("results", table(&rows)?, TextRole::Shown(None)),
        ];
        if self.figure {
            a.figure = Some(Figure::FixedLegHistory(Box::new(h)));
        }
        Ok(Nominal {
            answer: a,
            inputs: vec![("speed_kmh", json!(speed_kmh))],
            ..Nominal::default()
        })
    }

    fn segments_lifetime(&self, speed_kmh: Option<f64>) -> Result<Nominal, Error> {
        let (req, opts) = (&self.req, &self.req.options);
        let inputs = speed_kmh
            .map(|v| vec![("speed_kmh", json!(v))])
            .unwrap_or_default();
        if self.draws.is_some() {
            crate::study::check_resistance(&req.scenario, &req.mission)?;
            let m = match speed_kmh {
                Some(v) => req
                    .mission
                    .build(&req.scenario, ea_model::units::kmh_to_ms(v))?,
                None => req.mission.build_without_speed(&req.scenario)?,
            };
            crate::study::check_first_flight(&m)?;
            let power_scale = match &req.mission {
                MissionSpec::Segments(g) => g.power_scale,
                _ => 1.0,
            };
            let scenario = &req.scenario;
            return self.band_lives(m.clone(), None, inputs, |f, life| {
                let row =
                    crate::sweep::segments_row(scenario, &f.name, speed_kmh, power_scale, &m, life);
                object(to_json(&row))
            });
        }
        let (runs, warnings) = crate::lifetime::segments_histories_checked(
            &req.scenario,
            &req.mission,
            speed_kmh,
            opts,
        )?;
        let (a, _) = self.histories(runs, warnings)?;
        Ok(Nominal {
            answer: a,
            inputs,
            ..Nominal::default()
        })
    }

    fn sweep_speeds(
        &self,
        speeds: &[f64],
        grid: Option<SpeedGrid>,
        capacities: &[f64],
    ) -> Result<Nominal, Error> {
        let req = &self.req;
        let (sweep, warnings) = crate::sweep::sweep_mission_checked(
            &req.spec,
            &req.mission,
            speeds,
            capacities,
            &req.options,
        )?;
        let mut a = self.empty_answer("results");
        a.warnings = warnings;
        if grid.is_some_and(|g| {
            g == defaults::speeds(defaults::Study::Sweep, self.req.kind())
                && matches!(
                    self.question,
                    Question::Sweep {
                        axis: Axis::Speed(Speeds::Default),
                        ..
                    }
                )
        }) && let Some(stall) = crate::study::stall_warning(&req.scenario, speeds)
            && let Some(i) = a.warnings.iter().position(|w| *w == stall)
        {
            // The library's own default grid (the paper's 50–150 km/h) reaches below the
            // stall speed by design: said once as a note, not as a warning on every default
            // sweep (a grid the user chose still warns).
            a.warnings.remove(i);
            a.notes.push(format!(
                "the default speed grid (the paper's) includes speeds outside the drag polar: {stall}"
            ));
        }
        let (t, names, work) = match &sweep {
            SweepTable::FullDischarge(r) => (
                Table::default(), // below: the rows move into it
                self.band_names(r, |x| row_name(&x.scenario, x.speed_kmh)),
                CLOSED_FORM_WORK * r.len() as f64,
            ),
            SweepTable::FixedLeg(r) => (
                table(r)?,
                self.band_names(r, |x| row_name(&x.scenario, x.speed_kmh)),
                r.iter().map(|x| x.flights as f64).sum::<f64>() * self.flight_work(),
            ),
            SweepTable::Segments(r) => (
                table(r)?,
                self.band_names(r, |x| {
                    row_name(&x.scenario, x.speed_kmh.unwrap_or(f64::NAN))
                }),
                r.iter().map(|x| x.flights as f64).sum::<f64>() * MARCHED_FLIGHT_WORK,
            ),
        };
        let t = match sweep {
            SweepTable::FullDischarge(rows) if self.figure => {
                let t = TypedRows::table(&rows);
                a.figure = Some(Figure::Sweep(rows));
                t
            }
            SweepTable::FullDischarge(rows) => TypedRows::into_table(rows),
            SweepTable::FixedLeg(_) | SweepTable::Segments(_) => t,
        };
        let band_rows = if self.draws.is_some() {
            rows_of(&t)
        } else {
            Vec::new()
        };
        a.sections = vec![Section::table("results", t, TextRole::Shown(None))];
        Ok(Nominal {
            answer: a,
            inputs: vec![("speed_kmh", speeds_json(speeds, grid, "start", "end"))],
            work,
            band_rows,
            band_row_names: names,
            ..Nominal::default()
        })
    }

    fn sweep_power(
        &self,
        scales: &[f64],
        grid: SpeedGrid,
        speed_kmh: Option<f64>,
    ) -> Result<Nominal, Error> {
        let req = &self.req;
        let MissionSpec::Segments(m) = &req.mission else {
            return Err(invalid(
                "power_scale",
                "a power-scale sweep needs a segments mission",
            ));
        };
        let (rows, warnings) = crate::sweep::sweep_power_scale_checked(
            &req.scenario,
            m,
            scales,
            speed_kmh,
            &req.options,
        )?;
        let mut a = self.empty_answer("results");
        a.warnings = warnings;
        // Rows are scale-major, then scenario order; the bands name them by the scale asked.
        let nf = req.scenario.fades.len();
        let names = self.band_names(rows.iter().enumerate(), |(i, r)| {
            scale_row_name(&r.scenario, scales[i / nf.max(1)])
        });
        let work = rows.iter().map(|x| x.flights as f64).sum::<f64>() * MARCHED_FLIGHT_WORK;
        let t = table(&rows)?;
        let band_rows = if self.draws.is_some() {
            rows_of(&t)
        } else {
            Vec::new()
        };
        a.sections = vec![Section::table("results", t, TextRole::Shown(None))];
        let mut inputs = vec![(
            "power_scale",
            json!({ "start": grid.0, "end": grid.1, "step": grid.2 }),
        )];
        if let Some(v) = speed_kmh {
            inputs.push(("speed_kmh", json!(v)));
        }
        Ok(Nominal {
            answer: a,
            inputs,
            work,
            band_rows,
            band_row_names: names,
            ..Nominal::default()
        })
    }

    fn optimize_full(
        &self,
        objective: Objective,
        bounds: &SpeedBounds,
        capacities: &[f64],
    ) -> Result<Nominal, Error> {
        let req = &self.req;
        let (rows, warnings) = crate::optimize::optimize_checked(
            &req.spec,
            objective,
            bounds,
            capacities,
            &req.options,
        )?;
        let mut a = self.empty_answer("results");
        a.warnings = warnings;
        for w in crate::warnings::optima_on_bound(&rows, objective) {
            a.warn(w);
        }
        if let Some(w) = crate::study::cycle_cap_warning(
            rows.iter().filter(|r| r.end_reason == "cycle-cap").count(),
            rows.len(),
            req.options.max_cycles,
        ) {
            a.warn(w);
        }
        a.headline = text::full_discharge_optimum(&rows, objective);
        let t = table(&rows)?;
        let band_rows = if self.draws.is_some() {
            rows_of(&t)
        } else {
            Vec::new()
        };
        let names = rows.iter().map(|r| r.scenario.to_string()).collect();
        a.sections = vec![Section::table("results", t, TextRole::Shown(None))];
        // A Brent search is a few dozen lives per battery type, each O(1) in the closed form.
        let work = CLOSED_FORM_WORK * 400.0 * rows.len() as f64;
        if self.figure {
            let scan = crate::sweep::sweep(
                &req.spec,
                &speed_grid(bounds.min_kmh, bounds.max_kmh, bounds.step_kmh)?,
                &[],
                &req.options,
            )?;
            a.figure = Some(Figure::Optimum {
                scan,
                optima: rows,
                objective,
            });
        }
        Ok(Nominal {
            answer: a,
            inputs: vec![
                ("objective", json!(objective.as_str())),
                (
                    "speed_kmh",
                    json!({ "min": bounds.min_kmh, "max": bounds.max_kmh, "step": bounds.step_kmh }),
                ),
            ],
            work,
            band_rows,
            band_row_names: names,
            ..Nominal::default()
        })
    }

    fn optimize_grid(&self, speeds: &[f64], grid: Option<SpeedGrid>) -> Result<Nominal, Error> {
        let (req, opts) = (&self.req, &self.req.options);
        let r = crate::uam::grid_optimum(&req.scenario, &req.mission, speeds, opts)?;
        let mut a = self.empty_answer("results");
        a.warnings = crate::warnings::uam_optimum_warnings(&req.scenario, &r)?;
        if let Some(w) = crate::warnings::uam_cycle_cap(&r, opts.max_cycles) {
            a.warn(w);
        }
        let best_v = r.best.speed_kmh;
        let flights: f64 = r
            .per_speed
            .iter()
            .flat_map(|row| &row.scenarios)
            .map(|o| o.flights as f64)
            .sum();
        let draw_speeds = match &self.plan {
            Plan::OptimizeGrid {
                window_kmh: Some(w),
                ..
            } => mc::window(speeds, best_v, *w)?,
            _ => speeds.to_vec(),
        };
        let work =
            flights * self.flight_work() * draw_speeds.len() as f64 / speeds.len().max(1) as f64;
        let inputs = vec![("speed_kmh", speeds_json(speeds, grid, "start", "end"))];
        if self.draws.is_some() {
            let at = r.row_near(best_v, 0.0);
            let mut rows = vec![object(json!({
                "row": "best",
                "scenario": r.best.scenario,
                "speed_kmh": best_v,
                "flights": r.best.flights,
                "distance_km": r.best.distance_km,
            }))];
            let mut names = vec!["best".to_string()];
            for (i, name) in r.scenario_names.iter().enumerate() {
                let mut m = object(json!({ "row": name, "scenario": name }));
                if let Some(b) = r.best_per_scenario.iter().find(|b| &b.scenario == name) {
                    m.insert("best_speed_kmh".into(), Value::from(b.speed_kmh));
                    m.insert("flights".into(), Value::from(b.flights));
                }
                if let Some(row) = at {
                    m.insert(
                        "flights_at_nominal_best".into(),
                        Value::from(row.scenarios[i].flights),
                    );
                }
                rows.push(m);
                names.push(name.clone());
            }
            return Ok(Nominal {
                answer: a,
                inputs,
                work,
                band_rows: rows,
                band_row_names: names,
                best_kmh: Some(best_v),
                draw_speeds,
            });
        }
        a.headline = text::grid_optimum(&r, opts.max_cycles);
        let best: Vec<text::BestRow> = r.best_per_scenario.iter().map(Into::into).collect();
        let crossovers: Vec<text::CrossoverRow> = r.crossovers.iter().map(Into::into).collect();
        let mission_section = match &req.mission {
            MissionSpec::FixedLeg(l) => leg_json(l),
            other => to_json(other),
        };
        a.sections = vec![
            Section::value("mission", mission_section),
            Section::value("per_speed", to_json(&r.per_speed)).python_as(None),
            Section::table("results", table(&r.flat_rows())?, TextRole::Hidden)
                .python_as(Some("per_speed")),
            Section::text_only(
                "best_speeds",
                table(&best)?,
                TextRole::Shown(Some("Best speed per scenario".into())),
            ),
            Section::text_only(
                "crossover_speeds",
                table(&crossovers)?,
                if crossovers.is_empty() {
                    TextRole::Hidden
                } else {
                    TextRole::Shown(Some(
                        "Crossovers (best scenario changes between adjacent speeds)".into(),
                    ))
                },
            ),
            Section::table("crossovers", crossover_table(&r)?, TextRole::Hidden),
            Section::value("best", to_json(&r.best)),
            Section::table(
                "best_per_scenario",
                table(&r.best_per_scenario)?,
                TextRole::Hidden,
            ),
            Section::text_only(
                "per_speed_table",
                table(&text::wide_rows(&r))?,
                TextRole::Detail {
                    title: "Flights to end of life per speed (end: why each life ended)".into(),
                    hint: format!(
                        "(the per-speed table of {} speeds: --all; every row: --format csv)",
                        r.per_speed.len()
                    ),
                },
            ),
        ];
        a.python = PythonView::Sections;
        if self.figure {
            let at = history_speed(&r);
            if let MissionSpec::FixedLeg(leg) = &req.mission {
                let h = crate::uam::uam_history(&req.scenario, leg, at, opts)?;
                a.figure = Some(Figure::FixedLegOptimum {
                    optimum: Box::new(r),
                    history: Box::new(h),
                });
            }
        }
        Ok(Nominal {
            answer: a,
            inputs,
            work,
            best_kmh: Some(best_v),
            draw_speeds,
            ..Nominal::default()
        })
    }

    /// Work of one flight of the request's mission: nominal fixed legs are vector lanes (1), a
    /// pack's march or a segments flight [`MARCHED_FLIGHT_WORK`].
    fn flight_work(&self) -> f64 {
        match (&self.req.mission, &self.req.scenario.pack) {
            (MissionSpec::FixedLeg(_), None) => 1.0,
            _ => MARCHED_FLIGHT_WORK,
        }
    }

    /// The nominal run of a lifetime question with draws: the life of every battery type on
    /// the one mission `m`, a band row each (`row`), and the warnings those lives call for
    /// (`speed_kmh`: the study speed the warnings check for stall, when the question has one).
    fn band_lives(
        &self,
        m: ea_model::mission::AnyMission,
        speed_kmh: Option<f64>,
        inputs: Vec<(&'static str, Value)>,
        row: impl Fn(
            &ea_model::params::NamedFade,
            &ea_model::lifetime::LifetimeSummary,
        ) -> Map<String, Value>,
    ) -> Result<Nominal, Error> {
        let req = &self.req;
        let mut lives = Vec::new();
        let mut rows = Vec::new();
        for f in &req.scenario.fades {
            let life = crate::study::life(&req.scenario, f, &m, &req.options, None)?;
            rows.push(row(f, &life));
            lives.push(life);
        }
        let mut a = self.empty_answer("results");
        let speeds = speed_kmh.map(|v| [v]);
        for w in crate::study::study_warnings(
            &req.scenario,
            &req.mission,
            speeds.as_ref().map(|v| v.as_slice()),
            std::slice::from_ref(&m),
            &lives,
        ) {
            a.warn(w);
        }
        Ok(Nominal {
            work: work_of(&[m], &lives),
            answer: a,
            inputs,
            band_rows: rows,
            band_row_names: req.scenario.fade_names(),
            ..Nominal::default()
        })
    }

    fn empty_answer(&self, primary: &'static str) -> Answer {
        Answer {
            command: self.question.command(),
            primary,
            ..Answer::default()
        }
    }
}

/// The nominal answer of a study, with what its draws need: the rows they band and their
/// names, the work of one draw, and on a grid optimum the nominal best speed and the speeds
/// each draw flies.
#[derive(Debug, Clone, Default)]
pub struct Nominal {
    /// The answer so far.
    pub answer: Answer,
    inputs: Vec<(&'static str, Value)>,
    work: f64,
    band_rows: Vec<Map<String, Value>>,
    band_row_names: Vec<String>,
    best_kmh: Option<f64>,
    draw_speeds: Vec<f64>,
}

/// Work of one draw that flies `missions` with these lives.
fn work_of(
    missions: &[ea_model::mission::AnyMission],
    lives: &[ea_model::lifetime::LifetimeSummary],
) -> f64 {
    use ea_model::mission::AnyMission;
    let per_flight = match missions.first() {
        Some(AnyMission::FullDischarge(_)) => {
            return CLOSED_FORM_WORK * lives.len() as f64;
        }
        Some(AnyMission::NominalLeg(_)) => 1.0,
        _ => MARCHED_FLIGHT_WORK,
    };
    lives.iter().map(|l| l.cycles as f64).sum::<f64>() * per_flight
}

/// The speed whose DOD history the fixed-leg figure shows beside Fig. 6(a): the first crossover
/// above the best speed away from the best scenario (the paper's 146 km/h), else the best speed.
fn history_speed(r: &GridOptimum) -> f64 {
    r.crossovers
        .iter()
        .find(|c| c.from == r.best.scenario && c.speed_kmh > r.best.speed_kmh)
        .map_or(r.best.speed_kmh, |c| c.speed_kmh)
}

/// A speed question asked of a segments mission that no speed changes.
fn no_study_speed(verb: &str) -> Error {
    invalid(
        "mission",
        format!(
            "no cruise segment of the segments mission takes the study speed (each states its own \
             speed_kmh, or its power is given): there is no speed to {verb}; give a cruise \
             segment a distance_km and no speed_kmh (or sweep the power with a power scale)"
        ),
    )
}

fn one_capacity_with_draws() -> Error {
    invalid(
        "capacity_ah",
        "draws take one capacity (put its spread in the scenario's [battery] uncertainty table)",
    )
}

/// The crossovers as a table, with its columns when there are none.
fn crossover_table(r: &GridOptimum) -> Result<Table, Error> {
    if !r.crossovers.is_empty() {
        return table(&r.crossovers);
    }
    let col = |name: &str, values: Values| Column {
        name: name.into(),
        values,
        omit_none: false,
    };
    Table::from_columns(vec![
        col("speed_kmh", Values::F64(Vec::new())),
        col("previous_speed_kmh", Values::F64(Vec::new())),
        col("from", Values::Str(Vec::new())),
        col("to", Values::Str(Vec::new())),
    ])
    .map_err(|e| Error::Optimizer(e.to_string()))
}

/// The inputs' record of the speeds: the grid `{start, end, step}` (or `{min, max, step}`), or
/// the list itself.
fn speeds_json(speeds: &[f64], grid: Option<SpeedGrid>, lo: &str, hi: &str) -> Value {
    match grid {
        Some((a, b, c)) => {
            let mut m = Map::new();
            m.insert(lo.into(), json!(a));
            m.insert(hi.into(), json!(b));
            m.insert("step".into(), json!(c));
            Value::Object(m)
        }
        None => json!(speeds),
    }
}

fn leg_json(m: &FixedLegSpec) -> Value {
    json!({ "leg_km": m.leg_km, "dod_max": m.dod_max, "dod_ref": m.dod_ref.as_str() })
}

fn table<T: Serialize>(rows: &[T]) -> Result<Table, Error> {
    Table::new(rows).map_err(|e| Error::Optimizer(format!("internal: {e}")))
}

fn to_json<T: Serialize>(x: &T) -> Value {
    serde_json::to_value(x).unwrap_or(Value::Null)
}

fn object(v: Value) -> Map<String, Value> {
    match v {
        Value::Object(m) => m,
        _ => Map::new(),
    }
}

/// The rows of a table as JSON objects (the nominal rows a banded answer carries).
fn rows_of(t: &Table) -> Vec<Map<String, Value>> {
    t.json_rows()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::montecarlo::Silent;
    use crate::request::Request;

    /// `without_inputs` leaves the inputs out and changes nothing else of the answer.
    #[test]
    fn without_inputs_changes_only_the_inputs() {
        let ask = |keep: bool| {
            let q = Question::Sweep {
                axis: Axis::Speed(Speeds::Default),
                capacities_ah: Vec::new(),
            };
            let s = Study::new(Request::default().resolve().unwrap(), q, None).unwrap();
            let s = if keep { s } else { s.without_inputs() };
            s.run(&Silent).unwrap()
        };
        let (with, without) = (ask(true), ask(false));
        assert!(with.inputs["max_cycles"].is_u64());
        assert!(with.inputs["scenario"].is_object() && with.inputs["mission"].is_object());
        assert_eq!(without.inputs, Value::Null);
        assert_eq!(
            Answer {
                inputs: Value::Null,
                ..with
            },
            without
        );
    }
}

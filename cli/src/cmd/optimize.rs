//! `eaplan optimize`: the cruise speed that maximises total lifetime endurance or range, or, with
//! `--mission uam`, the battery and speed giving the most flights of a fixed leg.

use ea_sweep::optimize::{Objective, SpeedBounds, optimize_checked};
use ea_sweep::sweep::{speed_grid, sweep};
use serde_json::json;

use ea_model::mission::MissionSpec;
use ea_sweep::request::defaults::{self, Study};

use crate::cmd::uam;
use crate::common::{MissionArgs, OutputArgs, ScenarioArgs};
use crate::error::CliError;
use crate::figures;
use crate::output::{self, Format};
use crate::units;

/// What to maximise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ObjectiveArg {
    /// Total lifetime flight time.
    Endurance,
    /// Total lifetime distance.
    Range,
}

/// Arguments of `eaplan optimize`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to maximise over the pack's life (full-discharge mission) [default: range]. The UAM
    /// mission maximises the number of flights.
    #[arg(long, value_enum)]
    pub objective: Option<ObjectiveArg>,
    /// Speed bounds MIN..MAX[:STEP] in km/h; STEP is the bracketing scan before Brent refines
    /// [default: 50..150:1]. With --mission uam: the speeds evaluated [default: 50..200:1].
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_range, value_name = "RANGE")]
    pub speed: Option<(f64, f64, f64)>,
    #[command(flatten)]
    pub mission: MissionArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    /// With --mission uam and --format table: also print the full per-speed table.
    #[arg(long)]
    pub all: bool,
    #[command(flatten)]
    pub mc: crate::montecarlo::McArgs,
    /// With --mission uam --draws: fly each draw only at the speeds within this distance of the
    /// nominal optimum, e.g. `10kmh` (a draw flies 21 instead of 151 speeds at the default
    /// 1 km/h step; a warning says how many draws found their best on the window's edge).
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_kmh, value_name = "SPEED", requires = "draws")]
    pub draw_window: Option<f64>,
}

/// Runs `eaplan optimize`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let draws = a.mc.draws()?;
    if draws.is_some() && a.output.plot.is_some() {
        return Err(CliError::usage(
            "--plot draws the nominal answer: drop --draws for a plot",
        ));
    }
    // The mission of the flags, or a scenario file's `[mission]` when no --mission is given.
    let req = a.scenario.resolve_mission(&a.mission)?;
    if let MissionSpec::FixedLeg(m) = req.mission.clone() {
        if a.objective.is_some() {
            return Err(CliError::usage(
                "--objective applies only to --mission full-discharge: --mission uam maximises \
                 the number of flights of the leg",
            ));
        }
        return uam::optimize(
            &req,
            &m,
            a.speed,
            a.output.format,
            a.all,
            a.output.plot.as_deref(),
            draws.map(|d| (d, a.draw_window)),
        );
    }
    if let MissionSpec::Segments(_) = req.mission {
        return Err(CliError::usage(
            "optimize has no segment-mission study yet: use lifetime or sweep --power-scale for \
             a segments mission",
        ));
    }
    if a.draw_window.is_some() {
        return Err(CliError::usage(
            "--draw-window applies only to --mission uam (the full-discharge optimum is found \
             by Brent's method, not on a grid)",
        ));
    }
    if a.all {
        return Err(CliError::usage(
            "--all applies only to --mission uam (the full-discharge table has one row per \
             scenario)",
        ));
    }
    let spec = &req.spec;
    let objective = match a.objective.unwrap_or(ObjectiveArg::Range) {
        ObjectiveArg::Endurance => Objective::Endurance,
        ObjectiveArg::Range => Objective::Range,
    };
    let (lo, hi, step) = a
        .speed
        .unwrap_or(defaults::speeds(Study::Optimize, req.kind()));
    let bounds = SpeedBounds {
        min_kmh: lo,
        max_kmh: hi,
        step_kmh: step,
    };
    let opts = req.options;
    let (rows, warnings) = optimize_checked(spec, objective, &bounds, &[], &opts)?;
    warnings.into_iter().for_each(output::warn);
    let mut plot = None;
    if let Some(path) = &a.output.plot {
        let scan = sweep(spec, &speed_grid(lo, hi, step)?, &[], &opts)?;
        let svg = figures::render(&figures::optimize_figure(&scan, &rows, objective))?;
        plot = Some((svg, path.as_path()));
    }
    for w in ea_sweep::warnings::optima_on_bound(&rows, objective) {
        output::warn(w);
    }
    let inputs = json!({
        "scenario": output::to_value(spec, "inputs.scenario")?,
        "mission": output::to_value(&req.mission, "inputs.mission")?,
        "objective": objective.as_str(),
        "speed_kmh": { "min": lo, "max": hi, "step": step },
        "max_cycles": opts.max_cycles,
    });
    if let Some(d) = draws {
        return crate::montecarlo::optimize(
            &req,
            objective,
            &bounds,
            &rows,
            inputs,
            d,
            a.output.format,
        );
    }
    let out = match a.output.format {
        Format::Table => {
            let mut s = String::new();
            if let Some(best) = rows.iter().max_by(|x, y| {
                let key = |r: &ea_sweep::optimize::OptimumRow| match objective {
                    Objective::Endurance => r.total_endurance_h,
                    Objective::Range => r.total_range_km,
                };
                key(x).total_cmp(&key(y))
            }) {
                s.push_str(&format!(
                    "Most lifetime {}: scenario {} at {:.1} km/h ({} cycles, {} h, {} km).\n\n",
                    objective.as_str(),
                    best.scenario,
                    best.speed_kmh,
                    best.cycles,
                    output::human_number(best.total_endurance_h),
                    output::human_number(best.total_range_km),
                ));
            }
            s.push_str(&output::table(&rows)?);
            Ok(s)
        }
        Format::Csv => output::csv(&rows),
        Format::Json => output::json_document(
            "optimize",
            inputs,
            vec![("results", output::to_value(&rows, "results")?)],
        ),
    };
    figures::finish(out, plot)
}

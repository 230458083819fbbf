//! `eaplan sweep`: total lifetime endurance and range over a speed range (Figs. 2 and 4), or,
//! with `--mission uam`, flights per battery and speed on a fixed leg; with `--draws N`, every
//! number of every row with its P10/P50/P90 (`crate::montecarlo::sweep`).

use ea_sweep::request::defaults::Study;
use ea_sweep::sweep::{SweepTable, sweep_mission_checked};
use serde_json::json;

use crate::common::{MissionArgs, OutputArgs, ScenarioArgs};
use crate::error::CliError;
use crate::figures;
use crate::output::{self, Format};
use crate::units;

/// Arguments of `eaplan sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Speeds START..END[:STEP], e.g. `50..150:1` (km/h) or `60kt..110kt:5kt`
    /// [default: 50..150:1, with --mission uam 50..200:1].
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_range, value_name = "RANGE")]
    pub speed: Option<(f64, f64, f64)>,
    /// Segments missions only: sweep a factor on every segment's power instead of the speed,
    /// START..END[:STEP] without unit, e.g. `0.8..1.2:0.05` (a single `--speed` is then the
    /// study speed of cruise segments without their own).
    #[arg(long, value_parser = crate::common::scale_range, value_name = "RANGE")]
    pub power_scale: Option<(f64, f64, f64)>,
    #[command(flatten)]
    pub mission: MissionArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub mc: crate::montecarlo::McArgs,
}

/// Runs `eaplan sweep`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let draws = a.mc.draws()?;
    if draws.is_some() && a.output.plot.is_some() {
        return Err(CliError::usage(
            "--plot draws the nominal sweep: drop --draws for a plot",
        ));
    }
    if draws.is_some() && a.power_scale.is_some() {
        return Err(CliError::usage(
            "--draws is not available with --power-scale (segment missions) yet",
        ));
    }
    let req = a.scenario.resolve_mission(&a.mission)?;
    if let Some((lo, hi, step)) = a.power_scale {
        let ea_model::mission::MissionSpec::Segments(m) = &req.mission else {
            return Err(CliError::usage(
                "--power-scale applies only to a segments mission ([mission] kind = \"segments\")",
            ));
        };
        let speed = match a.speed {
            Some((s, e, _)) if s == e => Some(s),
            Some(_) => {
                return Err(CliError::usage(
                    "--power-scale sweeps the power: give --speed as one speed (e.g. 100..100) or \
                     leave it out",
                ));
            }
            None => None,
        };
        let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
        let scales: Vec<f64> = (0..n.min(ea_sweep::sweep::MAX_POWER_SCALES + 1))
            .map(|k| lo + k as f64 * step)
            .collect();
        let (rows, warnings) = ea_sweep::sweep::sweep_power_scale_checked(
            &req.scenario,
            m,
            &scales,
            speed,
            &req.options,
        )?;
        warnings.into_iter().for_each(output::warn);
        let inputs = json!({
            "scenario": output::to_value(&req.spec, "inputs.scenario")?,
            "mission": output::to_value(&req.mission, "inputs.mission")?,
            "power_scale": { "start": lo, "end": hi, "step": step },
            "max_cycles": req.options.max_cycles,
        });
        return render(&rows, a.output.format, inputs);
    }
    let (lo, hi, step) = a.speed.unwrap_or(ea_sweep::request::defaults::speeds(
        Study::Sweep,
        req.kind(),
    ));
    let speeds = req.speeds(Study::Sweep, Some((lo, hi, step)))?;
    let (table, warnings) =
        sweep_mission_checked(&req.spec, &req.mission, &speeds, &[], &req.options)?;
    warnings.into_iter().for_each(output::warn);
    let inputs = json!({
        "scenario": output::to_value(&req.spec, "inputs.scenario")?,
        "mission": output::to_value(&req.mission, "inputs.mission")?,
        "speed_kmh": { "start": lo, "end": hi, "step": step },
        "max_cycles": req.options.max_cycles,
    });
    if let Some(d) = draws {
        return crate::montecarlo::sweep(&req, &speeds, &table, inputs, d, a.output.format);
    }
    match table {
        SweepTable::FullDischarge(rows) => {
            let plot = match &a.output.plot {
                Some(path) => Some((
                    figures::render(&figures::sweep_figure(&rows))?,
                    path.as_path(),
                )),
                None => None,
            };
            figures::finish(render(&rows, a.output.format, inputs), plot)
        }
        SweepTable::FixedLeg(rows) => {
            if a.output.plot.is_some() {
                return Err(CliError::usage(
                    "--plot: sweep --mission uam has no figure; use optimize --mission uam --plot",
                ));
            }
            render(&rows, a.output.format, inputs)
        }
        SweepTable::Segments(rows) => {
            if a.output.plot.is_some() {
                return Err(CliError::usage(
                    "--plot: a sweep of a segments mission has no figure yet",
                ));
            }
            render(&rows, a.output.format, inputs)
        }
    }
}

fn render<T: serde::Serialize>(
    rows: &[T],
    format: Format,
    inputs: serde_json::Value,
) -> Result<String, CliError> {
    match format {
        Format::Table => output::table(rows),
        Format::Csv => output::csv(rows),
        Format::Json => output::json_document(
            "sweep",
            inputs,
            vec![("results", output::to_value(&rows, "results")?)],
        ),
    }
}

//! `eaplan lifetime`: one lifetime per scenario at constant speed, cycle by cycle (full discharge)
//! or flight by flight (`--mission uam`).

use ea_sweep::lifetime::full_discharge_histories_checked;
use ea_sweep::study::envelope_check;
use serde_json::json;

use ea_model::mission::MissionSpec;

use crate::cmd::uam;
use crate::common::{MissionArgs, OutputArgs, ScenarioArgs};
use crate::error::CliError;
use crate::figures;
use crate::output::{self, Format};
use crate::units;

/// Arguments of `eaplan lifetime`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Cruise speed, e.g. `100kmh`, `100km/h` or `27.8m/s` (required but for a segments
    /// mission whose cruise segments state their own speed).
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_kmh, value_name = "SPEED")]
    pub speed: Option<f64>,
    #[command(flatten)]
    pub mission: MissionArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub mc: crate::montecarlo::McArgs,
}

/// Runs `eaplan lifetime`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let draws = a.mc.draws()?;
    if draws.is_some() && a.output.plot.is_some() {
        return Err(CliError::usage(
            "--plot draws one nominal history: drop --draws for a plot",
        ));
    }
    let req = a.scenario.resolve_mission(&a.mission)?;
    if let MissionSpec::Segments(_) = &req.mission {
        if let Some(d) = draws {
            let speeds = a.speed.map(|v| [v]);
            for w in envelope_check(
                &req.scenario,
                &req.mission,
                speeds.as_ref().map(|s| &s[..]),
                &req.options,
            )? {
                output::warn(w);
            }
            return crate::montecarlo::segments_lifetime(&req, a.speed, d, a.output.format);
        }
        return segments(&req, a);
    }
    let Some(speed) = a.speed else {
        return Err(CliError::usage(format!(
            "the {} mission needs --speed, e.g. --speed 100kmh",
            req.mission.kind_name()
        )));
    };
    if let Some(d) = draws {
        // The nominal lives, flown once more for their warnings: one life beside N draws.
        crate::common::warn_plausibility(&req, &[speed])?;
        for w in envelope_check(&req.scenario, &req.mission, Some(&[speed]), &req.options)? {
            output::warn(w);
        }
        return crate::montecarlo::lifetime(&req, speed, d, a.output.format);
    }
    if let MissionSpec::FixedLeg(m) = &req.mission {
        return uam::lifetime(&req, m, speed, a.output.format, a.output.plot.as_deref());
    }
    let (spec, opts) = (&req.spec, req.options);
    let (runs, warnings) = full_discharge_histories_checked(spec, speed, &opts)?;
    warnings.into_iter().for_each(output::warn);
    let summaries: Vec<_> = runs.iter().map(|(s, _)| s.clone()).collect();
    let rows: Vec<_> = runs.into_iter().flat_map(|(_, h)| h).collect();
    let mut plot = None;
    if let Some(path) = &a.output.plot {
        if rows.is_empty() {
            return Err(CliError::usage(
                "--plot: no cycle was flown, so there is no history to plot",
            ));
        }
        let svg = figures::render(&figures::lifetime_figure(&rows, speed))?;
        plot = Some((svg, path.as_path()));
    }
    let out = match a.output.format {
        Format::Table => {
            let mut s = output::table(&summaries)?;
            s.push('\n');
            s.push_str(&output::table(&rows)?);
            Ok(s)
        }
        Format::Csv => output::csv(&rows),
        Format::Json => output::json_document(
            "lifetime",
            json!({
                "scenario": output::to_value(spec, "inputs.scenario")?,
                "mission": output::to_value(&req.mission, "inputs.mission")?,
                "speed_kmh": speed,
                "max_cycles": opts.max_cycles,
            }),
            vec![
                ("summary", output::to_value(&summaries, "summary")?),
                ("results", output::to_value(&rows, "results")?),
            ],
        ),
    };
    figures::finish(out, plot)
}

/// `eaplan lifetime` on a segments mission: a summary row per fade scenario and one row per
/// flight with its lowest voltage and resistance factor.
fn segments(req: &ea_sweep::request::Resolved, a: &Args) -> Result<String, CliError> {
    if a.output.plot.is_some() {
        return Err(CliError::usage(
            "--plot is not available for segments missions yet (use --format csv)",
        ));
    }
    let opts = req.options;
    let (runs, warnings) = ea_sweep::lifetime::segments_histories_checked(
        &req.scenario,
        &req.mission,
        a.speed,
        &opts,
    )?;
    warnings.into_iter().for_each(output::warn);
    let summaries: Vec<_> = runs.iter().map(|(s, _)| s.clone()).collect();
    let rows: Vec<_> = runs.into_iter().flat_map(|(_, h)| h).collect();
    match a.output.format {
        Format::Table => {
            let mut s = output::table(&summaries)?;
            s.push('\n');
            s.push_str(&output::table(&rows)?);
            Ok(s)
        }
        Format::Csv => output::csv(&rows),
        Format::Json => output::json_document(
            "lifetime",
            {
                let mut inputs = json!({
                    "scenario": output::to_value(&req.spec, "inputs.scenario")?,
                    "mission": output::to_value(&req.mission, "inputs.mission")?,
                    "max_cycles": opts.max_cycles,
                });
                if let Some(v) = a.speed {
                    inputs["speed_kmh"] = json!(v);
                }
                inputs
            },
            vec![
                ("summary", output::to_value(&summaries, "summary")?),
                ("results", output::to_value(&rows, "results")?),
            ],
        ),
    }
}

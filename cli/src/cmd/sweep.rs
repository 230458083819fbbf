//! `eaplan sweep`: total lifetime endurance and range over a speed range (Figs. 2 and 4).

use ea_sweep::sweep::{speed_grid, sweep};
use serde_json::json;

use crate::common::{OutputArgs, ScenarioArgs};
use crate::error::CliError;
use crate::figures;
use crate::output::{self, Format};
use crate::units;

/// Arguments of `eaplan sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Speeds START..END[:STEP] in km/h.
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_range, default_value = "50..150:1", value_name = "RANGE")]
    pub speed: (f64, f64, f64),
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Runs `eaplan sweep`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let spec = a.scenario.resolve()?;
    let (lo, hi, step) = a.speed;
    let speeds = speed_grid(lo, hi, step)?;
    let opts = a.scenario.options();
    let rows = sweep(&spec, &speeds, &[], &opts)?;
    let plot = match &a.output.plot {
        Some(path) => Some((
            figures::render(&figures::sweep_figure(&rows))?,
            path.as_path(),
        )),
        None => None,
    };
    let out = match a.output.format {
        Format::Table => output::table(&rows),
        Format::Csv => output::csv(&rows),
        Format::Json => output::json_document(
            "sweep",
            json!({
                "scenario": output::to_value(&spec, "inputs.scenario")?,
                "speed_kmh": { "start": lo, "end": hi, "step": step },
                "max_cycles": opts.max_cycles,
            }),
            vec![("results", output::to_value(&rows, "results")?)],
        ),
    };
    figures::finish(out, plot)
}

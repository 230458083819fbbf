//! `eaplan lifetime`: one lifetime per battery type at one speed, cycle by cycle (full
//! discharge), flight by flight (`--mission uam`, a segments mission); with `--draws N`, the
//! bands of each life. The library's `Study` answers; this file converts the flags.

use ea_sweep::study::Question;

use crate::common::StudyArgs;
use crate::error::CliError;
use crate::units;

/// Arguments of `eaplan lifetime`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Cruise speed, e.g. `100kmh`, `100km/h` or `27.8m/s` (required but for a segments
    /// mission whose cruise segments state their own speed).
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_kmh, value_name = "SPEED")]
    pub speed: Option<f64>,
    #[command(flatten)]
    pub study: StudyArgs,
}

/// Runs `eaplan lifetime`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let question = Question::Lifetime { speed_kmh: a.speed };
    a.study.ask(question, false)
}

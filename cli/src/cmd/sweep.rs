//! `eaplan sweep`: lifetimes over a speed range (Figs. 2 and 4), flights per battery and speed
//! on a fixed leg, or lives over a power factor on a segments mission; with `--draws N`, every
//! number of every row with its P10/P50/P90. The library's `Study` answers; this file converts
//! the flags.

use ea_sweep::study::{Axis, Question, Speeds};

use crate::common::StudyArgs;
use crate::error::CliError;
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
    pub study: StudyArgs,
}

/// Runs `eaplan sweep`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let axis = match a.power_scale {
        Some(scales) => Axis::PowerScale {
            scales,
            speed_kmh: match a.speed {
                Some((s, e, _)) if s == e => Some(s),
                Some(_) => {
                    return Err(CliError::usage(
                        "--power-scale sweeps the power: give --speed as one speed (e.g. \
                         100..100) or leave it out",
                    ));
                }
                None => None,
            },
        },
        None => Axis::Speed(a.speed.map_or(Speeds::Default, Speeds::Grid)),
    };
    let question = Question::Sweep {
        axis,
        capacities_ah: Vec::new(),
    };
    a.study.ask(question, false)
}

//! `eaplan optimize`: the cruise speed of most lifetime range or endurance (full discharge), or
//! the battery and speed of most flights (a fixed leg, a segments mission with a cruise at the
//! study speed); with `--draws N`, their bands. The library's `Study` answers; this file
//! converts the flags.

use ea_sweep::optimize::Objective;
use ea_sweep::study::{Question, Speeds};

use crate::common::StudyArgs;
use crate::error::CliError;
use crate::units;

/// What to maximise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ObjectiveArg {
    /// Total lifetime flight time (full discharge).
    Endurance,
    /// Total lifetime distance (full discharge).
    Range,
    /// Flights to end of life (a fixed leg or a segments mission).
    Flights,
}

/// Arguments of `eaplan optimize`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// What to maximise over the pack's life [default: range on the full discharge, flights on a
    /// fixed leg or segments mission].
    #[arg(long, value_enum)]
    pub objective: Option<ObjectiveArg>,
    /// Speed bounds MIN..MAX[:STEP] in km/h; STEP is the bracketing scan before Brent refines
    /// [default: 50..150:1]. With --mission uam or segments: the speeds evaluated
    /// [default: 50..200:1].
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_range, value_name = "RANGE")]
    pub speed: Option<(f64, f64, f64)>,
    #[command(flatten)]
    pub study: StudyArgs,
    /// With --mission uam or segments and --format table: also print the full per-speed table.
    #[arg(long)]
    pub all: bool,
    /// With --draws on a fixed leg or segments: fly each draw only at the speeds within this
    /// distance of the nominal optimum, e.g. `10kmh` (a draw flies 21 instead of 151 speeds at
    /// the default 1 km/h step; a warning says how many draws found their best on the window's
    /// edge).
    #[arg(long, allow_hyphen_values = true, value_parser = units::speed_kmh, value_name = "SPEED", requires = "draws")]
    pub draw_window: Option<f64>,
}

/// Runs `eaplan optimize`.
pub fn run(a: &Args) -> Result<String, CliError> {
    let question = Question::Optimize {
        objective: a.objective.map(|o| match o {
            ObjectiveArg::Endurance => Objective::Endurance,
            ObjectiveArg::Range => Objective::Range,
            ObjectiveArg::Flights => Objective::Flights,
        }),
        speeds: a.speed.map_or(Speeds::Default, Speeds::Grid),
        capacities_ah: Vec::new(),
        draw_window_kmh: a.draw_window,
    };
    a.study.ask(question, a.all)
}

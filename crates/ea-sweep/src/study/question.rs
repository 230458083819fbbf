//! The questions a [`super::Study`] answers, mission-agnostic: the same question is asked of a
//! full discharge, a fixed leg or a segments mission, and of the nominal scenario or its draws.

use crate::optimize::Objective;
use crate::request::defaults::SpeedGrid;

/// Which speeds a question flies.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Speeds {
    /// The library's default grid for the question and mission ([`crate::request::defaults`]).
    #[default]
    Default,
    /// A grid `(start, end, step)`, km/h.
    Grid(SpeedGrid),
    /// The speeds themselves, km/h, in order.
    List(Vec<f64>),
}

/// What a sweep varies.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    /// The cruise speed (every mission).
    Speed(Speeds),
    /// A factor on every segment's power (segments missions), at the study speed `speed_kmh`
    /// for cruise segments without their own.
    PowerScale {
        /// The factors `(start, end, step)`.
        scales: SpeedGrid,
        /// The study speed, km/h.
        speed_kmh: Option<f64>,
    },
}

/// A question asked of a resolved request.
#[derive(Debug, Clone, PartialEq)]
pub enum Question {
    /// The life of every battery type at one speed, flight by flight (with draws: the bands of
    /// each life). `speed_kmh` may be left out only for a segments mission whose cruise segments
    /// state their own speed.
    Lifetime {
        /// The cruise speed, km/h.
        speed_kmh: Option<f64>,
    },
    /// Lives over an axis × battery types (× capacities, nominal only).
    Sweep {
        /// What varies.
        axis: Axis,
        /// Pack capacities, Ah (empty: the scenario's own; full-discharge and fixed-leg
        /// missions).
        capacities_ah: Vec<f64>,
    },
    /// The best cruise speed: most lifetime range or endurance on a full discharge (Brent's
    /// method within the bounds), most flights on a fixed leg or a segments mission (a grid,
    /// with the best battery per speed and the crossovers).
    Optimize {
        /// What to maximise (`None`: range on a full discharge, flights otherwise).
        objective: Option<Objective>,
        /// The speed bounds (a full discharge: a grid, its step the bracketing scan) or the
        /// speeds evaluated.
        speeds: Speeds,
        /// Pack capacities, Ah (empty: the scenario's own; full discharge only).
        capacities_ah: Vec<f64>,
        /// With draws on a grid optimum: fly each draw only at the speeds within this
        /// distance of the nominal optimum, km/h.
        draw_window_kmh: Option<f64>,
    },
}

impl Question {
    /// The command that asks it (the CLI's subcommand, the JSON `command`).
    pub fn command(&self) -> &'static str {
        match self {
            Question::Lifetime { .. } => "lifetime",
            Question::Sweep { .. } => "sweep",
            Question::Optimize { .. } => "optimize",
        }
    }
}
